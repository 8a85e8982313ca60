"""`lesson-app bench --only soft --out DIR [--quick]`: step 4 against its area-light rivals,
PCSS (step 11, a few sample counts) and moment soft shadows (step 12), on the accuracy tool's
area-light scenes. For each method: the bytes per shadow-map texel it keeps (the depth map, its
basis images as declared in [basis], and their summed-area table), the per-pass times of the
timing layer (gpu/timing.py: on llvmpipe the wall clock around glFinish, per pass; medians over
the measured frames after warm-up, the methods' frames in turns, as the successors group times
them: bench/measure.shadow_pass_times), and the shadow-region RMSE and umbra leak against the
ray-cast truth of the area light (lesson_app/accuracy/metrics.py). Writes soft.json and soft.md. (What step 12's summed-area
table costs in precision is measured by tests/test_soft_successors.py, against exact moments.)"""

from __future__ import annotations

from dataclasses import dataclass

METHODS = (
    ("step 4 (CSM, M = 16)", "filter_size", ()),
    # PCSS jittered, as its defaults are (steps/11_pcss.toml); the middle row is its defaults.
    ("PCSS 3x3 / 4x4", "pcss", ("search_samples=3", "pcf_samples=4")),
    ("PCSS 8x8 / 16x16", "pcss", ("search_samples=8", "pcf_samples=16")),
    ("PCSS 16x16 / 32x32", "pcss", ("search_samples=16", "pcf_samples=32")),
    ("moment soft (4MSM)", "moment_soft", ()),
)
# The accuracy tool's scenes with an area light: contacts, a grazing light, a real mesh, and the
# deep range with blockers next to a large light.
SCENES = ("gap_1", "grazing_5", "teapot", "deep_range")
BYTES_DEPTH = 4  # the depth map: one float32 a texel, every method
BYTES_SAT = 4  # a summed-area table entry: one uint32 a channel


@dataclass(frozen=True)
class Config:
    size: tuple[int, int]  # the frame timed and compared
    frames: int
    warmup: int
    samples: int  # truth rays a pixel
    scenes: tuple[str, ...]
    repeats: int = 3  # interleaved repeats of `frames` frames (bench/measure.time_jobs)


FULL = Config((320, 180), 3, 2, 64, SCENES)
QUICK = Config((96, 54), 2, 1, 16, SCENES[:1], repeats=2)


def bytes_per_texel(job) -> dict:
    """The shadow data a method keeps per map texel: depth, basis images, their table."""
    layout = job.step.basis_layout(job.knobs) if "basis" in job.step.passes else None
    basis = layout.bytes_per_texel if layout else 0
    sat = (layout.layers * layout.components * BYTES_SAT
           if layout and job.knobs.values.get("filter") == "sat" else 0)
    return {"depth": BYTES_DEPTH, "basis": basis, "sat": sat, "total": BYTES_DEPTH + basis + sat}


def run(args) -> dict:
    """Measure every method on every scene and write the files; returns what soft.json holds."""
    import json

    from lesson_app.job import Job
    from lesson_app.bench import successors
    from lesson_app.bench.measure import shadow_pass_times
    from lesson_app.bench.measuring_run import MeasuringRun

    measuring = MeasuringRun(args, QUICK, FULL)
    config = measuring.config
    scenes = config.scenes if args.scene == "default" else (args.scene,)
    jobs = {s: [Job.make(step, s, config.size, 0.0, list(extra)) for _, step, extra in METHODS]
            for s in scenes}  # every input checked before a frame
    gpu = measuring.open_gpu()
    # The successors group's timing (frames in turns) and figures (one shared region beside
    # each method's own), so that the two groups' tables measure alike.
    timings = shadow_pass_times(jobs[scenes[0]], gpu, config.frames, config.warmup, config.repeats)
    figures, truths = {}, {}
    for scene in scenes:
        vs = [successors.visibility(job, gpu, config.samples, truths)[0] for job in jobs[scene]]
        figures[scene] = successors.figures_against(vs, truths[scene])
    rows = []
    for i, (name, step_id, extra) in enumerate(METHODS):
        row = {"method": name, "step": step_id, "knobs": list(extra),
               "bytes_per_texel": bytes_per_texel(jobs[scenes[0]][i]), **timings[i],
               **{scene: figures[scene][i] for scene in scenes}}
        rows.append(row)
        print(f"{name:20s} {row['bytes_per_texel']['total']:4d} B/texel  visibility "
              f"{row['pass_ms'].get('visibility', 0.0):7.1f} ms  shadow passes {row['shadow_ms']:7.1f} ms  "
              + "  ".join(f"{s}: shadow RMSE {row[s]['shadow_rmse']:.3f} leak {100 * (row[s]['leak'] or 0):.1f} %"
                          for s in scenes), flush=True)
    meta = {"command": measuring.command("lesson-app bench --only soft", "quick", "scene", "size"),
            "machine": measuring.machine, "size": list(config.size), "frames": config.frames,
            "warmup": config.warmup, "samples": config.samples, "scenes": list(scenes),
            "timed_on": scenes[0], "seconds": measuring.seconds()}
    measuring.write({"soft.json": json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n",
               "soft.md": markdown(meta, rows)})
    successors.plot(rows, list(scenes), measuring.folder / "soft.png", f"{measuring.machine['renderer']}, timed on {scenes[0]}",
                    title="Step 4 against PCSS and moment soft shadows, one area light",
                    bytes_of=lambda row: row["bytes_per_texel"]["total"])
    measuring.say_written(["soft.json", "soft.md", "soft.png"], meta["seconds"])
    return {"meta": meta, "rows": rows}


def markdown(meta: dict, rows: list) -> str:
    scenes = meta["scenes"]
    m = meta["machine"]
    lines = [f"Made by `{meta['command']}` on {m['renderer']} ({m['cpu_count']} CPUs, load "
             f"{m['load_average']}), {m['date']}: frame {meta['size'][0]}x{meta['size'][1]}, each "
             f"step's default map (512^2), medians of {meta['frames']} frames after {meta['warmup']} "
             f"(timed on {meta['timed_on']}), truth {meta['samples']} rays a pixel.", "",
             "| method | B/texel (depth + basis + table) | visibility ms | shadow passes ms | "
             + " | ".join(f"{s} shadow RMSE | {s} shared RMSE | {s} leak" for s in scenes) + " |",
             "|---" * (4 + 3 * len(scenes)) + "|"]
    for r in rows:
        b = r["bytes_per_texel"]
        lines.append(f"| {r['method']} | {b['total']} ({b['depth']} + {b['basis']} + {b['sat']}) | "
                     f"{r['pass_ms'].get('visibility', 0.0):.1f} | {r['shadow_ms']:.1f} | "
                     + " | ".join(f"{r[s]['shadow_rmse']:.3f} | {r[s]['rmse']:.3f} | "
                                  f"{100 * (r[s]['leak'] or 0):.1f} %" for s in scenes) + " |")
    lines += ["", "Shadow RMSE: accuracy/metrics.py's, over each method's own shadow region (where "
              "its V or the truth's is below 0.99); shared RMSE: over one region for all the methods "
              "(where the truth or any method is below 0.99); leak: the share of the true umbra above 0.3. "
              "Shadow passes: depth, basis, filter and visibility."]
    return "\n".join(lines) + "\n"
