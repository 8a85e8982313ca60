"""Fuzzing the two loaders a user feeds files to, through the command line: mutated EXR files
(`lesson-app split-env --env`) and mutated scene files (`lesson-app render --scene`). Whatever
the bytes, the command ends with status 0, or with status 2 and one line naming the file; never
an internal error (1), a traceback or a crash.

CI runs a reduced, fixed set of examples. LESSON_APP_FUZZ_SECONDS=600 fuzzes for that long
with fresh random examples, batch after batch.

EXR files are read by a C++ library: each example runs in a forked child, so that a crash in it
is reported as the signal that ended the child rather than ending the test session."""

import os
import struct
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import OpenEXR
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lesson_app.cli import main
from lesson_app.lights.environment.envmap import builtin, save_cube_exr, save_latlong_exr
import scenes

SECONDS = float(os.environ.get("LESSON_APP_FUZZ_SECONDS", "0"))


def fuzz(strategy, check, examples: int) -> None:
    """Run `check` on examples of `strategy`: one fixed batch, or with LESSON_APP_FUZZ_SECONDS
    random batches until the time is spent."""
    deadline = time.monotonic() + SECONDS
    first = True
    while first or time.monotonic() < deadline:
        run = settings(max_examples=examples, deadline=None, database=None, derandomize=SECONDS == 0,
                       suppress_health_check=list(HealthCheck))(given(strategy)(check))
        run()
        first = False


def assert_clean(code: int, err: str, *names: str) -> None:
    """Exit 0 or 2; with 2, the last line of stderr is the one error line, and it names one of
    the files (the fuzzed one, or a file it refers to). Warnings may come before it."""
    lines = err.strip().splitlines()
    assert code in (0, 2), f"exit {code}: {err}"
    assert "Traceback" not in err, err
    if code == 2:
        errors = [line for line in lines if line.startswith("lesson-app: error:")]
        assert len(errors) == 1 and lines[-1] == errors[0], err
        assert any(name in errors[0] for name in names), errors[0]


# --- byte mutations -------------------------------------------------------------------------------

SPECIAL_INTS = (0, 1, -1, 2, 7, 255, 65535, 65536, 2**31 - 1, -2**31, 2**30)


@st.composite
def mutate(draw, seeds):
    """A seed file with 1 to 8 edits: bytes set, 32-bit integers overwritten (sizes, windows,
    offsets, counts), cuts, insertions and deletions."""
    data = bytearray(draw(st.sampled_from(seeds)))
    for _ in range(draw(st.integers(1, 8))):
        op = draw(st.sampled_from(["byte", "int", "cut", "insert", "delete"]))
        pos = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "byte" and data:
            data[pos] = draw(st.integers(0, 255))
        elif op == "int" and len(data) >= 4:
            struct.pack_into("<i", data, min(pos, len(data) - 4), draw(st.sampled_from(SPECIAL_INTS)))
        elif op == "cut":
            del data[pos:]
        elif op == "insert":
            data[pos:pos] = draw(st.binary(min_size=1, max_size=16))
        elif op == "delete":
            del data[pos:pos + draw(st.integers(1, 64))]
    return bytes(data)


# --- EXR --------------------------------------------------------------------------------------------

def _exr_seeds(folder: Path) -> list[bytes]:
    """Small valid maps in each layout and encoding the loader reads."""
    paths = []
    sky = builtin("sky", 4)
    for i, (layout, half) in enumerate((("stacked", False), ("multipart", True))):
        paths.append(folder / f"cube{i}.exr")
        save_cube_exr(paths[-1], sky, layout, half=half)
    paths.append(folder / "latlong.exr")
    save_latlong_exr(paths[-1], np.linspace(0, 2, 8 * 16 * 3, dtype=np.float32).reshape(8, 16, 3), half=True)
    paths.append(folder / "raw.exr")  # uncompressed: mutations reach the pixels as they are
    img = sky.faces.reshape(24, 4, 3)
    OpenEXR.File({"type": OpenEXR.scanlineimage, "compression": OpenEXR.NO_COMPRESSION},
                 {c: img[..., k].copy() for k, c in enumerate("RGB")}).write(str(paths[-1]))
    return [p.read_bytes() for p in paths]


def run_forked(args: list[str]) -> tuple[int, str]:
    """main(args) in a forked child: (exit status, or minus the signal that ended it; stderr)."""
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: nothing of the parent's runs on after this
        try:
            os.close(read)
            sys.stdout = open(os.devnull, "w")
            sys.stderr = os.fdopen(write, "w")
            os.dup2(write, 2)  # the C++ library's own writes, too
            code = main(args)
            sys.stderr.flush()
        except BaseException:  # noqa: BLE001 - anything escaping main is the finding
            import traceback

            traceback.print_exc()
            sys.stderr.flush()
            code = 99
        os._exit(code)
    os.close(write)
    chunks = []
    while chunk := os.read(read, 65536):
        chunks.append(chunk)
    os.close(read)
    _, status = os.waitpid(pid, 0)
    code = os.waitstatus_to_exitcode(status)
    return code, b"".join(chunks).decode(errors="replace")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="each example in a forked child (Linux)")
def test_fuzz_exr_files(tmp_path):
    seeds = _exr_seeds(tmp_path)
    env, out = tmp_path / "fuzzed.exr", tmp_path / "out.json"

    def check(data):
        env.write_bytes(data)
        out.unlink(missing_ok=True)
        code, err = run_forked(["split-env", "--env", str(env), "--threshold", "0.2", "--json", str(out)])
        assert_clean(code, err, "fuzzed.exr")
        assert out.exists() == (code == 0)

    fuzz(mutate(seeds), check, examples=150)


# --- scene files ------------------------------------------------------------------------------------

# Every kind of object and light, animations, the top-level keys: one key a line, for the edits.
SCENE = scenes.scene_text(
    scenes.camera([3.2, 2.6, 3.4], [0.0, 0.3, 0.0], fov=45),
    [scenes.ground(name="ground"),
     scenes.box([0.8, 0.8, 0.8], [0.0, 0.4, 0.0], rotation=[0, 30, 0], scale=1.0, albedo=[0.8, 0.5, 0.3],
                casts_shadows=True),
     {"shape": "mesh", "file": "tri.obj", "animation": {"kind": "spin", "axis": [0, 1, 0], "speed": 30}},
     {"shape": "torus", "major_radius": 1.0, "minor_radius": 0.25,
      "animation": {"kind": "bob", "amplitude": 0.2, "frequency": 0.5}}],
    [scenes.rect_light([-2.0, 3.0, -0.6], 0.8, 17.0, name="key", target=[0.0, 0.4, 0.0]),
     {"type": "spot", "position": [2.0, 4.0, 1.0], "direction": [-0.4, -1.0, -0.2], "cone": 50},
     scenes.directional_light([0.3, -1.0, 0.2], angle=2.0, color=[1.0, 0.9, 0.8])],
    background=[0.05, 0.06, 0.08], ambient=0.1)

# Values a line's own may be replaced by: out of range, of the wrong type, extreme, empty.
NASTY = ("nan", "inf", "-inf", "1e308", "-1e308", "1e-308", "0", "-1", "0.0", "3", "1e9",
         '""', '"x"', '"mesh"', '"robot"', '"environment"', '"point"', "true", "[]", "[0]",
         "[0, 0, 0]", "[1e308, 0, 0]", "[nan, 1, 0]", "[0, -1, 0]", "[1, 2, 3, 4]", '["a", "b", "c"]',
         "{}", '{ kind = "dance" }', '{ kind = "spin", axis = [0, 0, 0] }', "2024-01-01")


@st.composite
def mutate_scene(draw):
    """The scene with 1 to 4 edits: a value replaced by a nasty one, a line dropped or
    repeated, a key misspelt; or the bytes mutated as for EXR (mostly syntax errors)."""
    if draw(st.integers(0, 4)) == 0:
        return draw(mutate([SCENE.encode()]))
    lines = SCENE.splitlines()
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(lines) - 1))
        op = draw(st.sampled_from(["value", "value", "value", "drop", "repeat", "key"]))
        if op == "value" and "=" in lines[i]:
            lines[i] = lines[i].split("=", 1)[0] + "= " + draw(st.sampled_from(NASTY))
        elif op == "drop":
            del lines[i]
        elif op == "repeat":
            lines.insert(i, lines[i])
        elif op == "key" and "=" in lines[i]:
            key, value = lines[i].split("=", 1)
            lines[i] = key.strip()[:-1] + "x =" + value
    return ("\n".join(lines) + "\n").encode()


def test_fuzz_scene_files(tmp_path, capsys):
    (tmp_path / "tri.obj").write_text("v 0 1 0\nv 1 1 0\nv 0 1 1\nf 1 2 3\n")
    scene, out = tmp_path / "fuzzed.toml", tmp_path / "x.png"

    def check(data):
        scene.write_bytes(data)
        out.unlink(missing_ok=True)
        with warnings.catch_warnings():  # a NaN on the way (pyrr normalising 0) is a finding too
            warnings.simplefilter("error", RuntimeWarning)
            code = main(["render", "--step", "shadow_map", "--scene", str(scene), "--size", "16x12",
                         "--set", "shadow_map_size=64", "--out", str(out)])
        assert_clean(code, capsys.readouterr().err, "fuzzed.toml", str(tmp_path))
        assert out.exists() == (code == 0)

    fuzz(mutate_scene(), check, examples=60)
