"""The report's comparisons as Markdown (bench/comparisons.py computes them), the crops of each
environment method's worst window, and the paragraph that says who wins: report.md carries it
and README.md quotes it between markers (tests/test_bench.py checks that they agree)."""

from __future__ import annotations

from lesson_app.bench.analysis import LECTURE_METHOD

README_BEGIN, README_END = "<!-- bench:begin -->", "<!-- bench:end -->"
CROPS = "crops"


def _ms(row: dict | None) -> str:
    if row is None:
        return "-"
    lo, hi = row.get("gpu_ms_lo", row["gpu_ms"]), row.get("gpu_ms_hi", row["gpu_ms"])
    return f"{row['gpu_ms']:.0f} ({lo:.0f}-{hi:.0f})"


def _rmse(row: dict | None, key: str = "rmse") -> str:
    if row is None:
        return "-"
    if row.get("seeds", 1) > 1 and f"{key}_lo" in row:
        return f"{row[key]:.4f} ({row[f'{key}_lo']:.4f}-{row[f'{key}_hi']:.4f})"
    return f"{row[key]:.4f}"


def _params(row: dict | None) -> str:
    if row is None:
        return "**not reached**"
    return ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row["params"].items())


def winner_text(entry: dict) -> str:
    lec, bf = entry["lecture"], entry["brute_force"]
    if lec is None and bf is None:
        return "neither reaches it"
    if lec is None:
        return f"only brute force reaches it ({bf['method']}, N = {bf['lights']}, {bf['gpu_ms']:.0f} ms)"
    if bf is None:
        return f"only step 6 reaches it ({lec['lights']} lights, {lec['gpu_ms']:.0f} ms)"
    if entry["winner"] == "tie":
        return (f"a tie within the repeats' spread (step 6 {_ms(lec)} ms against {bf['method']} "
                f"{_ms(bf)} ms)")
    faster, slower = (lec, bf) if entry["winner"] == LECTURE_METHOD else (bf, lec)
    who = "step 6" if faster is lec else f"{faster['method']} (N = {faster['lights']})"
    return (f"{who} wins, {slower['gpu_ms'] / faster['gpu_ms']:.1f} times faster "
            f"({_ms(faster)} against {_ms(slower)} ms)")


def who_wins(meta: dict, comparison: dict) -> str:
    """One paragraph: who wins at each target on this machine, and the measured reason."""
    m = meta["machine"]
    parts = [f"On {m['renderer']}, {m['cpu_count']} CPUs, {meta['size'][0]}x{meta['size'][1]}, "
             f"environment map `{meta['env']}`, times the median of {meta.get('repeats', 1)} "
             "interleaved repeats (their range in brackets): "]
    parts.append("; ".join(f"at RMSE of V <= {e['target']:g}, {winner_text(e)}" for e in comparison["targets"]) + ".")
    marginal = {c["method"]: c for c in comparison["marginal"]}
    hard = marginal.get("brute_force-median_cut")
    soft = marginal.get(LECTURE_METHOD)
    uniform = marginal.get("env_shadows-greedy-uniform")
    if hard and soft:
        h, s = hard["total"]["per_light_ms"], soft["total"]["per_light_ms"]
        parts.append(
            f" Why: one more hard light costs {h:.1f} ms in the batch (per map "
            f"{hard['per_map']['per_light_ms']:.1f}, per pixel {hard['per_pixel']['per_light_ms']:.1f}); one "
            f"more light of step 6's split {s:.0f} ms as it draws them (per map "
            f"{soft['per_map']['per_light_ms']:.0f}, per pixel {soft['per_pixel']['per_light_ms']:.0f})"
            + (f", {uniform['total']['per_light_ms']:.0f} ms for a soft light at the step's full settings"
               if uniform else "")
            + f": one light of the split costs {s / max(h, 1e-9):.0f} hard ones"
            + "".join(f"; at RMSE {e['target']:g} the split needs {e['lecture']['lights']} lights to "
                      f"brute force's {e['brute_force']['lights']}"
                      for e in comparison["targets"] if e["lecture"] and e["brute_force"])
            + ". On a CPU rasteriser a soft light's "
            "per-pixel work (the summed-area lookups of its basis images and blocker search, a few dozen "
            "texel reads and the series) costs what its instructions cost, while a hard light in the "
            "batch adds one compared texel read to a pass whose fixed cost is paid once.")
    per_light = marginal.get("brute_force-median_cut-per_light")
    if per_light and hard:
        parts.append(f" Drawn one pass per light, as before the batch, a hard light costs "
                     f"{per_light['total']['per_light_ms']:.1f} ms.")
    parts.append(" On a GPU the balance is expected to move towards the lecture's method: filtered "
                 "texture reads are what its hardware does fastest, and a pass's fixed cost is small beside "
                 "a CPU's; this has not been measured here (docs/benchmark.md says how to run the bench on "
                 "a GPU).")
    return "".join(parts)


def markdown(meta: dict, comparison: dict, crops: dict) -> list[str]:
    lines = ["## Who wins", "", who_wins(meta, comparison), ""]
    lines += ["## The environment: every method at each RMSE target", "",
              "Each method's cheapest point whose RMSE of V (a random scheme: the median over its "
              "seeds) reaches the target; ms: the median of the repeats, their range in brackets; "
              "RMSE: over a random scheme's seeds, their range in brackets. FLIP: mean over the lit "
              "pixels of the tone-mapped picture against the reference's; RMSE rgb: of the radiance.", "",
              "| RMSE of V | method | cheapest that reaches it | lights | ms | RMSE of V | RMSE rgb | FLIP mean | FLIP p95 |",
              "|---:|---|---|---:|---:|---:|---:|---:|---:|"]
    for e in comparison["targets"]:
        for method, row in e["cheapest"].items():
            lines.append(f"| {e['target']:g} | {method} | {_params(row)} | {row['lights'] if row else '-'} | "
                         f"{_ms(row)} | {_rmse(row)} | {_rmse(row, 'rgb_rmse')} | "
                         f"{_rmse(row, 'flip_mean')} | {_rmse(row, 'flip_p95')} |" if row else
                         f"| {e['target']:g} | {method} | **not reached** | - | - | - | - | - | - |")
    lines += ["", "| RMSE of V | step 6 / the fastest brute force | verdict |", "|---:|---:|---|"]
    for e in comparison["targets"]:
        lines.append(f"| {e['target']:g} | {e['ratio']:.2f} | {winner_text(e)} |" if e["ratio"] is not None
                     else f"| {e['target']:g} | - | {winner_text(e)} |")
    eq = comparison["equal_time"]
    if eq["budget_ms"]:
        ref = eq["reference"]
        lines += ["", f"## At equal time: within step 6's default frame ({ref['gpu_ms']:.0f} ms, "
                      f"{ref['lights']} lights, + 10 %: {eq['budget_ms']:.0f} ms)", "",
                  "The lowest RMSE of V each method reaches within that time, and the lowest FLIP; "
                  "the crop shows that point's worst window (the method, the reference, FLIP's map "
                  "from black 0 to white 1).", "",
                  "| method | lowest RMSE of V within it | ms | RMSE of V | FLIP mean | lowest FLIP: point | FLIP mean | worst window |",
                  "|---|---|---:|---:|---:|---|---:|---|"]
        for method, best in eq["methods"].items():
            r, f = best["by_rmse"], best["by_flip"]
            crop = f"![{method}]({CROPS}/{method}.png)" if method in crops else "-"
            lines.append(f"| {method} | {_params(r) if r else 'none within it'} | {_ms(r)} | {_rmse(r)} | "
                         f"{_rmse(r, 'flip_mean')} | {_params(f) if f else '-'} | {_rmse(f, 'flip_mean')} | {crop} |")
    lines += ["", "## What one more light costs", "",
              "ms per added light, the slope of a least-squares line through the method's points "
              "over their light count (per map: depth, basis and filter passes; per pixel: the "
              "visibility passes; the G-buffer and composition are a frame's, not a light's).", "",
              "| light | counts fitted | per map ms / light | per pixel ms / light | total ms / light | fixed ms |",
              "|---|---|---:|---:|---:|---:|"]
    for c in comparison["marginal"]:
        f = lambda x: f"{x['per_light_ms']:.2f}" if x else "-"
        lines.append(f"| {c['light']} | {', '.join(map(str, c['total']['counts']))} | {f(c['per_map'])} | "
                     f"{f(c['per_pixel'])} | {f(c['total'])} | {c['total']['fixed_ms']:.1f} |")
    pc = comparison["pcf_vs_csm"]
    lines += ["", f"## PCF against CSM (summed-area table, M = {pc['M']}), at every kernel", "",
              "PCF texel by texel (the lesson's loop, k^2 reads), and as engines write it (four texels "
              "a read through textureGather: ceil(k/2)^2 reads, the same V).", "",
              "| k | PCF ms | PCF gather ms | CSM-SAT ms | PCF / CSM | PCF gather / CSM | RMSE PCF | RMSE CSM |",
              "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for k in pc["by_kernel"]:
        a, g, c = k["pcf"], k["pcf_gather"], k["csm_sat"]
        ratio = lambda x: f"{x['gpu_ms'] / c['gpu_ms']:.2f}" if x and c else "-"
        lines.append(f"| {k['kernel']} | {_ms(a)} | {_ms(g)} | {_ms(c)} | {ratio(a)} | {ratio(g)} | "
                     f"{_rmse(a)} | {_rmse(c)} |")
    lines += ["", "At equal error: the cheapest PCF (either way of reading) and the cheapest CSM (any "
              "filter, M, kernel) that reach each RMSE of V:", "",
              "| RMSE of V | PCF | ms | CSM | ms | PCF / CSM | verdict |", "|---:|---|---:|---|---:|---:|---|"]
    for e in pc["equal_error"]:
        a, b = e["pcf"], e["csm"]
        lines.append(f"| {e['rmse']:g} | {(a['method'] + ', ' + _params(a)) if a else 'not reached'} | {_ms(a)} | "
                     f"{(b['method'] + ', ' + _params(b)) if b else 'not reached'} | {_ms(b)} | "
                     f"{e['ratio']:.2f} | {e['verdict']} |" if a and b else
                     f"| {e['rmse']:g} | {_params(a) if a else 'not reached'} | {_ms(a)} | "
                     f"{_params(b) if b else 'not reached'} | {_ms(b)} | - | - |")
    lines.append("")
    return lines


def save_crops(folder, rows: list, kept: list, truths: dict, comparison: dict) -> dict:
    """crops/<method>.png for each environment method's equal-time point: its worst window."""
    from lesson_app import images
    from lesson_app.bench.perceptual import crop_panel

    out = {}
    index = {id(r): i for i, r in enumerate(rows)}
    for method, best in comparison["equal_time"].get("methods", {}).items():
        row = best["by_rmse"]
        if row is None or id(row) not in index or "flip_map" not in kept[index[id(row)]]:
            continue
        keep = kept[index[id(row)]]
        (folder / CROPS).mkdir(parents=True, exist_ok=True)
        truth = truths[row["truth"]]
        panel = crop_panel(keep["rgb"], truth["rgb"], keep["flip_map"],
                           mask=(truth["A"] > 0) & (truth["E"] > 0))
        images.save_png(folder / CROPS / f"{method}.png", panel)
        out[method] = f"{CROPS}/{method}.png"
    return out
