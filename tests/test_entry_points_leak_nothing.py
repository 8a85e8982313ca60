"""Every public way to render a frame frees what it made: over 200 calls of each (headless.render
without a renderer, the compare picture, the walkthrough's per-step render, a figure's frame),
the live GL objects, counted as tests/test_window.py counts them, do not grow."""

from dataclasses import replace

import pytest

from lesson_app import headless, walkthrough
from lesson_app.compare import render_compare
from lesson_app.figures.frames import FigureContext
from lesson_app.scene.format import load_scene
from lesson_app.steps import get_step
from test_window import gl_object_counts

SIZE = (32, 24)
SCENE = "contact"  # static: the cheapest frame
SETS = ["shadow_map_size=64"]
CALLS = 200
WARM_UP = 3


def _render():
    headless.render(headless.Job.make("shadow_map", SCENE, SIZE, 0.0, SETS))


def _compare():
    render_compare("shadow_map,pcf", SCENE, SIZE, 0.0, SETS)


def _walkthrough_step():
    # A step's render as the walkthrough makes it, without the presets (one picture a call).
    step = replace(get_step("shadow_map"), presets={})
    walkthrough.render_step(headless.shared_gpu(), load_scene(SCENE), step, SIZE, 0.0)


def _figure_frame():
    with FigureContext(quick=True).frame("shadow_map", SCENE, SETS, size=SIZE) as (result, _):
        result.outputs["V"].mean()


@pytest.mark.parametrize("call", [_render, _compare, _walkthrough_step, _figure_frame],
                         ids=["headless.render", "compare", "walkthrough step", "figure frame"])
def test_gl_objects_stay_flat_over_200_calls(gpu, call):
    for _ in range(WARM_UP):
        call()
    before = gl_object_counts()
    for _ in range(CALLS):
        call()
    after = gl_object_counts()
    grown = {kind: after[kind] - before[kind] for kind in before if after[kind] > before[kind]}
    assert not grown, f"after {CALLS} calls: {grown} more live objects (from {before})"
