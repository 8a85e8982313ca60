"""Step 2's own shader (the program steps/02_pcf.toml names, glsl/02_pcf/visibility.frag inside
the shared light pass) run on a depth map of one's choosing, for receivers placed over chosen
texels: what PCF gives there, computed by the code the lesson teaches, not by a copy of it.

The light is an orthographic box with near 0 and far 1 and an identity view, so a point
(x, y, -d) has light depth d and falls at shadow-map coordinate ((x, y) + 1) / 2; a receiver is
put at the centre of its texel, facing the light, with no bias, and the pass's V comes back."""

from __future__ import annotations

import moderngl
import numpy as np
from pyrr import matrix44

from lesson_app import headless
from lesson_app.gpu.geometry import Geometry, set_uniforms
from lesson_app.gpu.textures import TexturePool
from lesson_app.lights.frustum import LightFrustum
from lesson_app.steps import get_step

_TARGETS = 3  # radiance, visibility, light_debug (glsl/common/light_accumulate.glsl)


def _probe_frustum() -> LightFrustum:
    proj = matrix44.create_orthogonal_projection(-1.0, 1.0, -1.0, 1.0, 0.0, 1.0)
    return LightFrustum(np.eye(4), proj, 0.0, 1.0, True, np.zeros(3), np.array([0.0, 0.0, -1.0]),
                        (1.0, 1.0))


def _upload(pool: TexturePool, name: str, data: np.ndarray):
    """A nearest-filtered float texture holding `data` (h, w, c), row 0 at the bottom."""
    h, w, c = data.shape
    tex = pool.texture(name, (w, h), c, "f4")
    tex.write(np.ascontiguousarray(data, dtype="f4").tobytes())
    return tex


def pcf_visibility(depths, texels, receivers, kernel: int, shape: str = "box") -> np.ndarray:
    """V of step 2 for a receiver at depth receivers[i] over texel texels[i] = (row, column) of
    `depths` (top row first, as pictures are), with a `kernel` x `kernel` filter."""
    depths = np.asarray(depths, dtype=np.float32)
    texels = np.atleast_2d(np.asarray(texels, dtype=int))
    receivers = np.broadcast_to(np.asarray(receivers, dtype=np.float64), (len(texels),))
    rows, cols = depths.shape
    step = get_step("pcf")
    knobs = step.knob_values(None, [f"kernel={kernel}", f"kernel_shape={shape}",
                                    "depth_bias=0", "slope_bias=0"])
    gpu = headless.shared_gpu()
    ctx = gpu.ctx
    n = len(texels)
    # The G-buffer: one pixel per receiver, in a row. Texel centres in GL's (x, y), y up.
    x = (texels[:, 1] + 0.5) / cols * 2.0 - 1.0
    y = (rows - 1 - texels[:, 0] + 0.5) / rows * 2.0 - 1.0
    position = np.stack([x, y, -receivers, np.ones(n)], axis=1)[None]
    normal = np.tile([0.0, 0.0, 1.0, 0.0], (1, n, 1))  # facing the light: no slope, no cosine
    pool, geometry = TexturePool(ctx), Geometry(ctx)
    prog = gpu.shaders.program(ctx, step.program, step.defines)
    try:
        inputs = {"u_gbuffer_position": _upload(pool, "position", position),
                  "u_gbuffer_normal": _upload(pool, "normal", normal),
                  "u_gbuffer_albedo": _upload(pool, "albedo", np.ones((1, n, 4))),
                  "u_shadow_map": _upload(pool, "shadow_map", depths[::-1, :, None])}
        outs = [pool.texture(f"out{i}", (n, 1), 4, "f4") for i in range(_TARGETS)]
        fbo = pool.framebuffer(outs)
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        ctx.viewport = (0, 0, n, 1)
        ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST)
        set_uniforms(prog, {**_probe_frustum().uniforms(), **knobs.uniforms(),
                            "u_light_kind": 0, "u_light_axis": (0.0, 0.0, -1.0),
                            "u_light_radiance": (1.0, 1.0, 1.0), "u_light_weight": 1.0})
        for unit, (name, tex) in enumerate(inputs.items()):
            tex.use(unit)
            if name in prog:
                prog[name].value = unit
        geometry.fullscreen(prog)
        vis = np.frombuffer(outs[1].read(), dtype="f4").reshape(n, 4)
        return vis[:, 2] / vis[:, 3]  # (sum weight V) / (sum weight), one light: V
    finally:
        geometry.release()
        prog.release()
        pool.release_all()
