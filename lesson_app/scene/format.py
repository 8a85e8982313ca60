"""The scene format (TOML), documented in docs/scenes.md.

    [camera]   position, target, up, fov (degrees, vertical)
    [[objects]] name, shape (plane | box | sphere | cylinder | capsule | torus | robot | mesh),
               the shape's parameters, file (for mesh), position, rotation (degrees), scale,
               albedo, casts_shadows, animation = { kind = "spin" | "bob" | "dance", ... }
    [[lights]] type (directional | spot | point | rect | environment), color, intensity,
               casts_shadows, and direction / position / target / cone / width / height / up /
               angle / map as the type needs

Every table is checked: an unknown key names the closest valid one, a wrong type says what was
expected, with the file and the table it is in."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from dataclasses import fields as dataclass_fields
from pathlib import Path

import numpy as np
from pyrr import matrix44

from lesson_app import inputs, resources
from lesson_app.errors import LessonError, near_miss
from lesson_app.lights import frustum
from lesson_app.lights.environment.envmap import BUILTINS as ENV_BUILTINS
from lesson_app.lights.types import LIGHT_CLASSES, LIGHT_TYPES, EnvironmentLight, Light
from lesson_app.lights.volumes import bounds_of, scene_boxes
from lesson_app.scene import meshes, robot
from lesson_app.scene import transforms as tf
from lesson_app.tomlio import load_toml

# Every number in a scene file is within LIMIT, then within its own range (inputs.SCENE).
LIMIT = inputs.LIMIT
ANIMATIONS = ("spin", "bob", "dance")


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


class _Table:
    """Typed access to one TOML table, with errors that say where; `group` is its entry in
    inputs.SCENE, the ranges of its numbers."""

    def __init__(self, data, where: str, allowed: set[str], group: str | None = None):
        if not isinstance(data, dict):
            raise LessonError(f"{where}: expected a table, got {type(data).__name__}")
        self.data, self.where, self.group = data, where, group
        for key in data:
            if key not in allowed:
                raise LessonError(f"{where}: unknown key '{key}'{near_miss(key, allowed)}")

    def get(self, key, default, kind):
        if key not in self.data:
            return default
        value = self.data[key]
        try:
            if kind == "vec3" or kind == "vec2":
                n = int(kind[-1])
                ok = isinstance(value, list) and len(value) == n and all(_is_number(x) for x in value)
                if not ok:
                    raise TypeError(f"a list of {n} numbers")
                # Compared before conversion: a TOML integer such as 10**400 has no float64.
                if not all(abs(x) <= LIMIT for x in value):
                    raise TypeError(f"a list of {n} numbers in [-1e6, 1e6]")
                return np.array(value, dtype=np.float64) + 0.0  # -0.0 is 0
            if kind == "float":
                if not _is_number(value) or not abs(value) <= LIMIT:
                    raise TypeError("a number in [-1e6, 1e6]")
                return float(value) + 0.0
            if kind == "bool":
                if not isinstance(value, bool):
                    raise TypeError("true or false")
                return value
            if kind == "str":
                if not isinstance(value, str):
                    raise TypeError("a string")
                return value
            if kind == "table":
                if not isinstance(value, dict):
                    raise TypeError("a table")
                return value
        except TypeError as e:
            raise LessonError(f"{self.where}: '{key}' must be {e}, got {value!r}") from None
        raise AssertionError(kind)

    def number(self, key, default):
        """A numeric key as inputs.SCENE declares it: of the right type and within LIMIT (get),
        then within the key's own range. A default is the format's own, and trusted."""
        field = inputs.SCENE[self.group][key]
        if key not in self.data:
            return default
        count = field.count
        if count == "1|3":  # a number, or one per axis
            count = 3 if isinstance(self.data[key], list) else 1
        value = self.get(key, None, "float" if count == 1 else f"vec{count}")
        numbers = [float(x) for x in np.atleast_1d(value)]
        shown = numbers[0] if count == 1 else numbers
        rule = field.number
        if not all(rule.accepts(x) for x in numbers):
            if rule.nonzero and any(abs(x) < rule.nonzero for x in numbers):
                raise LessonError(f"{self.where}: '{key}' must not be 0 (nor within "
                                  f"{inputs.fmt(rule.nonzero)} of it), got {shown}")
            raise LessonError(f"{self.where}: '{key}' must be in {rule.range_text()}, got {shown}")
        if field.nonzero_vector and np.linalg.norm(value) < 1e-9:
            raise LessonError(f"{self.where}: '{key}' must not be zero")
        return value


@dataclass
class Camera:
    position: np.ndarray
    target: np.ndarray
    up: np.ndarray
    fov: float


@dataclass
class Animation:
    kind: str
    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    speed: float = 30.0  # spin: degrees per second
    amplitude: float = 0.2  # bob: metres
    frequency: float = 0.5  # bob, dance: cycles (beats) per second

    def matrix(self, t: float) -> np.ndarray:
        if self.kind == "spin":
            return tf.rotate_axis_deg(self.axis, self.speed * t)
        if self.kind == "bob":
            return tf.translate(self.axis * self.amplitude * math.sin(2 * math.pi * self.frequency * t))
        return np.eye(4)


@dataclass
class Object:
    name: str
    shape: str
    mesh: meshes.MeshData | None  # None for the robot, whose parts are built per pose
    model: np.ndarray  # scale @ rotate @ translate
    albedo: np.ndarray
    casts_shadows: bool
    animation: Animation | None

    @property
    def animated(self) -> bool:
        return self.animation is not None

    def instances(self, t: float):
        """(mesh, world matrix) for each drawn part at time t."""
        anim = self.animation.matrix(t) if self.animation else np.eye(4)
        if self.shape == "robot":
            tempo = self.animation.frequency if self.animation else 0.5
            pose_t = t if self.animation else 0.0
            return [(m, local @ self.model) for m, local in robot.parts(pose_t, tempo)]
        return [(self.mesh, anim @ self.model)]


@dataclass
class Scene:
    name: str
    camera: Camera
    objects: list[Object]
    lights: list[Light]
    background: np.ndarray
    ambient: float

    def instances(self, t: float):
        """(object, mesh, world matrix) for every drawn part at time t."""
        return [(o, m, w) for o in self.objects for m, w in o.instances(t)]

    def bounds(self) -> np.ndarray:
        """The scene's box over the whole animation (sampled), so that a light frustum fitted
        to it stays still while the robot dances (no shimmering shadow edges): the box around
        the boxes the frusta are fitted to (lights/volumes.py)."""
        return bounds_of(scene_boxes(self))

    def direct_lights(self) -> list[Light]:
        """The lights shaded as they are (an environment light is split into lights first)."""
        return [light for light in self.lights if light.direct]

    def environment_light(self) -> EnvironmentLight | None:
        """The scene's environment light, if it has one."""
        return next((light for light in self.lights if isinstance(light, EnvironmentLight)), None)

    @property
    def animated(self) -> bool:
        return any(o.animated for o in self.objects)


OBJECT_KEYS = {"name", "shape", "file", "position", "rotation", "scale", "albedo",
                "casts_shadows", "animation"} | {k for d, _ in meshes.PRIMITIVES.values() for k in d}
LIGHT_KEYS = {"name", "type", "color", "intensity", "casts_shadows", "direction", "position",
               "target", "cone", "width", "height", "up", "angle", "map"}


def _camera(data, where) -> Camera:
    t = _Table(data, f"{where}: [camera]", {"position", "target", "up", "fov"}, "camera")
    cam = Camera(t.number("position", np.array([6.0, 4.0, 7.0])),
                 t.number("target", np.zeros(3)), t.number("up", np.array([0.0, 1.0, 0.0])),
                 t.number("fov", 40.0))
    if np.linalg.norm(cam.target - cam.position) < 1e-9:
        raise LessonError(f"{where}: [camera]: 'position' and 'target' coincide")
    view = (cam.target - cam.position) / np.linalg.norm(cam.target - cam.position)
    if np.linalg.norm(np.cross(view, cam.up)) < 1e-6 * max(np.linalg.norm(cam.up), 1e-300):
        # else the view matrix is NaN and the picture silently empty
        raise LessonError(f"{where}: [camera]: 'up' must not be zero or along the line of sight")
    return cam


def _object(data, where, folder: Path, index: int) -> Object:
    t = _Table(data, f"{where}: objects[{index}]", OBJECT_KEYS, "objects")
    shape = t.get("shape", None, "str")
    choices = (*meshes.PRIMITIVES, "robot", "mesh")
    if shape not in choices:
        raise LessonError(f"{t.where}: 'shape' must be one of {', '.join(choices)}, got {shape!r}"
                          + (near_miss(shape, choices) if shape else ""))
    mesh = None
    if shape == "mesh":
        file = t.get("file", None, "str")
        if not file:
            raise LessonError(f"{t.where}: shape 'mesh' needs 'file'")
        # ".." made plain, links not followed: an error names the path the scene gives
        # (a dangling link as the link, not as the file it points at).
        mesh = meshes.load_file(Path(os.path.normpath(folder / file)))
    elif shape != "robot":
        defaults, _ = meshes.PRIMITIVES[shape]
        params = []
        for key, default in defaults.items():
            v = t.number(key, np.array(default) if isinstance(default, list) else float(default))
            params.append((key, tuple(float(x) for x in v) if isinstance(default, list) else float(v)))
        try:
            mesh = meshes.primitive(shape, tuple(params))
        except LessonError as e:  # say where: the primitive is built from this table
            raise LessonError(f"{t.where}: {e}") from None
    s = np.broadcast_to(t.number("scale", 1.0), (3,))  # a number or [x, y, z]
    model = (tf.scale(s) @ tf.rotate_euler_deg(t.number("rotation", np.zeros(3)))
             @ tf.translate(t.number("position", np.zeros(3))))
    anim = None
    if "animation" in t.data:
        a = _Table(t.get("animation", None, "table"), f"{t.where}: animation",
                   {"kind", "axis", "speed", "amplitude", "frequency"}, "animation")
        kind = a.get("kind", None, "str")
        if kind not in ANIMATIONS:
            raise LessonError(f"{a.where}: 'kind' must be one of {', '.join(ANIMATIONS)}, got {kind!r}")
        if kind == "dance" and shape != "robot":
            raise LessonError(f"{a.where}: only the robot dances")
        axis = a.number("axis", np.array([0.0, 1.0, 0.0]))
        anim = Animation(kind, axis / np.linalg.norm(axis), a.number("speed", 30.0),
                         a.number("amplitude", 0.2), a.number("frequency", 0.5))
    albedo = t.number("albedo", np.array([0.8, 0.8, 0.8]))
    return Object(t.get("name", f"{shape}{index}", "str"), shape, mesh, model, albedo,
                  t.get("casts_shadows", True, "bool"), anim)


def _light(data, where, index: int, folder: Path) -> Light:
    t = _Table(data, f"{where}: lights[{index}]", LIGHT_KEYS, "lights")
    kind = t.get("type", None, "str")
    if kind not in LIGHT_TYPES:
        raise LessonError(f"{t.where}: 'type' must be one of {', '.join(LIGHT_TYPES)}, got {kind!r}"
                          + (near_miss(kind, LIGHT_TYPES) if kind else ""))
    fields = {"color": t.number("color", np.ones(3)), "intensity": t.number("intensity", 1.0),
              "casts_shadows": t.get("casts_shadows", True, "bool"),
              "name": t.get("name", f"{kind}{index}", "str")}
    cls = LIGHT_CLASSES[kind]
    names = {f.name for f in dataclass_fields(cls)}
    if "position" in names:
        if "position" not in t.data:
            raise LessonError(f"{t.where}: a {kind} light needs 'position'")
        fields["position"] = t.number("position", None)
    if "direction" in names:
        d = t.number("direction", None)
        if d is None and "target" in t.data:
            base = fields.get("position", np.zeros(3))
            d = t.number("target", None) - base
        if d is None:
            raise LessonError(f"{t.where}: a {kind} light needs 'direction' (or 'target')")
        if np.linalg.norm(d) < 1e-9:
            raise LessonError(f"{t.where}: 'direction' must not be zero")
        fields["direction"] = d / np.linalg.norm(d)
    if "up" in names:
        d = fields["direction"]
        fields["width"], fields["height"] = t.number("width", 1.0), t.number("height", 1.0)
        up = t.number("up", np.array([0.0, 0.0, -1.0]) if abs(d[1]) > 0.9 else np.array([0.0, 1.0, 0.0]))
        up = up - np.dot(up, d) * d
        if np.linalg.norm(up) < 1e-6:
            raise LessonError(f"{t.where}: 'up' must not be parallel to 'direction'")
        fields["up"] = up / np.linalg.norm(up)
    if "angle" in names:
        fields["angle"] = t.number("angle", 0.0)
    if "cone" in names:
        fields["cone"] = t.number("cone", 60.0)
    if "map" in names:
        # The map is resolved (and checked) when a step that uses it loads it.
        m = t.get("map", "sky", "str")
        if m not in ENV_BUILTINS and not Path(m).is_absolute() and (folder / m).exists():
            m = str((folder / m).resolve())
        fields["map"] = m
    light = cls(**fields)
    return light


def parse_scene(raw: dict, where: str, folder: Path, name: str) -> Scene:
    top = _Table(raw, where, {"camera", "objects", "lights", "background", "ambient"}, "top")
    objects_raw = raw.get("objects", [])
    lights_raw = raw.get("lights", [])
    if not isinstance(objects_raw, list) or not objects_raw:
        raise LessonError(f"{where}: a scene needs at least one [[objects]] table")
    if not isinstance(lights_raw, list):
        raise LessonError(f"{where}: 'lights' must be an array of tables ([[lights]])")
    scene = Scene(name=name, camera=_camera(raw.get("camera", {}), where),
                  objects=[_object(o, where, folder, i) for i, o in enumerate(objects_raw)],
                  lights=[_light(lt, where, i, folder) for i, lt in enumerate(lights_raw)],
                  background=top.number("background", np.array([0.05, 0.06, 0.08])),
                  ambient=top.number("ambient", 0.12))
    _check_shadow_frusta(scene, where)
    return scene


def _check_shadow_frusta(scene: Scene, where: str) -> None:
    """A light no shadow map can be aimed from (a point light inside the scene, a rect light
    facing away from all of it) is bad input: said now, naming the file, not at the first frame."""
    boxes = scene_boxes(scene)
    camera = _square_view_proj(scene)
    for i, light in enumerate(scene.lights):
        if light.direct:
            try:
                frustum.fit(light, boxes, camera)
            except LessonError as e:
                raise LessonError(f"{where}: lights[{i}]: {e}") from None


def _square_view_proj(scene: Scene) -> np.ndarray:
    """The scene camera's view-projection at an aspect of 1, as the renderer makes it: the fit
    here is then the first frame's, and a light it cannot aim (a spot or rect light aimed away
    from the scene) fails now, naming the file, not at the first frame. Whether a light lights
    anything does not depend on the picture's aspect: with no receiver in view, the fit falls
    back to every box in front of the light."""
    cam, bounds = scene.camera, scene.bounds()
    centre, radius = bounds.mean(0), np.linalg.norm(bounds[1] - bounds[0]) / 2
    dist = np.linalg.norm(centre - cam.position)
    near = max(0.02, dist - radius - 0.1) if dist > radius else 0.02
    view = matrix44.create_look_at(cam.position, cam.target, cam.up)
    return view @ matrix44.create_perspective_projection(cam.fov, 1.0, near, dist + radius + 1.0)


def with_environment(scene: Scene, env: str, sanitize: bool = False) -> Scene:
    """The scene lit by map `env` (`--env`): its environment light's map replaced, or an
    environment light added."""
    old = scene.environment_light()
    lights = [replace(l, map=env, sanitize=sanitize) if l is old else l for l in scene.lights]
    if old is None:
        lights.append(EnvironmentLight(color=np.ones(3), intensity=1.0, map=env, sanitize=sanitize,
                                       name="environment"))
    return replace(scene, lights=lights)


def builtin_names() -> list[str]:
    return sorted(p.stem for p in resources.scenes_dir().glob("*.toml"))


def load_scene(name_or_file: str) -> Scene:
    """A built-in scene by name (`default`, `contact`) or a TOML file."""
    path = Path(name_or_file)
    if path.suffix != ".toml" and not path.exists():
        builtin = resources.scenes_dir() / f"{name_or_file}.toml"
        if not builtin.exists():
            raise LessonError(f"unknown scene '{name_or_file}'{near_miss(name_or_file, builtin_names())}; "
                              f"built-in scenes: {', '.join(builtin_names())}, or give a .toml file")
        path = builtin
    raw = load_toml(path, empty="is empty (0 bytes); a scene needs at least one [[objects]] table")
    return parse_scene(raw, resources.display_path(path), path.resolve().parent, path.stem)
