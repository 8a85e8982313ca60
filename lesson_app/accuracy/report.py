"""The run's files: table.md (a grid of verdicts, then every figure of every case with its
targets), results.json (every figure, the machine and its GL renderer, sizes, samples, date),
and the bounds file the tests hold each figure to."""

from __future__ import annotations

import json

from lesson_app.accuracy.metrics import FIGURES, LOWER_IS_BETTER

# A bound is today's figure plus a margin: an absolute part (another driver rounds differently),
# a relative part, and three pixels' worth of the figure's region (a small umbra's leak moves
# in steps of 1 / its pixel count).
MARGIN_ABS, MARGIN_REL, MARGIN_PIXELS = 0.02, 0.10, 3
REGION = {"leak": "umbra_pixels", "shadow_rmse": "shadow_pixels", "lit_rmse": "pixels",
          "mean_v_lit": "lit_pixels"}
REGENERATE = "lesson-app accuracy --quick --out out/accuracy --write-bounds tests/accuracy_bounds.json"


def case_key(case: dict) -> str:
    return f"{case['scene']}/{case['step']}"


def percent(v) -> str:
    return "–" if v is None else f"{100 * v:.1f} %"


def number(v) -> str:
    return "–" if v is None else f"{v:.3f}"


def summary_line(case: dict) -> str:
    f = case["figures"]
    truth = "cached" if case["truth_s"] is None else f"{case['truth_s']:.1f} s"
    return (f"{case['scene']:<11} {case['step_number']} {case['step']:<12} "
            f"leak {percent(f['leak']):>7} of {f['umbra_pixels']:>5} px  "
            f"shadow RMSE {number(f['shadow_rmse'])}  lit RMSE {number(f['lit_rmse'])}  "
            f"mean V lit {number(f['mean_v_lit'])}  {case['verdict']:<6} "
            f"(render {case['render_s']:.1f} s, truth {truth})")


def swim_line(entry: dict) -> str:
    from lesson_app.accuracy.temporal import MOTIONS

    return (f"{entry['scene']:<11} {entry['step_number']} {entry['step']:<12} swimming: "
            + ", ".join(f"{m} {100 * entry[m]['share']:.2f} % of {entry[m]['pixels']} px" for m in MOTIONS))


def swim_markdown(swimming: list[dict]) -> list[str]:
    """The temporal table: each step's share of pixels whose V changes by more than 0.1 when the
    frusta are refitted after an orbit (accuracy/temporal.py); the truth's is 0."""
    from lesson_app.accuracy.temporal import BLOCKER_DT, FRAMES, MOTIONS, SWIM_V

    if not swimming:
        return []
    lines = ["## Shadows that swim", "",
             f"A camera orbit refits the light frusta to the new view: the share of the lit surface "
             f"pixels whose V then changes by more than {SWIM_V:g} (the same frame drawn with the "
             "frusta fitted before and after each move; the truth's share is 0), and the mean change, "
             f"over {FRAMES} frames of the orbit. A blocker moving (the scene's animation at "
             f"{1 / BLOCKER_DT:.0f} frames a second, the camera still): the share of the lit pixels "
             f"whose change of V from the frame before differs from the truth's by more than "
             f"{SWIM_V:g}, and the mean difference, over {FRAMES} frames.", "",
             "| scene | step | " + " | ".join(f"{m}: share | mean change" for m in MOTIONS) + " |",
             "|---|---|" + "---:|---:|" * len(MOTIONS)]
    for e in swimming:
        lines.append(f"| {e['scene']} | {e['step_number']} {e['step']} | " + " | ".join(
            f"{100 * e[m]['share']:.2f} % | {e[m]['mean_change']:.4f}" for m in MOTIONS) + " |")
    return lines + [""]


def markdown(meta: dict, cases: list[dict], swimming: list | None = None) -> str:
    steps = list(dict.fromkeys((c["step_number"], c["step"]) for c in cases))
    scenes = list(dict.fromkeys((c["scene"], c["kind"]) for c in cases))
    by = {(c["scene"], c["step"]): c for c in cases}
    w, h = meta["size"]
    lines = [
        "# Accuracy on the hard scenes",
        "",
        f"Every step's V against the ray-cast truth (Embree, {meta['samples']} rays per pixel and "
        f"light; under a map, {meta.get('environment_directions', meta['samples'])} of its "
        f"directions from every pixel), {w} x {h} pixels, t = {meta['time']:g} s, each step at its defaults "
        "(`csm+contact`: step 3 with its preset `contact`, the fix of its contact leak; "
        "`env_shadows@sky`: step 6 under the map `sky`, where the scene's own is another); "
        f"{meta['machine']['renderer']}, {meta['machine']['date']}. Figures over the pixels that "
        "receive light (seen, unshadowed irradiance > 0). **leak**: share of the true umbra "
        "(truth V < 0.1) where the step shows V > 0.3; **shadow RMSE**: over pixels where either "
        "V is below 0.99; **lit RMSE**: over all of them; **mean V lit**: the step's mean V where "
        "the truth is above 0.99. Steps 1 to 3 are measured against the point at the rect light's "
        "centre (their shadow maps are taken there), step 4 against the rect light, step 6 against "
        "the environment map.",
        "",
        "Each cell: leak / shadow RMSE, and the verdict against the case's targets "
        "(report: no target; a leak over fewer than ten umbra pixels is reported, not judged: "
        "one pixel of four is 25 %).",
        "",
        "| scene | hard case | " + " | ".join(f"{n} {s}" for n, s in steps) + " |",
        "|---|---|" + "---|" * len(steps),
    ]
    for scene, kind in scenes:
        cells = []
        for _, step in steps:
            c = by.get((scene, step))
            if c is None:
                cells.append("")
                continue
            f = c["figures"]
            mark = {"pass": "pass", "fail": "**FAIL**", "report": "report"}[c["verdict"]]
            cells.append(f"{percent(f['leak'])} / {number(f['shadow_rmse'])} {mark}")
        lines.append(f"| {scene} | {kind} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Every figure",
        "",
        "| scene | step | leak | umbra px | shadow RMSE | shadow px | lit RMSE | px | mean V lit "
        "| lit px | target | verdict | picture |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|---|",
    ]
    for c in cases:
        f = c["figures"]
        target = "; ".join(t["text"] for t in c["targets"]) or "report only"
        failed = [t["text"] for t in c["targets"] if t["holds"] is False]
        verdict = "**FAIL** (" + "; ".join(failed) + ")" if failed else c["verdict"]
        lines.append(
            f"| {c['scene']} | {c['step_number']} {c['step']} | {percent(f['leak'])} | {f['umbra_pixels']} "
            f"| {number(f['shadow_rmse'])} | {f['shadow_pixels']} | {number(f['lit_rmse'])} | {f['pixels']} "
            f"| {number(f['mean_v_lit'])} | {f['lit_pixels']} | {target} | {verdict} "
            f"| [png]({c['picture']}) |")
    counts = {v: sum(c["verdict"] == v for c in cases) for v in ("pass", "fail", "report")}
    lines += ["", f"{counts['pass']} pass, {counts['fail']} fail, {counts['report']} report only; "
              f"{meta['seconds']:.0f} s in all.", ""]
    lines += swim_markdown(swimming or [])
    return "\n".join(lines)


def results_json(meta: dict, cases: list[dict], swimming: list | None = None) -> str:
    return json.dumps({**meta, "cases": cases, "temporal": swimming or []}, indent=1) + "\n"


def swim_shares(swimming: list) -> dict:
    """`scene/step/motion` -> (share, pixels) of each swimming figure (accuracy/temporal.py)."""
    from lesson_app.accuracy.temporal import MOTIONS

    return {f"{e['scene']}/{e['step']}/{m}": (e[m]["share"], e[m]["pixels"]) for e in swimming for m in MOTIONS}


def bounds(meta: dict, cases: list[dict], swimming: list | None = None) -> dict:
    """Each case's figures turned into the bounds a later run must stay within."""
    out = {}
    for c in cases:
        f = c["figures"]
        entry = {}
        targeted = {t["figure"] for t in c.get("targets", ())}
        for name in FIGURES:
            value = f[name]
            # A figure with a target is held to the target itself (tests/test_accuracy.py), not
            # to today's value; one at its worst (a leak of the whole umbra) cannot get worse.
            if value is None or name in targeted or (LOWER_IS_BETTER[name] and value >= 0.98) \
                    or (not LOWER_IS_BETTER[name] and value <= 0.02):
                continue
            n = max(f[REGION[name]], 1)
            if LOWER_IS_BETTER[name]:
                margin = MARGIN_ABS + MARGIN_REL * value + MARGIN_PIXELS / n
                entry[f"{name}_max"] = round(min(value + margin, 0.99), 4)
            else:
                margin = MARGIN_ABS + MARGIN_REL * (1.0 - value) + MARGIN_PIXELS / n
                entry[f"{name}_min"] = round(max(value - margin, 0.01), 4)
        out[case_key(c)] = entry
    return {"about": f"Upper (_max) and lower (_min) bounds on each case's figures that have no "
                     f"target (the targets are asserted themselves), today's plus a margin "
                     f"({MARGIN_ABS} + {MARGIN_REL:g} x the figure + {MARGIN_PIXELS} pixels of its "
                     f"region), capped short of the figure's worst; a figure at its worst is not "
                     f"held. Regenerate: {REGENERATE}",
            "size": list(meta["size"]), "samples": meta["samples"],
            "environment_directions": meta.get("environment_directions"), "time": meta["time"],
            "renderer": meta["machine"]["renderer"], "cases": out,
            # Swimming held at today's share (accuracy/temporal.py), with the same margins.
            "temporal": {key: round(min(share + MARGIN_ABS / 10 + MARGIN_REL * share
                                        + MARGIN_PIXELS / max(pixels, 1), 0.99), 5)
                         for key, (share, pixels) in swim_shares(swimming or []).items()}}


def check_bounds(cases: list[dict], held: dict, swimming: list | None = None) -> list[str]:
    """Every way the run breaks a bound, one line each (empty: none)."""
    problems = []
    if swimming is not None:
        measured = swim_shares(swimming)
        for key, bound in held.get("temporal", {}).items():
            if key not in measured:
                problems.append(f"{key}: in the bounds, not measured")
            elif measured[key][0] > bound:
                problems.append(f"{key}: swimming share {measured[key][0]:.5f}, bound max {bound}")
    by_key = {case_key(c): c for c in cases}
    for key, entry in held["cases"].items():
        case = by_key.get(key)
        if case is None:
            problems.append(f"{key}: in the bounds, not measured")
            continue
        for bound_name, bound in entry.items():
            name, side = bound_name.rsplit("_", 1)
            value = case["figures"][name]
            if value is None:
                problems.append(f"{key}: {name} has no region any more (bound {bound})")
            elif (side == "max" and value > bound) or (side == "min" and value < bound):
                problems.append(f"{key}: {name} = {value:.4f}, bound {side} {bound}")
    return problems

