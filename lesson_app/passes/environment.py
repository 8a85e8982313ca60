"""The environment steps' own passes (docs/lecture.md, slides 2.2 and 2.6): the map split into
area lights, the pre-computation the lights of the frame come from, and the map on the GPU as a
cube texture, the background the composition draws. Both are passes of the graph like the
others: signed by what they read (the environment light, the knobs), cached while it holds."""

from __future__ import annotations

from dataclasses import dataclass

from lesson_app.lights.environment.lighting import split_borders
from lesson_app.lights.environment.split import SPLITS
from lesson_app.lights.environment.split_store import folder
from lesson_app.passes.base import Pass

# The knobs the split and its grouping read (lights/environment/split.py, lights/environment/light_groups.py).
SPLIT_KNOBS = ("threshold", "splitter", "rest_share", "max_lights", "merge_error", "cut_error")


@dataclass
class EnvironmentSplit:
    """The split pass's output: the map, its split into area lights, and the split's lights
    sized by what they buy (lights/environment/light_groups.py LightGroups)."""

    map: object  # lights/environment/envmap.py EnvMap
    split: object  # lights/environment/split.py Split
    groups: object  # lights/environment/light_groups.py LightGroups


class SplitPass(Pass):
    """The environment light's map cut into area lights (lights/environment/split.py, once per map,
    threshold and splitter, kept across renderers and on disk) and grouped (merged, cut)."""

    def __init__(self):
        super().__init__("split", "split", ("environment",), ("area_lights",), knobs_read=SPLIT_KNOBS)

    def run(self, ctx, frame):
        env_light = frame.targets["environment"]
        env = ctx.env_cache.load(env_light.map, env_light.sanitize)
        split, found = SPLITS.get(env, float(ctx.knobs["threshold"]), ctx.knobs["splitter"])
        groups = ctx.env_cache.groups(split, env, ctx.knobs.values)
        frame.targets["area_lights"] = EnvironmentSplit(env, split, groups)
        self.note = (f"{len(split.lights)} lights from {env.name}, t = {split.threshold}"
                     + (" (cached)" if found is True else
                        f" (read from the disk cache, {folder()})" if found == "disk" else "")
                     + (f": {groups.describe()}" if groups.merged or groups.cut[0] else ""))


class EnvironmentMapPass(Pass):
    """The map (times the environment light's intensity) as a float cube texture; with the
    split view on, a second cube marking the borders of the rectangles the frame's lights are."""

    def __init__(self, ctx):
        self.show_split = bool(ctx.knobs.values.get("show_split", False))
        super().__init__("environment_map", "environment_map", ("environment", "area_lights"),
                         ("env", "env_borders"), knobs_read=("show_split",))

    def run(self, ctx, frame):
        env_light, found = frame.targets["environment"], frame.targets["area_lights"]
        mask = None
        if self.show_split:
            groups = found.groups  # the rectangles drawn: a merged light's members'
            lights = groups.own + [found.split.lights[i] for m in groups.merged for i in m.members]
            mask = split_borders(found.split, found.map.size, lights)
        cube, borders = ctx.env_cache.cube_texture(ctx.gl, found.map, float(env_light.intensity), mask)
        frame.targets["env"] = cube
        if borders is not None:
            frame.targets["env_borders"] = borders
