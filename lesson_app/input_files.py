"""What a file given as input may be, checked before it is read: a regular file that this
process can read. A folder, a device, a named pipe (opening one would wait for a writer that
never comes), a socket, a dangling link, a file without read permission and an empty file each
get one line that says what the path is; a file that changes while it is read (still being
written by another program) gets one too, rather than whatever a half-written file parses to."""

from __future__ import annotations

import os
import stat
from contextlib import contextmanager
from pathlib import Path

from lesson_app.errors import LessonError
from lesson_app.resources import display_path

_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a device (character special file)"),
          (stat.S_ISBLK, "a device (block special file)"), (stat.S_ISFIFO, "a named pipe (FIFO)"),
          (stat.S_ISSOCK, "a socket"))


def kind(mode: int) -> str:
    """What a path that is not a regular file is, in words."""
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def check(path, missing: str = "file not found", empty: str | None = "is empty (0 bytes)") -> os.stat_result:
    """The file's stat, or a LessonError naming it and saying what it is. `missing` and `empty`
    are the caller's words for those two cases (empty=None: an empty file is allowed)."""
    path = Path(path)
    shown = display_path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            raise LessonError(f"{shown}: is a link to '{os.readlink(path)}', which does not exist") from None
        raise LessonError(f"{shown}: {missing}") from None
    except OSError as e:  # a folder on the way without search permission, a loop of links
        raise LessonError(f"{shown}: cannot be read ({e.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        raise LessonError(f"{shown}: is {kind(info.st_mode)}, not a file")
    try:
        # Opening is the honest test of permission (os.access answers for the real user id,
        # and root passes it for every file); O_NONBLOCK: a path swapped for a pipe since the
        # stat above does not hang here.
        os.close(os.open(path, os.O_RDONLY | os.O_NONBLOCK))
    except PermissionError:
        raise LessonError(f"{shown}: cannot be read (permission denied)") from None
    except OSError as e:
        raise LessonError(f"{shown}: cannot be read ({e.strerror})") from None
    if empty is not None and info.st_size == 0:
        raise LessonError(f"{shown}: {empty}")
    return info


def _same(a: os.stat_result, b: os.stat_result) -> bool:
    return (a.st_dev, a.st_ino, a.st_size, a.st_mtime_ns) == (b.st_dev, b.st_ino, b.st_size, b.st_mtime_ns)


def _changed(path: Path) -> LessonError:
    return LessonError(f"{display_path(path)}: changed while it was read (is it still being "
                       "written?); nothing was done")


@contextmanager
def reading(path, missing: str = "file not found", empty: str | None = "is empty (0 bytes)"):
    """Checks the file (see check), runs the body that reads it, and refuses the result if the
    file changed meanwhile; an error the body raised about a file that changed under it is
    that change's doing, and says so."""
    path = Path(path)
    before = check(path, missing, empty)
    try:
        yield path
    except LessonError:
        if not _unchanged(path, before):
            raise _changed(path) from None
        raise
    if not _unchanged(path, before):
        raise _changed(path)


def _unchanged(path: Path, before: os.stat_result) -> bool:
    try:
        return _same(before, os.stat(path))
    except OSError:  # removed or replaced while being read
        return False


def read_bytes(path, missing: str = "file not found", empty: str | None = "is empty (0 bytes)") -> bytes:
    with reading(path, missing, empty):
        return Path(path).read_bytes()
