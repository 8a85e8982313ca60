"""The notebook widget around a Live: the frame, the knobs' controls, the presets' buttons, the
split view's divider and the ms per pass.

The frame is a jupyter_rfb remote frame buffer where that package is installed: the mouse orbits
(drag), zooms (wheel) and, in the split view, moves the divider (a press near it). Without it the
frame is a PNG in an ipywidgets Image, and buttons stand in for the mouse. Either way the frame is
rendered in the kernel, by the same Renderer as `lesson-app render`, on the headless EGL context."""

from __future__ import annotations

import asyncio
import base64
import html
import io
from functools import lru_cache

from PIL import Image as PILImage

from lesson_app.errors import LessonError
from lesson_app.notebook.controls import control_for
from lesson_app.notebook.live import Live
from lesson_app.window.preview import QUIET_S

GRAB_PX = 8  # how near the divider a press grabs it rather than orbiting
WHEEL_PER_NOTCH = 100.0  # a browser's deltaY for one notch of the wheel
NUDGE_PX = 40  # what one press of a camera button in the static view drags by


def _widgets():
    try:
        import ipywidgets
    except ImportError:
        raise LessonError("the notebook view needs ipywidgets: pip install 'lesson_app[notebook]'") from None
    return ipywidgets


def remote_frame_buffer():
    """jupyter_rfb's widget class, or None where it is not installed (the static view)."""
    try:
        from jupyter_rfb import RemoteFrameBuffer
    except ImportError:
        return None
    return RemoteFrameBuffer


@lru_cache(maxsize=None)
def _canvas_class(base):
    class Canvas(base):
        """Hands the view's picture to jupyter_rfb and the browser's mouse events to the view."""

        def __init__(self, view, **kw):
            super().__init__(**kw)
            self.view = view

        def get_frame(self):
            return self.view.current_image()

        def handle_event(self, event):
            self.view.on_event(event)

    return Canvas


def png_bytes(image) -> bytes:
    buf = io.BytesIO()
    PILImage.fromarray(image).save(buf, format="PNG")
    return buf.getvalue()


class StepView:
    """One cell's live frame. Displays as its `widget` (an ipywidgets VBox); `live` holds the
    renderers and the last frame (V, ms), `controls` the knobs' controls by name, `preset_buttons`
    the presets' buttons, `divider` the split view's slider (None for one step)."""

    def __init__(self, live: Live, static: bool | None = None):
        W = _widgets()
        self.live = live
        rfb = None if static else remote_frame_buffer()
        self.static = rfb is None
        self._drag, self._pointer, self._dirty, self._updating = None, (0.0, 0.0), False, False
        self._still = None  # the full frame's timer after a preview
        self._shown_width = float(live.size[0])
        self.live.render()
        w, h = live.size
        if self.static:
            self.frame = W.Image(value=png_bytes(self.live.image), format="png", width=w, height=h)
        else:
            self.frame = _canvas_class(rfb)(self, css_width=f"{w}px", css_height=f"{h}px",
                                            resizable=False)
        names = " | ".join(f"{s.number}. {s.title} (slide {s.slide})" for s in live.steps)
        self.heading = W.HTML(f"<b>{html.escape(names)}</b>")
        self.message = W.HTML("")
        self.timings = W.HTML("")
        self.controls = {}
        for name, knob in live.knobs.items():
            control = control_for(self._shared(name, knob), live.value(name))
            control.observe(lambda change, n=name: self.on_control(n, change["new"]), names="value")
            self.controls[name] = control
        self.preset_buttons = {}
        for name, (step, preset) in live.presets.items():
            b = W.Button(description=name, tooltip=f"{step.id}: {preset.about}",
                         layout=W.Layout(width="auto"))
            b.on_click(lambda _b, n=name: self.apply_preset(n))
            self.preset_buttons[name] = b
        defaults = W.Button(description="defaults", tooltip="every knob back to its default",
                            layout=W.Layout(width="auto"))
        defaults.on_click(lambda _b: self.reset())
        self.divider = None
        rows = [self.heading, self.frame]
        if len(live.steps) == 2:
            self.divider = W.FloatSlider(value=live.split, min=0.0, max=1.0, step=0.01,
                                         description="divider", continuous_update=True,
                                         tooltip="left of it the first step, right of it the second")
            self.divider.observe(lambda change: self.move_divider(change["new"]), names="value")
            rows.append(self.divider)
        if self.static:
            rows.append(self._camera_buttons(W))
        rows += [W.HBox([*self.preset_buttons.values(), defaults]),
                 W.VBox(list(self.controls.values())), self.timings, self.message]
        self.widget = W.VBox(rows)
        self._show_timings()

    def _shared(self, name, knob):
        """The declaration a control is made from: where both shown steps have an enum, only
        the choices both accept (step 4 narrows `filter` to sat and mip)."""
        owners = [s.knobs[name] for s in self.live.steps if name in s.knobs]
        if knob.type != "enum" or len(owners) < 2:
            return knob
        from dataclasses import replace
        return replace(knob, choices=tuple(c for c in knob.choices if c in owners[1].choices))

    def _camera_buttons(self, W):
        moves = {"◀": (-NUDGE_PX, 0), "▶": (NUDGE_PX, 0), "▲": (0, -NUDGE_PX), "▼": (0, NUDGE_PX)}
        buttons = []
        for label, (dx, dy) in moves.items():
            b = W.Button(description=label, tooltip="turn the camera about its target",
                         layout=W.Layout(width="3em"))
            b.on_click(lambda _b, d=(dx, dy): self.orbit(*d))
            buttons.append(b)
        for label, notches in (("+", 1), ("−", -1)):
            b = W.Button(description=label, tooltip="zoom", layout=W.Layout(width="3em"))
            b.on_click(lambda _b, n=notches: self.zoom(n))
            buttons.append(b)
        return W.HBox(buttons)

    # -- what the controls do -------------------------------------------------------------------
    def on_control(self, name, value):
        if self._updating:
            return
        try:
            self.live.set(name, value)
        except LessonError as e:
            self.message.value = f"<span style='color:#b00'>{html.escape(str(e))}</span>"
            return
        self.message.value = ""
        self.refresh()

    def set(self, **knobs) -> None:
        """Set knobs from code (`view.set(M=4)`), as the controls would, with one re-render."""
        for name, value in knobs.items():
            self.live.set(name, value)
        self._sync_controls()
        self.refresh()

    def apply_preset(self, name: str) -> None:
        self.live.apply_preset(name)
        self._sync_controls()
        self.refresh()

    def reset(self) -> None:
        self.live.reset()
        self._sync_controls()
        self.refresh()

    def _sync_controls(self) -> None:
        self._updating = True  # one re-render for the lot, not one per control
        try:
            for name, control in self.controls.items():
                control.value = self.live.value(name)
        finally:
            self._updating = False

    def move_divider(self, split: float) -> None:
        self.live.split = split
        self.live.compose()
        if self.divider is not None and abs(self.divider.value - self.live.split) > 1e-9:
            self.divider.value = self.live.split
        self._show_frame()

    def orbit(self, dx: float, dy: float) -> None:
        self.live.orbit.drag(dx, dy)
        self.refresh()

    def zoom(self, notches: float) -> None:
        self.live.orbit.zoom(notches)
        self.refresh()

    # -- frames ---------------------------------------------------------------------------------
    def refresh(self) -> None:
        self.live.render()
        self._dirty = False
        self._show_frame()
        self._show_timings()

    def current_image(self):
        """The picture to send: if the mouse moved the camera since the last, a preview first
        (a drag's events come faster than frames, so they are merged into one render here, at
        the level that keeps about five frames a second: window/preview.py), and the full
        picture once the mouse has been still for QUIET_S."""
        if self._dirty:
            self.live.render(self.live.preview_level())
            self._dirty = False
            self._full_when_still()
        return self.live.image

    def _full_when_still(self) -> None:
        """Render the full picture QUIET_S after the last preview, unless another comes first
        (on the kernel's event loop, which runs between the browser's messages)."""
        if self._still is not None:
            self._still.cancel()
        try:
            loop = asyncio.get_event_loop()
        except RuntimeError:  # no loop in this thread: at once
            self.settle()
            return
        self._still = loop.call_later(QUIET_S, self.settle)

    def settle(self) -> None:
        """The full picture, if a preview is shown (the mouse is still)."""
        self._still = None
        if not self.live.level.full and self.live.renderers:
            self.refresh()

    @property
    def full_pending(self) -> bool:
        """A preview is shown and the full picture is on its way."""
        return self._still is not None

    def _show_frame(self) -> None:
        if self.static:
            self.frame.value = png_bytes(self.live.image)
        else:
            self.frame.request_draw()

    def _show_timings(self) -> None:
        clock = self.live.results[0].clock if self.live.results else ""
        rows = []
        for step, ms in zip(self.live.steps, self.live.ms):
            passes = ", ".join(f"{name} {t:.1f}" for name, t in ms.items())
            rows.append(f"<b>{html.escape(step.id)}</b> {sum(ms.values()):.1f} ms "
                        f"<small>({html.escape(passes)})</small>")
        self.timings.value = "<br>".join(rows) + f"<br><small>clock: {html.escape(clock)}</small>"

    # -- the mouse, through jupyter_rfb ---------------------------------------------------------
    def on_event(self, event: dict) -> None:
        kind = event.get("event_type") or event.get("type")
        if kind == "resize":
            self._shown_width = float(event.get("width") or self._shown_width)
        elif kind == "pointer_down":
            x = float(event["x"])
            near = abs(x - self.live.split * self._shown_width) <= GRAB_PX
            self._drag = "divider" if self.divider is not None and near else "orbit"
            self._pointer = (x, float(event["y"]))
        elif kind == "pointer_move" and self._drag:
            x, y = float(event["x"]), float(event["y"])
            dx, dy = x - self._pointer[0], y - self._pointer[1]
            self._pointer = (x, y)
            if self._drag == "divider":
                self.move_divider(x / max(self._shown_width, 1.0))
            else:
                self.live.orbit.drag(dx, dy)
                self._dirty = True
                self.frame.request_draw()
        elif kind == "pointer_up":
            self._drag = None
        elif kind == "wheel":
            self.live.orbit.zoom(-float(event.get("dy", 0.0)) / WHEEL_PER_NOTCH)
            self._dirty = True
            self.frame.request_draw()

    # -- display and life -----------------------------------------------------------------------
    def _repr_mimebundle_(self, **kw):
        """The widget, and beside it the frame as a plain PNG: a saved notebook exported to HTML,
        GitHub's viewer and nbviewer have no kernel and often no widget scripts (no network),
        and show this picture instead."""
        bundle = self.widget._repr_mimebundle_(**kw)
        data = bundle[0] if isinstance(bundle, tuple) else bundle
        if data is not None:
            data = dict(data)
            data["image/png"] = base64.b64encode(png_bytes(self.live.image)).decode("ascii")
            bundle = (data, *bundle[1:]) if isinstance(bundle, tuple) else data
        return bundle

    def close(self) -> None:
        """Free the renderers' GL objects and close the widgets (a cell run again, or the kernel
        told to forget the view)."""
        if self._still is not None:
            self._still.cancel()
            self._still = None
        self.live.close()
        if not self.static:
            self.frame.close()
        self.widget.close()

    @property
    def closed(self) -> bool:
        return not self.live.renderers
