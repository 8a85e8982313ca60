"""`lesson-app clip --step ID --sweep WHAT=FROM:TO --out FILE.gif|.mp4`: a short clip for a
slide, one step's frames while one thing changes: a knob of the step (`M=1:32`,
`light_size=0.2:2`, `filter=sat,mip`), the camera's orbit about its target in degrees
(`orbit=0:360`) or the animation's time in seconds (`time=0:4`). Each frame is labelled with
the step and the value it shows. The frames are drawn on one renderer (so that what does not
change is not drawn again) and written by imageio: a GIF with Pillow, an MP4 with the ffmpeg
binary imageio-ffmpeg ships (H.264, yuv420p: the frame padded to even sizes)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

from lesson_app import inputs
from lesson_app.errors import LessonError

HELP = "render a clip (GIF or MP4) of one step while a knob, the camera's orbit or the time sweeps"
FORMATS = (".gif", ".mp4")
SPECIAL = {"orbit": "degrees about the camera's target", "time": "the animation's time, seconds"}


def add_arguments(p) -> None:
    from lesson_app.cli import STEP_IDS, common_options

    p.add_argument("--step", required=True, help=f"the step: {STEP_IDS} (or its number)")
    p.add_argument("--sweep", required=True, metavar="WHAT=FROM:TO",
                   help="a knob of the step, orbit (degrees) or time (seconds), over FROM:TO, or "
                        "a comma-separated list of values (an enum's choices)")
    p.add_argument("--out", required=True, help="the clip to write: .gif or .mp4")
    p.add_argument("--frames", type=inputs.CLIP_FRAMES.parse, default=32,
                   help=f"frames of a FROM:TO sweep (an int knob has at most one per value), "
                        f"{inputs.CLIP_FRAMES.number.range_text()}")
    p.add_argument("--fps", type=inputs.FPS.parse, default=10.0,
                   help=f"frames a second, {inputs.FPS.number.range_text()}")
    common_options(p)
    p.set_defaults(size="480x270")


@dataclass(frozen=True)
class Sweep:
    what: str  # a knob's name, "orbit" or "time"
    values: tuple  # one per frame

    def label(self, value) -> str:
        if self.what == "orbit":
            return f"orbit {value:g} deg"
        if self.what == "time":
            return f"t = {value:.2f} s"
        return f"{self.what} = {value:g}" if isinstance(value, float) else f"{self.what} = {value}"


def parse_sweep(text: str, step, frames: int) -> Sweep:
    """WHAT=FROM:TO or WHAT=A,B,C, checked against the step's knob (its type and range) or the
    camera's orbit and the time."""
    if "=" not in text:
        raise LessonError(f"--sweep {text}: expected WHAT=FROM:TO (a knob of {step.id}, orbit or time)")
    what, spec = (s.strip() for s in text.split("=", 1))
    knob = step.knobs.get(what)
    if knob is None and what not in SPECIAL:
        from lesson_app.errors import near_miss

        names = sorted(step.knobs) + sorted(SPECIAL)
        raise LessonError(f"--sweep {what}: not a knob of {step.id}, nor orbit or time"
                          f"{near_miss(what, names)}")
    where = f"--sweep {what}"
    if "," in spec or ":" not in spec:
        if knob is None:
            raw = [_number(v, where) for v in spec.split(",")]
        else:
            raw = [knob.parse(v.strip(), "--sweep") for v in spec.split(",")]
        if len(raw) < 2:
            raise LessonError(f"{where}={spec}: give FROM:TO or at least two values")
        return Sweep(what, tuple(raw))
    lo_text, hi_text = spec.split(":", 1)
    if knob is None:
        lo, hi = _number(lo_text, where), _number(hi_text, where)
        if what == "time":
            inputs.TIME.check(lo)
            inputs.TIME.check(hi)
        return Sweep(what, tuple(lo + (hi - lo) * i / (frames - 1) for i in range(frames)))
    if knob.type not in ("int", "float"):
        raise LessonError(f"{where}: {knob.type} knob; list its values (e.g. {what}="
                          f"{','.join(map(str, knob.samples(2)))})")
    lo, hi = knob.parse(lo_text.strip(), "--sweep"), knob.parse(hi_text.strip(), "--sweep")
    return Sweep(what, tuple(knob.samples(frames, lo, hi)))


def _number(text: str, where: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise LessonError(f"{where}: {text!r} is not a number") from None
    if not math.isfinite(x):
        raise LessonError(f"{where}: {text!r} is not a finite number")
    return x


def label_frame(rgb: np.ndarray, text: str) -> np.ndarray:
    """The frame with `text` in its lower left corner, white on a dark band (readable on any
    picture), its size from the frame's height."""
    import numpy as np
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(rgb)
    size = max(10, rgb.shape[0] // 18)
    font = ImageFont.load_default(size=size)
    draw = ImageDraw.Draw(img)
    x0, y0, x1, y1 = draw.textbbox((0, 0), text, font=font)
    pad = size // 3
    h = y1 - y0 + 2 * pad
    top = rgb.shape[0] - h
    draw.rectangle((0, top, x1 - x0 + 2 * pad, rgb.shape[0]), fill=(16, 16, 20))
    draw.text((pad - x0, top + pad - y0), text, font=font, fill=(255, 255, 255))
    return np.asarray(img)


def _even(rgb: np.ndarray) -> np.ndarray:
    """Padded by a row and a column as needed: H.264's yuv420p wants even sizes."""
    import numpy as np

    h, w = rgb.shape[:2]
    return np.pad(rgb, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")


def write_clip(path: str, frames: list, fps: float) -> None:
    import imageio.v2 as imageio

    if path.lower().endswith(".gif"):
        # Pillow's GIF writer: duration per frame in ms, loop forever.
        imageio.mimsave(path, frames, format="GIF", duration=1000.0 / fps, loop=0)
        return
    with imageio.get_writer(path, format="FFMPEG", fps=fps, codec="libx264", quality=8,
                            pixelformat="yuv420p", macro_block_size=1) as writer:
        for f in frames:
            writer.append_data(_even(f))


def render_sweep(job, sweep: Sweep, assignments=(), no_compute: bool = False) -> list:
    """The labelled frames, one per value of the sweep, on one renderer."""
    from lesson_app import headless
    from lesson_app.job import Job
    from lesson_app.progress import Progress
    from lesson_app.scene.transforms import orbit

    frames = []
    with Progress(len(sweep.values), "clip") as progress, headless.no_compute(no_compute) as gpu:
        r = headless.renderer_for(gpu, job)
        try:
            camera = job.scene.camera
            for value in sweep.values:
                t = job.time
                if sweep.what == "orbit":
                    r.scene = replace(job.scene, camera=orbit(camera, value))
                elif sweep.what == "time":
                    t = value
                else:
                    r.set_step(job.step, job.step.knob_values(
                        job.preset, [*assignments, f"{sweep.what}={value}"]))
                result = headless.render(replace(job, time=t), gpu, r)
                text = f"{job.step.number:02d} {job.step.id}   {sweep.label(value)}"
                frames.append(label_frame(result.srgb8(), text))
                progress.step(sweep.label(value))
        finally:
            r.release()
    return frames


def run(args) -> None:
    from lesson_app import headless, images
    from lesson_app.job import Job

    out = str(args.out)
    if not out.lower().endswith(FORMATS):
        raise LessonError(f"--out {out}: a clip is .gif or .mp4")
    job = Job.make(args.step, args.scene, args.size, args.time, args.assignments, args.preset,
                            args.env, args.sanitize)
    sweep = parse_sweep(args.sweep, job.step, args.frames)
    images.check_writable(out)
    frames = render_sweep(job, sweep, args.assignments, args.no_compute)
    write_clip(out, frames, args.fps)
    size = Path(out).stat().st_size
    print(f"wrote {out}: {len(frames)} frames of {frames[0].shape[1]}x{frames[0].shape[0]} at "
          f"{args.fps:g} fps ({size / 1024:.0f} KiB)")
