"""Brute force as it is written in practice: the environment map as N hard directional lights,
each with its own shadow map, their shadows summed. How the N directions are chosen decides how
many it takes:

- `iid`: N independent draws in proportion to texel energy, with the Monte Carlo weights
  w = L / pdf (the truth's own estimator, reference/truth.environment_samples): kept as a row to
  show why nobody uses it; its error falls as 1/sqrt(N) and a given seed may be unlucky.
- `stratified`: the same importance sampling, but the N points of the unit square that the
  inverse CDF warps are a jittered a x b grid (a b = N, a the divisor of N nearest sqrt(N)),
  the inversion 2D as pbrt's PiecewiseConstant2D does it: a marginal over the cube's texel rows
  (6 n of them), then the conditional over the row's columns. Every stratum of the map's energy
  gets its share of the samples; the weights are the same L / pdf.
- `median_cut`: Debevec's median cut (2005; lights/split.median_cut) into N regions of equal
  energy, one light at each region's energy centroid carrying the region's energy exactly.
  Deterministic: no seed.

Each light's colour is its share of the irradiance estimate over pi: the renderer shades albedo
times colour times cos, so N lights sum to albedo / pi * sum_i E_i max(N . d_i, 0), the
estimator of the reflected radiance (Lambertian)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from lesson_app.lights.environment.cube import face_directions
from lesson_app.lights.types import DirectionalLight

SCHEMES = ("iid", "stratified", "median_cut")
RANDOM = ("iid", "stratified")  # the schemes a seed changes
TRUTH_SEED = 0  # the truth's draws: brute force never uses this seed, so that it is not the truth
_LUMINANCE = np.array([0.2126, 0.7152, 0.0722])


def _energy(env):
    """Per texel (6, n, n): luminance of L dOmega, and the solid angles."""
    omega = env.solid_angles()
    return (env.faces.astype(np.float64) @ _LUMINANCE) * omega, omega


def grid_shape(count: int) -> tuple[int, int]:
    """(a, b) with a b = count, a the divisor of count nearest its square root (a <= b)."""
    a = max(d for d in range(1, int(np.sqrt(count)) + 1) if count % d == 0)
    return a, count // a


def stratified_samples(env, count: int, seed: int):
    """Directions and weights w = L / pdf (rgb) from a jittered grid warped by the map's
    inverse CDF: marginal over rows of texels, conditional over the row's columns."""
    n = env.size
    lum, omega = _energy(env)
    rows = lum.reshape(6 * n, n)
    total = rows.sum()
    if total <= 0 or count <= 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    rng = np.random.default_rng(seed)
    a, b = grid_shape(count)
    i, j = np.meshgrid(np.arange(a), np.arange(b), indexing="ij")
    u1 = (i.ravel() + rng.random(count)) / a  # the row's stratum
    u2 = (j.ravel() + rng.random(count)) / b  # the column's
    row_energy = rows.sum(axis=1)
    marginal = np.cumsum(row_energy) / total
    r = np.minimum(np.searchsorted(marginal, u1, side="right"), 6 * n - 1)
    conditional = np.cumsum(rows[r], axis=1) / np.maximum(row_energy[r], 1e-300)[:, None]
    c = np.minimum((conditional < u2[:, None]).sum(axis=1), n - 1)
    face, row = np.divmod(r, n)
    s = 2 * (c + rng.random(count)) / n - 1
    t = 2 * (row + rng.random(count)) / n - 1
    dirs = face_directions(face, s, t)
    p = lum[face, row, c] / total  # the texel's probability: row's, times column's given the row
    weight = env.faces[face, row, c].astype(np.float64) * (omega[face, row, c] / p)[:, None]
    return dirs, weight


def median_cut_lights(env, count: int):
    """Directions (energy centroids) and energies (rgb, sum of L dOmega) of the median cut."""
    from lesson_app.lights.environment.split import median_cut

    regions = median_cut(env, count)
    dirs, energy = [], []
    texel_dirs = env.directions()
    lum, _ = _energy(env)
    for a in regions:
        x0, y0, x1, y1 = a.rect
        w = lum[a.face, y0:y1, x0:x1]
        d = (texel_dirs[a.face, y0:y1, x0:x1] * w[..., None]).sum(axis=(0, 1))
        dirs.append(d / np.linalg.norm(d))
        energy.append(a.energy)
    return np.array(dirs).reshape(-1, 3), np.array(energy).reshape(-1, 3)


def directions(env, count: int, scheme: str, seed: int = 1):
    """(directions towards the light (N, 3), irradiance weights (N, 3)): the estimate of the
    irradiance on a normal n is sum_i weight_i max(n . d_i, 0)."""
    from lesson_app.reference.truth import environment_samples

    if scheme == "median_cut":
        return median_cut_lights(env, count)
    if scheme == "stratified":
        dirs, w = stratified_samples(env, count, seed)
    elif scheme == "iid":
        dirs, w = environment_samples(env, count, seed)
    else:
        raise ValueError(f"brute force: no scheme {scheme!r}; one of {', '.join(SCHEMES)}")
    return dirs, w / max(len(dirs), 1)


def lights(env_light, env, count: int, scheme: str = "stratified", seed: int = 1) -> list:
    """`count` hard directional lights whose shading sums to the estimate (module docstring)."""
    dirs, weight = directions(env, count, scheme, seed)
    weight = weight * env_light.intensity * np.asarray(env_light.color, dtype=np.float64)
    colour = weight / np.pi
    return [DirectionalLight(color=colour[i], intensity=1.0, casts_shadows=env_light.casts_shadows,
                             direction=-dirs[i], name=f"sample{i}")
            for i in range(len(dirs))]


def scene(scene, env_light, env, count: int, scheme: str = "stratified", seed: int = 1):
    """The scene lit by brute force's lights only: its own lights dropped (the environment
    steps use the map alone) and no ambient term (the map is all the light there is)."""
    return replace(scene, lights=lights(env_light, env, count, scheme, seed), ambient=0.0)
