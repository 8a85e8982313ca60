"""The pass graph: built from the scene and the step, pruned, and cached across frames; a
cached frame equals the full graph's."""

import numpy as np
import pytest

from lesson_app import headless

TWO_LIGHTS = """
[camera]
position = [4.4, 3.1, 5.4]
target = [0.0, 0.9, 0.0]
fov = 40
[[objects]]
name = "ground"
shape = "plane"
size = [9.0, 9.0]
[[objects]]
name = "robot"
shape = "robot"
animation = {{ kind = "dance", frequency = 0.5 }}
[[objects]]
name = "torus"
shape = "torus"
major_radius = 0.6
minor_radius = 0.16
position = [2.6, 1.2, -2.6]
[[lights]]
name = "key"
type = "rect"
position = [3.0, 6.5, 2.2]
target = [0.0, 0.5, 0.0]
width = 1.0
height = 1.0
intensity = 30.0
casts_shadows = {key_shadows}
[[lights]]
name = "torus_spot"
type = "spot"
position = [3.2, 4.5, -3.2]
target = [2.6, 0.0, -2.6]
cone = 30
intensity = 20.0
"""

HARD = """
[[objects]]
shape = "plane"
size = [4.0, 4.0]
[[objects]]
shape = "box"
position = [0.0, 0.5, 0.0]
[[lights]]
type = "directional"
direction = [-0.3, -1.0, -0.2]
"""


def _scene(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def kinds_that_ran(result):
    return {p.kind for p, status, _ in result.passes if status == "ran"}


def statuses(result, kind):
    return [status for p, status, _ in result.passes if p.kind == kind]


def test_pass_sets_follow_scene_and_step(gpu, tmp_path):
    base = {"gbuffer", "depth", "visibility", "compose"}
    r = headless.render(headless.Job.make("shadow_map", "default", (64, 48), 0.0))
    assert kinds_that_ran(r) == base
    r = headless.render(headless.Job.make("csm", "default", (64, 48), 0.0))
    assert kinds_that_ran(r) == base | {"basis", "filter"}
    # A hard light under CSM: the exact binary test, no basis images, no filter.
    hard = _scene(tmp_path, HARD, "hard.toml")
    for step in ("csm", "filter_size"):
        r = headless.render(headless.Job.make(step, hard, (64, 48), 0.0))
        assert kinds_that_ran(r) == base, step
        assert {p.kind for p, s, _ in r.passes if s == "skipped"} == {"basis", "filter"}
    # A light that casts no shadows: no shadow passes at all.
    quiet = _scene(tmp_path, HARD.replace('type = "directional"', 'type = "directional"\ncasts_shadows = false'), "q.toml")
    r = headless.render(headless.Job.make("csm", quiet, (64, 48), 0.0))
    assert kinds_that_ran(r) == {"gbuffer", "visibility", "compose"}


def test_static_scene_runs_its_shadow_passes_once(gpu):
    job = headless.Job.make("csm", "contact", (64, 48), 0.0)
    results = headless.render_frames(job, 10)
    for kind in ("depth", "basis", "filter"):
        got = [statuses(r, kind)[0] for r in results]
        assert got == ["ran"] + ["cached"] * 9, (kind, got)


def test_only_the_lights_that_see_the_robot_rerun(gpu, tmp_path):
    scene = _scene(tmp_path, TWO_LIGHTS.format(key_shadows="true"))
    job = headless.Job.make("pcf", scene, (64, 48), 0.0)
    results = headless.render_frames(job, 10)
    frame = results[0].frame
    assert "robot" not in {o.name for o, _, _ in frame.casters("torus_spot")}  # the spot sees the torus only
    assert "robot" in {o.name for o, _, _ in frame.casters("key")}
    by_name = lambda r, name: next(s for p, s, _ in r.passes if p.name == name)
    assert [by_name(r, "depth[key]") for r in results] == ["ran"] * 10
    assert [by_name(r, "depth[torus_spot]") for r in results] == ["ran"] + ["cached"] * 9


def test_cached_frames_equal_the_full_graph(gpu, tmp_path):
    scene = _scene(tmp_path, TWO_LIGHTS.format(key_shadows="true"))
    for step, scene_name in (("csm", "contact"), ("filter_size", scene), ("pcf", scene)):
        job = headless.Job.make(step, scene_name, (96, 64), 0.0)
        cached = headless.render_frames(job, 4, cache=True)[-1]
        full = headless.render_frames(job, 4, cache=False)[-1]
        assert any(s == "cached" for _, s, _ in cached.passes)
        assert not any(s == "cached" for _, s, _ in full.passes)
        for key in ("rgb", "V", "A", "P", "E"):
            assert np.abs(cached.outputs[key] - full.outputs[key]).max() <= 1e-6, (step, key)


def test_a_knob_a_shadow_shader_reads_invalidates_its_cache(gpu, monkeypatch):
    """Which knobs invalidate a cached shadow pass comes from the uniforms its programs read, not
    only from the pass's hand-made list: with `kernel_shape` struck from the filter pass's list,
    changing it under the blur (whose shader reads u_kernel_shape) still re-runs the filter, and
    the picture follows."""
    from lesson_app.passes import filters
    from lesson_app.renderer import Renderer

    original = filters.FilterPass.__init__

    def unlisted(self, renderer, light, source="basis"):
        original(self, renderer, light, source)
        self.knobs_read = tuple(k for k in self.knobs_read if k != "kernel_shape")

    monkeypatch.setattr(filters.FilterPass, "__init__", unlisted)
    job = headless.Job.make("csm", "contact", (64, 48), 0.0, ["filter=blur", "kernel=9"])
    r = Renderer(headless.shared_gpu(), job.scene, job.step, job.knobs, job.size)
    try:
        status = lambda frame: next(s for p, s, _ in frame.ran if p.kind == "filter")
        first = r.render(0.0)
        v_box = first.read()["V"].copy()
        assert status(first) == "ran" and status(r.render(0.0)) == "cached"
        job.knobs.set("kernel_shape", "gaussian")
        changed = r.render(0.0)
        assert status(changed) == "ran"
        assert np.abs(changed.read()["V"] - v_box).max() > 0.01
        assert status(r.render(0.0)) == "cached"
    finally:
        r.release()


def test_a_frame_can_be_interrupted_between_passes(gpu):
    """The window asks between passes whether to stop (a key, Esc): the frame stops at once, and
    the next full frame equals one rendered without interruption."""
    import pytest

    from lesson_app.renderer import FrameInterrupted, Renderer

    job = headless.Job.make("csm", "contact", (64, 48), 0.0)
    r = Renderer(headless.shared_gpu(), job.scene, job.step, job.knobs, job.size)
    try:
        asked = []
        with pytest.raises(FrameInterrupted):
            r.render(0.0, interrupt=lambda: asked.append(1) or len(asked) > 2)
        assert len(asked) == 3  # two passes ran, the third was not begun
        whole = r.render(0.0, interrupt=lambda: False).read()["V"]
        fresh = headless.render(job).outputs["V"]
        assert np.abs(whole - fresh).max() <= 1e-6, np.abs(whole - fresh).max()
    finally:
        r.release()


def test_the_shadow_map_inset_shows_the_first_shadowed_light(gpu, tmp_path):
    """With two shadowed lights, the debug inset reads the first one's map (the key light),
    declared as compose's input, not whichever map the last light left behind."""
    from lesson_app.renderer import Renderer

    scene = _scene(tmp_path, TWO_LIGHTS.format(key_shadows="true"))
    job = headless.Job.make("shadow_map", scene, (64, 48), 0.0, ["debug_view=shadow_map"])
    r = Renderer(headless.shared_gpu(), job.scene, job.step, job.knobs, job.size)
    try:
        frame = r.render(0.0)
        compose = next(p for p, _, _ in frame.ran if p.kind == "compose")
        assert ("shadow_map", "key") in compose.inputs
        assert ("shadow_map", "torus_spot") not in compose.inputs
        maps = {name: tex for name, tex in r.pool.held().items() if name.startswith("shadow_map[")}
        assert set(maps) == {"shadow_map[key]", "shadow_map[torus_spot]"}
        assert frame.resource("shadow_map", "key") is maps["shadow_map[key]"]
        assert frame.targets["shadow_map"] is maps["shadow_map[torus_spot]"]  # the last light's
    finally:
        r.release()


def _renderer(job):
    from lesson_app.renderer import Renderer

    return Renderer(headless.shared_gpu(), job.scene, job.step, job.knobs, job.size)


class _Probe:
    """A pass of the test's own, added to a frame's passes (Renderer.passes is wrapped)."""

    def __init__(self, inputs, outputs, reads=()):
        from lesson_app.passes.base import Pass

        self.ran = False
        probe = self

        class ProbePass(Pass):
            def run(self, ctx, frame):
                probe.ran = True
                for name in reads:
                    frame.targets[name]

        self.p = ProbePass("probe", "shade", inputs, outputs)


def _with_probe(monkeypatch, probe, after: str):
    from lesson_app.renderer import Renderer

    original = Renderer.passes

    def passes(self, lights):
        out, skipped = original(self, lights)
        at = next(i for i, p in enumerate(out) if p.name == after) + 1
        return out[:at] + [probe.p] + out[at:], skipped

    monkeypatch.setattr(Renderer, "passes", passes)


def test_a_pass_whose_output_nothing_reads_is_pruned_and_says_so(gpu, monkeypatch):
    probe = _Probe((("shadow_map", "key"),), (("unused", "key"),))
    _with_probe(monkeypatch, probe, "depth[key]")
    r = _renderer(headless.Job.make("shadow_map", "default", (64, 48), 0.0))
    try:
        frame = r.render(0.0)
    finally:
        r.release()
    assert not probe.ran
    status = {p.name: (s, why) for p, s, why in frame.ran}
    assert status["probe"] == ("skipped", "its output is not read")
    assert status["depth[key]"][0] == "ran"  # read by the light's pass: kept


def test_a_read_with_no_producer_is_refused_before_any_pass_runs(gpu, monkeypatch):
    from lesson_app.graph import GraphError

    probe = _Probe((("basis", "key"),), (("color", "extra"),))  # step 1 draws no basis images
    _with_probe(monkeypatch, probe, "depth[key]")
    r = _renderer(headless.Job.make("shadow_map", "default", (64, 48), 0.0))
    try:
        with pytest.raises(GraphError, match=r"probe reads basis\[key\], which no pass before it writes"):
            r.render(0.0)
    finally:
        r.release()
    assert not probe.ran


def test_a_pass_that_reads_what_it_did_not_declare_is_stopped(gpu, monkeypatch):
    """The I/O object a pass receives refuses a name it does not declare, even one the frame
    holds: here the probe declares the depth map and reaches for the G-buffer too."""
    from lesson_app.passes.base import UndeclaredResource

    probe = _Probe((("shadow_map", "key"),), (("radiance", None),), reads=("shadow_map", "gbuffer_normal"))
    probe.p.inputs += (("radiance", None),)  # adds into the radiance (an accumulation): kept
    _with_probe(monkeypatch, probe, "visibility[key]")
    r = _renderer(headless.Job.make("shadow_map", "default", (64, 48), 0.0))
    try:
        with pytest.raises(UndeclaredResource, match="probe reads 'gbuffer_normal', which it does not declare"):
            r.render(0.0)
    finally:
        r.release()
    assert probe.ran  # it ran, and read its declared depth map before the undeclared read


def test_the_cache_is_kept_per_resource(gpu):
    """A knob the filter reads re-runs the filter alone: the depth map and the basis images it
    reads are reused; the picture equals an uncached renderer's with the same knobs."""
    job = headless.Job.make("csm", "contact", (96, 64), 0.0, ["filter=blur", "kernel=5"])
    r = _renderer(job)
    try:
        r.render(0.0)
        job.knobs.set("kernel", 9)
        frame = r.render(0.0)
        status = {p.kind: s for p, s, _ in frame.ran}
        assert (status["depth"], status["basis"], status["filter"]) == ("cached", "cached", "ran")
        cached_v = frame.read()["V"]
        job.knobs.set("M", 8)  # the basis images change, so does what the filter reads
        status = {p.kind: (s, why) for p, s, why in r.render(0.0).ran}
        assert status["depth"][0] == "cached" and status["basis"][0] == "ran"
        assert status["filter"] == ("ran", "basis[key] was redrawn")
    finally:
        r.release()
    fresh = headless.Job.make("csm", "contact", (96, 64), 0.0, ["filter=blur", "kernel=9"])
    full = headless.render_frames(fresh, 1, cache=False)[-1]
    assert np.abs(full.outputs["V"] - cached_v).max() <= 1e-6


def test_explain_shows_the_graph_with_its_edges(gpu):
    result = headless.render(headless.Job.make("csm", "contact", (64, 48), 0.0))
    text = headless.explain(result)
    assert "  shadow_map[key]: depth[key] -> basis[key], visibility[key]" in text
    assert "  sat[key]: filter[key] -> visibility[key]" in text
    data = headless.explain_json(result)
    assert {"from": "basis[key]", "resource": "basis[key]", "to": "filter[key]"} in data["edges"]
    depth = next(p for p in data["passes"] if p["name"] == "depth[key]")
    assert depth["reads"] == ["scene", "frustum[key]"] and depth["writes"] == ["shadow_map[key]"]


def test_the_graph_allocates_each_declared_target_before_the_pass_runs(gpu, monkeypatch):
    """A pass declares its targets (name, size expression, format, layers); the graph sizes them
    (the frame's size, a knob's value as a square's side, a divisor) and takes them from the
    pool before run(), which finds them in `allocated`; the frame lists them for --explain."""
    from lesson_app.gpu.textures import Target
    from lesson_app.passes.base import Pass

    seen = {}

    class Declaring(Pass):
        def targets(self, ctx):
            return [Target("probe_map", "shadow_map_size", 2, "f2", layers=3),
                    Target("probe_half", divisor=3), Target("probe_depth", kind="depth")]

        def run(self, ctx, frame):
            seen.update(self.allocated)
            seen["held"] = dict(ctx.pool.held())

    probe = _Probe((), ())
    probe.p = Declaring("probe", "shade", (("radiance", None),), (("radiance", None),))
    _with_probe(monkeypatch, probe, "visibility[key]")
    job = headless.Job.make("shadow_map", "default", (64, 48), 0.0, ["shadow_map_size=256"])
    r = _renderer(job)
    try:
        frame = r.render(0.0)
        text = headless.explain(headless.Result(frame.read(), dict(frame.ms), "", list(frame.ran),
                                                frame.peak_bytes, frame))
    finally:
        r.release()
    m, half, depth = seen["probe_map"], seen["probe_half"], seen["probe_depth"]
    assert (m.size, m.components, m.dtype) == ((256, 256, 3), 2, "f2")
    assert (half.size, half.components, half.dtype) == ((22, 16), 4, "f4")  # 64/3, 48/3 rounded up
    assert depth.size == (64, 48)
    assert seen["held"]["probe_map"] is m  # the pool's own, taken before the pass ran
    listed = {name: t for p, name, t in frame.allocations if p == "probe"}
    assert listed["probe_map"].size == (256, 256) and listed["probe_map"].layers == 3
    # The engine's passes declare theirs too: the key light's map at the knob's size, R32F.
    shadow = {name: t for p, name, t in frame.allocations if p == "depth[key]"}["shadow_map[key]"]
    assert (shadow.size, shadow.components, shadow.dtype) == ((256, 256), 1, "f4")
    assert "  probe_map: 256x256x3 2xf2, for probe" in text
    assert "  gbuffer_position: 64x48 4xf4, for gbuffer" in text


def test_a_shadow_pass_is_signed_once_a_frame_by_its_programs_uniforms(gpu, monkeypatch):
    """The program cache records each program's uniforms when it builds it, so a pass is signed
    before it runs and only then: once a frame, the first frame's signature the one a still
    frame finds again."""
    from lesson_app.graph import FrameGraph
    from lesson_app.gpu.programs import ProgramCache
    from lesson_app.passes.filters import FilterPass

    signed = []
    original = FrameGraph.signature

    def counted(self, renderer, frame, p):
        signed.append(p.name)
        return original(self, renderer, frame, p)

    monkeypatch.setattr(FrameGraph, "signature", counted)
    job = headless.Job.make("csm", "contact", (64, 48), 0.0, ["filter=blur", "kernel=5"])
    r = _renderer(job)
    try:
        for _ in range(3):
            frame = r.render(0.0)
        # What the filter's signature reads: its blur program's uniforms, known before it ran.
        light = frame.lights[0]
        uniforms = r.uniforms_read(FilterPass(r.context, light).programs(r.context))
    finally:
        r.release()
    assert signed == ["depth[key]", "basis[key]", "filter[key]"] * 3
    assert "u_kernel_shape" in uniforms and "u_kernel" in uniforms
    cache = ProgramCache(gpu.ctx, gpu.shaders)
    try:
        stages = {"vert": "common/depth.vert", "frag": "common/depth.frag"}
        assert cache.uniforms(stages, {}) == set(cache.get(stages, {})) and "u_model" in cache.uniforms(stages, {})
    finally:
        cache.release(r.geometry)


def test_the_split_and_the_cube_map_are_passes_cached_like_the_others(gpu):
    """The environment's split into area lights and its cube map are passes of the graph: run
    on the first frame, cached on a still one (the split's time is its pass's), and re-run when
    a knob they read changes, each alone: the threshold re-runs the split (and the map reading
    it), the split view the map only."""
    from lesson_app.renderer import Renderer

    job = headless.Job.make("env_split", "default", (64, 48), 0.0, ["threshold=0.0733"], env="studio")
    assert "show_split" in job.knobs.values
    r = Renderer(headless.shared_gpu(), job.scene, job.step, job.knobs, job.size)
    status = lambda f: {p.name: s for p, s, _ in f.ran if p.name in ("split", "environment_map")}
    try:
        first = r.render(0.0)
        shown = first.read()["display"].copy()
        assert status(first) == {"split": "ran", "environment_map": "ran"}
        assert first.ran[0][0].name == "split" and "split" in first.ms
        assert "lights from studio" in first.ran[0][2]
        still = r.render(0.0)
        assert status(still) == {"split": "cached", "environment_map": "cached"}
        assert still.environment[2] is first.environment[2]  # the split, restored
        assert (still.read()["display"] == shown).all()
        job.knobs.set("show_split", not job.knobs["show_split"])
        assert status(r.render(0.0)) == {"split": "cached", "environment_map": "ran"}
        job.knobs.set("threshold", 0.0734)
        assert status(r.render(0.0)) == {"split": "ran", "environment_map": "ran"}
    finally:
        r.release()


def test_the_renderer_forwards_its_light_set_up():
    """The window and the tools set the light set-up on the renderer (lights/frame_lights.py
    holds it): the limit, the held frusta, the lights offered."""
    from lesson_app.renderer import Renderer

    job = headless.Job.make("pcf", "default", (32, 24), 0.0)
    r = Renderer(headless.shared_gpu(), job.scene, job.step, job.knobs, job.size)
    try:
        r.light_limit, r.hold_frusta = 1, True
        assert (r.lights.light_limit, r.lights.hold_frusta) == (1, True)
        frame = r.render(0.0)
        assert r.lights_offered == len(r.offered) == len(job.scene.direct_lights()) >= len(frame.lights) == 1
    finally:
        r.release()
