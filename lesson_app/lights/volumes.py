"""What a shadow frustum is fitted to: the scene as convex boxes (each object's oriented box, or
the box an animated object sweeps), clipped by planes to the part that matters.

A light's map must hold the receivers the camera sees and the casters between them and the
light, and nothing else: a map fitted to the corners of the scene's bounding box spends its
texels and its depth range on empty space. Under a light 0.5 m above a blocker and 10 m above a
16 m ground, the box's corners at the blocker's height need a 170-degree field of view; the
ground then gets 7 % of the map's width and the near plane sits at the light, so the blocker
search of the filter-size step spans the whole map."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lesson_app.scene import transforms as tf

# The six faces of a box whose corner i has x, y, z = bits 2, 1, 0 of i, each a cycle of corners.
_FACES = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))


def box_corners(bounds: np.ndarray, world: np.ndarray | None = None) -> np.ndarray:
    """The 8 corners of an axis-aligned box (2, 3), optionally carried by a world matrix."""
    c = np.array([[x, y, z] for x in bounds[:, 0] for y in bounds[:, 1] for z in bounds[:, 2]])
    return c if world is None else tf.apply(c, world)


@dataclass(frozen=True)
class Box:
    corners: np.ndarray  # (8, 3) world, in box_corners' order: an oriented (or swept) box
    casts_shadows: bool


def scene_boxes(scene, times=np.linspace(0.0, 4.0, 17)) -> list[Box]:
    """A box per part of each still object (its mesh's bounds under its world matrix: a tilted
    plane stays thin), and one world box per animated object over its whole animation, so that
    a frustum fitted to them stays still while the object moves (no shimmering edges), as the
    scene's bounds do."""
    out = []
    for obj in scene.objects:
        if not obj.animated:
            out += [Box(box_corners(mesh.bounds, world), obj.casts_shadows)
                    for mesh, world in obj.instances(0.0)]
            continue
        pts = np.concatenate([box_corners(mesh.bounds, world) for t in times
                              for mesh, world in obj.instances(float(t))])
        out.append(Box(box_corners(np.array([pts.min(0), pts.max(0)])), obj.casts_shadows))
    return out


def bounds_of(boxes: list[Box]) -> np.ndarray:
    """The axis-aligned box (2, 3) around the boxes."""
    corners = np.concatenate([b.corners for b in boxes])
    return np.array([corners.min(0), corners.max(0)])


def _clip_polygon(poly: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """Sutherland-Hodgman: the part of a convex polygon (N, 3) where n . x + d >= 0."""
    if len(poly) == 0:
        return poly
    s = poly @ plane[:3] + plane[3]
    out = []
    for i in range(len(poly)):
        j = (i + 1) % len(poly)
        if s[i] >= 0:
            out.append(poly[i])
        if (s[i] >= 0) != (s[j] >= 0):
            out.append(poly[i] + (poly[j] - poly[i]) * (s[i] / (s[i] - s[j])))
    return np.array(out).reshape(-1, 3)


def _inside_box(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    origin = corners[0]
    edges = np.stack([corners[4] - origin, corners[2] - origin, corners[1] - origin], axis=1)
    if abs(np.linalg.det(edges)) < 1e-12:  # a flat box holds no corner of a frustum
        return np.zeros(len(points), bool)
    u = (points - origin) @ np.linalg.inv(edges).T
    return ((u >= -1e-9) & (u <= 1 + 1e-9)).all(1)


def clip_box(corners: np.ndarray, planes: np.ndarray, hull: np.ndarray | None = None) -> np.ndarray:
    """The vertices of the part of a box inside every plane (rows n, d: n . x + d >= 0), i.e. of
    box ∩ polytope. A box's faces clipped by the planes give every vertex on the box's surface;
    `hull`, the polytope's own corners, adds those that lie inside the box."""
    pts = []
    for face in _FACES:
        poly = corners[list(face)]
        for plane in planes:
            poly = _clip_polygon(poly, plane)
        pts.append(poly)
    if hull is not None:
        pts.append(hull[_inside_box(hull, corners)])
    return np.concatenate(pts).reshape(-1, 3)


def clip_planes(view_proj: np.ndarray) -> np.ndarray:
    """The six planes (n, d) of a view-projection matrix's frustum, inside where >= 0 (row
    vectors: clip = p @ M, so a plane is a sum of M's columns)."""
    m = view_proj
    rows = [m[:, 3] + m[:, i] for i in range(3)] + [m[:, 3] - m[:, i] for i in range(3)]
    planes = np.array(rows)
    return planes / np.linalg.norm(planes[:, :3], axis=1, keepdims=True)


def frustum_corners(view_proj: np.ndarray) -> np.ndarray:
    ndc = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    return tf.apply(ndc, np.linalg.inv(view_proj))
