"""What the lecturer has chosen, apart from any window or GL: the step on screen (and the one
beside it in the split view), every step's knob values, the animation clock, the panel's
visibility. Keys and panel widgets change this; the app makes the renderers follow it."""

from __future__ import annotations

import time

from lesson_app.errors import LessonError
from lesson_app.knobs import KnobValues
from lesson_app.steps import Step

class Clock:
    """Animation time: wall-clock seconds since the start (a CPU rasteriser renders few frames
    a second, so frame counting would slow the dance down), frozen while paused."""

    def __init__(self, t: float = 0.0, paused: bool = False, now=time.perf_counter):
        self._now = now
        self._t0, self._since = float(t), now()
        self.paused = paused

    def time(self) -> float:
        return self._t0 if self.paused else self._t0 + (self._now() - self._since)

    def set(self, t: float) -> None:
        self._t0, self._since = float(t), self._now()

    def toggle(self) -> None:
        self.set(self.time())
        self.paused = not self.paused


class Session:
    def __init__(self, steps, start: Step, knobs: KnobValues | None = None, t: float = 0.0,
                 paused: bool = False):
        self.steps: tuple[Step, ...] = tuple(steps)
        self.knobs = {s.id: s.knob_values() for s in self.steps}
        self.index = self.index_of(start)
        self.right_index = self.neighbour(self.index)
        self.focus = self.index  # the step last chosen: the split view shows its comparison
        self._split = False
        self.divider = 0.5  # where the right picture starts, as a fraction of the width
        self.panel = True
        self.clock = Clock(t, paused)
        if knobs is not None:  # --set and --preset: the values of the step they were given for
            for name, value in knobs.values.items():
                self.set_knob(start, name, value)

    # -- steps ------------------------------------------------------------------------------------
    @property
    def split(self) -> bool:
        return self._split

    @split.setter
    def split(self, on: bool) -> None:
        """Opening the split view shows the comparison of the step last chosen; closing it
        returns to that step alone."""
        if on and not self._split:
            self.index, self.right_index = self.comparison(self.focus)
        elif not on and self._split:
            self.index = self.focus
        self._split = bool(on)

    def choose(self, index: int) -> None:
        """A step chosen by key or in the panel: alone, or with its comparison in the split
        view."""
        self.focus = index
        if self._split:
            self.index, self.right_index = self.comparison(index)
        else:
            self.index = index

    def comparison(self, index: int) -> tuple[int, int]:
        # The step file's pairs (`compare`), the first whose two steps are loaded; else the
        # step beside its neighbour (a successor added after the lecture).
        for pair in self.steps[index].compare:
            found = [self.index_by_id(i) for i in pair]
            if None not in found:
                return found[0], found[1]
        return index, self.neighbour(index)

    def index_by_id(self, step_id: str) -> int | None:
        return next((i for i, s in enumerate(self.steps) if s.id == step_id), None)

    @property
    def step(self) -> Step:
        return self.steps[self.index]

    @property
    def right_step(self) -> Step:
        return self.steps[self.right_index]

    def index_of(self, step: Step) -> int:
        return next(i for i, s in enumerate(self.steps) if s.id == step.id)

    def neighbour(self, index: int) -> int:
        """The step to compare with by default: the next one (what the slide after adds), or
        the previous one for the last step."""
        if len(self.steps) == 1:
            return index
        return index + 1 if index + 1 < len(self.steps) else index - 1

    def shown(self) -> list[Step]:
        """The step(s) on screen: the left one, and the right one in the split view."""
        return [self.step] + ([self.right_step] if self._split else [])

    def shown_knobs(self) -> dict:
        """The knobs of the step(s) on screen: the left one's first, as its shortcuts win."""
        return {**(self.right_step.knobs if self._split else {}), **self.step.knobs}

    def split_labels(self) -> tuple[str, str]:
        """What the split view writes above its two halves."""
        return f"{self.step.number} {self.step.id}", f"{self.right_step.number} {self.right_step.id}"

    def by_number(self, number: int) -> int | None:
        return next((i for i, s in enumerate(self.steps) if s.number == number), None)

    def step_by(self, delta: int) -> int:
        return min(max(self.focus + delta, 0), len(self.steps) - 1)

    # -- knobs ------------------------------------------------------------------------------------
    # Every step keeps its own values: an edit changes the step it is made on (and, in the split
    # view, the other step on screen, see `edit`), so going to another step and back finds the
    # edits where they were left, and `defaults` resets the step shown alone.
    def knobs_of(self, step: Step) -> KnobValues:
        return self.knobs[step.id]

    def set_knob(self, step: Step, name: str, value) -> None:
        """Validate against `step`'s declaration (a LessonError says what the knob accepts)."""
        self.knobs[step.id].set(name, value, where="knob")

    def edit(self, step: Step, name: str, value) -> None:
        """The knob of `step`, and in the split view of the other step on screen where it
        declares it alike (the panel shows such a knob once: the two are compared under one
        value). A value `step` does not accept raises; one the other does not, it ignores."""
        self.set_knob(step, name, value)
        if self._split:
            other = self.right_step if step.id == self.step.id else self.step
            if self.shares(step, other, name):
                try:
                    self.set_knob(other, name, self.knobs_of(step)[name])
                except LessonError:
                    pass  # outside that step's range: it keeps its own value

    def shares(self, step: Step, other: Step, name: str) -> bool:
        """Whether `other` declares knob `name` as `step` does, with the same default: the split
        view's two steps are then compared under one value of it."""
        return (other.id != step.id and name in step.knobs and name in other.knobs
                and other.knobs[name].default == step.knobs[name].default
                and other.knobs[name].type == step.knobs[name].type)

    # -- step files edited while the window runs ---------------------------------------------------
    def replace_steps(self, steps) -> None:
        """Steps read again from their files: the same steps chosen (by id), each keeping the
        values edited on it where its new declaration still takes them; a value left at its old
        default follows a new default."""
        steps = tuple(steps)
        ids = lambda i: self.steps[min(i, len(self.steps) - 1)].id
        chosen = {name: ids(getattr(self, name)) for name in ("index", "right_index", "focus")}
        knobs = {}
        for step in steps:
            values = step.knob_values()
            old = self.knobs.get(step.id)
            before = next((s for s in self.steps if s.id == step.id), None)
            for name in step.knobs:
                if old is None or before is None or name not in before.knobs:
                    continue
                if old[name] == before.knobs[name].default:
                    continue  # not edited: the new default
                try:
                    values.set(name, old[name], where="knob")
                except LessonError:
                    pass  # no longer accepted: the new default
            knobs[step.id] = values
        self.steps, self.knobs = steps, knobs
        for name, step_id in chosen.items():
            found = self.index_by_id(step_id)
            setattr(self, name, found if found is not None else min(getattr(self, name), len(steps) - 1))
