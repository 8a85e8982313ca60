"""The steps on screen: a Renderer for the left side, and one for the right made when the split
view first opens, both following the session's choice; and what each side's last frame gave
(its picture, smoothed timings, pass graph and lights), which the panel and the present read."""

from __future__ import annotations

import time

from lesson_app.gpu.shaders import ShaderError
from lesson_app.renderer import FrameInterrupted, Renderer
from lesson_app.window.timings import Smoothed


class Sides:
    def __init__(self, gpu, scene, session, size, preview, failed):
        self.gpu, self.scene, self.session = gpu, scene, session
        self.preview = preview  # learns each step's cost from its full frames
        self.failed = failed  # told of a program that does not compile (the banner shows it)
        self.left = Renderer(gpu, scene, session.step, session.knobs_of(session.step), size)
        self.right = None
        self.pictures: dict[str, object] = {}  # last good colour target per side
        self.timings = {"left": Smoothed(), "right": Smoothed()}
        self.graphs = {"left": [], "right": []}
        self.light_counts = {"left": 0, "right": 0}
        self.light_groups = {"left": "", "right": ""}  # what the environment's lights are
        self.renders = 0  # frames rendered (a still, paused view renders none)
        self.interrupted = 0  # frames stopped by input

    def renderers(self) -> list:
        return [r for r in (self.left, self.right) if r is not None]

    def follow(self, size) -> None:
        """Make the renderers show the session's steps. A step whose shader does not compile
        is not switched to: the last one stays on screen, and the error (file:line) shows."""
        s = self.session
        if self.left.step.id != s.step.id:
            s.index = self._switch(self.left, s.step, s.index_of(self.left.step))
            if not s.split:
                s.focus = s.index
        if s.split and self.right is None:
            try:
                self.right = Renderer(self.gpu, self.scene, s.right_step, s.knobs_of(s.right_step), size)
            except ShaderError as e:
                self.failed(e)
                s.split = False
        elif s.split and self.right.step.id != s.right_step.id:
            s.right_index = self._switch(self.right, s.right_step, s.index_of(self.right.step))

    def _switch(self, renderer, step, previous: int) -> int:
        try:
            renderer.set_step(step, self.session.knobs_of(step))
        except ShaderError as e:
            self.failed(e)
            back = self.session.steps[previous]
            renderer.set_step(back, self.session.knobs_of(back))
            return previous
        return self.session.index_of(step)

    def at_level(self, level, size) -> None:
        for r in self.renderers():
            r.size, r.light_limit = level.size(size), level.lights
            r.hold_frusta = not level.full

    def render(self, t: float, level, interrupt) -> tuple[bool, float]:
        """Render the side(s) shown at `level`: whether the frame is complete (input may stop
        it: the last pictures stay), and the seconds it took."""
        began = time.perf_counter()
        done = self._render("left", self.left, t, level, interrupt)
        if done and self.session.split:
            done = self._render("right", self.right, t, level, interrupt)
        seconds = time.perf_counter() - began
        if done:
            self.preview.took([st.id for st in self.session.shown()], level, seconds)
        return done, seconds

    def _render(self, side: str, renderer, t: float, level, interrupt) -> bool:
        start = time.perf_counter()
        try:
            frame = renderer.render(t, interrupt=interrupt)
        except FrameInterrupted:
            self.interrupted += 1
            return False
        except ShaderError as e:  # a program first compiled this frame: keep the last picture
            self.failed(e)
            return True  # the same again would fail the same way, until a file changes
        self.renders += 1
        self.preview.learn(renderer.step.id, level, frame, time.perf_counter() - start,
                           renderer.lights_offered)
        self.pictures[side] = frame.targets["display"]  # after exposure and tone mapping
        self.timings[side].add(frame.ms)
        # The pass graph of this frame (ran, cached or skipped, and why), and its lights.
        self.graphs[side] = [(p.name, status, reason) for p, status, reason in frame.ran]
        self.light_counts[side] = len(frame.lights)
        self.light_groups[side] = frame.light_groups.describe() if frame.light_groups else ""
        return True

    def shown_pictures(self):
        """(left, right) pictures to present; right is None unless the split view is open."""
        return self.pictures.get("left"), self.pictures.get("right") if self.session.split else None

    def release(self) -> None:
        for r in self.renderers():
            r.release()
        self.left = self.right = None
