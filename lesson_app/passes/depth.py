"""The light's depth map (slide 2.3.1): linear light-space depth of the nearest caster per
texel, 1 (the far plane) where there is none. Objects with casts_shadows = false are left out."""

import moderngl

from lesson_app.gpu.geometry import set_uniforms
from lesson_app.gpu.textures import Target
from lesson_app.passes.base import Pass

PROGRAM = {"vert": "common/depth.vert", "frag": "common/depth.frag"}


class DepthPass(Pass):
    def __init__(self, ctx, light):
        super().__init__(f"depth[{light.name}]", "depth", ("scene", ("frustum", light.name)),
                         (("shadow_map", light.name),), knobs_read=("shadow_map_size",), light=light)

    def programs(self, ctx):
        return [(PROGRAM, None)]

    def targets(self, ctx):
        # The map keeps the linear depth as a float (R32F); the depth buffer only orders the casters.
        return [Target("shadow_map", "shadow_map_size", 1, "f4", per_light=True),
                Target("shadow_depth", "shadow_map_size", kind="depth")]

    def run(self, ctx, frame):
        tex = self.allocated["shadow_map"]
        fbo = ctx.pool.framebuffer([tex], self.allocated["shadow_depth"])
        fbo.use()
        fbo.clear(1.0, 1.0, 1.0, 1.0, depth=1.0)
        ctx.gl.enable(moderngl.DEPTH_TEST)
        ctx.gl.disable(moderngl.CULL_FACE)  # thin casters (the plane, the pole) cast from both sides
        prog = ctx.program(PROGRAM)
        set_uniforms(prog, frame.frusta[self.light.name].uniforms())
        for obj, mesh, world in frame.casters(self.light.name):
                set_uniforms(prog, {"u_model": world})
                ctx.geometry.draw(prog, mesh)
        frame.targets["shadow_map"] = tex
