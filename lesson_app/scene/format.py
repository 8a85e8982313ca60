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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lesson_app import resources
from lesson_app.errors import LessonError, near_miss
from lesson_app.scene import meshes, robot
from lesson_app.scene import transforms as tf
from lesson_app.tomlio import load_toml

LIGHT_TYPES = ("directional", "spot", "point", "rect", "environment")
# Every number in a scene file: far beyond what a classroom scene needs, and far enough inside
# float32's range (3e38) that products of a few of them on the GPU stay finite.
LIMIT = 1e6
ANIMATIONS = ("spin", "bob", "dance")


class _Table:
    """Typed access to one TOML table, with errors that say where."""

    def __init__(self, data, where: str, allowed: set[str]):
        if not isinstance(data, dict):
            raise LessonError(f"{where}: expected a table, got {type(data).__name__}")
        self.data, self.where = data, where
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
                ok = isinstance(value, list) and len(value) == n and all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)
                if not ok:
                    raise TypeError(f"a list of {n} numbers")
                arr = np.array(value, dtype=np.float64)
                if not (np.abs(arr) <= LIMIT).all():
                    raise TypeError(f"a list of {n} numbers in [-1e6, 1e6]")
                return arr
            if kind == "float":
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not abs(value) <= LIMIT:
                    raise TypeError("a number in [-1e6, 1e6]")
                return float(value)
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

    def positive(self, key, default):
        v = self.get(key, default, "float")
        if not v > 0:
            raise LessonError(f"{self.where}: '{key}' must be > 0, got {v}")
        return v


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
class Light:
    type: str
    color: np.ndarray
    intensity: float
    casts_shadows: bool
    direction: np.ndarray | None = None  # unit, the way the light travels
    position: np.ndarray | None = None
    cone: float = 60.0  # spot: full cone angle, degrees
    name: str = "light"
    width: float = 0.0  # rect: extent along `right`, metres
    height: float = 0.0  # rect: extent along `up`
    up: np.ndarray | None = None  # rect: unit, in the light's plane
    emit_area: float | None = None  # rect: the declared area, kept when the extent is scaled
    angle: float = 0.0  # directional: angular diameter, degrees (0: a point at infinity)
    map: str | None = None  # environment: a built-in map's name or an EXR file
    sanitize: bool = False  # environment: NaN/Inf texels become 0 (with a warning), not an error

    @property
    def radiance(self) -> np.ndarray:
        """Point-like lights: intensity times colour. A rect light's `intensity` is its
        radiance; this is its intensity towards its axis, radiance times its declared area (a
        light scaled by `light_size` keeps its power: only its shadows change)."""
        area = (self.emit_area if self.emit_area is not None else self.width * self.height) \
            if self.type == "rect" else 1.0
        return self.color * self.intensity * area

    @property
    def right(self) -> np.ndarray | None:
        return None if self.up is None else np.cross(self.direction, self.up)

    @property
    def hard(self) -> bool:
        """A light of no extent casts hard shadows: the exact binary test is all it needs."""
        if self.type == "rect":
            return self.width * self.height <= 0.0
        if self.type == "directional":
            return self.angle <= 0.0
        return True

    def scaled(self, size: float) -> "Light":
        """The same light with its extent multiplied by `size` (0: a point at its centre)."""
        from dataclasses import replace

        area = self.emit_area if self.emit_area is not None else self.width * self.height
        return replace(self, width=self.width * size, height=self.height * size, emit_area=area,
                       angle=self.angle * size)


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
        to it stays still while the robot dances (no shimmering shadow edges)."""
        times = np.linspace(0.0, 4.0, 17)
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for o in self.objects:
            for t in (times if o.animated else [0.0]):
                for mesh, world in o.instances(float(t)):
                    corners = np.array([[x, y, z] for x in mesh.bounds[:, 0]
                                        for y in mesh.bounds[:, 1] for z in mesh.bounds[:, 2]])
                    p = tf.apply(corners, world)
                    lo, hi = np.minimum(lo, p.min(0)), np.maximum(hi, p.max(0))
        return np.array([lo, hi])

    @property
    def animated(self) -> bool:
        return any(o.animated for o in self.objects)


_OBJECT_KEYS = {"name", "shape", "file", "position", "rotation", "scale", "albedo",
                "casts_shadows", "animation"} | {k for d, _ in meshes.PRIMITIVES.values() for k in d}
_LIGHT_KEYS = {"name", "type", "color", "intensity", "casts_shadows", "direction", "position",
               "target", "cone", "width", "height", "up", "angle", "map"}


def _camera(data, where) -> Camera:
    t = _Table(data, f"{where}: [camera]", {"position", "target", "up", "fov"})
    cam = Camera(t.get("position", np.array([6.0, 4.0, 7.0]), "vec3"),
                 t.get("target", np.zeros(3), "vec3"), t.get("up", np.array([0.0, 1.0, 0.0]), "vec3"),
                 t.get("fov", 40.0, "float"))
    if not 1.0 <= cam.fov <= 170.0:
        raise LessonError(f"{where}: [camera]: 'fov' must be in [1, 170] degrees, got {cam.fov}")
    if np.linalg.norm(cam.target - cam.position) < 1e-9:
        raise LessonError(f"{where}: [camera]: 'position' and 'target' coincide")
    view = (cam.target - cam.position) / np.linalg.norm(cam.target - cam.position)
    if np.linalg.norm(np.cross(view, cam.up)) < 1e-6 * max(np.linalg.norm(cam.up), 1e-300):
        # else the view matrix is NaN and the picture silently empty
        raise LessonError(f"{where}: [camera]: 'up' must not be zero or along the line of sight")
    return cam


def _object(data, where, folder: Path, index: int) -> Object:
    t = _Table(data, f"{where}: objects[{index}]", _OBJECT_KEYS)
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
        mesh = meshes.load_file((folder / file).resolve())
    elif shape != "robot":
        defaults, _ = meshes.PRIMITIVES[shape]
        params = []
        for key, default in defaults.items():
            if isinstance(default, list):
                v = t.get(key, np.array(default), f"vec{len(default)}")
                if (v <= 0).any():
                    raise LessonError(f"{t.where}: '{key}' must be > 0")
                params.append((key, tuple(float(x) for x in v)))
            else:
                params.append((key, t.positive(key, default)))
        try:
            mesh = meshes.primitive(shape, tuple(params))
        except LessonError as e:  # say where: the primitive is built from this table
            raise LessonError(f"{t.where}: {e}") from None
    uniform_scale = not isinstance(t.data.get("scale", 1.0), list)  # a number or [x, y, z]
    s = np.broadcast_to(t.get("scale", 1.0, "float") if uniform_scale else t.get("scale", None, "vec3"), (3,))
    if (np.abs(s) < 1e-9).any():
        raise LessonError(f"{t.where}: 'scale' must not be 0")
    model = (tf.scale(s) @ tf.rotate_euler_deg(t.get("rotation", np.zeros(3), "vec3"))
             @ tf.translate(t.get("position", np.zeros(3), "vec3")))
    anim = None
    if "animation" in t.data:
        a = _Table(t.get("animation", None, "table"), f"{t.where}: animation",
                   {"kind", "axis", "speed", "amplitude", "frequency"})
        kind = a.get("kind", None, "str")
        if kind not in ANIMATIONS:
            raise LessonError(f"{a.where}: 'kind' must be one of {', '.join(ANIMATIONS)}, got {kind!r}")
        if kind == "dance" and shape != "robot":
            raise LessonError(f"{a.where}: only the robot dances")
        axis = a.get("axis", np.array([0.0, 1.0, 0.0]), "vec3")
        if np.linalg.norm(axis) < 1e-9:
            raise LessonError(f"{a.where}: 'axis' must not be zero")
        anim = Animation(kind, axis / np.linalg.norm(axis), a.get("speed", 30.0, "float"),
                         a.get("amplitude", 0.2, "float"), a.get("frequency", 0.5, "float"))
    albedo = t.get("albedo", np.array([0.8, 0.8, 0.8]), "vec3")
    if (albedo < 0).any() or (albedo > 1).any():
        raise LessonError(f"{t.where}: 'albedo' must be in [0, 1]")
    return Object(t.get("name", f"{shape}{index}", "str"), shape, mesh, model, albedo,
                  t.get("casts_shadows", True, "bool"), anim)


def _env_builtins():
    from lesson_app.lights.envmap import BUILTINS

    return BUILTINS


def _light(data, where, index: int, folder: Path) -> Light:
    t = _Table(data, f"{where}: lights[{index}]", _LIGHT_KEYS)
    kind = t.get("type", None, "str")
    if kind not in LIGHT_TYPES:
        raise LessonError(f"{t.where}: 'type' must be one of {', '.join(LIGHT_TYPES)}, got {kind!r}"
                          + (near_miss(kind, LIGHT_TYPES) if kind else ""))
    light = Light(kind, t.get("color", np.ones(3), "vec3"), t.get("intensity", 1.0, "float"),
                  t.get("casts_shadows", True, "bool"), name=t.get("name", f"{kind}{index}", "str"))
    if (light.color < 0).any() or light.intensity < 0:
        raise LessonError(f"{t.where}: 'color' and 'intensity' must not be negative")
    if kind in ("spot", "point", "rect"):
        if "position" not in t.data:
            raise LessonError(f"{t.where}: a {kind} light needs 'position'")
        light.position = t.get("position", None, "vec3")
    if kind in ("directional", "spot", "rect"):
        d = t.get("direction", None, "vec3")
        if d is None and "target" in t.data:
            base = light.position if light.position is not None else np.zeros(3)
            d = t.get("target", None, "vec3") - base
        if d is None:
            raise LessonError(f"{t.where}: a {kind} light needs 'direction' (or 'target')")
        if np.linalg.norm(d) < 1e-9:
            raise LessonError(f"{t.where}: 'direction' must not be zero")
        light.direction = d / np.linalg.norm(d)
    if kind == "rect":
        # A one-sided rectangle facing `direction`; `up` fixes its rotation about that axis.
        light.width, light.height = t.get("width", 1.0, "float"), t.get("height", 1.0, "float")
        if light.width < 0 or light.height < 0:
            raise LessonError(f"{t.where}: 'width' and 'height' must not be negative")
        up = t.get("up", np.array([0.0, 0.0, -1.0]) if abs(light.direction[1]) > 0.9
                   else np.array([0.0, 1.0, 0.0]), "vec3")
        up = up - np.dot(up, light.direction) * light.direction
        if np.linalg.norm(up) < 1e-6:
            raise LessonError(f"{t.where}: 'up' must not be parallel to 'direction'")
        light.up = up / np.linalg.norm(up)
    if kind == "directional":
        light.angle = t.get("angle", 0.0, "float")
        if not 0.0 <= light.angle <= 90.0:
            raise LessonError(f"{t.where}: 'angle' (angular diameter) must be in [0, 90] degrees")
    if kind == "environment":
        # The map is resolved (and checked) when a step that uses it loads it.
        light.map = t.get("map", "sky", "str")
        if light.map not in _env_builtins() and not Path(light.map).is_absolute():
            light.map = str((folder / light.map).resolve()) if (folder / light.map).exists() else light.map
    if kind == "spot":
        light.cone = t.get("cone", 60.0, "float")
        if not 1.0 <= light.cone <= 160.0:
            raise LessonError(f"{t.where}: 'cone' must be in [1, 160] degrees")
    return light


def parse_scene(raw: dict, where: str, folder: Path, name: str) -> Scene:
    top = _Table(raw, where, {"camera", "objects", "lights", "background", "ambient"})
    objects_raw = raw.get("objects", [])
    lights_raw = raw.get("lights", [])
    if not isinstance(objects_raw, list) or not objects_raw:
        raise LessonError(f"{where}: a scene needs at least one [[objects]] table")
    if not isinstance(lights_raw, list):
        raise LessonError(f"{where}: 'lights' must be an array of tables ([[lights]])")
    scene = Scene(name=name, camera=_camera(raw.get("camera", {}), where),
                  objects=[_object(o, where, folder, i) for i, o in enumerate(objects_raw)],
                  lights=[_light(lt, where, i, folder) for i, lt in enumerate(lights_raw)],
                  background=top.get("background", np.array([0.05, 0.06, 0.08]), "vec3"),
                  ambient=top.get("ambient", 0.12, "float"))
    _check_shadow_frusta(scene, where)
    return scene


def _check_shadow_frusta(scene: Scene, where: str) -> None:
    """A light no shadow map can be aimed from (a point light inside the scene, a rect light
    facing away from all of it) is bad input: said now, naming the file, not at the first frame."""
    from lesson_app.lights import frustum
    from lesson_app.lights.volumes import scene_boxes

    boxes = scene_boxes(scene)
    for i, light in enumerate(scene.lights):
        if light.type != "environment":
            try:
                frustum.fit(light, boxes)
            except LessonError as e:
                raise LessonError(f"{where}: lights[{i}]: {e}") from None


def with_environment(scene: Scene, env: str, sanitize: bool = False) -> Scene:
    """The scene lit by map `env` (`--env`): its environment light's map replaced, or an
    environment light added."""
    from dataclasses import replace

    lights = [replace(l, map=env, sanitize=sanitize) if l.type == "environment" else l for l in scene.lights]
    if not any(l.type == "environment" for l in lights):
        lights.append(Light(type="environment", color=np.ones(3), intensity=1.0, casts_shadows=True,
                            map=env, sanitize=sanitize, name="environment"))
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
    raw = load_toml(path)
    return parse_scene(raw, resources.display_path(path), path.resolve().parent, path.stem)
