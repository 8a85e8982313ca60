"""How the window answers, measured with real X input (xdotool) on the display given by
DISPLAY: frames a second while the camera is dragged (the previews), the time the full picture
takes once still, and the latency of a step key and of Esc sent while a full frame renders.

    python -m lesson_app.window.responsiveness [--step env_shadows] [--size 1280x720] [--drag 4]
                                               [--key-after 0.5]

Times are wall clock on this machine's renderer (named in the output); a frame counts when
the window presents it."""

from __future__ import annotations

import argparse
import statistics
import subprocess
import threading
import time

import glfw

from lesson_app.headless import Job
from lesson_app.window.app import App


def _xdotool(*args: str) -> None:
    subprocess.run(["xdotool", *args], check=True, timeout=60)


class Recorder:
    """Turns of the window's loop, with the frames each presented."""

    def __init__(self, app: App):
        self.app = app
        self.frames: list[tuple] = []  # (when, level, renderer size, what the panel said)

    def turn(self) -> bool:
        """One turn; True when it presented a newly rendered frame."""
        before = self.app.sides.renders
        self.app.turn()
        if self.app.sides.renders != before:
            said = next((i for i in self.app.panel.shown if i.startswith("picture:")), None)
            self.frames.append((time.perf_counter(), self.app.scheduler.level, self.app.left.size, said))
            return True
        return False

    def until(self, done, timeout: float = 600.0) -> float:
        start = time.perf_counter()
        while not done() and time.perf_counter() - start < timeout:
            self.turn()
        return time.perf_counter() - start


def drag(window: int, x: int, y: int, seconds: float, step_px: int = 4, every: float = 0.02):
    """A left-button drag from (x, y), right by `step_px` every `every` seconds (in a thread:
    the window's loop runs meanwhile)."""
    moves = []
    for _ in range(int(seconds / every)):
        moves += ["mousemove_relative", "--", str(step_px), "0", "sleep", str(every)]
    args = ["mousemove", "--window", str(window), str(x), str(y), "mousedown", "1", *moves, "mouseup", "1"]
    thread = threading.Thread(target=_xdotool, args=args)
    thread.start()
    return thread


def measure(step: str, size: tuple[int, int], drag_s: float, env: str | None = None,
            key_after: float = 0.5) -> dict:
    app = App(Job.make(step, "default", size, 0.7, env=env), paused=True, vsync=False, ui_scale=1.0)
    rec = Recorder(app)
    try:
        window = glfw.get_x11_window(app.display.window)
        out = {"step": step, "size": size, "view": app.layout.size, "renderer": app.gpu.renderer}
        out["first_full_s"] = rec.until(lambda: app.sides.renders >= 1)
        x0, w = app.layout.view_in_window
        thread = drag(window, int(x0 + w / 3), size[1] // 2, drag_s)
        start = time.perf_counter()
        while thread.is_alive():
            rec.turn()
        end = time.perf_counter()
        during = [f for f in rec.frames if start <= f[0] <= end]
        gaps = [b[0] - a[0] for a, b in zip(during, during[1:])]
        out["drag_fps"] = len(during) / (end - start)
        out["drag_frame_s_median"] = statistics.median(gaps) if gaps else float("nan")
        out["drag_levels"] = sorted({f[1].label(app.left.lights_offered) for f in during})
        out["drag_sizes"] = sorted({f[2] for f in during})
        out["refine_s"] = rec.until(lambda: app.still)
        out["still_label"] = app.picture_label
        # A step key and Esc while a full frame renders (Home: the camera back, one full frame).
        other = "2" if app.session.step.number == 1 else "1"
        for key, done, name in ((other, lambda: app.sides.renders and app.left.step.id != step and app.shows_a_frame, "step_key_s"),
                                ("Escape", lambda: app.should_close, "esc_s")):
            if name == "esc_s":  # back on the slow step, its full frame under way
                app.choose_step(app.session.index_by_id(step))
            glfw.post_empty_event()
            app.input.handle_key(glfw.KEY_HOME)
            began = [None]

            def send(key=key):
                time.sleep(key_after)
                began[0] = time.perf_counter()
                _xdotool("key", "--window", str(window), key)

            thread = threading.Thread(target=send)
            thread.start()
            rec.until(lambda: began[0] is not None and done())
            out[name] = time.perf_counter() - began[0]
            thread.join()
        out["interrupted"] = app.sides.interrupted
        return out
    finally:
        app.close()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m lesson_app.window.responsiveness")
    p.add_argument("--step", action="append",
                   help="step id (repeatable; default filter_size and env_shadows); the step key "
                        "measured is 1 (2 on step 1)")
    p.add_argument("--size", default="1280x720")
    p.add_argument("--drag", type=float, default=4.0, help="seconds of dragging")
    p.add_argument("--env", default=None)
    p.add_argument("--key-after", type=float, default=0.5,
                   help="seconds into the full frame at which the step key and Esc are sent")
    args = p.parse_args(argv)
    size = tuple(int(v) for v in args.size.split("x"))
    for step in args.step or ["filter_size", "env_shadows"]:
        r = measure(step, size, args.drag, args.env, args.key_after)
        print(f"{r['step']} window {size[0]}x{size[1]} (view {r['view'][0]}x{r['view'][1]}), {r['renderer']}")
        print(f"  first full frame            {r['first_full_s']:.2f} s")
        print(f"  drag: {r['drag_fps']:.1f} frames/s, median {1e3 * r['drag_frame_s_median']:.0f} ms apart, "
              f"at {', '.join(r['drag_levels'])} {r['drag_sizes']}")
        print(f"  still: full picture after   {r['refine_s']:.2f} s ({r['still_label']})")
        print(f"  step key during a full frame: the other step on screen after {1e3 * r['step_key_s']:.0f} ms")
        print(f"  Esc during a full frame: closed after {1e3 * r['esc_s']:.0f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
