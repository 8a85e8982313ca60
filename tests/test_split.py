"""The environment map's split into area lights (docs/lecture.md, slide 2.2): exact cover,
energy kept, the slide's growth rule, the sun, black maps, median cut, the irradiance the lights
give, the cache, and `lesson-app split-env`."""

import json
import math
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from lesson_app.cli import main
from lesson_app.errors import LessonError
from lesson_app.lights.environment import skies, split as split_module
from lesson_app.lights.environment.envmap import BUILTINS, LUMINANCE, EnvMap, builtin, save_latlong_exr
from lesson_app.lights.environment.split import SPLITS, SPLITTERS, split_env, to_json


def _random_map():
    """Random radiance over four decades, with black patches: every case of the growth rule."""
    rng = np.random.default_rng(7)
    faces = (rng.random((6, 16, 16, 3)) ** 4 * 100).astype(np.float32)
    faces[rng.random((6, 16, 16)) < 0.2] = 0.0
    faces[1, 2:9, 3:12] = 0.0
    return EnvMap(faces, "random")


MAPS = {name: (lambda name=name: builtin(name)) for name in BUILTINS}
MAPS["random"] = _random_map
MAPS["black"] = lambda: EnvMap(np.zeros((6, 16, 16, 3), np.float32), "black")


def _cover(env, split):
    count = np.zeros((6, env.size, env.size), int)
    for a in split.lights + split.dark:
        x0, y0, x1, y1 = a.rect
        assert 0 <= x0 < x1 <= env.size and 0 <= y0 < y1 <= env.size
        assert a.texels == (x1 - x0) * (y1 - y0)
        count[a.face, y0:y1, x0:x1] += 1
    return count


@pytest.mark.parametrize("splitter", SPLITTERS)
@pytest.mark.parametrize("name", list(MAPS))
def test_lights_and_dark_rectangles_cover_every_texel_exactly_once(name, splitter):
    env = MAPS[name]()
    for t in (0.05, 0.3):
        assert (_cover(env, split_env(env, t, splitter)) == 1).all()


@pytest.mark.parametrize("splitter", SPLITTERS)
@pytest.mark.parametrize("name", list(MAPS))
def test_the_lights_keep_the_maps_energy(name, splitter):
    env = MAPS[name]()
    total = env.energy()
    for t in (0.05, 0.3):
        s = split_env(env, t, splitter)
        np.testing.assert_allclose(s.total_energy, total, rtol=1e-12)
        got = np.sum([a.energy for a in s.lights], axis=0, dtype=np.float64) if s.lights else np.zeros(3)
        assert np.abs(got - total).max() <= 1e-5 * max(total.max(), 1e-300) or not total.any()
        omega = env.solid_angles()
        for a in s.lights:
            x0, y0, x1, y1 = a.rect
            assert a.solid_angle == pytest.approx(omega[a.face, y0:y1, x0:x1].sum(), rel=1e-12)
            np.testing.assert_allclose(a.radiance * a.solid_angle, a.energy, rtol=1e-12)
            assert a.energy @ LUMINANCE > 0 and abs(np.linalg.norm(a.direction) - 1) < 1e-12
        for a in s.dark:  # a dark rectangle holds black texels only
            x0, y0, x1, y1 = a.rect
            assert not env.faces[a.face, y0:y1, x0:x1].any()


@pytest.mark.parametrize("name", list(MAPS))
def test_a_smaller_threshold_never_gives_more_lights(name):
    env = MAPS[name]()
    sweep = [2.0 ** -k for k in range(10, -1, -1)]  # 1/1024 ... 1, by factors of two
    counts = [len(split_env(env, t).lights) for t in sweep]
    assert counts == sorted(counts), counts
    if name not in ("black", "studio"):
        assert counts[-1] > 10 * counts[0]  # and t really matters


def test_the_sun_gets_a_light_of_its_own():
    env = builtin("sun")
    sun_energy = skies.SUN_SKY * skies.SUN_RATIO * skies.disc_solid_angle(skies.SUN_RADIUS)
    lum = env.faces[..., 0]
    f, r, c = np.unravel_index(np.argmax(lum), lum.shape)
    for t in (0.02, 0.1, 0.5):
        s = split_env(env, t)
        (light,) = [a for a in s.lights if a.face == f and a.rect[0] <= c < a.rect[2] and a.rect[1] <= r < a.rect[3]]
        assert light.texels <= 9, (t, light.rect)
        assert light.energy[0] > (0.9 if t < 0.5 else 0.6) * sun_energy
        assert light.direction @ skies.SUN_DIRECTION > math.cos(2 / 64)
        others = max(a.radiance[0] for a in s.lights if a is not light)
        assert others < light.radiance[0]


@pytest.mark.parametrize("splitter", SPLITTERS)
def test_a_black_map_gives_no_lights_and_no_error(splitter):
    env = MAPS["black"]()
    s = split_env(env, 0.1, splitter)
    assert s.lights == [] and not s.total_energy.any()
    assert len(s.dark) == 6  # a black face is one dark rectangle
    assert to_json(s)["lights"] == []


def _face_map(values: dict) -> EnvMap:
    """Face +X black but for the given texels {(row, col): radiance}; the other faces black."""
    faces = np.zeros((6, 64, 64, 3), np.float32)
    for (row, col), v in values.items():
        faces[0, row, col] = v
    return EnvMap(faces, f"face {sorted(values.items())}")


def test_growth_takes_the_strip_of_largest_ratio_first():
    # seed 1 at (32, 32), 0.5 to its right and 0.28 to its left; t = 0.2. The right strip's
    # ratio is 0.5: it is taken; then the left one's is 0.28 / 1.5 < t: it is not. Taking the
    # left first (0.28 > t) would have let the right one in too (0.5 / 1.28 > t).
    s = split_env(_face_map({(32, 32): 1.0, (32, 33): 0.5, (32, 31): 0.28}), 0.2)
    rects = sorted(a.rect for a in s.lights)
    assert rects == [(31, 32, 32, 33), (32, 32, 34, 33)]


def test_growth_stops_at_the_threshold():
    env = _face_map({(10, 40): 1.0, (11, 40): 0.3})
    assert [a.rect for a in split_env(env, 0.25).lights] == [(40, 10, 41, 12)]
    assert sorted(a.rect for a in split_env(env, 0.35).lights) == [(40, 10, 41, 11), (40, 11, 41, 12)]


def test_radiance_is_energy_over_solid_angle_not_over_texel_count():
    s = split_env(builtin("white"), 0.1)
    radiance = np.array([a.radiance for a in s.lights])
    np.testing.assert_allclose(radiance, 1.0, rtol=1e-6)
    per_texel = np.array([a.energy[0] / a.texels for a in s.lights])  # the slide's E_total / N
    assert per_texel.max() / per_texel.min() > 3  # would make the corners' lights 3x dimmer


def test_median_cut_matches_the_greedy_light_count_and_cuts_at_the_energy_median():
    env = builtin("sky")
    for t in (0.01, 0.05, 0.2):
        assert len(split_env(env, t, "median_cut").lights) == len(split_env(env, t).lights)
    # On the white map, 8 lights a face: 3 halvings of each face, into regions of equal energy
    faces = split_module.split_faces(builtin("white"))
    rects = split_module.cut_faces(faces, 48)
    energy = [faces[f].lum[y0:y1, x0:x1].sum() for f, (x0, y0, x1, y1) in rects]
    assert len(rects) == 48 and max(energy) / min(energy) < 1.1


@pytest.mark.parametrize("splitter", SPLITTERS)
@pytest.mark.parametrize("name", ["sky", "studio", "white"])
def test_the_lights_give_the_maps_unshadowed_irradiance(name, splitter):
    env = builtin(name)
    rng = np.random.default_rng(11)
    normals = rng.normal(size=(50, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    d = env.directions().reshape(-1, 3)
    e = env.faces.reshape(-1, 3).astype(np.float64) * env.solid_angles().reshape(-1, 1)
    want = np.maximum(normals @ d.T, 0) @ e @ LUMINANCE
    s = split_env(env, 0.2, splitter)
    ld = np.array([a.direction for a in s.lights])
    le = np.array([a.radiance * a.solid_angle for a in s.lights])
    got = np.maximum(normals @ ld.T, 0) @ le @ LUMINANCE
    # Relative to the normal's own irradiance, or to the mean where a normal sees the studio's
    # boxes only at grazing angles (a relative error of almost nothing says nothing).
    err = np.abs(got - want) / np.maximum(want, want.mean())
    assert err.max() <= 0.02, err.max()


def test_splits_are_cached_per_map_threshold_and_splitter():
    env = EnvMap(builtin("sky", 16).faces, "cache test")
    before = SPLITS.computed
    a = split_env(env, 0.1)
    assert split_env(env, 0.1) is a and split_env(EnvMap(env.faces, "cache test"), 0.1) is a
    assert SPLITS.computed == before + 1
    split_env(env, 0.2)
    assert SPLITS.computed == before + 2
    split_env(env, 0.1, "median_cut")  # reuses the cached greedy split for its light count
    assert SPLITS.computed == before + 3
    other = EnvMap(env.faces * 2, "cache test")
    assert split_env(other, 0.1) is not a and SPLITS.computed == before + 4


def test_the_split_of_a_64_face_cube_takes_well_under_a_second():
    env = EnvMap(builtin("sky").faces, "timing")  # a new key: nothing cached
    start = time.perf_counter()
    s = split_env(env, 0.1)
    assert time.perf_counter() - start < 0.5 and len(s.lights) > 100


@pytest.mark.parametrize("t", [0, -0.1, 1.5, float("nan"), "x"])
def test_thresholds_outside_zero_to_one_are_refused(t):
    with pytest.raises(LessonError, match=r"threshold .*(\(0, 1\]|not a number)"):
        split_env(builtin("white", 4), t)


def test_an_unknown_splitter_is_refused_with_a_suggestion():
    with pytest.raises(LessonError, match=r"unknown splitter 'median' \(did you mean 'median_cut'\?\)"):
        split_env(builtin("white", 4), 0.1, "median")


# --- the command ---------------------------------------------------------------------------

def test_split_env_writes_the_lights_as_json_and_a_picture(tmp_path, capsys):
    out, png = tmp_path / "studio.json", tmp_path / "studio.png"
    code = main(["split-env", "--env", "studio", "--threshold", "0.1", "--json", str(out), "--png", str(png)])
    assert code == 0, capsys.readouterr().err
    data = json.loads(out.read_text())
    s = split_env(builtin("studio"), 0.1)
    assert data["face_size"] == 64 and data["threshold"] == 0.1 and data["splitter"] == "greedy"
    np.testing.assert_allclose(data["total_energy"], s.total_energy)
    assert len(data["lights"]) == len(s.lights) and len(data["dark"]) == len(s.dark) > 0
    fields = {"face", "rect", "texels", "solid_angle", "direction", "radiance", "energy"}
    for got, a in zip(data["lights"], s.lights):
        assert set(got) == fields
        assert got["face"] == a.face and tuple(got["rect"]) == a.rect and got["texels"] == a.texels
        np.testing.assert_allclose(got["energy"], a.energy)
        np.testing.assert_allclose(got["direction"], a.direction)
    assert Image.open(png).size == (4 * 64 * 4, 2 * 3 * 64 * 4 + 4)


def test_the_picture_fills_each_light_with_its_radiance():
    from lesson_app.lights.environment import split_picture

    env = builtin("white", 16)
    s = split_env(env, 0.1)
    img = split_picture.picture(env, s)
    lights = img[img.shape[0] // 2 + 8:]  # the lower cross: the lights
    grey = split_picture.tonemap(np.ones(3), split_picture.exposure_for(env))
    inside = (lights != split_picture.OUTLINE).any(-1) & (lights != 48).any(-1)
    assert inside.mean() > 0.3 and (lights[inside] == grey).all()


def _fails(capsys, tmp_path, args, *needles):
    out = tmp_path / "out.json"
    code = main(["split-env", "--json", str(out), *args])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    for needle in needles:
        assert needle in err[0], err[0]
    assert not out.exists() and not (tmp_path / "out.png").exists()


@pytest.mark.parametrize("args, needles", [
    (["--env", "sky", "--threshold", "0"], ["--threshold 0", "(0, 1]"]),
    (["--env", "sky", "--threshold", "1.5"], ["--threshold 1.5"]),
    (["--env", "sky", "--threshold", "abc"], ["--threshold", "abc"]),
    (["--env", "sky", "--threshold", "0.1", "--splitter", "mediancut"], ["did you mean 'median_cut'"]),
    (["--env", "skye", "--threshold", "0.1"], ["did you mean 'sky'"]),
    (["--env", "sky", "--threshold", "0.1", "--size", "0"], ["size 0"]),
    (["--env", "sky", "--threshold", "0.1", "--png", "/nonexistent/x.png"], ["/nonexistent"]),
])
def test_split_env_bad_input(capsys, tmp_path, args, needles):
    _fails(capsys, tmp_path, [a.replace("out.png", str(tmp_path / "out.png")) for a in args], *needles)


def test_split_env_bad_files(capsys, tmp_path):
    (tmp_path / "cut.exr").write_bytes(b"v/1\x01\x02\x00\x00\x00" + bytes(100))
    _fails(capsys, tmp_path, ["--env", str(tmp_path / "cut.exr"), "--threshold", "0.1",
                              "--png", str(tmp_path / "out.png")], "cut.exr")
    img = np.ones((8, 16, 3), np.float32)
    img[1, 1] = np.nan
    save_latlong_exr(tmp_path / "nan.exr", img)
    _fails(capsys, tmp_path, ["--env", str(tmp_path / "nan.exr"), "--threshold", "0.1"], "nan.exr", "1 texel is NaN")
    code = main(["split-env", "--env", str(tmp_path / "nan.exr"), "--threshold", "0.1", "--sanitize",
                 "--json", str(tmp_path / "ok.json")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 0 and len(err) == 1 and "warning" in err[0] and Path(tmp_path / "ok.json").exists()


def test_a_large_map_is_split_on_faces_summed_in_blocks():
    """Faces over SPLIT_FACE texels are summed 2 x 2 (energies and solid angles add exactly):
    the lights keep the map's energy, their rectangles, scaled to the map's faces, cover every
    texel once, and the borders drawn over the map's own faces follow them."""
    from lesson_app.lights.environment.lighting import split_borders

    n = 2 * split_module.SPLIT_FACE
    rng = np.random.default_rng(2)
    faces = (0.1 + rng.random((6, n, n, 3)) ** 16 * 20).astype(np.float32)
    env = EnvMap(faces, "large")
    split = split_module.SplitCache().get(env, 0.02)[0]
    assert split.face_size == split_module.SPLIT_FACE
    kept = np.sum([a.energy for a in split.lights + split.dark], axis=0)
    assert np.abs(kept - env.energy()).max() <= 1e-9 * env.energy().max()
    count = np.zeros((6, n, n), int)
    for a in split.lights + split.dark:
        x0, y0, x1, y1 = split.rect_on(a, n)
        count[a.face, y0:y1, x0:x1] += 1
    assert (count == 1).all()
    borders = split_borders(split, n)
    first = split.lights[0]
    x0, y0, x1, y1 = split.rect_on(first, n)
    assert borders[first.face, y0, x0] == 1 and borders.shape == (6, n, n)


def test_a_face_size_without_a_fitting_factor_is_split_as_it_is():
    """514 = 2 x 257: halving leaves faces over SPLIT_FACE, and no factor brings them between
    half of it and it; a prime size likewise: the split works on the map's own faces."""
    for n in (514, 257):
        assert split_module.split_faces(EnvMap(np.ones((6, n, n, 3), np.float32), "odd"))[0].n == n
    assert split_module.split_faces(EnvMap(np.ones((6, 300, 300, 3), np.float32), "even"))[0].n == 150
