"""What the two environment figures (slides 2.2 and 2.6) share: the cube map unfolded as
envmap.cube_cross shows it (seen from inside, y up), one texel per pixel and tone-mapped as
`lesson-app split-env` pictures it (split_picture's exposure and Reinhard curve), and a split's
rectangles drawn on it as outlines. The outlines are drawn as vector rectangles, not as pixels,
so that they stay one line wide whatever the figure's resolution, even with a thousand lights."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from matplotlib.patches import Rectangle

from lesson_app.lights.environment.envmap import cube_cross
from lesson_app.lights.environment.split_picture import exposure_for, tonemap


@lru_cache(maxsize=4)
def _texel_ids(n: int) -> np.ndarray:
    """(3n, 4n): which texel, f n^2 + row n + col, each pixel of the cross shows (-1 outside).
    A read-only table; cube_cross maps every tile one to one onto its face."""
    ids = cube_cross(np.arange(6 * n * n).reshape(6, n, n), fill=-1)
    ids.flags.writeable = False
    return ids


def face_tile(face: int, n: int) -> tuple[slice, slice]:
    """(rows, cols) of face's tile in the cross."""
    rows, cols = np.nonzero(_texel_ids(n) // (n * n) == face)
    return slice(rows.min(), rows.max() + 1), slice(cols.min(), cols.max() + 1)


def rect_in_cross(face: int, rect, n: int) -> tuple[int, int, int, int]:
    """A face's rectangle (x0, y0, x1, y1), x the column, ends exclusive, as the rectangle of
    cross pixels it lands on, in the same form. A tile is its face turned or mirrored, so a
    rectangle stays a rectangle."""
    x0, y0, x1, y1 = rect
    ids = _texel_ids(n)
    f, rc = np.divmod(ids, n * n)
    r, c = np.divmod(rc, n)
    inside = (ids >= 0) & (f == face) & (r >= y0) & (r < y1) & (c >= x0) & (c < x1)
    rows, cols = np.nonzero(inside)
    return int(cols.min()), int(rows.min()), int(cols.max() + 1), int(rows.max() + 1)


def lights_radiance(lights, n: int) -> np.ndarray:
    """(6, n, n, 3): every texel given the radiance of the split's light that covers it (the
    split's approximation of the map), black where none of `lights` does."""
    out = np.zeros((6, n, n, 3))
    for light in lights:
        x0, y0, x1, y1 = light.rect
        out[light.face, y0:y1, x0:x1] = light.radiance
    return out


def shown(env, per_texel: np.ndarray) -> np.ndarray:
    """(3n, 4n, 3) uint8: per-texel radiance of the map's cube as the cross, tone-mapped with
    the map's own exposure (so that the map and its lights compare)."""
    return cube_cross(tonemap(per_texel, exposure_for(env)), fill=64)


def outline(ax, rects, offset=(0, 0), **style) -> list:
    """Rectangles (x0, y0, x1, y1) in pixels of the picture on ax, shifted by -offset
    (col, row), as outlines on the texels' edges."""
    ox, oy = offset
    patches = []
    for x0, y0, x1, y1 in rects:
        p = Rectangle((x0 - ox - 0.5, y0 - oy - 0.5), x1 - x0, y1 - y0, fill=False, **style)
        ax.add_patch(p)
        patches.append(p)
    return patches
