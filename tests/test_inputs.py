"""Every number that enters, fed through the real command line (`main`, in this process; a few
through a subprocess): each numeric option of every command (lesson_app.inputs.COMMANDS) and each
knob through `--set` (its step file's range) gets NaN, +-Inf, -0.0, +-1e308, 2^63, 10^400, the
values just outside its range and the values just inside it; hypothesis adds values of its own.
The scene format's keys get the same in tests/test_inputs_scene.py, with these helpers. Each call ends with exit 0, a
finite picture and the value asked for where the command used it; or with exit 2, one line
naming the option and nothing written. Never exit 1, a traceback or
a RuntimeWarning (an overflow on the way to a picture).

Where one run of a command takes minutes (bench, the walkthrough, the window's loop, thousands
of frames, a 1024^2 built-in map), its work is replaced by a recorder once the command has
checked its input, and the test checks that the value arrived as asked; their own tests run them."""

import argparse
import json
import math
import subprocess
import sys
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from PIL import Image

from lesson_app import compare, headless, images, inputs
from lesson_app.cli import build_parser, main
from lesson_app.lights.environment import envmap, skies
from lesson_app.steps import all_steps
from test_bad_input_catalogue import fails_cleanly
from test_properties import SETTINGS

SPECIAL = [math.nan, math.inf, -math.inf, -0.0, 1e308, -1e308, 2**63, 10**400]
RANDOM = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-2**70, 2**70))


def text(v) -> str:
    """A value as a user types it (and as TOML writes it): nan, inf, -0.0, 1e+308."""
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    return str(v) if isinstance(v, int) else repr(v)


def accepted(number: inputs.Number, v) -> bool:
    """Whether the declaration takes v written as text(v): an integer option takes integers
    only; a float one any number that is finite as a float and in range."""
    if number.kind == "int":
        return isinstance(v, int) and number.accepts(v)
    try:
        return number.accepts(float(v))
    except OverflowError:
        return False


def values_for(number: inputs.Number) -> list:
    outside, inside = number.edges()
    return SPECIAL + outside + inside


def with_examples(cases, test):
    """Every case with every special value and edge, as explicit examples run each time."""
    for case in cases:
        for value in values_for(case.number):
            test = example(case=case, value=value)(test)
    return test


def run(capsys, args, folder: Path):
    """main(args) in this process, every RuntimeWarning an error; (exit status, stderr)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        code = main([str(a) for a in args])
    err = capsys.readouterr().err
    assert code == 0, err
    assert "Traceback" not in err and not err.strip(), err
    assert not [p for p in folder.rglob(".tmp-*")], "a temporary file was left behind"
    return code


def refused(capsys, args, out: Path, *needles):
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        return fails_cleanly(capsys, args, out, *needles)


def fresh_folder(tmp_path: Path) -> Path:
    import tempfile

    return Path(tempfile.mkdtemp(dir=tmp_path))


def finite_exr(path: Path) -> None:
    channels = images.read_exr_channels(path)
    assert all(np.isfinite(c).all() for c in channels.values())


def positive_zero(x) -> bool:
    return x != 0 or math.copysign(1.0, x) == 1.0


# --- what each command's work was given ------------------------------------------------------------

@pytest.fixture
def seen(monkeypatch):
    """Spies on the commands' work, recording what each was given. The work runs, except where
    one run takes minutes: the window, the walkthrough, bench; of many frames the last alone;
    a built-in map larger than 8^2 texels a face at 8^2; accuracy's per-case picture (a
    matplotlib figure, 30 s at 4 x 8192) is not drawn."""
    record = {}
    real_frames, real_compare, real_load_env = headless.render_frames, compare.render_compare, envmap.load_env

    def render_frames(job, count, gpu=None, cache=True):
        record.update(job=job, count=count)
        if count > 3:
            job, count = replace(job, time=job.time + (count - 1) * headless.FRAME_STEP), 1
        return real_frames(job, count, gpu, cache)

    def render_compare(*args):
        record.update(time=args[3], split=args[5])
        return real_compare(*args)

    def load_env(name, size=64, sanitize=False):
        record.update(face_size=size)
        return real_load_env(name, min(size, 8), sanitize)

    def render_sweep(job, sweep, assignments=(), no_compute=False):
        record.update(job=job, sweep=sweep)
        return [np.zeros((job.size[1], job.size[0], 3), np.uint8)] * len(sweep.values)

    def write_clip(path, frames, fps):
        record.update(fps=fps, frames=len(frames))
        Path(path).write_bytes(b"clip")

    monkeypatch.setattr("lesson_app.clip.render_sweep", render_sweep)
    monkeypatch.setattr("lesson_app.clip.write_clip", write_clip)
    monkeypatch.setattr(headless, "render_frames", render_frames)
    monkeypatch.setattr(compare, "render_compare", render_compare)
    monkeypatch.setattr(envmap, "load_env", load_env)
    monkeypatch.setattr("lesson_app.window.app.run", lambda job, **kw: record.update(job=job, **kw))
    monkeypatch.setattr("lesson_app.walkthrough.run", lambda out, **kw: record.update(kw))
    monkeypatch.setattr("lesson_app.bench.command.run", lambda args: record.update(args=args))
    monkeypatch.setattr("lesson_app.accuracy.pictures.save_case", lambda path, *a, **kw: None)
    return record


# --- the command line ------------------------------------------------------------------------------

class Case:
    """One numeric option of one command; for WIDTHxHEIGHT, the width or the height."""

    def __init__(self, command: str, option: inputs.Option, slot: str = ""):
        self.command, self.option, self.slot, self.number = command, option, slot, option.number

    def __repr__(self):
        return f"{self.command} {self.option.flag}{' ' + self.slot if self.slot else ''}"

    def value_text(self, v) -> str:
        if not self.option.pair:
            return text(v)
        return f"{text(v)}x3" if self.slot == "width" else f"4x{text(v)}"


CLI_CASES = [Case(command, o, slot) for command, options in inputs.COMMANDS.items() for o in options
             for slot in (("width", "height") if o.pair else ("",))]


def cli_args(case: Case, value: str, folder: Path) -> tuple[list, Path]:
    """The command line that gives `value` to the case's option, and the output that a refusal
    must not write."""
    small = ["--scene", "contact", "--size", "16x12", "--set", "shadow_map_size=64"]
    if case.command == "render":
        out = folder / "x.png"
        first = ["--compare", "shadow_map,pcf"] if case.option is inputs.SPLIT else \
            ["--step", "shadow_map", "--exr", folder / "x.exr"]
        args = ["render", *first, *small, "--out", out]
    elif case.command == "reference":
        out = folder / "r.exr"
        args = ["reference", "--step", "shadow_map", *small, "--size", "4x3", "--samples", "1", "--out", out]
    elif case.command == "window":
        out = folder / "nothing"
        args = ["window", "--step", "shadow_map", *small]
    elif case.command == "walkthrough":
        out = folder / "walk"
        args = ["walkthrough", "--scene", "contact", "--size", "16x12", "--out", out]
    elif case.command == "split-env":
        out = folder / "s.json"
        args = ["split-env", "--env", "sky", "--threshold", "0.1", "--size", "4", "--json", out]
    elif case.command == "clip":
        out = folder / "c.gif"
        args = ["clip", "--step", "shadow_map", "--sweep", "orbit=0:90", *small, "--out", out]
    elif case.command == "bench":
        out = folder / "bench"
        args = ["bench", "--quick", "--scene", "contact", "--out", out]
    else:
        out = folder / "acc"
        args = ["accuracy", "--quick", "--scenes", "contact", "--steps", "1", "--size", "8x6",
                "--samples", "1", "--out", out]
    return [*args, case.option.flag, value], out  # the last of an option given twice counts


def check_arrived(case: Case, v, folder: Path, record: dict) -> None:
    """The value reached the command's work as asked (and -0.0 as 0)."""
    o, x = case.option, case.number.normal(v)
    size = ((x, 3) if case.slot == "width" else (4, x)) if o.pair else None
    c = case.command
    if c == "render":
        png = np.asarray(Image.open(folder / "x.png"))
        if o is inputs.SPLIT:
            assert record["split"] == x and positive_zero(record["split"])
            column = int(round(x * 16))
            if 0 < column < 16:
                assert (png[:, column] == 230).all()  # the divider, where the value puts it
            return
        finite_exr(folder / "x.exr")
        job = record["job"]
        if o is inputs.SIZE:
            assert png.shape[:2] == (size[1], size[0]) and job.size == size
        elif o is inputs.TIME:
            assert job.time == x and positive_zero(job.time)
        elif o is inputs.FRAMES:
            assert record["count"] == x
    elif c == "reference":
        header = images.read_exr(folder / "r.exr")[1]  # the reference's record of its frame
        finite_exr(folder / "r.exr")
        if o is inputs.SIZE:
            assert header["lessonApp.size"] == f"{size[0]}x{size[1]}"
        elif o is inputs.TIME:
            assert header["lessonApp.time"] == repr(x)
        else:
            assert header["lessonApp.samples"] == str(x)
    elif c == "window":
        job = record["job"]
        if o is inputs.UI_SCALE:
            assert record["ui_scale"] == x
        else:
            assert (job.size == size) if o.pair else (job.time == x and positive_zero(job.time))
    elif c == "walkthrough":
        assert record["size"] == f"{size[0]}x{size[1]}" if o.pair else \
            (record["time"] == x and positive_zero(record["time"]))
    elif c == "split-env":
        data = json.loads((folder / "s.json").read_text())
        assert data["threshold"] == x if o is inputs.THRESHOLD else record["face_size"] == x
    elif c == "bench":
        assert record["args"].size == f"{size[0]}x{size[1]}"
    elif c == "clip":
        job = record["job"]
        got = {inputs.SIZE: list(job.size), inputs.TIME: job.time, inputs.CLIP_FRAMES: record["frames"],
               inputs.FPS: record["fps"]}[o]
        assert got == (list(size) if o.pair else x)
    else:
        meta = json.loads((folder / "acc" / "results.json").read_text())
        got = {inputs.SIZE: meta["size"], inputs.TIME: meta["time"], inputs.SAMPLES: meta["samples"]}[o]
        assert got == (list(size) if o.pair else x)


@settings(max_examples=40, **SETTINGS)
@given(case=st.sampled_from(CLI_CASES), value=RANDOM)
def _options(capsys, tmp_path, seen, case, value):
    folder = fresh_folder(tmp_path)
    seen.clear()
    args, out = cli_args(case, case.value_text(value), folder)
    if accepted(case.number, value):
        run(capsys, args, folder)
        check_arrived(case, value, folder, seen)
    else:
        line = refused(capsys, args, out, case.option.flag)
        assert case.value_text(value) in line


test_every_numeric_option_of_every_command = with_examples(CLI_CASES, _options)


# --- knobs (--set) -----------------------------------------------------------------------------------

class KnobCase:
    def __init__(self, step, knob):
        self.step, self.knob = step, knob
        self.number = inputs.Number(knob.type, knob.min, knob.max)

    def __repr__(self):
        return f"--set {self.knob.name} ({self.step.id})"

    def accepts(self, v) -> bool:
        if not accepted(self.number, v):
            return False
        k = self.knob
        return not ((k.odd and v % 2 == 0) or (k.pow2 and int(v) & (int(v) - 1)))


def _knob_cases() -> list[KnobCase]:
    cases, named = [], set()
    for step in all_steps():  # each knob under the step that declares it
        for name, knob in step.knobs.items():
            if name not in named and knob.type in ("int", "float"):
                named.add(name)
                cases.append(KnobCase(step, knob))
    return cases


KNOB_CASES = _knob_cases()


@settings(max_examples=20, **SETTINGS)
@given(case=st.sampled_from(KNOB_CASES), value=RANDOM)
def _knobs(capsys, tmp_path, seen, case, value):
    folder = fresh_folder(tmp_path)
    seen.clear()
    name = case.knob.name
    small = ["--set", "shadow_map_size=64"] if "shadow_map_size" in case.step.knobs and name != "shadow_map_size" else []
    out = folder / "x.png"
    args = ["render", "--step", case.step.id, "--scene", "contact", "--size", "16x12", *small,
            "--set", f"{name}={text(value)}", "--out", out, "--exr", folder / "x.exr"]
    if case.accepts(value):
        run(capsys, args, folder)
        finite_exr(folder / "x.exr")
        # -0.0 arrives as 0, as the options' and the scene's numbers do.
        got = seen["job"].knobs[name]
        assert got == case.number.normal(value)
        assert not (isinstance(got, float) and got == 0 and math.copysign(1.0, got) < 0)
    else:
        refused(capsys, args, out, f"--set {name}={text(value)}")


test_every_numeric_knob = with_examples(KNOB_CASES, _knobs)


# --- the declarations cover everything ---------------------------------------------------------------

def test_every_option_of_every_command_is_declared():
    """An option added without a declaration fails here: a number must be in inputs.COMMANDS
    (and take its type from there), anything else in inputs.TEXT."""
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert set(sub.choices) == set(inputs.COMMANDS)
    for command, parser in sub.choices.items():
        numeric = {o.flag: o for o in inputs.COMMANDS[command]}
        for action in parser._actions:
            if action.nargs == 0:  # --help, --quick and the other switches
                continue
            flag = action.option_strings[0] if action.option_strings else action.metavar
            if flag in numeric:
                assert action.type == numeric[flag].parse, (command, flag)
            else:
                assert flag in (*inputs.TEXT, inputs.KNOB_VALUES) and action.type is None, (command, flag)
    assert inputs.FACE_SIZE.number.hi == skies.MAX_SIZE


@pytest.mark.parametrize("where", ["--frames", "--size", "--set kernel", "a scene"])
def test_a_number_of_more_digits_than_python_converts(capsys, tmp_path, where):
    """5,000 digits: int() refuses them with a ValueError of its own, which must not pass for
    an internal error."""
    digits = "9" * 5000
    out = tmp_path / "x.png"
    args = ["render", "--step", "pcf", "--size", "16x12", "--out", out]
    if where == "a scene":
        (tmp_path / "scene.toml").write_text(f'ambient = {digits}\n[[objects]]\nshape = "box"\n')
        args += ["--scene", tmp_path / "scene.toml"]
    else:
        args += {"--frames": ["--frames", digits], "--size": ["--size", f"{digits}x3"],
                 "--set kernel": ["--set", f"kernel={digits}"]}[where]
    refused(capsys, args, out, where.split()[0] if where != "a scene" else "scene.toml")


def test_the_robustness_page_lists_every_input():
    page = (Path(__file__).parent.parent / "docs" / "robustness.md").read_text()
    assert inputs.markdown() in page, "docs/robustness.md: paste lesson_app.inputs.markdown()"


# --- through a subprocess ---------------------------------------------------------------------------

def test_through_a_subprocess(tmp_path):
    """The installed entry point as a user runs it: the values of the report that began this
    (a NaN time drew the robot missing, exit 0), a negative number argparse took for an option,
    and -0.0, which is 0."""
    def lesson_app(*args):
        return subprocess.run([sys.executable, "-m", "lesson_app", *map(str, args)], cwd=tmp_path,
                              capture_output=True, text=True, timeout=120)

    for value, needle in (("nan", "--time nan: must be a number in [-1e6, 1e6] seconds"),
                          ("-1e308", "--time -1e308: must be")):
        proc = lesson_app("render", "--step", "shadow_map", "--time", value, "--out", "o.png")
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and needle in lines[0], proc.stderr
    assert list(tmp_path.iterdir()) == []
    proc = lesson_app("render", "--step", "shadow_map", "--scene", "contact", "--size", "16x12",
                      "--set", "shadow_map_size=64", "--time", "-0.0", "--exr", "o.exr", "--out", "o.png")
    assert proc.returncode == 0 and not proc.stderr, proc.stderr
    finite_exr(tmp_path / "o.exr")
