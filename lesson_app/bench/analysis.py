"""What the report concludes from one run's rows: the Pareto front, the ratios the lecture's
claims predict (each with its target, and whether this run meets it), and the cheapest
configuration of each method that reaches an RMSE target.

A row is a dict: method, group, truth, params (dict), gpu_ms, rmse, peak_bytes, lights, ...
The ratios use `gpu_ms`, the sum of the passes' times (the timing layer's clock)."""

from __future__ import annotations

from dataclasses import dataclass

from lesson_app.bench.sweeps import (BRUTE_FORCE, LARGE_KERNEL, LIGHT_COUNTS, MAIN_TRUTHS, PER_LIGHT,
                                     SMALL_KERNEL, UNIFORM, env_light_knobs)
from lesson_app.steps import get_step

RMSE_TARGETS = (0.10, 0.05, 0.03)
LECTURE_METHOD = "env_shadows-greedy"  # the slides' split, each light with step 4's shadow
UNIFORM_METHOD = f"{LECTURE_METHOD}-{UNIFORM}"  # the same, every light at the knobs' settings
# t(32 lights) / t(8 lights) counts as linear within this share of the light-count ratio.
LINEAR_TOLERANCE = 0.2
NO_TARGET = "none set (below 1: the lecture's method is the cheaper)"
COUNT_TOLERANCE = 0.25  # a light count stands in for the ratio's one within this share
COST_KNOBS = {"soft_resolution", "M", "blocker_M"}  # the bench's env sweep varies these beside t


@dataclass
class Ratio:
    name: str
    value: float | None  # None where a point it needs was not measured
    target: str
    met: bool | None
    detail: str


def comparable(row: dict) -> bool:
    """Measured against its group's main truth (not one of the light-size sweep's own)."""
    return row["truth"] == MAIN_TRUTHS[row["group"]]


def pareto_front(rows: list) -> list:
    """Indices of the rows no other row of their group beats on both time and RMSE (one at
    least as fast and as accurate, and better in one)."""
    front = []
    for i, p in enumerate(rows):
        if not comparable(p):
            continue
        dominated = any(q is not p and comparable(q) and q["group"] == p["group"]
                        and q["gpu_ms"] <= p["gpu_ms"] and q["rmse"] <= p["rmse"]
                        and (q["gpu_ms"] < p["gpu_ms"] or q["rmse"] < p["rmse"]) for q in rows)
        if not dominated:
            front.append(i)
    return front


def find(rows: list, method: str, _defaults: dict | None = None, **params):
    """The first row of `method` with these params; one it does not set counts as
    `_defaults[name]` (else as absent)."""
    defaults = _defaults or {}
    for row in rows:
        if row["method"] == method and comparable(row) and \
                all(row["params"].get(k, defaults.get(k)) == v for k, v in params.items()):
            return row
    return None


def nearest_lights(rows: list, method: str, count: int, step_defaults: bool = False):
    """The row of `method` whose light count is closest to `count`: exact where the
    threshold's bisection found it, within a quarter of it where the map allows no exact count;
    None where no row is that close (the point was not measured). `step_defaults`: only rows
    that leave the step's cost knobs (the V resolution, M, the map) at its defaults."""
    candidates = [r for r in rows if r["method"] == method and comparable(r)
                  and abs(r["lights"] - count) <= count * COUNT_TOLERANCE
                  and not (step_defaults and set(r["params"]) & COST_KNOBS)]
    return min(candidates, key=lambda r: (abs(r["lights"] - count), r["lights"]), default=None)


def _missing(name, target, what) -> Ratio:
    return Ratio(name, None, target, None, f"not measured: {what}")


def _at_most(name: str, value, bound: float, detail, what: str) -> Ratio:
    """A ratio whose target is `<= bound`; `value` None: a point it needs was not measured."""
    if value is None:
        return _missing(name, f"<= {bound:g}", what)
    return Ratio(name, value, f"<= {bound:g}", value <= bound, detail)


def ratios(rows: list) -> list[Ratio]:
    out = []
    m = get_step("csm").knobs["M"].default
    small = find(rows, "csm-sat", M=m, kernel=SMALL_KERNEL)
    large = find(rows, "csm-sat", M=m, kernel=LARGE_KERNEL)
    name = f"CSM-SAT t(k={LARGE_KERNEL}) / t(k={SMALL_KERNEL}), M = {m}"
    if small and large:
        v = large["gpu_ms"] / small["gpu_ms"]
        out.append(Ratio(name, v, "<= 1.15", v <= 1.15,
                         f"{large['gpu_ms']:.1f} ms / {small['gpu_ms']:.1f} ms"))
    else:
        out.append(_missing(name, "<= 1.15", "a CSM-SAT kernel end"))
    pcf = find(rows, "pcf", kernel=LARGE_KERNEL)
    name = f"PCF t({LARGE_KERNEL}) / CSM-SAT t({LARGE_KERNEL})"
    if pcf and large:
        v = pcf["gpu_ms"] / large["gpu_ms"]
        out.append(Ratio(name, v, ">= 10", v >= 10,
                         f"{pcf['gpu_ms']:.1f} ms / {large['gpu_ms']:.1f} ms, both on a "
                         f"{pcf['params']['shadow_map_size']}^2 map"))
        # The same two frames' per-pixel part: what the lecture's O(1) filter saves in each
        # pixel, before the basis images and their tables are paid for once per map.
        a, b = pcf["pass_ms"].get("visibility"), large["pass_ms"].get("visibility")
        if a and b:
            out.append(Ratio(f"{name}, visibility pass alone (the per-pixel part)", a / b,
                             "none set", None, f"{a:.1f} ms / {b:.1f} ms"))
    else:
        out.append(_missing(name, ">= 10", f"PCF or CSM-SAT at k = {LARGE_KERNEL}"))
    out += soft_against_hard(rows)
    # Linear in the light count with every light at the same map size and M (the budget off)
    # and V at every pixel; with the budget on, dim lights cost less, which is its point, and at
    # half resolution a small light's sharp penumbrae are computed at more pixels.
    few, mid = (nearest_lights(rows, UNIFORM_METHOD, n) for n in LIGHT_COUNTS[:2])
    name = (f"environment step, light budget off, V at every pixel: t({LIGHT_COUNTS[1]} lights) / "
            f"t({LIGHT_COUNTS[0]} lights)")
    if few and mid and few is not mid:
        v = mid["gpu_ms"] / few["gpu_ms"]
        ideal = mid["lights"] / few["lights"]
        ok = abs(v / ideal - 1) <= LINEAR_TOLERANCE
        out.append(Ratio(name, v, f"close to {ideal:.3g} (linear; within {LINEAR_TOLERANCE:.0%})",
                         ok, f"{mid['lights']} lights {mid['gpu_ms']:.0f} ms, {few['lights']} "
                             f"lights {few['gpu_ms']:.0f} ms"))
    else:
        out.append(_missing(name, "close to 4", "two light counts"))
    # Peak memory: flat in the light count with one setting for all lights; with the budget,
    # each other setting it picks keeps a (smaller) set of targets: bounded by those.
    for method, (n0, n1), bound, off in ((UNIFORM_METHOD, LIGHT_COUNTS[:2], 1.1, True),
                                         (LECTURE_METHOD, LIGHT_COUNTS[::2], 1.25, False)):
        a, b = (nearest_lights(rows, method, n, step_defaults=not off) for n in (n0, n1))
        name = (f"environment step, light budget {'off' if off else 'on'}: peak bytes at {n1} "
                f"lights / at {n0}")
        both = a and b and a is not b
        out.append(_at_most(name, b["peak_bytes"] / a["peak_bytes"] if both else None, bound,
                            both and f"{b['lights']} lights {b['peak_bytes'] / 2**20:.1f} MiB, "
                                     f"{a['lights']} lights {a['peak_bytes'] / 2**20:.1f} MiB",
                            "two light counts"))
    for target in BRUTE_FORCE_TARGETS:
        out.append(lecture_vs_brute_force(rows, target))
    out.append(lecture_reaches(rows))
    return out


SOFT_OVER_HARD = 5.0  # one soft light may cost this many hard ones, at one map size and frame
# The passes every frame has once, whatever its lights: not what a light costs.
SHARED = ("gbuffer", "compose")
# The passes whose work is per shadow map (grows with the maps' texels and the lights, not with
# the frame); the others (G-buffer, visibility, composition) are per pixel.
PER_MAP = ("split", "depth", "basis", "filter")


def own_ms(row: dict) -> float:
    """A row's time less the passes every frame has once (G-buffer, composition): what its
    lights cost."""
    return sum(v for k, v in row["pass_ms"].items() if k not in SHARED)


def split_ms(row: dict) -> str:
    """`per map X + per pixel Y ms`: a row's time by what it grows with."""
    per_map = sum(v for k, v in row["pass_ms"].items() if k in PER_MAP)
    per_pixel = sum(v for k, v in row["pass_ms"].items() if k not in PER_MAP)
    return f"per map {per_map:.0f} + per pixel {per_pixel:.0f} ms"


def soft_against_hard(rows: list) -> list[Ratio]:
    """One soft light (step 4 at the truth's light size) against one hard light (step 1) on the
    same map: as step 6 draws its brightest light (its M, blocker M and V resolution; the
    target), and at step 4's own defaults (every Fourier term at every pixel, as the step
    teaches it; listed, no target)."""
    out = []
    env = get_step("env_shadows").knobs
    fs = get_step("filter_size").knobs
    cases = (("as step 6 draws its brightest light", env_light_knobs()
              | {"soft_resolution": env["soft_resolution"].default}, SOFT_OVER_HARD),
             ("at step 4's defaults", {"M": fs["M"].default, "blocker_M": fs["blocker_M"].default,
                                       "soft_resolution": fs["soft_resolution"].default}, None))
    for what, knobs, bound in cases:
        # A point of step 4's M sweep leaves soft_resolution unset: at the step's default.
        soft = find(rows, "filter_size", {"soft_resolution": fs["soft_resolution"].default},
                    **knobs, light_size=1.0)
        res = knobs["soft_resolution"]
        settings = (f"M = {knobs['M']}, blocker M = {knobs['blocker_M']}, V at "
                    + ("every pixel" if res == "full" else f"{res} resolution"))
        name = f"one soft light {what} (step 4, {settings}) / one hard light (step 1), their own passes"
        hard = soft and find(rows, "shadow_map", shadow_map_size=soft["params"]["shadow_map_size"])
        missing = "a soft or a hard light's point"
        if not hard:
            out.append(_missing(name, "none set" if bound is None else f"<= {bound:g}", missing))
            continue
        # What the light adds to a frame: its own passes, not the G-buffer and composition
        # that a frame of any light has once.
        value = own_ms(soft) / own_ms(hard)
        detail = (f"{own_ms(soft):.1f} ms / {own_ms(hard):.1f} ms of the light's own passes "
                  f"(frames {soft['gpu_ms']:.1f} and {hard['gpu_ms']:.1f} ms: {split_ms(soft)}; "
                  f"{split_ms(hard)}) on a {soft['params']['shadow_map_size']}^2 map")
        out.append(Ratio(name, value, "none set", None, detail) if bound is None
                   else _at_most(name, value, bound, detail, missing))
    return out


# The lecture's method's time against the best brute force's at an RMSE of V: measured, no
# target (whichever wins, the report says so; a difference within the repeats' spread is a tie).
BRUTE_FORCE_TARGETS = {0.10: None, 0.05: None}
LECTURE_REACHES = 0.05  # the RMSE the lecture's method must reach on the bench's frame


def cheapest(rows: list, target: float) -> dict:
    """Per method, the fastest row whose RMSE of V reaches `target` (None if none does)."""
    out = {}
    for row in rows:
        if not comparable(row):
            continue
        best = out.get(row["method"])
        if row["rmse"] <= target and (best is None or row["gpu_ms"] < best["gpu_ms"]):
            out[row["method"]] = row
        out.setdefault(row["method"], None)
    return out


def best_rmse(rows: list, method: str):
    candidates = [r for r in rows if r["method"] == method and comparable(r)]
    return min(candidates, key=lambda r: r["rmse"], default=None)


def best_brute_force(best: dict):
    """The fastest of the batched brute-force methods' rows in `best` (method -> row or None)."""
    rows = [r for m, r in best.items() if m.startswith(BRUTE_FORCE) and PER_LIGHT not in m and r]
    return min(rows, key=lambda r: r["gpu_ms"], default=None)


def lecture_vs_brute_force(rows: list, target: float) -> Ratio:
    """The lecture's method's cheapest time to reach `target` over the best brute force's."""
    best = cheapest(rows, target)
    a, b = best.get(LECTURE_METHOD), best_brute_force(best)
    name = f"RMSE <= {target:g}: {LECTURE_METHOD} / the fastest brute force"
    goal = BRUTE_FORCE_TARGETS.get(target)
    want = f"<= {goal:.3g}" if goal else NO_TARGET
    if a and b:
        v = a["gpu_ms"] / b["gpu_ms"]
        return Ratio(name, v, want, (v <= goal) if goal else None,
                     f"{a['gpu_ms']:.0f} ms ({a['lights']} lights; {split_ms(a)}) against "
                     f"{b['gpu_ms']:.0f} ms ({b['method']}, N = {b['lights']}; {split_ms(b)})")
    if best_rmse(rows, LECTURE_METHOD) is None and not any(m.startswith(BRUTE_FORCE) for m in best):
        return _missing(name, want, "the environment group")
    notes = []
    if a is None:
        r = best_rmse(rows, LECTURE_METHOD)
        notes.append(f"{LECTURE_METHOD} does not reach it" + (
            f" (best RMSE {r['rmse']:.3f}, at {r['gpu_ms']:.0f} ms)" if r else " (not measured)"))
    if b is None:
        notes.append("no brute force reaches it")
    return Ratio(name, None, want, False if goal else None, "; ".join(notes))


def lecture_reaches(rows: list) -> Ratio:
    """The lecture's method's best RMSE of V on the bench's frame, against LECTURE_REACHES."""
    best = best_rmse(rows, LECTURE_METHOD)
    name = f"{LECTURE_METHOD}: best RMSE of V"
    if best is None:
        return _missing(name, f"<= {LECTURE_REACHES:g}", "the lecture's method")
    return Ratio(name, best["rmse"], f"<= {LECTURE_REACHES:g}", best["rmse"] <= LECTURE_REACHES,
                 f"{_params_text(best)}, {best['gpu_ms']:.0f} ms")


def _params_text(row: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in row["params"].items())
