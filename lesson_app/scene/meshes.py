"""Meshes: trimesh's primitives and mesh files (OBJ, PLY, STL, GLB through trimesh), prepared
for drawing: triangles only, normals split at creases so boxes shade flat and spheres smooth."""

from __future__ import annotations

import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np
import trimesh

from lesson_app import input_files
from lesson_app.errors import LessonError, warn
from lesson_app.resources import display_path

# A bound on what a classroom scene needs; larger meshes are refused, not drawn at 1 fps.
# Above WARN_TRIANGLES a mesh is drawn, with a warning that frames will be slow.
MAX_TRIANGLES = 2_000_000
WARN_TRIANGLES = 500_000
_CREASE = np.radians(35.0)


def _plane(width: float, depth: float) -> trimesh.Trimesh:
    w, d = width / 2, depth / 2
    v = np.array([[-w, 0, -d], [w, 0, -d], [w, 0, d], [-w, 0, d]], dtype=np.float64)
    return trimesh.Trimesh(v, np.array([[0, 2, 1], [0, 3, 2]]), process=False)


def _along_y(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """trimesh builds cylinders and capsules along z; the scene format stands them on y."""
    mesh.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))
    return mesh


# Each primitive: its parameters with defaults, and how to build it. The scene format reads
# this table, so a parameter is declared here once.
PRIMITIVES = {
    "plane": ({"size": [10.0, 10.0]}, lambda p: _plane(*p["size"])),
    "box": ({"extents": [1.0, 1.0, 1.0]}, lambda p: trimesh.creation.box(extents=p["extents"])),
    "sphere": ({"radius": 0.5}, lambda p: trimesh.creation.uv_sphere(radius=p["radius"], count=[32, 32])),
    "cylinder": ({"radius": 0.5, "height": 1.0},
                 lambda p: _along_y(trimesh.creation.cylinder(radius=p["radius"], height=p["height"], sections=32))),
    "capsule": ({"radius": 0.25, "height": 1.0},
                lambda p: _along_y(trimesh.creation.capsule(radius=p["radius"], height=p["height"], count=[24, 24]))),
    "torus": ({"major_radius": 1.0, "minor_radius": 0.25},
              lambda p: trimesh.creation.torus(major_radius=p["major_radius"], minor_radius=p["minor_radius"],
                                               major_sections=64, minor_sections=24)),
}


class MeshData:
    """Flat arrays ready for a vertex buffer: interleaved position and normal, float32."""

    def __init__(self, mesh: trimesh.Trimesh, name: str):
        if len(mesh.faces) == 0:
            raise LessonError(f"{name}: mesh has no faces")
        if len(mesh.faces) > MAX_TRIANGLES:
            raise LessonError(f"{name}: mesh has {len(mesh.faces):,} triangles, more than the "
                              f"{MAX_TRIANGLES:,} a scene may hold; decimate it first")
        if len(mesh.faces) > WARN_TRIANGLES:
            warn(f"{name}: mesh has {len(mesh.faces):,} triangles; frames will be slow "
                 f"(decimate it below {WARN_TRIANGLES:,})")
        # Degenerate (zero-area) and non-finite triangles would put NaNs into normals and depths.
        tri = mesh.triangles
        finite = np.isfinite(tri).all(axis=(1, 2))
        area = np.zeros(len(tri))
        area[finite] = np.linalg.norm(np.cross(tri[finite, 1] - tri[finite, 0],
                                               tri[finite, 2] - tri[finite, 0]), axis=1)
        keep = finite & (area > 1e-12)
        if not keep.any():
            raise LessonError(f"{name}: every triangle is degenerate or not finite")
        if not keep.all() or not np.isfinite(mesh.vertices).all():
            # A NaN vertex no triangle uses would still reach the bounds, and every frustum.
            mesh = trimesh.Trimesh(mesh.vertices, mesh.faces[keep], process=False)
            mesh.remove_unreferenced_vertices()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            shaded = trimesh.graph.smooth_shade(mesh, angle=_CREASE)
        self.name = name
        self.vertices = np.asarray(shaded.vertices, dtype=np.float64)
        normals = np.asarray(shaded.vertex_normals, dtype=np.float64)
        self.interleaved = np.hstack([self.vertices, normals]).astype("f4")
        self.indices = np.asarray(shaded.faces, dtype="i4").ravel()
        self.bounds = np.array([self.vertices.min(0), self.vertices.max(0)])
        self.triangle_count = len(shaded.faces)

    def trimesh(self) -> trimesh.Trimesh:
        return trimesh.Trimesh(self.vertices, self.indices.reshape(-1, 3), process=False)


@lru_cache(maxsize=64)
def primitive(shape: str, params: tuple) -> MeshData:
    defaults, build = PRIMITIVES[shape]
    p = {**defaults, **dict(params)}
    return MeshData(build(p), f"{shape}{dict(params) or ''}")


def load_file(path: Path) -> MeshData:
    shown = display_path(path)
    # A folder, a device, a pipe, an unreadable or empty file, one that changes while read.
    with input_files.reading(path, missing="mesh file not found",
                             empty="mesh has no faces (the file is empty: 0 bytes)"):
        try:
            loaded = trimesh.load(str(path), force="mesh", process=False)
        except Exception as e:  # trimesh raises many types for unreadable files
            msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            raise LessonError(f"{shown}: cannot read mesh ({msg})") from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise LessonError(f"{shown}: no triangle mesh in the file")
    return MeshData(loaded, shown)
