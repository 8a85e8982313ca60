"""The comparisons a reader of the benchmark needs, from one run's rows (bench/analysis.py has
the Pareto front and the ratios):

- per RMSE target, the cheapest point of every method, and who wins between the lecture's
  method and the best brute force: a difference within the two points' spread over the repeats
  (their time ranges overlap) is a tie;
- at equal time (step 6 at its defaults), the lowest error each method reaches within it;
- the marginal cost of one more light: ms per light from a least-squares line over the light
  count, per map (depth, basis, filter passes) and per pixel (visibility), for a hard light
  (brute force, batched and one pass per light) and a soft one (step 6 with every light at the
  same map and terms, V at every pixel)."""

from __future__ import annotations

import numpy as np

from lesson_app.bench import analysis
from lesson_app.bench.analysis import COST_KNOBS, LECTURE_METHOD, UNIFORM_METHOD, comparable
from lesson_app.bench.sweeps import BRUTE_FORCE, PER_LIGHT
from lesson_app.steps import get_step

TARGETS = (0.10, 0.05, 0.03)
PER_MAP = ("split", "depth", "basis", "filter")
# Equal time: a method's points within this share over step 6's default frame time count.
EQUAL_TIME_TOLERANCE = 0.10
DEFAULTS = "defaults"  # the sweep of step 6's point at its own defaults


def methods(rows: list, group: str) -> list[str]:
    return list(dict.fromkeys(r["method"] for r in rows if r["group"] == group and comparable(r)))


def spread(row: dict) -> tuple[float, float]:
    return row.get("gpu_ms_lo", row["gpu_ms"]), row.get("gpu_ms_hi", row["gpu_ms"])


def verdict(a: dict, b: dict) -> str:
    """`a`, `b` or `tie`: the faster, unless their repeats' ranges overlap."""
    (alo, ahi), (blo, bhi) = spread(a), spread(b)
    if alo <= bhi and blo <= ahi:
        return "tie"
    return "a" if a["gpu_ms"] < b["gpu_ms"] else "b"


def at_targets(rows: list) -> list[dict]:
    """Per target: each environment method's cheapest row, and the lecture's method against the
    best brute force (ratio of times, winner or tie)."""
    out = []
    env = methods(rows, "environment")
    for t in TARGETS:
        # The fastest row of each method whose RMSE of V (a random scheme's: the median over
        # its seeds) reaches the target.
        every = analysis.cheapest(rows, t)
        best = {m: every.get(m) for m in env}
        brute = analysis.best_brute_force(best)
        lecture = best.get(LECTURE_METHOD)
        entry = {"target": t, "cheapest": best, "lecture": lecture, "brute_force": brute}
        if lecture and brute:
            v = verdict(lecture, brute)
            entry.update(ratio=lecture["gpu_ms"] / brute["gpu_ms"],
                         winner={"a": LECTURE_METHOD, "b": brute["method"], "tie": "tie"}[v])
        else:
            entry.update(ratio=None, winner=None if not (lecture or brute) else
                         (LECTURE_METHOD if lecture else brute["method"]))
        out.append(entry)
    return out


def default_row(rows: list):
    """Step 6 at its own defaults (the frame a student first sees)."""
    return next((r for r in rows if r["method"] == LECTURE_METHOD and r["sweep"] == DEFAULTS), None)


def at_equal_time(rows: list) -> dict:
    """Within step 6's default frame time (+10 %), each environment method's lowest RMSE of V
    and, separately, its lowest FLIP."""
    ref = default_row(rows)
    if ref is None:
        return {"budget_ms": None, "methods": {}}
    budget = ref["gpu_ms"] * (1 + EQUAL_TIME_TOLERANCE)
    out = {}
    for m in methods(rows, "environment"):
        within = [r for r in rows if r["method"] == m and comparable(r) and r["gpu_ms"] <= budget]
        out[m] = {"by_rmse": min(within, key=lambda r: r["rmse"], default=None),
                  "by_flip": min(within, key=lambda r: r["flip_mean"], default=None)}
    return {"budget_ms": budget, "reference": ref, "methods": out}


def _fit(points: list) -> dict | None:
    """ms = a + b N by least squares over (N, ms) pairs; b is the cost of one more light."""
    if len({n for n, _ in points}) < 2:
        return None
    n, ms = np.array(points, dtype=np.float64).T
    b, a = np.polyfit(n, ms, 1)
    return {"per_light_ms": float(b), "fixed_ms": float(a), "counts": sorted({int(x) for x in n})}


def marginal_costs(rows: list) -> list[dict]:
    """ms per added light, per map and per pixel, for each light kind the run measured."""
    series = [("hard light, batched (brute force, median cut)", f"{BRUTE_FORCE}-median_cut", "N"),
              ("hard light, a pass per light (brute force, median cut)",
               f"{BRUTE_FORCE}-median_cut-{PER_LIGHT}", "N"),
              ("a light of step 6's split as it draws them (its budget: each light its own map and "
               "terms, the dimmest hard; V at half resolution)", LECTURE_METHOD, "threshold"),
              ("soft light (step 6, every light at the same map and terms, V at every pixel)",
               UNIFORM_METHOD, "threshold")]
    env_map = get_step("env_shadows").knobs["shadow_map_size"].default
    out = []
    for what, method, sweep in series:
        mine = [r for r in rows if r["method"] == method and r["sweep"] == sweep and comparable(r)
                and not (method == LECTURE_METHOD and set(r["params"]) & COST_KNOBS)]
        if method.startswith(BRUTE_FORCE):  # on one map size (the size sweep aside)
            sizes = {r["params"].get("shadow_map_size") for r in mine}
            size = env_map if env_map in sizes else min(sizes, default=None)
            mine = [r for r in mine if r["params"].get("shadow_map_size") == size]
        per_map = _fit([(r["lights"], sum(v for k, v in r["pass_ms"].items() if k in PER_MAP)) for r in mine])
        per_pixel = _fit([(r["lights"], sum(v for k, v in r["pass_ms"].items() if k not in PER_MAP
                                            and k not in ("gbuffer", "compose"))) for r in mine])
        total = _fit([(r["lights"], r["gpu_ms"]) for r in mine])
        if total:
            out.append({"light": what, "method": method, "per_map": per_map, "per_pixel": per_pixel,
                        "total": total})
    return out


def pcf_vs_csm(rows: list) -> dict:
    """PCF (texel by texel, and four texels a read through textureGather) against CSM's summed
    -area table at every kernel of the sweep, and at equal error: for each RMSE that both reach,
    the cheapest of each."""
    m = get_step("csm").knobs["M"].default
    kernels = sorted({r["params"]["kernel"] for r in rows if r["method"].startswith("pcf")})
    by_kernel = []
    for k in kernels:
        row = {"kernel": k}
        for name, method, extra in (("pcf", "pcf", {}), ("pcf_gather", "pcf-gather", {}),
                                    ("csm_sat", "csm-sat", {"M": m})):
            r = next((r for r in rows if r["method"] == method and r["params"].get("kernel") == k
                      and all(r["params"].get(a) == b for a, b in extra.items()) and comparable(r)), None)
            row[name] = summary(r)
        by_kernel.append(row)
    equal = []
    pcfs = [r for r in rows if r["method"].startswith("pcf") and comparable(r)]
    csms = [r for r in rows if r["method"].startswith("csm") and comparable(r)]
    for t in (0.10, 0.09, 0.08, 0.06):
        a = min((r for r in pcfs if r["rmse"] <= t), key=lambda r: r["gpu_ms"], default=None)
        b = min((r for r in csms if r["rmse"] <= t), key=lambda r: r["gpu_ms"], default=None)
        equal.append({"rmse": t, "pcf": summary(a), "csm": summary(b),
                      "ratio": a["gpu_ms"] / b["gpu_ms"] if a and b else None,
                      "verdict": ({"a": "PCF", "b": "CSM", "tie": "tie"}[verdict(a, b)] if a and b else None)})
    return {"M": m, "by_kernel": by_kernel, "equal_error": equal}


def summary(row: dict | None) -> dict | None:
    """What a comparison quotes of a row."""
    if row is None:
        return None
    keys = ("method", "params", "lights", "gpu_ms", "gpu_ms_lo", "gpu_ms_hi", "rmse", "rgb_rmse",
            "flip_mean", "flip_p95", "seeds")
    spread = tuple(f"{k}_{end}" for k in ("rmse", "rgb_rmse", "flip_mean", "flip_p95") for end in ("lo", "hi"))
    return {k: row[k] for k in keys + spread if k in row}


def as_json(comparison: dict) -> dict:
    """The comparisons with every row replaced by its summary."""
    def clean(v):
        if isinstance(v, dict) and "method" in v and "pass_ms" in v:
            return summary(v)
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list):
            return [clean(x) for x in v]
        return v

    return clean(comparison)


def compute(rows: list) -> dict:
    return {"targets": at_targets(rows), "equal_time": at_equal_time(rows),
            "marginal": marginal_costs(rows), "pcf_vs_csm": pcf_vs_csm(rows)}
