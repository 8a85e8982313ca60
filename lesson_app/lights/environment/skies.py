"""The built-in environment maps, made in code directly on the cube (nothing is resampled), each
texel the mean radiance over its solid angle:

- `white`: radiance 1 everywhere, the furnace test (irradiance pi on every surface);
- `sky`: a blue sky brightening towards the horizon, a darker ground, a glow about the sun and
  the sun itself, a disc of 2.5 degrees radius about 35 degrees above the horizon;
- `studio`: black, with three rectangular soft boxes of different sizes and brightness (a
  large warm key overhead, a dim cool fill to the +X side, a narrow bright rim behind, at -Z);
- `sun`: a dim uniform sky and a disc of 2 degrees radius 1e4 times as bright, high up: a few
  texels of a 64^2 face that hold three quarters of the map's energy;
- `stage`: black but for one small bright spot (a disc of 2.5 degrees radius, high in front),
  one large soft box low to the +X side and a dim ceiling: the spot's shadows sharp, the box's
  broad and soft, in one picture (the environment steps' default map).

Sharp edges are integrated over each texel, so that their energy is right whatever the face
size: a disc through sub-texels (as many as put about 50 across the disc's radius), a soft box
exactly (its overlap with a texel is a rectangle of the face, whose solid angle is closed-form)."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from lesson_app.errors import LessonError
from lesson_app.lights.environment.cube import (BUILTINS, EnvMap, face_directions, rect_solid_angle,
                                      texel_directions, texel_solid_angles, unknown_map)

MAX_SIZE = 1024


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


SKY_ZENITH = np.array([0.16, 0.30, 0.62])
SKY_HORIZON = np.array([0.70, 0.76, 0.86])
SKY_GROUND = np.array([0.16, 0.14, 0.11])
SKY_GLOW = np.array([1.0, 0.80, 0.55])
SKY_SUN_DIRECTION = _unit([0.8, 0.55, 0.3])  # on the +X face
SKY_SUN_RADIUS = math.radians(2.5)
SKY_SUN_RADIANCE = np.array([1.0, 0.92, 0.80]) * 500.0

SUN_DIRECTION = _unit([0.3, 1.0, 0.2])  # on the +Y face, away from texel edges at size 64
SUN_RADIUS = math.radians(2.0)
SUN_SKY = 0.02
SUN_RATIO = 1e4

STAGE_SPOT_DIRECTION = _unit([-0.45, 0.8, 0.5])
STAGE_SPOT_RADIUS = math.radians(2.5)
STAGE_SPOT_RADIANCE = np.array([1.0, 0.95, 0.88]) * 210.0
STAGE_BOXES = (
    (0, (-0.45, -0.95, 0.15, -0.4), np.array([9.0, 9.5, 10.3])),  # soft box, +X, 30 degrees wide
    (2, (-0.8, -0.8, 0.8, 0.8), np.array([0.1, 0.1, 0.1])),  # dim ceiling: no black corner
)

# (face, (s0, t0, s1, t1) in face coordinates, radiance)
STUDIO_BOXES = (
    (2, (-0.45, -0.30, 0.15, 0.25), np.array([6.0, 5.7, 5.2])),     # key, overhead, large
    (0, (-0.25, -0.35, 0.35, 0.05), np.array([1.5, 1.6, 1.8])),     # fill, +X, dim
    (5, (0.40, -0.70, 0.58, 0.10), np.array([20.0, 20.0, 20.0])),   # rim, -Z, narrow
)


def disc_solid_angle(radius: float) -> float:
    return 2.0 * math.pi * (1.0 - math.cos(radius))


def builtin(name: str, size: int = 64) -> EnvMap:
    if name not in BUILTINS:
        raise unknown_map(name)
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or not 1 <= size <= MAX_SIZE:
        raise LessonError(f"environment map size {size!r}: must be a whole number in [1, {MAX_SIZE}]")
    return _make(name, int(size))


@lru_cache(maxsize=8)  # EnvMap faces are read-only, so a cached map can be shared
def _make(name: str, n: int) -> EnvMap:
    return EnvMap({"white": _white, "sky": _sky, "studio": _studio, "sun": _sun,
                   "stage": _stage}[name](n), name)


def _white(n):
    return np.ones((6, n, n, 3), np.float32)


def _sun(n):
    c = disc_coverage(n, SUN_DIRECTION, SUN_RADIUS)
    grey = SUN_SKY * (1.0 - c) + SUN_SKY * SUN_RATIO * c
    return np.repeat(grey[..., None], 3, axis=-1).astype(np.float32)


def _sky_radiance(d):
    """Sky above the horizon (zenith blue to a pale horizon, plus a glow about the sun), ground
    below; the sun disc is added by coverage."""
    y = d[..., 1:2]
    up = np.clip(y, 0.0, 1.0)
    sky = SKY_HORIZON + (SKY_ZENITH - SKY_HORIZON) * (1.0 - (1.0 - up) ** 3)
    cos_sun = d @ SKY_SUN_DIRECTION
    glow = (3.0 * np.exp((cos_sun - 1.0) / 0.004) + 0.4 * np.exp((cos_sun - 1.0) / 0.1))[..., None]
    return np.where(y >= 0, sky + SKY_GLOW * glow, SKY_GROUND)


def _sky(n):
    c = disc_coverage(n, SKY_SUN_DIRECTION, SKY_SUN_RADIUS)[..., None]
    return (texel_average(n, _sky_radiance) * (1.0 - c) + SKY_SUN_RADIANCE * c).astype(np.float32)


def _studio(n):
    return _boxes(n, STUDIO_BOXES)


def _stage(n):
    c = disc_coverage(n, STAGE_SPOT_DIRECTION, STAGE_SPOT_RADIUS)[..., None]
    return (_boxes(n, STAGE_BOXES) * (1.0 - c) + STAGE_SPOT_RADIANCE * c).astype(np.float32)


def _boxes(n, boxes):
    """Black but for rectangular soft boxes, (face, (s0, t0, s1, t1), radiance) each."""
    faces = np.zeros((6, n, n, 3))
    e = np.linspace(-1.0, 1.0, n + 1)
    omega = texel_solid_angles(n)[0]
    for face, (s0, t0, s1, t1), radiance in boxes:
        u0, u1 = np.maximum(e[:-1], s0), np.minimum(e[1:], s1)  # per column
        v0, v1 = np.maximum(e[:-1], t0), np.minimum(e[1:], t1)  # per row
        overlap = (u1 > u0)[None, :] & (v1 > v0)[:, None]
        part = rect_solid_angle(u0[None, :], v0[:, None], u1[None, :], v1[:, None])
        faces[face] += np.where(overlap, part / omega, 0.0)[..., None] * radiance
    return faces


def texel_average(n: int, radiance, ss: int = 2) -> np.ndarray:
    """(6, n, n, 3) mean of radiance(directions) over each texel, from ss x ss sub-texels
    weighted by their exact solid angles (the texels of a face of size n ss)."""
    m = n * ss
    c = (np.arange(m) + 0.5) * (2.0 / m) - 1.0
    s, t = np.meshgrid(c, c)
    e = np.linspace(-1.0, 1.0, m + 1)
    w = rect_solid_angle(e[None, :-1], e[:-1, None], e[None, 1:], e[1:, None])
    total = w.reshape(n, ss, n, ss).sum(axis=(1, 3))[..., None]
    out = np.empty((6, n, n, 3))
    for f in range(6):  # a face at a time keeps the sub-texel arrays small
        value = radiance(face_directions(f, s, t)) * w[..., None]
        out[f] = value.reshape(n, ss, n, ss, 3).sum(axis=(1, 3)) / total
    return out


def disc_coverage(n: int, centre: np.ndarray, radius: float) -> np.ndarray:
    """(6, n, n): the share of each texel's solid angle inside the disc of angular `radius`
    about unit `centre`, from sub-texels weighted by their exact solid angles; only texels near
    the disc are subdivided."""
    ss = int(np.clip(math.ceil(100.0 / (radius * n)), 4, 48))
    cover = np.zeros((6, n, n))
    # A texel subtends at most 2/n radians across, so its sub-texels lie within 2/n of its centre.
    near = texel_directions(n) @ centre > math.cos(min(math.pi, radius + 2.0 / n))
    f, r, c = np.nonzero(near)
    k = (np.arange(ss) + 0.5) / ss
    e = np.arange(ss + 1) / ss
    for i in range(0, len(f), 512):
        ff, rr, cc = f[i:i + 512], r[i:i + 512], c[i:i + 512]
        s = (cc[:, None] + k) * (2.0 / n) - 1.0
        t = (rr[:, None] + k) * (2.0 / n) - 1.0
        d = face_directions(ff[:, None, None], s[:, None, :], t[:, :, None])
        su = (cc[:, None] + e) * (2.0 / n) - 1.0
        tv = (rr[:, None] + e) * (2.0 / n) - 1.0
        w = rect_solid_angle(su[:, None, :-1], tv[:, :-1, None], su[:, None, 1:], tv[:, 1:, None])
        inside = d @ centre >= math.cos(radius)
        cover[ff, rr, cc] = (w * inside).sum(axis=(1, 2)) / w.sum(axis=(1, 2))
    return cover
