"""A soft light's V at one pixel of each block (the engine knob soft_resolution,
glsl/common/light_accumulate.glsl's stages, passes/light.py), against numpy: stage 1's samples
are the full-resolution V at the sample pixels; every other pixel's V is the bilinear mean of the
samples on its surface, or its own full-resolution V where none counts or where the step's filter
is narrower than the samples resolve; and against the ray-cast truth, the environment step at
half resolution is as close to it as at every pixel, over the whole frame and where the shadow is."""

import numpy as np
import pytest

from conftest import read_texture
from lesson_app import headless
from lesson_app.passes.light import BLOCKS
from lesson_app.reference.truth import errors, reference
from lesson_app.renderer import Renderer

SPREAD_SPAN = 3.0  # glsl/common/light_accumulate.glsl


def _frame(gpu, scene, size, knobs, step="filter_size", env=None):
    """The frame's V, position and normal in GL order (row 0 at the bottom), and for a reduced
    resolution stage 1's two sample targets."""
    job = headless.Job.make(step, scene, size, 0.7, knobs, env=env)
    r = Renderer(gpu, job.scene, job.step, job.knobs, job.size, cache=False)
    try:
        frame = r.render(job.time)
        out = {"V": frame.read()["V"][::-1], "P": frame.read_target("gbuffer_position")[::-1],
               "N": frame.read_target("gbuffer_normal")[::-1, :, :3]}
        block = BLOCKS[job.knobs["soft_resolution"]]
        if block > 1:
            small = (-(-size[0] // block), -(-size[1] // block))
            out["samples"] = read_texture(r.pool.texture("soft_samples", small, 4, "f4"), 4)
            out["points"] = read_texture(r.pool.texture("soft_sample_points", small, 4, "f4"), 4)
        return out
    finally:
        r.release()


def _spread(full: dict, half: dict, block: int):
    """Stage 2 written again: each pixel's V from the samples around it (float64), and where no
    sample may give it, the full-resolution V. Also the pixels that took the samples' V."""
    h, w = full["V"].shape
    samples, points = half["samples"], half["points"]
    last = np.array(samples.shape[:2][::-1]) - 1
    qy, qx = np.mgrid[0:h, 0:w]
    t = np.stack([(qx - block // 2) / block, (qy - block // 2) / block], -1)
    b0 = np.floor(t).astype(int)
    f = t - b0
    n = full["N"] / np.linalg.norm(full["N"], axis=-1, keepdims=True).clip(1e-12)
    total, weight = np.zeros((h, w)), np.zeros((h, w))
    narrowest, farthest = np.full((h, w), np.inf), np.zeros((h, w))
    for j in (0, 1):
        for i in (0, 1):
            b = np.clip(b0 + (i, j), 0, last)
            s, p = samples[b[..., 1], b[..., 0]], points[b[..., 1], b[..., 0]]
            d = p[..., :3] - full["P"][..., :3]
            dist = np.linalg.norm(d, axis=-1)
            sn = np.concatenate([s[..., 2:4], p[..., 3:4]], -1)
            same = ((s[..., 1] >= 0) & ((sn * n).sum(-1) > 0.9)
                    & (np.abs((d * n).sum(-1)) <= 0.1 * dist + 1e-6))
            wb = (f[..., 0] if i else 1 - f[..., 0]) * (f[..., 1] if j else 1 - f[..., 1])
            wgt = np.where(same, 1e-3 + wb, 0.0)
            total += wgt * s[..., 0]
            weight += wgt
            narrowest = np.where(same, np.minimum(narrowest, s[..., 1]), narrowest)
            farthest = np.where(same, np.maximum(farthest, dist), farthest)
    spread = (weight > 0) & (narrowest >= SPREAD_SPAN * farthest)
    v = np.where(spread, total / np.maximum(weight, 1e-30), full["V"])
    return v, spread


@pytest.mark.parametrize("scene, size", [("default", (320, 180)), ("thin", (321, 181)),
                                         ("contact", (240, 136))])
def test_half_resolution_is_the_samples_spread(gpu, scene, size):
    knobs = ["M=8", "blocker_M=2"]
    full = _frame(gpu, scene, size, knobs + ["soft_resolution=full"])
    half = _frame(gpu, scene, size, knobs + ["soft_resolution=half"])
    surface = full["P"][..., 3] > 0.5
    # Stage 1: each sample is the full-resolution V at its pixel (the same test, the same point).
    samples = half["samples"]
    sy, sx = np.mgrid[0:samples.shape[0], 0:samples.shape[1]]
    py, px = np.minimum(sy * 2 + 1, size[1] - 1), np.minimum(sx * 2 + 1, size[0] - 1)
    reached = samples[..., 1] >= 0
    assert reached.sum() > 0.3 * samples[..., 0].size
    assert np.abs(samples[..., 0] - full["V"][py, px])[reached].max() <= 1e-5
    assert np.allclose(half["points"][..., :3][reached], full["P"][py, px, :3][reached], atol=1e-6)
    # Stage 2 and the fallback: every pixel as numpy spreads it, bar a few whose test sits on
    # a threshold in float32.
    want, spread = _spread(full, half, 2)
    off = np.abs(half["V"] - want) > 1e-4
    assert (off & surface).sum() <= 0.002 * surface.sum(), (off & surface).sum()
    # Both paths ran: most pixels spread, and some (edges, narrow penumbrae) computed in full.
    assert 0.05 < spread[surface].mean() < 0.995, spread[surface].mean()


def test_the_fallback_pixels_are_the_full_resolution_ones(gpu):
    """Where no sample counts, the pixel's V is exactly what the full resolution computes: not a
    neighbour's, not 0 (a fallback that did not run would leave the accumulators empty)."""
    size = (161, 91)
    full = _frame(gpu, "thin", size, ["soft_resolution=full"])
    half = _frame(gpu, "thin", size, ["soft_resolution=half"])
    _, spread = _spread(full, half, 2)
    fallback = ~spread & (full["P"][..., 3] > 0.5)
    assert fallback.sum() > 50
    assert np.abs(half["V"] - full["V"])[fallback].max() <= 1e-5


def test_half_resolution_is_as_close_to_the_truth(gpu):
    """The environment step at its default (half) against every pixel, both against the ray-cast
    truth: the frame's RMSE and the shadow region's (truth V < 0.9) within 5 % of each other."""
    size = (160, 90)
    jobs = {res: headless.Job.make("env_shadows", "default", size, 0.7, [f"soft_resolution={res}"],
                                   env="studio") for res in ("full", "half")}
    truth = reference(jobs["full"], gpu, samples=512)
    shadow = {**truth, "A": truth["A"] * (truth["V"] < 0.9)}
    got = {res: headless.render(job).outputs for res, job in jobs.items()}
    for t in (truth, shadow):
        full, half = errors(got["full"], t)["rmse"], errors(got["half"], t)["rmse"]
        assert half <= 1.05 * full + 1e-3, (full, half)
    assert errors(got["full"], shadow)["pixels"] > 500
