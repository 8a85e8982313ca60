"""The frame code both front ends call: the headless CLI and the window render a step of a scene
through `Renderer.render(t)`; the window only adds input, UI and presentation."""

from __future__ import annotations

import dataclasses

import moderngl
import numpy as np
from pyrr import matrix44

from lesson_app.gpu.context import Gpu
from lesson_app.gpu.geometry import Geometry
from lesson_app.gpu.textures import TexturePool
from lesson_app.knobs import KnobValues
from lesson_app.graph import FrameGraph, casters_in_frustum
from lesson_app.lights import budget, frustum, split_store
from lesson_app.lights.environment import DEFAULT_ENVIRONMENT, EnvironmentCache, area_lights
from lesson_app.lights.light_groups import LightGroups, group
from lesson_app.lights.split import SPLITS
from lesson_app.lights.volumes import bounds_of, scene_boxes
from lesson_app.passes.base import Frame, Pass
from lesson_app.passes.basis import BasisPass
from lesson_app.passes.filters import FilterPass
from lesson_app.passes.compose import ComposePass
from lesson_app.passes.context import PassContext
from lesson_app.passes.depth import DepthPass
from lesson_app.passes.gbuffer import GBufferPass
from lesson_app.passes.hard_batch import BatchDepthPass, BatchLightPass, batches
from lesson_app.passes.light import UNSHADOWED, LightPass
from lesson_app.scene.format import Scene
from lesson_app.steps import Step


class FrameInterrupted(Exception):
    """A frame stopped between passes because its caller asked (Renderer.render's interrupt)."""


# GL sampler types, for placeholders of the right kind (GL forbids two sampler types on a unit).
_SAMPLER_2D, _SAMPLER_2D_ARRAY, _USAMPLER_2D_ARRAY, _SAMPLER_CUBE = 0x8B5E, 0x8DC1, 0x8DD7, 0x8B60
# A pass asked to answer within itself (an interrupt given) draws in bands of about this many
# pixels, asking between them: a shading pass of seconds at full size answers in tenths.
BAND_PIXELS = 1 << 15
# The passes a step may name that run once per shadow-casting light, in this order.
PER_LIGHT = {"depth": DepthPass, "basis": BasisPass, "filter": FilterPass}


class Renderer:
    def __init__(self, gpu: Gpu, scene: Scene, step: Step, knobs: KnobValues | None = None,
                 size: tuple[int, int] = (960, 540), cache: bool = True):
        self.gpu, self.ctx = gpu, gpu.ctx
        self.geometry = Geometry(self.ctx)
        self.pool = TexturePool(self.ctx)
        self._programs: dict = {}
        self.pass_uniforms: dict[str, set] = {}  # pass -> the uniforms its programs read, last run
        self._using: set | None = None  # while a pass runs: the uniforms of its programs
        self._dummy = None
        self.env_cache = EnvironmentCache()
        self._groups = None  # (split, knob values, its LightGroups): grouped once per split
        self.graph = FrameGraph(cache)
        self.context = PassContext(self)  # all a pass sees of the renderer
        self.scene = scene
        self.size = tuple(size)
        self.boxes = scene_boxes(scene)  # what the light frusta are fitted to
        self.bounds = bounds_of(self.boxes)  # Scene.bounds(), without sampling the animation again
        self._frusta: dict = {}
        # A light pass skips the pixels it cannot reach where another light does (passes/light.py);
        # off, every pixel runs the step's visibility (the tests compare the two).
        self.skip_unreached = True
        self._light_knobs: dict = {}  # light -> its knob view, this frame's (knobs_for)
        self._hard: set = set()  # lights this frame's budget shadows hard
        self._batches: list = []  # this frame's batches of hard lights (batched)
        # At most this many lights a frame (None: all): a window's preview while the view moves.
        self.light_limit: int | None = None
        self.offered: list = []  # the lights the last frame had before the limit
        # Keep each light's frustum as last fitted while the camera moves (a preview: its
        # shadow passes stay cached); the first frame without it fits them to the camera again.
        self.hold_frusta = False
        # The hard lights at infinity whose test is the exact one, drawn as batches (one depth
        # atlas, one screen pass: passes/hard_batch.py); off, a depth and a light pass per light
        # (the same picture: the tests compare the two).
        self.batch_hard_lights = True
        self.set_step(step, knobs)

    # -- configuration --------------------------------------------------------------------------
    def set_step(self, step: Step, knobs: KnobValues | None = None) -> None:
        self.step = step
        self.knobs = knobs if knobs is not None else step.knob_values()
        self.program(step.program)  # compile now: a broken shader is reported before any frame

    def program(self, stages: dict, defines: dict | None = None):
        # The step's enums by name (knobs.Knob.defines), then the caller's own.
        defines = {**self.step.defines, **(defines or {})}
        key = (tuple(sorted(stages.items())), tuple(sorted(defines.items())))
        prog = self._programs.get(key)
        if prog is None:
            prog = self._programs[key] = self.gpu.shaders.program(self.ctx, stages, defines)
        if self._using is not None:
            self._using.update(prog)
        return prog

    def compute(self, rel: str, defines: dict | None = None):
        defines = {**self.step.defines, **(defines or {})}
        key = (("comp", rel),), tuple(sorted(defines.items()))
        prog = self._programs.get(key)
        if prog is None:
            prog = self._programs[key] = self.gpu.shaders.compute(self.ctx, rel, defines)
        if self._using is not None:
            self._using.update(prog)
        return prog

    def reload_shaders(self) -> None:
        """Recompile every program from its files. On an error the old programs stay, the new
        ones compiled so far are released, and the ShaderError propagates (the window shows it
        and keeps drawing)."""
        fresh = {}
        try:
            for key in self._programs:
                stages, defines = dict(key[0]), dict(key[1])
                fresh[key] = (self.gpu.shaders.compute(self.ctx, stages["comp"], defines) if "comp" in stages
                              else self.gpu.shaders.program(self.ctx, stages, defines))
        except Exception:
            for prog in fresh.values():
                prog.release()
            raise
        for old in self._programs.values():
            if isinstance(old, moderngl.Program):
                self.geometry.forget_program(old)
            old.release()
        self._programs = fresh
        self.graph.forget()  # what the old shaders drew is not what the new ones would

    def shader_files(self) -> set:
        return {f for p in self._programs.values() for f in p.extra["files"]}

    def live_uniforms(self) -> set[str]:
        """Every uniform the programs built so far read (the compiler drops the others)."""
        return {name for prog in self._programs.values() for name in prog}

    # -- per-frame helpers ----------------------------------------------------------------------
    def bind_textures(self, prog, frame: Frame, units: dict[str, str]) -> None:
        """Bind the running pass's resources to sampler uniforms, one unit each. A sampler whose
        resource the pass does not read (or no pass produced this frame) gets a 1x1 texture of
        its own type holding 1.0 (no caster: fully lit), never a stale target or a unit shared
        with a sampler of another type."""
        unit = 0
        for uniform, target in units.items():
            if uniform not in prog:
                continue
            tex = frame.targets.get(target) if frame.targets.declares(target) else None
            if tex is None:
                tex = self._placeholder(prog[uniform].gl_type)
            tex.use(unit)
            prog[uniform].value = unit
            unit += 1

    def _placeholder(self, gl_type: int):
        if self._dummy is None:
            one = np.ones(4, "f4").tobytes()
            self._dummy = {
                _SAMPLER_2D: self.ctx.texture((1, 1), 4, one, dtype="f4"),
                _SAMPLER_2D_ARRAY: self.ctx.texture_array((1, 1, 1), 4, one, dtype="f4"),
                _USAMPLER_2D_ARRAY: self.ctx.texture_array((1, 1, 1), 4, np.zeros(4, "u4").tobytes(), dtype="u4"),
                _SAMPLER_CUBE: self.ctx.texture_cube((1, 1), 4, np.zeros(24, "f4").tobytes(), dtype="f4"),
            }
        return self._dummy[gl_type]

    def camera(self) -> dict:
        cam = self.scene.camera
        w, h = self.size
        centre = self.bounds.mean(0)
        radius = np.linalg.norm(self.bounds[1] - self.bounds[0]) / 2
        dist = np.linalg.norm(centre - cam.position)
        near = max(0.02, dist - radius - 0.1) if dist > radius else 0.02
        far = dist + radius + 1.0
        view = matrix44.create_look_at(cam.position, cam.target, cam.up)
        proj = matrix44.create_perspective_projection(cam.fov, w / h, near, far)
        return {"view": view, "proj": proj, "view_proj": view @ proj, "position": cam.position}

    def frusta(self, lights: list, camera: np.ndarray) -> dict:
        """Each light's frustum, fitted to what this camera sees: a pure function of the light
        and the camera (the scene's boxes are fixed), kept from the last frame, since fitting
        costs about 3 ms a light in Python and a still camera changes nothing."""
        seen = camera.tobytes()
        kept, out = {}, {}
        for light in lights:
            key = (repr(light), seen)
            if key not in self._frusta and self.hold_frusta:  # the light's, fitted to an earlier camera
                key = next((k for k in self._frusta if k[0] == key[0]), key)
            kept[key] = self._frusta.get(key) or frustum.fit(light, self.boxes, camera)
            out[light.name] = kept[key]
        self._frusta = kept  # this frame's only: as many as there are lights
        return out

    def passes(self, lights: list) -> tuple[list, list]:
        """This frame's passes, in order: the camera's G-buffer; for each light the step's
        shadow passes (when it casts shadows: depth map, basis, filter) and its visibility and
        shading, which reads what the last of them wrote (and the depth map); the composition.
        And the passes the step names that the scene does not call for, as (name, kind, why)."""
        out = [GBufferPass(self.context)]
        skipped = []
        inset = None  # the debug view's shadow map: the first shadowed light's
        batched = self._batches  # this frame's batches of hard lights (render: Renderer.batched)
        for b in batched:
            out += [BatchDepthPass(self.context, b), BatchLightPass(self.context, b, first=(len(out) == 1))]
            for light in b.lights:
                why = "hard light" if light.hard else "budget: too little light for a soft shadow"
                skipped += [(f"{k}[{light.name}]", k, f"{why}: " + (
                    f"drawn in {k}[{b.name}]" if k in ("depth", "visibility") else "exact binary test instead"))
                    for k in (*PER_LIGHT, "visibility") if k in self.step.passes]
        in_batch = {l.name for b in batched for l in b.lights}
        for light in (l for l in lights if l.name not in in_batch):
            kinds = [k for k in PER_LIGHT if k in self.step.passes] if light.casts_shadows else []
            program = self.step.program
            if not light.casts_shadows:
                program = UNSHADOWED
                skipped += [(f"{k}[{light.name}]", k, "light casts no shadows") for k in PER_LIGHT
                            if k in self.step.passes]
            elif (light.hard or light.name in self._hard) and "basis" in kinds:
                # A light of no extent has hard shadows: the exact binary test of step 1 is
                # both cheaper and right, so no basis images, filters or blocker search. So is a
                # light the budget shadows hard (too little of the light for a soft shadow).
                why = "hard light" if light.hard else "budget: too little light for a soft shadow"
                skipped += [(f"{k}[{light.name}]", k, f"{why}: exact binary test instead")
                            for k in kinds if k != "depth"]
                kinds = ["depth"]
                program = {"vert": "common/fullscreen.vert", "frag": self.step.shaders["exact"]}
            shadow = [PER_LIGHT[kind](self.context, light) for kind in kinds]
            out += shadow
            reads = {name for p in shadow[-1:] for name in p.output_names} | (
                {"shadow_map"} if shadow else set())
            if shadow and inset is None:
                inset = light.name
            out.append(LightPass(self.context, light, first=(len(out) == 1 + len(shadow)), program=program,
                                 reads=tuple(sorted(reads)),
                                 area=program is self.step.program and not light.hard))
        out.append(ComposePass(self.context, inset_light=inset, lit=bool(lights)))
        return out, skipped

    def batched(self, lights: list) -> list:
        """The batches (passes/hard_batch.py) of this frame's lights that a batch draws as their
        own passes would: shadowed, at infinity, with hard shadows (no extent, or the budget's
        exact test) under the step's exact test; two at least. None while the debug view shows
        a light's own depth map."""
        if not self.batch_hard_lights or "depth" not in self.step.passes or \
                self.knobs.values.get("debug_view") == "shadow_map":
            return []
        exact = self.step.shaders.get("exact")
        own_test = self.step.program.get("frag") == exact  # the step's test is the exact one
        chosen = [l for l in lights if l.casts_shadows and l.distant_cap() is not None
                  and (own_test or ("basis" in self.step.passes and exact
                                    and (l.hard or l.name in self._hard)))]
        if len(chosen) < 2:
            return []
        sizes = [int(self.knobs_for(l)["shadow_map_size"]) for l in chosen]
        return batches(chosen, sizes)

    def effective_light(self, light):
        """The light as this step sees it: a light with an extent (a rect light, a directional
        light with an angular size) scaled by the `light_size` knob where the step has one (the
        steps before it render a rect light's map from its centre and ignore its extent)."""
        if not light.sizable or "light_size" not in self.knobs.values:
            return light
        return light.scaled(float(self.knobs["light_size"]))

    def light_budget(self, lights: list) -> list:
        """Each shadowed light's own map size and M (lights/budget.py) where the step's
        `light_budget` knob is on; [] where every light takes the step's knob values. The
        shares are of all the lights this frame was offered (brightest_lights), so that a light
        shaded alone or among a preview's few gets what it gets among the others."""
        if not self.knobs.values.get("light_budget"):
            return []
        shadowed = [l for l in (self.offered or lights) if l.casts_shadows]
        if not shadowed:
            return []
        k = self.knobs
        shaded = {l.name for l in lights}
        return [b for b in budget.plan(shadowed, int(k["shadow_map_size"]), int(k["M"]),
                                       int(k.values.get("blocker_M", k["M"]))) if b.name in shaded]

    def knobs_for(self, light) -> KnobValues:
        """The knob values a light's passes read: the step's, or the light's own settings from
        this frame's budget (a view of the step's with its map size and M replaced)."""
        if light is None:
            return self.knobs
        return self._light_knobs.get(light.name, self.knobs)

    # -- environment ----------------------------------------------------------------------------
    @property
    def uses_environment(self) -> bool:
        return "split" in self.step.passes

    def environment(self):
        """(light, map, split, cached) for the environment steps; the split is computed once per
        map, threshold and splitter (lights/split.py keeps it) and timed as the `split` pass."""
        env_light = self.scene.environment_light() or DEFAULT_ENVIRONMENT
        env = self.env_cache.load(env_light.map, env_light.sanitize)
        split, cached = SPLITS.get(env, float(self.knobs["threshold"]), self.knobs["splitter"])
        return env_light, env, split, cached

    def frame_lights(self, frame: Frame) -> list:
        """The lights this frame shades with: the scene's own (environment lights aside), or,
        in the environment steps, the split's area lights (and only those)."""
        if not self.uses_environment:
            return self.brightest_lights([self.effective_light(l) for l in self.scene.direct_lights()])
        with self.gpu.timer.measure("split", frame.ms):
            env_light, env, split, cached = self.environment()
            groups = self.light_groups(split, env)
        frame.ran.append((Pass("split", "split", ("environment",), ("area_lights",)),
                          "cached" if cached else "ran",
                          f"{len(split.lights)} lights from {env.name}, t = {split.threshold}"
                          + (" (cached)" if cached is True else
                             f" (read from the disk cache, {split_store.folder()})" if cached == "disk" else "")
                          + (f": {groups.describe()}" if groups.merged or groups.cut[0] else "")))
        frame.environment = (env_light, env, split)
        frame.light_groups = groups
        return self.brightest_lights([self.effective_light(l) for l in area_lights(env_light, groups.lights)])

    def light_groups(self, split, env) -> LightGroups:
        """The split's lights sized by what they buy where the step has the knobs
        (lights/light_groups.py: `rest_share` and its kin merge the dim ones, `cut_error` cuts
        the wide bright ones), else every light of the split on its own."""
        v = self.knobs.values
        key = (float(v.get("rest_share", 0.0)), int(v.get("max_lights", len(split.lights))),
               float(v.get("merge_error", 0.0)), float(v.get("cut_error", 0.0)))
        kept = self._groups
        if kept is None or kept[0] is not split or kept[1] != key:  # once per split and knobs
            kept = self._groups = (split, key, group(split, *key, env=env))
        return kept[2]

    @property
    def lights_offered(self) -> int:
        return len(self.offered)

    def brightest_lights(self, lights: list) -> list:
        """The brightest `light_limit` of the lights, their colours scaled so that together
        they give the light all of them give (a preview keeps the picture's exposure)."""
        self.offered = lights
        if self.light_limit is None or len(lights) <= self.light_limit:
            return lights
        power = [np.asarray(l.radiance, np.float64) for l in lights]
        kept = sorted(range(len(lights)), key=lambda i: -float(power[i].mean()))[: max(self.light_limit, 1)]
        gain = np.sum(power, axis=0) / np.maximum(np.sum([power[i] for i in kept], axis=0), 1e-12)
        return [dataclasses.replace(lights[i], color=np.asarray(lights[i].color, np.float64) * gain)
                for i in sorted(kept)]

    def render(self, t: float = 0.0, interrupt=None) -> Frame:
        """One frame at time t. `interrupt`, if given, is asked between passes (a step-6 frame
        runs a pass or three per light): when it says True the frame stops there and
        FrameInterrupted is raised, so that a window can answer a key within one pass, not one
        frame. The graph then forgets its cache: a light's targets may be half drawn."""
        frame = Frame(t=float(t), size=self.size, instances=self.scene.instances(float(t)),
                      frusta={}, camera=self.camera())
        lights = self.frame_lights(frame)
        frame.frusta = self.frusta(lights, frame.camera["view_proj"])
        frame.lights = lights
        frame.budget = self.light_budget(lights)
        self._light_knobs = {b.name: self.knobs.view(b.knobs()) for b in frame.budget}
        self._hard = {b.name for b in frame.budget if b.hard}
        frame.caster_sets = {l.name: casters_in_frustum(frame.instances, frame.frusta[l.name])
                             for l in lights if l.casts_shadows}
        self._batches = self.batched(lights)  # once a frame: the casters and passes read it
        for b in self._batches:  # a batch's casters: those of any of its lights
            frame.caster_sets[b.name] = list({id(c): c for l in b.lights
                                              for c in frame.caster_sets[l.name]}.values())
        passes, skipped = self.passes(lights)
        self.ctx.viewport = (0, 0, *self.size)
        plan = self.graph.plan(self, frame, passes)

        def stop(where: str) -> None:
            if interrupt():
                self.graph.forget()
                self.ctx.disable(moderngl.BLEND)  # a pass stopped within it leaves none on
                # Leave no pass's framebuffer bound: the next frame's viewport would be set on
                # it (moderngl keeps a viewport per framebuffer) and a map drawn in a corner.
                self.pool.park()
                raise FrameInterrupted(f"frame at t = {t} stopped {where}")

        for p, status, reason in plan:
            if interrupt is not None:
                stop(f"before {p.name}")
            if status == "ran":
                self._using = set()
                if interrupt is not None and p.kind == "visibility":  # the long screen-space one
                    rows = max(8, BAND_PIXELS // max(self.size[0], 1))
                    self.geometry.bands = (rows, lambda name=p.name: stop(f"within {name}"))
                try:
                    with self.gpu.timer.measure(p.name, frame.ms), frame.running(p):
                        p.run(self.context, frame)
                finally:
                    self.pass_uniforms[p.name], self._using = self._using, None
                    self.geometry.bands = None
                self.graph.remember(self, frame, p)
            elif status == "cached":
                self.graph.restore(frame, p)
            frame.ran.append((p, status, reason))
        for name, kind, reason in skipped:
            frame.ran.append((Pass(name, kind, (), ()), "skipped", reason))
        self.pool.end_frame()
        frame.peak_bytes = self.pool.peak_bytes
        return frame

    def release(self) -> None:
        """Free every GL object this renderer made: targets, programs, buffers, placeholders."""
        self.pool.release_all()
        for prog in self._programs.values():
            if isinstance(prog, moderngl.Program):
                self.geometry.forget_program(prog)
            prog.release()
        self._programs.clear()
        self.geometry.release()
        for tex in (self._dummy or {}).values():
            tex.release()
        self._dummy = None
        self.env_cache.release()
