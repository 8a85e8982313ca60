"""The split as a picture: the cube unfolded as a cross (envmap.cube_cross), the map above and
its area lights below (each rectangle filled with the light's radiance, dark rectangles black),
both tone-mapped alike and outlined with the rectangles' edges."""

from __future__ import annotations

import numpy as np

from lesson_app.lights.environment.envmap import LUMINANCE, EnvMap, cube_cross

OUTLINE = np.array([255, 96, 0], np.uint8)  # seen on black and on white alike
_OUTSIDE = -1  # the cross's empty cells


def tonemap(rgb: np.ndarray, exposure: float) -> np.ndarray:
    """Reinhard, x / (1 + x) per channel after the exposure, to 8-bit sRGB."""
    from lesson_app.images import to_srgb8

    x = np.asarray(rgb, dtype=np.float64) * exposure
    return to_srgb8(x / (1.0 + x))


def exposure_for(env: EnvMap) -> float:
    """Half of Reinhard's range for the median lit texel: the sky, not the sun, sets it."""
    lum = env.faces.astype(np.float64) @ LUMINANCE
    lit = lum[lum > 0]
    return 1.0 / float(np.median(lit)) if lit.size else 1.0


def picture(env: EnvMap, split) -> np.ndarray:
    """(rows, cols, 3) uint8: the map's cross above the lights' cross."""
    n = env.size
    ids = np.zeros((6, n, n), np.int64)  # 1 + light index, or -(2 + dark index)
    approx = np.zeros((6, n, n, 3))
    for i, a in enumerate(split.lights):
        x0, y0, x1, y1 = split.rect_on(a, n)
        ids[a.face, y0:y1, x0:x1] = i + 1
        approx[a.face, y0:y1, x0:x1] = a.radiance
    for i, a in enumerate(split.dark):
        x0, y0, x1, y1 = split.rect_on(a, n)
        ids[a.face, y0:y1, x0:x1] = -(i + 2)  # -1 is the cross's outside
    k = exposure_for(env)
    scale = max(1, 1024 // (4 * n))  # about 1024 pixels across
    cross_ids = _upscale(cube_cross(ids, fill=_OUTSIDE), scale)
    edge = _edges(cross_ids)
    rows = []
    for rgb in (env.faces, approx):
        img = _upscale(cube_cross(tonemap(rgb, k)), scale)
        img[cross_ids == _OUTSIDE] = 48  # grey: black is the map's own
        img[edge] = OUTLINE
        rows.append(img)
    gap = np.full((max(2, scale), rows[0].shape[1], 3), 40, np.uint8)
    return np.concatenate([rows[0], gap, rows[1]], axis=0)


def _upscale(a: np.ndarray, s: int) -> np.ndarray:
    return np.repeat(np.repeat(a, s, axis=0), s, axis=1)


def _edges(ids: np.ndarray) -> np.ndarray:
    """Pixels on a rectangle's boundary: a neighbour to the right or below in another one."""
    edge = np.zeros(ids.shape, bool)
    right = ids[:, 1:] != ids[:, :-1]
    down = ids[1:, :] != ids[:-1, :]
    edge[:, :-1] |= right
    edge[:-1, :] |= down
    return edge & (ids != _OUTSIDE)


def save(path, env: EnvMap, split) -> None:
    from lesson_app.images import save_png

    save_png(path, picture(env, split))
