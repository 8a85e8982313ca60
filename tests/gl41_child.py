"""Run in a process of its own by tests/test_gl41.py, on a context Mesa limits to OpenGL 4.1
core (MESA_GL_VERSION_OVERRIDE=4.1, MESA_GLSL_VERSION_OVERRIDE=410: what macOS offers; GLSL
above 4.10 does not compile): every step's golden picture and every preset of every step.
Prints one JSON object."""

import json
import sys

import numpy as np
from PIL import Image

from golden_images import GOLDEN, compare, render_step, within_tolerance
from lesson_app import headless
from lesson_app.steps import all_steps

PRESET_SIZE = (96, 54)


def main() -> dict:
    gpu = headless.shared_gpu()
    out = {"version_code": gpu.ctx.version_code, "compute": gpu.compute, "goldens": {}, "presets": {}}
    for step in all_steps():
        golden = np.asarray(Image.open(GOLDEN / f"{step.tag}.png").convert("RGB"))
        got = render_step(step)
        out["goldens"][step.tag] = {"ok": bool(got.shape == golden.shape and within_tolerance(got, golden)),
                                    "compare": compare(got, golden) if got.shape == golden.shape else None}
        for preset in step.presets:
            job = headless.Job.make(step.id, "default", PRESET_SIZE, 0.7, [], preset)
            v = headless.render(job, gpu).outputs["V"]
            out["presets"][f"{step.id}+{preset}"] = bool(np.isfinite(v).all() and (v >= 0).all() and (v <= 1).all())
    return out


if __name__ == "__main__":
    json.dump(main(), sys.stdout)
