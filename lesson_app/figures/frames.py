"""What the figure modules share: the size they render at (smaller with --quick), real frames
of a step rendered and released, and the frame's light-space textures read back as arrays."""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from lesson_app import headless
from lesson_app.job import Job
from lesson_app.renderer import Renderer

TIME = 0.7  # the robot's pose in the walkthrough's pictures, so that both show the same frame


@dataclass
class FigureContext:
    quick: bool = False  # smaller renders (CI); the numbers are computed the same way

    @property
    def size(self) -> tuple[int, int]:
        return (320, 180) if self.quick else (960, 540)

    @contextmanager
    def frame(self, step: str, scene: str = "default", sets=(), size=None, time: float = TIME):
        """(result, job) of one real frame of `step`; its GL objects are freed afterwards, so
        read what you need inside the `with`."""
        job = Job.make(step, scene, size or self.size, time, list(sets))
        gpu = headless.shared_gpu()
        renderer = Renderer(gpu, job.scene, job.step, job.knobs, job.size)
        try:
            yield headless.render(job, gpu, renderer), job
        finally:
            renderer.release()


def light_texture(tex) -> np.ndarray:
    """A light-space texture, top row first like the frame's pictures: (h, w) for one channel,
    (h, w, c) for several, (layers, h, w, c) for a texture array."""
    w, h, *layers = tex.size
    dtype = "u4" if tex.dtype == "u4" else "f4"
    arr = np.frombuffer(tex.read(), dtype=dtype).reshape(*layers, h, w, tex.components)
    arr = arr[..., ::-1, :, :]  # GL's row 0 is the bottom
    return arr[..., 0] if tex.components == 1 else arr
