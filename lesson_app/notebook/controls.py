"""A knob's ipywidgets control, made from its declaration in the step file alone: the range,
the default, odd and power-of-two rules, the log scale, and the one-line help as the tooltip.
Only values the knob accepts can be picked."""

from __future__ import annotations

import math

from lesson_app.knobs import Knob


def nice_step(lo: float, hi: float) -> float:
    """A power of ten near a thousandth of the range: fine enough for depth_bias's 0.0005 in
    [0, 0.1], round enough that the readout stays short."""
    return 10.0 ** math.floor(math.log10((hi - lo) / 1000.0)) if hi > lo else 1.0


def choices_of(knob: Knob) -> list | None:
    """The values of an int knob with a rule (odd, power of two), for a slider over exactly
    those; None for a plain range."""
    if knob.type != "int" or not (knob.odd or knob.pow2):
        return None
    lo, hi = int(knob.min), int(knob.max)
    if knob.pow2:
        return [2 ** i for i in range(max(lo, 1).bit_length() - 1, hi.bit_length()) if lo <= 2 ** i <= hi]
    return [x for x in range(lo, hi + 1) if x % 2 == 1]


def control_for(knob: Knob, value):
    import ipywidgets as W

    common = dict(description=knob.label or knob.name, tooltip=knob.help,
                  style={"description_width": "9em"}, layout=W.Layout(width="26em"))
    bounded = knob.min is not None and knob.max is not None
    if knob.type == "enum":
        return W.Dropdown(options=list(knob.choices), value=value, **common)
    if knob.type == "bool":
        return W.Checkbox(value=bool(value), indent=True, **common)
    options = choices_of(knob)
    if options is not None:
        return W.SelectionSlider(options=options, value=value, continuous_update=False, **common)
    if knob.type == "int":
        if not bounded:
            return W.IntText(value=value, **common)
        return W.IntSlider(value=value, min=int(knob.min), max=int(knob.max),
                           continuous_update=False, **common)
    if not bounded:
        return W.FloatText(value=value, **common)
    if knob.log and knob.min > 0:
        lo, hi = math.log10(knob.min), math.log10(knob.max)
        return W.FloatLogSlider(value=value, base=10, min=lo, max=hi, step=(hi - lo) / 100,
                                continuous_update=False, readout_format=".3g", **common)
    return W.FloatSlider(value=value, min=float(knob.min), max=float(knob.max),
                         step=nice_step(knob.min, knob.max), continuous_update=False,
                         readout_format=".4g", **common)
