"""Brute force as an engineer writes it (bench/brute_force.py, passes/hard_batch.py): its N maps
in one depth atlas and one screen pass, the same V as a pass per light; its directions by median
cut and stratified sampling closer to the truth than i.i.d. draws at equal N; and the perceptual
error beside it (bench/perceptual.py)."""

import numpy as np
import pytest
from scipy.ndimage import uniform_filter

from lesson_app import headless
from lesson_app.bench import brute_force, methods, perceptual
from lesson_app.passes import hard_batch
from lesson_app.reference.truth import errors, reference
from lesson_app.renderer import Renderer

SIZE = (160, 90)


def _job(count, scheme="median_cut", seed=1, size=SIZE, env="studio"):
    job = headless.Job.make("shadow_map", "default", size, 0.7, ["shadow_map_size=256"], env=env)
    job.scene = methods.brute_force_scene(job.scene, count, scheme, seed)
    return job


def _render(gpu, job, batch: bool):
    r = Renderer(gpu, job.scene, job.step, job.knobs, job.size, cache=False)
    r.batch_hard_lights = batch
    try:
        result = headless.render(job, gpu, r)
        return result, result.frame.read()
    finally:
        r.release()


def test_n_maps_are_drawn_by_one_depth_pass_and_one_screen_pass(gpu):
    result, _ = _render(gpu, _job(24), batch=True)
    explained = headless.explain_json(result)  # what `render --explain --json` prints
    ran = [p for p in explained["passes"] if p["status"] == "ran"]
    assert [p["name"] for p in ran] == ["gbuffer", "depth[batch]", "visibility[batch]", "compose"]
    # Each light is listed, drawn in the batch's passes.
    skipped = [p for p in explained["passes"] if p["status"] == "skipped"]
    assert len(skipped) == 2 * 24 and all("batch" in p["reason"] for p in skipped)
    assert {"from": "depth[batch]", "resource": "shadow_atlas[batch]", "to": "visibility[batch]"} in explained["edges"]
    # One pass per light with the batching off.
    result, _ = _render(gpu, _job(24), batch=False)
    kinds = [p["kind"] for p in headless.explain_json(result)["passes"] if p["status"] == "ran"]
    assert kinds.count("depth") == kinds.count("visibility") == 24


@pytest.mark.parametrize("count, scheme", [(16, "stratified"), (40, "median_cut")])
def test_the_batch_gives_the_v_of_a_pass_per_light(gpu, count, scheme):
    """The same V and picture to 1e-5. The per-light maps are drawn with a 24-bit depth buffer
    (the atlas's holds 32-bit floats, the maps' own values): where two casters lie within 2^-24
    of each other its test may keep the other one, a texel or two of a map, a pixel or two of
    the frame, off by about that light's share of the light (1/N of V at the most here)."""
    job = _job(count, scheme)
    _, a = _render(gpu, job, batch=True)
    _, b = _render(gpu, job, batch=False)
    for key in ("V", "rgb"):
        diff = np.abs(a[key] - b[key])
        off = (diff > 1e-5).reshape(diff.shape[0], diff.shape[1], -1).any(axis=2)
        assert off.mean() <= 5e-4, (key, off.sum())
        assert diff.max() <= 2.0 / count, key
    assert np.abs(a["V"] - b["V"]).mean() < 1e-6


def test_atlas_packing_places_every_map_once():
    sizes = [256, 64, 128, 64, 256, 128, 128, 64, 512]
    origins, (w, h) = hard_batch.pack(sizes)
    cover = np.zeros((h, w), np.int32)
    for (x, y), s in zip(origins, sizes):
        assert x + s <= w and y + s <= h
        cover[y:y + s, x:x + s] += 1
    assert cover.max() == 1 and cover.sum() == sum(s * s for s in sizes)
    # A batch holds at most MAX_BATCH lights and ATLAS_TEXELS texels.
    cut = hard_batch.batches(list(range(600)), [256] * 600)
    assert [len(b.lights) for b in cut] == [256, 256, 88]
    assert all(b.atlas[0] * b.atlas[1] <= hard_batch.ATLAS_TEXELS for b in cut)


def test_median_cut_and_stratified_beat_iid_at_equal_n(gpu):
    """On the bench's frame (its scene, pose and map), at equal N: the error of V against the
    truth, i.i.d. and stratified as the median over seeds."""
    size = (192, 108)
    truth_job = headless.Job.make("env_shadows", "default", size, 0.7, env="studio")
    truth = reference(truth_job, gpu, 512)
    seeds = (1, 2, 3)
    for count in (16, 32):
        def rmse(scheme, seed):
            _, out = _render(gpu, _job(count, scheme, seed, size), batch=True)
            return errors(out, truth, "V")["rmse"]

        iid = np.median([rmse("iid", s) for s in seeds])
        stratified = np.median([rmse("stratified", s) for s in seeds])
        median_cut = rmse("median_cut", 1)
        assert stratified < iid and median_cut < iid, (count, iid, stratified, median_cut)


def test_flip_is_zero_against_itself_and_grows_with_a_blur(gpu):
    job = headless.Job.make("env_shadows", "default", (128, 72), 0.7, env="studio")
    out = headless.render(job, gpu).outputs
    mask = out["A"] > 0
    same, error = perceptual.flip_figures(out["rgb"], out["rgb"], mask)
    assert same == {"flip_mean": 0.0, "flip_p95": 0.0} and error.max() == 0.0
    figures = [perceptual.flip_figures(uniform_filter(out["rgb"], (k, k, 1)), out["rgb"], mask)[0]
               for k in (3, 7, 15)]
    means = [f["flip_mean"] for f in figures]
    assert 0 < means[0] < means[1] < means[2] and figures[2]["flip_p95"] > figures[0]["flip_p95"]


def test_the_worst_window_is_where_the_error_is():
    error = np.zeros((90, 160), np.float32)
    error[50:60, 100:120] = 1.0
    x, y = perceptual.worst_window(error, (40, 20))
    assert x <= 100 and x + 40 >= 120 and y <= 50 and y + 20 >= 60
    panel = perceptual.crop_panel(np.zeros((90, 160, 3)), np.ones((90, 160, 3)), error, (40, 20), scale=2)
    assert panel.shape == (40, 2 * (3 * 40 + 8), 3) and panel.dtype == np.uint8
    # Only where the figures are taken: a larger error off the mask (the background) is passed over.
    error[0:20, 0:40] = 5.0
    mask = np.ones_like(error, bool)
    mask[0:30, 0:50] = False
    assert perceptual.worst_window(error * mask, (40, 20)) == (x, y)


def test_stratified_directions_follow_the_map():
    """Every stratum of the unit square gets one sample, so the directions cover the map's energy
    evenly: the share of samples on each face is within one stratum row of its energy share."""
    from lesson_app.lights.environment.cube import direction_to_texel
    from lesson_app.lights.environment.envmap import load_env

    env = load_env("studio")
    count = 400
    dirs, weight = brute_force.directions(env, count, "stratified", 3)
    lum = (env.faces.astype(np.float64) @ np.array([0.2126, 0.7152, 0.0722])) * env.solid_angles()
    share = lum.sum(axis=(1, 2)) / lum.sum()
    a, _ = brute_force.grid_shape(count)
    face, _, _ = direction_to_texel(dirs, env.size)
    counts = np.bincount(face, minlength=6) / count
    assert np.abs(counts - share).max() <= 1.0 / a + 1e-9, (counts, share)
