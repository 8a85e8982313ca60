"""The panel from the back row: its default scale from the monitor (content scale and height),
and no text item wider than the panel on any step, alone or in the split view, at 1280 x 720
and at 1920 x 1080 (a projector) with the scale each gets by default. On an X server of its
own whose screen is 1920 x 1080."""

import pytest

from lesson_app.steps import all_steps
from lesson_app.window.layout import UI_SCALES, default_ui_scale
from window_harness import app_factory, frame, x_display

STEPS = all_steps()


@pytest.fixture(scope="module")
def projector():
    with x_display("1920x1080x24", own=True) as name:
        yield name


@pytest.fixture
def open_app(projector):
    with app_factory() as make:
        yield make


def test_the_default_scale_follows_the_monitor():
    assert default_ui_scale(1.0, 720) == 1.0 and default_ui_scale(1.0, 800) == 1.0
    assert default_ui_scale(1.0, 1080) == 1.5  # a projector: as large a share of the screen as 720p at 1x
    assert default_ui_scale(2.0, 1080) == 2.0  # a HiDPI desktop's own setting wins where larger
    assert default_ui_scale(1.0, 2160) == 3.0 and default_ui_scale(1.0, 0) == 1.0  # no mode known
    assert all(default_ui_scale(s, h) in UI_SCALES for s in (0.5, 1.0, 1.3, 4.0) for h in (0, 600, 1440))


def test_without_ui_scale_the_window_takes_the_monitor_s(open_app):
    app = open_app("shadow_map", size=(1920, 1080), ui_scale=None, panel=True)
    assert app.display.monitor()[1] == 1080 and app.layout.ui_scale == 1.5
    frame(app)
    assert app.panel.rect[2] == pytest.approx(1.5 * 440)
    given = open_app("shadow_map", size=(640, 360), ui_scale=1.25)
    assert given.layout.ui_scale == 1.25


@pytest.mark.parametrize("size, scales", [((1280, 720), (1.0, 1.25)), ((1920, 1080), (1.5,))])
def test_no_panel_text_is_wider_than_the_panel(open_app, size, scales):
    # Previews throughout (the view's picture is not what is checked): quick even on step 6.
    app = open_app("shadow_map", size=size, ui_scale=scales[0], panel=True, quiet=1e9)
    assert app.layout.window_size == size
    for scale in scales:
        app.layout.ui_scale = scale
        for split in (False, True):
            for step in STEPS:
                app.choose_step(app.session.index_by_id(step.id))
                app.session.split = split
                app.scheduler.moved()
                frame(app)
                frame(app)  # ImGui fits the steps' table on the first frame of a layout
                what = (size, scale, step.id, split)
                assert app.panel.clipped == [] and app.panel.overflow <= 0, (what, app.panel.clipped, app.panel.overflow)
                shown = set(app.panel.shown)
                assert {f"knob:{n}" for n in step.knobs} <= shown and f"notice:{step.id}" in shown, what


def test_the_check_sees_a_panel_too_narrow_for_its_text(open_app, monkeypatch):
    monkeypatch.setattr("lesson_app.window.panel.WIDTH", 220)
    app = open_app("filter_size", size=(1280, 720), panel=True, quiet=1e9)
    app.scheduler.moved()
    frame(app)
    frame(app)
    assert app.panel.clipped and app.panel.overflow > 0
