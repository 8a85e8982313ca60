"""The camera's view of the scene: position, normal and albedo of the visible surface point per
pixel. Each light's pass shades from it, so every step tests the same points."""

import moderngl

from lesson_app.gpu.geometry import set_uniforms
from lesson_app.gpu.textures import Target
from lesson_app.passes.base import Pass


class GBufferPass(Pass):
    def __init__(self, ctx):
        super().__init__("gbuffer", "gbuffer", ("scene", "camera"),
                         ("gbuffer_position", "gbuffer_normal", "gbuffer_albedo"))

    def targets(self, ctx):
        return [*(Target(name) for name in self.output_names), Target("gbuffer_depth", kind="depth")]

    def run(self, ctx, frame):
        targets = [self.allocated[name] for name in self.output_names]
        fbo = ctx.pool.framebuffer(targets, self.allocated["gbuffer_depth"])
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.gl.enable(moderngl.DEPTH_TEST)
        ctx.gl.disable(moderngl.CULL_FACE)
        prog = ctx.program({"vert": "common/scene.vert", "frag": "common/gbuffer.frag"})
        prog["u_view_proj"].write(frame.camera["view_proj"].astype("f4").tobytes())
        for obj, mesh, world in frame.instances:
            set_uniforms(prog, {"u_model": world, "u_albedo": tuple(obj.albedo)})
            ctx.geometry.draw(prog, mesh)
        frame.targets.update(zip(self.output_names, targets))
