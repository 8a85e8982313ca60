"""Step 1 against numpy: V is the binary test of slide 2.3.1 on the read-back shadow map."""

import numpy as np

from lesson_app import headless
from oracles import pcf_oracle


def _render(step, sets, size=(320, 200), t=0.7):
    job = headless.Job.make(step, "default", size, t, sets)
    return headless.render(job), job


def test_visibility_is_the_binary_test(gpu):
    result, job = _render("shadow_map", [])
    seen, v_np, tied, _ = pcf_oracle(result.frame, "key", 1, job.knobs["slope_bias"], job.knobs["depth_bias"])
    v_gpu = result.outputs["V"][::-1][seen]  # read-backs are top row first; the oracle's are GL's
    assert set(np.unique(v_gpu)) <= {0.0, 1.0}, "a standard shadow map is binary"
    assert (v_gpu == 0).mean() > 0.02, "the scene must cast visible shadows for the test to mean anything"
    mismatch = (v_gpu != v_np) & ~tied
    assert mismatch.mean() <= 1e-3
    assert tied.mean() <= 5e-3


def test_no_bias_gives_acne_and_bias_removes_it(gpu):
    # The ground faces the light: with zero bias about half its pixels shadow themselves.
    acne, _ = _render("shadow_map", ["depth_bias=0", "slope_bias=0"])
    clean, _ = _render("shadow_map", [])
    ground = (acne.outputs["P"][..., 1] < 1e-4) & (acne.outputs["A"] > 0)
    assert acne.outputs["V"][ground].mean() < 0.7
    assert clean.outputs["V"][ground].mean() > 0.9  # the rest are the casters' real shadows

    def speckle(v):  # how often V flips between horizontal neighbours on the ground
        both = ground[:, 1:] & ground[:, :-1]
        return np.abs(np.diff(v, axis=1))[both].mean()

    assert speckle(acne.outputs["V"]) > 0.2
    assert speckle(clean.outputs["V"]) < 0.02


def test_depths_are_linear_and_normalised(gpu):
    from conftest import read_texture
    from lesson_app.scene import transforms as tf

    result, job = _render("shadow_map", [])
    z = read_texture(result.frame.targets["shadow_map"])
    fr = result.frame.frusta["key"]
    # numpy: the normalised linear depth of every caster vertex at this pose that the map's
    # window holds, in front of the farthest receiver.
    verts = np.vstack([tf.apply(m.vertices, w) for o, m, w in job.scene.instances(job.time) if o.casts_shadows])
    uv = fr.uv(verts)
    d = fr.depth(verts)
    held = (uv >= 0).all(1) & (uv <= 1).all(1) & (d <= 1.0)
    assert held.mean() > 0.5
    d = d[held]
    assert d.min() >= 0.0, "the near plane cuts no caster inside the window"
    covered = z < 1.0
    # The map's extreme depths are the casters' extreme depths, up to a texel's worth of slope.
    assert abs(z[covered].min() - d.min()) < 0.01
    assert abs(z[covered].max() - d.max()) < 0.01
