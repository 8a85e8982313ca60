"""One light's visibility and shading over the G-buffer: the step's own shader (its shadow test)
inside the shared accumulation (glsl/common/light_accumulate.glsl). Lights add up by blending."""

import moderngl
import numpy as np

from lesson_app.gpu.geometry import set_uniforms
from lesson_app.gpu.textures import Target
from lesson_app.passes.base import Pass

UNSHADOWED = {"vert": "common/fullscreen.vert", "frag": "common/unshadowed.frag"}
# Targets the light passes add into: radiance, the visibility average (see
# light_accumulate.glsl), and a per-pixel debug vector a step may fill (step 4: z_avg, ...).
ACCUMULATORS = ("radiance", "visibility", "light_debug")
ACCUMULATOR_TARGETS = tuple(Target(name) for name in ACCUMULATORS)  # frame-sized RGBA32F
# The most other lights a light pass is told of (light_accumulate.glsl's MAX_OTHER_LIGHTS).
MAX_OTHER_LIGHTS = 64
# The engine knob soft_resolution: the side of the pixel block whose soft V is computed once
# (light_accumulate.glsl's stages).
BLOCKS = {"full": 1, "half": 2, "quarter": 4}
UNITS = {"u_gbuffer_position": "gbuffer_position", "u_gbuffer_normal": "gbuffer_normal",
         "u_gbuffer_albedo": "gbuffer_albedo", "u_shadow_map": "shadow_map",
         "u_filtered": "filtered", "u_sat": "sat"}
SAMPLE_UNIT = 8  # the units of stage 2's samples (bind_textures counts up from 0)
_LUMINANCE = (0.2126, 0.7152, 0.0722)


def other_lights(light, lights: list) -> dict:
    """The uniforms by which a light pass skips the pixels it cannot reach where another light
    does (light_accumulate.glsl): the frame's other directional lights, the brightest first,
    as (direction to the light, sin^2 of the half angle) and their radiance's luminance."""
    others = [(l, l.distant_cap()) for l in lights if l.name != light.name]
    others = [(l, cap) for l, cap in others if cap is not None]
    others.sort(key=lambda lc: -float(np.dot(lc[0].radiance, _LUMINANCE)))
    others = others[:MAX_OTHER_LIGHTS]
    rows = np.zeros((MAX_OTHER_LIGHTS, 4))
    weights = np.zeros(MAX_OTHER_LIGHTS)
    for i, (l, (towards, sin2)) in enumerate(others):
        rows[i, :3], rows[i, 3] = towards, sin2
        weights[i] = np.dot(l.radiance, _LUMINANCE)
    return {"u_other_count": len(others), "u_other_lights": rows, "u_other_weight": weights}


def accumulators(ctx, p, first: bool):
    """The accumulation targets pass `p` declared (ACCUMULATOR_TARGETS), bound for it to add
    into (cleared by the first light's pass), and their framebuffer."""
    acc = [p.allocated[name] for name in ACCUMULATORS]
    fbo = ctx.pool.framebuffer(acc)
    fbo.use()
    if first:
        fbo.clear(0.0, 0.0, 0.0, 0.0)
    ctx.gl.disable(moderngl.DEPTH_TEST)
    return acc, fbo


class LightPass(Pass):
    def __init__(self, ctx, light, first: bool, program: dict, reads: tuple = (),
                 area: bool = False):
        # `reads`: the light's shadow resources its test samples (what its shadow passes wrote);
        # after the first light, the accumulators too: each light adds into them (blending).
        super().__init__(f"visibility[{light.name}]", "visibility",
                         ("gbuffer_position", "gbuffer_normal", "gbuffer_albedo",
                          *((t, light.name) for t in reads), *(() if first else ACCUMULATORS)),
                         ACCUMULATORS, light=light)
        self.first, self.stages = first, program
        # A soft shadow's test (it reads filtered basis images, not the depth map alone).
        self.soft = any(name in ("sat", "filtered") for name in reads)
        # The step's own test of a light with an extent: a soft shadow, which the knob
        # soft_resolution may compute at fewer pixels.
        self.area = area

    def block(self, ctx) -> int:
        """The side of the pixel block whose V this light computes once (1: every pixel)."""
        return BLOCKS[ctx.knobs_for(self.light).values.get("soft_resolution", "full")] if self.area else 1

    def targets(self, ctx):
        block = self.block(ctx)
        if block == 1:
            return list(ACCUMULATOR_TARGETS)
        # Stage 1's samples at 1/block of the frame's side (shared by the lights, each drawing
        # over the last's), and the depth by which stage 2 marks the pixels left to stage 0.
        return [*ACCUMULATOR_TARGETS, Target("soft_samples", divisor=block),
                Target("soft_sample_points", divisor=block), Target("soft_fallback", kind="depth")]

    def run(self, ctx, frame):
        light = self.light
        acc, fbo = accumulators(ctx, self, self.first)
        knobs = ctx.knobs_for(light)
        block = self.block(ctx)
        uniforms = self._uniforms(ctx, frame, knobs, block)  # the same for each of its draws
        if block > 1:
            self._reduced(ctx, frame, acc, uniforms, block)
        else:
            self._draw(ctx, frame, fbo, uniforms)
        frame.targets.update(zip(ACCUMULATORS, acc))

    def _reduced(self, ctx, frame, acc, uniforms: dict, block: int) -> None:
        """A soft light's V at one pixel of each block, then spread (light_accumulate.glsl's
        stages): 1, the samples, into targets 1/block of the frame's side (shared by the lights,
        each drawing over the last's); 2, every pixel whose samples around it lie on its
        surface, depth 0, the others depth 1; then stage 0's shader where the depth is 1 alone
        (a depth test keeps the other pixels from running it at all)."""
        samples = (self.allocated["soft_samples"], self.allocated["soft_sample_points"])
        self._draw(ctx, frame, ctx.pool.framebuffer(list(samples)), uniforms, defines={"LIGHT_STAGE": 1},
                   blend=False)
        fbo = ctx.pool.framebuffer(acc, self.allocated["soft_fallback"])
        ctx.gl.enable(moderngl.DEPTH_TEST)
        try:
            fbo.depth_mask = True
            ctx.gl.depth_func = "1"  # stage 2 writes every pixel's depth
            self._draw(ctx, frame, fbo, uniforms, samples, {"LIGHT_STAGE": 2})
            fbo.depth_mask = False
            ctx.gl.depth_func = "<"  # the full-screen triangle's 0.5 passes where 1 was written
            self._draw(ctx, frame, fbo, uniforms)
        finally:
            fbo.depth_mask = True
            ctx.gl.disable(moderngl.DEPTH_TEST)

    def _draw(self, ctx, frame, fbo, uniforms: dict, samples=(), defines=None, blend: bool = True) -> None:
        """One full-screen draw of the light's program (with `defines`) into `fbo`, added to what
        it holds unless `blend` is off; `samples`: stage 1's targets, for stage 2."""
        fbo.use()
        if blend:
            ctx.gl.enable(moderngl.BLEND)
            ctx.gl.blend_func = moderngl.ONE, moderngl.ONE
        prog = ctx.program(self.stages, defines)
        set_uniforms(prog, uniforms)
        ctx.bind_textures(prog, frame, UNITS)
        for unit, (name, tex) in enumerate(zip(("u_samples", "u_sample_points"), samples), SAMPLE_UNIT):
            tex.use(unit)
            prog[name].value = unit
        ctx.geometry.fullscreen(prog)
        ctx.gl.disable(moderngl.BLEND)

    def _uniforms(self, ctx, frame, knobs, block: int) -> dict:
        light = self.light
        fr = frame.frusta[light.name]
        # What the light is (its kind, extent, axis) is its own to say (lights/types.py).
        return {**light.uniforms(fr), **fr.uniforms(),
                # Only a soft shadow's pixels are worth skipping: for a hard one (one texel read)
                # the test over the other lights costs more than it saves (brute force's 64
                # lights: 1.3 times the visibility). The renderer may turn the skip off (the
                # tests compare).
                **(other_lights(light, frame.lights) if ctx.skip_unreached and self.soft
                   else {"u_other_count": 0}),
                **knobs.uniforms(),
                # The screen's contact check (glsl/common/screen_contact.glsl) is the step's own
                # soft test's: a hard light's exact test goes without, as the batch of hard
                # lights does (passes/hard_batch.py), so that a hard light's V is the same
                # drawn either way; what a hard shadow gets wrong is bounded by its share.
                **({} if self.area else {"u_screen_contact": 0}),
                "u_sat_scale": frame.values.get("sat_scale", 1.0),
                "u_sat_range": frame.values.get("sat_range", (-1.0, 1.0)),
                "u_block": block,
                "u_view_proj": frame.camera["view_proj"],
                "u_camera_position": tuple(float(x) for x in frame.camera["position"])}
