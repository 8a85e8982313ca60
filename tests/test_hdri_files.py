"""The two real HDRIs shipped as test data (tests/data/hdri, CC0): each loads, its default split
keeps the map's energy, and step 6 renders it with its shadows against the ray-cast truth."""

from pathlib import Path

import numpy as np
import pytest

from lesson_app import headless
from lesson_app.lights.environment import envfile
from lesson_app.lights.environment.split import SplitCache
from lesson_app.steps import get_step

HDRI = Path(__file__).parent / "data" / "hdri"
MAPS = sorted(HDRI.glob("*.exr"))


def test_both_maps_are_shipped_with_their_credits():
    assert [p.name for p in MAPS] == ["studio.exr", "sunset.exr"]
    assert "CC0" in (HDRI / "LICENSE.md").read_text()


@pytest.mark.parametrize("path", MAPS, ids=lambda p: p.stem)
def test_the_default_split_keeps_the_map_s_energy(path):
    env = envfile.load(str(path))
    t = float(get_step("env_shadows").knob_values()["threshold"])
    split, _ = SplitCache().get(env, t)
    kept = np.sum([a.energy for a in split.lights + split.dark], axis=0)
    assert np.abs(kept - env.energy()).max() <= 1e-9 * env.energy().max()
    assert np.allclose(split.total_energy, env.energy(), rtol=1e-12)
    # Every texel once: the rectangles' texels add up to the six faces'.
    assert sum(a.texels for a in split.lights + split.dark) == 6 * env.size ** 2
    assert len(split.lights) > 50  # a real map's many small bright texels (docs/environment.md)


def _lat_long(w: int = 512):
    """Directions of a 2:1 lat-long map's texel centres, (y, x, z), y up."""
    h = w // 2
    v, u = np.mgrid[0:h, 0:w]
    theta, phi = (v + 0.5) / h * np.pi, (u + 0.5) / w * 2 * np.pi
    return np.cos(theta), np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi)


def _write(path: Path, rgb: np.ndarray) -> Path:
    import OpenEXR

    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {"RGB": rgb.astype(np.float32)}).write(str(path))
    return path


def overcast_map(path: Path) -> Path:
    """The other kind the real maps do not cover: an overcast sky, its energy spread over the
    whole upper hemisphere (CIE's overcast luminance, (1 + 2 cos theta) / 3), a dim ground."""
    y, _, _ = _lat_long()
    lum = np.where(y > 0, (1 + 2 * np.clip(y, 0, 1)) / 3, 0.08)
    noise = np.random.default_rng(7).normal(0, 0.01, lum.shape)
    return _write(path, np.clip(np.stack([0.95 * lum, lum, 1.05 * lum], -1) + noise[..., None], 0, None))


def city_map(path: Path) -> Path:
    """And a city at night: a dark sky, hundreds of small lamps along the horizon, a few lit
    windows and a moon."""
    y, x, z = _lat_long()
    h, w = y.shape
    rng = np.random.default_rng(7)
    img = np.zeros((h, w, 3)) + np.where(y > 0, 0.01, 0.004)[..., None] * np.array([0.6, 0.7, 1.0])
    for _ in range(600):
        u, v = rng.integers(0, w), int(np.clip(h / 2 + rng.normal(0.03, 0.08) * h, h // 2 - 30, h - 2))
        img[v:v + 1, u:u + 1] += rng.lognormal(1.0, 1.2) * 4 * np.array([1.0, 0.8, 0.5])
    for _ in range(12):
        u, v = rng.integers(0, w - 5), rng.integers(h // 2 - 15, h // 2 + 10)
        img[v:v + 3, u:u + 5] += 40 * np.array([1.0, 0.9, 0.7])
    img += (((x - 0.3) ** 2 + (y - 0.8) ** 2 + (z - 0.5) ** 2) < 0.0008)[..., None] * 200.0
    return _write(path, img)


@pytest.fixture(scope="module")
def maps_of_other_kinds(tmp_path_factory):
    folder = tmp_path_factory.mktemp("hdri")
    return {"overcast": overcast_map(folder / "overcast.exr"), "city": city_map(folder / "city.exr")}


@pytest.mark.parametrize("kind", ["overcast", "city"])
def test_step6_on_maps_of_other_kinds_is_close_to_their_truth(gpu, maps_of_other_kinds, kind):
    """The same as below on maps the shipped ones do not stand for (made here, in code): the
    split sized to max_lights keeps an overcast sky and a city at night within 0.05."""
    _close_to_its_truth(gpu, maps_of_other_kinds[kind])


@pytest.mark.parametrize("path", MAPS, ids=lambda p: p.stem)
def test_step6_on_a_real_map_is_close_to_its_truth(gpu, path):
    _close_to_its_truth(gpu, path)


def _close_to_its_truth(gpu, path):
    """Shadow RMSE of V against the map's own ray-cast truth, where the shadow is (the accuracy
    tool's figure, against a truth of as many directions: at 128 the truth itself is 0.02 to 0.04
    off), at most 0.05 with the split sized (lights/environment/light_groups.py) as by default; far fewer
    lights shaded than split."""
    from lesson_app.accuracy import metrics
    from lesson_app.accuracy.measure import ENV_DIRECTIONS
    from lesson_app.reference.truth import reference

    job = headless.Job.make("env_shadows", "teapot", (96, 72), 0.0, [], env=str(path))
    result = headless.render(job)
    v = result.outputs["V"]
    truth = reference(job, gpu, samples=ENV_DIRECTIONS)
    f = metrics.case_metrics(v, truth["V"], truth["A"], truth["E"])
    assert f["shadow_pixels"] > 200 and f["shadow_rmse"] <= 0.05, f
    split = result.frame.environment[2]
    assert len(result.frame.lights) < len(split.lights) / 4 and result.frame.light_groups.merged
    assert np.isfinite(v).all()
