"""Slide 2.6: putting it together. A frame of step 6 (`env_shadows`: the default scene lit by the
built-in map `studio`, whose three soft boxes give lights of clearly different sizes) is the sum
of its area lights' soft shadows. Every light the frame shades (the split's, its wide bright
ones cut in two: lights/environment/light_groups.py) is rendered alone by the same renderer, step, knobs
and pose; the few that bring the most light to this frame are shown
beside it, one by one, and all the others together.

A light alone goes through exactly the passes it goes through among the others (its own
shadow map, basis images, summed-area table, per-pixel filter size, shading): only the list of
lights the renderer shades is cut down (Subset below). The lights' radiances therefore add up to
the frame's (the tests check it, and that the others' picture is their sum); the pictures, being
tone-mapped, do not add up exactly, and the caption says so."""

from __future__ import annotations

import numpy as np
from matplotlib import patheffects
from matplotlib.colors import to_rgb

from lesson_app import headless
from lesson_app.job import Job
from lesson_app.figures import style
from lesson_app.figures.env_cross import outline, rect_in_cross, shown
from lesson_app.figures.frames import TIME
from lesson_app.figures.registry import Made
from lesson_app.images import to_srgb8
from lesson_app.lights.environment.envmap import LUMINANCE
from lesson_app.renderer import Renderer

MAP = "studio"
SHOWN = 4  # lights shown one by one; the rest are shown as one picture


class Subset(Renderer):
    """Step 6's renderer, shading only the area lights whose indices (into the split's lights)
    are in `only` (None: all of them). The split, each light's direction, size and radiance,
    its shadow passes and the composition are the step's own."""

    only: list | None = None

    def frame_lights(self, frame) -> list:
        lights = super().frame_lights(frame)
        return lights if self.only is None else [lights[i] for i in self.only]


def size(ctx) -> tuple[int, int]:
    """Smaller than the other figures' frames: every light is rendered two or three times (in
    the frame, alone, and brightened for its picture), and step 6 costs about a second a light
    at 640 x 360 on llvmpipe."""
    return (160, 90) if ctx.quick else (640, 360)


def render_lights(ctx) -> dict:
    """The frame; each of its lights alone (radiance on the surfaces, and which lights the
    renderer shaded); the lights ranked by the light they bring to the frame; and the pictures
    shown: the first SHOWN alone and the others together, each brightened by whole stops of the
    step's own exposure knob until its surfaces are about as bright as the frame's."""
    job = Job.make("env_shadows", "default", size(ctx), TIME, [], env=MAP)
    gpu = headless.shared_gpu()
    # cache=False: every pass runs for every subset, nothing is carried from the one before.
    renderer = Subset(gpu, job.scene, job.step, job.knobs, job.size, cache=False)
    try:
        full = headless.render(job, gpu, renderer)
        surface = full.outputs["A"] > 0
        lights = list(full.frame.lights)
        alone, shaded = [], []
        for i in range(len(lights)):
            renderer.only = [i]
            one = headless.render(job, gpu, renderer)
            alone.append(one.outputs["rgb"] * surface[..., None])
            shaded.append([light.name for light in one.frame.lights])
        energy = np.array([rgb.sum(axis=(0, 1)) @ LUMINANCE for rgb in alone])
        order = [int(i) for i in np.argsort(-energy, kind="stable")]
        top, rest = order[:SHOWN], sorted(order[SHOWN:])
        bright = _brightness(full.outputs["rgb"], surface)
        pictures = []
        for group in [[i] for i in top] + ([rest] if rest else []):
            base = float(job.knobs["exposure"])
            ratio = bright / max(_brightness(sum(alone[i] for i in group), surface), 1e-12)
            stops = int(np.clip(round(np.log2(ratio)), 0, job.step.knobs["exposure"].max - base))
            renderer.set_step(job.step, job.step.knob_values(
                job.preset, [f"exposure={base + stops}"]))
            renderer.only = group
            pictures.append((group, stops, headless.render(job, gpu, renderer).outputs))
    finally:
        renderer.release()
    return {"job": job, "frame": full, "lights": lights, "split": full.frame.environment[2],
            "env": full.frame.environment[1], "surface": surface, "alone": alone,
            "shaded": shaded, "shares": energy / energy.sum(), "top": top, "rest": rest,
            "pictures": pictures}


def _brightness(rgb, surface) -> float:
    """The 99th percentile of the surfaces' luminance: how bright a picture's bright parts are."""
    return float(np.percentile(rgb[surface] @ LUMINANCE, 99))


def make(ctx) -> Made:
    r = render_lights(ctx)
    lights, split, shares, top, rest = r["lights"], r["split"], r["shares"], r["top"], r["rest"]
    surface = r["surface"]
    t = float(r["job"].knobs["threshold"])

    fig = style.figure(16.0, 8.8)
    upper, lower = fig.subfigures(2, 1, height_ratios=(2.0, 1.0))
    ax_frame, ax_map = upper.subplots(1, 2, width_ratios=(16 / 9, 4 / 3))
    style.picture(ax_frame, r["frame"].srgb8(),
                  f"the frame: all {len(lights)} area lights of `{MAP}`, t = {t:g}")
    _map(ax_map, r["env"], split, top)
    upper.suptitle("Step 6: the soft shadow of every area light of the split, added up",
                   fontsize=16)

    panels = np.atleast_1d(lower.subplots(1, len(r["pictures"])))
    for rank, (ax, (group, stops, outputs)) in enumerate(zip(panels, r["pictures"]), start=1):
        if len(group) == 1:
            light = lights[group[0]]
            title, label = f"{rank}. {light.name}: {shares[group].sum():.0%}", \
                f"{light.angle:.0f}° across"
        else:
            title, label = f"the other {len(group)}: {shares[group].sum():.0%}", "together"
        style.picture(ax, _shown_alone(outputs, surface), title)
        ax.set_xlabel(label + (f", shown +{stops} stops" if stops else ""), fontsize=12)
    lower.suptitle("= the lights alone, added up: each one's share of the light on the surfaces "
                   "(dim ones shown brighter)", fontsize=14)

    described = ", ".join(f"{lights[i].name} {shares[i]:.0%} ({lights[i].angle:.0f}°)"
                          for i in top)
    caption = (
        f"A frame of step 6 (`env_shadows`, default scene, the built-in map `{MAP}`, t = {t:g}: "
        f"{len(lights)} area lights) beside its lights' own contributions: the same renderer, "
        "step, knobs and pose, shading one light alone (its shadow map along its direction, its "
        "filter size from its angular size, as step 4 does for one area light). Shown: the "
        f"{len(top)} lights that bring the most light to this frame ({described}: the share of "
        "the luminance on the frame's surfaces, and the light's angular diameter; the wider, "
        "the softer its shadows)"
        + (f", and the other {len(rest)} together. " if rest else ". ")
        + "Dim ones are shown brighter, by whole stops of the step's exposure knob. Right: the "
        "map as a cube cross, the split's rectangles outlined, the numbered ones shown below. "
        "The radiances of all the lights alone add up to the frame's (tests/test_figures.py "
        "checks it, to float rounding); the pictures, tone-mapped each, add up only roughly.")
    return Made(fig, caption, {k: r[k] for k in ("frame", "lights", "alone", "shaded", "shares",
                                                 "top", "rest", "pictures", "surface",
                                                 "split")})


def _shown_alone(outputs, surface) -> np.ndarray:
    """What some of the lights show, on the figures' neutral background: their own background
    would be the whole map, lit as in the frame."""
    img = to_srgb8(outputs["display"])
    img[~surface] = (np.array(to_rgb(style.BACKGROUND)) * 255).astype(np.uint8)
    return img


def _map(ax, env, split, top) -> None:
    n = env.size
    style.picture(ax, shown(env, env.faces), f"the map, its {len(split.lights)} lights outlined")
    rects = [rect_in_cross(a.face, split.rect_on(a, n), n) for a in split.lights]
    outline(ax, rects, edgecolor=style.ORANGE, lw=0.8)
    outline(ax, [rects[i] for i in top], edgecolor=style.VERMILLION, lw=2.0)
    for rank, i in enumerate(top, start=1):  # a sliver's number may lie on its neighbour
        x0, y0, x1, y1 = rects[i]
        ax.text((x0 + x1 - 1) / 2, (y0 + y1 - 1) / 2, str(rank), color="white", fontsize=14,
                ha="center", va="center", fontweight="bold",
                path_effects=[patheffects.withStroke(linewidth=3, foreground="black")])
