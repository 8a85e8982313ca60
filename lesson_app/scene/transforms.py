"""Matrices, through pyrr, in pyrr's convention: row vectors, `world = local @ M`, so a chain
reads in the order it is applied (`scale @ rotate @ translate @ parent`) and a matrix goes to GL
as its bytes (GL reads them column-major, which is the transpose that column vectors expect)."""

import math
from dataclasses import replace

import numpy as np
from pyrr import matrix44


def translate(v) -> np.ndarray:
    return matrix44.create_from_translation(np.asarray(v, dtype=np.float64))


def scale(s) -> np.ndarray:
    s = np.broadcast_to(np.asarray(s, dtype=np.float64), (3,))
    return matrix44.create_from_scale(s)


def rotate_euler_deg(angles) -> np.ndarray:
    """Right-handed rotation about x, then y, then z (degrees). pyrr's single-axis rotations
    turn the other way for row vectors, hence the signs."""
    ax, ay, az = np.radians(np.asarray(angles, dtype=np.float64))
    return (matrix44.create_from_x_rotation(-ax) @ matrix44.create_from_y_rotation(-ay)
            @ matrix44.create_from_z_rotation(-az))


def rotate_axis_deg(axis, degrees: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    return matrix44.create_from_axis_rotation(axis, np.radians(degrees))


def apply(points: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Transform (N, 3) points by a row-vector 4x4 matrix (with the projective divide)."""
    p = np.c_[points, np.ones(len(points))] @ m
    return p[:, :3] / p[:, 3:4]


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
