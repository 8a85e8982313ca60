"""Every numeric key of the scene format (lesson_app.inputs.SCENE), fed through `lesson-app
render --scene` in this process: in a scene that uses it, under a step that shows it, each key gets
NaN, +-Inf, -0.0, +-1e308, 2^63, 10^400 and the values just outside and just inside its range
(tests/test_inputs.py has the values and the helpers), and hypothesis adds values of its own. A
value out of range is exit 2 and one line naming the file, the table and the key, with nothing
written; a value in range is a finite picture and the number the loaded scene holds (the
extent of the primitive it made, the direction it points), or, where another rule of the format
refuses it (a primitive too thin for any face), that rule's line naming the file and table."""

import math

import numpy as np
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from lesson_app import inputs
from lesson_app.errors import LessonError
from lesson_app.scene import format as scene_format
from lesson_app.scene import meshes
from lesson_app.scene import transforms as tf
from lesson_app.steps import get_step
from scenes import toml_text
from test_inputs import (RANDOM, accepted, finite_exr, fresh_folder, positive_zero, refused, run,
                         with_examples)
from test_properties import SETTINGS

LIGHTS = {
    "directional": {"type": "directional", "direction": [-0.5, -1.0, -0.3], "color": [1.0, 1.0, 1.0],
                    "intensity": 1.0, "angle": 2.0},
    "spot": {"type": "spot", "position": [2.0, 4.0, 1.0], "target": [0.0, 0.0, 0.0], "cone": 60.0,
             "intensity": 20.0},
    "rect": {"type": "rect", "position": [2.0, 4.0, 1.5], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0],
             "width": 1.0, "height": 1.0, "intensity": 10.0},
    "environment": {"type": "environment", "map": "sky", "intensity": 1.0},
}


def scene_of(light: str) -> dict:
    return {
        "background": [0.05, 0.06, 0.08], "ambient": 0.1,
        "camera": {"position": [3.0, 2.5, 3.0], "target": [0.0, 0.3, 0.0], "up": [0.0, 1.0, 0.0], "fov": 40.0},
        "objects": [
            {"shape": "plane", "size": [4.0, 4.0]},
            {"shape": "box", "extents": [0.5, 0.5, 0.5], "position": [0.0, 0.3, 0.0], "rotation": [0.0, 20.0, 0.0],
             "scale": 1.0, "albedo": [0.8, 0.5, 0.3],
             "animation": {"kind": "bob", "axis": [0.0, 1.0, 0.0], "amplitude": 0.1, "frequency": 0.5}},
            {"shape": "sphere", "radius": 0.3, "position": [1.0, 0.3, -0.5],
             "animation": {"kind": "spin", "axis": [0.0, 1.0, 0.0], "speed": 30.0}},
            {"shape": "cylinder", "radius": 0.1, "height": 1.0, "position": [-1.0, 0.5, 0.5]},
            {"shape": "torus", "major_radius": 0.4, "minor_radius": 0.1, "position": [0.5, 1.2, 0.8]},
        ],
        "lights": [dict(LIGHTS[light])],
    }


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def _extent(obj, axis: int) -> float:
    return float(obj.mesh.bounds[1, axis] - obj.mesh.bounds[0, axis])


class SceneCase:
    """One numeric key of the scene format: the light that reads it, the step that shows it,
    where it sits, and what the loaded scene must hold for a value v (got, wanted)."""

    def __init__(self, light, step, group, where, key, held):
        self.light, self.step, self.group, self.where, self.key, self.held = light, step, group, where, key, held
        self.field = inputs.SCENE[group][key]
        self.number = self.field.number

    def __repr__(self):
        return f"{self.light}: {'.'.join(map(str, self.where))}.{self.key}".replace(": .", ": ")

    def table_name(self) -> str:
        """How an error line names the table: [camera], objects[1], lights[0] (a key of the top
        table has the file's name alone)."""
        if self.group == "camera":
            return "[camera]"
        return f"{self.where[0]}[{self.where[1]}]" if self.where else ""

    def table(self, scene: dict) -> dict:
        t = scene
        for part in self.where:
            t = t[part]
        return t

    def scene_with(self, v) -> dict:
        scene = scene_of(self.light)
        t = self.table(scene)
        if isinstance(t[self.key], list):
            t[self.key] = [v] + t[self.key][1:]  # the first number; the others stay
        else:
            t[self.key] = v
        return scene


# (got, wanted) for the loaded scene, value x (normalised): the number, or what it made.
SCENE_CASES = [
    SceneCase("directional", "shadow_map", "top", (), "background", lambda s, x: (s.background[0], x)),
    SceneCase("directional", "shadow_map", "top", (), "ambient", lambda s, x: (s.ambient, x)),
    *[SceneCase("directional", "shadow_map", "camera", ("camera",), key,
                lambda s, x, key=key: (getattr(s.camera, key)[0], x)) for key in ("position", "target", "up")],
    SceneCase("directional", "shadow_map", "camera", ("camera",), "fov", lambda s, x: (s.camera.fov, x)),
    SceneCase("directional", "shadow_map", "objects", ("objects", 0), "size", lambda s, x: (_extent(s.objects[0], 0), x)),
    SceneCase("directional", "shadow_map", "objects", ("objects", 1), "extents", lambda s, x: (_extent(s.objects[1], 0), x)),
    SceneCase("directional", "shadow_map", "objects", ("objects", 1), "position", lambda s, x: (s.objects[1].model[3, 0], x)),
    SceneCase("directional", "shadow_map", "objects", ("objects", 1), "rotation",  # a turn is 360 degrees
              lambda s, x: (s.objects[1].model[:3, :3], tf.rotate_euler_deg([math.fmod(x, 360.0), 20, 0])[:3, :3])),
    SceneCase("directional", "shadow_map", "objects", ("objects", 1), "scale",
              lambda s, x: (s.objects[1].model[:3, :3], (tf.scale(x) @ tf.rotate_euler_deg([0, 20, 0]))[:3, :3])),
    SceneCase("directional", "shadow_map", "objects", ("objects", 1), "albedo", lambda s, x: (s.objects[1].albedo[0], x)),
    SceneCase("directional", "shadow_map", "animation", ("objects", 1, "animation"), "axis",
              lambda s, x: (s.objects[1].animation.axis, _unit([x, 1.0, 0.0]))),
    SceneCase("directional", "shadow_map", "animation", ("objects", 1, "animation"), "amplitude",
              lambda s, x: (s.objects[1].animation.amplitude, x)),
    SceneCase("directional", "shadow_map", "animation", ("objects", 1, "animation"), "frequency",
              lambda s, x: (s.objects[1].animation.frequency, x)),
    SceneCase("directional", "shadow_map", "animation", ("objects", 2, "animation"), "speed",
              lambda s, x: (s.objects[2].animation.speed, x)),
    SceneCase("directional", "shadow_map", "objects", ("objects", 2), "radius",  # a uv sphere: no vertex at the poles
              lambda s, x: (_extent(s.objects[2], 1), np.ptp(trimesh.creation.uv_sphere(x, [32, 32]).vertices[:, 1]))),
    SceneCase("directional", "shadow_map", "objects", ("objects", 3), "height", lambda s, x: (_extent(s.objects[3], 1), x)),
    SceneCase("directional", "shadow_map", "objects", ("objects", 4), "major_radius",
              lambda s, x: (_extent(s.objects[4], 0), 2 * (x + 0.1))),
    SceneCase("directional", "shadow_map", "objects", ("objects", 4), "minor_radius",
              lambda s, x: (_extent(s.objects[4], 0), 2 * (0.4 + x))),
    SceneCase("directional", "filter_size", "lights", ("lights", 0), "color", lambda s, x: (s.lights[0].color[0], x)),
    SceneCase("directional", "filter_size", "lights", ("lights", 0), "intensity", lambda s, x: (s.lights[0].intensity, x)),
    SceneCase("directional", "filter_size", "lights", ("lights", 0), "direction",
              lambda s, x: (s.lights[0].direction, _unit([x, -1.0, -0.3]))),
    SceneCase("directional", "filter_size", "lights", ("lights", 0), "angle", lambda s, x: (s.lights[0].angle, x)),
    SceneCase("spot", "shadow_map", "lights", ("lights", 0), "position", lambda s, x: (s.lights[0].position[0], x)),
    SceneCase("spot", "shadow_map", "lights", ("lights", 0), "target",
              lambda s, x: (s.lights[0].direction, _unit(np.array([x, 0.0, 0.0]) - [2.0, 4.0, 1.0]))),
    SceneCase("spot", "shadow_map", "lights", ("lights", 0), "cone", lambda s, x: (s.lights[0].cone, x)),
    SceneCase("rect", "filter_size", "lights", ("lights", 0), "width", lambda s, x: (s.lights[0].width, x)),
    SceneCase("rect", "filter_size", "lights", ("lights", 0), "height", lambda s, x: (s.lights[0].height, x)),
    SceneCase("rect", "filter_size", "lights", ("lights", 0), "up",
              lambda s, x: (np.dot(s.lights[0].up, _unit([x, 1.0, 0.0])) > 0, True)),
    SceneCase("environment", "env_split", "lights", ("lights", 0), "intensity", lambda s, x: (s.lights[0].intensity, x)),
]

# Values in a key's range that another rule of the format refuses (docs/robustness.md), with
# the words of its line: a primitive too thin for any face to keep an area; a light aimed so
# that it lights nothing, or a point light inside the scene.
_THIN = ("no faces", "every triangle is degenerate")
_AIM = ("faces away from the whole scene", "inside the scene's bounds")
OTHER_RULES = {("objects", k): _THIN for k in ("size", "extents", "radius", "height", "major_radius",
                                               "minor_radius")}
OTHER_RULES.update({("lights", k): _AIM for k in ("direction", "position", "target", "up")})


@settings(max_examples=40, **SETTINGS)
@given(case=st.sampled_from(SCENE_CASES), value=RANDOM)
def _scene_fields(capsys, tmp_path, case, value):
    folder = fresh_folder(tmp_path)
    path = folder / "scene.toml"
    path.write_text(toml_text(case.scene_with(value)))
    out = folder / "x.png"
    step = get_step(case.step)
    small = ["--set", "shadow_map_size=64"] if "shadow_map_size" in step.knobs else []
    args = ["render", "--step", case.step, "--scene", path, "--size", "16x12", "--time", "0.7", *small,
            "--out", out, "--exr", folder / "x.exr"]
    if not accepted(case.number, value):
        line = refused(capsys, args, out, "scene.toml", f"'{case.key}'")
        assert case.table_name() in line, line
        return
    try:
        scene_format.load_scene(str(path))
    except LessonError as e:  # in range, and refused by another rule of the format
        words = [w for w in OTHER_RULES.get((case.group, case.key), ()) if w in str(e)]
        assert words, e
        refused(capsys, args, out, "scene.toml", case.table_name(), *words)
        return
    run(capsys, args, folder)
    finite_exr(folder / "x.exr")
    x = case.number.normal(value)
    got, wanted = case.held(scene_format.load_scene(str(path)), x)
    assert np.allclose(got, wanted, rtol=1e-9, atol=1e-11), (got, wanted)
    if np.ndim(got) == 0 and wanted == 0:
        assert positive_zero(float(got))


test_every_numeric_field_of_the_scene_format = with_examples(SCENE_CASES, _scene_fields)


def test_every_numeric_key_of_the_scene_format_is_declared():
    words = {"name", "shape", "file", "casts_shadows", "animation", "type", "map", "kind"}
    keys = {"objects": scene_format.OBJECT_KEYS, "lights": scene_format.LIGHT_KEYS,
            "camera": {"position", "target", "up", "fov"}, "top": {"background", "ambient"},
            "animation": {"axis", "speed", "amplitude", "frequency"}}
    for group, allowed in keys.items():
        assert set(allowed) - words == set(inputs.SCENE[group]), group
    params = {k for defaults, _ in meshes.PRIMITIVES.values() for k in defaults}
    assert params <= set(inputs.SCENE["objects"])
    tested = {(c.group, c.key) for c in SCENE_CASES}
    assert tested == {(g, k) for g, fields in inputs.SCENE.items() for k in fields}
