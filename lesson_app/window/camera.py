"""The orbit camera: a mouse drag turns the scene's camera about its target, the wheel moves it
nearer or farther. It writes the position of the window's own copy of the scene camera, which
the renderer reads every frame; until the mouse moves it, the view is the scene file's."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

DEGREES_PER_PIXEL = 0.3
ZOOM_PER_NOTCH = 0.9
MAX_PITCH = 85.0  # short of the pole, where look-at with a fixed up vector flips


def own_camera(scene):
    """The scene with a camera of its own for the orbit to move, leaving the loaded one as the
    scene file describes it (a loaded scene is cached and shared by every other render of the
    process)."""
    cam = scene.camera
    return dataclasses.replace(scene, camera=dataclasses.replace(
        cam, position=cam.position.copy(), target=cam.target.copy(), up=cam.up.copy()))


class Orbit:
    def __init__(self, camera):
        self.camera = camera
        offset = np.asarray(camera.position, float) - np.asarray(camera.target, float)
        self.distance = float(np.linalg.norm(offset))
        self.home = self.distance
        # Angles about the world's y axis (scenes are y up): yaw from +z towards +x, pitch up.
        self.yaw = math.degrees(math.atan2(offset[0], offset[2]))
        self.pitch = math.degrees(math.asin(np.clip(offset[1] / self.distance, -1.0, 1.0)))
        self._home = (np.array(camera.position, float), self.distance, self.yaw, self.pitch)

    def reset(self) -> None:
        """Back to the scene file's view (a lost student's first request)."""
        position, self.distance, self.yaw, self.pitch = self._home
        self.camera.position = position.copy()

    def drag(self, dx: float, dy: float) -> None:
        """Pixels moved with the button held (y down, as glfw reports): dragging right carries the
        camera to the left round the target, dragging down carries it up."""
        self.yaw -= dx * DEGREES_PER_PIXEL
        self.pitch = min(max(self.pitch + dy * DEGREES_PER_PIXEL, -MAX_PITCH), MAX_PITCH)
        self._apply()

    def zoom(self, notches: float) -> None:
        """Wheel notches: forward (positive) comes nearer. Bounded so the camera neither enters
        the target nor loses the scene."""
        self.distance = min(max(self.distance * ZOOM_PER_NOTCH ** notches, 0.2 * self.home),
                            5.0 * self.home)
        self._apply()

    def _apply(self) -> None:
        yaw, pitch = math.radians(self.yaw), math.radians(self.pitch)
        direction = np.array([math.cos(pitch) * math.sin(yaw), math.sin(pitch),
                              math.cos(pitch) * math.cos(yaw)])
        self.camera.position = np.asarray(self.camera.target, float) + self.distance * direction
