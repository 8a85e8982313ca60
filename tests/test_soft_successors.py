"""The area-light rivals of step 4: PCSS (step 11) and moment soft shadows (step 12), against
Embree on the area-light scenes, and their per-pixel estimates against numpy re-computations
from the frame's own read-backs."""

import numpy as np
import pytest

from lesson_app import headless
from lesson_app.accuracy.metrics import case_metrics
from lesson_app.reference.truth import reference
from oracles import check_hard_case, light_samples

SIZE = (200, 120)


def render(step, scene, sets=(), size=SIZE, preset=None):
    job = headless.Job.make(step, scene, size, 0.0, list(sets), preset)
    result = headless.render(job)
    debug = result.frame.read_target("light_debug")  # before the next render reuses the pool
    return result, job, debug


@pytest.fixture(scope="module")
def truths():
    """The area light's ray-cast truth per scene (every step here sees the light at light_size 1)."""
    gpu, cache = headless.shared_gpu(), {}

    def get(scene):
        if scene not in cache:
            cache[scene] = reference(headless.Job.make("pcss", scene, SIZE, 0.0, []), gpu, samples=64)
        return cache[scene]
    return get


def figures(result, truth):
    return case_metrics(result.outputs["V"], truth["V"], truth["A"], truth["E"])


# --- PCSS ---------------------------------------------------------------------------------------

# Bounds a little above today's figures. PCSS reads its search again over the penumbra its first
# z_avg gives (without, on gap_1 the plate's texels on the light's side, nearer than its edge,
# widen the penumbra: 0.080, against 0.041 with); moment soft shadows place the lit texels at the receiver's depth in
# their blocker estimate, and on the default scene the pole's shadow stays too hard (0.15).
@pytest.mark.parametrize("step, scene, rmse, leak", [
    ("pcss", "contact", 0.05, 0.02), ("pcss", "gap_1", 0.05, 0.02), ("pcss", "default", 0.075, 0.03),
    ("moment_soft", "contact", 0.11, 0.04), ("moment_soft", "gap_1", 0.19, 0.10),
    ("moment_soft", "default", 0.19, 0.10)])
def test_against_embree(gpu, truths, step, scene, rmse, leak):
    truth = truths(scene)
    f = figures(render(step, scene)[0], truth)
    assert f["umbra_pixels"] > 100 and f["shadow_pixels"] > 1000
    assert f["shadow_rmse"] <= rmse and f["leak"] <= leak, f
    assert f["mean_v_lit"] >= 0.995, f  # no self-shadowing, no speckles on lit ground
    # The point light's hard shadow (PCF on the centre's map) is further from the truth, over
    # the same region (but on gap_1, whose penumbrae are a texel wide).
    hard = figures(render("pcf", scene, ["kernel=3", "shadow_map_size=512"])[0], truth)
    assert hard["lit_rmse"] > f["lit_rmse"] * 1.2 or scene == "gap_1", (hard, f)


# The contact scene's box and ground under a sun 4 degrees wide instead of its rect light.
SUN = '[[lights]]\nname = "key"\ntype = "directional"\ndirection = [0.5, -1.0, 0.3]\nangle = 4.0\nintensity = 3.0\n'


@pytest.mark.parametrize("step", ["pcss", "moment_soft"])
def test_a_sun_of_angular_size(gpu, tmp_path, step):
    """A directional light 4 degrees wide: the orthographic map's branch of the geometry (search
    region tan a (z_r - n), penumbra tan a (z_r - z_b)) and of PCSS's receiver plane."""
    from lesson_app.resources import scenes_dir

    contact = (scenes_dir() / "contact.toml").read_text()
    scene = tmp_path / "sun.toml"
    scene.write_text(contact[:contact.index("[[lights]]")] + SUN)
    job = headless.Job.make(step, str(scene), SIZE, 0.0, [])
    truth = reference(job, gpu, samples=64)
    f = figures(headless.render(job), truth)
    hard = figures(headless.render(headless.Job.make("shadow_map", str(scene), SIZE, 0.0, [])), truth)
    assert f["umbra_pixels"] > 100 and f["shadow_rmse"] <= 0.08 and f["leak"] <= 0.02, f
    assert hard["shadow_rmse"] > 2 * f["shadow_rmse"], (hard, f)


def _receiver_plane(frame, light, P, N, d, depth_bias, n_map):
    """As glsl/11_pcss/visibility.frag's receiver_at: the depth of each point's tangent plane
    where the light's ray through a texel's centre meets it, minus the bias the point has (its
    one texel's, at most 4 texels' depth past the constant: receiver_plane.glsl's
    plane_test_bias)."""
    fr = frame.frusta[light]
    Pv = np.c_[P, np.ones(len(P))] @ fr.view
    Pv = Pv[:, :3] / Pv[:, 3:]
    Nv = N @ fr.view[:3, :3]
    own = fr.depth(P)
    bias = np.minimum(own - d, depth_bias + 4.0 * fr.texel_world(P, n_map) / (fr.far - fr.near))
    unproject = np.linalg.inv(fr.proj)

    def at(texels, n):
        ndc = (np.floor(texels) + 0.5) / n * 2 - 1
        h = np.c_[ndc, -np.ones(len(ndc)), np.ones(len(ndc))] @ unproject
        q = h[:, :3] / h[:, 3:]
        qn = (q * Nv).sum(1)
        with np.errstate(divide="ignore", invalid="ignore"):
            z = -q[:, 2] * (Pv * Nv).sum(1) / qn
        z = np.where((np.abs(qn) < 1e-6) | ~(z > 0), own * (fr.far - fr.near) + fr.near, z)
        return (z - fr.near) / (fr.far - fr.near) - bias
    return at


def test_pcss_blocker_average_against_numpy(gpu):
    """The blocker search (glsl/11_pcss/visibility.frag blockers()) on a grid: n_s x n_s samples
    over the box of 2 r texels, each for 1 / n_s^2 of its area, and the point's own 3 x 3 texels,
    each for one texel; the blockers those in front of the receiver's plane. Then the search
    again over the region a blocker at that z_avg shadows from (layer_visibility): the
    penumbra's, which is the search region scaled by n (z_r - z_b) / (z_b (z_r - n)) (similar
    triangles, common/area_light.glsl), at least a texel."""
    result, job, debug = render("pcss", "contact", ["shadow_map_size=256", "sampling=grid"])
    k = job.knobs
    frame = result.frame
    seen, texel, d, zmap, uv = light_samples(frame, "key", k["slope_bias"], k["depth_bias"], 0.0)
    pos = frame.read_target("gbuffer_position")[::-1][seen][:, :3].astype(np.float64)
    nrm = frame.read_target("gbuffer_normal")[::-1][seen][:, :3].astype(np.float64)
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    dbg = debug[::-1][seen]
    z_gpu, share_gpu, rx, z_edge_gpu = dbg[:, 0], dbg[:, 1], dbg[:, 2], dbg[:, 3]
    fr, n, ns = frame.frusta["key"], zmap.shape[0], k["search_samples"]
    assert not fr.ortho
    z_r = fr.near + (fr.far - fr.near) * fr.depth(pos)  # world, along the axis
    has = np.flatnonzero(share_gpu > 0)
    assert len(has) > 300
    idx = has[:: max(len(has) // 200, 1)]
    cells = (np.stack(np.meshgrid(np.arange(ns), np.arange(ns)), -1).reshape(-1, 2) + 0.5) / ns
    around = np.stack(np.meshgrid(np.arange(-1, 2), np.arange(-1, 2)), -1).reshape(-1, 2)

    def search(pix, r):
        """(share, z_avg) over the box of half size r, or None where float32 may decide a
        sample's texel or a test the other way."""
        area = 4 * r[0] * r[1]
        p = np.r_[uv[pix] * n + (cells - 0.5) * (2 * r), np.floor(uv[pix] * n) + 0.5 + around]
        w = np.r_[np.full(ns * ns, area / ns ** 2), np.ones(9)]
        if (np.abs(p - np.round(p)) < 1e-3).any():
            return None  # float32 may floor a sample on a texel's edge into its neighbour
        t = np.floor(p).astype(int)
        inside = ((t >= 0) & (t < n)).all(1)
        z = np.full(len(p), -1.0)
        z[inside] = zmap[t[inside, 1], t[inside, 0]]
        z[z >= 1.0] = -1.0  # the cleared map: no caster
        plane = _receiver_plane(frame, "key", pos[pix:pix + 1], nrm[pix:pix + 1], d[pix:pix + 1],
                                k["depth_bias"], n)(p, n)
        if (np.abs(z - plane) < 1e-4).any():
            return None  # a tie float32 may decide the other way
        blocker = (z >= 0) & (z < plane)  # outside the map or no caster: no blocker
        z_avg = min((w * z)[blocker].sum() / w[blocker].sum(), d[pix]) if blocker.any() else None
        return (w * blocker).sum() / w.sum(), z_avg

    checked = refined = 0
    for pix in idx:
        # The search box's half height: its width's, in texels of the window's height.
        r = np.array([rx[pix], min(rx[pix] * fr.half_extent[0] / fr.half_extent[1], n)])
        first = search(pix, r)
        if first is None:
            continue
        # One layer here (the contact's blockers lie within 4 times each other's distance).
        assert first[0] == pytest.approx(share_gpu[pix], rel=1e-4, abs=1e-7)
        assert z_gpu[pix] == pytest.approx(first[1], abs=1e-4)
        checked += 1
        z_b = max(fr.near + (fr.far - fr.near) * z_gpu[pix], fr.near)
        scale = fr.near * (z_r[pix] - z_b) / (z_b * (z_r[pix] - fr.near))
        second = search(pix, np.clip(r * scale, 1.0, r))
        if second is None or abs(scale * r.min() - 1.0) < 1e-3:
            continue
        assert z_edge_gpu[pix] == pytest.approx(first[1] if second[1] is None else second[1], abs=1e-4)
        refined += 1 if second[1] is not None and abs(second[1] - first[1]) > 1e-3 else 0
    assert checked > 100 and refined > 20, (checked, refined)
    # Why the plane: where the GPU finds no blocker, the same samples against the point's own
    # depth find "blockers" on a good share of the ground, its own nearer texels.
    clear = np.flatnonzero(share_gpu == 0)[::50]
    naive = []
    for pix in clear:
        r = np.array([rx[pix], min(rx[pix] * fr.half_extent[0] / fr.half_extent[1], n)])
        t = np.floor(uv[pix] * n + (cells - 0.5) * (2 * r)).astype(int)
        inside = ((t >= 0) & (t < n)).all(1)
        z = zmap[t[inside, 1], t[inside, 0]]
        naive.append(((z < 1.0) & (z < d[pix])).any())
    assert len(clear) > 50 and np.mean(naive) > 0.2, np.mean(naive)


def test_pcss_presets_do_what_they_say(gpu, truths):
    truth = truths("contact")
    out = {p: render("pcss", "contact", preset=p)[0] for p in ("banding", "noise", "banding_fixed")}
    V = {p: r.outputs["V"] for p, r in out.items()}
    penumbra = (truth["V"] > 0.05) & (truth["V"] < 0.95) & (truth["A"] > 0)
    assert penumbra.sum() > 200
    # A grid of n_f x n_f samples gives V in steps of 1 / n_f^2: 4 x 4, at most 17 levels.
    levels = {p: len(np.unique(np.round(v[penumbra] * 256))) for p, v in V.items()}
    assert levels["banding"] <= 17 < levels["banding_fixed"], levels
    # Jittered per pixel, the bands become noise: across a penumbra a staircase only climbs, and
    # noise goes up and down (the steps between neighbours change sign); the fix is smooth (its
    # steps change little from pixel to pixel), the bands are not.
    three = penumbra[:, 2:] & penumbra[:, 1:-1] & penumbra[:, :-2]

    def reversals(v):
        d = np.diff(v, axis=1)
        return ((d[:, 1:] * d[:, :-1]) < -1e-6)[three].mean()

    def curvature(v):
        return np.abs(np.diff(v, 2, axis=1))[three].mean()
    assert reversals(V["noise"]) > 3 * reversals(V["banding"]), {p: reversals(v) for p, v in V.items()}
    assert curvature(V["banding_fixed"]) < 0.5 * curvature(V["banding"]), {p: curvature(v) for p, v in V.items()}
    # And the fix is nearer the truth than either.
    rmse = {p: figures(r, truth)["shadow_rmse"] for p, r in out.items()}
    assert rmse["banding_fixed"] < min(rmse["banding"], rmse["noise"]), rmse


def test_pcss_light_size_zero_is_step_one(gpu):
    soft = render("pcss", "default", ["light_size=0"])[0]
    hard = render("shadow_map", "default", ["shadow_map_size=512"])[0]  # step 11's map size
    assert np.abs(soft.outputs["V"] - hard.outputs["V"]).max() <= 1e-3


# --- moment soft shadows ------------------------------------------------------------------------

def _msm_matrices():
    """Step 10's optimised quantisation, read from its shader (the one source of the numbers):
    encode b -> b Theta + (offset, 0, 0, 0), decode with Theta's inverse."""
    import re

    from lesson_app.resources import glsl_dir

    text = (glsl_dir() / "10_msm" / "msm.glsl").read_text()

    def matrix(name):
        body = re.search(rf"const mat4 {name} = mat4\((.*?)\);", text, re.S).group(1)
        return np.array([float(x) for x in body.replace("\n", " ").split(",")]).reshape(4, 4)
    offset = float(re.search(r"const float MSM_OFFSET = ([0-9.e-]+);", text).group(1))
    return matrix("MSM_THETA"), matrix("MSM_THETA_INV"), offset


def msm_hamburger(b, zf, bias):
    """glsl/10_msm/msm.glsl's msm_hamburger in float64, rows of b (N, 4) against zf (N,)."""
    b = (1 - bias) * b + bias * 0.5
    d22 = b[:, 1] - b[:, 0] ** 2
    l32 = (b[:, 2] - b[:, 0] * b[:, 1]) / d22
    d33 = b[:, 3] - b[:, 1] ** 2 - l32 ** 2 * d22
    y2 = (zf - b[:, 0]) / d22
    y3 = (zf ** 2 - b[:, 1] - l32 * (zf - b[:, 0])) / d33
    c3 = y3
    c2 = y2 - l32 * c3
    c1 = 1 - b[:, 0] * c2 - b[:, 1] * c3
    p, q = c2 / c3, c1 / c3
    r = np.sqrt(np.maximum(0.25 * p * p - q, 0))
    z2, z3 = -0.5 * p - r, -0.5 * p + r
    with np.errstate(divide="ignore", invalid="ignore"):
        mid = (zf * z3 - b[:, 0] * (zf + z3) + b[:, 1]) / ((z3 - z2) * (zf - z2))
        far = 1 - (z2 * z3 - b[:, 0] * (z2 + z3) + b[:, 1]) / ((zf - z2) * (zf - z3))
    g = np.where(zf <= z2, 0.0, np.where(zf <= z3, mid, far))
    return np.clip(1 - g, 0, 1)


def _box_means(values, uv, r, n):
    """The mean of per-texel `values` (n, n, C) over each box of half size r (texels, fractional)
    at uv, shrunk about its centre at the map's edge (area_light.glsl's inside_radius): the
    overlap-weighted sum, which the table's bilinear prefix sums give exactly."""
    c = np.clip(uv, 0, 1) * n
    r = np.maximum(np.minimum(r, np.minimum(c, n - c) - 0.5), 0)
    lo = np.clip(uv * n - r - 0.5, 0, n - 1e-3)
    hi = np.clip(uv * n + r + 0.5, lo + 1e-3, n)
    i = np.arange(n)
    out = []
    for (lx, ly), (hx, hy) in zip(lo, hi):
        wx = np.clip(np.minimum(hx, i + 1) - np.maximum(lx, i), 0, None)
        wy = np.clip(np.minimum(hy, i + 1) - np.maximum(ly, i), 0, None)
        xs, ys = np.flatnonzero(wx), np.flatnonzero(wy)
        w = np.outer(wy[ys], wx[xs])
        out.append(np.tensordot(w, values[np.ix_(ys, xs)], axes=([0, 1], [0, 1])) / w.sum())
    return np.array(out)


def test_moment_soft_against_numpy_from_the_read_back_table(gpu):
    """The blocker estimate and the 4MSM bound recomputed in float64 from the read-back summed-
    area table (its per-texel fixed-point moments, by differences), against the GPU's; and the
    same from exact moments of the read-back depth map: what the table's fixed point costs."""
    # The moments alone: the contact test's exact 3 x 3 and the screen's march (step 4's, tested
    # there) are off.
    result, job, debug = render("moment_soft", "contact", ["shadow_map_size=256", "contact_texels=0",
                                                           "screen_contact=0"])
    k, frame = job.knobs, result.frame
    bias = k["moment_bias"]
    theta, theta_inv, offset = _msm_matrices()
    sat = frame.targets["sat"]
    n = sat.size[0]
    table = np.frombuffer(sat.read(), dtype="u4").reshape(n, n, 4).astype(np.int64)
    padded = np.zeros((n + 1, n + 1, 4), np.int64)
    padded[1:, 1:] = table
    q = (padded[1:, 1:] - padded[:-1, 1:] - padded[1:, :-1] + padded[:-1, :-1]) % 2 ** 32
    scale, (lo, hi) = frame.values["sat_scale"], frame.values["sat_range"]
    seen, texel, d0, zmap, uv = light_samples(frame, "key", k["slope_bias"], k["depth_bias"], 0.0)
    z = zmap.astype(np.float64)
    exact = np.stack([z, z ** 2, z ** 3, z ** 4], -1)
    # The table holds what the basis shader wrote, quantised: check that first (the transform's
    # coefficients reach 82, and float32 on the GPU rounds some values one step the other way).
    encoded = exact @ theta + np.array([offset, 0, 0, 0])
    expected = np.floor((np.clip(encoded, lo, hi) - lo) / (hi - lo) * scale + 0.5)
    assert np.mean(np.abs(q - expected) > 1) == 0 and np.mean(q != expected) < 0.02

    stored = q / scale * (hi - lo) + lo  # per texel, in the encoded basis

    def decoded(means):
        return (means - np.array([offset, 0, 0, 0])) @ theta_inv

    dbg = debug[::-1][seen]
    z_gpu, share_gpu, rx, px = dbg[:, 0], dbg[:, 1], dbg[:, 2], dbg[:, 3]
    V_gpu = result.outputs["V"][::-1][seen]
    fr = frame.frusta["key"]
    aspect = fr.half_extent[0] / fr.half_extent[1]
    shadowed = np.flatnonzero((share_gpu >= 0.02) & (px > 0.5))
    assert len(shadowed) > 300
    idx = shadowed[:: max(len(shadowed) // 300, 1)]
    search = np.stack([rx[idx], np.minimum(rx[idx] * aspect, n)], 1)
    # The search's two receiver depths (common/blocker_search.glsl): past the slope of the whole
    # region, then, where that finds nothing, past one texel's.

    def receiver(reach):  # the biased depth at the chosen pixels for kernels of that reach
        full = np.zeros(len(d0))
        full[idx] = reach
        return light_samples(frame, "key", k["slope_bias"], k["depth_bias"], full)[2][idx]
    d_region, d_texel = receiver(search.max(1)), receiver(1.0)
    b_sat = decoded(_box_means(stored, uv[idx], search, n))
    b_exact = _box_means(exact, uv[idx], search, n)

    def estimate(b):
        g = 1 - msm_hamburger(b, d_region, bias)
        d = np.where(g >= 0.02, d_region, d_texel)
        g = np.where(g >= 0.02, g, 1 - msm_hamburger(b, d_texel, bias))
        return g, np.clip((b[:, 0] - (1 - g) * d) / np.maximum(g, 1e-12), 0, d)

    g_sat, z_sat = estimate(b_sat)
    assert np.abs(g_sat - share_gpu[idx]).max() <= 2e-3
    assert np.abs(z_sat - z_gpu[idx]).max() <= 2e-3
    # The bound over the filter's box (its half size from the GPU's own z_avg, checked above).
    penumbra = np.stack([px[idx], px[idx] * aspect], 1)
    d_pen = receiver(penumbra.max(1))
    v_sat = msm_hamburger(decoded(_box_means(stored, uv[idx], penumbra, n)), d_pen, bias)
    assert np.abs(v_sat - V_gpu[idx]).max() <= 3e-3
    # What the fixed point costs: the same from exact float64 moments.
    g_exact, z_exact = estimate(b_exact)
    v_exact = msm_hamburger(_box_means(exact, uv[idx], penumbra, n), d_pen, bias)
    dv = np.abs(v_sat - v_exact)
    print(f"fixed point against exact moments, {len(dv)} pixels: |dV| median {np.median(dv):.2e}, "
          f"99th {np.percentile(dv, 99):.2e}, max {dv.max():.2e}; |dz_avg| max {np.abs(z_sat - z_exact).max():.2e}")
    assert np.percentile(dv, 99) <= 0.02 and np.abs(z_sat - z_exact).max() <= 0.01, \
        (np.percentile(dv, [50, 90, 99, 100]), np.abs(z_sat - z_exact).max())
    # The bound's promise, from exact moments with almost no bias: of the filter's texels the
    # 4MSM V is never below the share that is truly lit (it bounds the shadow from below).
    lit_share = np.array([_box_means((z >= dp)[..., None] * 1.0, uv[i:i + 1], penumbra[j:j + 1], n)[0, 0]
                          for j, (i, dp) in enumerate(zip(idx, d_pen))])
    v_bound = msm_hamburger(_box_means(exact, uv[idx], penumbra, n), d_pen, 1e-9)
    assert (v_bound >= lit_share - 1e-4).mean() >= 0.99, np.sort(v_bound - lit_share)[:5]


def test_moment_soft_presets_do_what_they_say(gpu, truths):
    truth = truths("gap_1")
    lit = (truth["V"] > 0.999) & (truth["A"] > 0) & (truth["E"] > 0)
    # The moment bias alone: the contact test (whose 3 x 3 texels grey a few lit pixels beside a
    # contact shadow, as step 4's do) is off.
    out = {p: render("moment_soft", "gap_1", ["contact_texels=0"], preset=p)[0] for p in (None, "bias_low", "bias_high")}
    speckles = {p: int((r.outputs["V"][lit] < 0.9).sum()) for p, r in out.items()}
    assert speckles[None] <= 2 and speckles["bias_low"] >= 20, speckles
    leak = {p: figures(r, truth)["leak"] for p, r in out.items()}
    assert leak["bias_high"] > 2 * leak[None] + 0.05, leak


# --- the bench group ----------------------------------------------------------------------------

def test_soft_bench_group_quick(tmp_path):
    import json

    from lesson_app import cli

    assert cli.main(["bench", "--only", "soft", "--quick", "--out", str(tmp_path)]) == 0
    out = json.loads((tmp_path / "soft.json").read_text())
    assert "| moment soft (4MSM) |" in (tmp_path / "soft.md").read_text()
    assert (tmp_path / "soft.png").stat().st_size > 5000  # RMSE against bytes and against time
    rows = {r["method"]: r for r in out["rows"]}
    # Bytes a texel from the declarations: step 4 keeps 17 RGBA32F layers at M = 16 (8 + 8 + 1)
    # and their uint32 table; moment soft one layer and its table; PCSS the depth map alone.
    assert rows["step 4 (CSM, M = 16)"]["bytes_per_texel"]["total"] == 4 + 2 * 17 * 16
    assert rows["moment soft (4MSM)"]["bytes_per_texel"]["total"] == 4 + 2 * 16
    assert rows["PCSS 8x8 / 16x16"]["bytes_per_texel"]["total"] == 4
    # PCSS's cost grows with its samples: 1280 lookups a pixel against 25 (a ratio, one run).
    few, many = (rows[m]["pass_ms"]["visibility"] for m in ("PCSS 3x3 / 4x4", "PCSS 16x16 / 32x32"))
    assert many > 3 * few, (few, many)
    scene = out["meta"]["scenes"][0]
    assert all(0 <= r[scene]["shadow_rmse"] <= 1 for r in out["rows"])


# --- hard cases ---------------------------------------------------------------------------------

@pytest.mark.parametrize("step", ["pcss", "moment_soft"])
@pytest.mark.parametrize("case", ["no blockers", "everything blocked", "blocker at the near plane",
                                  "light larger than the scene", "point light"])
def test_hard_cases_are_finite_and_bounded(gpu, tmp_path, step, case):
    """Step 4's hard cases (tests/test_step4_filter_size.py's slab scenes) for its rivals."""
    from test_step4_filter_size import slab_scene

    fmt = {"no blockers": dict(ground=False, slab=[1, 0.2, 1], height=2.0, casts=False),
           "everything blocked": dict(ground=True, slab=[8, 0.2, 8], height=3.0, casts=True),
           "blocker at the near plane": dict(ground=True, slab=[1, 0.2, 1], height=4.85, casts=True),
           }.get(case, dict(ground=True, slab=[1, 0.2, 1], height=1.0, casts=True))
    scene = slab_scene(tmp_path, **fmt, light_y=5.0, light_w=20.0 if "larger" in case else 1.0)
    size = {"light larger than the scene": "light_size=4", "point light": "light_size=0"}.get(case, "light_size=1")
    result = render(step, str(scene), [size])[0]
    v, ground = check_hard_case(result, case)
    if case == "point light":  # a hard shadow: V is 0 or 1 on the ground
        assert np.mean((v[ground] > 0.02) & (v[ground] < 0.98)) < 0.01
