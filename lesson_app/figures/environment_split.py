"""Slide 2.2: the environment map split into area lights (the pre-computation), on the
built-in `sky`: a small bright sun and a broad dim sky on one map, so that one face shows both
kinds of light the split makes. Top: one cube face, the one with the sun, as the
greedy split covers it, rectangle after rectangle in the order it makes them: each grows from
the brightest texel not yet covered (marked) while the strip it would add brings more than t of
its energy. Bottom: the whole map, and its split for the three thresholds of step 6
(`env_shadows`: presets few_lights and many_lights, and its default), with the light counts.

Every rectangle is one of lesson_app.lights.environment.split.split_env's lights. The order is that of
`Split.lights`: split.py makes a face's rectangles one after another and keeps them in that
order (the dark ones apart), face by face. The figure checks it as it draws, from the slide's
rule alone: each light's rectangle holds the brightest texel left uncovered by the lights
before it."""

from __future__ import annotations

import numpy as np

from lesson_app.figures import style
from lesson_app.figures.env_cross import (face_tile, lights_radiance, outline, rect_in_cross,
                                          shown)
from lesson_app.figures.registry import Made
from lesson_app.lights.environment.envmap import FACE_ORDER, LUMINANCE, cube_cross, load_env
from lesson_app.lights.environment.split import split_env
from lesson_app.steps import get_step

MAP = "sky"
STAGES = (1, 2, 3, 4, 6, 10, 18)  # how many of the face's lights each panel shows; then all
PRESETS = ("few_lights", None, "many_lights")  # step 6's thresholds: its presets, its default


def thresholds() -> tuple[float, list[float]]:
    """(step 6's default t, its three thresholds in increasing order)."""
    step = get_step("env_shadows")
    ts = [float(step.knob_values(p)["threshold"]) for p in PRESETS]
    return ts[1], sorted(ts)


def sun_face(env) -> int:
    """The face that holds the map's brightest texel."""
    return int(np.unravel_index(np.argmax(env.faces @ LUMINANCE), env.faces.shape[:3])[0])


def seeds(env, face_lights, face: int) -> list[tuple[int, int]]:
    """(row, col) of the texel each light grew from: step 1 of the slide, the brightest
    (radiance's luminance, as split.py orders seeds; ties in row-major order) not yet covered
    by the lights before it. Raises if that texel is not in the light: then the lights would
    not be in the order they were made."""
    brightness = env.faces[face].astype(np.float64) @ LUMINANCE
    covered = np.zeros(brightness.shape, bool)
    out = []
    for light in face_lights:
        row, col = np.unravel_index(np.argmax(np.where(covered, -np.inf, brightness)),
                                    brightness.shape)
        x0, y0, x1, y1 = light.rect
        if not (x0 <= col < x1 and y0 <= row < y1):
            raise RuntimeError(f"face {face}: light {light.rect} does not hold the brightest "
                               f"uncovered texel ({row}, {col}): not the creation order")
        covered[y0:y1, x0:x1] = True
        out.append((int(row), int(col)))
    return out


def stages(count: int) -> list[int]:
    return sorted({k for k in STAGES if k < count} | {count})


def make(ctx) -> Made:
    env = load_env(MAP)
    n = env.size
    face = sun_face(env)
    t, ts = thresholds()
    split = split_env(env, t)
    face_lights = [a for a in split.lights if a.face == face]
    face_dark = [a for a in split.dark if a.face == face]
    seed = seeds(env, face_lights, face)
    ks = stages(len(face_lights))

    fig = style.figure(16.0, 7.8)
    top, bottom = fig.subfigures(2, 1, height_ratios=(0.8, 1.0))
    top.suptitle(f"face {FACE_ORDER[face]} of `{MAP}`, t = {t:g}: the brightest "
                 "uncovered texel (×) grows into a rectangle while E$_\\Delta$ / E$_{total}$ > t",
                 fontsize=14)
    drawn = []
    for i, (ax, k) in enumerate(zip(top.subplots(1, len(ks)), ks)):
        prev = ks[i - 1] if i else 0
        drawn.append(_stage(ax, env, face, face_lights[:k], prev, seed[k - 1],
                            face_dark if k == len(face_lights) else []))
        last = face_lights[k - 1]
        w, h = last.rect[2] - last.rect[0], last.rect[3] - last.rect[1]
        ax.set_title("1 light" if k == 1 else
                     (f"all {k} lights" if k == len(face_lights) else f"{k} lights"))
        ax.set_xlabel(f"#{k}: {w} × {h} texels", fontsize=12)

    counts = {}
    axes = bottom.subplots(1, 4)
    cross = shown(env, env.faces)
    style.picture(axes[0], cross, f"the map, {n}² texels a face")
    rows, cols = face_tile(face, n)
    outline(axes[0], [(cols.start, rows.start, cols.stop, rows.stop)], edgecolor=style.ORANGE,
            lw=2.0)
    axes[0].text(cols.start, rows.start - 3, f"{FACE_ORDER[face]}: above",
                 color=style.ORANGE, fontsize=12, va="bottom")
    for ax, threshold in zip(axes[1:], ts):
        s = split_env(env, threshold)
        counts[threshold] = len(s.lights)
        style.picture(ax, shown(env, lights_radiance(s.lights, n)),
                      f"t = {threshold:g}: {len(s.lights)} lights")
        outline(ax, [rect_in_cross(a.face, a.rect, n) for a in s.lights],
                edgecolor=style.ORANGE, lw=0.35 if len(s.lights) > 300 else 0.7)
    bottom.suptitle("the whole map: smaller t, larger and fewer lights (each filled with its "
                    "mean radiance)", fontsize=14)
    caption = (
        f"The split of the environment map into area lights (slide 2.2), by "
        f"`lesson_app.lights.environment.split.split_env` on the built-in map `{MAP}` (faces of "
        f"{n}² texels). Top: face {FACE_ORDER[face]}, the one "
        f"with the sun, at t = {t:g} (step 6's default), after 1, 2, ... of the "
        f"{len(face_lights)} rectangles the split makes on it, in the order it makes them (red: "
        "the newest, × the texel it grew from, the brightest one not yet covered; dimmed: not "
        "covered yet). Each covered texel shows its light's radiance, the light's energy over "
        "its solid angle. The sun comes first and stays a small light; the glow about it and "
        "the sky follow as larger ones. Bottom: the map as a cube cross seen from inside, and "
        "its lights for step 6's thresholds t = "
        + ", ".join(f"{x:g} ({counts[x]} lights)" for x in ts) + ". Energies are radiance "
        "times solid angle, so the lights keep the map's energy exactly.")
    return Made(fig, caption, {
        "env": env, "face": face, "threshold": t, "face_lights": [a.rect for a in face_lights],
        "face_dark": [a.rect for a in face_dark], "seeds": seed, "stages": ks, "drawn": drawn,
        "counts": counts, "titles": [ax.get_title() for ax in axes[1:]]})


def _stage(ax, env, face: int, lights, prev: int, seed, dark) -> list:
    """One panel: the face's tile with `lights` covered (the last len - prev are new), the
    rest of the face dimmed. Returns the rectangles drawn, in face texels."""
    n = env.size
    covered = np.zeros((6, n, n), bool)
    for a in lights:
        x0, y0, x1, y1 = a.rect
        covered[face, y0:y1, x0:x1] = True
    map_ = shown(env, env.faces)
    approx = shown(env, lights_radiance(lights, n))
    mask = cube_cross(covered, fill=False)
    img = np.where(mask[..., None], approx, (map_ * 0.45).astype(np.uint8))
    rows, cols = face_tile(face, n)
    style.picture(ax, img[rows, cols])
    offset = (cols.start, rows.start)
    old, new = lights[:prev], lights[prev:]
    outline(ax, [rect_in_cross(face, a.rect, n) for a in old], offset, edgecolor=style.BLACK,
            lw=0.8)
    outline(ax, [rect_in_cross(face, a.rect, n) for a in dark], offset, edgecolor=style.GREY,
            lw=0.8, ls="--")
    outline(ax, [rect_in_cross(face, a.rect, n) for a in new], offset, edgecolor=style.VERMILLION,
            lw=2.4)
    x0, y0, _, _ = rect_in_cross(face, (seed[1], seed[0], seed[1] + 1, seed[0] + 1), n)
    ax.plot(x0 - offset[0], y0 - offset[1], "x", color=style.VERMILLION, ms=9, mew=2.2)
    return [a.rect for a in lights] + [a.rect for a in dark]
