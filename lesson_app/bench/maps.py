"""`lesson-app bench --only maps --out DIR [--quick] [--env FILE]`: step 6 at its defaults on the
built-in `studio` map and on real HDRIs, in one run. The real maps are the two that ship with
the repository's tests (tests/data/hdri: a studio's many small lamps, a sunset's sky and sun)
where the checkout has them, and --env FILE if given. Per map:
- the lat-long to cube conversion and the split, each in a fresh load (wall clock; the split's
  disk cache pointed at an empty folder, so that it is computed);
- the split's light count and its groups (lights/environment/light_groups.py: the lights shadowed on their
  own, the rest merged, with their shares), and the energy they keep (relative error);
- the frame at FULL.size: the timing layer's per-pass times (gpu/timing.py; on llvmpipe the
  wall clock around glFinish), medians over the frames after warm-up, the maps' frames in turns
  (bench/measure.time_jobs), and each map's ratio to `studio`'s;
- the shadow RMSE and umbra leak of V against the map's own ray-cast truth
  (accuracy/metrics.py) on the scenes below.
Writes maps.json and maps.md."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

BUILTIN = "studio"
SHIPPED = Path(__file__).resolve().parents[2] / "tests" / "data" / "hdri"
SCENES = ("spot", "teapot", "gap_2")  # two real meshes and a contact, as in docs/environment.md


@dataclass(frozen=True)
class Config:
    size: tuple[int, int]  # the frame timed
    accuracy_size: tuple[int, int]  # the frame compared with the truth
    frames: int
    warmup: int
    samples: int  # truth rays a pixel
    scenes: tuple[str, ...]
    repeats: int = 3


# The truth under a map casts the same directions from every pixel: at least as many as the
# accuracy tool's (accuracy/measure.py ENV_DIRECTIONS; at 128 the truth itself is 0.036 off).
FULL = Config((640, 360), (192, 144), 3, 1, 1024, SCENES)
QUICK = Config((96, 54), (64, 48), 1, 1, 16, SCENES[:1], repeats=1)


def maps(extra: str | None) -> list[str]:
    found = [str(p) for p in sorted(SHIPPED.glob("*.exr"))] if SHIPPED.is_dir() else []
    return [BUILTIN] + found + ([extra] if extra and extra not in found and extra != BUILTIN else [])


def _prepare(name: str) -> dict:
    """Load and split the map afresh: the times, the counts, the energy kept."""
    import os
    import tempfile

    import numpy as np

    from lesson_app.lights.environment.envmap import LUMINANCE, load_env
    from lesson_app.lights.environment.light_groups import group
    from lesson_app.lights.environment.split import SplitCache
    from lesson_app.steps import get_step

    k = get_step("env_shadows").knob_values()
    before = os.environ.get("LESSON_APP_CACHE")
    with tempfile.TemporaryDirectory() as empty:
        os.environ["LESSON_APP_CACHE"] = empty
        try:
            t0 = time.perf_counter()
            env = load_env(name)
            t1 = time.perf_counter()
            split, _ = SplitCache().get(env, float(k["threshold"]))
            t2 = time.perf_counter()
        finally:
            if before is None:
                os.environ.pop("LESSON_APP_CACHE", None)
            else:
                os.environ["LESSON_APP_CACHE"] = before
    g = group(split, float(k["rest_share"]), int(k["max_lights"]), float(k["merge_error"]),
              float(k["cut_error"]), env)
    kept = np.sum([a.energy for a in g.lights + split.dark], axis=0)
    own, rest = g.shares()
    total = float(split.total_energy @ LUMINANCE)
    return {"map": Path(name).name if name != BUILTIN else f"built-in {name}",
            "convert_s": round(t1 - t0, 3) if name != BUILTIN else None, "split_s": round(t2 - t1, 3),
            "face": env.size, "split_face": split.face_size, "split_lights": len(split.lights),
            "own": len(g.own), "own_share": own, "cut": list(g.cut), "merged": len(g.merged), "merged_share": rest,
            "members": sum(len(m.members) for m in g.merged), "groups": g.describe(),
            "energy_error": float(np.abs(kept - split.total_energy).max() / max(float(split.total_energy.max()), 1e-300)),
            "lights_shaded": len(g.lights), "total_luminance": total}


def run(args) -> dict:
    import json

    from lesson_app import headless
    from lesson_app.job import Job
    from lesson_app.accuracy import metrics
    from lesson_app.bench.measure import time_jobs
    from lesson_app.bench.measuring_run import MeasuringRun
    from lesson_app.reference.truth import reference

    measuring = MeasuringRun(args, QUICK, FULL)
    config = measuring.config
    names = maps(args.env if args.env != BUILTIN else None)
    scenes = config.scenes if args.scene == "default" else (args.scene,)
    timed = [Job.make("env_shadows", "default", config.size, 0.0, [], env=n) for n in names]
    compared = {(n, s): Job.make("env_shadows", s, config.accuracy_size, 0.0, [], env=n)
                for n in names for s in scenes}  # every input checked before a frame
    gpu = measuring.open_gpu()
    rows = [_prepare(n) for n in names]
    for row, t in zip(rows, time_jobs(timed, gpu, config.frames, config.warmup, repeats=config.repeats)):
        lo, hi = t.spread
        row.update(frame_ms=t.gpu_ms, frame_ms_lo=lo, frame_ms_hi=hi, pass_ms=t.pass_ms, clock=t.clock)
    for row in rows:
        row["to_builtin"] = row["frame_ms"] / rows[0]["frame_ms"]
    for row, n in zip(rows, names):
        for s in scenes:
            job = compared[n, s]
            truth = reference(job, gpu, config.samples)
            f = metrics.case_metrics(headless.render(job, gpu).outputs["V"], truth["V"], truth["A"], truth["E"])
            row[s] = {"shadow_rmse": f["shadow_rmse"], "leak": f["leak"]}
        print(f"{row['map']:22s} {row['split_lights']:4d} lights -> {row['lights_shaded']:3d} shaded  "
              f"frame {row['frame_ms']:7.1f} ms ({row['to_builtin']:.1f}x)  "
              + "  ".join(f"{s}: {row[s]['shadow_rmse']:.3f}" for s in scenes), flush=True)
    alone = getattr(args, "only", None) == "maps"  # else a part of the whole bench's run
    command = measuring.command("lesson-app bench" + (" --only maps" if alone else ""), "quick", "env", "scene", "size")
    meta = {"command": command, "machine": measuring.machine, "size": list(config.size),
            "accuracy_size": list(config.accuracy_size), "frames": config.frames, "warmup": config.warmup,
            "repeats": config.repeats, "samples": config.samples, "scenes": list(scenes),
            "seconds": measuring.seconds()}
    measuring.write({"maps.json": json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n",
               "maps.md": markdown(meta, rows)})
    measuring.say_written(["maps.json", "maps.md"], meta["seconds"])
    return {"meta": meta, "rows": rows}


def markdown(meta: dict, rows: list) -> str:
    m, scenes = meta["machine"], meta["scenes"]
    w, h = meta["size"]
    aw, ah = meta["accuracy_size"]
    lines = [f"Made by `{meta['command']}` on {m['renderer']} ({m['cpu_count']} CPUs, load "
             f"{m['load_average']}), {m['date']}: step 6 at its defaults; frame {w}x{h}, medians of "
             f"{meta['frames']} frames after {meta['warmup']}, {meta['repeats']} repeats in turns "
             f"(clock: {rows[0]['clock']}); truth {meta['samples']} of the map's directions from every "
             f"pixel at {aw}x{ah}.", "",
             "| map | load (read, to cube) s | split s | split lights | shaded: own + merged (their shares) "
             "| energy kept | frame ms (range) | to built-in | "
             + " | ".join(f"{s} shadow RMSE" for s in scenes) + " |",
             "|---" * (8 + len(scenes)) + "|"]
    for r in rows:
        convert = "–" if r["convert_s"] is None else f"{r['convert_s']:.2f}"
        cut = f" ({r['cut'][0]} cut into {r['cut'][1]})" if r.get("cut", [0])[0] else ""
        lines.append(
            f"| {r['map']} | {convert} | {r['split_s']:.2f} | {r['split_lights']} | {r['own']}{cut} + {r['merged']} "
            f"({100 * r['own_share']:.1f} % + {100 * r['merged_share']:.1f} %) | {r['energy_error']:.0e} | "
            f"{r['frame_ms']:.0f} ({r['frame_ms_lo']:.0f}-{r['frame_ms_hi']:.0f}) | {r['to_builtin']:.1f}x | "
            + " | ".join(f"{r[s]['shadow_rmse']:.3f}" for s in scenes) + " |")
    lines += ["", "Own: the lights shadowed each on its own, the split's wide bright ones cut into "
              "several (lights/environment/light_groups.py). Energy kept: the largest relative difference "
              "between the map's energy and the lights' (own and merged) plus the split's black "
              "rectangles. Shadow RMSE: over the "
              "shadow region (accuracy/metrics.py), against the map's own truth."]
    return "\n".join(lines) + "\n"
