"""One picture per case: the step's V, the truth's V and the signed error side by side, with a
legend. The error uses a diverging map centred on 0 (matplotlib's RdBu): red where the step is
too dark (an invented or too wide shadow, acne), blue where it is too bright (a leak, a lost
shadow). Pixels outside the measured mask take the figures' "no surface" colour. Composed with
Pillow rather than a matplotlib figure: sixty of these cost well under a second, not ten."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from lesson_app import images
from lesson_app.figures import style

PANEL_MIN_WIDTH = 288  # pixels: panels are enlarged by a whole factor to at least this width
_INK, _PAPER = (20, 20, 20), (255, 255, 255)


def _rgb(hex_colour: str) -> np.ndarray:
    return np.array([int(hex_colour[i:i + 2], 16) for i in (1, 3, 5)], np.uint8)


def _grey(v: np.ndarray, mask: np.ndarray) -> np.ndarray:
    # V is a fraction of light, shown linearly (not through the sRGB curve) so that grey levels
    # read as V.
    g = np.round(np.clip(v, 0, 1) * 255).astype(np.uint8)
    out = np.repeat(g[..., None], 3, -1)
    out[~mask] = _rgb(style.BACKGROUND)
    return out


def _diverging(error: np.ndarray) -> np.ndarray:
    import matplotlib

    cmap = matplotlib.colormaps["RdBu"]  # -1 red ... +1 blue: error = step - truth
    bad = ~np.isfinite(error)
    out = (cmap((np.nan_to_num(error) + 1) / 2)[..., :3] * 255).round().astype(np.uint8)
    out[bad] = _rgb(style.BACKGROUND)
    return out


def _font(size: int):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow without FreeType sizes: its fixed bitmap font
        return ImageFont.load_default()


def compose(step_v, truth_v, error, mask, title: str) -> np.ndarray:
    """The picture as an (h, w, 3) uint8 array."""
    h, w = np.shape(step_v)
    k = max(1, -(-PANEL_MIN_WIDTH // w))
    panels = [_grey(step_v, mask), _grey(truth_v, mask), _diverging(error)]
    panels = [np.kron(p, np.ones((k, k, 1), np.uint8)) for p in panels]
    pw, ph = w * k, h * k
    gap, head, label, foot = 8, 28, 22, 46
    canvas = Image.new("RGB", (3 * pw + 4 * gap, head + label + ph + foot), _PAPER)
    draw = ImageDraw.Draw(canvas)
    big, small = _font(15), _font(13)
    draw.text((gap, 6), title, fill=_INK, font=big)
    for i, (p, name) in enumerate(zip(panels, ("step V", "truth V (ray cast)", "step - truth"))):
        x = gap + i * (pw + gap)
        canvas.paste(Image.fromarray(p), (x, head + label))
        draw.rectangle((x - 1, head + label - 1, x + pw, head + label + ph), outline=style.GREY)
        draw.text((x, head + 3), name, fill=_INK, font=small)
    # The legend: the error's colour ramp from -1 to +1 under the error panel, and V's grey
    # ramp under the first two.
    y = head + label + ph + 8
    x0 = gap + 2 * (pw + gap)
    ramp = np.linspace(-1, 1, pw)[None, :].repeat(12, 0)
    canvas.paste(Image.fromarray(_diverging(ramp)), (x0, y))
    grey = np.linspace(0, 1, 2 * pw + gap)[None, :].repeat(12, 0)
    canvas.paste(Image.fromarray(_grey(grey, np.ones_like(grey, bool))), (gap, y))
    for text, x, anchor in (("-1 too dark", x0, "la"), ("0", x0 + pw // 2, "ma"),
                            ("+1 too bright", x0 + pw, "ra"), ("V = 0", gap, "la"),
                            ("V = 1", gap + 2 * pw + gap, "ra")):
        draw.text((x, y + 16), text, fill=_INK, font=small, anchor=anchor)
    return np.asarray(canvas)


def save_case(path, step_v, truth_v, error, mask, title: str) -> None:
    images.save_png(path, compose(step_v, truth_v, error, mask, title))
