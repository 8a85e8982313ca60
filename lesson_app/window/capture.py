"""F12: the view written as screenshot-<step>-<n>.png in the current folder, the split view's
with its two steps' names (a comparison on a slide must say which side is which, as the
window does); Shift+F12: the whole window, the panel too, as on screen."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lesson_app import images
from lesson_app.errors import LessonError


class Screenshots:
    def __init__(self, session, note):
        self.session, self.note = session, note
        self.asked = None  # "view" or "window": F12 pressed, written at the next present
        self.last = None  # the path last written
        self.error = None  # why the last one was not written

    def take(self, what: str, presenter, size, x0: int = 0) -> None:
        """Write the `size` pixels from column `x0` of the back buffer, where F12 asked for
        `what` (the view, or the window)."""
        if self.asked != what:
            return
        self.asked = None
        picture = presenter.read(size, x0)
        s = self.session
        name = f"{s.step.id}_vs_{s.right_step.id}" if s.split else s.step.id
        if what == "window":
            name += "-window"
        elif s.split:
            picture = _labelled(picture, s.split_labels(), round(s.divider * size[0]))
        n = 1
        while Path(f"screenshot-{name}-{n}.png").exists():
            n += 1
        path = Path(f"screenshot-{name}-{n}.png")
        try:
            images.save_png(path, picture)
        except (LessonError, OSError) as e:  # a read-only folder: say so, keep teaching
            self.error = f"screenshot not written: {e}"
            return
        self.error, self.last = None, str(path)
        self.note.show(f"wrote {path}")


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
