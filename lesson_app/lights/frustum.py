"""A light's shadow frustum, fitted to the receivers the camera sees and the casters between
them and the light (lights/volumes.py says why not to the scene's bounding box).

Depth convention (docs/lecture.md, slide 2.3.1): linear distance to the light along its axis,
normalised to [0, 1] between the frustum's near and far planes: d = (-z_view - near)/(far - near).
Plane depth rather than radial distance: it is linear across a triangle, so a depth map stores it
exactly, and the filter-size step's similar triangles are taken along the same axis (PCSS)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pyrr import matrix44

from lesson_app.errors import LessonError
from lesson_app.lights.volumes import Box, bounds_of, box_corners, clip_box, clip_planes, frustum_corners
from lesson_app.scene import transforms as tf

_MARGIN = 1.04  # room so the silhouette, and a kernel reaching past it, stays off the map's edge


@dataclass
class LightFrustum:
    view: np.ndarray
    proj: np.ndarray
    near: float
    far: float
    ortho: bool
    eye: np.ndarray
    axis: np.ndarray  # unit, from the light into the scene
    # The near plane's window in world units (x, y): its half extent and its centre's offset
    # from the axis (off-centre when the receivers lie to one side); ortho -> the box.
    half_extent: tuple[float, float]
    centre: tuple[float, float] = (0.0, 0.0)

    @property
    def view_proj(self) -> np.ndarray:
        return self.view @ self.proj

    def depth(self, points: np.ndarray) -> np.ndarray:
        """Normalised linear depth of world points (N, 3), as the shaders compute it."""
        z = -tf.apply(points, self.view)[:, 2]
        return (z - self.near) / (self.far - self.near)

    def uv(self, points: np.ndarray) -> np.ndarray:
        """Shadow-map coordinates in [0, 1]^2 of world points (N, 3)."""
        return tf.apply(points, self.view_proj)[:, :2] * 0.5 + 0.5

    def uniforms(self, prefix: str = "u_light") -> dict:
        return {f"{prefix}_view": self.view, f"{prefix}_proj": self.proj,
                f"{prefix}_near": self.near, f"{prefix}_far": self.far,
                f"{prefix}_ortho": int(self.ortho), f"{prefix}_half_extent": tuple(self.half_extent)}

    def texel_world(self, points: np.ndarray, resolution: int) -> np.ndarray:
        """World size of one shadow-map texel at each point (as glsl/common/light_pass.glsl)."""
        z = -tf.apply(points, self.view)[:, 2]
        half = max(self.half_extent) * (1.0 if self.ortho else z / self.near)
        return 2.0 * half / resolution * np.ones(len(points))


MAX_SLOPE = 1.73  # tan 60 degrees: at most a 120-degree field of view, even for a light
# touching the geometry it lights (beyond that a perspective map has no texels left to spend)


def _up_for(axis: np.ndarray) -> np.ndarray:
    return np.array([0.0, 0.0, 1.0]) if abs(axis[1]) > 0.95 else np.array([0.0, 1.0, 0.0])


def _pad_range(near: float, far: float, min_near: float) -> tuple[float, float]:
    """A little room before the nearest and after the farthest point (depth-map precision at
    the ends); the near plane stays at the nearest caster, where the filter-size step's search
    region is narrowest: CSM's receivers may be moved past 0 by their offset
    (glsl/common/csm.glsl), so a receiver at d = 0 does not shadow itself."""
    far = max(far, near + 1e-3)
    pad = 0.005 * (far - near)
    return max(near - min(pad, 0.05 * near), min_near), far + 0.03 * (far - near)


def _square_window(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The window [lo, hi] (x, y) widened by a margin (the silhouette off the map's edge, a
    kernel's reach), then its narrower side to the wider one's length: square texels, so that a
    k x k kernel covers the same world extent both ways."""
    size = (hi - lo).max() * _MARGIN + 1e-6
    centre = (lo + hi) / 2
    return centre - size / 2, centre + size / 2


# A map that follows the camera is refitted at every move, and its texels land elsewhere on the
# surfaces: filtered and binary tests alike give another V there, and the shadows swim. So the
# window is quantised the way shadow-map engines keep their cascades still: its size rounded up
# to a step of 2^(1/8) (a texel up to 9 % wider), its corner snapped to a 64th of that size (a
# whole number of texels for every map size, a power of two from 64), its depth range rounded
# out to steps of 2^(1/32). A small move of the camera then changes none of them and keeps every
# texel where it was, and a move across a step changes all of them at once.
SIZE_STEPS = 8  # per octave of the window's size
CORNER_STEPS = 64  # per window size: the smallest map's texel, 64 to a side
RANGE_STEPS = 32  # per octave of the near and far planes


def _stable_window(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A square window [lo, hi] widened to the next size step, cornered on its size's grid, still
    covering the given one."""
    need = float((hi - lo).max())
    size = 2.0 ** (math.ceil(math.log2(need) * SIZE_STEPS) / SIZE_STEPS)
    grid = size / CORNER_STEPS
    if size - need < grid:  # room for the corner's snap (at most one grid step)
        size = 2.0 ** ((math.ceil(math.log2(need) * SIZE_STEPS) + 1) / SIZE_STEPS)
        grid = size / CORNER_STEPS
    centre = (lo + hi) / 2
    corner = np.floor((centre - size / 2) / grid + 0.5) * grid
    corner = np.minimum(corner, np.floor(lo / grid) * grid)
    corner = np.maximum(corner, np.ceil(hi / grid) * grid - size)
    return corner, corner + size


def _stable_range(near: float, far: float) -> tuple[float, float]:
    """The depth range rounded outwards to steps of 2^(1/RANGE_STEPS)."""
    near = 2.0 ** (math.floor(math.log2(near) * RANGE_STEPS) / RANGE_STEPS)
    far = 2.0 ** (math.ceil(math.log2(far) * RANGE_STEPS) / RANGE_STEPS)
    return near, far


def _view_plane(view: np.ndarray, plane_view) -> np.ndarray:
    """A plane given in the light's view space (n . p + d >= 0), in world space: row vectors
    map p_view = p_world @ view, so the world plane is view @ plane."""
    return view @ np.asarray(plane_view, dtype=np.float64)


def _relevant(boxes: list[Box], view: np.ndarray, planes: list, camera) -> tuple[np.ndarray, list]:
    """The receivers the camera sees inside the light's half-space `planes` (view-space points),
    and the shadow casters as boxes; with no camera, or nothing visible, every box counts as
    seen."""
    world = np.array([_view_plane(view, p) for p in planes]).reshape(-1, 4)
    recv = np.zeros((0, 3))
    if camera is not None:
        cam = np.vstack([clip_planes(camera), world])
        recv = np.concatenate([clip_box(b.corners, cam, frustum_corners(camera)) for b in boxes])
    if len(recv) == 0:
        recv = np.concatenate([clip_box(b.corners, world) for b in boxes])
    if len(recv) == 0:
        raise LessonError("a light faces away from the whole scene")
    return tf.apply(recv, view), [b for b in boxes if b.casts_shadows]


def _caster_depths(casters: list[Box], view: np.ndarray, planes: list) -> np.ndarray:
    """View-space depths (-z) of the casters' parts inside the planes: the casters that can
    stand between the light and a visible receiver."""
    world = np.array([_view_plane(view, p) for p in planes])
    pts = [clip_box(b.corners, world) for b in casters]
    pts = np.concatenate(pts) if pts else np.zeros((0, 3))
    return -tf.apply(pts, view)[:, 2] if len(pts) else np.zeros(0)


def fit_directional(direction: np.ndarray, boxes: list[Box], camera=None) -> LightFrustum:
    """An orthographic box along the light: its window fitted to the visible receivers, its
    near plane at the nearest caster over them, its far plane at the farthest of them."""
    axis = direction / np.linalg.norm(direction)
    bounds = bounds_of(boxes)
    centre = bounds.mean(0)
    radius = np.linalg.norm(bounds[1] - bounds[0]) / 2
    eye = centre - axis * (radius * 2 + 1.0)  # behind everything: depths are all positive
    view = matrix44.create_look_at(eye, centre, _up_for(axis))
    recv, casters = _relevant(boxes, view, [], camera)
    lo, hi = _stable_window(*_square_window(recv[:, :2].min(0), recv[:, :2].max(0)))
    far_z = (-recv[:, 2]).max()
    prism = [(1, 0, 0, -lo[0]), (-1, 0, 0, hi[0]), (0, 1, 0, -lo[1]), (0, -1, 0, hi[1]),
             (0, 0, 1, far_z)]  # x >= lo, x <= hi, y likewise, -z <= far_z
    depths = np.concatenate([-recv[:, 2], _caster_depths(casters, view, prism)])
    near, far = _stable_range(*_pad_range(depths.min(), far_z, 1e-3))
    proj = matrix44.create_orthogonal_projection(lo[0], hi[0], lo[1], hi[1], near, far)
    half = (hi - lo) / 2
    return LightFrustum(view, proj, near, far, True, eye, axis, (half[0], half[1]),
                        tuple((lo + hi) / 2))


def fit_perspective(position: np.ndarray, axis: np.ndarray, boxes: list[Box], camera=None,
                    up: np.ndarray | None = None, max_slope: float = MAX_SLOPE) -> LightFrustum:
    """A perspective frustum from `position`, looking along `axis` (its depth axis: a rect
    light's depths are distances from its plane, as the filter-size step's similar triangles
    need), with an off-centre window fitted to the visible receivers in front of the light,
    the near plane at the nearest caster between the light and them."""
    axis = axis / np.linalg.norm(axis)
    position = np.asarray(position, float)
    view = matrix44.create_look_at(position, position + axis, _up_for(axis) if up is None else up)
    every = np.concatenate([b.corners for b in boxes])
    scale = max(np.abs(-tf.apply(every, view)[:, 2]).max(), 1e-2)
    eps = max(1e-3 * scale, 1e-3)  # the light's own plane: nothing behind it is lit
    recv, casters = _relevant(boxes, view, [(0, 0, -1, -eps)], camera)
    slopes = np.clip(recv[:, :2] / -recv[:, 2:3], -max_slope, max_slope)
    lo, hi = _stable_window(*_square_window(slopes.min(0), slopes.max(0)))
    lo, hi = np.maximum(lo, -max_slope), np.minimum(hi, max_slope)
    # The pyramid over the window: x >= lo (-z), x <= hi (-z), y likewise, -z >= eps. The depth
    # range is that of the receivers inside it (not of those the window leaves out, beside a
    # light that touches them), and of the casters between them and the light.
    pyramid = [(1, 0, lo[0], 0), (-1, 0, -hi[0], 0), (0, 1, lo[1], 0), (0, -1, -hi[1], 0),
               (0, 0, -1, -eps)]
    z = -_relevant(boxes, view, pyramid, camera)[0][:, 2]
    far_z = z.max()
    depths = np.concatenate([z, _caster_depths(casters, view, pyramid + [(0, 0, 1, far_z)])])
    near, far = _stable_range(*_pad_range(depths.min(), far_z, eps))
    proj = matrix44.create_perspective_projection_from_bounds(lo[0] * near, hi[0] * near,
                                                              lo[1] * near, hi[1] * near, near, far)
    half = (hi - lo) / 2 * near
    return LightFrustum(view, proj, near, far, False, position, axis, (half[0], half[1]),
                        tuple((lo + hi) / 2 * near))


def fit(light, boxes, camera: np.ndarray | None = None) -> LightFrustum:
    """The light's shadow frustum, fitted to what matters (lights/volumes.py): the receivers
    the camera (a view-projection matrix) sees, and the casters between them and the light.
    `boxes` is the scene as volumes.scene_boxes gives it, or its bounds (2, 3). How it is aimed
    is the light's own (lights/types.py): from its position or from infinity, along which axis."""
    if isinstance(boxes, np.ndarray):
        boxes = [Box(box_corners(boxes), True)]
    return light.fit(boxes, camera)


def casters_in_frustum(instances, frustum) -> list:
    """The shadow casters whose world bounding box meets the light's frustum (clip-space test
    on the box's corners: culled when all eight lie beyond one clip plane)."""
    out = []
    vp = frustum.view_proj
    for obj, mesh, world in instances:
        if not obj.casts_shadows:
            continue
        b = mesh.bounds
        corners = np.array([[x, y, z, 1.0] for x in b[:, 0] for y in b[:, 1] for z in b[:, 2]])
        c = corners @ world @ vp
        w = c[:, 3:4]
        outside = (c[:, :3] < -np.abs(w)).all(0) | (c[:, :3] > np.abs(w)).all(0)
        if not outside.any():
            out.append((obj, mesh, world))
    return out
