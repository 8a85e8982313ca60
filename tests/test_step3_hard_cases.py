"""Step 3's hard cases: contact, the series' wrap, M = 32 in fp32, SAT precision at 2048^2,
kernels larger than the map, a map with no casters; and the two SAT builds against each other."""

import numpy as np
import pytest

from conftest import read_texture
from lesson_app import headless
from lesson_app.passes.filters import sat_scale
import scenes


def _slab(tmp_path, ground=True, slab=True):
    """A wide slab 6 m over the ground under a sun near the zenith; either may cast no shadow."""
    return str(scenes.write_scene(
        tmp_path, "slab.toml", scenes.camera([0.0, 9.0, 4.5], fov=50),
        [scenes.ground(name="ground", casts_shadows=ground),
         scenes.box([2.0, 0.1, 2.0], [0.0, 6.0, 0.0], name="slab", casts_shadows=slab)],
        [scenes.directional_light([0.05, -1.0, 0.02])]))


def render(step, scene="default", sets=(), size=(200, 120)):
    return headless.render(headless.Job.make(step, scene, size, 0.7, list(sets)))


def test_contact_lit_ground_has_no_acne(gpu):
    csm = render("csm", "contact")
    pcf = render("pcf", "contact", ["kernel=31"])  # lit: no blocker within 15 texels
    ground = (csm.outputs["A"] > 0) & (np.abs(csm.outputs["P"][..., 1]) < 1e-4)
    lit = ground & (pcf.outputs["V"] == 1.0)
    assert lit.sum() > 1000
    assert csm.outputs["V"][lit].var() <= 1e-4
    assert csm.outputs["V"][lit].mean() > 0.99


def test_far_receiver_behind_a_blocker_near_the_light_stays_dark(gpu, tmp_path):
    """The slab is at the light's near plane and the ground at its far plane: d - z is close to
    1, where the period-2 series jumps back (and where 2 pi (2k - 1) would be lit)."""
    scene = _slab(tmp_path)
    pcf = render("pcf", scene, ["kernel=9"])  # V = 0 here: 4 texels or more inside the umbra
    shadowed = (pcf.outputs["A"] > 0) & (pcf.outputs["V"] == 0) & (np.abs(pcf.outputs["P"][..., 1]) < 1e-4)
    assert shadowed.sum() > 500
    frame = pcf.frame
    d = frame.frusta[next(iter(frame.frusta))].depth(pcf.outputs["P"][shadowed].astype(float))
    assert d.min() > 0.9  # the receivers are at the far end of the depth range (3 % padding)
    for filt in ("blur", "sat", "mip"):
        csm = render("csm", scene, [f"filter={filt}", "kernel=1"])
        assert csm.outputs["V"][shadowed].max() <= 0.1, filt


def test_map_with_no_casters_is_lit_everywhere(gpu, tmp_path):
    scene = _slab(tmp_path, ground=False, slab=False)
    for filt in ("blur", "sat", "mip"):
        csm = render("csm", scene, [f"filter={filt}"])
        assert np.abs(csm.outputs["V"] - 1.0).max() <= 1e-3, filt


def test_M32_is_finite_and_bounded(gpu):
    for filt in ("blur", "sat", "mip"):
        r = render("csm", "default", ["M=32", "alpha=0", "scale=1", f"filter={filt}"])
        for arr in r.outputs.values():
            assert np.isfinite(arr).all()
        assert r.outputs["V"].min() >= 0.0 and r.outputs["V"].max() <= 1.0


@pytest.mark.parametrize("filt", ["blur", "sat", "mip"])
def test_kernel_larger_than_the_map(gpu, filt):
    r = render("csm", "default", ["shadow_map_size=64", "kernel=65", f"filter={filt}"])
    v = r.outputs["V"]
    assert np.isfinite(v).all() and v.min() >= 0.0 and v.max() <= 1.0
    # Averaged over most of the map, no pixel is fully shadowed or leaves the umbra's range.
    seen = r.outputs["A"] > 0
    assert v[seen].min() > 0.05


def _box_means_from_table(table, x0, y0, x1, y1, scale):
    """Box means (inclusive corners) from a uint32 SAT, in wrapping uint32 arithmetic."""
    t = np.pad(table, ((1, 0), (1, 0)), constant_values=0).astype(np.uint32)
    s = t[y1 + 1, x1 + 1] - t[y0, x1 + 1] - t[y1 + 1, x0] + t[y0, x0]  # wraps modulo 2^32
    count = (x1 - x0 + 1) * (y1 - y0 + 1)
    return 2.0 * s.astype(np.float64) / (scale * count) - 1.0


def _box_means_float64(values, x0, y0, x1, y1):
    c = np.pad(np.cumsum(np.cumsum(values.astype(np.float64), 0), 1), ((1, 0), (1, 0)))
    s = c[y1 + 1, x1 + 1] - c[y0, x1 + 1] - c[y1 + 1, x0] + c[y0, x0]
    return s / ((x1 - x0 + 1) * (y1 - y0 + 1))


def test_sat_at_2048_every_box_within_2e3_of_float64(gpu):
    """Against float64 cumsum of the read-back basis: every 1x1, 3x3, 65x65 and 513x513 box
    at every position, 20,000 random boxes, and the whole map."""
    n = 2048
    gpu_state = gpu.compute
    results = {}
    try:
        for compute in ([True, False] if gpu_state else [False]):
            gpu.compute = compute
            r = render("csm", "default", [f"shadow_map_size={n}", "M=2", "filter=sat", "kernel=1"], size=(96, 64))
            results[compute] = (read_texture(r.frame.targets["basis"], 4),
                                np.frombuffer(r.frame.targets["sat"].read(), dtype=np.uint32).reshape(n, n, 4),
                                r.outputs["V"])
    finally:
        gpu.compute = gpu_state
    basis, table, _ = results[False]
    scale = sat_scale(n, n)
    rng = np.random.default_rng(7)
    boxes = []
    for size in (1, 3, 65, 513):
        y0, x0 = np.meshgrid(np.arange(n - size + 1), np.arange(n - size + 1), indexing="ij")
        boxes.append((x0.ravel(), y0.ravel(), x0.ravel() + size - 1, y0.ravel() + size - 1))
    a, b = rng.integers(0, n, (2, 20_000)), rng.integers(0, n, (2, 20_000))
    boxes.append((np.minimum(a[0], b[0]), np.minimum(a[1], b[1]), np.maximum(a[0], b[0]), np.maximum(a[1], b[1])))
    boxes.append((np.array([0]), np.array([0]), np.array([n - 1]), np.array([n - 1])))
    for channel in range(4):
        for x0, y0, x1, y1 in boxes:
            got = _box_means_from_table(table[..., channel], x0, y0, x1, y1, scale)
            want = _box_means_float64(basis[..., channel], x0, y0, x1, y1)
            assert np.abs(got - want).max() <= 2e-3
    if len(results) == 2:  # the compute build and the fragment build (recursive doubling)
        assert np.array_equal(results[True][1], results[False][1])
        assert np.abs(results[True][2] - results[False][2]).max() <= 1e-4


def test_sat_kernel1_at_2048_equals_unfiltered(gpu):
    sat = render("csm", "default", ["shadow_map_size=2048", "M=8", "filter=sat", "kernel=1"])
    raw = render("csm", "default", ["shadow_map_size=2048", "M=8", "filter=blur", "kernel=1"])
    assert np.abs(sat.outputs["V"] - raw.outputs["V"]).max() <= 5e-3


def test_float32_table_would_fail_where_fixed_point_passes():
    """Why the fixed point: at 2048^2 a float32 running sum loses one-texel boxes."""
    y, x = np.mgrid[0:2048, 0:2048] / 2048.0
    values = np.cos(np.pi * 3 * (0.3 + 0.4 * x * y))  # a smooth basis image, as of a real map
    table32 = np.cumsum(np.cumsum(values.astype(np.float32), 0, dtype=np.float32), 1, dtype=np.float32)
    t = np.pad(table32, ((1, 0), (1, 0)))
    one = t[1:, 1:] - t[:-1, 1:] - t[1:, :-1] + t[:-1, :-1]
    assert np.abs(one - values).max() > 0.02
