"""Per-light shadow settings for a frame of many area lights: each light's shadow-map size and
Fourier order M from its share of the frame's light and its angular size, instead of the same
map and series for all of them.

Why it pays: a light's error reaches the picture weighted by its share of the irradiance, and
the cost of its soft shadow grows with the map's texels (basis images, summed-area table) and
with M (2M basis images filtered, read per pixel). So a light with a quarter of the brightest
one's irradiance gets half the map's side (a quarter of its texels), and M in proportion to
the square root of its share. A wide light casts penumbrae many texels wide, which a smaller
map resolves as well: its side is cut to about 160 / tan(a) texels (a the half angle), so that
a receiver a tenth of the map's depth behind its blocker still has a penumbra of 16 texels or
more (at 8, thin casters under a bright wide light lost their small umbrae: docs/accuracy.md's
`thin` case).
The brightest light keeps the step's knob values; none falls below 64 texels or M = 2. A light
whose share of the frame's light times the tangent of its half angle is under 1/1000 is
shadowed hard, by the exact test along its centre (one texel read a pixel, no basis images):
what a hard shadow gets wrong is the penumbra, as wide as tan(a) times the blocker's distance,
and it reaches the picture weighted by the share (a light of 1 % and 10 degrees, or 0.2 % and
50 degrees). A wide light stays soft even when dim: many wide lights shadowed hard would lay
as many faint sharp shadows where one broad soft one belongs (a uniform sky split in pieces).
But the dimmest lights, together at most HARD_SHARE of the frame's light, are shadowed hard
whatever their size: what their hard shadows get wrong is bounded by their share, together
(the dim, scattered lights a real map's split merges, lights/environment/light_groups.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MIN_MAP, MIN_M = 64, 2
HARD_ERROR = 1e-3  # share x tan(half angle) under this: a hard shadow
# The dimmest lights, together under this share of the frame's light, are shadowed hard however
# wide they are: what their hard shadows get wrong is at most their share, together.
HARD_SHARE = 0.05
# Each factor of 4 less irradiance than the brightest light halves the map's side, at most
# this many times.
MAX_HALVINGS = 3
# The side (texels) at which a light of half angle a puts 16 texels into the penumbra of a
# receiver a tenth of the map's depth behind its blocker: 0.1 tan(a) n = 16.
PENUMBRA_TEXELS = 160.0
_LUMINANCE = (0.2126, 0.7152, 0.0722)


@dataclass(frozen=True)
class LightBudget:
    """One light's settings and why: what `--explain` prints and a panel can show."""

    name: str
    share: float  # of the frame's irradiance (luminance at normal incidence), 0..1
    angle: float  # angular diameter, degrees
    shadow_map_size: int
    M: int
    blocker_M: int
    hard: bool = False  # the exact test along its centre, no soft shadow

    def knobs(self) -> dict:
        """The knob values its passes read instead of the step's."""
        return {"shadow_map_size": self.shadow_map_size, "M": self.M, "blocker_M": self.blocker_M}

    def describe(self) -> str:
        how = "hard" if self.hard else f"M = {self.M}, blocker M = {self.blocker_M}"
        return (f"{self.name}: {100 * self.share:.1f} % of the light, {self.angle:.1f} deg: "
                f"{self.shadow_map_size}^2 map, {how}")


def _power_of_two_below(x: float) -> int:
    return 1 << max(int(math.floor(math.log2(max(x, 1.0)))), 0)


def plan(lights: list, shadow_map_size: int, M: int, blocker_M: int) -> list[LightBudget]:
    """Each light's settings; the knob values are the most any light gets."""
    energy = np.array([max(float(np.dot(l.radiance, _LUMINANCE)), 0.0) for l in lights])
    total, brightest = float(energy.sum()), float(energy.max(initial=0.0))
    dimmest = np.argsort(energy, kind="stable")
    below = np.zeros(len(lights), bool)
    if total > 0:
        below[dimmest] = np.cumsum(energy[dimmest]) / total <= HARD_SHARE
    out = []
    for light, e, dim in zip(lights, energy, below):
        relative = e / brightest if brightest > 0 else 1.0
        halvings = min(int(math.floor(math.log(1.0 / relative, 4))) if relative > 0 else MAX_HALVINGS,
                       MAX_HALVINGS)
        size = shadow_map_size >> halvings
        half = math.radians(light.angle) / 2
        if half > 0:
            size = min(size, _power_of_two_below(PENUMBRA_TEXELS / math.tan(min(half, 1.5))))
        size = max(min(size, shadow_map_size), min(MIN_MAP, shadow_map_size))
        m = 2 * math.ceil(M * math.sqrt(relative) / 2)
        m = max(min(m, M), min(MIN_M, M))
        share = float(e / total) if total > 0 else 0.0
        out.append(LightBudget(light.name, share, float(light.angle), int(size), int(m),
                               int(min(blocker_M, m)), hard=bool(len(lights) > 1 and (dim or share * math.tan(min(half, 1.5)) < HARD_ERROR))))
    return out
