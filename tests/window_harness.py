"""What the window's tests share: an X display (Xvfb, started where no DISPLAY is set; where CI
is set and none can be had, the tests fail rather than skip), a window opened on it, and input
through the window's own glfw callbacks."""

import contextlib
import ctypes
import ctypes.util
import os
import select
import shutil
import subprocess
import time

import glfw
import pytest

from lesson_app.headless import Job
from lesson_app.window.app import App

SIZE = (320, 180)
TIME = 0.7
ENV = "studio"  # the environment steps' map (its split is small: quick frames under llvmpipe)


def unavailable(why: str):
    if os.environ.get("CI"):
        pytest.fail(f"CI is set and {why}")
    pytest.skip(why)


@contextlib.contextmanager
def _held(name: str):
    """One connection to the X server for the whole module. An X server resets when its last
    client leaves, and a window opened during the reset fails ("Failed to open display")."""
    x11 = ctypes.CDLL(ctypes.util.find_library("X11") or "libX11.so.6")
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XOpenDisplay.argtypes = [ctypes.c_char_p]
    x11.XCloseDisplay.argtypes = [ctypes.c_void_p]
    connection = x11.XOpenDisplay(name.encode())
    if not connection:
        unavailable(f"the X display {name} cannot be opened")
    try:
        yield
    finally:
        x11.XCloseDisplay(connection)


@contextlib.contextmanager
def x_display(screen: str = "1280x800x24", own: bool = False):
    """The DISPLAY given, or an Xvfb of `screen` (always one of its own with `own`: a test of
    what the monitor's size implies)."""
    if os.environ.get("DISPLAY") and not own:
        with _held(os.environ["DISPLAY"]):
            yield os.environ["DISPLAY"]
        return
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        unavailable("there is no Xvfb (apt-get install xvfb)")
    read, write = os.pipe()  # -displayfd: Xvfb picks a free display and writes its number here
    proc = subprocess.Popen([xvfb, "-displayfd", str(write), "-screen", "0", screen,
                             "-nolisten", "tcp", "-noreset"], pass_fds=(write,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    number = b""
    deadline = time.monotonic() + 15
    while not number.endswith(b"\n") and time.monotonic() < deadline and proc.poll() is None:
        if select.select([read], [], [], 0.2)[0]:
            chunk = os.read(read, 16)
            if not chunk:
                break
            number += chunk
    os.close(read)
    if not number.strip().isdigit():
        proc.kill()
        unavailable("Xvfb did not start")
    before = os.environ.get("DISPLAY")
    os.environ["DISPLAY"] = f":{number.decode().strip()}"
    try:
        with _held(os.environ["DISPLAY"]):
            yield os.environ["DISPLAY"]
    finally:
        if before is None:
            del os.environ["DISPLAY"]
        else:
            os.environ["DISPLAY"] = before
        proc.terminate()
        proc.wait(10)


@contextlib.contextmanager
def app_factory():
    apps = []

    def make(step="shadow_map", size=SIZE, t=TIME, paused=True, panel=False, **kw):
        # quiet=0: a paused view is still as soon as it changes, so that the frame after a
        # camera move or a knob is the full picture (the previews have tests of their own)
        app = App(Job.make(step, "default", size, t, env=ENV), paused=paused, vsync=False,
                  watch_interval=kw.pop("watch_interval", 0), quiet=kw.pop("quiet", 0.0),
                  ui_scale=kw.pop("ui_scale", 1.0), **kw)
        app.session.panel = panel
        apps.append(app)
        return app

    try:
        yield make
    finally:
        for app in apps:
            app.close()


@pytest.fixture(scope="module")
def display():
    """An X display for a test module (import it with `open_app` to use them)."""
    with x_display() as name:
        yield name


@pytest.fixture
def open_app(display):
    with app_factory() as make:
        yield make


def press(app, key, mods=0):
    """A key through the window's own glfw callback, as a key press arrives."""
    app.input.on_key(app.display.window, key, 0, glfw.PRESS, mods)
    app.input.on_key(app.display.window, key, 0, glfw.RELEASE, mods)


def go_to_step(app, number: int) -> None:
    """A step by its number as a teacher reaches it: keys 1-9, 0 for the tenth, then Page Down."""
    if number <= 9:
        press(app, getattr(glfw, f"KEY_{number}"))
        return
    press(app, glfw.KEY_0)
    for _ in range(number - 10):
        press(app, glfw.KEY_PAGE_DOWN)


def frame(app):
    return app.step_once(capture=True)


def xdotool(*args: str) -> None:
    if shutil.which("xdotool") is None:
        unavailable("xdotool is not installed (apt-get install xdotool)")
    subprocess.run(["xdotool", *args], check=True, timeout=60)
