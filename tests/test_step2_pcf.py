"""Step 2 against numpy: V is a box filter of the binary test over the read-back shadow map."""

import numpy as np
import pytest

from lesson_app import headless
from oracles import pcf_oracle


@pytest.mark.parametrize("k", [1, 3, 7, 21])
def test_pcf_is_box_filter_of_binary_test(gpu, k):
    job = headless.Job.make("pcf", "default", (240, 150), 0.7, [f"kernel={k}", "shadow_map_size=512"])
    result = headless.render(job)
    seen, v_np, tied, inner = pcf_oracle(result.frame, "key", k, job.knobs["slope_bias"], job.knobs["depth_bias"])
    v_gpu = result.outputs["V"][::-1][seen]
    check = inner & ~tied
    assert check.mean() > 0.95
    assert np.abs(v_gpu - v_np)[check].max() <= 1e-3
    if k > 1:  # filtering made partial values: soft edges
        assert ((v_gpu > 0.01) & (v_gpu < 0.99)).mean() > 0.005


def test_pcf_k1_equals_shadow_map(gpu):
    a = headless.render(headless.Job.make("pcf", "default", (240, 150), 0.7, ["kernel=1"]))
    b = headless.render(headless.Job.make("shadow_map", "default", (240, 150), 0.7, []))
    assert np.array_equal(a.outputs["V"], b.outputs["V"])
    assert np.array_equal(a.outputs["rgb"], b.outputs["rgb"])


def test_gaussian_kernel_is_normalised_and_softer_inside(gpu):
    box = headless.render(headless.Job.make("pcf", "default", (240, 150), 0.7, ["kernel=15"]))
    gauss = headless.render(headless.Job.make("pcf", "default", (240, 150), 0.7,
                                              ["kernel=15", "kernel_shape=gaussian"]))
    for r in (box, gauss):
        assert r.outputs["V"].min() >= 0 and r.outputs["V"].max() <= 1
    # Same kernel width, weights concentrated at the centre: fewer partially lit pixels.
    partial = lambda r: ((r.outputs["V"] > 0.02) & (r.outputs["V"] < 0.98)).sum()
    assert partial(gauss) < partial(box)
    # Where the box filter sees no edge (V = 1 or 0), the Gaussian agrees.
    flat = (box.outputs["V"] == 1) | (box.outputs["V"] == 0)
    assert np.abs(gauss.outputs["V"][flat] - box.outputs["V"][flat]).max() < 1e-5


@pytest.mark.parametrize("k, shape", [(1, "box"), (3, "box"), (9, "gaussian"), (21, "box")])
def test_gathered_reads_give_the_same_v(gpu, k, shape):
    """PCF as engines write it (knob gather: textureGather's 2 x 2 footprints, the last row and
    column of an odd kernel weighted 0) sums the same tests with the same weights as the loop
    over texels, edge clamping included (a 64^2 map puts kernels past its border)."""
    out = {}
    for gather in ("false", "true"):
        job = headless.Job.make("pcf", "default", (160, 90), 0.7,
                                [f"kernel={k}", f"kernel_shape={shape}", "shadow_map_size=64",
                                 f"gather={gather}"])
        out[gather] = headless.render(job).outputs["V"]
    assert np.abs(out["true"] - out["false"]).max() <= 1e-5
    assert out["false"].min() < 0.9  # a shadow is there to compare
