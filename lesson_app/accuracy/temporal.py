"""Shadows that swim: how much a step's V changes on a surface that does not change. The light
frusta are fitted to what the camera sees (lights/frustum.py), so a camera move refits every
map: texels land elsewhere on the surfaces, and a filtered or binary test gives another V there,
where the truth (a static scene, a diffuse receiver) gives the same. Measured on the same pixels
of the same frame, so that nothing but the refit differs: the camera orbits by `degrees` (about
its target's up axis), and the frame is drawn twice from there, once with the light frusta
fitted to the camera before the move (the renderer's `hold_frusta`) and once fitted to it
after; the figure is the share of the lit surface pixels whose V changes by more than SWIM_V.
The truth's figure is 0."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

SWIM_V = 0.1  # a change of V a viewer sees flicker
MOTIONS = {"orbit 1 deg": 1.0, "orbit 3 deg": 3.0}  # degrees a frame about the camera's target
# The scenes measured: the default (a dancing robot and a pole under a key light, seen from a
# camera whose view the frusta are cut to) and a blocker near the light.
SCENES = ("default", "near_light")


def orbit(camera, degrees: float):
    """The camera turned about its target, about its up axis, by `degrees`."""
    up = np.asarray(camera.up, np.float64)
    up = up / np.linalg.norm(up)
    a = math.radians(degrees)
    offset = np.asarray(camera.position, np.float64) - np.asarray(camera.target, np.float64)
    # Rodrigues' rotation of the offset about `up`.
    rotated = (offset * math.cos(a) + np.cross(up, offset) * math.sin(a)
               + up * np.dot(up, offset) * (1 - math.cos(a)))
    return replace(camera, position=np.asarray(camera.target, np.float64) + rotated)


def swim(job, gpu, degrees: float) -> dict:
    """The share of the lit surface pixels whose V changes by more than SWIM_V when the light
    frusta are refitted after an orbit of `degrees` (module docstring), and the mean change."""
    from lesson_app.renderer import Renderer

    r = Renderer(gpu, job.scene, job.step, job.knobs, job.size, cache=False)
    try:
        r.render(job.time)  # the frusta fitted to the camera before the move
        r.scene = replace(job.scene, camera=orbit(job.scene.camera, degrees))
        r.hold_frusta = True
        held = r.render(job.time).read()
        r.hold_frusta = False
        refit = r.render(job.time).read()
    finally:
        r.release()
    seen = (refit["A"] > 0) & (refit["E"] > 0)
    change = np.abs(refit["V"] - held["V"])[seen]
    return {"pixels": int(seen.sum()), "share": float(np.mean(change > SWIM_V)) if change.size else 0.0,
            "mean_change": float(change.mean()) if change.size else 0.0}
