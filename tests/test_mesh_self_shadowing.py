"""A curved mesh shadows itself at contacts (the teapot's lid rim and spout a few centimetres in
front of the body they shadow): step 4 must see it there, not light the mesh's own surface
(docs/accuracy.md). Against the ray-cast truth, over the mesh's lit pixels only."""

import numpy as np
import pytest

from lesson_app import headless
from lesson_app.reference.truth import reference


def _on_mesh(sets):
    job = headless.Job.make("filter_size", "teapot", (128, 96), 0.0, sets)
    out = headless.render(job).outputs
    truth = reference(job, headless.shared_gpu(), samples=32)
    mesh = (out["A"] > 0) & (truth["E"] > 0) & (out["P"][..., 1] > 0.01)  # not the ground
    return out["V"][mesh], truth["V"][mesh]


def test_the_teapot_shadows_itself_under_step_4(gpu):
    v, t = _on_mesh([])
    shadowed = t < 0.5
    assert shadowed.sum() > 20  # the mesh does shadow itself in this frame
    assert abs(np.mean(v - t)) < 0.05  # 0.164 too bright before the contact test and the fit
    assert np.mean(v[shadowed] < 0.5) > 0.6
    # Without the contact test (the paper's method alone) the self-shadow is lost.
    v0, t0 = _on_mesh(["contact_texels=0"])
    assert np.mean(v0 - t0) > np.mean(v - t) + 0.05
