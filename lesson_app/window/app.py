"""The classroom window: the same Renderer as the headless path, plus input, the panel and
presentation. `App.step_once()` is one turn of the loop (events, shader watch, render,
present, panel, swap), so a test can drive the window frame by frame; `run()` repeats it."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import glfw
import moderngl
import numpy as np
from imgui_bundle import imgui
from imgui_bundle.python_backends.glfw_backend import GlfwRenderer

from lesson_app import images
from lesson_app.errors import LessonError
from lesson_app.gpu.context import wrap
from lesson_app.gpu.shaders import ShaderError
from lesson_app.renderer import FrameInterrupted, Renderer
from lesson_app import resources
from lesson_app.steps import read_steps
from lesson_app.window import input as keys
from lesson_app.window.camera import Orbit
from lesson_app.window.display import Display
from lesson_app.window.panel import WIDTH as PANEL_WIDTH, Panel
from lesson_app.window.present import Presenter
from lesson_app.window.preview import DIVISORS, FULL, PLAYING_DIVISOR, QUIET_S, Preview
from lesson_app.window.session import Session
from lesson_app.window.timings import Smoothed
from lesson_app.window.watch import FolderWatcher, ShaderWatcher

TITLE_EVERY = 0.25  # seconds between title updates (each is a round trip to the X server)
GRAB_PX = 6  # how near the divider a press grabs it rather than orbiting
IDLE_WAIT = 0.25  # seconds a still view waits for input (the shader watch still runs this often)
SETTLE_FRAMES = 3  # frames presented after the last input before a still view stops drawing
NOTE_SECONDS = 3.0  # how long a confirmation (shaders reloaded, screenshot written) stays up
UI_SCALES = (0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0)  # of ImGui's 13 px font and the panel


LAID_OUT_FOR = 720  # the monitor height (px) the panel's 1x is laid out for


def default_ui_scale(content_scale: float, height: int) -> float:
    """The panel's scale without --ui-scale: the desktop's content scale (its DPI setting), and
    at least the monitor's height over 720 px, so that the text is as large a share of the
    screen as at 1280 x 720 (a 1920 x 1080 projector: 1.5); the largest listed scale not above."""
    wanted = max(content_scale, height / LAID_OUT_FOR, UI_SCALES[0])
    return max(u for u in UI_SCALES if u <= wanted + 1e-6)


def _own_camera(scene):
    """The scene with a camera of its own for the orbit to move, leaving the loaded one as
    the scene file describes it."""
    cam = scene.camera
    return dataclasses.replace(scene, camera=dataclasses.replace(
        cam, position=cam.position.copy(), target=cam.target.copy(), up=cam.up.copy()))


class App:
    def __init__(self, job, *, no_compute: bool = False, paused: bool = False,
                 watch_interval: float = 0.5, vsync: bool = True, ui_scale: float | None = None,
                 steps_folder: Path | None = None, quiet: float = QUIET_S):
        self.steps_folder = Path(steps_folder or resources.steps_dir())
        self.session = Session(read_steps(self.steps_folder), job.step, job.knobs, job.time, paused)
        self.scene = _own_camera(job.scene)
        self.orbit = Orbit(self.scene.camera)
        self.shader_error = self.knob_error = self.gl_error = self.file_error = None
        self.step_error = None  # a step file edited into one that does not load
        self.last_screenshot = None
        self.timings = {"left": Smoothed(), "right": Smoothed()}
        self.graphs = {"left": [], "right": []}
        self.light_counts = {"left": 0, "right": 0}
        self.light_groups = {"left": "", "right": ""}  # what the environment's lights are
        self.frame_ms = Smoothed()
        self.title = ""
        self.left = self.right = self.presenter = self._imgui = None
        self._pictures: dict[str, object] = {}  # last good colour target per side
        self._reload = self._screenshot = False
        self._drag, self._cursor = None, (0.0, 0.0)
        self.title_at = 0.0
        self.preview = Preview()
        self.quiet = quiet  # seconds without a change before the full picture
        self.level = FULL  # what the pictures on screen were rendered at
        self._rendering = FULL  # what the frame in progress renders at
        self._moved_at = -float("inf")  # when the camera or a knob last changed
        self._urgent = False  # a key since the frame in progress began: a preview stops too
        self.note, self._note_until = "", 0.0  # a short confirmation over the view
        # Input seen (every callback counts it), and as much of it as the last presented frame
        # had: a still view with nothing new is not drawn again (the panel and present would
        # cost a third of a core four times a second, a laptop's battery in a lecture).
        self._inputs, self._presented = 0, -1
        self._settle = 0  # frames still to present after input: imgui settles over a few
        self.presents = 0  # frames presented (panel drawn, buffers swapped)
        self._steps_changed = False  # a step file changed, seen while idle
        self.renders = 0  # frames rendered (a still, paused view renders none)
        self.interrupted = 0  # frames stopped by input
        self.iconified = False
        self._changed = False  # input since the frame in progress began that changes the picture
        self._drawn = None  # what the pictures on screen were rendered from
        self.display = Display(job.size, "lesson_app", vsync=vsync)
        self.ui_scale = float(ui_scale) if ui_scale is not None else default_ui_scale(*self.display.monitor())
        try:
            self.ctx = moderngl.create_context()
            self.gpu = wrap(self.ctx, no_compute=no_compute)
            self.x0, self.size = self._view()
            self.left = Renderer(self.gpu, self.scene, self.session.step,
                                 self.session.knobs_of(self.session.step), self.size)
            self.presenter = Presenter(self.ctx)
            self.watcher = ShaderWatcher(watch_interval)
            self.step_watcher = FolderWatcher(self.steps_folder, "[0-9][0-9]_*.toml", watch_interval)
            self._imgui_context = imgui.create_context()  # its own: two windows may be open
            imgui.get_io().set_ini_filename(None)  # no imgui.ini in the lecturer's folder
            self._imgui = GlfwRenderer(self.display.window)
            self._install_callbacks()
            self.panel = Panel(self)
        except BaseException:
            self.close()
            raise

    # -- input ------------------------------------------------------------------------------------
    def _install_callbacks(self) -> None:
        """After the imgui backend's, which it replaces; each forwards to imgui first and acts
        only where imgui does not want the input (typing in a field, a press on the panel)."""
        win = self.display.window
        glfw.set_key_callback(win, self.on_key)
        glfw.set_mouse_button_callback(win, self.on_mouse_button)
        glfw.set_cursor_pos_callback(win, self.on_cursor)
        glfw.set_scroll_callback(win, self.on_scroll)
        glfw.set_window_iconify_callback(win, self.on_iconify)
        glfw.set_window_refresh_callback(win, self.on_refresh)
        char = glfw.set_char_callback(win, None)  # imgui's, wrapped: typing counts as input
        glfw.set_char_callback(win, lambda w, c: (self._input(), char and char(w, c)))

    def _input(self) -> None:
        self._inputs += 1

    def on_refresh(self, win) -> None:
        """The window's contents were lost (uncovered, resized): present again."""
        self._input()

    def on_iconify(self, win, iconified) -> None:
        self._input()
        self.iconified = bool(iconified)

    def on_key(self, win, key, scancode, action, mods) -> None:
        self._input()
        self._imgui.keyboard_callback(win, key, scancode, action, mods)
        if action != glfw.RELEASE and not imgui.get_io().want_text_input:
            self.handle_key(key, mods, repeat=action == glfw.REPEAT)

    def on_mouse_button(self, win, button, action, mods) -> None:
        self._input()
        self._imgui.mouse_button_callback(win, button, action, mods)
        if button != glfw.MOUSE_BUTTON_LEFT:
            return
        if action == glfw.RELEASE:
            self._drag = None
        elif not imgui.get_io().want_capture_mouse:
            x = self._cursor[0]
            left, width = self.view_in_window
            near = abs(x - left - self.session.divider * width) <= GRAB_PX
            self._drag = "divider" if self.session.split and near else "orbit"

    def on_cursor(self, win, x, y) -> None:
        self._input()
        self._imgui.mouse_callback(win, x, y)
        dx, dy = x - self._cursor[0], y - self._cursor[1]
        self._cursor = (x, y)
        if self._drag == "orbit":
            self.orbit.drag(dx, dy)
            self.moved()
        elif self._drag == "divider":
            left, width = self.view_in_window
            self.session.divider = min(max((x - left) / max(width, 1), 0.0), 1.0)

    def on_scroll(self, win, dx, dy) -> None:
        self._input()
        self._imgui.scroll_callback(win, dx, dy)
        if not imgui.get_io().want_capture_mouse:
            self.orbit.zoom(dy)
            self.moved()

    def handle_key(self, key: int, mods: int = 0, repeat: bool = False):
        """Act on a key press; returns the action (None for a key that does nothing). Only
        state changes here: the GL work they imply happens in the next `step_once`."""
        s = self.session
        act = keys.action(key, mods, self.shown_knobs())
        kind = act[0] if act else None
        if repeat and kind not in ("step_by", "knob", "ui_scale"):
            return None  # a held key repeats moves, never toggles
        if kind not in (None, "screenshot", "panel", "ui_scale"):
            self._changed = self._urgent = True  # a frame in progress is for the old state: stop it
        if kind == "step" and s.by_number(act[1]) is not None:
            self.choose_step(s.by_number(act[1]))
        elif kind == "step_by":
            self.choose_step(s.step_by(act[1]))
        elif kind == "split":
            s.split = not s.split
        elif kind == "pause":
            s.clock.toggle()
        elif kind == "reload":
            self._reload = True
        elif kind == "screenshot":  # the view; with Shift the whole window, the panel too
            self._screenshot = "window" if mods & glfw.MOD_SHIFT else "view"
        elif kind == "panel":
            s.panel = not s.panel
        elif kind == "ui_scale":
            self.set_ui_scale(act[1])
        elif kind == "camera":
            self.orbit.reset()
        elif kind == "quit":
            glfw.set_window_should_close(self.display.window, True)
        elif kind == "knob":
            _, name, direction = act
            step = s.step if name in s.step.knobs else s.right_step
            knob = step.knobs[name]
            self.set_knob(step, name, keys.cycle(knob, s.knobs_of(step)[name], direction))
        return act

    def set_ui_scale(self, direction: int) -> None:
        """The next scale up or down the list; a scale given in between goes to its neighbour."""
        if direction > 0:
            self.ui_scale = next((u for u in UI_SCALES if u > self.ui_scale + 1e-6), UI_SCALES[-1])
        else:
            self.ui_scale = next((u for u in reversed(UI_SCALES) if u < self.ui_scale - 1e-6), UI_SCALES[0])

    def moved(self) -> None:
        """The camera or a knob changed: previews until the view is still again."""
        self._changed, self._moved_at = True, time.perf_counter()

    @property
    def interacting(self) -> bool:
        """The picture is changing: the animation plays, or the camera or a knob changed in
        the last `quiet` seconds."""
        return not self.session.clock.paused or time.perf_counter() - self._moved_at < self.quiet

    def split_labels(self) -> tuple[str, str]:
        s = self.session
        return f"{s.step.number} {s.step.id}", f"{s.right_step.number} {s.right_step.id}"

    def shown_knobs(self) -> dict:
        """The knobs of the step(s) on screen: the left one's first, as its shortcuts win."""
        s = self.session
        return {**(s.right_step.knobs if s.split else {}), **s.step.knobs}

    # -- what the panel and keys change -----------------------------------------------------------
    def choose_step(self, index: int) -> None:
        self.session.choose(index)

    def choose_right(self, index: int) -> None:
        self.session.right_index = index

    def set_knob(self, step, name: str, value) -> None:
        """The knob of `step`, and in the split view of the other step on screen where it
        declares it alike (the panel shows such a knob once: the two are compared under one
        value)."""
        s = self.session
        try:
            s.set_knob(step, name, value)
            self.knob_error = None
        except LessonError as e:
            self.knob_error = str(e)
            return
        self.moved()
        if s.split:
            other = s.right_step if step.id == s.step.id else s.step
            if s.shares(step, other, name):
                try:
                    s.set_knob(other, name, s.knobs_of(step)[name])
                except LessonError:
                    pass  # outside that step's range: it keeps its own value

    def apply_preset(self, step, preset: str) -> None:
        for name, value in step.presets[preset].values.items():
            self.set_knob(step, name, value)

    def reset_knobs(self, step) -> None:
        """`defaults`: the step shown (and the one beside it, for the knobs they share)."""
        for name, knob in step.knobs.items():
            self.set_knob(step, name, knob.default)

    @property
    def should_close(self) -> bool:
        return bool(glfw.window_should_close(self.display.window))

    @property
    def shows_a_frame(self) -> bool:
        """Whether the pictures on screen are a finished frame of what is asked now (none is
        after a change, while its frame renders)."""
        return self._drawn is not None

    @property
    def window_size(self) -> tuple[int, int]:
        return tuple(glfw.get_window_size(self.display.window))

    # -- one frame --------------------------------------------------------------------------------
    def step_once(self, capture: bool = False):
        """Events, shader watch, render, present, panel, swap. With `capture`, returns what the
        window shows (uint8 RGB, top row first), read back before the swap."""
        self.display.make_current()  # another context (a headless render) may have been made current
        imgui.set_current_context(self._imgui_context)
        glfw.poll_events()
        start = time.perf_counter()
        self._follow_size()
        if self._steps_changed or self.step_watcher.changed():
            self._steps_changed = False
            self.reload_steps()
        self._follow_steps()
        if self._reload or self.watcher.changed(self._shader_files()):
            self._reload_shaders()
        t = self.session.clock.time()
        level = self._level()
        state = self._state(t, level)
        rendering = state != self._drawn
        if rendering:  # a still, paused view keeps the pictures it has
            self._changed = self._urgent = False
            self._at_level(level)
            began = time.perf_counter()
            done = self._render("left", self.left, t)
            if done and self.session.split:
                done = self._render("right", self.right, t)
            rendered = time.perf_counter() - began
            if done:
                self.preview.took(self.shown_ids(), level, rendered)
            # Input during the last pass (after the renderer's last question) may have changed
            # what this picture should be: draw it again next turn.
            self._drawn = state if done and not self._changed else None
            if done:
                self.level = level
        right = self._pictures.get("right") if self.session.split else None
        self.presenter.draw(self.size, self._pictures.get("left"), right, self.session.divider, self.x0)
        self._check_gl()
        if self._screenshot == "view":
            self._screenshot = False
            self._write_screenshot(self.presenter.read(self.size, self.x0))  # the view only
        self._imgui.process_inputs()
        imgui.get_style().font_scale_main = self.ui_scale
        imgui.new_frame()
        self.panel.draw()
        imgui.render()
        self._imgui.render(imgui.get_draw_data())
        self._check_gl()
        picture = self.presenter.read(self.display.framebuffer_size) if capture else None
        if self._screenshot == "window":
            self._screenshot = False
            self._write_screenshot(self.presenter.read(self.display.framebuffer_size), "window")
        glfw.swap_buffers(self.display.window)
        self.presents += 1
        self._settle = SETTLE_FRAMES if self._inputs != self._presented else max(self._settle - 1, 0)
        self._presented = self._inputs
        if rendering:  # the ms of a frame rendered, not of a still view's panel
            self.frame_ms.add({"frame": (time.perf_counter() - start) * 1e3})
            self.preview.turned(time.perf_counter() - start, rendered)
        self._update_title()
        return picture

    def run(self) -> None:
        while not self.should_close:
            self.turn()

    def turn(self) -> None:
        """One turn of `run`: a frame, after waiting for input where there is nothing to draw."""
        if self.iconified or 0 in self.display.framebuffer_size:  # minimised: sleep
            glfw.wait_events_timeout(IDLE_WAIT)
            return
        if self.still:  # nothing to render: wait for input rather than redraw the panel
            glfw.wait_events_timeout(IDLE_WAIT)
            if self._idle():
                return
        elif self.session.clock.paused and self._drawn == self._state(self.session.clock.time(), self._level()):
            # a preview on screen and the view just stopped: wait for input until it is still
            glfw.wait_events_timeout(max(self.quiet - (time.perf_counter() - self._moved_at), 0.0))
        self.step_once()

    def _idle(self) -> bool:
        """Still, and nothing on screen would change: no input since the last presented frame
        (nor in the few before it), no confirmation due to go, the view's size and the watched
        files as they were. A changed file is left for step_once to act on."""
        if self._inputs != self._presented or self._settle > 0:
            return False
        if self.note and time.perf_counter() >= self._note_until:
            self.note = ""  # its time is up: draw it away, once
            return False
        if self._view() != (self.x0, self.size):
            return False
        if self.step_watcher.changed():
            self._steps_changed = True
            return False
        if self.watcher.changed(self._shader_files()):
            self._reload = True
            return False
        return True

    @property
    def still(self) -> bool:
        """Paused, and the pictures on screen are the full ones of the current state."""
        return self.session.clock.paused and self._drawn == self._state(self.session.clock.time(), FULL)

    def shown_ids(self) -> list[str]:
        s = self.session
        return [s.step.id] + ([s.right_step.id] if s.split else [])

    def _level(self):
        """The resolution and lights to render at: a preview while interacting, else full;
        while only the animation plays, a preview no coarser than PLAYING_DIVISOR."""
        if not self.interacting:
            return FULL
        moving = time.perf_counter() - self._moved_at < self.quiet
        return self.preview.choose(self.shown_ids(), DIVISORS[-1] if moving else PLAYING_DIVISOR)

    def _at_level(self, level) -> None:
        self._rendering = level
        for r in (self.left, self.right):
            if r is not None:
                r.size, r.light_limit = level.size(self.size), level.lights
                r.hold_frusta = not level.full

    @property
    def picture_label(self) -> str:
        """What the view shows: "full", or which preview (the panel says it)."""
        return self.level.label(self.left.lights_offered if self.left is not None else 0)

    def _state(self, t: float, level=FULL):
        """What the pictures are rendered from; the same again means the same pictures."""
        s = self.session
        shown = [s.step] + ([s.right_step] if s.split else [])
        return (tuple((st.id, tuple(s.knobs_of(st).values.items())) for st in shown), t,
                tuple(self.scene.camera.position), self.size, s.split, level)

    def _interrupt(self) -> bool:
        """Asked by the renderer between passes: input is handled now, and a frame that input
        has made stale (another step, a knob, Esc, a resize) stops rather than run to its end.
        A preview stops for a key only: while the camera or a knob moves it runs to its end
        (each one is short) and the next starts from where they are then."""
        glfw.poll_events()
        changed = self._urgent if self._previewing else self._changed
        return changed or self.should_close or self._view() != (self.x0, self.size)

    @property
    def _previewing(self) -> bool:
        return not self._rendering.full

    def _view(self):
        """Where the scene is drawn, in framebuffer pixels: (first column, size). Beside the
        panel where the window has room for both (a view at least as wide as the panel), so
        that the panel hides nothing; else the whole window, the panel over it."""
        w, h = self.display.framebuffer_size
        scale = w / max(self.window_size[0], 1)  # framebuffer pixels per window unit (HiDPI)
        panel = round(PANEL_WIDTH * self.ui_scale * scale) if self.session.panel else 0
        x0 = panel if w - panel >= panel else 0
        return x0, (w - x0, h)

    @property
    def view_in_window(self) -> tuple[float, float]:
        """The view's first column and width in window units (the mouse's and ImGui's)."""
        # Minimised, the framebuffer is 0 wide: keep the last view's units rather than divide by 0.
        scale = self.display.framebuffer_size[0] / max(self.window_size[0], 1) or 1.0
        return self.x0 / scale, self.size[0] / scale

    def _follow_size(self) -> None:
        x0, size = self._view()
        if (x0, size) != (self.x0, self.size) and 0 not in size:
            self.x0, self.size = x0, size
            self._at_level(FULL)
            self._pictures.clear()  # their textures are re-made at the new size
            self._drawn = None

    def _follow_steps(self) -> None:
        """Make the renderers show the session's steps. A step whose shader does not compile
        is not switched to: the last one stays on screen, and the error (file:line) shows."""
        s = self.session
        if self.left.step.id != s.step.id:
            s.index = self._switch(self.left, s.step, s.index_of(self.left.step))
            if not s.split:
                s.focus = s.index
        if s.split and self.right is None:
            try:
                self.right = Renderer(self.gpu, self.scene, s.right_step, s.knobs_of(s.right_step),
                                      self.size)
            except ShaderError as e:
                self.shader_error, s.split = str(e), False
        elif s.split and self.right.step.id != s.right_step.id:
            s.right_index = self._switch(self.right, s.right_step, s.index_of(self.right.step))

    def _switch(self, renderer, step, previous: int) -> int:
        try:
            renderer.set_step(step, self.session.knobs_of(step))
        except ShaderError as e:
            self.shader_error = str(e)
            back = self.session.steps[previous]
            renderer.set_step(back, self.session.knobs_of(back))
            return previous
        return self.session.index_of(step)

    def reload_steps(self) -> None:
        """The step files read again (an edit saved): the steps on screen take their new
        notice, knobs and program. A folder that no longer loads keeps the last good steps,
        its one-line error in the banner until an edit loads."""
        s = self.session
        before = s.steps, dict(s.knobs), (s.index, s.right_index, s.focus)
        try:
            s.replace_steps(read_steps(self.steps_folder))
            for r, step in ((self.left, s.step), (self.right, s.right_step)):
                if r is not None:
                    r.set_step(step, s.knobs_of(step))
        except (LessonError, ShaderError) as e:
            s.steps, s.knobs = before[0], before[1]
            s.index, s.right_index, s.focus = before[2]
            for r, step in ((self.left, s.step), (self.right, s.right_step)):
                if r is not None:
                    r.set_step(step, s.knobs_of(step))
            self.step_error = " ".join(str(e).split())
            return
        self.step_error, self._drawn = None, None
        self.show_note(f"steps reloaded from {resources.display_path(self.steps_folder)}")

    @property
    def banner(self) -> str | None:
        """What the red banner over the view says: a shader or a step file that does not load."""
        return self.shader_error or self.step_error

    def _shader_files(self) -> set:
        return set().union(*(r.shader_files() for r in (self.left, self.right) if r is not None))

    def _reload_shaders(self) -> None:
        """Recompile from the files (R, or an edit seen by the watcher). On an error each
        renderer keeps its last good programs and the panel shows the error until a reload
        compiles."""
        asked, self._reload, self._drawn = self._reload, False, None
        try:
            for r in (self.left, self.right):
                if r is not None:
                    r.reload_shaders()
            self.shader_error = None
            note = f"shaders reloaded ({len(self._shader_files())} files)"
        except ShaderError as e:
            self.shader_error = str(e)
            note = "shaders reloaded: one does not compile (see the banner)"
        if asked:  # R says it did something; an edit picked up shows in the picture itself
            self.show_note(note)

    def show_note(self, text: str) -> None:
        self.note, self._note_until = text, time.perf_counter() + NOTE_SECONDS

    @property
    def current_note(self) -> str:
        return self.note if time.perf_counter() < self._note_until else ""

    def _render(self, side: str, renderer, t: float) -> bool:
        """Render one side; False where input stopped the frame (the last picture stays)."""
        start = time.perf_counter()
        level = self._rendering
        try:
            frame = renderer.render(t, interrupt=self._interrupt)
        except FrameInterrupted:
            self.interrupted += 1
            return False
        except ShaderError as e:  # a program first compiled this frame: keep the last picture
            self.shader_error = str(e)
            return True  # the same again would fail the same way, until a file changes
        self.renders += 1
        self.preview.learn(renderer.step.id, level, frame, time.perf_counter() - start,
                           renderer.lights_offered)
        self._pictures[side] = frame.targets["display"]  # after exposure and tone mapping
        self.timings[side].add(frame.ms)
        # The pass graph of this frame (ran, cached or skipped, and why), and its lights.
        self.graphs[side] = [(p.name, status, reason) for p, status, reason in frame.ran]
        self.light_counts[side] = len(frame.lights)
        self.light_groups[side] = frame.light_groups.describe() if frame.light_groups else ""
        return True

    def _check_gl(self) -> None:
        """Show a pending GL error in the panel rather than let the panel's PyOpenGL calls
        raise it."""
        err = self.ctx.error
        if err != "GL_NO_ERROR":
            self.gl_error = f"OpenGL reported {err}"

    def _write_screenshot(self, picture, what: str = "view") -> None:
        s = self.session
        name = f"{s.step.id}_vs_{s.right_step.id}" if s.split else s.step.id
        if what == "window":  # as on screen, the panel and the labels in it
            name += "-window"
        elif s.split:  # a comparison on a slide must say which side is which, as the window does
            picture = _labelled(picture, self.split_labels(), round(s.divider * self.size[0]))
        n = 1
        while Path(f"screenshot-{name}-{n}.png").exists():
            n += 1
        path = Path(f"screenshot-{name}-{n}.png")
        try:
            images.save_png(path, picture)
        except (LessonError, OSError) as e:  # a read-only folder: say so, keep teaching
            self.file_error = f"screenshot not written: {e}"
            return
        self.file_error, self.last_screenshot = None, str(path)
        self.show_note(f"wrote {path}")

    def _update_title(self) -> None:
        now = time.perf_counter()
        if now - self.title_at < TITLE_EVERY:
            return
        self.title_at = now
        s = self.session
        shown = f"{s.step.number} {s.step.title}"
        if s.split:
            shown += f" | {s.right_step.number} {s.right_step.title}"
        self.title = f"lesson_app - {shown} - {self.frame_ms.values.get('frame', 0.0):.1f} ms"
        if self.shader_error:  # seen from the taskbar too, until a reload compiles
            self.title = f"lesson_app - SHADER ERROR - {shown}"
        elif self.step_error:
            self.title = f"lesson_app - STEP FILE ERROR - {shown}"
        glfw.set_window_title(self.display.window, self.title)

    # -- the end ----------------------------------------------------------------------------------
    def close(self) -> None:
        if self.display.window is None:
            return
        self.display.make_current()
        for r in (self.left, self.right):
            if r is not None:
                r.release()
        self.left = self.right = None
        if self.presenter is not None:
            self.presenter.release()
        if self._imgui is not None:
            imgui.set_current_context(self._imgui_context)
            self._imgui.shutdown()
            imgui.destroy_context(self._imgui_context)
            self._imgui = None
        self.display.close()


def _labelled(picture, labels: tuple[str, str], divider: int):
    """The split view's picture with its two steps' names along the top, either side of the
    divider, white on a dark outline (readable on any scene)."""
    from PIL import Image, ImageDraw, ImageFont

    image = Image.fromarray(picture)
    draw = ImageDraw.Draw(image)
    font = ImageFont.load_default(size=max(12, picture.shape[0] // 30))
    left, right = labels
    width = draw.textlength(left, font=font)
    for x, text in ((divider - 8 - width, left), (divider + 8, right)):
        draw.text((x, 8), text, fill=(255, 255, 255), font=font, stroke_width=2, stroke_fill=(0, 0, 0))
    return np.asarray(image)


def run(job, *, no_compute: bool = False, ui_scale: float | None = None) -> None:
    """`lesson-app window`: open, loop until Esc or the window is closed, tidy up."""
    app = App(job, no_compute=no_compute, ui_scale=ui_scale)
    try:
        app.run()
    finally:
        app.close()
