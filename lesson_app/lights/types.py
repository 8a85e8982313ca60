"""The light model, one class per type. Each holds what differs between types, so that no other
module asks a light what type it is: its extent (and so whether its shadows are hard, and what
`light_size` scales), its radiance, the shadow frustum aimed from it (lights/frustum.py), the
uniforms the light pass shades with (glsl/common/light_pass.glsl), and the points or directions
a ray-cast reference traces towards it (reference/raycast.py).

A new type (an IES-profiled spot, a sphere light) is one class here and one branch in the
shader's `light_kind` switch."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from lesson_app.errors import LessonError
from lesson_app.lights import frustum
from lesson_app.lights.volumes import bounds_of

# u_light_kind in glsl/common/light_pass.glsl
KIND_DIRECTIONAL, KIND_SPOT, KIND_POINT, KIND_RECT = 0, 1, 2, 3


def _luminance(rgb) -> float:
    return float(np.dot(rgb, (0.2126, 0.7152, 0.0722)))


def _stratified_square(count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A jittered sqrt(N) x sqrt(N) grid over [0, 1)^2."""
    side = max(1, int(round(math.sqrt(count))))
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(side), np.arange(side), indexing="ij")
    return (i.ravel() + rng.random(side * side)) / side, (j.ravel() + rng.random(side * side)) / side


def cap_directions(axis: np.ndarray, half_angle: float, count: int, seed: int = 0) -> np.ndarray:
    """Unit directions spread uniformly (by solid angle) over the cap of `half_angle` around
    `axis`: stratified in (cos theta, phi) on a sqrt(N) x sqrt(N) jittered grid."""
    u, v = _stratified_square(count, seed)
    cos_t = 1 - u * (1 - math.cos(half_angle))
    sin_t = np.sqrt(np.maximum(1 - cos_t ** 2, 0))
    phi = 2 * math.pi * v
    axis = axis / np.linalg.norm(axis)
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    b1 = np.cross(axis, helper)
    b1 /= np.linalg.norm(b1)
    b2 = np.cross(axis, b1)
    return (np.outer(sin_t * np.cos(phi), b1) + np.outer(sin_t * np.sin(phi), b2) + np.outer(cos_t, axis))


@dataclass(kw_only=True)
class Light:
    color: np.ndarray
    intensity: float
    casts_shadows: bool = True
    name: str = "light"

    type: ClassVar[str] = ""  # the scene file's `type = "..."`
    # Whether the `light_size` knob scales it (a light with an extent, in the area-light steps).
    sizable: ClassVar[bool] = False
    # Whether it lights the scene directly (an environment light is split into lights first).
    direct: ClassVar[bool] = True

    @property
    def radiance(self) -> np.ndarray:
        """Point-like lights: intensity times colour."""
        return self.color * self.intensity

    @property
    def hard(self) -> bool:
        """A light of no extent casts hard shadows: the exact binary test is all it needs."""
        return True

    def scaled(self, size: float) -> "Light":
        """The same light with its extent multiplied by `size` (0: a point at its centre)."""
        return self

    def fit(self, boxes, camera) -> frustum.LightFrustum:
        raise LessonError(f"light '{self.name}': no shadow frustum for type '{self.type}'")

    def uniforms(self, fr) -> dict:
        """What glsl/common/light_pass.glsl reads of this light; `fr` its shadow frustum."""
        radiance = self.radiance
        return {"u_light_kind": self.kind, "u_light_axis": tuple(fr.axis), "u_light_position": tuple(fr.eye),
                "u_light_radiance": tuple(radiance), "u_light_cos_cone": math.cos(math.radians(30.0)),
                "u_light_angle": 0.0, "u_light_half_size": (0.0, 0.0),
                "u_light_right": (1.0, 0.0, 0.0), "u_light_up": (0.0, 1.0, 0.0),
                "u_light_weight": _luminance(radiance) or 1.0}

    def distant_cap(self) -> tuple[np.ndarray, float] | None:
        """A light at infinity as the cap of directions it fills: (unit direction towards it,
        sin^2 of its half angle); None for a light at a position."""
        return None

    def ray_targets(self, count: int, seed: int = 0) -> np.ndarray | None:
        """Points on the light a shadow ray ends at (stratified over an extent); None for a
        light at infinity, which is traced by direction (ray_directions)."""
        return None

    def ray_directions(self, count: int, seed: int = 0) -> np.ndarray:
        """Directions towards a light at infinity, uniform over its solid angle."""
        raise NotImplementedError(f"{self.type} lights are traced to points")


@dataclass(kw_only=True)
class DirectionalLight(Light):
    direction: np.ndarray  # unit, the way the light travels
    angle: float = 0.0  # angular diameter, degrees (0: a point at infinity)

    type: ClassVar[str] = "directional"
    kind: ClassVar[int] = KIND_DIRECTIONAL
    sizable: ClassVar[bool] = True

    @property
    def hard(self) -> bool:
        return self.angle <= 0.0

    def scaled(self, size: float) -> "DirectionalLight":
        return replace(self, angle=self.angle * size)

    def fit(self, boxes, camera):
        return frustum.fit_directional(self.direction, boxes, camera)

    def uniforms(self, fr) -> dict:
        # A disc at infinity: half its angle's tangent is its half size on a plane at distance 1.
        return {**super().uniforms(fr), "u_light_axis": tuple(self.direction),
                "u_light_angle": math.radians(self.angle),
                "u_light_half_size": (math.tan(math.radians(self.angle) / 2),) * 2}

    def distant_cap(self) -> tuple[np.ndarray, float]:
        towards = -np.asarray(self.direction, dtype=np.float64)
        return towards / np.linalg.norm(towards), math.sin(math.radians(self.angle) / 2) ** 2

    def ray_directions(self, count: int, seed: int = 0) -> np.ndarray:
        if self.hard:
            return -np.asarray(self.direction, dtype=np.float64)[None]
        return cap_directions(-self.direction, math.radians(self.angle) / 2, count, seed)


@dataclass(kw_only=True)
class SpotLight(Light):
    position: np.ndarray
    direction: np.ndarray  # unit, the cone's axis
    cone: float = 60.0  # full cone angle, degrees

    type: ClassVar[str] = "spot"
    kind: ClassVar[int] = KIND_SPOT

    def fit(self, boxes, camera):
        return frustum.fit_perspective(self.position, self.direction, boxes, camera,
                                       max_slope=min(math.tan(math.radians(self.cone / 2)), frustum.MAX_SLOPE))

    def uniforms(self, fr) -> dict:
        return {**super().uniforms(fr), "u_light_axis": tuple(self.direction),
                "u_light_position": tuple(self.position),
                "u_light_cos_cone": math.cos(math.radians(self.cone / 2))}

    def ray_targets(self, count: int, seed: int = 0) -> np.ndarray:
        return np.asarray(self.position, dtype=np.float64)[None]


@dataclass(kw_only=True)
class PointLight(Light):
    position: np.ndarray

    type: ClassVar[str] = "point"
    kind: ClassVar[int] = KIND_POINT

    def fit(self, boxes, camera):
        # One perspective map aimed at the scene: a point light outside the scene lights it
        # from one side only.
        bounds = bounds_of(boxes)
        centre = bounds.mean(0)
        radius = np.linalg.norm(bounds[1] - bounds[0]) / 2
        to_centre = centre - self.position
        if np.linalg.norm(to_centre) <= radius * 1.01:
            raise LessonError(f"light '{self.name}': a point light inside the scene's bounds "
                              "needs an omnidirectional shadow map; place it outside the scene "
                              "or use a spot light")
        return frustum.fit_perspective(self.position, to_centre, boxes, camera)

    def uniforms(self, fr) -> dict:
        return {**super().uniforms(fr), "u_light_position": tuple(self.position)}

    def ray_targets(self, count: int, seed: int = 0) -> np.ndarray:
        return np.asarray(self.position, dtype=np.float64)[None]


@dataclass(kw_only=True)
class RectLight(Light):
    """A one-sided rectangle facing `direction`; `up` fixes its rotation about that axis. Its
    `intensity` is its radiance."""

    position: np.ndarray  # the centre
    direction: np.ndarray  # unit, its normal, the way it emits
    up: np.ndarray  # unit, in its plane
    width: float = 1.0  # extent along `right`, metres
    height: float = 1.0  # extent along `up`
    emit_area: float | None = None  # the declared area, kept when the extent is scaled

    type: ClassVar[str] = "rect"
    kind: ClassVar[int] = KIND_RECT
    sizable: ClassVar[bool] = True

    @property
    def right(self) -> np.ndarray:
        return np.cross(self.direction, self.up)

    @property
    def radiance(self) -> np.ndarray:
        """Its intensity towards its axis: radiance times its declared area (a light scaled by
        `light_size` keeps its power: only its shadows change)."""
        area = self.emit_area if self.emit_area is not None else self.width * self.height
        return self.color * self.intensity * area

    @property
    def hard(self) -> bool:
        return self.width * self.height <= 0.0

    def scaled(self, size: float) -> "RectLight":
        area = self.emit_area if self.emit_area is not None else self.width * self.height
        return replace(self, width=self.width * size, height=self.height * size, emit_area=area)

    def fit(self, boxes, camera):
        # Rendered from the rectangle's centre, aligned with its edges, looking along its
        # normal (the light is one-sided).
        return frustum.fit_perspective(self.position, self.direction, boxes, camera, up=self.up)

    def uniforms(self, fr) -> dict:
        return {**super().uniforms(fr), "u_light_axis": tuple(self.direction),
                "u_light_position": tuple(self.position),
                "u_light_half_size": (self.width / 2, self.height / 2),
                "u_light_right": tuple(self.right), "u_light_up": tuple(self.up)}

    def ray_targets(self, count: int, seed: int = 0) -> np.ndarray:
        """A jittered sqrt(N) x sqrt(N) grid over the rectangle (stratified); its centre when
        it has no extent."""
        if self.hard:
            return np.asarray(self.position, dtype=np.float64)[None]
        u, v = _stratified_square(count, seed)
        u, v = u - 0.5, v - 0.5
        return (self.position + np.outer(u * self.width, self.right) + np.outer(v * self.height, self.up))


@dataclass(kw_only=True)
class EnvironmentLight(Light):
    """Light from every direction, from a map: the environment steps split it into area lights
    (lights/environment/split.py, lights/environment/lighting.py); it is never shaded as it is."""

    map: str = "sky"  # a built-in map's name or an EXR file
    sanitize: bool = False  # NaN/Inf texels become 0 (with a warning), not an error

    type: ClassVar[str] = "environment"
    direct: ClassVar[bool] = False


LIGHT_CLASSES = {c.type: c for c in (DirectionalLight, SpotLight, PointLight, RectLight, EnvironmentLight)}
LIGHT_TYPES = tuple(LIGHT_CLASSES)
