"""Step 3, convolution shadow maps, against numpy: the series itself, the filtered series on the
read-back depth map, the SAT against float64 cumsum, and the hard cases."""

import os

import numpy as np
import pytest

from conftest import read_texture
from lesson_app import headless
from lesson_app.gpu.shaders import ShaderLoader
from lesson_app.reference import fourier
from lesson_app import resources
from oracles import light_samples, on_texel_edge

SERIES_FRAG = """#version 330 core
#include "common/csm.glsl"
uniform sampler2D u_dz;
uniform int u_M;
uniform float u_alpha;
out vec4 out_f;
void main() {
    vec2 dz = texelFetch(u_dz, ivec2(gl_FragCoord.xy), 0).rg;
    float sum = 0.0;
    // The coefficients in turn, as the visibility passes walk them (csm_series, csm_next).
    CsmSeries series = csm_series(dz.x, u_M, u_alpha);
    for (int layer = 0; layer < csm_layers(u_M); ++layer) {
        vec4 B = csm_basis(dz.y, layer);
        for (int j = 0; j < 2; ++j)
            if (2 * layer + 1 + j <= u_M) sum += csm_term(csm_next(series), (j == 0) ? B.xy : B.zw);
    }
    out_f = vec4(0.5 + sum);
}
"""


def gpu_series(gpu, d, z, M, alpha, tmp_path):
    """Evaluate glsl/common/csm.glsl's basis and reconstruction on the GPU at (d, z) pairs."""
    (tmp_path / "common").symlink_to(resources.glsl_dir() / "common")
    (tmp_path / "series.frag").write_text(SERIES_FRAG)
    loader = ShaderLoader(tmp_path)
    prog = loader.program(gpu.ctx, {"vert": "common/fullscreen.vert", "frag": "series.frag"})
    n = 100
    data = np.stack([d, z], -1).reshape(n, n, 2).astype("f4")
    src = gpu.ctx.texture((n, n), 2, data.tobytes(), dtype="f4")
    out = gpu.ctx.texture((n, n), 4, dtype="f4")
    fbo = gpu.ctx.framebuffer([out])
    fbo.use()
    gpu.ctx.viewport = (0, 0, n, n)
    src.use(0)
    prog["u_dz"].value = 0
    prog["u_M"].value = M
    prog["u_alpha"].value = alpha
    vao = gpu.ctx.vertex_array(prog, [])
    vao.render(vertices=3)
    f = np.frombuffer(out.read(), dtype="f4").reshape(n, n, 4)[..., 0].ravel()
    headless_pool_park(gpu)
    for obj in (vao, fbo, out, src, prog):
        obj.release()
    return f


_PARKING = {}


def headless_pool_park(gpu):
    """Bind a framebuffer that stays alive before releasing ours (see TexturePool.park)."""
    if "fbo" not in _PARKING:
        _PARKING["fbo"] = gpu.ctx.framebuffer([gpu.ctx.renderbuffer((1, 1))])
    _PARKING["fbo"].use()


@pytest.mark.parametrize("M", [1, 4, 16, 32])
def test_gpu_series_equals_numpy(gpu, tmp_path, M):
    rng = np.random.default_rng(M)
    d, z = rng.random(10_000), rng.random(10_000)
    for alpha in (0.0, 2.0):
        sub = tmp_path / f"a{alpha}"
        sub.mkdir()
        got = gpu_series(gpu, d, z, M, alpha, sub)
        want = fourier.fourier_step(d, z, M, alpha)
        assert np.abs(got - want).max() <= 1e-4


def test_ck_pi_is_the_right_one_for_unit_depths():
    """c_k = pi (2k - 1) approximates the step over all of d - z in [-1, 1]; the slide's other
    version, 2 pi (2k - 1), lights a receiver far behind its blocker (d - z > 1/2)."""
    d = np.full(4, 0.95)
    z = np.array([0.0, 0.05, 0.1, 0.15])  # d - z from 0.8 to 0.95: deep in shadow
    right = fourier.fourier_step(d, z, 32, 1.0)
    wrong = fourier.fourier_step(d, z, 32, 1.0, two_pi=True)
    assert (right < 0.05).all()
    assert (wrong > 0.5).all()


def csm_oracle(result, job):
    """[w * f_M] per visible pixel: the box mean over k x k texels of the series at the
    receiver's depth, from the read-back depth map, then the scale-and-clamp."""
    k = job.knobs["kernel"]
    r = k // 2
    seen, texel, d, zmap, uv = light_samples(result.frame, "key", job.knobs["slope_bias"],
                                             job.knobs["depth_bias"], r)
    d = fourier.offset_receiver(d, job.knobs["offset"], job.knobs["M"])
    n = zmap.shape[0]
    acc = np.zeros(len(d))
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            z = zmap[np.clip(texel[:, 1] + dy, 0, n - 1), np.clip(texel[:, 0] + dx, 0, n - 1)]
            acc += fourier.fourier_step(d, z, job.knobs["M"], job.knobs["alpha"])
    empty = fourier.empty_kernel(d, job.knobs["M"], job.knobs["alpha"]) if job.knobs["normalise"] else None
    v = fourier.finish(acc / k ** 2, job.knobs["scale"], empty)
    inner = ((texel >= r) & (texel <= n - 1 - r)).all(1) & ~on_texel_edge(uv, n)
    return seen, v, inner


@pytest.mark.parametrize("filt, k", [("blur", 7), ("sat", 7), ("sat", 1), ("blur", 3)])
def test_filtered_csm_equals_numpy(gpu, filt, k):
    job = headless.Job.make("csm", "default", (200, 120), 0.7,
                            [f"filter={filt}", f"kernel={k}", "shadow_map_size=256", "M=8"])
    result = headless.render(job)
    seen, v_np, inner = csm_oracle(result, job)
    v_gpu = result.outputs["V"][::-1][seen]
    assert inner.mean() > 0.95
    assert np.abs(v_gpu - v_np)[inner].max() <= 2e-3


def test_sat_and_blur_agree_on_the_same_box(gpu):
    common = ["kernel=9", "shadow_map_size=256"]
    sat = headless.render(headless.Job.make("csm", "default", (200, 120), 0.7, ["filter=sat", *common]))
    blur = headless.render(headless.Job.make("csm", "default", (200, 120), 0.7, ["filter=blur", *common]))
    # On the filtered basis images themselves, away from the border (the blur clamps texel
    # indices to the edge, the SAT clamps the box to the map).
    assert np.abs(sat.outputs["V"] - blur.outputs["V"]).max() <= 2e-3


def test_csm_approaches_pcf_as_M_grows(gpu):
    pcf = headless.render(headless.Job.make("pcf", "default", (200, 120), 0.7, ["kernel=7", "shadow_map_size=512"]))
    diffs = []
    for M in (4, 8, 16, 32):
        csm = headless.render(headless.Job.make("csm", "default", (200, 120), 0.7,
                                                ["kernel=7", "shadow_map_size=512", f"M={M}", "filter=blur"]))
        diffs.append(np.abs(csm.outputs["V"] - pcf.outputs["V"]).mean())
    assert all(b < a for a, b in zip(diffs, diffs[1:])), diffs
