"""The frame: radiance of the lights plus ambient, the background (a colour or the environment
map), V in alpha; and what is shown, after exposure and tone mapping."""

import moderngl
import numpy as np

from lesson_app.gpu.geometry import set_uniforms
from lesson_app.gpu.textures import Target
from lesson_app.passes.base import Pass
from lesson_app.passes.light import ACCUMULATOR_TARGETS, ACCUMULATORS



class ComposePass(Pass):
    def __init__(self, ctx, inset_light: str | None = None, lit: bool = True):
        """`inset_light`: the light whose shadow map the debug view shows (the first shadowed
        one, the scene's key light), read only while that view is on; `lit`: whether any light
        pass fills the accumulators (else this pass clears them itself)."""
        inset = (("shadow_map", inset_light),) if (
            inset_light is not None and ctx.knobs.values.get("debug_view") == "shadow_map") else ()
        acc = ACCUMULATORS[:2]
        env = ("env", "env_borders") if ctx.uses_environment else ()  # passes/environment.py's
        super().__init__("compose", "compose",
                         ("gbuffer_position", "gbuffer_albedo", *(acc if lit else ()), *inset, *env),
                         ("color", "display", *(() if lit else ACCUMULATORS)))
        self.lit = lit

    def targets(self, ctx):
        # A scene without lights: this pass clears the accumulators the light passes would fill.
        return [Target("color"), Target("display"), *(() if self.lit else ACCUMULATOR_TARGETS)]

    def run(self, ctx, frame):
        out = [self.allocated[name] for name in ("color", "display")]
        fbo = ctx.pool.framebuffer(out)
        ctx.gl.disable(moderngl.DEPTH_TEST)
        if "radiance" not in frame.targets:  # a scene without lights: clear the accumulators
            acc = [self.allocated[n] for n in ACCUMULATORS]
            ctx.pool.framebuffer(acc).clear(0.0, 0.0, 0.0, 0.0)
            frame.targets.update(zip(ACCUMULATORS, acc))
        prog = ctx.program({"vert": "common/fullscreen.vert", "frag": "common/compose.frag"})
        knobs = ctx.knobs.values
        env = frame.environment
        # The step's enums as their index among their declared choices, which the shader compares
        # with the choices' #defines (knobs.py); a step without the knob: 0, its first choice.
        choice = {n: k.uniform_value(knobs[n]) for n, k in ctx.knobs.knobs.items() if k.type == "enum"}
        uniforms = {
            "u_background": tuple(ctx.scene.background),
            # The environment steps are lit by the map alone: no ambient guess on top.
            "u_ambient": 0.0 if env else ctx.scene.ambient,
            "u_debug_view": choice.get("debug_view", 0),
            "u_exposure": float(knobs.get("exposure", 0.0)),
            "u_tonemap": choice.get("tonemap", 0),
            "u_has_env": int(env is not None),
            "u_show_split": int(bool(knobs.get("show_split", False))),
            "u_inv_view_proj": np.linalg.inv(frame.camera["view_proj"]),
            "u_camera_position": tuple(frame.camera["position"]),
        }
        set_uniforms(prog, uniforms)
        ctx.bind_textures(prog, frame, {"u_radiance": "radiance", "u_visibility": "visibility",
                                      "u_gbuffer_position": "gbuffer_position",
                                      "u_gbuffer_albedo": "gbuffer_albedo", "u_shadow_map": "shadow_map",
                                      "u_env": "env", "u_env_borders": "env_borders"})
        fbo.use()
        ctx.geometry.fullscreen(prog)
        frame.targets.update(zip(("color", "display"), out))
