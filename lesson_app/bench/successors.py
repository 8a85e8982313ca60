"""`lesson-app bench --only successors --out DIR [--quick]`: CSM against its filterable
successors for one point light, as the ESM paper compares them (Annen et al., GI 2008,
its results: CSM, VSM and ESM at 2048^2 with a 5 x 5 Gaussian). For each method: the bytes per
shadow-map texel of its basis images (the [basis] declaration), the per-pass times of the
timing layer (gpu/timing.py: on llvmpipe the wall clock around glFinish, per pass; medians
over the measured frames after warm-up, the methods' frames in turns so that a change of load
slows them alike), and the shadow-region RMSE and the umbra leak against the ray-cast truth
(lesson_app/accuracy/metrics.py) on two scenes: the bench's scene and `overlap` (two casters
over each other, where the moment methods bleed). Then the table "at equal bytes per texel,
and at equal time, which has the lowest RMSE". Writes successors.json, successors.md and
successors.png."""

from __future__ import annotations

from dataclasses import dataclass

# The methods, as steps and knob settings: every one filters with the same 5 x 5 Gaussian blur
# (the ESM paper's filter) on the same map; PCF, the test they all avoid filtering, takes the
# same 5 x 5 Gaussian over the test's results.
FILTER = ("filter=blur", "kernel=5", "kernel_shape=gaussian")
PCF_FILTER = ("kernel=5", "kernel_shape=gaussian")
# A step with no basis images keeps the depth map alone: one float32 a texel.
DEPTH_BYTES = 4
METHODS = (
    ("SM", "shadow_map", ()),
    ("PCF k=5", "pcf", ()),
    ("PCF k=5, gather", "pcf", ("gather=true",)),
    ("CSM M=4", "csm", ("M=4",)),
    ("CSM M=8", "csm", ("M=8",)),
    ("CSM M=16", "csm", ("M=16",)),
    ("VSM", "vsm", ()),
    ("ESM", "esm", ()),
    ("EVSM4", "evsm", ("moments=4",)),
    ("MSM 16-bit", "msm", ("storage=unorm16",)),
    ("MSM 32-bit", "msm", ("storage=float32",)),
)
PAPER = {  # Annen et al. 2008 (ESM), its results: 2048^2 map, 5 x 5 Gaussian
    "CSM M=4": {"fps": 22, "mb": 170}, "VSM": {"fps": 84, "mb": 42}, "ESM": {"fps": 94, "mb": 21}}
SECOND_SCENE = "overlap"


@dataclass(frozen=True)
class Config:
    size: tuple[int, int]
    map_size: int
    frames: int
    warmup: int
    samples: int
    repeats: int = 3  # interleaved repeats of `frames` frames (bench/measure.time_jobs)


FULL = Config((320, 180), 1024, 3, 2, 64)
QUICK = Config((128, 72), 256, 2, 1, 16, repeats=2)


def _jobs(scene: str, config: Config):
    from lesson_app import headless
    from lesson_app.job import Job

    # The filter each method takes: the basis images' 5 x 5 Gaussian, PCF's over the test's
    # results, none for the plain test.
    filters = {"shadow_map": (), "pcf": PCF_FILTER}
    return [Job.make(step, scene, config.size, 0.0,
                              [*filters.get(step, FILTER), f"shadow_map_size={config.map_size}", *extra])
            for _, step, extra in METHODS]


def bytes_per_texel(job) -> int:
    """The shadow map's bytes per texel: its basis images' ([basis]), or the depth map's."""
    return job.step.basis_layout(job.knobs).bytes_per_texel if job.step.basis else DEPTH_BYTES


def visibility(job, gpu, samples: int, truths: dict):
    """The method's V and the scene's truth (ray cast once per scene)."""
    from lesson_app import headless
    from lesson_app.job import Job
    from lesson_app.reference.truth import reference

    key = job.scene.name
    if key not in truths:
        truths[key] = reference(job, gpu, samples)
    return headless.render(job, gpu).outputs["V"], truths[key]


def figures_against(vs: list, truth: dict) -> list[dict]:
    """Each method's figures (accuracy/metrics.py), and its RMSE over one region shared by all
    the methods: where the truth or any method is below lit. The per-method shadow region grows
    with a method's own grey (CSM at M = 4 greys the whole ground, where its error is small):
    compared over the pixels of each one's own region, a method that greys everything would
    look better than one that is right."""
    import numpy as np

    from lesson_app.accuracy import metrics

    mask = (truth["A"] > 0) & (truth["E"] > 0)
    common = mask & ((truth["V"] < metrics.LIT_V) | np.any([v < metrics.LIT_V for v in vs], axis=0))
    out = []
    for v in vs:
        f = metrics.case_metrics(v, truth["V"], truth["A"], truth["E"])
        err = (v.astype(np.float64) - truth["V"])[common]
        out.append({"rmse": float(np.sqrt(np.mean(err ** 2))), "shadow_rmse": f["shadow_rmse"],
                    "leak": f["leak"], "pixels": int(common.sum())})
    return out


def best_at_equal(rows: list[dict], key: str, scene_key: str, tolerance: float = 0.0) -> list[dict]:
    """For each value of `key` (bytes per texel) the method of lowest RMSE (over the region
    all share) among those with that value; with a tolerance (time), among those at most
    (1 + tolerance) times it."""
    out = []
    for value in sorted({r[key] for r in rows}):
        pool = [r for r in rows if (r[key] == value if tolerance == 0 else r[key] <= value * (1 + tolerance))]
        best = min(pool, key=lambda r: (round(r[scene_key]["rmse"], 4), r[key]))  # ties: the cheaper
        out.append({key: value, "best": best["method"], "rmse": best[scene_key]["rmse"],
                    "among": [r["method"] for r in pool]})
    return out


def run(args) -> dict:
    import json

    from lesson_app.bench.measure import shadow_pass_times
    from lesson_app.bench.measuring_run import MeasuringRun

    measuring = MeasuringRun(args, QUICK, FULL)
    config = measuring.config
    scenes = [args.scene, SECOND_SCENE] if args.scene != SECOND_SCENE else [args.scene]
    jobs = {scene: _jobs(scene, config) for scene in scenes}  # every input checked before a frame
    gpu = measuring.open_gpu()
    timings = shadow_pass_times(jobs[scenes[0]], gpu, config.frames, config.warmup, config.repeats)
    truths: dict = {}
    figures = {}
    for scene in scenes:
        vs = [visibility(job, gpu, config.samples, truths)[0] for job in jobs[scene]]
        figures[scene] = figures_against(vs, truths[scene])
    rows = []
    for i, (name, step_id, extra) in enumerate(METHODS):
        job = jobs[scenes[0]][i]
        size = bytes_per_texel(job)
        row = {"method": name, "step": step_id, "knobs": list(extra), "bytes_per_texel": size,
               "mb_at_2048": size * 2048 ** 2 / 1e6, **timings[i],
               **{scene: figures[scene][i] for scene in scenes}}
        rows.append(row)
        print(f"{name:16s} {row['bytes_per_texel']:4d} B/texel  shadow passes {row['shadow_ms']:7.1f} ms  "
              + "  ".join(f"{s}: RMSE {row[s]['rmse']:.4f} leak {100 * row[s]['leak']:.1f} %"
                          for s in scenes), flush=True)
    meta = {"command": measuring.command("lesson-app bench --only successors", "quick", "scene"),
            "machine": measuring.machine, "size": list(config.size), "map_size": config.map_size,
            "frames": config.frames, "warmup": config.warmup, "samples": config.samples,
            "filter": list(FILTER), "scenes": scenes, "paper": PAPER}
    tables = {"equal_bytes": best_at_equal(rows, "bytes_per_texel", scenes[0]),
              "equal_time": best_at_equal(rows, "shadow_ms", scenes[0], tolerance=0.1)}
    meta["seconds"] = measuring.seconds()
    measuring.write({"successors.json": json.dumps({"meta": meta, "rows": rows, **tables}, indent=1) + "\n",
               "successors.md": markdown(meta, rows, tables)})
    plot(rows, scenes, measuring.folder / "successors.png", f"{measuring.machine['renderer']}, map {config.map_size}^2")
    measuring.say_written(["successors.json", "successors.md", "successors.png"], meta["seconds"])
    return {"meta": meta, "rows": rows, **tables}


def markdown(meta: dict, rows: list, tables: dict) -> str:
    from lesson_app.bench.measure import SHADOW_KINDS

    scenes = meta["scenes"]
    kinds = [k for k in SHADOW_KINDS if any(k in r["pass_ms"] for r in rows)]
    lines = [f"Made by `{meta['command']}` on {meta['machine']['renderer']} "
             f"({meta['machine']['cpu_count']} CPUs, load {meta['machine']['load_average']}), "
             f"{meta['machine']['date']}: frame {meta['size'][0]}x{meta['size'][1]}, map "
             f"{meta['map_size']}^2, {' '.join(meta['filter'])}, medians of {meta['frames']} frames "
             f"after {meta['warmup']}, truth {meta['samples']} rays a pixel.", "",
             "| method | B/texel | MB at 2048^2 | " + " | ".join(f"{k} ms" for k in kinds)
             + " | shadow passes ms | frame ms | " + " | ".join(f"{s} RMSE | {s} own-region RMSE | {s} leak"
                                                               for s in scenes) + " |",
             "|---" * (5 + len(kinds) + 3 * len(scenes)) + "|"]
    for r in rows:
        lines.append(f"| {r['method']} | {r['bytes_per_texel']} | {r['mb_at_2048']:.0f} | "
                     + " | ".join(f"{r['pass_ms'].get(k, 0.0):.1f}" for k in kinds)
                     + f" | {r['shadow_ms']:.1f} | {r['frame_ms']:.1f} | "
                     + " | ".join(f"{r[s]['rmse']:.4f} | {r[s]['shadow_rmse']:.4f} | {100 * r[s]['leak']:.1f} %"
                                  for s in scenes) + " |")
    lines += ["", "RMSE: of V against the truth over one region for all methods (where the truth or any "
              "method is below 0.99); own-region RMSE: accuracy/metrics.py's shadow RMSE, over each "
              "method's own region; leak: the share of the true umbra above 0.3.", "",
              f"At equal bytes per texel, the lowest RMSE ({scenes[0]}):", "",
              "| B/texel | lowest RMSE | RMSE | methods at that size |", "|---|---|---|---|"]
    lines += [f"| {t['bytes_per_texel']} | {t['best']} | {t['rmse']:.4f} | {', '.join(t['among'])} |"
              for t in tables["equal_bytes"]]
    lines += ["", f"At equal time (a budget of each method's shadow passes + 10 %), the lowest "
              f"RMSE ({scenes[0]}):", "", "| budget ms | lowest RMSE | RMSE | methods within it |",
              "|---|---|---|---|"]
    lines += [f"| {t['shadow_ms']:.1f} | {t['best']} | {t['rmse']:.4f} | {', '.join(t['among'])} |"
              for t in tables["equal_time"]]
    by = {r["method"]: r for r in rows}
    lines += ["", "Against the ESM paper (2048^2, 5 x 5 Gaussian, a GPU of 2008): fps and memory as "
              "printed there; here the shadow passes' ms and the basis at 2048^2:", "",
              "| method | paper fps | paper MB | ms here | MB here | time relative to ESM (paper, here) |",
              "|---|---|---|---|---|---|"]
    for name, p in meta["paper"].items():
        r = by[name]
        lines.append(f"| {name} | {p['fps']} | {p['mb']} | {r['shadow_ms']:.1f} | {r['mb_at_2048']:.0f} | "
                     f"{meta['paper']['ESM']['fps'] / p['fps']:.2f}, {r['shadow_ms'] / by['ESM']['shadow_ms']:.2f} |")
    return "\n".join(lines) + "\n"


def plot(rows: list, scenes: list, path, subtitle: str,
          title: str = "CSM and its filterable successors, one point light",
          bytes_of=lambda row: row["bytes_per_texel"]) -> None:
    """RMSE over the shared shadow region against bytes per texel and against the shadow
    passes' time, one marker per scene (the soft-shadow group draws its own with it)."""
    import matplotlib
    import matplotlib.ticker
    import numpy as np

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lesson_app import images

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), dpi=100)
    for ax, x, label in ((axes[0], "bytes_per_texel", "bytes per texel (log)"),
                         (axes[1], "shadow_ms", "shadow passes, ms (log)")):
        for scene, marker in zip(scenes, "os"):
            xs = [bytes_of(r) if x == "bytes_per_texel" else r[x] for r in rows]
            ys = [r[scene]["rmse"] for r in rows]
            ax.scatter(xs, ys, marker=marker, label=scene)
            if scene == scenes[0]:  # the names once, beside the first scene's points, staggered
                for j, (r, xv, yv) in enumerate(zip(rows, xs, ys)):
                    ax.annotate(r["method"], (xv, yv), fontsize=7, xytext=(4, 4 + 8 * (j % 3)),
                                textcoords="offset points")
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(matplotlib.ticker.ScalarFormatter())
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel(label)
        ax.set_ylabel("RMSE of V, shadow region shared by all")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{title} ({subtitle})", fontsize=10)
    fig.tight_layout()
    fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    images.save_png(path, rgba)

