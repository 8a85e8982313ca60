"""Pass 2 of the filtered tests (CSM, slide 2.3.3, and the methods after it): the basis images
of the depth map, the functions of z that the filter pass filters (CSM's cos(c_k z), sin(c_k z);
a moment method's powers of z), in a texture array laid out as the step declares in its
[basis] table (lesson_app/basis_layout.py), all layers in one layered draw."""

from lesson_app.gpu.geometry import set_uniforms
from lesson_app.gpu.textures import Target
from lesson_app.passes.base import Pass


class BasisPass(Pass):
    def __init__(self, ctx, light):
        super().__init__(f"basis[{light.name}]", "basis", (("shadow_map", light.name),),
                         (("basis", light.name),),
                         knobs_read=("shadow_map_size", *ctx.step.basis.names), light=light)

    def programs(self, ctx):
        return [({"vert": "common/layered.vert", "geom": "common/layered.geom",
                  "frag": ctx.step.shaders["basis"]}, None)]

    def targets(self, ctx):
        return [basis_target(ctx, self.light, "basis")]

    def run(self, ctx, frame):
        knobs = ctx.knobs_for(self.light)  # the light's own map size and M, where it has them
        layout = ctx.step.basis_layout(knobs)
        basis = self.allocated["basis"]
        fbo = ctx.pool.framebuffer([basis])
        fbo.use()
        prog = ctx.program(*self.programs(ctx)[0])
        set_uniforms(prog, knobs.uniforms())
        ctx.bind_textures(prog, frame, {"u_shadow_map": "shadow_map"})
        ctx.geometry.layered(prog, layout.layers)
        frame.targets["basis"] = basis
        frame.values["basis_layout"] = layout


def basis_target(ctx, light, name: str) -> Target:
    """A texture array stored as the light's basis images are (the step's [basis] layout for the
    light's own knobs: its layers, channels and format, 16-bit included), at its map's size."""
    layout = ctx.step.basis_layout(ctx.knobs_for(light))
    return Target(name, "shadow_map_size", layout.components, layout.dtype, layers=layout.layers,
                  per_light=True)
