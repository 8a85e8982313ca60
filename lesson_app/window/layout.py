"""Where the view stands in the window, and how large the panel is: the view beside the panel
where the window has room for both (so that the panel hides nothing), else the whole window
with the panel over it; the panel's scale from the desktop and the monitor, or + / -."""

from __future__ import annotations

import glfw

from lesson_app.window.panel import WIDTH as PANEL_WIDTH

UI_SCALES = (0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0)  # of ImGui's 13 px font and the panel
LAID_OUT_FOR = 720  # the monitor height (px) the panel's 1x is laid out for


def default_ui_scale(content_scale: float, height: int) -> float:
    """The panel's scale without --ui-scale: the desktop's content scale (its DPI setting), and
    at least the monitor's height over 720 px, so that the text is as large a share of the
    screen as at 1280 x 720 (a 1920 x 1080 projector: 1.5); the largest listed scale not above."""
    wanted = max(content_scale, height / LAID_OUT_FOR, UI_SCALES[0])
    return max(u for u in UI_SCALES if u <= wanted + 1e-6)


class Layout:
    def __init__(self, display, session, ui_scale: float | None = None):
        self.display, self.session = display, session
        self.ui_scale = float(ui_scale) if ui_scale is not None else default_ui_scale(*display.monitor())
        self.x0, self.size = self.view()

    def scale_by(self, direction: int) -> None:
        """The next scale up or down the list; a scale given in between goes to its neighbour."""
        if direction > 0:
            self.ui_scale = next((u for u in UI_SCALES if u > self.ui_scale + 1e-6), UI_SCALES[-1])
        else:
            self.ui_scale = next((u for u in reversed(UI_SCALES) if u < self.ui_scale - 1e-6), UI_SCALES[0])

    @property
    def window_size(self) -> tuple[int, int]:
        return tuple(glfw.get_window_size(self.display.window))

    def view(self):
        """Where the scene is drawn, in framebuffer pixels: (first column, size)."""
        w, h = self.display.framebuffer_size
        scale = w / max(self.window_size[0], 1)  # framebuffer pixels per window unit (HiDPI)
        panel = round(PANEL_WIDTH * self.ui_scale * scale) if self.session.panel else 0
        x0 = panel if w - panel >= panel else 0
        return x0, (w - x0, h)

    @property
    def changed(self) -> bool:
        """The view is not where it was last followed (a resize, the panel shown or scaled)."""
        return self.view() != (self.x0, self.size)

    def follow(self) -> bool:
        """Take the view's new place; True where it changed. Minimised (a 0-pixel view), the
        last one stays."""
        x0, size = self.view()
        if (x0, size) == (self.x0, self.size) or 0 in size:
            return False
        self.x0, self.size = x0, size
        return True

    @property
    def view_in_window(self) -> tuple[float, float]:
        """The view's first column and width in window units (the mouse's and ImGui's)."""
        # Minimised, the framebuffer is 0 wide: keep the last view's units rather than divide by 0.
        scale = self.display.framebuffer_size[0] / max(self.window_size[0], 1) or 1.0
        return self.x0 / scale, self.size[0] / scale
