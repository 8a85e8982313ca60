"""Many hard distant lights drawn as a batch, as a shadow-map engine draws them: every light's
depth map in one depth atlas (one framebuffer, a viewport per map, no render-target switch per
light), then one screen pass that loops over the lights, reading the light data from a uniform
block and each map through the hardware's depth comparison (glsl/common/hard_lights.frag).

It adds to the frame exactly what one depth pass and one light pass of the exact test per light
add (step 1's test, light_pass.glsl's bias and shading), in two passes whatever the count: the
per-light pass's fixed cost (a full-screen draw, the G-buffer read, the blend) is paid once.
The renderer batches the hard lights at infinity whose test is the exact one (Renderer.passes)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import moderngl
import numpy as np

from lesson_app.gpu.geometry import set_uniforms
from lesson_app.gpu.textures import Target
from lesson_app.passes.base import Pass
from lesson_app.passes.light import ACCUMULATOR_TARGETS, ACCUMULATORS, accumulators

PROGRAM = {"vert": "common/fullscreen.vert", "frag": "common/hard_lights.frag"}
DEPTH_PROGRAM = {"vert": "common/depth.vert", "frag": "common/depth.frag"}
MAX_BATCH = 256  # lights a uniform block holds (12 vec4 each: 48 KiB, under GL's 64 KiB)
ATLAS_TEXELS = 4096 * 4096  # an atlas's texels at the most (64 MiB of 32-bit depth)
ROWS = 12


@dataclass
class LightBatch:
    """The lights one atlas holds, each with its map's side and place in the atlas."""

    name: str
    lights: list
    sizes: list  # texels per side, per light
    origins: list  # (x, y) of each map's first texel
    atlas: tuple  # (width, height)

    def __repr__(self) -> str:  # what the pass cache signs: the lights and their maps
        return f"LightBatch({self.name}, {[repr(l) for l in self.lights]}, {self.sizes})"


def pack(sizes: list) -> tuple[list, tuple]:
    """Shelf packing of square maps (largest first, rows as tall as their first map): each map's
    origin, and the atlas's (width, height). Sides are powers of two, so the shelves fill."""
    order = sorted(range(len(sizes)), key=lambda i: -sizes[i])
    side = max(sizes)
    width = side * max(1, math.ceil(math.sqrt(sum(s * s for s in sizes)) / side))
    origins = [None] * len(sizes)
    x = y = shelf = 0
    for i in order:
        s = sizes[i]
        if x + s > width:
            x, y, shelf = 0, y + shelf, 0
        origins[i] = (x, y)
        x, shelf = x + s, max(shelf, s)
    return origins, (width, y + shelf)


def batches(lights: list, sizes: list, prefix: str = "batch") -> list[LightBatch]:
    """The lights cut into batches of at most MAX_BATCH lights and ATLAS_TEXELS texels, in order."""
    out, start = [], 0
    while start < len(lights):
        end, texels = start, 0
        while end < len(lights) and end - start < MAX_BATCH and (
                end == start or texels + sizes[end] ** 2 <= ATLAS_TEXELS):
            texels += sizes[end] ** 2
            end += 1
        origins, atlas = pack(sizes[start:end])
        name = prefix if start == 0 and end == len(lights) else f"{prefix}{len(out)}"
        out.append(LightBatch(name, lights[start:end], sizes[start:end], origins, atlas))
        start = end
    return out


class BatchDepthPass(Pass):
    """Every light's depth map into its place in one depth texture."""

    def __init__(self, ctx, batch: LightBatch):
        super().__init__(f"depth[{batch.name}]", "depth",
                         ("scene", *(("frustum", l.name) for l in batch.lights)),
                         (("shadow_atlas", batch.name),), knobs_read=("shadow_map_size",), light=batch)
        self.batch = batch

    def targets(self, ctx):
        return [Target("shadow_atlas", self.batch.atlas, kind="depth_texture", per_light=True)]

    def programs(self, ctx):
        return [(DEPTH_PROGRAM, {"WRITE_DEPTH": 1})]

    def run(self, ctx, frame):
        b = self.batch
        atlas = self.allocated["shadow_atlas"]
        fbo = ctx.pool.framebuffer([], atlas)
        fbo.viewport = (0, 0, *b.atlas)
        fbo.use()
        fbo.clear(depth=1.0)
        ctx.gl.enable(moderngl.DEPTH_TEST)
        ctx.gl.disable(moderngl.CULL_FACE)  # as the depth pass: thin casters cast from both sides
        prog = ctx.program(*self.programs(ctx)[0])
        try:
            # A viewport per map: each map rasterised exactly as alone in a texture of its size.
            # (One instanced draw per caster, each instance placed in its tile and cut there by
            # clip distances, costs llvmpipe 15 to 60 times as much: it clips every instance.)
            for light, size, (x, y) in zip(b.lights, b.sizes, b.origins):
                fbo.viewport = (x, y, size, size)
                set_uniforms(prog, frame.frusta[light.name].uniforms())
                for _, mesh, world in frame.casters(light.name):
                    set_uniforms(prog, {"u_model": world})
                    ctx.geometry.draw(prog, mesh)
        finally:
            fbo.viewport = (0, 0, *b.atlas)
        ctx.gl.disable(moderngl.DEPTH_TEST)
        frame.targets["shadow_atlas"] = atlas


# The uniform block of the batch's lights: ROWS vec4 for each of MAX_BATCH lights.
LIGHTS_BLOCK = Target("hard_lights", (ROWS, MAX_BATCH), 4, "f4", kind="buffer")


def bind_lights(prog, block, batch: LightBatch, frusta: dict) -> None:
    """The batch's light rows into `block` (LIGHTS_BLOCK), the uniform block the program reads."""
    rows = np.zeros((MAX_BATCH, ROWS, 4), np.float32)
    rows[:len(batch.lights)] = light_rows(batch, frusta)
    block.write(rows.tobytes())
    block.bind_to_uniform_block(0)
    prog["HardLights"].binding = 0


def light_rows(batch: LightBatch, frusta: dict) -> np.ndarray:
    """The uniform block's rows, ROWS vec4 a light (hard_lights.frag reads them in this order)."""
    rows = np.zeros((len(batch.lights), ROWS, 4), np.float32)
    for i, (light, size, origin) in enumerate(zip(batch.lights, batch.sizes, batch.origins)):
        fr = frusta[light.name]
        u = light.uniforms(fr)
        rows[i, 0:4] = np.asarray(fr.view, np.float32).reshape(4, 4)
        rows[i, 4:8] = np.asarray(fr.proj, np.float32).reshape(4, 4)
        # The window's half width as light_pass.glsl's texel_world takes it: the larger half.
        rows[i, 8] = (fr.near, fr.far, max(np.float32(h) for h in fr.half_extent), size)
        rows[i, 9] = (*u["u_light_axis"], u["u_light_angle"])
        rows[i, 10] = (*u["u_light_radiance"], u["u_light_weight"])
        rows[i, 11] = (origin[0], origin[1], float(fr.ortho), 0.0)
    return rows


class BatchLightPass(Pass):
    """The batch's lights' visibility and shading over the G-buffer in one draw, added to the
    accumulators as the light passes add theirs."""

    def __init__(self, ctx, batch: LightBatch, first: bool):
        super().__init__(f"visibility[{batch.name}]", "visibility",
                         ("gbuffer_position", "gbuffer_normal", "gbuffer_albedo",
                          ("shadow_atlas", batch.name), *(() if first else ACCUMULATORS)),
                         ACCUMULATORS, light=batch)
        self.batch, self.first = batch, first

    def targets(self, ctx):
        return [*ACCUMULATOR_TARGETS, LIGHTS_BLOCK]

    def run(self, ctx, frame):
        b = self.batch
        acc, _ = accumulators(ctx, self, self.first)
        ctx.gl.enable(moderngl.BLEND)
        ctx.gl.blend_func = moderngl.ONE, moderngl.ONE
        prog = ctx.program(PROGRAM, {"MAX_BATCH": MAX_BATCH})
        bind_lights(prog, self.allocated["hard_lights"], b, frame.frusta)
        set_uniforms(prog, {**ctx.knobs.uniforms(), "u_count": len(b.lights)})
        atlas = frame.targets["shadow_atlas"]
        atlas.compare_func = "<="
        ctx.bind_textures(prog, frame, {"u_gbuffer_position": "gbuffer_position",
                                      "u_gbuffer_normal": "gbuffer_normal",
                                      "u_gbuffer_albedo": "gbuffer_albedo"})
        atlas.use(7)
        prog["u_atlas"].value = 7
        ctx.geometry.fullscreen(prog)
        ctx.gl.disable(moderngl.BLEND)
        frame.targets.update(zip(ACCUMULATORS, acc))
