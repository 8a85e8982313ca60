"""The split sized by what it buys (lesson_app/lights/environment/light_groups.py): the lights that carry the
energy on their own, the rest merged into a few large lights, nothing lost or counted twice; a
group's light gives its members' unshadowed irradiance exactly; the count follows the map; the
wide bright lights cut into lights of the map that tile them and hold their energy."""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lesson_app.lights.environment import envfile
from lesson_app.lights.environment.envmap import LUMINANCE, EnvMap, builtin
from lesson_app.lights.environment.light_groups import group
from lesson_app.lights.environment.split import SplitCache, cut_light, split_face
from lesson_app.steps import get_step

HDRI = Path(__file__).parent / "data" / "hdri"
DEFAULTS = get_step("env_shadows").knob_values()
KNOBS = (float(DEFAULTS["rest_share"]), int(DEFAULTS["max_lights"]), float(DEFAULTS["merge_error"]))
CUT = float(DEFAULTS["cut_error"])


def _random_map():
    """Many small lights of every brightness over a dim sky: a real map's kind of split."""
    rng = np.random.default_rng(3)
    faces = (0.05 + rng.random((6, 32, 32, 3)) ** 8 * 50).astype(np.float32)
    return EnvMap(faces, "random")


def _maps():
    return {"studio.exr": lambda: envfile.load(str(HDRI / "studio.exr")),
            "sunset.exr": lambda: envfile.load(str(HDRI / "sunset.exr")),
            "random": _random_map, "sky": lambda: builtin("sky")}


def _split(env):
    return SplitCache().get(env, float(DEFAULTS["threshold"]))[0]


@pytest.mark.parametrize("name", list(_maps()))
def test_the_groups_keep_the_maps_energy_and_count_each_light_once(name):
    env = _maps()[name]()
    split = _split(env)
    g = group(split, *KNOBS)
    assert g.merged, "a map of many lights is merged at the defaults"
    kept = np.sum([a.energy for a in g.lights + split.dark], axis=0)
    assert np.abs(kept - env.energy()).max() <= 1e-9 * env.energy().max()
    # Every light of the split either on its own or a member of exactly one group.
    assert len(g.own) + sum(len(m.members) for m in g.merged) == len(split.lights)
    index = {id(a): i for i, a in enumerate(split.lights)}
    seen = sorted([index[id(a)] for a in g.own] + [i for m in g.merged for i in m.members])
    assert seen == list(range(len(split.lights)))
    # At most max_lights lights in all (before the wide bright ones are cut); and, short of
    # that, each merged light of several members is as cheap in error as the knob says: its
    # share of the energy times tan(sigma), sigma from its cap's solid angle, at most
    # merge_error.
    assert len(g.own) + len(g.merged) <= KNOBS[1]
    total = float(split.total_energy @ LUMINANCE)
    for m in g.merged:
        if len(m.members) > 1 and len(g.own) + len(g.merged) < KNOBS[1]:
            sigma = math.acos(1.0 - m.solid_angle / (2 * math.pi))
            assert float(m.energy @ LUMINANCE) / total * math.tan(sigma) <= KNOBS[2] * (1 + 1e-9)
    own, rest = g.shares()
    assert own + rest == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("name", list(_maps()))
def test_the_own_lights_are_the_brightest_and_stop_at_the_share_or_the_count(name):
    split = _split(_maps()[name]())
    rest_share, max_lights, merged = KNOBS
    g = group(split, *KNOBS)
    lum = lambda a: float(np.dot(a.energy, LUMINANCE))
    dimmest_own = min(lum(a) for a in g.own)
    own_ids = {id(a) for a in g.own}
    assert all(lum(a) <= dimmest_own for a in split.lights if id(a) not in own_ids)
    own, rest = g.shares()
    if len(g.own) < max_lights // 2:  # stopped by the share: the rest under it, one light fewer not
        assert rest < rest_share
        assert rest + lum(g.own[-1]) / float(np.dot(split.total_energy, LUMINANCE)) >= rest_share
    else:  # stopped by the count: half the lights, the other half the rest's
        assert len(g.own) == max_lights // 2


def test_a_map_of_few_lights_keeps_every_light_on_its_own():
    """The built-in studio's 9 lights, under max_lights: drawn as the split made them."""
    split = _split(builtin("studio"))
    g = group(split, *KNOBS)
    assert not g.merged and len(g.own) == len(split.lights)


def test_rest_share_zero_is_the_split_itself():
    split = _split(_random_map())
    g = group(split, 0.0, *KNOBS[1:])
    assert not g.merged and len(g.own) == len(split.lights)


def _cap_irradiance(normal, direction, solid_angle, energy):
    """A uniform cap wholly above the horizon: L pi sin^2(sigma) cos(theta), L = E / Omega."""
    cos_sigma = 1.0 - solid_angle / (2 * math.pi)
    return energy / solid_angle * math.pi * (1.0 - cos_sigma ** 2) * float(np.dot(normal, direction))


@pytest.mark.parametrize("name", ["studio.exr", "sunset.exr", "random"])
def test_a_group_gives_its_members_unshadowed_irradiance_exactly(name):
    """Where every member lies wholly above the horizon, irradiance is linear in the members'
    mean directions, which the group's cap matches (the first moment)."""
    split = _split(_maps()[name]())
    g = group(split, *KNOBS)
    rng = np.random.default_rng(5)
    tried = 0
    for m in g.merged:
        members = [split.lights[i] for i in m.members]
        for _ in range(20):
            n = m.direction + 0.3 * rng.normal(size=3)
            n /= np.linalg.norm(n)
            sigma = math.acos(1.0 - m.solid_angle / (2 * math.pi))
            if math.acos(min(float(n @ m.direction), 1.0)) + sigma >= math.pi / 2:
                continue
            if any(math.acos(min(float(n @ a.direction), 1.0)) + math.acos(1 - a.solid_angle / (2 * math.pi))
                   >= math.pi / 2 for a in members):
                continue
            want = sum(_cap_irradiance(n, a.direction, a.solid_angle, float(a.energy @ LUMINANCE)) for a in members)
            got = _cap_irradiance(n, m.direction, m.solid_angle, float(m.energy @ LUMINANCE))
            assert got == pytest.approx(want, rel=1e-9)
            tried += 1
    assert tried >= 10


def test_a_group_of_one_light_is_that_light():
    from lesson_app.lights.environment.light_groups import LightTables

    split = _split(_random_map())
    i = max(range(len(split.lights)), key=lambda i: split.lights[i].solid_angle)
    a = split.lights[i]
    lum = np.array([float(b.energy @ LUMINANCE) for b in split.lights])
    m = LightTables(split.lights, lum, float(lum.sum())).merge((i,))
    assert np.allclose(m.direction, a.direction, atol=1e-12)
    assert m.solid_angle == pytest.approx(a.solid_angle, rel=1e-9)
    assert np.allclose(m.energy, a.energy) and np.allclose(m.radiance, a.radiance, rtol=1e-9)


def test_explain_names_both_groups_and_their_shares(tmp_path):
    env_file = HDRI / "studio.exr"
    p = subprocess.run([sys.executable, "-m", "lesson_app", "render", "--step", "env_shadows",
                        "--env", str(env_file), "--size", "64x36", "--out", str(tmp_path / "r.png"),
                        "--explain"], capture_output=True, text=True, timeout=300,
                       env={**os.environ, "LESSON_APP_CACHE": str(tmp_path / "cache")})
    assert p.returncode == 0, p.stderr
    line = next(line for line in p.stdout.splitlines() if "lights from" in line)
    assert "821 lights" in line and "15 lights shadowed on their own (93.3 %" in line, line
    assert "806 dim ones merged into 15 large lights (6.7 %)" in line, line
    assert p.stderr.count("clamped") == 1, p.stderr  # each warning once per command


def _weight(a, total):
    """share x tan(sigma), sigma of the cap of the light's solid angle, computed here apart."""
    sigma = math.acos(1.0 - a.solid_angle / (2 * math.pi))
    return float(a.energy @ LUMINANCE) / total * math.tan(sigma)


def _inside(inner, outer):
    return outer[0] <= inner[0] and outer[1] <= inner[1] and inner[2] <= outer[2] and inner[3] <= outer[3]


@pytest.mark.parametrize("name", ["studio", "sky", "studio.exr", "random"])
def test_the_wide_bright_lights_are_cut_into_lights_that_tile_them(name):
    """After the cut every light on its own weighs at most cut_error (or is one texel); each is
    a rectangle inside one light of the split, the pieces of a light do not overlap, and
    together with the merged lights and the black rectangles they hold the map's energy."""
    maps = {**_maps(), "studio": lambda: builtin("studio")}
    env = maps[name]()
    split = _split(env)
    total = float(split.total_energy @ LUMINANCE)
    before = group(split, *KNOBS)
    g = group(split, *KNOBS, cut_error=CUT, env=env)
    assert all(_weight(a, total) <= CUT or a.texels == 1 for a in g.own)
    kept = np.sum([a.energy for a in g.lights + split.dark], axis=0)
    assert np.abs(kept - env.energy()).max() <= 1e-9 * env.energy().max()
    assert [m.members for m in g.merged] == [m.members for m in before.merged]
    for a in before.own:  # each light of the split: as it was, or tiled by its pieces
        pieces = [b for b in g.own if b.face == a.face and _inside(b.rect, a.rect)]
        assert np.allclose(np.sum([b.energy for b in pieces], axis=0), a.energy, rtol=1e-9, atol=0)
        covered = sum(b.texels for b in pieces)
        assert covered <= a.texels
        mask = np.zeros((a.rect[3], a.rect[2]), int)
        for b in pieces:
            mask[b.rect[1]:b.rect[3], b.rect[0]:b.rect[2]] += 1
        assert mask.max() == 1
    assert len(g.own) - len(before.own) == g.cut[1] - g.cut[0]
    heavy = [a for a in before.own if _weight(a, total) > CUT and a.texels > 1]
    assert g.cut[0] == len(heavy)


def test_the_studio_split_cuts_its_two_soft_boxes_and_says_so():
    """The built-in studio's two soft boxes carry most of the light over 21 and 36 degrees:
    the lights the cut is for; its dim lamps stay as the split made them."""
    env = builtin("studio")
    split = _split(env)
    g = group(split, *KNOBS, cut_error=CUT, env=env)
    assert g.cut[0] == 2 and g.cut[1] >= 4
    assert f"2 wide bright ones cut into {g.cut[1]}" in g.describe()
    small = [a for a in split.lights if a.solid_angle < 0.05]
    assert all(any(b is a for b in g.own) for a in small)
    assert group(split, *KNOBS, cut_error=0.0, env=env).own == group(split, *KNOBS).own


def test_a_cut_halves_a_light_at_its_energy_median():
    """cut_light: two rectangles that tile the light across its longer side, their energies and
    solid angles adding up to its own, as close to halves of its energy as a whole strip allows."""
    env = builtin("studio")
    split = _split(env)
    a = max(split.lights, key=lambda a: a.solid_angle)
    halves = cut_light(env, split, a)
    assert len(halves) == 2
    (x0, y0, x1, y1) = a.rect
    longer = 0 if x1 - x0 >= y1 - y0 else 1
    assert sum(h.rect[2 + longer] - h.rect[longer] for h in halves) == a.rect[2 + longer] - a.rect[longer]
    assert sum(h.texels for h in halves) == a.texels
    assert np.allclose(halves[0].energy + halves[1].energy, a.energy, rtol=1e-12)
    assert halves[0].solid_angle + halves[1].solid_angle == pytest.approx(a.solid_angle, rel=1e-12)
    # The cut is at the strip nearest the median, from the map's own texels (energy = luminance
    # times solid angle; the built-in's faces are the split's).
    lum = (env.faces[a.face].astype(np.float64) @ LUMINANCE) * env.solid_angles()[a.face]
    region = lum[y0:y1, x0:x1]
    profile = region.sum(axis=0) if longer == 0 else region.sum(axis=1)
    k = halves[0].rect[2 + longer] - a.rect[longer]
    gaps = [abs(profile[:j].sum() - profile[j:].sum()) for j in range(1, len(profile))]
    assert gaps[k - 1] == pytest.approx(min(gaps), rel=1e-9, abs=1e-15)
    one = split_face(env, a.face, split.face_size).light((x0, y0, x0 + 1, y0 + 1))
    parts = cut_light(env, split, one)
    assert len(parts) == 1 and parts[0] is one
