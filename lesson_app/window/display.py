"""The window itself: glfw with an OpenGL core context, the newest of 4.3 (compute shaders),
4.1 (where macOS stops) and 3.3 (the floor) that the driver gives. No display at all is bad
input for this command, not a crash: one line that names the headless commands, exit 2."""

from __future__ import annotations

import ctypes
import os
import sys
import time

import glfw

from lesson_app.errors import LessonError

VERSIONS = ((4, 3), (4, 1), (3, 3))
TITLE_EVERY = 0.25  # seconds between title updates (each is a round trip to the X server)
HEADLESS = ("render headlessly instead: lesson-app render --step ID --out F.png, "
            "or lesson-app walkthrough --out DIR")


class _EglHandOver:
    """Lets a headless EGL context (the tests', or any earlier `render` in this process) live
    beside the window's GLX one. libglvnd refuses glXMakeCurrent (X error BadAccess, which
    ends the process) while this thread has an EGL context current, so that one is released
    while the window is open and made current again when it closes."""

    def __init__(self):
        self.saved = None
        try:  # only if EGL is loaded already: no headless context, nothing to do
            self.egl = ctypes.CDLL("libEGL.so.1", mode=getattr(os, "RTLD_NOLOAD", 0) | ctypes.RTLD_GLOBAL)
        except OSError:
            self.egl = None
            return
        for name in ("eglGetCurrentDisplay", "eglGetCurrentContext", "eglGetCurrentSurface"):
            getattr(self.egl, name).restype = ctypes.c_void_p
        self.egl.eglGetCurrentSurface.argtypes = [ctypes.c_int]
        self.egl.eglMakeCurrent.argtypes = [ctypes.c_void_p] * 4

    def release(self) -> None:
        if self.egl is None or not self.egl.eglGetCurrentContext():
            return
        egl = self.egl
        current = (egl.eglGetCurrentDisplay(), egl.eglGetCurrentSurface(0x3059),  # EGL_DRAW
                   egl.eglGetCurrentSurface(0x305A), egl.eglGetCurrentContext())  # EGL_READ
        if self.saved is None:  # the one to give back at the end: the first one found
            self.saved = current
        egl.eglMakeCurrent(current[0], None, None, None)

    def restore(self) -> None:
        if self.saved is not None:
            self.egl.eglMakeCurrent(*self.saved)
            self.saved = None


class Display:
    """A glfw window whose context is current on this thread."""

    def __init__(self, size: tuple[int, int], title: str, *, vsync: bool = True):
        self.errors: list[str] = []
        glfw.set_error_callback(self._error)
        self._egl = _EglHandOver()
        if sys.platform.startswith("linux") and os.environ.get("DISPLAY") and hasattr(glfw, "PLATFORM_X11"):
            # X11 (XWayland under Wayland): moderngl finds the window's context through GLX.
            glfw.init_hint(glfw.PLATFORM, glfw.PLATFORM_X11)
        if not glfw.init():
            raise LessonError(f"no display to open a window on ({self._last_error()}); {HEADLESS}")
        self._egl.release()
        self.window, self.version = None, None
        for major, minor in VERSIONS:
            glfw.default_window_hints()
            glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, major)
            glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, minor)
            glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
            glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)  # macOS gives core only with it
            self.window = glfw.create_window(int(size[0]), int(size[1]), title, None, None)
            if self.window:
                self.version = (major, minor)
                break
        if not self.window:
            detail = self._last_error()
            self.close()
            raise LessonError(f"the display gives no OpenGL 4.3, 4.1 or 3.3 core context "
                              f"({detail}); update the graphics driver, or {HEADLESS}")
        glfw.make_context_current(self.window)
        glfw.swap_interval(1 if vsync else 0)

    def _error(self, code, description) -> None:
        text = description.decode(errors="replace") if isinstance(description, bytes) else str(description)
        self.errors.append(text)

    def _last_error(self) -> str:
        return self.errors[-1] if self.errors else "glfw could not start"

    def make_current(self) -> None:
        """Make the window's context current again, should a headless render in between have
        made its EGL context current (which would otherwise end the process, see above)."""
        self._egl.release()
        glfw.make_context_current(self.window)

    def monitor(self) -> tuple[float, int]:
        """(content scale, height in pixels) of the monitor: the desktop's DPI setting, and
        the primary monitor's video mode (the one a window opens on)."""
        scale = max(glfw.get_window_content_scale(self.window) or (1.0, 1.0))
        monitor = glfw.get_primary_monitor()
        mode = glfw.get_video_mode(monitor) if monitor else None
        return float(scale or 1.0), int(mode.size.height) if mode else 0

    @property
    def framebuffer_size(self) -> tuple[int, int]:
        return tuple(glfw.get_framebuffer_size(self.window))

    def close(self) -> None:
        if self.window:
            glfw.make_context_current(None)
            glfw.destroy_window(self.window)
            self.window = None
        glfw.terminate()
        self._egl.restore()


class Title:
    """The window's title: the step(s) shown and the frame's ms, or that a shader or a step
    file does not load (seen from the taskbar too, until a reload compiles)."""

    def __init__(self, window):
        self.window = window
        self.text = ""
        self.at = 0.0  # when it was last set

    def update(self, session, frame_ms: float, shader_error, step_error) -> None:
        now = time.perf_counter()
        if now - self.at < TITLE_EVERY:
            return
        self.at = now
        s = session
        shown = f"{s.step.number} {s.step.title}"
        if s.split:
            shown += f" | {s.right_step.number} {s.right_step.title}"
        self.text = f"lesson_app - {shown} - {frame_ms:.1f} ms"
        if shader_error:
            self.text = f"lesson_app - SHADER ERROR - {shown}"
        elif step_error:
            self.text = f"lesson_app - STEP FILE ERROR - {shown}"
        glfw.set_window_title(self.window, self.text)
