"""Flags that must reach every render of a command: `--no-compute` in `render --compare` and in the
walkthrough (its PCF | CSM picture included), and the help of `--step`, which lists the step ids."""

import subprocess
import sys

import pytest

from lesson_app import walkthrough
from lesson_app.cli import main
from lesson_app.passes.filters import FilterPass
from lesson_app.steps import all_steps

# Small and cheap: a summed-area table on a small map at a tiny size.
SMALL = ["--size", "32x24", "--set", "shadow_map_size=64", "--set", "filter=sat"]


@pytest.fixture
def sat_builds(monkeypatch):
    """gpu.compute as each summed-area table is built: True where the compute shaders build it,
    False where the fragment-shader doubling does."""
    seen = []
    build = FilterPass.summed_area_table

    def spy(self, ctx, frame):
        seen.append(ctx.gpu.compute)
        return build(self, ctx, frame)

    monkeypatch.setattr(FilterPass, "summed_area_table", spy)
    return seen


@pytest.mark.parametrize("flag", [[], ["--no-compute"]], ids=["compute", "no compute"])
def test_compare_renders_every_half_with_the_compute_choice(gpu, tmp_path, sat_builds, flag):
    before = gpu.compute
    out = tmp_path / "cmp.png"
    assert main(["render", "--compare", "csm,filter_size", *SMALL, *flag, "--out", str(out)]) == 0
    assert out.exists()
    assert len(sat_builds) >= 4  # both halves, warm-up and timed frame
    assert sat_builds == [before and not flag] * len(sat_builds)
    assert gpu.compute == before  # the choice ends with the command (tests run it in-process)


def test_no_compute_reaches_the_single_step_render_and_ends_with_it(gpu, tmp_path, sat_builds):
    before = gpu.compute
    assert main(["render", "--step", "csm", *SMALL, "--frames", "2", "--no-compute",
                 "--out", str(tmp_path / "x.png")]) == 0
    assert sat_builds and not any(sat_builds)
    assert gpu.compute == before


def test_walkthrough_no_compute_reaches_its_compare_picture(gpu, tmp_path, sat_builds, monkeypatch):
    """The walkthrough's per-step pictures and its PCF | CSM picture, all without compute."""
    compare_builds = []
    picture = walkthrough.csm_pictures

    def csm_pictures(*args, **kw):
        start = len(sat_builds)
        try:
            return picture(*args, **kw)
        finally:
            compare_builds.extend(sat_builds[start:])

    monkeypatch.setattr(walkthrough, "csm_pictures", csm_pictures)
    # Only the steps the compare picture needs, with their default knobs (CSM filters by SAT).
    steps = tuple(s for s in all_steps() if s.id in ("pcf", "csm"))
    monkeypatch.setattr(walkthrough, "all_steps", lambda: steps)
    before = gpu.compute
    walkthrough.run(str(tmp_path / "walk"), scene="contact", size="32x24", no_compute=True)
    assert sat_builds and not any(sat_builds)
    assert compare_builds and not any(compare_builds)
    assert gpu.compute == before


# --- --step's help ----------------------------------------------------------------------------------

def _help(capsys, command: str) -> str:
    with pytest.raises(SystemExit) as done:
        main([command, "--help"])
    assert done.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("command", ["render", "reference", "window"])
def test_step_help_lists_the_step_ids(capsys, command):
    text = _help(capsys, command)
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith("--step"))
    end = next((i for i in range(start + 1, len(lines)) if lines[i].strip().startswith("-")), len(lines))
    entry = " ".join(line.strip() for line in lines[start:end])
    assert entry.split(maxsplit=2)[2:], f"--step has no help line: {entry!r}"
    for step in all_steps():
        assert step.id in entry, (step.id, entry)


def test_parsing_reads_no_step_file():
    """The ids are read when the help is shown, not when arguments are parsed: parsing stays
    as quick as it was (the step files bring numpy with them)."""
    code = ("import sys; from lesson_app import cli; "
            "cli.build_parser().parse_args(['render', '--step', 'pcf', '--out', 'x.png']); "
            "print('lesson_app.steps' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"
