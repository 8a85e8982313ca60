"""The light's depth map (slide 2.3.1): linear light-space depth of the nearest caster per
texel, 1 (the far plane) where there is none. Objects with casts_shadows = false are left out."""

import moderngl

from lesson_app.gpu.geometry import set_uniforms
from lesson_app.passes.base import Pass


class DepthPass(Pass):
    def __init__(self, ctx, light):
        super().__init__(f"depth[{light.name}]", "depth", ("scene", ("frustum", light.name)),
                         (("shadow_map", light.name),), knobs_read=("shadow_map_size",), light=light)

    def run(self, ctx, frame):
        n = int(ctx.knobs_for(self.light)["shadow_map_size"])
        tex = ctx.pool.texture(self.target("shadow_map"), (n, n), 1, "f4")
        fbo = ctx.pool.framebuffer([tex], ctx.pool.depth("shadow_depth", (n, n)))
        fbo.use()
        fbo.clear(1.0, 1.0, 1.0, 1.0, depth=1.0)
        ctx.gl.enable(moderngl.DEPTH_TEST)
        ctx.gl.disable(moderngl.CULL_FACE)  # thin casters (the plane, the pole) cast from both sides
        prog = ctx.program({"vert": "common/depth.vert", "frag": "common/depth.frag"})
        set_uniforms(prog, frame.frusta[self.light.name].uniforms())
        for obj, mesh, world in frame.casters(self.light.name):
                set_uniforms(prog, {"u_model": world})
                ctx.geometry.draw(prog, mesh)
        frame.targets["shadow_map"] = tex
