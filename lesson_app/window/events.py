"""Keys: what each one does, in one table that the dispatcher, the panel and the list in
docs/window.md all follow; the knob shortcuts a step declares (`key = "K"` in its TOML); and
the window's glfw callbacks, which turn keys, the mouse and the wheel into those actions."""

from __future__ import annotations

import math

import glfw
from imgui_bundle import imgui

from lesson_app.knobs import Knob

# (keys as the panel shows them, what they do). docs/window.md lists the same.
KEYS = (
    ("1-9, 0", "choose step 1 to 9, 10"),
    ("Left / Right", "previous / next step (also Page Up / Page Down)"),
    ("C", "split view: the step's comparison side by side (drag the divider)"),
    ("Space", "pause / resume the animation"),
    ("drag / wheel", "orbit / zoom the camera"),
    ("Home", "the scene file's camera again"),
    ("R", "reload the shaders (edits are also picked up by themselves)"),
    ("F12", "write screenshot-<step>-<n>.png here (Shift: the whole window)"),
    ("H", "hide / show this panel"),
    ("+ / -", "larger / smaller panel text (for the back row)"),
    ("Esc", "quit"),
)

# The window's own keys, which no step's knob shortcut may take (tests/test_step_files.py).
FIXED_KEYS = {
    glfw.KEY_LEFT: ("step_by", -1), glfw.KEY_RIGHT: ("step_by", 1),
    glfw.KEY_PAGE_UP: ("step_by", -1), glfw.KEY_PAGE_DOWN: ("step_by", 1),
    glfw.KEY_C: ("split",), glfw.KEY_SPACE: ("pause",), glfw.KEY_R: ("reload",),
    glfw.KEY_F12: ("screenshot",), glfw.KEY_HOME: ("camera",), glfw.KEY_H: ("panel",),
    glfw.KEY_EQUAL: ("ui_scale", 1), glfw.KEY_KP_ADD: ("ui_scale", 1),
    glfw.KEY_MINUS: ("ui_scale", -1), glfw.KEY_KP_SUBTRACT: ("ui_scale", -1), glfw.KEY_ESCAPE: ("quit",),
}
FIXED_KEYS.update({getattr(glfw, f"KEY_{n}"): ("step", n) for n in range(1, 10)})
FIXED_KEYS.update({getattr(glfw, f"KEY_KP_{n}"): ("step", n) for n in range(1, 10)})
FIXED_KEYS.update({glfw.KEY_0: ("step", 10), glfw.KEY_KP_0: ("step", 10)})  # the key after 9
# Steps past the tenth: Left / Right (Page Up / Page Down) from any of the ten.


def action(key: int, mods: int, knobs: dict[str, Knob]) -> tuple | None:
    """The action of a key press: a fixed key, else the shortcut of one of `knobs` (the shown
    steps'); a step's shortcut never shadows a fixed key. Shift steps a knob backwards."""
    if key in FIXED_KEYS:
        return FIXED_KEYS[key]
    for knob in knobs.values():
        if knob.key and getattr(glfw, f"KEY_{knob.key.upper()}", None) == key:
            return ("knob", knob.name, -1 if mods & glfw.MOD_SHIFT else 1)
    return None


def cycle(knob: Knob, value, direction: int = 1):
    """The knob's next value for its shortcut: the next choice, the next power of two, the next
    odd number, a twentieth of the range (a factor of two for `log` floats); integers and
    choices wrap around at the ends of the range, floats stop there."""
    if knob.type == "bool":
        return not value
    if knob.type == "enum":
        return knob.choices[(knob.choices.index(value) + direction) % len(knob.choices)]
    lo = knob.min if knob.min is not None else -math.inf
    hi = knob.max if knob.max is not None else math.inf
    if knob.type == "float":
        step = (hi - lo) / 20 if math.isfinite(hi - lo) else 0.1 * max(abs(value), 1.0)
        if knob.log and value > 0:
            nxt = value * 2.0 ** direction
        else:
            nxt = value + direction * step
        return float(min(max(nxt, lo), hi))
    if knob.pow2:
        nxt = 2 ** (int(round(math.log2(value))) + direction)
        first = 2 ** math.ceil(math.log2(max(lo, 1)))
        last = 2 ** math.floor(math.log2(hi)) if math.isfinite(hi) else nxt
    else:
        nxt = value + direction * (2 if knob.odd else 1)
        first = lo + 1 if knob.odd and lo % 2 == 0 else lo
        last = hi - 1 if knob.odd and hi % 2 == 0 else hi
    if nxt > hi:
        return int(first)
    if nxt < lo:
        return int(last)
    return int(nxt)


GRAB_PX = 6  # how near the divider a press grabs it rather than orbiting
REPEATING = ("step_by", "knob", "ui_scale")  # a held key repeats moves, never toggles
# What changes nothing in the picture: a frame in progress goes on.
KEEPS_THE_PICTURE = (None, "screenshot", "panel", "ui_scale")


class Input:
    """The window's callbacks, installed after the imgui backend's, which they replace: each
    forwards to imgui first and acts only where imgui does not want the input (typing in a
    field, a press on the panel). Every one counts as input for the scheduler: the frames after
    it are presented. Only state changes here; the GL work it implies happens in the next frame."""

    def __init__(self, app, backend):
        self.app = app
        self.backend = backend  # imgui's glfw backend
        self.drag, self.cursor = None, (0.0, 0.0)
        self.iconified = False
        win = app.display.window
        glfw.set_key_callback(win, self.on_key)
        glfw.set_mouse_button_callback(win, self.on_mouse_button)
        glfw.set_cursor_pos_callback(win, self.on_cursor)
        glfw.set_scroll_callback(win, self.on_scroll)
        glfw.set_window_iconify_callback(win, self.on_iconify)
        glfw.set_window_refresh_callback(win, self.on_refresh)
        char = glfw.set_char_callback(win, None)  # imgui's, wrapped: typing counts as input
        glfw.set_char_callback(win, lambda w, c: (self.app.scheduler.saw_input(), char and char(w, c)))

    def on_refresh(self, win) -> None:
        """The window's contents were lost (uncovered, resized): present again."""
        self.app.scheduler.saw_input()

    def on_iconify(self, win, iconified) -> None:
        self.app.scheduler.saw_input()
        self.iconified = bool(iconified)

    def on_key(self, win, key, scancode, action, mods) -> None:
        self.app.scheduler.saw_input()
        self.backend.keyboard_callback(win, key, scancode, action, mods)
        if action != glfw.RELEASE and not imgui.get_io().want_text_input:
            self.handle_key(key, mods, repeat=action == glfw.REPEAT)

    def on_mouse_button(self, win, button, action, mods) -> None:
        app = self.app
        app.scheduler.saw_input()
        self.backend.mouse_button_callback(win, button, action, mods)
        if button != glfw.MOUSE_BUTTON_LEFT:
            return
        if action == glfw.RELEASE:
            self.drag = None
        elif not imgui.get_io().want_capture_mouse:
            left, width = app.layout.view_in_window
            near = abs(self.cursor[0] - left - app.session.divider * width) <= GRAB_PX
            self.drag = "divider" if app.session.split and near else "orbit"

    def on_cursor(self, win, x, y) -> None:
        app = self.app
        app.scheduler.saw_input()
        self.backend.mouse_callback(win, x, y)
        dx, dy = x - self.cursor[0], y - self.cursor[1]
        self.cursor = (x, y)
        if self.drag == "orbit":
            app.orbit.drag(dx, dy)
            app.scheduler.moved()
        elif self.drag == "divider":
            left, width = app.layout.view_in_window
            app.session.divider = min(max((x - left) / max(width, 1), 0.0), 1.0)

    def on_scroll(self, win, dx, dy) -> None:
        self.app.scheduler.saw_input()
        self.backend.scroll_callback(win, dx, dy)
        if not imgui.get_io().want_capture_mouse:
            self.app.orbit.zoom(dy)
            self.app.scheduler.moved()

    def handle_key(self, key: int, mods: int = 0, repeat: bool = False):
        """Act on a key press; returns the action (None for a key that does nothing)."""
        app, s = self.app, self.app.session
        act = action(key, mods, s.shown_knobs())
        kind = act[0] if act else None
        if repeat and kind not in REPEATING:
            return None
        if kind not in KEEPS_THE_PICTURE:
            app.scheduler.keyed()
        if kind == "step" and s.by_number(act[1]) is not None:
            app.choose_step(s.by_number(act[1]))
        elif kind == "step_by":
            app.choose_step(s.step_by(act[1]))
        elif kind == "split":
            s.split = not s.split
        elif kind == "pause":
            s.clock.toggle()
        elif kind == "reload":
            app.reloader.asked = True
        elif kind == "screenshot":  # the view; with Shift the whole window, the panel too
            app.screenshots.asked = "window" if mods & glfw.MOD_SHIFT else "view"
        elif kind == "panel":
            s.panel = not s.panel
        elif kind == "ui_scale":
            app.layout.scale_by(act[1])
        elif kind == "camera":
            app.orbit.reset()
        elif kind == "quit":
            glfw.set_window_should_close(app.display.window, True)
        elif kind == "knob":
            _, name, direction = act
            step = s.step if name in s.step.knobs else s.right_step
            app.set_knob(step, name, cycle(step.knobs[name], s.knobs_of(step)[name], direction))
        return act
