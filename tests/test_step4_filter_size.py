"""Step 4, the per-pixel filter size from the CSM average blocker depth, against numpy (the same
expansion, and the true blocker average) and against Embree (the area light's visibility)."""

import numpy as np
import pytest

from conftest import read_texture
from lesson_app import headless
from lesson_app.reference import fourier
from lesson_app.reference.truth import errors, reference
import scenes
from oracles import check_hard_case, light_samples, plane_fall, plane_limited, plane_slope

SIZE = (200, 120)

def top_down_scene(tmp_path):
    """A box on the ground under a rect light to its side, seen from straight above."""
    return scenes.write_scene(tmp_path, "top.toml",
                              scenes.camera([0.6, 7.0, 0.0], [0.6, 0.0, 0.0], up=[0, 0, -1], fov=40),
                              [scenes.ground(name="ground"), scenes.box([0.8, 1.2, 0.8], [0.0, 0.6, 0.0], name="box")],
                              [scenes.rect_light([-2.5, 3.5, 0.0], 1.0, 20.0, name="key", target=[0.4, 0.0, 0.0])])


def render(scene, sets=(), size=SIZE, step="filter_size"):
    job = headless.Job.make(step, scene, size, 0.0, list(sets))
    return headless.render(job), job


def _box_weights(lo, hi, n):
    """Overlap of [lo, hi] with each texel [i, i + 1], per row of lo/hi: (pixels, n)."""
    i = np.arange(n)
    return np.clip(np.minimum(hi[:, None], i + 1) - np.maximum(lo[:, None], i), 0, None)


BLOCKER_ALPHA = 0.5  # as glsl/04_filter_size/visibility.frag: the blocker series' damping


def _estimate(d, z, w, Mb):
    """[w * f_bar] and z_avg of the blocker expansion for one pixel, as the shader has them."""
    series = fourier.fourier_step(d, z, Mb, BLOCKER_ALPHA)
    f, fz = (w * series).sum(), (w * z * series).sum()
    empty = max(fourier.empty_kernel(d, Mb, BLOCKER_ALPHA), 0.5)
    L = 1 - f / empty
    return L, np.clip(((w * z).sum() - fz / empty) / L, 0, d) if L != 0 else 0.0


def _penumbra_region(fr, own, z_avg, h, n):
    """The penumbra's half size in texels for blockers at z_avg (common/area_light.glsl): h (z_r -
    z_b) / z_b seen from the light's centre on the near plane, n / z_r."""
    zr = fr.near + (fr.far - fr.near) * own
    zb = np.maximum(fr.near + (fr.far - fr.near) * z_avg, fr.near)
    return (h * (zr - zb) / zb * (fr.near / zr))[:, None] / (2 * np.array(fr.half_extent) / n)


def _search(k, fr, P, N, uv, own, zmap, idx, r, Mb, M):
    """The search over boxes of half size r (texels, one row per pixel of idx), as the shader does
    it: past the fall of the receiver's plane to the box's nearest corner (its own plane
    excluded), then, where that finds nothing, past a texel's. Per pixel: the share L, z_avg, the
    true (binary) blockers' mean depth, and whether the first depth found blockers."""
    n = zmap.shape[0]
    d_plane, d1 = (own[idx] - k["depth_bias"] - k["slope_bias"] * plane_fall(fr, P[idx], N[idx], uv[idx], reach + 1, n)
                   for reach in (r, np.ones_like(r)))
    d_plane, d1 = (fourier.offset_receiver(x, k["offset"], M) for x in (d_plane, d1))
    u = uv[idx] * n
    # Near the map's edge the box shrinks about its centre (the shader's inside_radius).
    c = np.clip(uv[idx], 0, 1) * n
    rr = np.maximum(np.minimum(r, np.minimum(c, n - c) - 0.5), 0)
    lo, hi = np.clip(u - rr - 0.5, 0, n), np.clip(u + rr + 0.5, 0, n)
    wx, wy = _box_weights(lo[:, 0], hi[:, 0], n), _box_weights(lo[:, 1], hi[:, 1], n)
    out = []
    for j in range(len(idx)):
        xs, ys = np.flatnonzero(wx[j]), np.flatnonzero(wy[j])
        w = np.outer(wy[j, ys], wx[j, xs])
        w /= w.sum()
        z = zmap[np.ix_(ys, xs)]
        d = d_plane[j]
        L, z_avg = _estimate(d, z, w, Mb)
        first = L >= 0.02
        if not first:
            d = d1[j]
            L, z_avg = _estimate(d, z, w, Mb)
        blocker = z < d  # the true, binary blocker indicator
        out.append((L, z_avg, (w * z * blocker).sum() / max((w * blocker).sum(), 1e-12), first))
    return tuple(np.array(x) for x in zip(*out))


@pytest.mark.parametrize("second_read", [False, True])
def test_blocker_depth_against_numpy(gpu, second_read, sets=()):
    """Stage 2, the average blocker depth, is numpy's evaluation of the same expansion over the
    search region; with the second read (the knob's default), over the penumbra region the
    first read's z_avg gives (at least a texel, at most the search region)."""
    result, job = render("contact", ["shadow_map_size=256", f"second_read={str(second_read).lower()}", *sets])
    k = job.knobs
    M, Mb = k["M"], min(k["blocker_M"], k["M"])
    seen, texel, d1, zmap, uv = light_samples(result.frame, "key", k["slope_bias"], k["depth_bias"], 1.0)
    debug = result.frame.read_target("light_debug")[::-1][seen]  # GL order, like the oracle
    z_gpu, L_gpu, rx = debug[:, 0], debug[:, 1], debug[:, 2]
    fr, n = result.frame.frusta["key"], zmap.shape[0]
    pos = read_texture(result.frame.targets["gbuffer_position"], 4)
    nrm = read_texture(result.frame.targets["gbuffer_normal"], 4)
    P, N = pos[seen][:, :3].astype(np.float64), nrm[seen][:, :3].astype(np.float64)
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    own = fr.depth(P)
    # The search region (common/area_light.glsl): the light (0.8 m square) seen from the
    # receiver on the near plane, in texels of each axis; then cut where the receiver's plane
    # would fall through more than two of the series' steps over it (a receiver steep to the
    # light; glsl/common/receiver_plane.glsl). The shader's width is the one computed here.
    zr = fr.near + (fr.far - fr.near) * own
    h = 0.4 * k["light_size"]
    r = np.minimum(h * ((zr - fr.near) / zr)[:, None] / (2 * np.array(fr.half_extent) / n), n)
    r = plane_limited(r, plane_slope(fr, P, N, uv, n), 2.0 / M)
    lit_or_found = np.abs(r[:, 0] - rx) <= 1e-3 * np.maximum(rx, 1)
    assert lit_or_found.mean() > 0.99, np.abs(r[:, 0] - rx).max()
    idx = np.flatnonzero(lit_or_found)[::3]
    L_np, z_np, z_true, first = _search(k, fr, P, N, uv, own, zmap, idx, r[idx], Mb, M)
    assert 0 < np.mean(first) < 1  # both receiver depths are exercised on this frame
    if second_read:
        # Read again where the first read found blockers: over their penumbra's own region.
        found = L_np >= 0.02
        r2 = np.clip(_penumbra_region(fr, own[idx], z_np, h, n), 1.0, r[idx])
        L2, z2, t2, _ = _search(k, fr, P, N, uv, own, zmap, idx, r2, Mb, M)
        L_np, z_np, z_true = (np.where(found, b, a) for a, b in ((L_np, L2), (z_np, z2), (z_true, t2)))
        assert (r2[found] < r[idx][found] - 1).mean() > 0.5  # a smaller box than the search's
    has = L_np >= 0.02  # where the step found blockers and computed z_avg
    assert has.sum() > 150
    # The implementation: the GPU's share and z_avg are numpy's evaluation of the same expansion.
    assert np.abs(L_gpu[idx] - L_np).max() <= 1e-3
    assert np.abs(z_gpu[idx][has] - z_np[has]).max() <= 1e-3
    # The approximation: close to the true blocker average where there is a real blocker (at
    # [w * f_bar] up to 0.09 a few texels just in front of the receiver count as part blockers
    # through the series' smooth step, and the binary average has none or few to compare with).
    # Over the second read's box, a few texels wide, a pixel in a hundred has a box whose true
    # blockers are one or two texels and the series' part blockers outweigh them.
    real = L_np > 0.1
    err = np.abs(z_np - z_true)[real]
    assert real.sum() > 60
    assert np.mean(err > 0.035) <= (0.03 if second_read else 0.0), np.percentile(err, [50, 90, 99, 100])
    assert np.median(err) <= 0.005, np.percentile(err, [50, 90, 99, 100])


def test_against_embree_on_contact(gpu):
    job = headless.Job.make("filter_size", "contact", SIZE, 0.0, [])
    truth = reference(job, gpu, samples=64)
    result = headless.render(job)
    e = errors(result.outputs, truth)
    assert e["pixels"] > 5000
    assert e["rmse"] <= 0.05, e
    # The hard shadow (PCF on the centre's map) is further from the truth than the soft one.
    pcf = headless.render(headless.Job.make("pcf", "contact", SIZE, 0.0, ["kernel=3"]))
    assert errors(pcf.outputs, truth)["rmse"] > e["rmse"]


def _penumbra_widths(result, xs):
    """The world width over which V goes from 0.1 to 0.9 across the shadow's side edge (z > 0),
    on ground lines at each x."""
    P, V, A = result.outputs["P"], result.outputs["V"], result.outputs["A"]
    ground = (A > 0) & (np.abs(P[..., 1]) < 1e-4)
    widths = []
    for x in xs:
        line = ground & (np.abs(P[..., 0] - x) < 0.02) & (P[..., 2] > 0)
        z, v = P[..., 2][line], V[line]
        order = np.argsort(z)
        z, v = z[order], np.maximum.accumulate(v[order])  # V rises leaving the shadow
        widths.append(np.interp(0.9, v, z) - np.interp(0.1, v, z))
    return np.array(widths)


def test_penumbra_widens_away_from_the_contact(gpu, tmp_path):
    scene = top_down_scene(tmp_path)
    result, _ = render(str(scene), ["shadow_map_size=512"], size=(320, 320))
    xs = [0.55, 0.9, 1.3, 1.8]
    widths = _penumbra_widths(result, xs)
    job = headless.Job.make("filter_size", str(scene), (320, 320), 0.0, ["shadow_map_size=512"])
    truth_w = _penumbra_widths(type("R", (), {"outputs": reference(job, gpu, samples=64)})(), xs)
    # Wider from the contact to the far end, as the truth's; and at each line within 15 % of it
    # (between 0.9 and 1.3 m the truth's width grows by 2 % only).
    for w in (widths, truth_w):
        assert w[0] < w[2] < w[3], (widths, truth_w)
    assert np.abs(widths / truth_w - 1).max() <= 0.15, (widths, truth_w)


def test_light_size_zero_is_step_one(gpu):
    soft, _ = render("default", ["light_size=0"])  # the exact test, no screen march (a hard light's)
    hard, _ = render("default", ["shadow_map_size=512"], step="shadow_map")  # step 4's map size
    assert np.abs(soft.outputs["V"] - hard.outputs["V"]).max() <= 1e-3
    skipped = {p.kind for p, status, _ in soft.passes if status == "skipped"}
    assert {"basis", "filter"} <= skipped


def far_blockers_scene(tmp_path):
    """A sphere a metre above the ground and one resting on it, under a rect light."""
    return scenes.write_scene(tmp_path, "far.toml", scenes.camera([0.0, 2.5, 5.0], [0.0, 0.5, 0.0], fov=50),
                              [scenes.ground(8.0), scenes.sphere(0.5, [0.0, 1.6, 0.0]),
                               scenes.sphere(0.4, [-1.5, 0.4, 0.5])],
                              [scenes.rect_light([1.0, 6.0, 2.0], 1.0, 60, target=[0.0, 0.0, 0.0])])


def test_screen_contact_makes_no_blocker_of_its_own(gpu, tmp_path):
    """The screen's march (glsl/common/screen_contact.glsl, its default 8 steps) darkens only
    where a surface stands within its reach in front of the point: on a ground under a sphere a
    metre up and beside a sphere resting on it, the ground and the spheres never occlude
    themselves, nor the upper sphere the ground. What it changes is the crevice where the
    resting sphere meets the ground (closer than a few texels of a coarse map), only darker,
    and nearer the truth."""
    path = far_blockers_scene(tmp_path)
    on, _ = render(str(path), ["shadow_map_size=128"], size=(320, 240))
    off, _ = render(str(path), ["screen_contact=0", "shadow_map_size=128"], size=(320, 240))
    d = on.outputs["V"] - off.outputs["V"]
    assert d.max() <= 1e-6  # never lighter
    changed = np.abs(d) > 1e-3
    assert 0 < changed.sum() <= 0.002 * d.size, changed.sum()
    p = on.outputs["P"][changed]
    # The ground under the resting sphere's rim alone (its radius 0.4 m, a map texel 6 cm).
    assert (np.linalg.norm(p - np.array([-1.5, 0.0, 0.5]), axis=1) <= 0.5).all()
    assert (np.abs(p[:, 1]) < 1e-3).all()
    # And there it is nearer the ray-cast truth: the map's texels lit what is in shadow.
    job = headless.Job.make("filter_size", str(path), (320, 240), 0.0, ["shadow_map_size=128"])
    truth = reference(job, gpu, 64)["V"][changed]
    before, after = np.abs(off.outputs["V"][changed] - truth), np.abs(on.outputs["V"][changed] - truth)
    assert after.mean() < 0.6 * before.mean(), (after.mean(), before.mean())


def slab_scene(tmp_path, ground, slab, height, casts, light_y, light_w):
    """A box of extents `slab` at `height` over the ground, under a square rect light of width
    `light_w` at `light_y` facing down; either the ground or the box may cast no shadow."""
    return scenes.write_scene(tmp_path, "case.toml", scenes.camera([0.0, 1.5, 6.5], [0.0, 0.5, 0.0], fov=50),
                              [scenes.ground(casts_shadows=ground),
                               scenes.box(slab, [0.0, height, 0.0], casts_shadows=casts)],
                              [scenes.rect_light([0.0, light_y, 0.0], light_w, 2.0, name="key")])


@pytest.mark.parametrize("case, fmt", [
    ("no blockers", dict(ground=False, slab=[1, 0.2, 1], height=2.0, casts=False, light_y=5.0, light_w=1.0)),
    ("everything blocked", dict(ground=True, slab=[8, 0.2, 8], height=3.0, casts=True, light_y=5.0, light_w=1.0)),
    ("blocker at the near plane", dict(ground=True, slab=[1, 0.2, 1], height=4.85, casts=True, light_y=5.0, light_w=1.0)),
    ("light larger than the scene", dict(ground=True, slab=[1, 0.2, 1], height=1.0, casts=True, light_y=5.0, light_w=20.0)),
])
def test_hard_cases_are_finite_and_bounded(gpu, tmp_path, case, fmt):
    scene = slab_scene(tmp_path, **fmt)
    for filt in ("sat", "mip"):
        result, _ = render(str(scene), [f"filter={filt}", "light_size=4" if "larger" in case else "light_size=1"])
        v, ground = check_hard_case(result, case)
