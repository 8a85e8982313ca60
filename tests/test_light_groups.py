"""The split sized by what it buys (lesson_app/lights/light_groups.py): the lights that carry the
energy on their own, the rest merged into a few large lights, nothing lost or counted twice; a
group's light gives its members' unshadowed irradiance exactly; the count follows the map."""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lesson_app.lights import envfile
from lesson_app.lights.envmap import LUMINANCE, EnvMap, builtin
from lesson_app.lights.light_groups import group
from lesson_app.lights.split import SplitCache
from lesson_app.steps import get_step

HDRI = Path(__file__).parent / "data" / "hdri"
DEFAULTS = get_step("env_shadows").knob_values()
KNOBS = (float(DEFAULTS["rest_share"]), int(DEFAULTS["max_lights"]), float(DEFAULTS["merge_error"]))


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
    # Each merged light of several members is as cheap in error as the knob says: its share
    # of the energy times tan(sigma), sigma from its cap's solid angle, at most merge_error.
    total = float(split.total_energy @ LUMINANCE)
    for m in g.merged:
        if len(m.members) > 1:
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
    if len(g.own) < max_lights:  # stopped by the share: the rest under it, one light fewer not
        assert rest < rest_share
        assert rest + lum(g.own[-1]) / float(np.dot(split.total_energy, LUMINANCE)) >= rest_share
    else:
        assert len(g.own) == max_lights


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
    from lesson_app.lights.light_groups import _Tables

    split = _split(_random_map())
    i = max(range(len(split.lights)), key=lambda i: split.lights[i].solid_angle)
    a = split.lights[i]
    lum = np.array([float(b.energy @ LUMINANCE) for b in split.lights])
    m = _Tables(split.lights, lum, float(lum.sum())).merge((i,))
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
    assert "821 lights" in line and "32 lights shadowed on their own (96.2 %" in line, line
    assert "789 dim ones merged into 8 large lights (3.8 %)" in line, line
    assert p.stderr.count("clamped") == 1, p.stderr  # each warning once per command
