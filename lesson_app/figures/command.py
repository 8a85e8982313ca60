"""`lesson-app figures --out DIR [--quick]`: every figure of registry.FIGURES as DIR/<name>.png,
and DIR/index.md listing each with its slide and caption. --quick renders smaller frames and
writes lower-resolution PNGs (for CI); the numbers are computed the same way."""

from __future__ import annotations

HELP = "make the lecture's figures (plots, diagrams, rendered images) in a folder"


def add_arguments(parser) -> None:
    parser.add_argument("--out", required=True, help="folder for the PNGs and index.md")
    parser.add_argument("--quick", action="store_true",
                        help="smaller renders and PNGs (CI); the same figures")
    parser.add_argument("--only", metavar="NAME[,NAME]",
                        help="only these figures (their file names without .png)")


def run(args) -> list:
    """Make the figures; returns (entry, made, path) for each, for the tests."""
    from pathlib import Path

    from lesson_app import headless
    from lesson_app.errors import LessonError, near_miss
    from lesson_app.figures import style
    from lesson_app.figures.frames import FigureContext
    from lesson_app.figures.registry import FIGURES
    from lesson_app.progress import Progress
    from lesson_app.resources import display_path

    entries = list(FIGURES)
    if args.only:
        names = [s.strip() for s in args.only.split(",") if s.strip()]
        known = {e.name for e in FIGURES}
        for name in names:
            if name not in known:
                raise LessonError(f"--only {name}: no such figure{near_miss(name, known)}; "
                                  f"figures: {', '.join(sorted(known))}")
        entries = [e for e in FIGURES if e.name in names]
    folder = Path(args.out)
    if folder.exists() and not folder.is_dir():
        raise LessonError(f"{display_path(folder)}: exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise LessonError(f"{display_path(folder)}: cannot create the folder ({e.strerror})") \
            from None

    ctx = FigureContext(quick=args.quick)
    made = []
    with Progress(len(entries), "figures") as progress:
        for entry in entries:
            figure = entry.make(ctx)
            path = folder / f"{entry.name}.png"
            style.save(figure.figure, path, quick=args.quick)
            made.append((entry, figure, path))
            progress.step(entry.name)
    index = folder / "index.md"
    index.write_text(_index(made, headless.shared_gpu().renderer, args.quick), encoding="utf-8")
    print(f"wrote {len(made) + 1} files to {display_path(folder)}")
    return made


def _index(made, renderer: str, quick: bool) -> str:
    command = "lesson-app figures" + (" --quick" if quick else "")
    lines = ["# Figures", "",
             f"The lecture's figures, remade by `{command}` from the steps' own code "
             f"(renderer: {renderer}).",
             "", "| slide | figure |", "|---|---|"]
    lines += [f"| {e.slide} | [{e.title}](#{_anchor(e)}) |" for e, _, _ in made]
    lines.append("")
    for entry, figure, path in made:
        lines += [f"## {entry.slide}: {entry.title}", "", f"![{entry.title}]({path.name})", "",
                  figure.caption, ""]
    return "\n".join(lines)


def _anchor(entry) -> str:
    """GitHub's anchor for the entry's heading: lower case, punctuation dropped, spaces to -."""
    text = f"{entry.slide}: {entry.title}".lower()
    return "".join(c for c in text if c.isalnum() or c in " -_").replace(" ", "-")
