"""The classroom window: the same Renderer as the headless path, plus input, the panel and
presentation. `App` composes the parts (sides.py: the renderers on screen; input.py: the
callbacks; scheduler.py: when and at what level to draw; reload.py: edited files; capture.py:
F12; layout.py: the view beside the panel) and owns the loop: `App.step_once()` is one turn
of it (events, files, render, present, panel, swap), so a test can drive the window frame by
frame; `run()` repeats it."""

from __future__ import annotations

import time
from pathlib import Path

import glfw
import moderngl
from imgui_bundle import imgui
from imgui_bundle.python_backends.glfw_backend import GlfwRenderer

from lesson_app import resources
from lesson_app.errors import LessonError
from lesson_app.gpu.context import wrap
from lesson_app.steps import read_steps
from lesson_app.window.camera import Orbit, own_camera
from lesson_app.window.capture import Screenshots
from lesson_app.window.display import Display, Title
from lesson_app.window.events import Input
from lesson_app.window.layout import Layout
from lesson_app.window.panel import Note, Panel
from lesson_app.window.present import Presenter
from lesson_app.window.preview import FULL, QUIET_S
from lesson_app.window.reload import Reloader
from lesson_app.window.scheduler import Scheduler
from lesson_app.window.session import Session
from lesson_app.window.sides import Sides
from lesson_app.window.timings import Smoothed

IDLE_WAIT = 0.25  # seconds a still view waits for input (the file watch still runs this often)


class App:
    def __init__(self, job, *, no_compute: bool = False, paused: bool = False,
                 watch_interval: float = 0.5, vsync: bool = True, ui_scale: float | None = None,
                 steps_folder: Path | None = None, quiet: float = QUIET_S):
        folder = Path(steps_folder or resources.steps_dir())
        self.session = Session(read_steps(folder), job.step, job.knobs, job.time, paused)
        self.scene = own_camera(job.scene)
        self.orbit = Orbit(self.scene.camera)
        self.scheduler = Scheduler(self.session, self.scene.camera, quiet)
        self.note = Note()
        self.reloader = Reloader(folder, self.note, watch_interval)
        self.screenshots = Screenshots(self.session, self.note)
        self.knob_error = self.gl_error = None
        self.frame_ms = Smoothed()
        self.presents = 0  # frames presented (panel drawn, buffers swapped)
        self.sides = self.presenter = self._imgui = None
        self.display = Display(job.size, "lesson_app", vsync=vsync)
        self.title = Title(self.display.window)
        self.layout = Layout(self.display, self.session, ui_scale)
        try:
            self.ctx = moderngl.create_context()
            self.gpu = wrap(self.ctx, no_compute=no_compute)
            self.sides = Sides(self.gpu, self.scene, self.session, self.layout.size, self.scheduler.preview,
                               self.reloader.failed)
            self.presenter = Presenter(self.ctx)
            self._imgui_context = imgui.create_context()  # its own: two windows may be open
            imgui.get_io().set_ini_filename(None)  # no imgui.ini in the lecturer's folder
            self._imgui = GlfwRenderer(self.display.window)
            self.input = Input(self, self._imgui)
            self.panel = Panel(self)
        except BaseException:
            self.close()
            raise

    @property
    def left(self):
        return self.sides.left if self.sides is not None else None

    @property
    def right(self):
        return self.sides.right if self.sides is not None else None

    @property
    def shader_error(self) -> str | None:
        return self.reloader.shader_error

    # -- what the panel and keys change -----------------------------------------------------------
    def choose_step(self, index: int) -> None:
        self.session.choose(index)

    def choose_right(self, index: int) -> None:
        self.session.right_index = index

    def set_knob(self, step, name: str, value) -> None:
        """The knob of `step` (and of the split view's other step where it shares it); a value
        the step does not accept is said in the panel."""
        try:
            self.session.edit(step, name, value)
            self.knob_error = None
        except LessonError as e:
            self.knob_error = str(e)
            return
        self.scheduler.moved()

    def apply_preset(self, step, preset: str) -> None:
        for name, value in step.presets[preset].values.items():
            self.set_knob(step, name, value)

    def reset_knobs(self, step) -> None:
        """`defaults`: the step shown (and the one beside it, for the knobs they share)."""
        for name, knob in step.knobs.items():
            self.set_knob(step, name, knob.default)

    # -- what the window shows --------------------------------------------------------------------
    @property
    def should_close(self) -> bool:
        return bool(glfw.window_should_close(self.display.window))

    @property
    def still(self) -> bool:
        """Paused, and the pictures on screen are the full ones of the current state."""
        return self.scheduler.still(self.layout.size)

    @property
    def shows_a_frame(self) -> bool:
        """Whether the pictures on screen are a finished frame of what is asked now (none is
        after a change, while its frame renders)."""
        return self.scheduler.drawn is not None

    @property
    def picture_label(self) -> str:
        """What the view shows: "full", or which preview (the panel says it)."""
        return self.scheduler.level.label(self.left.lights_offered if self.left is not None else 0)


    # -- the loop ---------------------------------------------------------------------------------
    def step_once(self, capture: bool = False):
        """Events, edited files, render, present, panel, swap. With `capture`, returns what the
        window shows (uint8 RGB, top row first), read back before the swap."""
        self.display.make_current()  # another context (a headless render) may have been made current
        imgui.set_current_context(self._imgui_context)
        glfw.poll_events()
        start = time.perf_counter()
        sides, reloader, scheduler, layout = self.sides, self.reloader, self.scheduler, self.layout
        if layout.follow():
            sides.at_level(FULL, layout.size)
            sides.pictures.clear()  # their textures are re-made at the new size
            scheduler.drawn = None
        if reloader.steps_due() and reloader.reload_steps(self.session, (sides.left, sides.right)):
            scheduler.drawn = None
        sides.follow(layout.size)
        if reloader.shaders_due(sides.renderers()):
            reloader.reload_shaders(sides.renderers())
            scheduler.drawn = None
        t = self.session.clock.time()
        level = scheduler.choose()
        state = scheduler.state(t, layout.size, level)
        rendering = state != scheduler.drawn
        if rendering:  # a still, paused view keeps the pictures it has
            scheduler.begin(level)
            sides.at_level(level, layout.size)
            done, rendered = sides.render(t, level, self._interrupt)
            scheduler.finished(state, done)
        self.presenter.draw(layout.size, *sides.shown_pictures(), self.session.divider, layout.x0)
        self._check_gl()
        self.screenshots.take("view", self.presenter, layout.size, layout.x0)  # the view only
        self._imgui.process_inputs()
        imgui.get_style().font_scale_main = layout.ui_scale
        imgui.new_frame()
        self.panel.draw()
        imgui.render()
        self._imgui.render(imgui.get_draw_data())
        self._check_gl()
        picture = self.presenter.read(self.display.framebuffer_size) if capture else None
        self.screenshots.take("window", self.presenter, self.display.framebuffer_size)
        glfw.swap_buffers(self.display.window)
        self.presents += 1
        scheduler.presented_frame()
        if rendering:  # the ms of a frame rendered, not of a still view's panel
            self.frame_ms.add({"frame": (time.perf_counter() - start) * 1e3})
            scheduler.preview.turned(time.perf_counter() - start, rendered)
        self.title.update(self.session, self.frame_ms.values.get("frame", 0.0),
                          reloader.shader_error, reloader.step_error)
        return picture

    def _interrupt(self) -> bool:
        """Asked by the renderer between passes: input is handled now, and a frame that input
        has made stale (another step, a knob, Esc, a resize) stops rather than run to its end."""
        glfw.poll_events()
        return self.scheduler.stale or self.should_close or self.layout.changed

    def run(self) -> None:
        while not self.should_close:
            self.turn()

    def turn(self) -> None:
        """One turn of `run`: a frame, after waiting for input where there is nothing to draw."""
        if self.input.iconified or 0 in self.display.framebuffer_size:  # minimised: sleep
            glfw.wait_events_timeout(IDLE_WAIT)
            return
        if self.still:  # nothing to render: wait for input rather than redraw the panel
            glfw.wait_events_timeout(IDLE_WAIT)
            if self._idle():
                return
        elif self.scheduler.stopping(self.layout.size):  # a preview on screen, the view just stopped
            glfw.wait_events_timeout(self.scheduler.quiet_left())
        self.step_once()

    def _idle(self) -> bool:
        """Still, and nothing on screen would change: input settled, no confirmation due to go,
        the view's size and the watched files as they were (a changed file is left for
        step_once to act on)."""
        return (self.scheduler.settled and not self.note.expired() and not self.layout.changed
                and not self.reloader.changed_while_idle(self.sides.renderers()))

    def _check_gl(self) -> None:
        """Show a pending GL error in the panel rather than let the panel's PyOpenGL calls
        raise it."""
        err = self.ctx.error
        if err != "GL_NO_ERROR":
            self.gl_error = f"OpenGL reported {err}"

    def close(self) -> None:
        if self.display.window is None:
            return
        self.display.make_current()
        if self.sides is not None:
            self.sides.release()
        if self.presenter is not None:
            self.presenter.release()
        if self._imgui is not None:
            imgui.set_current_context(self._imgui_context)
            self._imgui.shutdown()
            imgui.destroy_context(self._imgui_context)
            self._imgui = None
        self.display.close()


def run(job, *, no_compute: bool = False, ui_scale: float | None = None) -> None:
    """`lesson-app window`: open, loop until Esc or the window is closed, tidy up."""
    app = App(job, no_compute=no_compute, ui_scale=ui_scale)
    try:
        app.run()
    finally:
        app.close()
