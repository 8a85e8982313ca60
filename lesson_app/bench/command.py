"""`lesson-app bench [--quick] [--only GROUP] [--scene NAME|FILE] [--env NAME|FILE] --out DIR`: every method's
time and error against the ray-traced truth, in DIR: results.csv, results.json, pareto.png,
scaling.png and report.md. The input (folder, scene, map, knob values) is checked before the
first frame; the files are written at the end, each under a temporary name first."""

from __future__ import annotations

HELP = "accuracy against time: every method's ms and error against the ray-traced truth"

# What a bench run measures, by group: the lecture's (lesson_app/bench/sweeps.py: area, environment,
# static), all three by default, and the comparisons of the methods after it, each a module with
# run(args) of its own, run with --only NAME.
SUCCESSOR_GROUPS = {
    "successors": "lesson_app.bench.successors",  # CSM, VSM, ESM, EVSM, MSM for one point light
    "soft": "lesson_app.bench.soft",  # step 4, PCSS, moment soft shadows for an area light
    "maps": "lesson_app.bench.maps",  # step 6 on the built-in studio and on real HDRIs
}


def add_arguments(parser) -> None:
    from lesson_app.inputs import SIZE

    parser.add_argument("--out", required=True, help="folder for results.csv/json, the plots and report.md")
    parser.add_argument("--quick", action="store_true",
                        help="a small frame and few points (CI, under 2 minutes); not a measurement")
    parser.add_argument("--only", metavar="GROUP",
                        help="measure one group alone: area (steps 1-4), environment (step 6 and "
                             "brute force) or static (the pass cache on a still scene); successors "
                             "(CSM, VSM, ESM, EVSM, MSM for one point light, bench/successors.py) or soft "
                             "(step 4, PCSS, moment soft shadows, bench/soft.py)")
    parser.add_argument("--scene", default="default", help="built-in scene name or a .toml file")
    # studio, not the steps' default map: its three soft boxes give lights of three sizes and
    # no source so small that brute force's importance sampling finds it at once; the runs of
    # docs/benchmark.md compare across versions on it.
    parser.add_argument("--env", default="studio",
                        help="environment map of the environment methods: a built-in name or an EXR "
                             "file (default: studio)")
    parser.add_argument("--size", type=SIZE.parse,
                        help="WIDTHxHEIGHT of the frame (default 800x450, --quick 96x54)")


def check_group(group):
    """The group `--only` names, or a LessonError naming the groups there are."""
    from lesson_app.bench.sweeps import GROUPS
    from lesson_app.errors import LessonError

    known = (*GROUPS, *SUCCESSOR_GROUPS)
    if group is not None and group not in known:
        raise LessonError(f"bench --only {group}: no such group; the groups are {', '.join(known)}")
    return group


def run(args) -> dict:
    """Measure every point and write the files; returns what results.json holds, for the tests."""
    if check_group(getattr(args, "only", None)) in SUCCESSOR_GROUPS:
        import importlib

        return importlib.import_module(SUCCESSOR_GROUPS[args.only]).run(args)
    import os
    import sys

    from tqdm import tqdm

    from lesson_app.job import Job
    from lesson_app.bench import (analysis, comparisons, measure, methods, plots, report,
                                  report_comparisons, sweeps)
    from lesson_app.bench.measuring_run import MeasuringRun
    from lesson_app.lights.environment.envmap import load_env
    from lesson_app.resources import display_path

    measuring = MeasuringRun(args, sweeps.QUICK, sweeps.FULL)
    folder, config = measuring.folder, measuring.config
    group = check_group(getattr(args, "only", None))
    # The scene and the map, read and checked now (bad input costs no rendering).
    env_job = Job.make("env_shadows", args.scene, config.size, config.time, env=args.env)
    Job.make("filter_size", args.scene, config.size, config.time)
    env_light = sweeps.environment_light(env_job.scene)
    env = load_env(env_light.map, sanitize=env_light.sanitize)
    plan = sweeps.only(sweeps.build(config, env), group)
    gpu = measuring.open_gpu()
    load = report.LoadSampler()

    static_jobs = [Job.make(step, "contact", config.size, config.time,
                                     [f"shadow_map_size={config.map_size}"] if config.map_size else [])
                   for step in ("shadow_map", "pcf", "csm", "filter_size")
                   if group in (None, sweeps.STATIC)]
    frames = config.frames * config.repeats * len(plan.points)
    bar = tqdm(total=len(plan.truths) + frames + len(static_jobs), unit="frame", desc="bench",
               file=sys.stderr, disable=None, dynamic_ncols=True)
    truths = {}
    for key, truth in plan.truths.items():
        bar.set_postfix_str(f"truth {key}")
        truths[key] = methods.truth_outputs(truth, config, args.scene, args.env, gpu)
        bar.update()
    batches: dict = {}
    for point in plan.points:
        batches.setdefault(point.batch, []).append(point)
    rows, kept = [], []
    for name, points in batches.items():
        bar.set_postfix_str(f"{name}: {len(points)} points")
        load.sample()
        jobs = [methods.job_of(p, config, args.scene, args.env) for p in points]
        timings = measure.time_jobs(jobs, gpu, config.frames, config.warmup, tick=bar.update,
                                    repeats=config.repeats)
        for point, timing in zip(points, timings):
            keep: dict = {}
            truth = truths[point.truth]
            scores = [measure.score(timing.outputs, truth, keep)]
            for seed in point.seeds[1:]:  # the other seeds' error (the time is the first's)
                job = methods.job_of(point, config, args.scene, args.env, seed=seed)
                scores.append(measure.score(measure.render_once(job, gpu), truth))
            lo, hi = timing.spread
            rows.append({"method": point.method, "group": point.group, "step": point.step,
                         "params": point.params, "sweep": point.sweep, "lights": timing.lights,
                         "gpu_ms": timing.gpu_ms, "gpu_ms_lo": lo, "gpu_ms_hi": hi,
                         "repeats_ms": timing.repeats, "wall_ms": timing.wall_ms, "clock": timing.clock,
                         **measure.combine(scores),
                         "peak_bytes": timing.peak_bytes, "frames": timing.frames,
                         "truth": point.truth, "batch": point.batch, "pass_ms": timing.pass_ms})
            kept.append(keep)
    load.sample()
    static = []
    for job in static_jobs:
        bar.set_postfix_str(f"static {job.step.id}")
        static.append(measure.static_reuse(job, gpu))
        bar.update()
    bar.close()

    front = set(analysis.pareto_front(rows))
    for i, row in enumerate(rows):
        row["pareto"] = i in front
    ratios = analysis.ratios(rows)
    targets = {t: (analysis.cheapest(rows, t), analysis.lecture_vs_brute_force(rows, t))
               for t in analysis.RMSE_TARGETS}
    command = "lesson-app bench" + (" --quick" if args.quick else "") + \
        (f" --only {group}" if group else "") + \
        (f" --scene {args.scene}" if args.scene != "default" else "") + \
        (f" --env {args.env}" if args.env else "") + (f" --size {args.size}" if args.size else "") + \
        f" --out {args.out}"
    meta = {"command": command, "quick": bool(args.quick), "only": group, "machine": measuring.machine,
            "load_average_end": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
            "load_samples": load.samples, "provenance": report.provenance(),
            "repeats": config.repeats,
            "size": list(config.size), "scene": env_job.scene.name, "env": env.name,
            "time": config.time, "frames": config.frames, "warmup": config.warmup,
            "truths": {k: {"group": t.group, "step": t.step, "knobs": dict(t.knobs),
                           "samples": t.samples} for k, t in plan.truths.items()},
            "seconds": None}
    subtitle = f"{meta['machine']['renderer']}, {config.size[0]}x{config.size[1]}"
    # The plots go through the atomic PNG writer; the folder is made only now.
    folder.mkdir(parents=True, exist_ok=True)
    plots.pareto(rows, sorted(front), folder / "pareto.png", args.quick, subtitle)
    plots.scaling(rows, folder / "scaling.png", args.quick, subtitle)
    comparison = comparisons.compute(rows)
    crops = report_comparisons.save_crops(folder, rows, kept, truths, comparison)
    meta["seconds"] = measuring.seconds()
    report.write_files(folder, {
        "results.csv": report.csv_text(rows),
        "results.json": report.results_json(meta, rows, ratios, targets, static, plan.skipped,
                                            comparisons.as_json(comparison)),
        "report.md": report.markdown(meta, rows, ratios, targets, static, plan.skipped,
                                     comparison, crops)})
    print(f"wrote results.csv, results.json, pareto.png, scaling.png and report.md to "
          f"{display_path(folder)} ({len(rows)} points, {meta['seconds']:.0f} s)")
    if group is None:  # the point and the area light's charts, every method on each, beside it
        import importlib

        for name, module in SUCCESSOR_GROUPS.items():
            importlib.import_module(module).run(args)
    return {"meta": meta, "rows": rows, "ratios": ratios, "targets": targets, "static": static,
            "skipped": plan.skipped, "comparison": comparison}
