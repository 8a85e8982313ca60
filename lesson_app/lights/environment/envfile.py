"""Environment maps as OpenEXR files: reading (with every way a file can be wrong turned into one
line that names it) and writing. The layouts and conventions are envmap.py's docstring.

What a real HDR file may carry, and what becomes of it:
- NaN or Inf texels: an error giving their count, or with `sanitize` 0 and a warning line;
- tiny negative texels (lossy EXR compression leaves values near -1e-3): clamped to 0, with one
  warning line giving their count and the most negative value. Radiance is never negative,
  and the split's energies must not be."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import OpenEXR

from lesson_app import input_files
from lesson_app.errors import LessonError, warn
from lesson_app.images import atomic_write, check_writable, quiet_stderr
from lesson_app.lights.environment.cube import BUILTINS, FACE_FILES, FACE_ORDER, EnvMap, latlong_to_cube, unknown_map
from lesson_app.resources import display_path

_FACE_NAMES = {name.lower(): i for names in (FACE_FILES, FACE_ORDER) for i, name in enumerate(names)}


# --- reading ----------------------------------------------------------------------------------

def check_source(name_or_file: str) -> None:
    """What `--env` names, checked without reading a texel: a built-in map, or EXR files that
    are there and are regular, readable, non-empty files."""
    text = str(name_or_file)
    if text in BUILTINS:
        return
    paths = [text.replace("{face}", face) for face in FACE_FILES] if "{face}" in text else [text]
    for path in paths:
        _check_path(path, text)


def _check_path(text: str, pattern: str) -> None:
    path = Path(text)
    if not os.path.lexists(path) and pattern == text and not (path.suffix or "/" in text or "\\" in text):
        raise unknown_map(text)  # a word, not a path: a misspelt built-in
    face = f" (face of {pattern})" if pattern != text else ""
    input_files.check(path, missing=f"file not found{face}",
                      empty=f"not a readable EXR file (empty: 0 bytes){face}")


def load(name_or_file: str, sanitize: bool = False) -> EnvMap:
    text = str(name_or_file)
    if "{face}" in text:
        faces = _six_files(text)
        return EnvMap(_clean(np.stack(faces), text, sanitize), text)
    path = Path(text)
    _check_path(text, text)
    where = display_path(path)
    parts = read_parts(path)
    if len(parts) == 1:
        return env_from_image(parts[0][1], text, sanitize, where)
    if len(parts) == 6:
        faces = [None] * 6
        for name, img in parts:
            i = _FACE_NAMES.get(name.lower())
            if i is None or faces[i] is not None:
                got = ", ".join(p[0] for p in parts)
                raise LessonError(f"{where}: six parts named {got}: a multipart cube names its "
                                  f"parts {', '.join(FACE_FILES)} (or {', '.join(FACE_ORDER)})")
            faces[i] = img
        _check_faces(faces, [f"{where}: part {n}" for n in FACE_FILES], where)
        return EnvMap(_clean(np.stack(faces), where, sanitize), text)
    raise LessonError(f"{where}: {len(parts)} parts: an environment map has one (a lat-long map "
                      "or a stacked cube) or six (a cube's faces)")


def env_from_image(img: np.ndarray, name: str, sanitize: bool = False, where: str | None = None) -> EnvMap:
    """One (H, W, 3) image: a lat-long map (W = 2 H) or a stacked cube (H = 6 W)."""
    where = where or name
    img = np.asarray(img, dtype=np.float32)
    h, w = img.shape[:2]
    if h == 0 or w == 0:
        raise LessonError(f"{where}: the image is {w} x {h}: empty")
    if h == 6 * w:
        return EnvMap(_clean(img.reshape(6, w, w, 3), where, sanitize), name)
    if w == 2 * h:
        return EnvMap(latlong_to_cube(_clean(img, where, sanitize), max(1, w // 4)), name)
    raise LessonError(f"{where}: {w} x {h} is neither a lat-long map (width = 2 x height) "
                      "nor a stacked cube map (height = 6 x width)")


def read_parts(path: Path) -> list[tuple[str, np.ndarray]]:
    """[(part name, (H, W, 3) float32 RGB)] of every part of an EXR file."""
    where = display_path(path)
    # The pixels are read inside: a file still being written is refused, not half-read.
    with input_files.reading(path, empty="not a readable EXR file (empty: 0 bytes)"):
        with quiet_stderr():  # the library's own complaints stay off the user's terminal
            try:
                f = OpenEXR.File(str(path), separate_channels=True)  # R, G, B may differ in type
                parts = list(f.parts)
            except Exception as e:
                reason = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
                raise LessonError(f"{where}: not a readable EXR file ({reason})") from None
        if not parts:  # OpenEXR 3.5 returns no parts, rather than raising, for a truncated file
            raise LessonError(f"{where}: not a readable EXR file (truncated or corrupt)")
        out = []
        for i, part in enumerate(parts):
            name = part.name() or f"part {i}"
            channels = part.channels
            missing = [c for c in "RGB" if c not in channels]
            if missing:
                found = ", ".join(sorted(channels)) or "none"
                label = f"{where}" if len(parts) == 1 else f"{where}: part {name}"
                raise LessonError(f"{label}: no channel {', '.join(missing)} (an environment map "
                                  f"needs R, G, B; found {found})")
            rgb = np.stack([np.asarray(channels[c].pixels, dtype=np.float32) for c in "RGB"], -1)
            out.append((name, rgb))
    return out


def _six_files(pattern: str) -> list[np.ndarray]:
    faces, labels = [], []
    for face in FACE_FILES:
        path = Path(pattern.replace("{face}", face))
        _check_path(str(path), pattern)
        parts = read_parts(path)
        if len(parts) != 1:
            raise LessonError(f"{display_path(path)}: {len(parts)} parts: a cube face file has one")
        faces.append(parts[0][1])
        labels.append(display_path(path))
    _check_faces(faces, labels, pattern)
    return faces


def _check_faces(faces: list[np.ndarray], labels: list[str], where: str) -> None:
    for img, label in zip(faces, labels):
        h, w = img.shape[:2]
        if h == 0 or w == 0:
            raise LessonError(f"{label}: the face is {w} x {h}: empty")
        if h != w:
            raise LessonError(f"{label}: the face is {w} x {h}: cube faces are square")
    sizes = {img.shape[0] for img in faces}
    if len(sizes) > 1:
        listing = ", ".join(f"{name} {img.shape[1]} x {img.shape[0]}" for name, img in zip(FACE_FILES, faces))
        raise LessonError(f"{where}: the cube's faces differ in size ({listing})")


def _clean(img: np.ndarray, where: str, sanitize: bool) -> np.ndarray:
    """NaN and Inf: an error, or 0 with `sanitize`; negative texels: 0, with a warning."""
    bad = ~np.isfinite(img).all(axis=-1)
    count = int(bad.sum())
    if count:
        if not sanitize:
            raise LessonError(f"{where}: {count} texel{'s are' if count != 1 else ' is'} NaN or Inf "
                              "(--sanitize replaces them with 0)")
        img = np.where(bad[..., None], 0.0, img).astype(np.float32)  # the whole texel: it is broken
        warn(f"{where}: replaced {count} NaN or Inf texel{'s' * (count != 1)} with 0")
    negative = (img < 0).any(axis=-1)
    count = int(negative.sum())
    if count:
        lowest = float(img.min())
        img = np.maximum(img, 0.0)
        warn(f"{where}: clamped {count} negative texel{'s' * (count != 1)} to 0 "
             f"(most negative {lowest:.3g})")
    return img


# --- writing ----------------------------------------------------------------------------------

def _exr(img: np.ndarray, kind, half: bool) -> tuple[dict, dict]:
    """(header, channels) of the image's R, G, B, half or float, tagged as an environment map."""
    dtype = np.float16 if half else np.float32
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage, "envmap": kind}
    return header, {c: np.ascontiguousarray(img[..., k], dtype=dtype) for k, c in enumerate("RGB")}


def _write(path: Path, make) -> None:
    atomic_write(Path(path), lambda tmp: make().write(tmp))


def save_cube(path, env: EnvMap, layout: str = "stacked", half: bool = False) -> None:
    layouts = ("stacked", "multipart", "six")
    six = "{face}" in str(path)
    if six and layout == "stacked":
        layout = "six"
    if layout not in layouts:
        raise LessonError(f"cube layout '{layout}': one of {', '.join(layouts)}")
    if (layout == "six") != six:
        raise LessonError(f"{path}: six files need '{{face}}' in the path, and only they do")
    faces, cube = env.faces, OpenEXR.ENVMAP_CUBE
    if layout == "stacked":
        _write(path, lambda: OpenEXR.File(*_exr(faces.reshape(6 * env.size, env.size, 3), cube, half)))
    elif layout == "multipart":
        _write(path, lambda: OpenEXR.File([OpenEXR.Part(*_exr(faces[i], cube, half), name=FACE_FILES[i])
                                           for i in range(6)]))
    else:
        paths = [Path(str(path).replace("{face}", face)) for face in FACE_FILES]
        for p in paths:  # every folder first, so that a bad one writes none of the six
            check_writable(p)
        for i, p in enumerate(paths):
            _write(p, lambda i=i: OpenEXR.File(*_exr(faces[i], cube, half)))


def save_latlong(path, img: np.ndarray, half: bool = False) -> None:
    """An (H, W, 3) image as an RGB EXR (a loadable lat-long map has W = 2 H; any size is
    written, so that a test can write what the loader must refuse)."""
    img = np.asarray(img, dtype=np.float32)
    if img.ndim != 3 or img.shape[2] < 3:
        raise ValueError(f"an image is (H, W, 3), not {img.shape}")
    _write(path, lambda: OpenEXR.File(*_exr(img, OpenEXR.ENVMAP_LATLONG, half)))
