"""The two real HDRIs shipped as test data (tests/data/hdri, CC0): each loads, its default split
keeps the map's energy, and step 6 renders it with its shadows against the ray-cast truth."""

from pathlib import Path

import numpy as np
import pytest

from lesson_app import headless
from lesson_app.lights import envfile
from lesson_app.lights.split import SplitCache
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


@pytest.mark.parametrize("path", MAPS, ids=lambda p: p.stem)
def test_step6_on_a_real_map_is_close_to_its_truth(gpu, path):
    """Shadow RMSE of V against the map's own ray-cast truth, where the shadow is (the accuracy
    tool's figure, against a truth of as many directions: at 128 the truth itself is 0.02 to 0.04
    off), at most 0.05 with the split sized (lights/light_groups.py) as by default; far fewer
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
