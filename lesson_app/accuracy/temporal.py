"""Shadows that swim: how much a step's V changes where the truth's does not.

A camera move (`orbit`): the light frusta are fitted to what the camera sees (lights/frustum.py),
so a move refits the maps: texels would land elsewhere on the surfaces, and a filtered or binary
test give another V there, where the truth (a static scene, a diffuse receiver) gives the same.
The fit is quantised so that a small move keeps the maps' texels (lights/frustum.py,
_stable_window), and a move across one of its steps changes them all at once. Measured on the
same pixels of the same frame, so that nothing but the refit differs: the camera orbits by
`degrees` a frame (about its target's up axis) for FRAMES frames, and each frame is drawn twice,
once with the light frusta fitted to the camera of the frame before (the renderer's
`hold_frusta`) and once fitted to its own; the figure is the share of the lit surface pixels
whose V changes by more than SWIM_V, over all the frames. The truth's figure is 0.

A blocker moving under a still camera (`blocker`): the frusta stay (an animated object's box is
its whole animation's, lights/volumes.py), but the blocker's texels move under the map's grid, and
V changes where it should and where it should not. Each of FRAMES frames BLOCKER_DT apart, the
step's change of V from the frame before against the truth's (ray cast with the same rays, so
that its own change is exact for those rays); the figure is the share of the lit pixels where the
two differ by more than SWIM_V."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from lesson_app.scene.transforms import orbit

SWIM_V = 0.1  # a change of V a viewer sees flicker
FRAMES = 6  # frames of each motion: a quantised fit changes at some of them only
BLOCKER_DT = 1.0 / 30.0  # seconds a frame: the default scene's dancer at 30 frames a second
# Each motion: the camera's orbit in degrees a frame, or the blocker's animation in seconds a frame.
MOTIONS = {"orbit 1 deg": ("orbit", 1.0), "orbit 3 deg": ("orbit", 3.0),
           "blocker moving": ("blocker", BLOCKER_DT)}
# The scenes measured: the default (a dancing robot and a pole under a key light, seen from a
# camera whose view the frusta are cut to) and a blocker near the light.
SCENES = ("default", "near_light")


def swim(job, gpu, degrees: float, frames: int = FRAMES) -> dict:
    """The share of the lit surface pixels whose V changes by more than SWIM_V when the light
    frusta are refitted, frame by frame, along an orbit of `degrees` a frame (module docstring),
    the mean change, and how many of the frames changed any pixel by more than SWIM_V."""
    from lesson_app.renderer import Renderer

    r = Renderer(gpu, job.scene, job.step, job.knobs, job.size, cache=False)
    changes = []
    try:
        r.render(job.time)  # the frusta fitted to the first camera
        for k in range(1, frames + 1):
            r.scene = replace(job.scene, camera=orbit(job.scene.camera, k * degrees))
            r.hold_frusta = True
            held = r.render(job.time).read()
            r.hold_frusta = False
            refit = r.render(job.time).read()
            seen = (refit["A"] > 0) & (refit["E"] > 0)
            changes.append(np.abs(refit["V"] - held["V"])[seen])
    finally:
        r.release()
    return _figures(changes)


def flicker(job, gpu, truths, scene_name: str, dt: float = BLOCKER_DT, frames: int = FRAMES) -> dict:
    """The share of the lit pixels whose change of V from one frame to the next, the scene's
    animation advanced by `dt` under a still camera, differs from the truth's by more than
    SWIM_V (module docstring); the mean difference; how many frames had any such pixel.
    `truths` is the accuracy run's cache (accuracy/measure.py)."""
    from lesson_app.renderer import Renderer

    r = Renderer(gpu, job.scene, job.step, job.knobs, job.size, cache=False)
    diffs, before = [], None
    try:
        for k in range(frames + 1):
            t = job.time + k * dt
            out = r.render(t).read()
            truth = truths.get(scene_name, replace(job, time=t))[0]
            if before is not None:
                seen = (out["A"] > 0) & (out["E"] > 0) & (truth["A"] > 0) & (truth["E"] > 0)
                diffs.append(np.abs((out["V"] - before[0]) - (truth["V"] - before[1]))[seen])
            before = (out["V"], truth["V"])
    finally:
        r.release()
    return _figures(diffs)


def _figures(per_frame: list) -> dict:
    """A motion's figures from each frame's changes of V (or differences from the truth's): the
    share above SWIM_V over all the frames' pixels, the mean, and how many frames had any."""
    change = np.concatenate(per_frame)
    return {"pixels": int(change.size), "share": float(np.mean(change > SWIM_V)) if change.size else 0.0,
            "mean_change": float(change.mean()) if change.size else 0.0, "frames": len(per_frame),
            "moved": sum(bool((c > SWIM_V).any()) for c in per_frame)}


def measure(kind: str, amount: float, job, gpu, truths, scene_name: str) -> dict:
    """One motion of MOTIONS: an orbit of `amount` degrees a frame, or the blocker's animation
    advanced by `amount` seconds a frame."""
    return swim(job, gpu, amount) if kind == "orbit" else flicker(job, gpu, truths, scene_name, amount)
