"""Every step as a live Jupyter cell (`pip install 'lesson_app[notebook]'`, docs/notebooks.md).

    from lesson_app.notebook import show, compare
    view = show("csm", M=4)          # the step's frame, knobs, presets, ms
    view.set(alpha=0)                # as moving the slider would
    view.live.visibility_at(0.5, 0.7)
    compare("pcf", "csm")            # the split view, with a divider

    live.py      the renderers, knob values, camera and last frame (no widgets: testable as is)
    controls.py  a knob's control from its declaration
    view.py      the widget: jupyter_rfb's frame buffer, or a PNG where that is missing

Each view keeps one Renderer per shown step for its life and frees it in `close()`; running the
same cell again closes the view that cell made before, so re-running does not pile up GL objects."""

from __future__ import annotations

from lesson_app.notebook.live import Live, default_size
from lesson_app.notebook.view import StepView

__all__ = ["show", "compare", "close_all", "default_size", "Live", "StepView"]

_OPEN: dict = {}  # the cell that made it (or the view itself, outside JupyterLab) -> view


def _cell_key():
    """The id of the cell being run, which JupyterLab and Notebook 7 send with each request;
    None elsewhere (a script, nbclient), where views are closed only explicitly."""
    try:
        from IPython import get_ipython

        kernel = getattr(get_ipython(), "kernel", None)
        return kernel.get_parent().get("metadata", {}).get("cellId") if kernel else None
    except Exception:  # no IPython, or a kernel without parent headers: nothing to key on
        return None


def _open(steps, scene, size, time, env, preset, split, static, knobs) -> StepView:
    key = _cell_key()
    if key is not None and key in _OPEN:
        _OPEN.pop(key).close()
    view = StepView(Live(steps, scene=scene, size=size, time=time, env=env, preset=preset,
                         split=split, knobs=knobs), static=static)
    _OPEN[key if key is not None else id(view)] = view
    return view


def show(step: str, scene: str = "default", *, size=None, time: float = 0.0,
         env: str | None = None, preset: str | None = None, static: bool | None = None,
         **knobs) -> StepView:
    """The step's frame with its knobs as controls and its presets as buttons. Knobs given here
    start at those values (`show("csm", M=4)`); `static=True` shows a PNG even where jupyter_rfb
    is installed (a notebook exported to HTML keeps the picture)."""
    return _open([step], scene, size, time, env, preset, 0.5, static, knobs)


def compare(first: str, second: str, scene: str = "default", *, split: float = 0.5, size=None,
            time: float = 0.0, env: str | None = None, static: bool | None = None,
            **knobs) -> StepView:
    """The split view: `first` left of the divider, `second` right of it, same scene, camera,
    time and shared knobs (a knob both have is one control, set on both)."""
    return _open([first, second], scene, size, time, env, None, split, static, knobs)


def close_all() -> None:
    """Close every open view and free its GL objects."""
    while _OPEN:
        _OPEN.popitem()[1].close()
