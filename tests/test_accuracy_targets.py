"""Every accuracy target a step file declares (`[[accuracy]]`), asserted on every built-in hard
scene at the quick size (`lesson-app accuracy --quick`): a case that misses its target today is
a strict xfail with its measured figure and why, so that a fix turns it into a failure to be
moved here as a pass. The ratchet (tests/accuracy_bounds.json, tests/test_accuracy.py) holds
only the figures no target speaks for."""

import json

import pytest

from lesson_app.accuracy import cases
from lesson_app.steps import get_step
from test_accuracy import BOUNDS

# (scene, case, figure): (measured at the quick size, why it misses the target)
_CSM_LEAK = "CSM's truncated series leaks where the receiver lies just behind its blocker across the filter"
_SHEXP_SHARP = ("a few harmonics hold no light a few degrees wide: the {} each cast the mesh a distinct shadow, "
                "which SHEXP blurs into one (docs/environment.md)")
_MOMENTS = ("the blocker depth from four moments, the lit share placed at the receiver: too deep where "
            "lit texels lie behind it, and no estimate tried was better on every scene (docs/soft_shadows.md)")
KNOWN = {
    ("grazing_fence", "moment_soft", "shadow_rmse"): (0.1816, _MOMENTS),
    ("grazing_fence", "csm", "leak"): (0.7245, _CSM_LEAK + " (a board nearly edge-on, 2.5 degrees)"),
    ("grazing_fence", "filter_size", "shadow_rmse"): (
        0.1014, "the board's shadow is a strip one or two pixels wide at the quick size, and two thirds of "
               "the error lie in its near end's penumbra, half a metre to two behind the board, a pixel "
               "or two of each row (0.072 at 192 x 144)"),
    ("grazing_fence", "pcss", "shadow_rmse"): (
        0.1206, "the board's shadow is a strip one or two pixels wide at the quick size, its edges the "
                "region's pixels (0.081 at 192 x 144)"),
    ("spot", "shexp", "shadow_rmse"): (0.1662, _SHEXP_SHARP.format("studio's three soft boxes")
                                          + "; and the head's spheres, bulging, darken the neck"),
    ("teapot", "shexp", "shadow_rmse"): (0.1127, _SHEXP_SHARP.format("studio's three soft boxes")),
    ("spot", "shexp@stage", "shadow_rmse"): (0.1344, _SHEXP_SHARP.format("stage's spot and soft box")),
    ("teapot", "shexp@stage", "shadow_rmse"): (0.1149, _SHEXP_SHARP.format("stage's spot and soft box")),
    ("gap_0p5", "moment_soft", "shadow_rmse"): (0.0568, _MOMENTS),
    ("gap_2", "moment_soft", "shadow_rmse"): (0.0415, _MOMENTS),
    ("grazing_2", "csm", "leak"): (0.2706, _CSM_LEAK),
    ("grazing_2", "moment_soft", "shadow_rmse"): (0.1248, _MOMENTS),
    ("gap_5", "moment_soft", "shadow_rmse"): (0.0497, _MOMENTS),
    ("grazing_5", "csm", "leak"): (0.1749, _CSM_LEAK),
    ("grazing_5", "moment_soft", "shadow_rmse"): (0.0593, _MOMENTS),
    ("grazing_10", "csm", "leak"): (0.2476, _CSM_LEAK),
    ("grazing_10", "moment_soft", "shadow_rmse"): (0.0853, _MOMENTS),
    ("grazing_post", "csm", "leak"): (0.4788, _CSM_LEAK + " (the post's foot, 3 degrees)"),
    ("grazing_post", "csm+contact", "leak"): (0.1236, "the contact preset's 32 terms over ground at 3 degrees: the ground just behind the post's foot lies within a step of it"),
    ("grazing_post", "moment_soft", "shadow_rmse"): (0.222, _MOMENTS),
    ("near_light", "moment_soft", "shadow_rmse"): (0.0619, _MOMENTS),
    ("deep_range", "moment_soft", "shadow_rmse"): (0.7487, "the two spheres near the light, a quarter of the map, cast dark discs where the truth is lit (mean V lit 0.83): their blocker depth from the moments of a search region as wide as the map is placed near the receiver, and their penumbra comes out a few texels wide"),
    ("thin", "csm+contact", "leak"): (0.2923, "the contact preset's 32 terms do not resolve a 0.7 % plate's gap"),
    ("thin", "moment_soft", "shadow_rmse"): (0.2711, _MOMENTS),
    ("spot", "moment_soft", "shadow_rmse"): (0.1087, _MOMENTS),
    ("teapot", "csm", "leak"): (0.1189, _CSM_LEAK + " (the spout and handle against the body)"),
    ("teapot", "moment_soft", "shadow_rmse"): (0.0666, _MOMENTS),
}


def declared_cases():
    """(scene, case, figure) for every target the step files declare on the built-in scenes."""
    out = []
    for scene in cases.HARD_SCENES:
        for step_id in cases.shadow_steps():
            step = get_step(step_id)
            for case in (step_id, *(f"{step_id}+{p}" for p in cases.preset_cases(step)),
                         *(f"{step_id}@{m}" for m in cases.map_cases(step, scene))):
                for t in cases.targets(scene, case):
                    out.append((scene.name, case, t.figure))
    return out


def _param(key):
    if key in KNOWN:
        figure, why = KNOWN[key]
        return pytest.param(*key, marks=pytest.mark.xfail(strict=True, reason=f"measured {figure:g}: {why}"),
                            id="/".join(key))
    return pytest.param(*key, id="/".join(key))


@pytest.fixture(scope="module")
def quick(quick_accuracy):
    return quick_accuracy[1]


@pytest.mark.parametrize("scene, case, figure", [_param(k) for k in declared_cases()])
def test_every_declared_target_holds(quick, scene, case, figure):
    c = next(c for c in quick["cases"] if c["scene"] == scene and c["step"] == case)
    target = next(t for t in c["targets"] if t["figure"] == figure)
    value = c["figures"][figure]
    assert target["holds"] is not False, f"{scene}, {case}: {figure} = {value:.4f}, target {target['text']}"


def test_the_known_misses_are_declared_targets():
    assert set(KNOWN) <= set(declared_cases())


def test_no_ratchet_bound_is_vacuous_or_looser_than_a_target():
    """The ratchet holds only figures no target speaks for, and never at a figure's worst."""
    held = json.loads(BOUNDS.read_text())
    targeted = {(s, c, f) for s, c, f in declared_cases()}
    for key, entry in held["cases"].items():
        scene, case = key.split("/")
        for name, bound in entry.items():
            figure, side = name.rsplit("_", 1)
            assert (scene, case, figure) not in targeted, f"{key}: {figure} has a target; not a ratchet bound"
            assert (bound < 1.0) if side == "max" else (bound > 0.0), f"{key}: {name} = {bound} holds nothing"


def test_a_target_is_read_from_its_step_file(tmp_path):
    """The targets come from the step's TOML: a malformed one is refused at load, naming it."""
    from lesson_app.accuracy_targets import parse
    from lesson_app.errors import LessonError

    ok = parse("x.toml", [{"figure": "leak", "at_most": 0.1, "except": ["contact"]}], {})
    assert ok[0].applies(("gap",)) and not ok[0].applies(("gap", "contact"))
    for bad, says in (([{"figure": "leaks", "at_most": 0.1}], "figure"),
                      ([{"figure": "leak"}], "one of at_most"),
                      ([{"figure": "leak", "at_most": 0.1, "on": ["grazin"]}], "scene kinds"),
                      ([{"figure": "leak", "at_most_times": 1.2}], "of ="),
                      ([{"figure": "leak", "at_most": 0.1, "preset": "nope"}], "preset"),
                      ([{"figure": "leak", "at_most": 0.1, "maps": "sky"}], "maps must be a list"),
                      ([{"figure": "leak", "at_most": 0.1, "maps": ["sky"]}], "no environment")):
        with pytest.raises(LessonError, match=says):
            parse("x.toml", bad, {})
    assert parse("x.toml", [{"figure": "leak", "at_most": 0.1, "maps": ["sky"]}], {}, environment=True)[0].maps == ("sky",)
