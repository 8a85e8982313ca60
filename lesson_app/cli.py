"""lesson-app: the command line. Exit status 0 when done, 2 for bad input (one line on stderr,
nothing written), 1 for an internal error."""

from __future__ import annotations

import argparse
import os
import re
import sys

from lesson_app import inputs
from lesson_app.errors import LessonError


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse takes "-1e6", "-inf" and "-nan" for options (it knows only "-1" and "-.5"):
        # `--time -1e6` would be "expected one argument". A value that starts like a number is
        # a value, and its option's type says whether it is a valid one.
        self._negative_number_matcher = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)

    def error(self, message):  # one line, status 2, like every other bad input
        raise LessonError(message)


STEP_IDS = "{step ids}"  # in a help text: the ids of the step files, filled in when help is shown


class _StepsHelp(argparse.HelpFormatter):
    """Reads the step files only to show help: parsing stays as quick as without them (loading
    the steps imports numpy, 40 ms)."""

    def _get_help_string(self, action):
        text = super()._get_help_string(action)
        if text and STEP_IDS in text:
            from lesson_app.steps import all_steps

            try:
                ids = ", ".join(s.id for s in all_steps())
            except LessonError as e:
                ids = f"none readable ({e})"
            text = text.replace(STEP_IDS, ids.replace("%", "%%"))
        return text


def common_options(p: argparse.ArgumentParser) -> None:
    """The options every rendering command shares (render, reference, window, clip)."""
    p.add_argument("--scene", default="default", help="built-in scene name or a .toml file")
    p.add_argument("--size", type=inputs.SIZE.parse, default="960x540", help="WIDTHxHEIGHT")
    p.add_argument("--time", type=inputs.TIME.parse, default=0.0,
                   help=f"animation time, {inputs.TIME.number.range_text()}")
    p.add_argument("--set", dest="assignments", action="append", default=[], metavar="NAME=VALUE",
                   help="set a knob of the step (repeatable)")
    p.add_argument("--preset", help="one of the step's named knob sets")
    p.add_argument("--no-compute", action="store_true",
                   help="use the fragment-shader paths even where compute shaders exist")
    p.add_argument("--env", help="environment map: a built-in name (stage, sky, studio, white, sun) or an EXR file")
    p.add_argument("--sanitize", action="store_true",
                   help="replace NaN and Inf texels of the environment map with 0 (a warning, not an error)")


# Subcommands that live in their own modules: each module has HELP, add_arguments(parser) and
# run(args), and keeps heavy imports inside run() so that parsing stays fast.
COMMAND_MODULES = {
    "accuracy": "lesson_app.accuracy.command",
    "bench": "lesson_app.bench.command",
    "clip": "lesson_app.clip",
    "figures": "lesson_app.figures.command",
    "notebooks": "lesson_app.notebooks_command",
    "split-env": "lesson_app.split_command",
    "steps": "lesson_app.steps_command",
}


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="lesson-app", description="Real-time shadows, step by step.")
    sub = parser.add_subparsers(dest="command")

    p = sub.add_parser("render", help="render one step headlessly", formatter_class=_StepsHelp)
    p.add_argument("--step", help=f"the step to render: {STEP_IDS} (or its number, or NN_<id>)")
    p.add_argument("--compare", metavar="A,B", help="two steps side by side (left A, right B)")
    p.add_argument("--split", type=inputs.SPLIT.parse, default=0.5,
                   help="with --compare: where A ends (0..1)")
    p.add_argument("--out", required=True, help="PNG to write")
    p.add_argument("--exr", help="also write an EXR with R, G, B, V, A, P.X, P.Y, P.Z")
    p.add_argument("--explain", action="store_true", help="print the passes that ran with their ms")
    p.add_argument("--json", action="store_true", help="with --explain: the pass graph as JSON")
    p.add_argument("--frames", type=inputs.FRAMES.parse, default=1,
                   help="render N consecutive frames (1/30 s apart), explain each; the last is written")
    p.add_argument("--no-cache", action="store_true",
                   help="run every pass every frame (no reuse of unchanged shadow maps)")
    p.add_argument("--against-reference", metavar="REF.exr",
                   help="print V's RMSE, max error and share off by > 0.05 against a reference EXR "
                        "(one made by `lesson-app reference` for the same step, scene, knobs, size and time)")
    p.add_argument("--force", action="store_true",
                   help="with --against-reference: compare even with a reference made for another "
                        "frame, or one that does not say (a warning, not an error)")
    common_options(p)

    p = sub.add_parser("reference", help="ray-cast ground truth of a step's frame (Embree)",
                       formatter_class=_StepsHelp)
    p.add_argument("--step", required=True,
                   help=f"the step whose frame to ray-cast: {STEP_IDS} (or its number, or NN_<id>)")
    p.add_argument("--out", required=True,
                   help="EXR to write (R, G, B, V, A, P.*, E; its header records how it was made)")
    p.add_argument("--samples", type=inputs.SAMPLES.parse, default=64,
                   help="rays per pixel and light (stratified)")
    p.add_argument("--png", help="also write the reference picture as a PNG")
    common_options(p)

    p = sub.add_parser("window", help="open the classroom window (the default command)",
                       formatter_class=_StepsHelp)
    p.add_argument("--step", help=f"the step to open on: {STEP_IDS} (or its number, or NN_<id>; "
                                  "default the first)")
    p.add_argument("--ui-scale", type=inputs.UI_SCALE.parse, default=None,
                   help="the panel's text and width, 0.75 to 3 (default: from the monitor's "
                        "DPI and height; keys + and - change it live)")
    common_options(p)

    p = sub.add_parser("walkthrough", help="render every step and its presets to a folder")
    p.add_argument("--out", required=True, help="folder for the pictures and index.md")
    p.add_argument("--scene", default="default")
    p.add_argument("--size", type=inputs.SIZE.parse, default="640x360")
    p.add_argument("--time", type=inputs.TIME.parse, default=0.7)
    p.add_argument("--no-compute", action="store_true")
    p.add_argument("--env", help="environment map for the environment steps (default: stage)")

    import importlib

    for name, module in COMMAND_MODULES.items():
        mod = importlib.import_module(module)
        mod.add_arguments(sub.add_parser(name, help=mod.HELP))
    return parser


def cmd_render(args) -> None:
    from lesson_app import headless, images
    from lesson_app.job import Job, check_environment

    if bool(args.step) == bool(args.compare):
        raise LessonError("render: give --step ID, or --compare A,B")
    if args.compare:
        from lesson_app.compare import render_compare

        images.check_writable(args.out)
        with headless.no_compute(args.no_compute):
            picture, results = render_compare(args.compare, args.scene, args.size, args.time,
                                              args.assignments, args.split, args.env, args.sanitize)
        images.save_png(args.out, picture)
        if args.explain:
            for name, result in zip(args.compare.split(","), results):
                print(f"[{name.strip()}]\n{headless.explain(result)}")
        return
    job = Job.make(args.step, args.scene, args.size, args.time, args.assignments, args.preset,
                            args.env, args.sanitize)
    images.check_writable(args.out)
    if args.exr:
        images.check_writable(args.exr)
    ref = None
    if args.against_reference:
        from dataclasses import replace

        from lesson_app.reference.record import check_made_for
        from lesson_app.reference.truth import load_reference

        ref = load_reference(args.against_reference)
        # Before any GPU time: a reference for another frame gives a number that means nothing.
        # The frame compared is the last one written.
        last = replace(job, time=job.time + (args.frames - 1) * headless.FRAME_STEP)
        warning = check_made_for(args.against_reference, ref, last, force=args.force)
        if warning:
            print(f"lesson-app: warning: {warning}", file=sys.stderr)
    with headless.no_compute(args.no_compute) as gpu:
        results = headless.render_frames(job, args.frames, gpu, cache=not args.no_cache)
    result = results[-1]
    images.save_png(args.out, result.srgb8())
    if args.exr:
        images.save_exr(args.exr, result.outputs)
    if args.explain and args.json:
        import json

        print(json.dumps([headless.explain_json(r) for r in results], indent=1))
    elif args.explain:
        for i, r in enumerate(results):
            if len(results) > 1:
                print(f"frame {i + 1} (t = {r.frame.t:.3f} s)")
            print(headless.explain(r))
    if ref is not None:
        from lesson_app.reference.truth import errors

        for key, label in (("V", "V"), ("rgb", "radiance")):
            e = errors(result.outputs, ref, key)
            print(f"against {args.against_reference} ({label}, {e['pixels']} lit pixels): RMSE {e['rmse']:.4f}, "
                  f"max abs error {e['max_err']:.4f}, off by > 0.05: {100 * e['frac_off']:.2f} %")


def cmd_reference(args) -> None:
    from lesson_app import headless, images
    from lesson_app.job import Job, check_environment
    from lesson_app.reference.record import made_with
    from lesson_app.reference.truth import reference

    job = Job.make(args.step, args.scene, args.size, args.time, args.assignments, args.preset,
                            args.env, args.sanitize)
    images.check_writable(args.out)
    if args.png:  # before the rays: a bad --png must not cost them, nor leave the EXR alone
        images.check_writable(args.png)
    record = made_with(job, args.samples)
    with headless.no_compute(args.no_compute) as gpu:
        outputs = reference(job, gpu, args.samples, progress=sys.stderr.isatty())
    images.save_exr(args.out, outputs, record)
    if args.png:
        images.save_png(args.png, images.to_srgb8(outputs["rgb"]))


def cmd_window(args) -> None:
    from lesson_app import headless
    from lesson_app.job import Job, check_environment
    from lesson_app.steps import all_steps
    from lesson_app.window.app import run

    # The same validation as `render`, before any window opens: bad input is one line, exit 2.
    job = Job.make(args.step or all_steps()[0].id, args.scene, args.size, args.time,
                            args.assignments, args.preset, args.env, args.sanitize)
    # Every step can be opened from the window: a map that cannot be read is refused now, not
    # when an environment step is chosen in front of the class.
    check_environment(job.scene)
    run(job, no_compute=args.no_compute, ui_scale=args.ui_scale)


def cmd_walkthrough(args) -> None:
    from lesson_app import walkthrough

    walkthrough.run(args.out, scene=args.scene, size=args.size, time=args.time,
                    no_compute=args.no_compute, env=args.env)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    from lesson_app.errors import new_command

    new_command()
    try:
        args = build_parser().parse_args(argv or ["window"])  # no arguments: the window
        builtin = {"render": cmd_render, "window": cmd_window,
                   "walkthrough": cmd_walkthrough, "reference": cmd_reference}
        if args.command in builtin:
            builtin[args.command](args)
        else:
            import importlib

            importlib.import_module(COMMAND_MODULES[args.command]).run(args)
        return 0
    except LessonError as e:
        print(f"lesson-app: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except Exception as e:  # an internal error: say so, and show the trace only on request
        if os.environ.get("LESSON_APP_DEBUG"):
            raise
        print(f"lesson-app: internal error: {type(e).__name__}: {e} "
              "(set LESSON_APP_DEBUG=1 for the traceback)", file=sys.stderr)
        return 1
