"""CSM pass 3 (slide 2.3.3): filter the basis images, which is the whole point of separating
d from z: any linear filter applies before the test.

- blur: separable box or Gaussian of k texels (two passes, x then y); O(k) per texel.
- sat: a summed-area table in fixed point (glsl/common/sat.glsl says why), built by compute
  shaders (one invocation per row, then per column) on OpenGL 4.3+, by recursive doubling in
  fragment shaders below that (Hensley et al. 2005); any box per pixel at O(1).
- mip: a mip chain of the basis, looked up trilinearly at the level of the kernel's size:
  anti-aliasing at a distance for the cost of one lookup."""

from __future__ import annotations

import math

import moderngl

from lesson_app.gpu.geometry import set_uniforms
from lesson_app.gpu.textures import Target
from lesson_app.passes.base import Pass
from lesson_app.passes.basis import basis_target

_LAYERED = {"vert": "common/layered.vert", "geom": "common/layered.geom"}


def sat_scale(width: int, height: int) -> float:
    """The fixed-point scale: the largest S with S * texels < 2^32, so that every box sum,
    the whole map included, is exact in wrapping uint arithmetic; at most 2^22, so that the
    shaders' float32 (v + 1) / 2 * S + 1/2 is exact and never rounds past S (below 1024
    texels it could, and a table of ones would wrap to 0). Maps of 64^2 and more are below
    the cap: their S is unchanged."""
    return float(min((2 ** 32 - 1) // (width * height), 2 ** 22))


class FilterPass(Pass):
    def __init__(self, ctx, light, source: str = "basis"):
        mode = ctx.knobs["filter"]
        out = "sat" if mode == "sat" else "filtered"
        super().__init__(f"filter[{light.name}]", "filter", ((source, light.name),), ((out, light.name),),
                         knobs_read=("shadow_map_size", *ctx.step.basis.names, "filter",
                                     "kernel", "kernel_shape"), light=light)
        self.source = source

    def targets(self, ctx):
        """The blur's two passes' images, stored as the basis is; the SAT in fixed point (and the
        compute path's work buffer, or the fragment path's ping-pong table); the mip chain is
        built in the basis images themselves."""
        mode, src = ctx.knobs["filter"], self.source
        if mode == "blur":
            return [basis_target(ctx, self.light, f"{src}_blur_x"), basis_target(ctx, self.light, f"{src}_filtered")]
        if mode != "sat":
            return []
        layers = basis_target(ctx, self.light, src).layers
        table = Target(f"{src}_sat", "shadow_map_size", 4, "u4", layers=layers, per_light=True)
        if ctx.gpu.compute:
            return [table, Target(f"{src}_sat_work", "shadow_map_size", 4, "u4", layers=layers,
                                  kind="buffer", per_light=True)]
        return [table, Target(f"{src}_sat_pong", "shadow_map_size", 4, "u4", layers=layers, per_light=True)]

    def programs(self, ctx):
        """The blur's program; the SAT's compute shaders (rows, columns), or below OpenGL 4.3
        its fragment programs (quantise, double); the mip chain needs none."""
        shaders, mode = ctx.step.shaders, ctx.knobs["filter"]
        if mode == "blur":
            return [({**_LAYERED, "frag": shaders["blur"]}, None)]
        if mode == "sat" and ctx.gpu.compute:
            return [({"comp": shaders["sat_rows"]}, None), ({"comp": shaders["sat_cols"]}, None)]
        if mode == "sat":
            return [({**_LAYERED, "frag": shaders["sat_quantise"]}, None),
                    ({**_LAYERED, "frag": shaders["sat_double"]}, None)]
        return []

    def run(self, ctx, frame):
        mode = ctx.knobs["filter"]
        {"blur": self._blur, "sat": self.summed_area_table, "mip": self._mip}[mode](ctx, frame)

    # -- blur -----------------------------------------------------------------------------------
    def _blur(self, ctx, frame):
        src = frame.targets[self.source]
        layers = src.size[2]
        tmp, out = self.allocated[f"{self.source}_blur_x"], self.allocated[f"{self.source}_filtered"]
        prog = ctx.program(*self.programs(ctx)[0])
        set_uniforms(prog, ctx.knobs_for(self.light).uniforms())
        for source, target, direction in ((src, tmp, (1, 0)), (tmp, out, (0, 1))):
            ctx.pool.framebuffer([target]).use()
            source.use(0)
            set_uniforms(prog, {"u_source": 0, "u_direction": direction})
            ctx.geometry.layered(prog, layers)
        frame.targets["filtered"] = out

    # -- summed-area table ----------------------------------------------------------------------
    def summed_area_table(self, ctx, frame):
        src = frame.targets[self.source]
        (w, h), layers = src.size[:2], src.size[2]
        scale = sat_scale(w, h)
        # The fixed point covers the values' declared range (the step's [basis] range): a value
        # outside it would be clamped, so the step declares where its values lie.
        value_range = ctx.step.basis_layout(ctx.knobs).value_range
        table = self.allocated[f"{self.source}_sat"]
        if ctx.gpu.compute:
            # Built in a storage buffer, then copied into the table (glsl/03_csm/sat_rows.comp).
            work = self.allocated[f"{self.source}_sat_work"]
            rows, cols = (ctx.program(*spec) for spec in self.programs(ctx))
            src.use(0)  # read through a sampler: any channel count and format
            work.bind_to_storage_buffer(0)
            set_uniforms(rows, {"u_source": 0, "u_sat_scale": scale, "u_sat_range": value_range})
            rows.run(math.ceil(h / 64), layers, 1)
            ctx.gl.memory_barrier()
            set_uniforms(cols, {"u_size": (w, h, layers)})
            cols.run(math.ceil(w / 64), layers, 1)
            ctx.gl.memory_barrier()
            table.write(work)
        else:
            table = self._sat_doubling(ctx, src, table, scale, value_range, layers)
        frame.targets["sat"] = table
        frame.values["sat_scale"] = scale
        frame.values["sat_range"] = value_range

    def _sat_doubling(self, ctx, src, table, scale, value_range, layers):
        size = src.size[:2]
        other = self.allocated[f"{self.source}_sat_pong"]
        quantise, double = (ctx.program(*spec) for spec in self.programs(ctx))
        ctx.pool.framebuffer([table]).use()
        src.use(0)
        set_uniforms(quantise, {"u_source": 0, "u_sat_scale": scale, "u_sat_range": value_range})
        ctx.geometry.layered(quantise, layers)
        a, b = table, other
        for axis, n in ((0, size[0]), (1, size[1])):
            step = 1
            while step < n:
                ctx.pool.framebuffer([b]).use()
                a.use(0)
                set_uniforms(double, {"u_table": 0, "u_offset": (step, 0) if axis == 0 else (0, step)})
                ctx.geometry.layered(double, layers)
                a, b = b, a
                step *= 2
        return a

    # -- mip-maps -------------------------------------------------------------------------------
    def _mip(self, ctx, frame):
        src = frame.targets[self.source]
        src.build_mipmaps()
        src.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        frame.targets["filtered"] = src
