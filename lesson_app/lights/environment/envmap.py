"""Environment maps: the built-in maps (lights/environment/skies.py) and OpenEXR files (lights/environment/envfile.py),
loaded and written; what a map is, its cube convention and texel geometry, is lights/environment/cube.py's
(its names are also importable from here).

Files (OpenEXR; RGB or RGBA, half or float; alpha is ignored):
- one part, width = 2 x height: a lat-long map, turned into a cube of face size width / 4
  (a little coarser than the map at a face's centre, finer at its corners);
- one part, height = 6 x width: a cube, its faces stacked top to bottom in FACE_ORDER;
- six parts named px, nx, py, ny, pz, nz (or +X, -X, +Y, -Y, +Z, -Z): a cube;
- a path with `{face}` in it: a cube in six files, `{face}` standing for px, nx, py, ny, pz, nz.
A cube is used as it is, never resampled."""

from __future__ import annotations

import numpy as np

from lesson_app.lights.environment import envfile, skies
from lesson_app.lights.environment.cube import (
    BUILTINS,
    EnvMap,
    FACE_FILES,
    FACE_MATRIX,
    FACE_ORDER,
    LUMINANCE,
    PEAK,
    cube_cross,
    direction_to_texel,
    face_directions,
    latlong_directions,
    latlong_solid_angles,
    latlong_to_cube,
    rect_solid_angle,
    texel_directions,
    texel_solid_angles,
    unknown_map,
)


__all__ = ['BUILTINS', 'EnvMap', 'FACE_FILES', 'FACE_MATRIX', 'FACE_ORDER', 'LUMINANCE', 'PEAK',
           'cube_cross', 'direction_to_texel', 'face_directions', 'latlong_directions',
           'latlong_solid_angles', 'latlong_to_cube', 'rect_solid_angle', 'texel_directions',
           'texel_solid_angles', 'unknown_map', 'builtin', 'load_env', 'save_cube_exr',
           'save_latlong_exr']


def builtin(name: str, size: int = 64) -> EnvMap:
    """A map made in code, directly on the cube: 'sky', 'studio', 'white' or 'sun' (skies.py)."""
    return skies.builtin(name, size)


def load_env(name_or_file: str, size: int = 64, sanitize: bool = False) -> EnvMap:
    """A built-in map by name (of face size `size`) or an EXR file (at its own resolution; see
    the module docstring). Bad input is a LessonError naming the file; NaN or Inf texels are one
    unless `sanitize` (then 0, with a warning); negative texels are clamped to 0 with a warning."""
    if name_or_file in BUILTINS:
        return builtin(name_or_file, size)
    return envfile.load(name_or_file, sanitize)


def save_cube_exr(path, env: EnvMap, layout: str = "stacked", half: bool = False) -> None:
    """Write the cube: 'stacked' (one part, faces top to bottom), 'multipart' (six parts named
    px ... nz) or 'six' (six files; the path has `{face}`, which a path alone also selects)."""
    envfile.save_cube(path, env, layout, half)


def save_latlong_exr(path, img: np.ndarray, half: bool = False) -> None:
    """Write an (H, W, 3) lat-long map as an RGB EXR."""
    envfile.save_latlong(path, img, half)
