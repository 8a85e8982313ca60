"""`lesson-app split-env`: the pre-computation of docs/lecture.md's slide 2.2 on its own, its
area lights as JSON (and a picture), for a built-in map or an EXR file."""

from __future__ import annotations

HELP = "split an environment map into area lights (the slides' pre-computation) -> JSON, PNG"


def add_arguments(p) -> None:
    from lesson_app.inputs import FACE_SIZE, THRESHOLD

    p.add_argument("--env", required=True, metavar="NAME|FILE",
                   help="a built-in map (stage, sky, studio, white, sun) or an EXR file (lat-long, or a cube: "
                        "stacked, multipart, or six files with {face} in the path)")
    p.add_argument("--threshold", required=True, type=THRESHOLD.parse, metavar="T",
                   help="t in (0, 1]: a rectangle grows while its next strip brings more than t of its "
                        "energy (smaller t: larger, fewer lights)")
    p.add_argument("--splitter", default="greedy",
                   help="greedy (the slides) or median_cut (Debevec 2005, at the greedy split's light count)")
    p.add_argument("--json", required=True, metavar="F.json", help="the lights (and dark rectangles) to write")
    p.add_argument("--png", metavar="F.png", help="also draw the map and its lights as a cube cross")
    p.add_argument("--size", type=FACE_SIZE.parse, default=64,
                   help=f"face size of a built-in map, {FACE_SIZE.number.range_text()} (a file keeps its own)")
    p.add_argument("--sanitize", action="store_true", help="replace NaN and Inf texels with 0 (a warning)")


def run(args) -> None:
    import json
    from pathlib import Path

    from lesson_app import images
    from lesson_app.lights.environment.envmap import load_env
    from lesson_app.lights.environment.split import check_threshold, save_png, split_env, to_json

    threshold = check_threshold(args.threshold, "--threshold")
    outputs = [Path(args.json)] + ([Path(args.png)] if args.png else [])
    for path in outputs:  # before any work: bad input writes nothing
        images.check_writable(path)
    env = load_env(args.env, size=args.size, sanitize=args.sanitize)
    split = split_env(env, threshold, args.splitter)
    data = {"env": args.env, **to_json(split)}
    # One line per light: a file of thousands of lights stays readable
    lines = [f' "{k}": {json.dumps(v)}' for k, v in data.items() if k not in ("lights", "dark")]
    for k in ("lights", "dark"):
        rows = ",\n  ".join(json.dumps(a) for a in data[k])
        lines.append(f' "{k}": [\n  {rows}\n ]' if rows else f' "{k}": []')
    text = "{\n" + ",\n".join(lines) + "\n}\n"
    images.atomic_write(Path(args.json), lambda tmp: Path(tmp).write_text(text))
    if args.png:
        save_png(args.png, env, split)
    print(f"{args.env}: {len(split.lights)} lights and {len(split.dark)} dark rectangles "
          f"({split.splitter}, t = {threshold:g}, faces {split.face_size}^2) -> {args.json}")
