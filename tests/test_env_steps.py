"""Steps 5 and 6 on the GPU: the furnace, the lights' irradiance against the map's, step 6
against the Embree reference, memory flat in the number of lights, the split computed once."""

import numpy as np
import pytest

from lesson_app import headless
from lesson_app.passes import hard_batch
from lesson_app.lights.environment.envmap import load_env
from lesson_app.lights.environment.split import split_env
from lesson_app.reference.truth import errors, reference
from lesson_app.renderer import Renderer
from scenes import camera, ground, sphere, write_scene

SMALL = ["shadow_map_size=128", "M=4", "blocker_M=4"]

CAMERA = camera([0.0, 3.0, 4.0])


def grey(rho):
    return [rho, rho, rho]


def _scene(tmp_path, rho=0.6, sphere_shadows=True, name="plane.toml"):
    """A sphere resting on a plane, both of albedo rho."""
    return str(write_scene(tmp_path, name, {**CAMERA, "fov": 50},
                           [ground(albedo=grey(rho)),
                            sphere(0.6, [0.0, 0.6, 0.0], albedo=grey(rho), casts_shadows=sphere_shadows)]))


def _lone_plane(tmp_path, rho, casts):
    """A plane alone, of albedo rho, under the map."""
    return write_scene(tmp_path, "lone.toml", CAMERA, [ground(albedo=grey(rho), casts_shadows=casts)])


@pytest.mark.parametrize("step", ["env_split", "env_shadows"])
def test_furnace(gpu, tmp_path, step):
    """A uniform white map (radiance 1), a lone plane of albedo rho: radiance rho everywhere,
    within 1 %, at the split's default threshold (t = 0.1: 312 lights; at step 6's own default,
    t = 0.02, white splits into 24 lights up to 77 degrees wide, and treating each as a disc of
    its solid angle is 1.8 % off)."""
    rho = 0.6
    scene = _lone_plane(tmp_path, rho, casts=False)
    # The split's own lights (rest_share 0, cut_error 0): its 312 lights sized to step 6's 30
    # become wide caps whose horizon clipping is another 1.2 % off.
    sets = ["threshold=0.1"] + (SMALL + ["rest_share=0", "cut_error=0"] if step == "env_shadows" else [])
    r = headless.render(headless.Job.make(step, str(scene), (160, 120), 0.0, sets, env="white"))
    up = r.outputs["A"] > 0
    assert up.sum() > 5000
    assert np.abs(r.outputs["rgb"][up] / rho - 1).max() <= 0.01
    # the background is the map itself
    assert np.abs(r.outputs["rgb"][~up] - 1).max() <= 1e-4


def test_a_lone_plane_barely_shadows_itself(gpu, tmp_path):
    """The same plane as a shadow caster, under the split's widest lights (t = 0.02, up to 77
    degrees): its own tilted depths leave V at 0.9 or more (measured 0.94), 0.99 on most of it
    (the slope-scaled bias absorbs most of the self-shadowing, not all)."""
    scene = _lone_plane(tmp_path, 0.6, casts=True)
    r = headless.render(headless.Job.make("env_shadows", str(scene), (160, 120), 0.0, ["threshold=0.02"], env="white"))
    v = r.outputs["V"][r.outputs["A"] > 0]
    assert v.min() >= 0.9 and np.median(v) >= 0.99


@pytest.mark.parametrize("env", ["sky", "studio"])
def test_unshadowed_lights_match_the_map(gpu, tmp_path, env):
    """E, the lights' unshadowed irradiance per pixel, against numpy's integral of the map over
    the hemisphere of each pixel's normal: within 2 %."""
    scene = _scene(tmp_path)
    job = headless.Job.make("env_split", scene, (120, 90), 0.0, [], env=env)
    r = headless.render(job)
    seen = r.outputs["A"] > 0
    normals = r.frame.read_target("gbuffer_normal")[..., :3][seen].astype(np.float64)
    m = load_env(env)
    L = m.faces.reshape(-1, 3).astype(np.float64) @ np.array([0.2126, 0.7152, 0.0722])
    w = (L * m.solid_angles().ravel())
    dirs = m.directions().reshape(-1, 3)
    pick = np.random.default_rng(0).choice(len(normals), 400, replace=False)
    want = np.maximum(normals[pick] @ dirs.T, 0) @ w / np.pi
    got = r.outputs["E"][seen][pick]
    lit = want > 0.05 * want.max()
    assert np.abs(got[lit] / want[lit] - 1).max() <= 0.02


def test_env_shadows_against_embree(gpu):
    """Against the importance-sampled ray-cast truth, scene `default` under `studio`. On the
    ground (nine pixels in ten) RMSE of V is 0.034; on the robot, pole and torus themselves it
    is 0.16: self-shadowing of 5 cm limbs is below what a 512^2 map and 16 Fourier terms over a
    depth range of metres resolve, so the whole frame's RMSE is 0.058-0.061, above the 0.05 the
    lecture's method was asked to reach (docs/accuracy.md, "Step 6 in numbers")."""
    job = headless.Job.make("env_shadows", "default", (160, 90), 0.7,
                            ["shadow_map_size=512", "M=16", "blocker_M=16"], env="studio")
    truth = reference(job, gpu, samples=512)
    got = headless.render(job)
    e = errors(got.outputs, truth)
    assert e["pixels"] > 5000
    assert e["rmse"] <= 0.07, e
    ground = {k: truth[k] * (np.abs(got.outputs["P"][..., 1]) < 1e-4) for k in ("A",)}
    on_ground = errors(got.outputs, {**truth, "A": ground["A"]})
    assert on_ground["rmse"] <= 0.05, on_ground
    # The hard shadows of the lights' centres (no size) are further from the truth.
    hard = headless.render(headless.Job.make("env_shadows", "default", (160, 90), 0.7,
                                             ["shadow_map_size=512", "light_size=0"], env="studio"))
    assert errors(hard.outputs, truth)["rmse"] > e["rmse"]


@pytest.fixture(scope="module")
def mesh_contacts():
    """Step 6 on the meshes under `stage` and `sky` at the accuracy table's full size, with and
    without the screen's contact check, and their truth: {(scene, map): (on, off)} figures."""
    from lesson_app.accuracy import measure, metrics
    from lesson_app.scene.format import load_scene

    out = {}
    gpu = headless.shared_gpu()
    truths = measure.Truths(gpu, 128)
    for name in ("spot", "teapot"):
        for env in ("stage", "sky"):
            job = measure.make_job(load_scene(name), "env_shadows", measure.Config((192, 144), 128, 0.0, env))
            truth, _ = truths.get(name, job)
            figures = []
            for steps in ("8", "0"):
                job.knobs.set("screen_contact", steps)
                v = headless.render(job, gpu).outputs["V"]
                figures.append(metrics.case_metrics(v, truth["V"], truth["A"], truth["E"]))
            out[name, env] = figures
    return out


def test_mesh_contacts_under_a_sky_and_a_stage(mesh_contacts):
    """Step 6's targets on the meshes (steps/06_env_shadows.toml) at 192 x 144, where the umbrae
    are large enough to judge (the quick table's are 1 to 27 pixels): under a sky and the stage's
    soft box a mesh's umbra is a contact line (the hooves, the teapot's base, its lid's groove),
    which a map's texels pass over. The screen's contact check finds it; without it, it leaks."""
    from lesson_app.accuracy.cases import MIN_UMBRA_PIXELS

    for (name, env), (on, off) in mesh_contacts.items():
        assert on["shadow_rmse"] <= 0.10 and off["shadow_rmse"] <= 0.10, (name, env, on, off)
        if on["umbra_pixels"] >= MIN_UMBRA_PIXELS:
            assert on["leak"] <= 0.10, (name, env, on)
    worst_off = max(off["leak"] for on, off in mesh_contacts.values() if off["umbra_pixels"] >= MIN_UMBRA_PIXELS)
    assert worst_off > 0.25, mesh_contacts  # the teapot's under both: 33 % and 44 % without it


def _threshold_for(env, count):
    """The threshold whose split has about `count` lights (the count grows with t)."""
    lo, hi = 1e-3, 1.0
    for _ in range(30):
        mid = np.sqrt(lo * hi)
        n = len(split_env(env, mid).lights)
        lo, hi = (mid, hi) if n < count else (lo, mid)
    return hi


def test_memory_does_not_grow_with_the_light_count(gpu):
    """Every light at the knobs' settings: one set of targets, whatever the count (beyond the
    few lights whose targets are kept from frame to frame, graph.PERSISTENT_LIGHTS). With the
    per-light budget, each other setting it picks keeps a set of its own (a few, each smaller
    than the brightest light's): more than one set, but bounded by those, not by the count."""
    from lesson_app.graph import PERSISTENT_LIGHTS

    env = load_env("sky")
    peaks, counts = {}, []
    for budget in ("false", "true"):
        for count in (12, 64):
            t = _threshold_for(env, count)
            job = headless.Job.make("env_shadows", "default", (64, 48), 0.7,
                                    [*SMALL, f"threshold={t:.6f}", f"light_budget={budget}", "rest_share=0", "cut_error=0"],
                                    env="sky")  # every light of the split on its own
            r = headless.render(job)
            counts.append(len(r.frame.lights))
            # The budget's hard lights are drawn as a batch, their maps in one atlas: memory in
            # their texels, at most ATLAS_TEXELS (beyond that, batches draw over one atlas).
            atlas = [p.light for p, status, _ in r.passes if p.kind == "depth" and hasattr(p.light, "atlas")]
            assert all(a.atlas[0] * a.atlas[1] <= hard_batch.ATLAS_TEXELS for a in atlas)
            peaks.setdefault(budget, []).append(r.peak_bytes - sum(4 * a.atlas[0] * a.atlas[1] for a in atlas))
    assert PERSISTENT_LIGHTS < counts[0] <= 16 and counts[1] >= 48, counts
    off, on = peaks["false"], peaks["true"]
    assert abs(off[1] / off[0] - 1) < 0.10, peaks
    assert on[0] <= 1.25 * off[0] and on[1] <= 1.25 * off[1], peaks


def test_split_runs_once_per_map_threshold_and_splitter(gpu):
    job = headless.Job.make("env_split", "default", (64, 48), 0.0, ["threshold=0.0731"], env="studio")
    r = Renderer(gpu, job.scene, job.step, job.knobs, job.size)
    status = []
    for _ in range(3):
        frame = r.render(0.0)
        status.append(next(s for p, s, _ in frame.ran if p.kind == "split"))
    r.knobs.set("threshold", 0.0732)
    frame = r.render(0.0)
    status.append(next(s for p, s, _ in frame.ran if p.kind == "split"))
    r.release()
    assert status == ["ran", "cached", "cached", "ran"]
