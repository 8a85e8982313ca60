"""The bad-input catalogue (docs/robustness.md, "Bad input"), end to end through the command line: each case
exits with status 2 and one line on stderr naming the file or option and what is wrong, with no
traceback, and writes nothing at (or beside) the output path. tests/test_bad_input.py holds the
first cases; this module the rest: EXR files, meshes, scene files, shaders and options."""

import os
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest

from lesson_app import headless, resources
from lesson_app.cli import main
from lesson_app.gpu.shaders import ShaderLoader
from lesson_app.lights.environment.envmap import FACE_FILES, builtin, save_cube_exr, save_latlong_exr
from lesson_app.scene import meshes
from test_bad_input import SCENE
from test_envmap import _rgb, _write


def fails_cleanly(capsys, args, out: Path, *needles):
    """Run the CLI in this process; exit 2, one line holding every needle, nothing written."""
    folder = out.parent
    before = set(folder.iterdir()) if folder.is_dir() else set()
    code = main([str(a) for a in args])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in lines[0], lines[0]
    assert not out.exists()
    if folder.is_dir():  # no temporary file left behind either
        assert set(folder.iterdir()) == before
    return lines[0]


# --- environment maps (EXR) --------------------------------------------------------------------

def _render_env(tmp_path, env):
    out = tmp_path / "out" / "x.png"
    out.parent.mkdir(exist_ok=True)
    return ["render", "--step", "env_split", "--env", env, "--size", "32x24", "--out", out], out


def _zero_by_zero(path: Path) -> None:
    """A valid 1 x 1 EXR whose data and display windows are rewritten to be empty."""
    _write(path, _rgb(1, 1))
    data = bytearray(path.read_bytes())
    for attr in (b"dataWindow\0box2i\0", b"displayWindow\0box2i\0"):
        i = data.index(attr) + len(attr) + 4
        data[i:i + 16] = struct.pack("<4i", 0, 0, -1, -1)
    path.write_bytes(bytes(data))


def _unequal_faces(path: Path) -> None:
    _write(path, None, [(name, _rgb(4, 4) if name == "py" else _rgb(8, 8)) for name in FACE_FILES])


def _make_exr(kind: str, path: Path) -> None:
    if kind in ("truncated", "garbage", "empty"):
        save_cube_exr(path, builtin("sky", 8))
        data = path.read_bytes()
        path.write_bytes({"truncated": data[:len(data) // 2],
                          "garbage": np.random.default_rng(1).bytes(2000), "empty": b""}[kind])
    elif kind == "missing channels":
        _write(path, {"Y": np.ones((8, 16), np.float32)})
    elif kind == "unequal cube faces":
        _unequal_faces(path)
    elif kind == "0 x 0":
        _zero_by_zero(path)
    elif kind == "NaN texels":
        img = np.ones((8, 16, 3), np.float32)
        img[2, 3, 1] = np.nan
        save_latlong_exr(path, img)
    elif kind == "wrong shape":
        _write(path, _rgb(10, 30))


EXR_CASES = [
    ("truncated", ["truncated or corrupt"]),
    ("garbage", ["not a readable EXR"]),
    ("empty", ["not a readable EXR"]),
    ("missing channels", ["no channel R, G, B", "found Y"]),
    ("unequal cube faces", ["differ in size", "py 4 x 4"]),
    ("0 x 0", ["not a readable EXR"]),
    ("NaN texels", ["1 texel is NaN or Inf", "--sanitize"]),
    ("wrong shape", ["30 x 10", "neither a lat-long map"]),
]


@pytest.mark.parametrize("kind, needles", EXR_CASES, ids=[c[0] for c in EXR_CASES])
def test_bad_exr_through_render(capsys, tmp_path, kind, needles):
    env = tmp_path / "map.exr"
    _make_exr(kind, env)
    args, out = _render_env(tmp_path, env)
    fails_cleanly(capsys, args, out, "map.exr", *needles)


def test_bad_exr_through_split_env(capsys, tmp_path):
    env = tmp_path / "faces.exr"
    _unequal_faces(env)
    out = tmp_path / "out.json"
    fails_cleanly(capsys, ["split-env", "--env", env, "--threshold", "0.1", "--json", out], out,
                  "faces.exr", "differ in size")


def test_missing_exr_file(capsys, tmp_path):
    args, out = _render_env(tmp_path, tmp_path / "nowhere.exr")
    fails_cleanly(capsys, args, out, "nowhere.exr", "file not found")


# --- meshes ---------------------------------------------------------------------------------------

def _mesh_scene(tmp_path, name: str, content: bytes | str | None = None) -> Path:
    if content is not None:
        path = tmp_path / name
        path.write_bytes(content.encode() if isinstance(content, str) else content)
    scene = tmp_path / "scene.toml"
    scene.write_text(SCENE.format(mesh=name))
    return scene


def _render_scene(scene, tmp_path, *extra):
    out = tmp_path / "x.png"
    return ["render", "--step", "shadow_map", "--scene", scene, "--size", "32x24", "--out", out, *extra], out


@pytest.mark.parametrize("name, content, needles", [
    ("empty.obj", "", ["empty.obj", "no faces"]),
    ("lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\n", ["lines.obj", "no faces"]),
    ("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\nf 1 1 1\n", ["flat.obj", "every triangle is degenerate"]),
], ids=["empty", "lines only", "only degenerate triangles"])
def test_meshes_without_triangles(capsys, tmp_path, name, content, needles):
    args, out = _render_scene(_mesh_scene(tmp_path, name, content), tmp_path)
    fails_cleanly(capsys, args, out, *needles)


def _ply_of(faces: int) -> bytes:
    """A binary PLY of one triangle repeated `faces` times (13 bytes a face: cheap to write)."""
    header = ("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
              "property float y\nproperty float z\nelement face {}\n"
              "property list uchar int vertex_indices\nend_header\n").format(faces).encode()
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "<f4").tobytes()
    face = np.zeros(faces, dtype=[("n", "u1"), ("i", "<i4", 3)])
    face["n"], face["i"] = 3, [0, 1, 2]
    return header + vertices + face.tobytes()


def test_absurdly_large_mesh_is_refused_at_the_bound(capsys, tmp_path):
    scene = _mesh_scene(tmp_path, "huge.ply", _ply_of(meshes.MAX_TRIANGLES + 1))
    args, out = _render_scene(scene, tmp_path)
    fails_cleanly(capsys, args, out, "huge.ply", "2,000,001 triangles", "2,000,000")


def test_a_large_mesh_below_the_bound_renders_with_one_warning(capsys, tmp_path, monkeypatch):
    """Between the warning and the bound: drawn, and one line says it will be slow. The warning
    level is lowered here so that the mesh can stay small (the mechanism, not the cost)."""
    monkeypatch.setattr(meshes, "WARN_TRIANGLES", 1000)
    scene = _mesh_scene(tmp_path, "large.ply", _ply_of(1001))
    args, out = _render_scene(scene, tmp_path)
    assert main([str(a) for a in args]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "warning" in err[0] and "large.ply" in err[0] and "1,001 triangles" in err[0]
    assert out.exists()


# --- scene files -----------------------------------------------------------------------------------

@pytest.mark.parametrize("content, needles", [
    ('[camera]\nfov = 500\n[[objects]]\nshape = "box"\n', ["scene.toml", "'fov' must be in [1, 170]", "500"]),
    ('[[objects]]\nshape = "box"\nalbedo = [2, 0.5, 0.5]\n', ["objects[0]", "'albedo' must be in [0, 1]"]),
    (b"\xff\xfe\x00garbage\x81", ["scene.toml", "cannot read"]),
    ('ambient = 1e308\n[[objects]]\nshape = "box"\n', ["scene.toml", "'ambient' must be a number in [-1e6, 1e6]"]),
    ('[[objects]]\nshape = "torus"\nminor_radius = 1e-300\n', ["objects[0]", "no faces"]),
    ('[[objects]]\nshape = "box"\n[[lights]]\ntype = "point"\nposition = [0, 0.1, 0]\n',
     ["scene.toml: lights[0]", "inside the scene's bounds"]),
    ('[camera]\nposition = [0, 5, 0]\nup = [0, 1, 0]\n[[objects]]\nshape = "box"\n',
     ["[camera]", "'up' must not be zero or along the line of sight"]),
], ids=["out-of-range fov", "out-of-range albedo", "not text", "huge number", "too thin to draw",
        "point light inside the scene", "camera up along the view"])
def test_bad_scene_values(capsys, tmp_path, content, needles):
    scene = tmp_path / "scene.toml"
    scene.write_bytes(content.encode() if isinstance(content, str) else content)
    args, out = _render_scene(scene, tmp_path)
    fails_cleanly(capsys, args, out, *needles)


def test_missing_scene_file(capsys, tmp_path):
    args, out = _render_scene(tmp_path / "gone.toml", tmp_path)
    fails_cleanly(capsys, args, out, "gone.toml", "file not found")


# --- shaders: a student's copy of glsl/ ------------------------------------------------------------

@pytest.fixture
def student_glsl(tmp_path, monkeypatch):
    """A copy of glsl/ that this process's shared context compiles from (LESSON_APP_GLSL does
    the same for a new process; the shared context has read the variable already)."""
    copy = tmp_path / "glsl"
    shutil.copytree(resources.glsl_dir(), copy)
    monkeypatch.setattr(headless.shared_gpu(), "shaders", ShaderLoader(copy))
    return copy


def _include_in_pcf(glsl: Path, include: str) -> Path:
    frag = glsl / "02_pcf" / "visibility.frag"
    lines = frag.read_text().splitlines()
    lines.insert(1, f'#include "{include}"')
    frag.write_text("\n".join(lines) + "\n")
    return frag


def test_glsl_missing_include(capsys, tmp_path, student_glsl):
    _include_in_pcf(student_glsl, "common/nope.glsl")
    out = tmp_path / "x.png"
    fails_cleanly(capsys, ["render", "--step", "pcf", "--size", "32x24", "--out", out], out,
                  "02_pcf/visibility.frag:2:", "nope.glsl", "not found")


def test_glsl_include_cycle(capsys, tmp_path, student_glsl):
    (student_glsl / "common" / "loop_a.glsl").write_text('#include "common/loop_b.glsl"\n')
    (student_glsl / "common" / "loop_b.glsl").write_text('// b\n#include "common/loop_a.glsl"\n')
    _include_in_pcf(student_glsl, "common/loop_a.glsl")
    out = tmp_path / "x.png"
    fails_cleanly(capsys, ["render", "--step", "pcf", "--size", "32x24", "--out", out], out,
                  "loop_b.glsl:2: include cycle", "loop_a.glsl -> ")


# --- options ---------------------------------------------------------------------------------------

def _unwritable_folder(tmp_path) -> Path:
    """A folder this process may not write in: read-only for its owner, or, where the tests
    run as root (who writes anywhere), /proc/self, where nobody creates files."""
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o555)
    return folder if not os.access(folder, os.W_OK) else Path("/proc/self")


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="Linux: /proc for root")
def test_output_folder_not_writable(capsys, tmp_path):
    out = _unwritable_folder(tmp_path) / "x.png"
    try:
        fails_cleanly(capsys, ["render", "--step", "pcf", "--size", "32x24", "--out", out], out,
                      "x.png", "is not writable")
    finally:
        (tmp_path / "locked").chmod(0o755)


@pytest.mark.parametrize("args, needles", [
    (["render", "--step", "pcf", "--size", "big"], ["--size big", "WIDTHxHEIGHT"]),
    (["render", "--step", "pcf", "--size", "9000x10"], ["--size 9000x10", "[1, 8192]"]),
    (["render", "--step", "pcf", "--frames", "0"], ["--frames 0", "[1, 10000]"]),
    (["render", "--compare", "pcf,nope"], ["unknown step 'nope'"]),
    (["render", "--step", "pcf", "--against-reference", "{tmp}/ref.exr"], ["ref.exr", "file not found"]),
    (["render", "--step", "env_split", "--set", "threshold=2"], ["threshold=2", "out of range"]),
    (["rendr", "--step", "pcf"], ["invalid choice: 'rendr'"]),
], ids=["size not WxH", "size too large", "no frames", "compare unknown step", "missing reference",
        "knob out of range", "unknown command"])
def test_bad_options(capsys, tmp_path, args, needles):
    out = tmp_path / "x.png"
    args = [a.replace("{tmp}", str(tmp_path)) for a in args] + ["--out", out]
    fails_cleanly(capsys, args, out, *needles)


def test_reference_with_no_samples(capsys, tmp_path):
    out = tmp_path / "ref.exr"
    fails_cleanly(capsys, ["reference", "--step", "pcf", "--samples", "0", "--out", out], out,
                  "--samples 0")


def test_output_path_is_a_folder(capsys, tmp_path):
    out = tmp_path / "pictures"
    out.mkdir()
    code = main(["render", "--step", "pcf", "--size", "32x24", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "pictures" in err[0] and "is a folder" in err[0], err
    assert list(out.iterdir()) == [] and sorted(p.name for p in tmp_path.iterdir()) == ["pictures"]
