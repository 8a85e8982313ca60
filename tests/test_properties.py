"""Properties that hold for any input, searched for counterexamples by hypothesis: the
environment split covers every texel once and keeps the map's energy; the summed-area table's
box means are those of float64 `cumsum` for any image and size, in both builds; the Fourier
reconstruction is finite and bounded for any d, z, M and alpha, on the CPU and the GPU.

The examples are drawn from a fixed seed (derandomize) so that CI sees the same ones each run,
and no example database is written into the checkout."""

import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from lesson_app import headless
from lesson_app.lights.environment.envmap import LUMINANCE, EnvMap
from lesson_app.lights.environment.split import SPLITTERS, split_env
from lesson_app.frame import Frame
from lesson_app.passes.filters import FilterPass, sat_scale
from lesson_app.reference import fourier
from lesson_app.renderer import Renderer
from test_split import _cover
from test_step3_csm import gpu_series
from test_step3_hard_cases import _box_means_float64, _box_means_from_table

SETTINGS = dict(deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


# --- the environment split -----------------------------------------------------------------------

@st.composite
def env_maps(draw):
    """Cube maps of 1 to 6 texels a side: radiance over twelve decades, black texels, and
    whole black faces."""
    n = draw(st.integers(1, 6))
    radiance = draw(arrays(np.float64, (6, n, n, 3), elements=st.floats(-6, 6)))
    black = draw(arrays(np.bool_, (6, n, n)))
    faces = np.where(black[..., None], 0.0, 10.0 ** radiance)
    faces[draw(st.integers(0, 6)):draw(st.integers(0, 6))] = 0.0  # some faces black throughout
    return EnvMap(faces.astype(np.float32), "hypothesis")


@settings(max_examples=150, **SETTINGS)
@given(env=env_maps(), threshold=st.floats(1e-3, 1.0), splitter=st.sampled_from(SPLITTERS))
def test_split_covers_every_texel_once_and_keeps_the_energy(env, threshold, splitter):
    split = split_env(env, threshold, splitter)
    assert (_cover(env, split) == 1).all()
    total = env.energy()
    got = np.sum([a.energy for a in split.lights], axis=0) if split.lights else np.zeros(3)
    np.testing.assert_allclose(got, total, rtol=1e-9, atol=1e-300)
    for a in split.lights:
        assert a.energy @ LUMINANCE > 0 and np.isfinite(a.direction).all()
    for a in split.dark:
        x0, y0, x1, y1 = a.rect
        assert not env.faces[a.face, y0:y1, x0:x1].any()


# --- the summed-area table -----------------------------------------------------------------------

@pytest.fixture(scope="module")
def sat_harness():
    """Step 3's filter pass on a renderer of its own, fed an image as its basis."""
    gpu = headless.shared_gpu()
    job = headless.Job.make("csm", "default", (8, 8), 0.0, ["filter=sat"])
    renderer = Renderer(gpu, job.scene, job.step, job.knobs, job.size)
    yield gpu, renderer, FilterPass(renderer.context, job.scene.lights[0])
    renderer.release()


def _table(gpu, renderer, filt, image, compute):
    h, w = image.shape[:2]
    basis = gpu.ctx.texture_array((w, h, 1), 4, np.ascontiguousarray(image, "f4").tobytes(), dtype="f4")
    frame = Frame(t=0.0, size=(8, 8), instances=[], frusta={})
    frame.put(("basis", filt.light_name), basis)
    frame.values["basis_layout"] = renderer.step.basis_layout(renderer.knobs)  # CSM's: values in [-1, 1]
    saved, gpu.compute = gpu.compute, compute and gpu.ctx.version_code >= 430
    try:
        # The pass's declared targets, at the image's size and one layer (the graph would size
        # them by shadow_map_size and the step's layers).
        filt.allocated = {t.name: renderer.pool.allocate(t.name, replace(t, layers=1).sized((w, h)))
                          for t in filt.targets(renderer.context)}
        with frame.running(filt):
            filt.summed_area_table(renderer.context, frame)
        table = np.frombuffer(frame.targets["sat"].read(), np.uint32).reshape(h, w, 4).copy()
    finally:
        gpu.compute = saved
        renderer.pool.park()
        basis.release()
    return table


@settings(max_examples=30, **SETTINGS)
@example(w=16, h=16, seed=0, kind="extremes")  # S past float32's integers: the sum of ones wrapped to 0
@given(w=st.integers(1, 300), h=st.integers(1, 300), seed=st.integers(0, 2**32 - 1),
       kind=st.sampled_from(["uniform", "extremes", "smooth"]))
def test_sat_box_means_equal_cumsum(gpu, sat_harness, w, h, seed, kind):
    """Any box of any image, in [-1, 1] as basis values are: the table's mean is float64's
    within one quantisation step (2 / S), and the two builds give the same bits."""
    _, renderer, filt = sat_harness
    rng = np.random.default_rng(seed)
    if kind == "uniform":
        image = rng.uniform(-1, 1, (h, w, 4))
    elif kind == "extremes":  # -1 and 1 only: the largest sums, the first to overflow
        image = rng.choice([-1.0, 1.0], (h, w, 4))
    else:
        y, x = np.mgrid[0:h, 0:w] / max(w, h)
        image = np.cos(np.pi * rng.uniform(1, 30) * (x + y * rng.uniform(0, 2)))[..., None] * np.ones(4)
    image = image.astype(np.float32)
    tables = [_table(gpu, renderer, filt, image, compute) for compute in (True, False)]
    assert np.array_equal(tables[0], tables[1])
    scale = sat_scale(w, h)
    a, b = rng.integers(0, (w, h), (200, 2)), rng.integers(0, (w, h), (200, 2))
    x0, y0 = np.minimum(a, b).T
    x1, y1 = np.maximum(a, b).T
    x0, y0, x1, y1 = (np.append(c, e) for c, e in zip((x0, y0, x1, y1), (0, 0, w - 1, h - 1)))
    for channel in range(4):
        got = _box_means_from_table(tables[0][..., channel], x0, y0, x1, y1, scale)
        want = _box_means_float64(image[..., channel], x0, y0, x1, y1)
        assert np.abs(got - want).max() <= 2.0 / scale


# --- the Fourier reconstruction ------------------------------------------------------------------

depths = arrays(np.float64, 64, elements=st.floats(0.0, 1.0))


@settings(max_examples=150, **SETTINGS)
@given(d=depths, z=depths, M=st.integers(1, 32), alpha=st.floats(0.0, 8.0), scale=st.floats(1.0, 8.0))
def test_series_is_finite_and_bounded(d, z, M, alpha, scale):
    """|f_M - 1/2| <= 2/pi, the bound M = 1 reaches (the square wave's Gibbs overshoot is less,
    and damping only lowers the coefficients); the empty kernel's value, which the normalised
    reconstruction divides by, is at least 1/2; the finished V is in [0, 1]."""
    for zz in (z, np.ones_like(z), d):  # any caster, no caster, d = z
        f = fourier.fourier_step(d, zz, M, alpha)
        assert np.isfinite(f).all() and (np.abs(f - 0.5) <= 2 / np.pi + 1e-12).all()
        empty = fourier.empty_kernel(d, M, alpha)
        assert (empty >= 0.5).all()
        v = fourier.finish(f, scale, empty)
        assert ((v >= 0) & (v <= 1)).all()


@settings(max_examples=20, **SETTINGS)
@given(seed=st.integers(0, 2**32 - 1), M=st.integers(1, 32), alpha=st.floats(0.0, 8.0))
def test_gpu_series_is_numpys_for_any_terms_and_damping(gpu, seed, M, alpha):
    """10,000 (d, z) pairs, a third of them at the edges of the range or at d = z, through the
    shaders' series in fp32: finite, and within 1e-4 of float64."""
    rng = np.random.default_rng(seed)
    d, z = rng.random(10_000), rng.random(10_000)
    edges = rng.choice([0.0, 1.0, 1e-7, 1 - 1e-7], 3000)
    d[:3000], z[3000:6000] = edges, d[3000:6000]
    with tempfile.TemporaryDirectory() as tmp:
        got = gpu_series(gpu, d, z, M, alpha, Path(tmp))
    assert np.isfinite(got).all()
    assert np.abs(got - fourier.fourier_step(d, z, M, alpha)).max() <= 1e-4
