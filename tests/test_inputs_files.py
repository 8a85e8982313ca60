"""Every file that enters, as every kind of path that is not a readable file: a folder, a
device, a named pipe, a dangling link, a file without read permission, an empty file and a file
that changes while it is read, given as a scene (`--scene`), an environment map (`--env`, to
`render` and to `split-env`), a mesh (a scene's `file`) and a reference (`--against-reference`).
Each ends with exit 2 and one line naming the file and saying what it is, with nothing written;
an output path that is a pipe or a device is refused before any work, and left as it was.

Permission as root: root opens every file whatever its mode, so where chmod 0 does not stop this
process from opening the file, os.open is made to answer for it as the kernel answers any other
user (PermissionError, EACCES); the check opens the file to learn whether it can, rather than
asking os.access, which answers for the real user id and says yes to root.

A file that changes while it is read: the library call that reads it (Path.read_bytes for TOML,
OpenEXR.File, trimesh.load) first appends to the file, as a program still writing it would."""

import errno
import os
import stat
import threading
from pathlib import Path

import numpy as np
import OpenEXR
import pytest
import trimesh

from lesson_app import images
from lesson_app.cli import main
from lesson_app.errors import LessonError
from lesson_app.lights.environment.envmap import save_latlong_exr
from test_bad_input import SCENE  # a plane and a mesh from a file, one directional light
from test_bad_input_catalogue import fails_cleanly

pytestmark = pytest.mark.skipif(not Path("/dev/null").exists() or not hasattr(os, "mkfifo"),
                                reason="POSIX: a device at /dev/null, named pipes")

TETRAHEDRON = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
SMALL = ["--size", "16x12", "--set", "shadow_map_size=64"]


def _same(a, b) -> bool:
    return os.path.realpath(a) == os.path.realpath(b)


# --- how each kind of file is given ---------------------------------------------------------------

def _write_valid(kind: str, path: Path) -> None:
    if kind == "scene":
        path.write_text(SCENE.format(mesh=path.parent / "tetra.obj"))
        (path.parent / "tetra.obj").write_text(TETRAHEDRON)
    elif kind == "mesh":
        path.write_text(TETRAHEDRON)
    else:  # an environment map, or a reference: any readable EXR reaches the read
        save_latlong_exr(path, np.ones((8, 16, 3), np.float32))


def _command(kind: str, path: Path, folder: Path) -> tuple[list, Path]:
    out = folder / "x.png"
    if kind == "scene":
        return ["render", "--step", "shadow_map", "--scene", path, *SMALL, "--out", out], out
    if kind == "env":
        return ["render", "--step", "env_split", "--env", path, "--size", "16x12", "--out", out], out
    if kind == "split-env":
        out = folder / "s.json"
        return ["split-env", "--env", path, "--threshold", "0.1", "--json", out], out
    if kind == "mesh":
        scene = folder.parent / "in" / "uses_mesh.toml"
        scene.write_text(SCENE.format(mesh=path))
        return ["render", "--step", "shadow_map", "--scene", scene, *SMALL, "--out", out], out
    return ["render", "--step", "shadow_map", "--scene", "contact", *SMALL,
            "--against-reference", path, "--out", out], out


NAMES = {"scene": "scene.toml", "env": "map.exr", "split-env": "map.exr", "mesh": "tetra.obj",
         "reference": "ref.exr"}
READERS = {"scene": (Path, "read_bytes"), "env": (OpenEXR, "File"), "split-env": (OpenEXR, "File"),
           "mesh": (trimesh, "load"), "reference": (OpenEXR, "File")}


def _unreadable(monkeypatch, path: Path) -> None:
    path.chmod(0)
    try:
        os.close(os.open(path, os.O_RDONLY))
    except PermissionError:
        return  # not root: the mode is enough
    real = os.open

    def refusing(p, flags, *args, **kw):
        if _same(p, path):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(p))
        return real(p, flags, *args, **kw)

    monkeypatch.setattr(os, "open", refusing)


def _changing(monkeypatch, kind: str, path: Path) -> None:
    owner, name = READERS[kind]
    real = getattr(owner, name)

    def reading(first, *args, **kw):
        if isinstance(first, (str, os.PathLike)) and _same(first, path):
            with open(path, "ab") as f:  # another program still writing the file
                f.write(b"\n# more\n")
        return real(first, *args, **kw)

    monkeypatch.setattr(owner, name, reading)


def _make(case: str, kind: str, folder: Path, monkeypatch) -> Path:
    """The path of the case, made: what it is, and the file's name an error must say."""
    if case == "device":
        return Path("/dev/null")
    path = folder / NAMES[kind]
    if case == "folder":
        path.mkdir()
    elif case == "fifo":
        os.mkfifo(path)
    elif case == "dangling link":
        path.symlink_to(folder / "gone.bin")
    elif case == "empty":
        path.write_bytes(b"")
    else:
        _write_valid(kind, path)
        if case == "unreadable":
            _unreadable(monkeypatch, path)
        elif case == "changing":
            _changing(monkeypatch, kind, path)
    return path


CASES = {"folder": "is a folder", "device": "is a device", "fifo": "is a named pipe",
         "dangling link": "which does not exist", "unreadable": "permission denied",
         "empty": "empty", "changing": "changed while it was read"}


class _unblock:
    """Should a pipe be opened for reading after all, a writer comes after a while and closes:
    the reader gets an empty file and the test a wrong line, rather than waiting for ever."""

    def __init__(self, path: Path):
        self.path, self.timer = path, threading.Timer(20.0, self._open)

    def _open(self):
        try:
            os.close(os.open(self.path, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:  # no reader: nobody waits
            pass

    def __enter__(self):
        if stat.S_ISFIFO(os.lstat(self.path).st_mode):
            self.timer.start()

    def __exit__(self, *exc):
        self.timer.cancel()


@pytest.mark.parametrize("kind", list(NAMES))
@pytest.mark.parametrize("case", list(CASES))
def test_a_path_that_is_not_a_readable_file(capsys, tmp_path, monkeypatch, kind, case):
    inputs, out = tmp_path / "in", tmp_path / "out"
    inputs.mkdir()
    out.mkdir()
    path = _make(case, kind, inputs, monkeypatch)
    args, target = _command(kind, path, out)
    with _unblock(path):
        line = fails_cleanly(capsys, args, target, CASES[case])
    assert f"{path.name}:" in line, line


def test_an_input_that_is_fine_passes_the_checks(capsys, tmp_path):
    """The same scene, mesh and map, readable and whole, render: the checks refuse only what
    they say."""
    _write_valid("scene", tmp_path / "scene.toml")
    _write_valid("env", tmp_path / "map.exr")
    out = tmp_path / "x.png"
    assert main(["render", "--step", "shadow_map", "--scene", str(tmp_path / "scene.toml"), *SMALL,
                 "--out", str(out)]) == 0
    assert main(["render", "--step", "env_split", "--env", str(tmp_path / "map.exr"), "--size", "16x12",
                 "--out", str(out)]) == 0
    assert capsys.readouterr().err == ""


# --- outputs ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("flag", ["--out", "--exr", "--json", "--png"])
def test_an_output_that_is_a_pipe_is_refused_and_left_alone(capsys, tmp_path, flag):
    """Refused before any work: nothing else is written either (reference's EXR beside its
    --png, say)."""
    fifo = tmp_path / "pipe.out"
    os.mkfifo(fifo)
    if flag == "--json":
        args = ["split-env", "--env", "sky", "--threshold", "0.1", "--json", fifo]
    elif flag == "--png":
        args = ["reference", "--step", "shadow_map", "--scene", "contact", *SMALL, "--samples", "1",
                "--out", tmp_path / "x.png", "--png", fifo]
    else:
        args = ["render", "--step", "shadow_map", "--scene", "contact", *SMALL, "--out",
                fifo if flag == "--out" else tmp_path / "x.png", *(["--exr", fifo] if flag == "--exr" else [])]
    line = fails_cleanly(capsys, args, tmp_path / "x.png", "pipe.out", "is a named pipe")
    assert "give a file name" in line
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_an_output_that_is_a_device_is_refused_and_left_alone(capsys, tmp_path):
    """--out /dev/null: the picture is not renamed over the device (which root could do)."""
    with pytest.raises(LessonError, match="is a device"):  # first, so that a failure breaks nothing
        images.check_writable(Path("/dev/null"))
    fails_cleanly(capsys, ["render", "--step", "shadow_map", "--scene", "contact", *SMALL, "--out",
                           "/dev/null"], tmp_path / "x.png", "/dev/null", "is a device")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
