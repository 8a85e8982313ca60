"""Steps 7-10, CSM's filterable successors (VSM, ESM, EVSM, MSM), against numpy and Embree:

- the filter: the moments the GPU filtered equal numpy's filter of the read-back depth map;
- the reconstruction: each method's test, written again in numpy (float64, its own algebra:
  MSM's Hankel system by numpy.linalg.solve, not the shader's Cholesky), evaluated on the
  moments read back from the GPU (blurred images, or box means decoded from the summed-area
  table's uint words) at the receiver's depth, equals the step's V;
- visibility against the ray-cast truth (lesson_app/reference, Embree) on hard cases, with
  bounds a wrong method would not meet;
- the presets provoke and fix what they say, measured against the same truth."""

import numpy as np
import pytest

from lesson_app import headless
from lesson_app.accuracy import metrics
from lesson_app.passes.filters import sat_scale
from lesson_app.reference.truth import reference
from oracles import light_samples, on_texel_edge

SIZE = (200, 120)


def render(step, scene="default", assignments=(), preset=None, size=SIZE):
    job = headless.Job.make(step, scene, size, 0.7 if scene == "default" else 0.0, list(assignments),
                            preset=preset)
    return job, headless.render(job)


def read_layer(tex) -> np.ndarray:
    """Layer 0 of a basis-like texture array as (h, w, channels) float64, whatever its format."""
    w, h, layers = tex.size
    dtype = {"f4": np.float32, "nu2": np.uint16, "u4": np.uint32}[tex.dtype]
    arr = np.frombuffer(tex.read(), dtype=dtype).reshape(layers, h, w, tex.components)[0]
    return arr.astype(np.float64) / 65535.0 if tex.dtype == "nu2" else arr


def sat_box_means(table, texel, r, value_range):
    """Box means over the (2r + 1)^2 texels around each texel, clamped to the map, decoded from
    the uint table as sat.glsl does, in uint32 arithmetic that wraps, then float64."""
    w, h, layers = table.size
    t = np.frombuffer(table.read(), dtype=np.uint32).reshape(layers, h, w, 4)[0]
    lo = np.clip(texel - r, 0, [w - 1, h - 1])
    hi = np.clip(texel + r, 0, [w - 1, h - 1])

    def at(x, y):
        out = np.zeros((len(x), 4), np.uint32)
        ok = (x >= 0) & (y >= 0)
        out[ok] = t[y[ok], x[ok]]
        return out

    with np.errstate(over="ignore"):
        s = (at(hi[:, 0], hi[:, 1]) - at(lo[:, 0] - 1, hi[:, 1]) - at(hi[:, 0], lo[:, 1] - 1)
             + at(lo[:, 0] - 1, lo[:, 1] - 1))
    area = ((hi - lo + 1).prod(1))[:, None]
    lo_v, hi_v = value_range
    return (hi_v - lo_v) * s.astype(np.float64) / (sat_scale(w, h) * area) + lo_v


def samples(job, result):
    """Per pixel seen: the filtered moments at its texel (from the GPU), its receiver depth d,
    the depth map, its texel and a mask of pixels the float32 texel lookup may differ on."""
    k = job.knobs
    r = k["kernel"] // 2
    seen, texel, d, zmap, uv = light_samples(result.frame, "key", k["slope_bias"], k["depth_bias"], r)
    n = zmap.shape[0]
    if k["filter"] == "sat":
        layout = result.frame.values["basis_layout"]
        m = sat_box_means(result.frame.targets["sat"], texel, r, layout.value_range)
        m = m[:, :layout.components]  # the table has four words a texel whatever the basis has
    else:
        m = read_layer(result.frame.targets["filtered"])[texel[:, 1], texel[:, 0]]
    inner = ((texel >= r) & (texel <= n - 1 - r)).all(1) & ~on_texel_edge(uv, n)
    inside = ((uv >= 0) & (uv <= 1)).all(1)
    return seen, m, d, zmap, texel, inner & inside


def box_filter(values, texel, r):
    """numpy's k x k box mean (clamped to the edge, as the blur) of per-texel values (h, w, c)."""
    n = values.shape[0]
    acc = 0.0
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            acc = acc + values[np.clip(texel[:, 1] + dy, 0, n - 1), np.clip(texel[:, 0] + dx, 0, n - 1)]
    return acc / (2 * r + 1) ** 2


# --- the methods in numpy --------------------------------------------------------------------------
def chebyshev(mu, m2, t, min_variance, bleed):
    var = np.maximum(m2 - mu * mu, min_variance)
    p = np.where(t <= mu, 1.0, var / (var + (t - mu) ** 2))
    return np.clip((p - bleed) / (1 - bleed), 0, 1)


def vsm_v(m, d, k):
    return chebyshev(m[:, 0], m[:, 1], d, k["min_variance"], k["bleed_reduction"])


def esm_exponent(k, n):
    if k["filter"] == "blur":
        return k["esm_c"]
    if k["filter"] == "sat":
        # 2^32 / texels: the shader's float32 of (2^32 - 1) / texels, the table's S to 1e-9
        return min(k["esm_c"], np.log(0.02 * min(2.0 ** 32 / n ** 2, 2 ** 22)))
    return min(k["esm_c"], 80.0)


def esm_v(m, d, k, n):
    c = esm_exponent(k, n)
    e = c * (m[:, 0] - d) if k["filter"] == "blur" else np.log(np.maximum(m[:, 0], 1e-38)) + c * (1 - d)
    return np.clip(np.exp(np.minimum(e, 0)), 0, 1)


def evsm_warp(z, k):
    cp, cn = min(k["exponent_pos"], 42.0), min(k["exponent_neg"], 42.0)
    zt = 2 * z - 1
    return np.exp(cp * zt), -np.exp(-cn * zt), cp, cn


def evsm_v(m, d, k):
    x, y, cp, cn = evsm_warp(d, k)
    mv, b = k["min_variance"], k["bleed_reduction"]
    v = chebyshev(m[:, 0], m[:, 1], x, mv * (2 * cp * x) ** 2, b)
    if k["moments"] == "4":
        v = np.minimum(v, chebyshev(m[:, 2], m[:, 3], y, mv * (2 * cn * y) ** 2, b))
    return v


THETA = np.array([[-2.07224649, 13.7948857237, 0.105877704, 9.7924062118],
                  [32.23703778, -59.4683975703, -1.9077466311, -33.7652110555],
                  [-68.571074599, 82.0359750338, 9.3496555107, 47.9456096605],
                  [39.3703274134, -35.364903257, -6.6543490743, -23.9728048165]])


def msm_v(m, d, k):
    """Hamburger 4MSM (Peters & Klein 2015, Algorithm 2), by numpy.linalg.solve and the
    quadratic's roots from numpy.roots's companion matrix, not the shader's Cholesky."""
    b = m.copy()
    if k["storage"] == "unorm16" and k["optimised_quantisation"]:
        b[:, 0] -= 0.035955884801
        b = b @ np.linalg.inv(THETA)
    b = (1 - k["moment_bias"]) * b + k["moment_bias"] * 0.5
    one = np.ones(len(b))
    B = np.stack([np.stack([one, b[:, 0], b[:, 1]], -1), np.stack([b[:, 0], b[:, 1], b[:, 2]], -1),
                  np.stack([b[:, 1], b[:, 2], b[:, 3]], -1)], -2)
    c = np.linalg.solve(B, np.stack([one, d, d * d], -1)[..., None])[..., 0]
    v = np.empty(len(b))
    for i in range(len(b)):
        z2, z3 = np.sort(np.roots([c[i, 2], c[i, 1], c[i, 0]]).real)
        zf, b1, b2 = d[i], b[i, 0], b[i, 1]
        if zf <= z2:
            g = 0.0
        elif zf <= z3:
            g = (zf * z3 - b1 * (zf + z3) + b2) / ((z3 - z2) * (zf - z2))
        else:
            g = 1 - (z2 * z3 - b1 * (z2 + z3) + b2) / ((zf - z2) * (zf - z3))
        v[i] = np.clip(1 - g, 0, 1)
    return v


# --- the filter and the reconstruction on read-back moments ------------------------------------------
def test_vsm_blur_filters_the_moments_of_the_depth_map(gpu):
    job, result = render("vsm", assignments=["shadow_map_size=256", "kernel=7", "filter=blur"])
    seen, m, d, zmap, texel, inner = samples(job, result)
    want = box_filter(np.stack([zmap, zmap ** 2], -1), texel, 3)
    assert inner.mean() > 0.9
    assert np.abs(m - want)[inner].max() <= 2e-6


@pytest.mark.parametrize("filt", ["blur", "sat"])
def test_vsm_is_chebyshevs_bound_on_the_gpus_moments(gpu, filt):
    job, result = render("vsm", assignments=["shadow_map_size=256", "kernel=7", f"filter={filt}"])
    seen, m, d, zmap, texel, inner = samples(job, result)
    if filt == "sat":  # the table's box means are the moments' box means, to its rounding
        want = box_filter(np.stack([zmap, zmap ** 2], -1), texel, 3)
        assert np.abs(m - want)[inner].max() <= 1 / sat_scale(256, 256)
    v_gpu = result.outputs["V"][::-1][seen]
    v_np = vsm_v(m, d, job.knobs)
    assert (inner & (v_np < 0.99)).sum() > 200  # the comparison covers shadows, not only lit ground
    assert np.abs(v_gpu - v_np)[inner].max() <= 2e-3


def test_vsm_basis_is_the_two_moments_of_the_depth_map(gpu):
    """The mip chain's level 0 is the basis itself: (z, z^2) of every texel."""
    _, result = render("vsm", assignments=["shadow_map_size=128", "filter=mip"])
    basis = read_layer(result.frame.targets["basis"])
    zmap = np.frombuffer(result.frame.targets["shadow_map"].read(), dtype="f4").reshape(basis.shape[:2])
    assert basis.shape[2] == 2
    assert np.array_equal(basis[..., 0], zmap)
    assert np.abs(basis[..., 1] - zmap.astype(np.float64) ** 2).max() <= 1e-7


@pytest.mark.parametrize("filt, c", [("blur", 80.0), ("blur", 250.0), ("sat", 80.0), ("mip", 40.0)])
def test_esm_is_the_exponential_test_on_the_gpus_filtered_image(gpu, filt, c):
    job, result = render("esm", assignments=["shadow_map_size=256", "kernel=7", f"filter={filt}", f"esm_c={c}"])
    seen, m, d, zmap, texel, inner = samples(job, result)
    n = zmap.shape[0]
    k = esm_exponent(job.knobs, n)
    if filt == "blur":  # the log-space blur is numpy's log-sum-exp of the depths, at any c
        e = np.exp(c * (zmap - zmap.max()))[..., None]
        want = zmap.max() + np.log(box_filter(e, texel, 3)[:, 0]) / c
        assert np.abs(m[:, 0] - want)[inner].max() <= 2e-5
    elif filt == "sat":
        assert k < 7.5 and k == pytest.approx(np.log(0.02 * 65536), rel=1e-6)  # the table's cap at 256^2
        want = box_filter(np.exp(k * (zmap - 1))[..., None], texel, 3)[:, 0]
        assert np.abs(m[:, 0] - want)[inner].max() <= 1 / sat_scale(n, n)
    if filt != "mip":
        v_gpu = result.outputs["V"][::-1][seen]
        v_np = esm_v(m, d, job.knobs, n)
        assert (inner & (v_np < 0.5)).sum() > 100
        assert np.isfinite(v_gpu).all()
        assert np.abs(v_gpu - v_np)[inner].max() <= 3e-3


@pytest.mark.parametrize("moments", ["2", "4"])
def test_evsm_is_chebyshev_on_the_warped_moments(gpu, moments):
    job, result = render("evsm", assignments=["shadow_map_size=256", "kernel=5", "filter=blur",
                                              f"moments={moments}"])
    seen, m, d, zmap, texel, inner = samples(job, result)
    assert m.shape[1] == int(moments)  # the declared channel count
    x, y, _, _ = evsm_warp(zmap, job.knobs)
    warped = np.stack([x, x * x, y, y * y], -1)[..., :int(moments)]
    want = box_filter(warped, texel, 2)
    assert (np.abs(m - want) / np.abs(want))[inner].max() <= 1e-5
    v_gpu = result.outputs["V"][::-1][seen]
    v_np = evsm_v(m, d, job.knobs)
    assert (inner & (v_np < 0.5)).sum() > 100
    assert np.abs(v_gpu - v_np)[inner].max() <= 3e-3


@pytest.mark.parametrize("assignments", [["storage=float32"], ["storage=unorm16"],
                                         ["storage=unorm16", "optimised_quantisation=false"],
                                         ["storage=float32", "filter=sat"]])
def test_msm_is_the_hamburger_bound_on_the_gpus_moments(gpu, assignments):
    job, result = render("msm", assignments=["shadow_map_size=256", "kernel=5", "filter=blur", *assignments])
    seen, m, d, zmap, texel, inner = samples(job, result)
    fmt = result.frame.targets["basis"].dtype
    assert fmt == ("nu2" if job.knobs["storage"] == "unorm16" else "f4")
    v_gpu = result.outputs["V"][::-1][seen]
    pick = np.flatnonzero(inner)[::7]  # every 7th pixel: the oracle solves per pixel
    v_np = msm_v(m[pick], d[pick], job.knobs)
    assert (v_np < 0.5).sum() > 20
    # The reconstruction divides by nearly singular pivots; float32 against float64 differs by
    # more at a few pixels on lit planes, so the bound is on the 99th percentile and the mean.
    err = np.abs(v_gpu[pick] - v_np)
    assert np.percentile(err, 99) <= 0.02 and err.mean() <= 2e-3


# --- against the ray-cast truth --------------------------------------------------------------------
def truth_of(job):
    return reference(job, headless.shared_gpu(), 16)


def figures(step, scene, assignments=(), preset=None, size=(128, 96)):
    job, result = render(step, scene, assignments, preset, size)
    truth = truth_of(job)
    return metrics.case_metrics(result.outputs["V"], truth["V"], truth["A"], truth["E"])


@pytest.mark.parametrize("step, shadow_rmse, leak", [("vsm", 0.22, 0.10), ("esm", 0.30, 0.20),
                                                     ("evsm", 0.22, 0.10), ("msm", 0.22, 0.10)])
def test_each_method_finds_the_true_umbra_on_overlapping_casters(gpu, step, shadow_rmse, leak):
    """On the overlap scene (a box under a plate, both in the light's view), against Embree.
    A method that ignored its blockers (V = 1) would have a leak of 1 and an RMSE near 1; one
    that tested the mean depth (V = [d <= E[z]]) would leak where the box's texels pull E[z]
    below the ground's and show no penumbra; the bounds are a margin above what each gives."""
    f = figures(step, "overlap")
    assert f["umbra_pixels"] > 300
    assert f["leak"] <= leak and f["shadow_rmse"] <= shadow_rmse, f
    assert f["mean_v_lit"] >= 0.97, f  # no acne on the lit ground


def test_vsm_light_bleeding_preset_leaks_and_its_fix_reduces_it(gpu):
    """Light bleeding is VSM's leak beyond what filtering alone costs: PCF with the same kernel
    (the exact filtered test) is the reference, so the excess is the Chebyshev bound's."""
    pcf = figures("pcf", "overlap", ["kernel=15"])
    bleeding = figures("vsm", "overlap", preset="light_bleeding")
    fixed = figures("vsm", "overlap", preset="light_bleeding_fixed")
    msm = figures("msm", "overlap", ["kernel=15"])
    assert bleeding["leak"] >= pcf["leak"] + 0.05, (bleeding, pcf)
    assert fixed["leak"] <= pcf["leak"], (fixed, pcf)
    assert msm["leak"] <= bleeding["leak"] - 0.01  # four moments bleed less at the same kernel


def test_vsm_acne_preset_greys_lit_slopes_and_its_fix_lights_them(gpu):
    acne = figures("vsm", "grazing_10", preset="acne")
    fixed = figures("vsm", "grazing_10", preset="acne_fixed")
    assert acne["mean_v_lit"] <= 0.96 and fixed["mean_v_lit"] >= 0.99, (acne, fixed)


def test_esm_contact_leak_preset_leaks_and_its_fix_reduces_it(gpu):
    leak = figures("esm", "gap_2", preset="contact_leak")
    fixed = figures("esm", "gap_2", preset="contact_leak_fixed")
    assert leak["leak"] >= fixed["leak"] + 0.5, (leak, fixed)


def test_evsm_negative_warp_preset_holds_the_umbra(gpu):
    two = figures("evsm", "overlap", preset="positive_only")
    four = figures("evsm", "overlap", preset="positive_only_fixed")
    assert two["leak"] >= four["leak"] + 0.1, (two, four)
    assert two["shadow_rmse"] >= four["shadow_rmse"] + 0.1, (two, four)


def test_msm_bias_and_quantisation_presets(gpu):
    """16-bit moments: almost no bias, or raw moments, cost shadow accuracy on the default
    scene that the paper's bias and its optimised quantisation win back."""
    low = figures("msm", "default", preset="bias_low")
    fixed = figures("msm", "default", preset="bias_fixed")
    assert low["shadow_rmse"] >= fixed["shadow_rmse"] + 0.01, (low, fixed)
    # Raw 16-bit moments cost little on any one scene (0.003 to 0.013 of shadow RMSE at this
    # size), but on every one: summed over three, the optimised quantisation wins 0.02 back.
    raw, optimised = ([figures("msm", scene, preset=p)["shadow_rmse"] for scene in ("default", "gap_2", "teapot")]
                      for p in ("unorm16_raw", "unorm16_optimised"))
    assert all(r > o for r, o in zip(raw, optimised)) and sum(raw) >= sum(optimised) + 0.015, (raw, optimised)


def test_declared_storage_is_what_the_engine_allocates(gpu):
    """Bytes per texel follow the [basis] declarations: VSM 8, ESM 4, EVSM 8 or 16, MSM 16 or 8."""
    want = {("vsm", ()): (2, "f4"), ("esm", ()): (1, "f4"), ("evsm", ("moments=2",)): (2, "f4"),
            ("evsm", ()): (4, "f4"), ("msm", ()): (4, "f4"), ("msm", ("storage=unorm16",)): (4, "nu2")}
    for (step, extra), (comps, dtype) in want.items():
        _, result = render(step, assignments=["shadow_map_size=64", *extra], size=(32, 18))
        tex = result.frame.targets["basis"]
        assert (tex.components, tex.dtype, tex.size[2]) == (comps, dtype, 1), step


# --- the comparison (lesson-app bench --only successors) ------------------------------------------
def test_best_at_equal_bytes_and_time_picks_the_lowest_rmse_of_each_pool():
    from lesson_app.bench.successors import best_at_equal

    rows = [{"method": "a", "bytes_per_texel": 8, "shadow_ms": 10.0, "s": {"rmse": 0.3}},
            {"method": "b", "bytes_per_texel": 8, "shadow_ms": 20.0, "s": {"rmse": 0.2}},
            {"method": "c", "bytes_per_texel": 4, "shadow_ms": 10.5, "s": {"rmse": 0.1}}]
    by_bytes = best_at_equal(rows, "bytes_per_texel", "s")
    assert [(t["bytes_per_texel"], t["best"]) for t in by_bytes] == [(4, "c"), (8, "b")]
    by_time = best_at_equal(rows, "shadow_ms", "s", tolerance=0.1)
    # a budget of 10 ms (+10 %) holds a and c; 20 ms holds all three
    assert [(t["shadow_ms"], t["best"], t["among"]) for t in by_time][0] == (10.0, "c", ["a", "c"])
    assert by_time[-1]["best"] == "c" and len(by_time[-1]["among"]) == 3


def test_successors_bench_writes_its_table_and_measures_every_method(tmp_path, gpu):
    import json
    from types import SimpleNamespace

    from lesson_app.bench import successors

    args = SimpleNamespace(out=str(tmp_path / "b"), quick=True, scene="gap_2", size="64x36", env=None,
                           only="successors")
    out = successors.run(args)
    assert [r["method"] for r in out["rows"]] == [m[0] for m in successors.METHODS]
    by = {r["method"]: r for r in out["rows"]}
    assert [by[m]["bytes_per_texel"] for m in ("PCF k=5", "ESM", "VSM", "MSM 16-bit", "MSM 32-bit", "EVSM4",
                                               "CSM M=4", "CSM M=8", "CSM M=16")] == [4, 4, 8, 8, 16, 16, 32, 64, 128]
    for r in out["rows"]:
        # PCF filters the test's results and SM tests one texel: no basis, no filter pass.
        filtered = r["step"] not in ("pcf", "shadow_map")
        assert set(r["pass_ms"]) >= ({"depth", "basis", "filter", "visibility"} if filtered else {"depth", "visibility"})
        assert all(ms > 0 for ms in r["pass_ms"].values())
        for scene in ("gap_2", "overlap"):
            assert 0 <= r[scene]["rmse"] <= 1 and r[scene]["pixels"] > 0
    data = json.loads((tmp_path / "b" / "successors.json").read_text())
    four = data["equal_bytes"][0]  # SM, PCF and ESM: the depth map's one float, or exp(c z)
    assert four["bytes_per_texel"] == 4 and sorted(four["among"]) == ["ESM", "PCF k=5", "PCF k=5, gather", "SM"]
    assert four["best"] == min((by[m] for m in four["among"]), key=lambda r: (round(r["gap_2"]["rmse"], 4),
                                                                              r["bytes_per_texel"]))["method"]
    text = (tmp_path / "b" / "successors.md").read_text()
    assert "At equal bytes per texel" in text and "| CSM M=4 | 22 | 170 |" in text
    assert (tmp_path / "b" / "successors.png").stat().st_size > 5000


def test_a_store_that_cannot_hold_a_method_is_refused_or_capped_never_silently_wrong(gpu, capsys, tmp_path):
    """EVSM's warped moments fit no fixed range: the summed-area table is refused with the
    knob's one-line message; ESM's exponent above float32's range stays finite in log space."""
    from lesson_app import cli

    assert cli.main(["render", "--step", "evsm", "--set", "filter=sat", "--out", str(tmp_path / "x.png")]) == 2
    assert not (tmp_path / "x.png").exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "filter=sat: choose one of blur, mip" in err[0]
    _, result = render("esm", assignments=["esm_c=300", "filter=blur"])
    v = result.outputs["V"]
    assert np.isfinite(v).all() and 0 <= v.min() and v.max() <= 1
