"""Headless rendering of one step: what `lesson-app render` and the walkthrough do, and what the
tests call. Input is validated before the GPU is touched, so bad input costs nothing."""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from lesson_app.gpu import context
from lesson_app.graph import FrameGraph
from lesson_app.passes.base import key_text
from lesson_app.images import to_srgb8
from lesson_app.renderer import Renderer
from lesson_app.job import Job, check_environment, parse_size  # what a render takes, importable here too


@dataclass
class Result:
    outputs: dict  # rgb, V, A, P
    ms: dict  # pass name -> ms
    clock: str
    passes: list = field(default_factory=list)
    peak_bytes: int = 0
    frame: object = None

    @property
    def total_ms(self) -> float:
        return float(sum(self.ms.values()))

    def srgb8(self) -> np.ndarray:
        return to_srgb8(self.outputs["display"])


_GPU = None


def shared_gpu():
    """One headless context per process (creating one costs ~100 ms on llvmpipe). Whether it
    uses compute shaders is settled when it is made (the GL version, LESSON_APP_NO_COMPUTE) and
    changed only for the length of a command, by `no_compute`."""
    global _GPU
    if _GPU is None:
        _GPU = context.headless()
    return _GPU


@contextmanager
def no_compute(off: bool = True):
    """The shared context with compute shaders off (`--no-compute`) while inside: every render
    of the command takes the fragment-shader paths, whichever function renders it. The choice
    before comes back afterwards, since a process (the tests) may run several commands."""
    gpu = shared_gpu()
    before = gpu.compute
    gpu.compute = before and not off
    try:
        yield gpu
    finally:
        gpu.compute = before


def renderer_for(gpu, job: Job, cache: bool = True) -> Renderer:
    """The job's renderer, with the engine options it names (`Job.options`, its attributes:
    the bench draws some points with the hard lights one pass each, not batched)."""
    r = Renderer(gpu, job.scene, job.step, job.knobs, job.size, cache=cache)
    for name, value in job.options.items():
        if not hasattr(r, name):
            raise AttributeError(f"the renderer has no option {name}")
        setattr(r, name, value)
    return r


_OWN = None  # the renderer of the last render() or render_frames() that was given none


def own_renderer(gpu, job: Job, cache: bool = True) -> Renderer:
    """A renderer for a call that brings none. The previous such renderer is released here, not
    at the end of its own call: its frame's targets (shadow map, G-buffer) stay readable until
    the next call, as callers of render(job) read them, and however many calls come, one
    renderer's GL objects at most are alive."""
    global _OWN
    release_own_renderer()
    _OWN = renderer_for(gpu, job, cache)
    return _OWN


def release_own_renderer() -> None:
    global _OWN
    if _OWN is not None:
        _OWN, last = None, _OWN
        last.release()


def render(job: Job, gpu=None, renderer: Renderer | None = None) -> Result:
    """One frame of the job; on `renderer` where given (which the caller releases), else on a
    renderer of this module's own (see own_renderer)."""
    gpu = gpu or shared_gpu()
    r = renderer or own_renderer(gpu, job)
    frame = r.render(job.time)
    outputs = frame.read()
    for name, arr in outputs.items():
        if not np.isfinite(arr).all():
            raise RuntimeError(f"step {job.step.id}: {np.count_nonzero(~np.isfinite(arr))} "
                               f"non-finite values in {name}")
    return Result(outputs, dict(frame.ms), gpu.timer.clock, list(frame.ran), frame.peak_bytes, frame)


FRAME_STEP = 1.0 / 30.0  # seconds between consecutive frames of --frames


def render_frames(job: Job, count: int, gpu=None, cache: bool = True) -> list[Result]:
    """`count` consecutive frames from job.time, FRAME_STEP apart, on one renderer (so that
    unchanged shadow passes are reused from one frame to the next)."""
    gpu = gpu or shared_gpu()
    r = own_renderer(gpu, job, cache)
    out = []
    for i in range(count):
        frame_job = replace(job, time=job.time + i * FRAME_STEP)
        out.append(render(frame_job, gpu, r))
    return out


def explain_json(result: Result) -> dict:
    return {"t": result.frame.t, "clock": result.clock, "peak_bytes": result.peak_bytes,
            "total_ms": result.total_ms,
            "budget": [asdict(b) for b in result.frame.budget],
            "passes": [{"name": p.name, "kind": p.kind, "status": status, "reason": reason,
                        "ms": result.ms.get(p.name), "reads": [key_text(k) for k in p.inputs],
                        "writes": [key_text(k) for k in p.outputs]} for p, status, reason in result.passes],
            "edges": [{"from": a, "resource": res, "to": b} for a, res, b in _edges(result)],
            "targets": [{"pass": p, "name": name, "size": list(t.size), "layers": t.layers, "kind": t.kind,
                         "components": t.components, "dtype": t.dtype}
                        for p, name, t in result.frame.allocations]}


def _edges(result: Result) -> list:
    """The drawn graph's edges: the passes that ran or were reused, not the pruned ones."""
    return FrameGraph.edges([p for p, status, _ in result.passes if status in ("ran", "cached")])


def explain(result: Result) -> str:
    rows = [f"{'pass':<24} {'kind':<11} {'status':<8} {'ms':>9}"]
    for p, status, reason in result.passes:
        ms = result.ms.get(p.name)
        shown = f"{ms:9.3f}" if ms is not None else f"{'-':>9}"
        rows.append(f"{p.name:<24} {p.kind:<11} {status:<8} {shown}" + (f"  {reason}" if reason else ""))
    rows.append(f"{'total':<45} {result.total_ms:9.3f}")
    # The graph as built: each resource from the pass that wrote it to those that read it.
    rows.append("edges (resource: producer -> consumers):")
    consumers: dict = {}
    for producer, resource, consumer in _edges(result):
        consumers.setdefault((resource, producer), []).append(consumer)
    rows += [f"  {resource}: {producer} -> {', '.join(names)}" for (resource, producer), names in consumers.items()]
    # The targets the graph allocated for the passes that ran, as each pass declared them (one
    # row a target: the light passes all add into the same accumulators).
    rows.append("targets (pool name: size format, for the passes):")
    users: dict = {}
    for p, name, t in result.frame.allocations:
        users.setdefault((name, t.describe()), []).append(p)
    rows += [f"  {name}: {shape}, for {', '.join(names[:3])}" + (f" and {len(names) - 3} more" if len(names) > 3 else "")
             for (name, shape), names in users.items()]
    if result.frame.budget:  # each light's own map size and M (lights/budget.py)
        rows.append("light budget (share of the light, angular size: map, order):")
        rows += [f"  {b.describe()}" for b in result.frame.budget]
    rows.append(f"clock: {result.clock}; peak texture memory {result.peak_bytes / 2**20:.1f} MiB")
    return "\n".join(rows)
