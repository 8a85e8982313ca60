"""Previews while the view moves: a CPU rasteriser takes from a tenth of a second (step 1) to
tens of seconds (the environment's shadows) for a 1280 x 720 frame, so while the camera or a
knob changes the window renders at a fraction of the resolution, and on a step with many
lights with only its brightest few, chosen to keep about ten frames a second; once the view
is still, one full frame replaces the preview.

What a level costs is predicted from the step's last full frame, split by how each pass
scales: the camera's passes (G-buffer, composition) with the pixels, a light's shading with
its pixels and the lights, a light's shadow passes (and the frame's Python per light: frustum
fit, culling) with the lights alone. A preview frame then corrects the prediction by the ratio
of what it took to what was predicted (fixed costs per pass that no model of pixels holds)."""

from __future__ import annotations

from dataclasses import dataclass

DIVISORS = (1, 2, 4, 8, 16)  # of the view's width and height
# While the animation plays and nothing else moves, no coarser than this: a playing robot is
# watched, not steered, and blocks of 8 or 16 pixels make it and its shadow unreadable from a
# classroom's back row; it plays at fewer frames a second instead, with fewer lights first.
PLAYING_DIVISOR = 4
FRAME_S = 0.1  # a preview's turn of the loop: ten frames a second
OVERHEAD_S = 0.025  # the rest of a turn (events, panel, presenting, swap) until measured
HYSTERESIS = 0.8  # finer only with this share of the budget to spare: no flicker between two
QUIET_S = 0.25  # this long without a change and the view is still: the full picture
SCREEN_KINDS = ("gbuffer", "compose")
SHADOW_KINDS = ("depth", "basis", "filter")


@dataclass(frozen=True)
class Level:
    divisor: int = 1
    lights: int | None = None  # at most this many lights (None: all of them)

    @property
    def full(self) -> bool:
        return self.divisor == 1 and self.lights is None

    def size(self, full: tuple[int, int]) -> tuple[int, int]:
        return max(1, full[0] // self.divisor), max(1, full[1] // self.divisor)

    def label(self, offered: int = 0) -> str:
        """What the panel says the picture is: "full", or "preview 1/4 res, 2 of 9 lights"."""
        if self.full:
            return "full"
        text = "preview " + ("full res" if self.divisor == 1 else f"1/{self.divisor} res")
        if self.lights is not None and self.lights < offered:
            text += f", {self.lights} of {offered} lights"
        return text


FULL = Level()


@dataclass
class Cost:
    """Seconds of a full frame (full resolution, all `lights`), by how they scale."""
    screen: float  # with the pixels
    shading: float  # with the pixels times the lights
    shadows: float  # with the lights
    lights: int

    def predict(self, level: Level) -> float:
        n = self.lights if level.lights is None else min(level.lights, self.lights)
        share, pixels = n / max(self.lights, 1), 1.0 / level.divisor ** 2
        return self.screen * pixels + (self.shading * pixels + self.shadows) * share


def measure(frame, level: Level, seconds: float, offered: int, old: Cost | None = None) -> Cost:
    """The full frame's cost as `frame` (rendered at `level` in `seconds`) shows it."""
    ms = {"screen": 0.0, "shading": 0.0, "shadows": 0.0}
    cached_shadows = False
    for p, status, _ in frame.ran:
        t = frame.ms.get(p.name, 0.0) / 1e3
        if p.kind in SCREEN_KINDS:
            ms["screen"] += t
        elif p.kind == "visibility":
            ms["shading"] += t
        elif p.kind in SHADOW_KINDS:
            ms["shadows"] += t
            cached_shadows |= status == "cached"
    ms["shadows"] += max(seconds - sum(frame.ms.values()) / 1e3, 0.0)  # Python, mostly per light
    n = len(frame.lights)
    lights, scale = max(offered, n, 1), max(offered, n, 1) / max(n, 1)
    pixels = level.divisor ** 2
    shadows = ms["shadows"] * scale
    if cached_shadows and old is not None:  # they ran on an earlier frame: keep what they cost then
        shadows = max(shadows, old.shadows)
    return Cost(ms["screen"] * pixels, ms["shading"] * pixels * scale, shadows, lights)


def candidates(lights: int, coarsest: int = DIVISORS[-1]) -> list[Level]:
    """Levels from the finest: all lights at each resolution up to `coarsest`, then fewer
    lights at the two coarsest (halving down to one)."""
    divisors = [d for d in DIVISORS if d <= coarsest]
    out = [Level(d) for d in divisors]
    for d in divisors[-2:]:
        n = lights // 2
        while n >= 1:
            out.append(Level(d, n))
            n //= 2
    return out


class Preview:
    """Chooses the level of each preview frame for what is shown (a step, or the split view's
    two): the first from the steps' last full frames (the cost model), the next ones from what
    the previous preview took, one level at a time: coarser when it overran the budget, finer
    when even the most the finer one could cost (its extra pixels and lights scaling all of
    the time taken) fits. Nothing known yet (a step never rendered): the coarsest."""

    def __init__(self, frame: float = FRAME_S):
        self.frame = frame
        self.overhead = OVERHEAD_S  # smoothed: what a turn takes besides rendering
        self.costs: dict[str, Cost] = {}  # a step's id -> its last full frame's cost
        self.last: dict[tuple, tuple[Level, float]] = {}  # shown -> its last preview, seconds

    @property
    def budget(self) -> float:
        """What a preview may take to render: the frame less the rest of the turn."""
        return max(self.frame - self.overhead, 0.2 * self.frame)

    def turned(self, seconds: float, rendering: float) -> None:
        """A turn of the loop took `seconds`, `rendering` of them in the renderer."""
        self.overhead += 0.3 * (max(seconds - rendering, 0.0) - self.overhead)

    def choose(self, keys: list[str], coarsest: int = DIVISORS[-1]) -> Level:
        """The level of the next preview frame, no coarser than `coarsest` (PLAYING_DIVISOR
        while only the animation moves)."""
        shown = tuple(keys)
        lights = max([self.costs[k].lights for k in keys if k in self.costs] or [1])
        levels = candidates(lights, coarsest)
        if shown in self.last:
            level, took = self.last[shown]
            i = levels.index(level) if level in levels else len(levels) - 1
            if took > self.budget:
                return levels[min(i + 1, len(levels) - 1)]
            if i > 0 and took * _most(levels[i - 1], level, lights) <= HYSTERESIS * self.budget:
                return levels[i - 1]
            return level
        if any(k not in self.costs for k in keys):
            return Level(max(d for d in DIVISORS if d <= coarsest), 1)
        return next((lv for lv in levels if self.predict(keys, lv) <= self.budget), levels[-1])

    def predict(self, keys: list[str], level: Level) -> float:
        return sum(self.costs[k].predict(level) for k in keys)

    def learn(self, key: str, level: Level, frame, seconds: float, offered: int) -> None:
        """One side's frame: a full one gives the step's cost, and the next interaction starts
        from the model again."""
        if level.full:
            self.costs[key] = measure(frame, level, seconds, offered, self.costs.get(key))
            self.last = {shown: v for shown, v in self.last.items() if key not in shown}

    def took(self, keys: list[str], level: Level, seconds: float) -> None:
        """A preview frame of everything shown, done in `seconds`."""
        if not level.full:
            self.last[tuple(keys)] = (level, seconds)


def _most(finer: Level, level: Level, lights: int) -> float:
    """The most a frame at `finer` can take over one at `level`: its pixels and lights times."""
    n = lambda lv: lights if lv.lights is None else min(lv.lights, lights)
    return (level.divisor / finer.divisor) ** 2 * n(finer) / max(n(level), 1)
