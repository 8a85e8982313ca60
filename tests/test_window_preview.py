"""Previews while the view moves, the full picture once still (lesson_app/window/preview.py):
a real drag from the X server (xdotool) on the two slowest steps at 1280 x 720, the choice of
level, and the renderer's light budget and held frusta that a preview uses."""

import dataclasses
import statistics
import time

import glfw
import numpy as np
import pytest

from golden_images import compare, within_tolerance
from lesson_app.headless import Job, shared_gpu
from lesson_app.images import to_srgb8
from lesson_app.renderer import Renderer
from lesson_app.window.preview import DIVISORS, FULL, Cost, Level, Preview, candidates
from lesson_app.window.responsiveness import Recorder, drag
from window_harness import ENV, frame, xdotool
from window_harness import display, open_app  # noqa: F401 - the fixtures

WINDOW = (1280, 720)


def dragged(app, seconds: float):
    """A real drag across the view; the window's loop runs meanwhile. Returns the recorder
    and the frames presented while the camera moved: up to the last turn of the loop that saw
    it move. (xdotool's motion may end before its thread does; once the view is still, the
    window rightly refines it, and those frames are not the drag's.)"""
    xdotool("version")  # there, or the test says why not
    rec = Recorder(app)
    x0, w = app.layout.view_in_window
    thread = drag(glfw.get_x11_window(app.display.window), int(x0 + w / 3), app.layout.window_size[1] // 2, seconds)
    start = moved = time.perf_counter()
    seen = app.scene.camera.position.copy()
    while thread.is_alive():
        rec.turn()
        if not np.allclose(app.scene.camera.position, seen):
            moved, seen = time.perf_counter(), app.scene.camera.position.copy()
    return rec, [f for f in rec.frames if start <= f[0] <= moved]


@pytest.mark.parametrize("step", ["filter_size", "env_shadows"])
def test_a_drag_is_previewed_and_the_still_view_refined_to_the_full_picture(open_app, step):
    app = open_app(step, size=WINDOW, panel=True, quiet=0.25)
    start = app.scene.camera.position.copy()
    rec, during = dragged(app, 2.5)
    assert not np.allclose(app.scene.camera.position, start)  # the drag turned the camera
    assert len(during) >= 4
    assert all(not level.full for _, level, _, _ in during)  # every frame of the drag a preview
    assert all(size[0] * size[1] * 16 <= app.layout.size[0] * app.layout.size[1] for _, _, size, _ in during)
    assert all(said.startswith("picture:preview 1/") for *_, said in during)  # and the panel says so
    gaps = [b[0] - a[0] for a, b in zip(during, during[1:])]
    # Still: one full frame, which takes several times a preview's turn (a ratio of two times
    # measured in this run: the previews keep the window answering at a fraction of it; a
    # preview's turn is mostly the panel and the present, which no level makes cheaper).
    # (The drag's motion may have ended before xdotool's thread: then the full frame came while
    # the thread ran.) Its time: from the frame before it, less the quiet the window waits first.
    rec.until(lambda: app.still)
    assert app.scheduler.level.full and app.left.size == app.layout.size and app.left.light_limit is None
    at = next(i for i, f in enumerate(rec.frames) if f[1].full and f[0] > during[-1][0])
    refine = rec.frames[at][0] - rec.frames[at - 1][0] - app.scheduler.quiet
    # (Three times: step 6's stage map, its soft box cut in four, takes about a second for the
    # full frame and a quarter of one for a preview's turn here.)
    assert refine >= 3 * statistics.median(gaps), (refine, statistics.median(gaps))
    shown = frame(app)
    assert "picture:full" in app.panel.shown and app.sides.renders == len(rec.frames)  # not rendered again
    if step == "filter_size":  # the refined picture is the full render of that camera and knobs
        reference = Renderer(app.gpu, app.scene, app.session.step, app.session.knobs_of(app.session.step), app.layout.size)
        try:
            expected = to_srgb8(reference.render(app.session.clock.time()).read_target("display")[..., :3])
        finally:
            reference.release()
        view = shown[:, app.layout.x0:]
        assert within_tolerance(view, expected), compare(view, expected)


def test_a_knob_moved_is_previewed_then_refined(open_app):
    app = open_app("filter_size", size=(640, 360), quiet=0.3)
    frame(app)
    full = app.left.size
    assert app.scheduler.level.full and app.sides.renders == 1
    app.set_knob(app.session.step, "light_size", 2.0)
    frame(app)
    assert not app.scheduler.level.full and app.left.size != full  # the frame right after: a preview
    time.sleep(0.35)
    frame(app)
    assert app.scheduler.level.full and app.left.size == full and app.still


def test_levels_fit_the_budget_and_follow_what_frames_took():
    preview = Preview(frame=0.1)
    preview.overhead = 0.025
    # A step-6-like frame: 30 s at full size, most of it 9 lights' shading.
    preview.costs["slow"] = Cost(screen=0.2, shading=28.0, shadows=0.18, lights=9)
    level = preview.choose(["slow"])
    assert preview.predict(["slow"], level) <= preview.budget
    finer = candidates(9)[candidates(9).index(level) - 1]
    assert preview.predict(["slow"], finer) > preview.budget  # the finest that fits
    # A preview that overran: one level coarser; one far inside the budget: one level finer.
    preview.took(["slow"], level, 0.5)
    coarser = preview.choose(["slow"])
    assert candidates(9).index(coarser) == candidates(9).index(level) + 1
    preview.took(["slow"], coarser, 0.001)
    assert preview.choose(["slow"]) == level
    preview.costs["slower"] = Cost(screen=0.2, shading=28.0, shadows=9.0, lights=9)
    assert preview.choose(["slower"]) == candidates(9)[-1]  # nothing fits: the coarsest
    # Nothing known: the coarsest resolution, one light; a quick step: full resolution.
    assert preview.choose(["new"]) == Level(DIVISORS[-1], 1)
    preview.costs["quick"] = Cost(screen=0.01, shading=0.01, shadows=0.001, lights=1)
    assert preview.choose(["quick"]).full
    assert preview.choose(["quick", "slow"]) != Level(1)  # the split view: both sides count


def test_the_scheduler_previews_while_moving_and_stops_a_frame_input_made_stale():
    """The level each frame renders at, and when input stops the frame in progress: a full
    frame stops for any change, a preview only for a key; a frame during which input came is
    drawn again."""
    from types import SimpleNamespace

    from lesson_app import resources
    from lesson_app.steps import read_steps
    from lesson_app.window.scheduler import Scheduler
    from lesson_app.window.session import Session

    steps = read_steps(resources.steps_dir())
    session = Session(steps, steps[0], paused=True)
    clock = [100.0]
    camera = SimpleNamespace(position=np.zeros(3))
    scheduler = Scheduler(session, camera, quiet=0.25, now=lambda: clock[0])
    size = (64, 36)
    assert scheduler.choose() == FULL and not scheduler.still(size)  # nothing drawn yet
    scheduler.begin(FULL)
    scheduler.finished(scheduler.state(0.0, size), done=True)
    assert scheduler.still(size) and scheduler.choose() == FULL
    scheduler.begin(FULL)  # a full frame: the camera moving makes it stale
    camera.position = np.ones(3)
    scheduler.moved()
    assert scheduler.stale and not scheduler.still(size)
    scheduler.finished(scheduler.state(0.0, size), done=True)
    assert scheduler.drawn is None  # input during the frame: drawn again
    level = scheduler.choose()  # moving: a preview (nothing known yet: the coarsest)
    assert level == Level(DIVISORS[-1], 1)
    scheduler.begin(level)  # a preview runs on while the camera moves, and stops for a key
    scheduler.moved()
    assert not scheduler.stale
    scheduler.keyed()
    assert scheduler.stale
    scheduler.begin(level)
    scheduler.finished(scheduler.state(0.0, size, level), done=True)
    assert scheduler.level == level and scheduler.stopping(size) and not scheduler.still(size)
    assert scheduler.quiet_left() == pytest.approx(0.25)
    clock[0] += 0.3  # still for longer than `quiet`: the full picture
    assert scheduler.choose() == FULL and not scheduler.stopping(size) and scheduler.quiet_left() == 0.0


def test_the_light_budget_keeps_the_brightest_and_their_sum():
    job = Job.make("env_shadows", "default", (64, 36), 0.7, env=ENV)
    r = Renderer(shared_gpu(), job.scene, job.step, job.knobs, (64, 36))
    try:
        everything = r.frame_lights(_frame())
        r.light_limit = 2
        kept = r.frame_lights(_frame())
    finally:
        r.release()
    assert len(everything) > 2 and len(kept) == 2 and r.lights_offered == len(everything)
    power = lambda ls: np.sum([l.radiance for l in ls], axis=0)
    np.testing.assert_allclose(power(kept), power(everything), rtol=1e-9)
    brightest = sorted(everything, key=lambda l: -float(np.mean(l.radiance)))[:2]
    assert sorted(l.name for l in kept) == sorted(l.name for l in brightest)


def _frame():
    from lesson_app.frame import Frame

    return Frame(t=0.7, size=(64, 36), instances=[], frusta={}, camera={})


def test_held_frusta_keep_the_shadow_passes_cached_while_the_camera_moves():
    job = Job.make("pcf", "default", (64, 36), 0.7)
    scene = job.scene
    camera = scene.camera
    scene = dataclasses.replace(scene, camera=dataclasses.replace(camera, position=camera.position.copy()))
    r = Renderer(shared_gpu(), scene, job.step, job.knobs, (64, 36))
    try:
        r.render(0.7)
        status = lambda f: {p.kind: s for p, s, _ in f.ran if p.kind == "depth"}["depth"]
        scene.camera.position = scene.camera.position + np.array([0.3, 0.0, 0.0])
        r.hold_frusta = True
        assert status(r.render(0.7)) == "cached"
        r.hold_frusta = False  # the still frame: fitted to the camera again
        assert status(r.render(0.7)) == "ran"
    finally:
        r.release()


def test_a_long_shading_pass_answers_between_its_bands_and_draws_the_same(monkeypatch):
    from lesson_app.renderer import FrameInterrupted

    monkeypatch.setattr("lesson_app.renderer.BAND_PIXELS", 96 * 8)  # 8 bands of 8 rows
    gpu = shared_gpu()
    job = Job.make("filter_size", "default", (96, 64), 0.7)
    r = Renderer(gpu, job.scene, job.step, job.knobs, (96, 64), cache=False)
    try:
        whole = r.render(0.7).read_target("display")
        asked = []
        banded = r.render(0.7, interrupt=lambda: asked.append(1) and False).read_target("display")
        passes = len([p for p, s, _ in r.render(0.7).ran if s == "ran"])
        assert len(asked) == passes + 7  # between passes, and between the shading pass's 8 bands
        np.testing.assert_array_equal(banded, whole)  # the same fragments, band by band
        calls = []
        with pytest.raises(FrameInterrupted, match="within visibility"):
            r.render(0.7, interrupt=lambda: calls.append(1) or len(calls) > passes)
        np.testing.assert_array_equal(r.render(0.7).read_target("display"), whole)  # complete again
    finally:
        r.release()


def test_a_playing_animation_is_previewed_no_coarser_than_a_quarter():
    """While only the animation plays, the preview keeps a readable picture: at most 1/4 of the
    width and height (fewer lights, and fewer frames a second, before coarser blocks); a drag
    may still go to the coarsest."""
    from lesson_app.window.preview import PLAYING_DIVISOR

    preview = Preview(frame=0.1)
    preview.costs["slow"] = Cost(screen=0.2, shading=28.0, shadows=9.0, lights=9)
    assert preview.choose(["slow"]).divisor == DIVISORS[-1]  # nothing fits: the coarsest
    playing = preview.choose(["slow"], PLAYING_DIVISOR)
    assert playing == Level(PLAYING_DIVISOR, 1)  # the coarsest it allows: one light at 1/4
    preview.took(["slow"], playing, 5.0)  # overran: no coarser still
    assert preview.choose(["slow"], PLAYING_DIVISOR).divisor == PLAYING_DIVISOR
    assert preview.choose(["new"], PLAYING_DIVISOR) == Level(PLAYING_DIVISOR, 1)
    assert all(lv.divisor <= PLAYING_DIVISOR for lv in candidates(9, PLAYING_DIVISOR))


def test_the_window_plays_step_2_at_a_readable_preview(open_app):
    """The robot dancing on step 2 (PCF), the animation playing and nothing else moving: every
    frame at 1/4 of the view's width or finer."""
    from lesson_app.window.preview import PLAYING_DIVISOR

    app = open_app("pcf", size=WINDOW, paused=False, quiet=0.25)
    sizes = []
    for _ in range(6):
        frame(app)
        sizes.append(tuple(app.left.size))
    assert not app.session.clock.paused
    assert all(w * PLAYING_DIVISOR >= app.layout.size[0] and h * PLAYING_DIVISOR >= app.layout.size[1] for w, h in sizes), sizes
