"""Splits kept on disk between commands: the split is the pre-computation of the environment
steps (lights/environment/split.py), a few seconds for a real map's thousands of texels a face, the same
for every command that renders it. Each is a file in the user's cache folder, named by a hash
of the map's texels (its content, whatever the file is called or where it lies) and the split's
settings (threshold, splitter, face size) and this format's version: a changed file or setting
is another name, and misses. A file that cannot be read back whole (cut short, another
version's) is a miss too, and is written again.

The folder: LESSON_APP_CACHE if set, else the platform's cache folder (XDG_CACHE_HOME or
~/.cache on Linux, ~/Library/Caches on macOS, LOCALAPPDATA on Windows), in lesson_app/splits."""

from __future__ import annotations

import hashlib
import os
import sys
import zipfile
from pathlib import Path

import numpy as np

from lesson_app.errors import LessonError
from lesson_app.images import atomic_write

FORMAT = "split-v1"
_FIELDS = {"face": 1, "rect": 4, "texels": 1, "solid_angle": 1, "direction": 3, "radiance": 3, "energy": 3}


def folder() -> Path:
    """Where the splits are kept (module docstring)."""
    own = os.environ.get("LESSON_APP_CACHE")
    if own:
        return Path(own) / "splits"
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "lesson_app" / "splits"


def key(content: str, face_size: int, threshold: float, splitter: str) -> str:
    """The file's name for a map of this content digest and these settings."""
    text = f"{FORMAT}|{content}|{face_size}|{threshold!r}|{splitter}"
    return hashlib.blake2b(text.encode(), digest_size=16).hexdigest()


def _arrays(prefix: str, lights: list) -> dict:
    return {f"{prefix}_{f}": np.array([np.ravel(getattr(a, f)) for a in lights],
                                      dtype=np.float64).reshape(len(lights), w)
            for f, w in _FIELDS.items()}


def save(name: str, split) -> Path | None:
    """The split written under `name` (atomically: a reader sees the old file or the whole new
    one); None where the folder cannot be written (a read-only home): the split still serves
    this command."""
    target = folder() / f"{name}.npz"
    arrays = dict(format=np.array(FORMAT), face_size=split.face_size, threshold=split.threshold,
                  splitter=np.array(split.splitter), total_energy=split.total_energy,
                  **_arrays("lights", split.lights), **_arrays("dark", split.dark))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(target, lambda tmp: np.savez(tmp, **arrays))
        return target
    except (OSError, LessonError):
        return None


def load(name: str, make_light, make_split):
    """The split kept under `name`, or None: not there, or not readable whole."""
    path = folder() / f"{name}.npz"
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["format"]) != FORMAT:
                return None

            def lights(prefix):
                cols = {f: z[f"{prefix}_{f}"] for f in _FIELDS}
                return [make_light(int(cols["face"][i, 0]), tuple(int(v) for v in cols["rect"][i]),
                                   int(cols["texels"][i, 0]), float(cols["solid_angle"][i, 0]),
                                   cols["direction"][i].copy(), cols["radiance"][i].copy(), cols["energy"][i].copy())
                        for i in range(len(cols["face"]))]
            return make_split(int(z["face_size"]), float(z["threshold"]), str(z["splitter"]),
                              z["total_energy"].copy(), lights("lights"), lights("dark"))
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None
