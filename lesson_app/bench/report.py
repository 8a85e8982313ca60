"""The benchmark's files: results.csv and results.json (one row per point; the JSON also says
what machine, driver and packages made them, and when), and report.md (the figures, the
ratios with their targets, the cheapest configuration per RMSE target, and every point)."""

from __future__ import annotations

import csv
import datetime
import io
import json
import os
import platform
import time
from pathlib import Path

from lesson_app.bench import analysis
from lesson_app.errors import LessonError
from lesson_app.resources import display_path
from lesson_app.bench.measure import PASS_KINDS
from lesson_app.bench.sweeps import AREA, ENVIRONMENT

COLUMNS = ("method", "group", "step", "params", "sweep", "lights", "gpu_ms", "gpu_ms_lo", "gpu_ms_hi",
           "wall_ms", "clock", "rmse", "rmse_lo", "rmse_hi", "seeds", "max_err", "frac_off", "rgb_rmse",
           "rgb_max_err", "rgb_frac_off", "flip_mean", "flip_p95", "pixels",
           "peak_bytes", "frames", "truth", "batch", "pareto") + tuple(f"ms_{k}" for k in PASS_KINDS)
PACKAGES = ("lesson_app", "numpy", "moderngl", "matplotlib", "trimesh", "embreex", "tqdm", "flip-evaluator")


def machine(gpu) -> dict:
    from importlib.metadata import PackageNotFoundError, version

    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = None
    return {"renderer": gpu.renderer, "gl_version": gpu.gl_version, "clock": gpu.timer.clock,
            "compute_shaders": bool(gpu.compute), "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(), "cpu_count": os.cpu_count(),
            "python": platform.python_version(), "packages": versions,
            # The machine may be shared: the load says how much else ran beside the benchmark.
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}


def provenance() -> dict:
    """What the run measured: the commit of the checkout the package runs from (None outside
    one; `dirty` where files differ from it) and a SHA-256 over every file of glsl/ and steps/,
    the shaders and step declarations whose cost the numbers are (a wheel has no commit, the
    hash still says which shaders ran)."""
    import hashlib
    import subprocess

    from lesson_app.resources import glsl_dir, steps_dir

    h = hashlib.sha256()
    for root in (glsl_dir(), steps_dir()):
        for path in sorted(p for p in root.rglob("*") if p.is_file()):
            h.update(f"{root.name}/{path.relative_to(root).as_posix()}\0".encode())
            h.update(path.read_bytes())
    commit = dirty = None
    try:
        where = str(glsl_dir().parent)
        commit = subprocess.run(["git", "-C", where, "rev-parse", "HEAD"], capture_output=True,
                                text=True, timeout=10).stdout.strip() or None
        if commit:
            dirty = bool(subprocess.run(["git", "-C", where, "status", "--porcelain", "--", "glsl",
                                         "steps", "lesson_app"], capture_output=True, text=True,
                                        timeout=10).stdout.strip())
    except (OSError, subprocess.SubprocessError):
        pass
    return {"commit": commit, "dirty": dirty, "glsl_steps_sha256": h.hexdigest()}


class LoadSampler:
    """The machine's 1-minute load average sampled through a run (a shared CPU's other work
    slows every point measured meanwhile): (seconds since the start, load) at each call."""

    def __init__(self):
        self._start = time.perf_counter()
        self.samples: list = []
        self.sample()

    def sample(self) -> None:
        if hasattr(os, "getloadavg"):
            self.samples.append((round(time.perf_counter() - self._start, 1), os.getloadavg()[0]))


def csv_text(rows: list) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for row in rows:
        flat = dict(row, params=json.dumps(row["params"], sort_keys=True))
        flat.update({f"ms_{k}": row["pass_ms"].get(k, 0.0) for k in PASS_KINDS})
        w.writerow(flat)
    return buf.getvalue()


def check_folder(path):
    """The output folder, or a LessonError before anything runs: it must be a folder, or
    creatable under a writable one."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise LessonError(f"--out {display_path(folder)}: exists and is not a folder")
    parent = folder.resolve()
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise LessonError(f"--out {display_path(folder)}: '{display_path(parent)}' is not a "
                          "writable folder")
    return folder


def write_files(folder: Path, files: dict) -> None:
    """Each file through the project's atomic writer (a temporary name, then renamed): a reader
    never sees half a file, and a failure leaves the earlier run's file in place."""
    from lesson_app.images import atomic_write

    folder.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        atomic_write(folder / name, lambda tmp, text=text: Path(tmp).write_text(text, encoding="utf-8", newline=""))


def _fmt(v, digits=3) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}" if abs(v) < 1000 else f"{v:.0f}"
    return str(v)


def params_text(row: dict) -> str:
    return ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                     for k, v in row["params"].items())


def _verdict(r: analysis.Ratio) -> str:
    if r.met is None:
        return "-"
    return "yes" if r.met else "**no**"


def markdown(meta: dict, rows: list, ratios: list, targets: dict, static: list,
             skipped: list, comparison: dict | None = None, crops: dict | None = None) -> str:
    m = meta["machine"]
    lines = ["# Accuracy against time", ""]
    if meta["quick"]:
        lines += ["**`--quick`**: a smaller frame, 128^2 shadow maps where a sweep keeps the map "
                  "fixed, fewer points and truth samples. It checks that the benchmark runs; its "
                  "numbers are not the benchmark's.", ""]
    prov = meta.get("provenance") or {}
    lines += [f"Made by `{meta['command']}` on {m['date']}: {m['renderer']}, OpenGL "
              f"{m['gl_version']}, {m['platform']}, {m['cpu_count']} CPUs"
              + (f" (load average {m['load_average'][0]:.1f} at the start, {meta['load_average_end']:.1f} "
                 "at the end)"
                 if m.get("load_average") and meta.get("load_average_end") is not None else "")
              + ". Times are "
              f"`{m['clock']}`" + (" (llvmpipe renders on the CPU: its timer queries "
                                   "under-report, so each pass is timed by the wall clock "
                                   "around glFinish; the numbers are llvmpipe's, not a GPU's)"
                                   if m["clock"] == "wall_finish" else "") + ".", "",
              f"Frame {meta['size'][0]}x{meta['size'][1]}, scene `{meta['scene']}` at t = "
              f"{meta['time']} s, environment map `{meta['env']}`. Each point: {meta.get('repeats', 1)} "
              f"repeats of {meta['frames']} frames after {meta['warmup']} warm-up, every pass run every frame (no reuse "
              "of shadow maps), frame by frame in turns with the other points of its batch (so "
              "that a change in the machine's load falls on all of them alike); `ms` is the median "
              "over the repeats of each repeat's median of the sum of the passes, its range over the "
              "repeats beside it, `wall` the frame "
              "from the render call to glFinish. Errors are on V against the Embree truth over "
              "the pixels that receive light: "
              + "; ".join(f"{t['group']} `{k}`: {t['step']} with {t['samples']} samples"
                          for k, t in meta["truths"].items()) + ".", "",
              "The area-light methods (steps 1 to 4) are compared with the truth of the scene's "
              "rect light at its declared size; steps 1 to 3 see that light as a point at its "
              "centre, and their error is that difference. The environment methods (step 6 "
              "with either split, and brute force) are compared with the map "
              "importance-sampled. Brute force: N hard shadow maps along directions chosen from the "
              "map by i.i.d. importance sampling, stratified importance sampling (both at "
              "several seeds) or median cut (bench/brute_force.py), drawn as the engine batches hard "
              "lights (one depth atlas, one screen pass with hardware depth comparison); "
              "`-per_light`: a depth and a light pass per light.", "",
              "![Error against time, Pareto front](pareto.png)", "",
              *([] if meta.get("only") else [
                  "Every method on one chart per light kind: the environment in the right panel "
                  "above (step 6, each brute force, the split's lights with PCSS and with moment "
                  "soft shadows); a point light (SM, PCF, CSM, VSM, ESM, EVSM, MSM) in "
                  "[successors.md](successors.md) ![point light](successors.png); an area light "
                  "(step 4, PCSS, moment soft shadows) in [soft.md](soft.md) ![area light](soft.png).", ""]),
              "![Time along each method's axis](scaling.png)", "", "## Ratios", "",
              "| ratio | this run | target | met | from |", "|---|---:|---|---|---|"]
    lines += [f"| {r.name} | {_fmt(r.value)} | {r.target} | {_verdict(r)} | {r.detail} |"
              for r in ratios]
    for s in static:
        lines.append(f"| static scene `{s['scene']}`, step {s['step']}: frames 2..{s['frames']} / "
                     f"frame 1 (pass cache on) | {_fmt(s['ratio'])} | - | - | "
                     f"{s['rest_ms']:.1f} ms / {s['first_ms']:.1f} ms; wall {s['wall_ratio']:.2f} |")
    missed = [r for r in ratios if r.met is False]
    lines.append("")
    if missed:
        lines += ["Targets missed in this run: " + "; ".join(
            f"{r.name} is {_fmt(r.value)}, the target {r.target}" for r in missed) + ".", ""]
    if comparison is not None:
        from lesson_app.bench import report_comparisons

        lines += report_comparisons.markdown(meta, comparison, crops or {})
    lines += ["## Cheapest configuration per RMSE target", "",
              "| RMSE of V | method | cheapest that reaches it | ms | RMSE |", "|---:|---|---|---:|---:|"]
    for target, (best, ratio) in targets.items():
        for method, row in best.items():
            lines.append(f"| {target:g} | {method} | " + (
                f"{params_text(row)} | {row['gpu_ms']:.1f} | {row['rmse']:.4f} |" if row else
                "**not reached** | - | - |"))
    lines += ["", "| RMSE of V | lecture's method / brute force | |", "|---:|---:|---|"]
    lines += [f"| {t:g} | {_fmt(r.value)} | {r.detail} |" for t, (_, r) in targets.items()]
    lines += ["", "## Every point", "",
              "Pareto: on the front of its group (no point of the group is both faster and more "
              "accurate). Truth: the light-size sweep compares each size with a truth of its own.",
              ""]
    for group in (AREA, ENVIRONMENT):
        lines += [f"### {group}", "", "| method | params | lights | ms | repeats' range | wall | passes (ms) | RMSE "
                  "| seeds' range | max | off > 0.05 | RMSE rgb | FLIP mean | FLIP p95 | MiB | Pareto | truth |",
                  "|---|---|---:|---:|---|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---|---|"]
        for row in (r for r in rows if r["group"] == group):
            passes = ", ".join(f"{k} {v:.1f}" for k, v in row["pass_ms"].items())
            seeds = (f"{row['rmse_lo']:.4f}-{row['rmse_hi']:.4f} ({row['seeds']} seeds)"
                     if row.get("seeds", 1) > 1 else "")
            lines.append(f"| {row['method']} | {params_text(row)} | {row['lights']} | {row['gpu_ms']:.1f} | "
                         f"{row.get('gpu_ms_lo', row['gpu_ms']):.1f}-{row.get('gpu_ms_hi', row['gpu_ms']):.1f} | "
                         f"{row['wall_ms']:.1f} | {passes} | {row['rmse']:.4f} | {seeds} | {row['max_err']:.3f} | "
                         f"{row['frac_off']:.3f} | {row['rgb_rmse']:.4f} | {row.get('flip_mean', 0):.4f} | "
                         f"{row.get('flip_p95', 0):.4f} | "
                         f"{row['peak_bytes'] / 2**20:.1f} | {'yes' if row['pareto'] else ''} | "
                         f"{row['truth']} |")
        lines.append("")
    if skipped:
        lines += ["Not measured:", ""]
        lines += [f"- {method} ({params_text({'params': p})}): {why}" for method, p, why in skipped]
        lines.append("")
    return "\n".join(lines)


def results_json(meta: dict, rows: list, ratios: list, targets: dict, static: list,
                 skipped: list, comparison: dict | None = None) -> str:
    doc = dict(meta, rows=rows, static_reuse=static, comparisons=comparison,
               ratios=[r.__dict__ for r in ratios],
               rmse_targets={f"{t:g}": {"cheapest": {m: (None if row is None else
                                                         {"params": row["params"], "gpu_ms": row["gpu_ms"],
                                                          "rmse": row["rmse"]})
                                                     for m, row in best.items()},
                                        "lecture_over_brute_force": ratio.__dict__}
                             for t, (best, ratio) in targets.items()},
               skipped=[{"method": m, "params": p, "why": w} for m, p, w in skipped])
    return json.dumps(doc, indent=1, sort_keys=False) + "\n"
