"""The pass graph: built from the scene and the step, pruned, and cached across frames; a
cached frame equals the full graph's."""

import numpy as np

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
        assert "shadow_map_inset" in compose.inputs
        maps = {name: tex for name, (_, tex) in r.pool._textures.items() if name.startswith("shadow_map[")}
        assert set(maps) == {"shadow_map[key]", "shadow_map[torus_spot]"}
        assert frame.targets["shadow_map_inset"] is maps["shadow_map[key]"]
        assert frame.targets["shadow_map"] is maps["shadow_map[torus_spot]"]  # the last light's
    finally:
        r.release()
