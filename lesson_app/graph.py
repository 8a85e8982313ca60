"""A frame as a graph of passes (docs/passes.md), in the manner of a render graph: built from
what the scene contains and what the step shows (Renderer.passes), checked, pruned to what
reaches the picture, and cached across frames, resource by resource.

- Resources are keyed by (name, light) (passes/base.py). Every resource a pass reads has a
  producer earlier in the frame, or is one the frame itself provides (EXTERNAL): else GraphError.
- A pass runs only if one of its outputs is read on the way to the marked outputs: the picture
  (`display`, `color`), and the shadow map the debug view shows (the compose pass declares it).
- A light's shadow passes (depth, basis, filter) keep their outputs from one frame to the next
  while nothing they depend on changes. Each pass is signed by what it reads: the light and its
  frustum (depth), the shadow casters inside that frustum (each caster's mesh and world matrix),
  the knobs it declares and those whose uniforms its programs read, the step's shaders, and the
  signatures of the resources it reads. So a still scene runs them on the first frame only; a
  changed filter kernel re-runs the filter and not the depth map or the basis; while the robot
  dances, only the lights that see it redo theirs. Keeping outputs costs memory per light, so
  this holds for up to PERSISTENT_LIGHTS shadowed lights; beyond that (an environment split) all
  lights share one set of targets, drawn over light after light: memory flat in the light count."""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np

from lesson_app.passes.base import Pass, key_text

# The default step 6 picture's soft lights (the stage map's spot, its soft box cut in four and a
# wide dim light) and the batch of its hard ones: their maps stay while the window's previews
# turn the camera (about 35 MB a soft light at 256^2, M = 8).
PERSISTENT_LIGHTS = 7
SHADOW_KINDS = ("depth", "basis", "filter")  # the passes whose outputs are kept across frames
FINAL = (("display", None), ("color", None))  # the marked outputs every frame has
# What the frame provides before any pass: the drawn instances, the camera, each light's frustum,
# the environment map (split and shown by the environment steps).
EXTERNAL = ("scene", "camera", "frustum", "environment")


class GraphError(ValueError):
    """A frame's passes do not form a graph: a read with no producer, two producers of one key."""


def casters_in_frustum(instances, frustum) -> list:
    """The shadow casters whose world bounding box meets the light's frustum (clip-space test
    on the box's corners: culled when all eight lie beyond one clip plane)."""
    out = []
    vp = frustum.view_proj
    for obj, mesh, world in instances:
        if not obj.casts_shadows:
            continue
        b = mesh.bounds
        corners = np.array([[x, y, z, 1.0] for x in b[:, 0] for y in b[:, 1] for z in b[:, 2]])
        c = corners @ world @ vp
        w = c[:, 3:4]
        outside = (c[:, :3] < -np.abs(w)).all(0) | (c[:, :3] > np.abs(w)).all(0)
        if not outside.any():
            out.append((obj, mesh, world))
    return out


def _shape(light):
    """The light as its shadow passes see it: its place, direction and extent, not its colour
    (a preview's brightest lights are scaled to keep the picture's exposure; their maps are the
    same)."""
    if dataclasses.is_dataclass(light) and hasattr(light, "color") and hasattr(light, "intensity"):
        return dataclasses.replace(light, color=np.zeros(3), intensity=0.0)
    return light


def _digest(*parts) -> str:
    h = hashlib.sha1()
    for part in parts:
        h.update(part.tobytes() if isinstance(part, np.ndarray) else repr(part).encode())
    return h.hexdigest()


class FrameGraph:
    def __init__(self, cache: bool = True):
        self.cache = cache
        self._memo: dict[str, tuple[str, dict, dict]] = {}  # pass -> (signature, outputs, values)
        self._signed: dict = {}  # resource key -> the signature of what this frame holds there

    # -- building ---------------------------------------------------------------------------------
    @staticmethod
    def check(passes: list) -> dict:
        """Each resource's producer; GraphError for a read nobody wrote before it, or a key
        written twice by passes that do not read it (a light pass adds into the radiance the
        ones before it wrote: it reads and writes it, an accumulation, not a second producer)."""
        producer: dict = {}
        for p in passes:
            for key in p.inputs:
                if key not in producer and key[0] not in EXTERNAL:
                    raise GraphError(f"pass {p.name} reads {key_text(key)}, which no pass before it writes")
            for key in p.outputs:
                if key in producer and key not in p.inputs:
                    raise GraphError(f"{key_text(key)} is written by both {producer[key].name} and {p.name}")
                producer[key] = p
        return producer

    @staticmethod
    def edges(passes: list) -> list[tuple[str, str, str]]:
        """(producer, resource, consumer) for every read of a produced resource, in frame order;
        an external resource's producer is 'frame'."""
        producer = {key: p.name for p in passes for key in p.outputs}
        return [(producer.get(key, "frame"), key_text(key), p.name) for p in passes for key in p.inputs]

    def prune(self, passes: list) -> tuple[list, list]:
        """(kept, pruned): back from the marked outputs, the passes whose outputs are read."""
        needed = set(FINAL)
        keep = []
        for p in reversed(passes):
            if set(p.outputs) & needed:
                keep.append(p)
                needed |= set(p.inputs)
        keep.reverse()
        return keep, [p for p in passes if p not in keep]

    # -- caching ----------------------------------------------------------------------------------
    def signature(self, renderer, frame, p) -> str:
        """What a shadow pass's outputs are a function of (the module docstring lists it)."""
        light, values = p.light, renderer.knobs_for(p.light)
        read = renderer.pass_uniforms.get(p.name, ())
        knobs = sorted({k for k in p.knobs_read if k in renderer.knobs.values}
                       | {k for k in renderer.knobs.values if f"u_{k}" in read})
        parts = [p.name, p.kind, renderer.step.id, sorted(renderer.step.shaders.items()),
                 sorted(renderer.step.defines.items()), repr(_shape(light)), renderer.gpu.compute,
                 [(k, values[k]) for k in knobs]]
        for key in p.inputs:
            if key[0] == "frustum":
                fr = frame.frusta[key[1]]
                parts += [fr.view, fr.proj]
            elif key[0] == "scene":
                casters = frame.caster_sets[p.light_name]
                parts += [[id(m) for _, m, _ in casters], *[w.astype(np.float64) for _, _, w in casters]]
            else:
                parts.append(self._signed.get(key))
        return _digest(*parts)

    def plan(self, renderer, frame, passes: list) -> list[tuple[Pass, str, str]]:
        """(pass, "ran" | "cached" | "skipped", reason) in order: checked, pruned, and each
        kept shadow pass cached when its signature is the one its outputs were drawn with and
        every shadow pass it reads from is cached too."""
        self.check(passes)
        keep, pruned = self.prune(passes)
        shadowed = {p.light_name for p in keep if p.kind in SHADOW_KINDS}
        persistent = self.cache and 0 < len(shadowed) <= PERSISTENT_LIGHTS
        self._signed = {}
        ran: set = set()  # keys (re)drawn this frame
        plan = []
        for p in keep:
            if p.kind not in SHADOW_KINDS:
                plan.append((p, "ran", ""))
                continue
            p.slot = f"[{p.light_name}]" if persistent else ""
            if not persistent:
                plan.append((p, "ran", "caching off" if not self.cache else
                             f"not kept: {len(shadowed)} shadowed lights share one set of targets"))
                continue
            sig = self.signature(renderer, frame, p)
            self._signed.update({key: sig for key in p.outputs})
            memo = self._memo.get(p.name)
            upstream = [key for key in p.inputs if key in ran]
            if memo is not None and memo[0] == sig and not upstream:
                plan.append((p, "cached", "what it reads is unchanged"))
                continue
            why = ("first frame" if memo is None else
                   f"{key_text(upstream[0])} was redrawn" if upstream else
                   "light, frustum, knobs or casters changed")
            plan.append((p, "ran", why))
            ran |= set(p.outputs)
        if not persistent:
            self._memo.clear()
        return plan + [(p, "skipped", "its output is not read") for p in pruned]

    def remember(self, renderer, frame, p) -> None:
        """After a kept shadow pass ran: its outputs, signed again now that the uniforms its
        programs read are known (what the passes after it are signed with)."""
        if p.kind not in SHADOW_KINDS or not p.slot:
            return
        sig = self.signature(renderer, frame, p)
        self._signed.update({key: sig for key in p.outputs})
        outputs = {key: frame.store[key] for key in p.outputs if key in frame.store}
        self._memo[p.name] = (sig, outputs, dict(frame.values))

    def restore(self, frame, p) -> None:
        """A cached pass: its outputs (and the values it handed on) from an earlier frame."""
        _, outputs, values = self._memo[p.name]
        for key, value in outputs.items():
            frame.put(key, value)
        frame.values.update(values)

    def forget(self) -> None:
        self._memo.clear()
        self._signed.clear()
