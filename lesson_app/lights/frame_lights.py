"""What one frame is lit by, set up before its passes are built: the lights it shades (the
scene's own, or the environment split's area lights), the brightest few of them while a window
previews, each shadowed light's budget (its own map size and M, lights/budget.py), its frustum
fitted to what the camera sees, and the shadow casters inside that frustum."""

from __future__ import annotations

import dataclasses

import numpy as np

from lesson_app.knobs import KnobValues
from lesson_app.lights import budget, frustum
from lesson_app.lights.environment.lighting import area_lights


class FrameLights:
    """One renderer's light set-up: its settings (`light_limit`, `hold_frusta`) and, once a
    frame is set up, that frame's lights as offered (`offered`), budgets and knob views."""

    def __init__(self, boxes):
        self.boxes = boxes  # what the light frusta are fitted to (volumes.scene_boxes)
        # At most this many lights a frame (None: all): a window's preview while the view moves.
        self.light_limit: int | None = None
        self.offered: list = []  # the lights the last frame had before the limit
        # Keep each light's frustum as last fitted while the camera moves (a preview: its
        # shadow passes stay cached); the first frame without it fits them to the camera again.
        self.hold_frusta = False
        self.own_knobs: dict = {}  # light -> its knob view under this frame's budget
        self.hard: set = set()  # lights this frame's budget shadows hard
        self._frusta: dict = {}

    # -- which lights ---------------------------------------------------------------------------
    @staticmethod
    def effective(light, knobs: KnobValues):
        """The light as this step sees it: a light with an extent (a rect light, a directional
        light with an angular size) scaled by the `light_size` knob where the step has one (the
        steps before it render a rect light's map from its centre and ignore its extent)."""
        if not light.sizable or "light_size" not in knobs.values:
            return light
        return light.scaled(float(knobs["light_size"]))

    def shaded(self, scene, knobs: KnobValues, environment=None) -> list:
        """The lights a frame shades: the scene's own (environment lights aside), or, given the
        split pass's output (passes/environment.py EnvironmentSplit) and its environment light,
        the split's area lights (and only those); the brightest of them under a light limit."""
        if environment is None:
            lights = scene.direct_lights()
        else:
            env_light, found = environment
            lights = area_lights(env_light, found.groups.lights)
        return self.brightest([self.effective(l, knobs) for l in lights])

    def brightest(self, lights: list) -> list:
        """The brightest `light_limit` of the lights, their colours scaled so that together
        they give the light all of them give (a preview keeps the picture's exposure)."""
        self.offered = lights
        if self.light_limit is None or len(lights) <= self.light_limit:
            return lights
        power = [np.asarray(l.radiance, np.float64) for l in lights]
        kept = sorted(range(len(lights)), key=lambda i: -float(power[i].mean()))[: max(self.light_limit, 1)]
        gain = np.sum(power, axis=0) / np.maximum(np.sum([power[i] for i in kept], axis=0), 1e-12)
        return [dataclasses.replace(lights[i], color=np.asarray(lights[i].color, np.float64) * gain)
                for i in sorted(kept)]

    # -- how each is shadowed -------------------------------------------------------------------
    def budget(self, lights: list, knobs: KnobValues) -> list:
        """Each shadowed light's own map size and M (lights/budget.py) where the step's
        `light_budget` knob is on; [] where every light takes the step's knob values. The
        shares are of all the lights this frame was offered (brightest), so that a light
        shaded alone or among a preview's few gets what it gets among the others."""
        if not knobs.values.get("light_budget"):
            return []
        shadowed = [l for l in (self.offered or lights) if l.casts_shadows]
        if not shadowed:
            return []
        shaded = {l.name for l in lights}
        return [b for b in budget.plan(shadowed, int(knobs["shadow_map_size"]), int(knobs["M"]),
                                       int(knobs.values.get("blocker_M", knobs["M"]))) if b.name in shaded]

    def frusta(self, lights: list, camera: np.ndarray) -> dict:
        """Each light's frustum, fitted to what this camera sees: a pure function of the light
        and the camera (the scene's boxes are fixed), kept from the last frame, since fitting
        costs about 3 ms a light in Python and a still camera changes nothing."""
        seen = camera.tobytes()
        kept, out = {}, {}
        for light in lights:
            key = (repr(light), seen)
            if key not in self._frusta and self.hold_frusta:  # the light's, fitted to an earlier camera
                key = next((k for k in self._frusta if k[0] == key[0]), key)
            kept[key] = self._frusta.get(key) or frustum.fit(light, self.boxes, camera)
            out[light.name] = kept[key]
        self._frusta = kept  # this frame's only: as many as there are lights
        return out

    def set_up(self, frame, knobs: KnobValues) -> None:
        """The frame's lights (frame.lights) fitted and budgeted: their frusta, budgets, the
        knob view each light's passes read, and the casters inside each shadowed light's frustum."""
        lights = frame.lights
        frame.frusta = self.frusta(lights, frame.camera["view_proj"])
        frame.budget = self.budget(lights, knobs)
        self.own_knobs = {b.name: knobs.view(b.knobs()) for b in frame.budget}
        self.hard = {b.name for b in frame.budget if b.hard}
        frame.caster_sets = {l.name: frustum.casters_in_frustum(frame.instances, frame.frusta[l.name])
                             for l in lights if l.casts_shadows}

    def knobs_for(self, light, knobs: KnobValues) -> KnobValues:
        """The knob values a light's passes read: the step's (`knobs`), or the light's own
        settings from this frame's budget (a view of the step's with its map size and M replaced)."""
        if light is None:
            return knobs
        return self.own_knobs.get(light.name, knobs)
