"""The split sized by what it buys: the area lights that carry the map's energy are shadowed
each on its own, and the many that carry little are merged into a few large lights.

Why: a real map's many small bright texels (windows, lamps, a sun's halo) become hundreds of
the greedy split's lights (lights/environment/split.py), most of them carrying a fraction of a per cent of
the energy, each with its own shadow passes. A split of no more than `max_lights` lights is drawn
as it is. Of a larger one, sorted by energy, the lights are kept one by one until the rest
carries under `rest_share` of the map's energy, at most half of `max_lights` of them; the rest
is cut into groups by direction, at most as many as make `max_lights` lights in all, and each
group becomes one distant area light. So a frame's shadowed lights, and with them its time,
are bounded whatever the map: each costs a full-screen pass, and a smooth sky's hundreds would
cost seconds. Nothing is lost or counted twice: a group's energy is the sum of its members',
so the kept lights, the groups and the split's black rectangles still hold the map's energy.

A group's light is a uniform cap (the shape every environment light is drawn as,
lights/environment/lighting.py area_lights) that matches the group's first moment: a cap of half angle
sigma and energy E, seen from a surface wholly above its horizon, gives the irradiance
E (1 + cos sigma) / 2 (n . w) / pi, and its members give n . sum_i E_i r_i / pi, r_i a member's own
mean direction ((1 + cos sigma_i) / 2 times its axis). So the cap's axis is the direction of
R = sum_i E_i r_i and cos sigma = 2 |R| / E - 1: the group's unshadowed light is exact wherever
it lies above the horizon. A group of one light is that light again.

Its shadow is not its members': one soft shadow along the cap's axis, as wide as the group is
spread. What that gets wrong grows with the group's share of the light and with its width (a
wide light's penumbra estimate from one average blocker depth, and the surfaces turned from its
axis that its shadow map sees as their own blockers: a single 40-degree light on the cow has a
shadow RMSE near 0.3 where a 20-degree one has 0.12). So the groups are cut until each one's
share of the energy times tan(sigma), the weight the light budget gives a hard shadow's error
(lights/budget.py), is at most `merge_error`, or until the count is reached: the dim scattered lights of a studio
or a city at night fold into a handful of lights before that; a smooth sky that carries most of
the energy in spread light reaches the count (its shadow is many lights' sum, and the fewer
the caps, the wider each and the further its shadow from theirs).

The cuts are a median cut of directions (Debevec 2005's idea, here on the lights instead of
texels): the group of the largest weight is cut at its energy median across the axis along
which its directions spread most.

The other end, a bright wide light (`cut_error`): the same weight, share times tan(sigma),
says that a light carrying much of the energy over a wide cone is drawn badly by one soft
shadow. Under the built-in `studio` map the split's two soft boxes carry 89 % of the light at
21 and 36 degrees; their shadows lit the contact under a mesh (the teapot's round base, Spot's
hooves) where the truth is dark: 20 to 27 % of the true umbra leaked. So a light of the split
whose weight is over `cut_error` is cut in two at its texels' energy median (lights/environment/split.py
cut_light), and again, until none is: the halves are lights of the map like the split's (their
energies add up to the light's), narrower and each with half the share. At 0.04 the two boxes
become six lights, and the leak falls to 6 and 1 % (docs/environment.md)."""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from lesson_app.lights.environment.envmap import LUMINANCE


@dataclass
class MergedLight:
    """A group of the split's lights as one distant area light (a cap)."""

    direction: np.ndarray  # (3,) unit, towards the light
    solid_angle: float  # of the cap: 2 pi (1 - cos sigma)
    radiance: np.ndarray  # (3,) energy / solid_angle
    energy: np.ndarray  # (3,) the members' summed
    members: tuple  # the indices of its lights in the split's `lights`


@dataclass
class LightGroups:
    """The lights a frame is lit by: `own` (the split's, shadowed each on its own, brightest
    first) and `merged` (the rest's groups); `split` is the split they come from."""

    split: object  # lights/environment/split.py Split
    own: list  # [AreaLight]
    merged: list = field(default_factory=list)  # [MergedLight]
    cut: tuple = (0, 0)  # (the split's wide bright lights cut, the lights they became)

    @property
    def lights(self) -> list:
        return self.own + self.merged

    def shares(self) -> tuple[float, float]:
        """(own's, merged's) shares of the map's energy (luminance)."""
        total = float(np.dot(self.split.total_energy, LUMINANCE))
        if total <= 0:
            return 0.0, 0.0
        own = sum(float(np.dot(a.energy, LUMINANCE)) for a in self.own)
        rest = sum(float(np.dot(m.energy, LUMINANCE)) for m in self.merged)
        return own / total, rest / total

    def describe(self) -> str:
        """One line for --explain and the panel: each group, its count and share of the energy."""
        own, rest = self.shares()
        text = f"{len(self.own)} lights shadowed on their own ({100 * own:.1f} % of the energy"
        if self.cut[0]:
            text += (f"; {self.cut[0]} wide bright {'one' if self.cut[0] == 1 else 'ones'} "
                     f"cut into {self.cut[1]}")
        text += ")"
        if self.merged:
            members = sum(len(m.members) for m in self.merged)
            text += (f", {members} dim ones merged into {len(self.merged)} large lights "
                     f"({100 * rest:.1f} %)")
        return text


def _cap_mean(solid_angle: float) -> float:
    """(1 + cos sigma) / 2 of a cap of this solid angle: its mean direction's length."""
    cos_sigma = max(1.0 - min(float(solid_angle), 4 * math.pi) / (2 * math.pi), -1.0)
    return 0.5 * (1.0 + cos_sigma)


def group(split, rest_share: float, max_lights: int, merge_error: float, cut_error: float = 0.0,
          env=None) -> LightGroups:
    """The split's lights sized by energy (module doc). A split of at most max_lights lights, or
    rest_share <= 0: every light on its own, as the split made them. With cut_error > 0 (and
    the split's map, env), the lights on their own whose share times tan(sigma) is over it are
    cut until none is."""
    lights = list(split.lights)
    lum = np.array([float(np.dot(a.energy, LUMINANCE)) for a in lights])
    order = [int(i) for i in np.argsort(-lum, kind="stable")]
    total = float(np.dot(split.total_energy, LUMINANCE))
    own, merged = [lights[i] for i in order], []
    if not (rest_share <= 0 or total <= 0 or len(lights) <= max_lights):
        # rest[k]: what lights k, k+1, ... of the order carry; keep the fewest k with rest[k] < share
        rest = np.concatenate([np.cumsum(lum[order][::-1])[::-1], [0.0]]) / total
        most = max(int(max_lights), 1)
        keep = min(int(np.argmax(rest < rest_share)), most // 2)
        tables = LightTables(lights, lum, total)
        groups = tables.median_cut(order[keep:], float(merge_error), max(most - keep, 1))
        if len(groups) < len(lights) - keep:  # merging makes fewer lights
            own, merged = own[:keep], [tables.merge(g) for g in groups]
    cut = (0, 0)
    if cut_error > 0 and env is not None and total > 0:
        own, cut = _cut_wide(env, split, own, total, float(cut_error))
    return LightGroups(split, own, merged, cut)


def _weight(share: float, cos_sigma: float) -> float:
    """A light's share of the energy times tan(sigma): what the light budget weighs a shadow's
    error by (lights/budget.py)."""
    c = max(cos_sigma, 1e-6)
    return share * math.sqrt(max(1.0 - c * c, 0.0)) / c


def _cut_wide(env, split, own: list, total: float, most: float) -> tuple[list, tuple]:
    """The lights with their wide bright ones cut (the largest weight first) until every
    weight is at most `most`, brightest first; and (lights cut, the lights they became)."""
    from lesson_app.lights.environment.split import cut_light, split_face

    ties = itertools.count()  # the heap's order: weight, then the order the lights came in

    def entry(a, root):
        share = float(np.dot(a.energy, LUMINANCE)) / total
        cos_sigma = 1.0 - min(float(a.solid_angle), 2 * math.pi) / (2 * math.pi)  # its cap's
        return (-_weight(share, cos_sigma), next(ties), root, a)

    heap = [entry(a, i) for i, a in enumerate(own)]
    heapq.heapify(heap)
    done, faces, cut = [], {}, set()
    while heap and -heap[0][0] > most:
        item = heapq.heappop(heap)
        a, root = item[3], item[2]
        if a.face not in faces:
            faces[a.face] = split_face(env, a.face, split.face_size)
        parts = cut_light(env, split, a, faces[a.face])
        if len(parts) == 1 and parts[0] is a:  # a single texel: kept as it is
            done.append(item)
            continue
        cut.add(root)
        for p in parts:
            heapq.heappush(heap, entry(p, root))
    items = heap + done
    out = sorted((it[3] for it in items), key=lambda a: -float(np.dot(a.energy, LUMINANCE)))
    return out, (len(cut), sum(1 for it in items if it[2] in cut))


class LightTables:
    """Each light's luminance energy E_i and mean direction r_i (as arrays), for the groups'
    moments."""

    def __init__(self, lights: list, lum: np.ndarray, total: float):
        self.lights, self.lum, self.total = lights, lum, total
        self.dirs = np.array([np.asarray(a.direction, np.float64) for a in lights]).reshape(-1, 3)
        self.mean = np.array([_cap_mean(a.solid_angle) for a in lights])[:, None] * self.dirs

    def moment(self, g: tuple) -> tuple[np.ndarray, float]:
        """(sum_i E_i r_i, sum_i E_i) over the group."""
        i = np.asarray(g)
        return self.lum[i] @ self.mean[i], float(self.lum[i].sum())

    @staticmethod
    def cos_sigma(moment: np.ndarray, e: float) -> float:
        """The moment-matched cap's cos sigma, no wider than a hemisphere (a cap wider than that
        cannot match the moment: its far side would face away from every surface it lights)."""
        return min(max(2.0 * float(np.linalg.norm(moment)) / e - 1.0, 0.0), 1.0) if e > 0 else 0.0

    def weight(self, g: tuple) -> float:
        """The group's share of the energy times tan(sigma)."""
        m, e = self.moment(g)
        return _weight(e / self.total, self.cos_sigma(m, e))

    def median_cut(self, indices: list, most: float, limit: int) -> list[tuple]:
        """The lights cut into groups, the largest weight first, until each weight is at most
        `most` or there are `limit` groups."""
        groups = [tuple(indices)] if indices else []
        weights = [self.weight(g) if len(g) > 1 else 0.0 for g in groups]
        while weights and max(weights) > most and len(groups) < limit:
            i = int(np.argmax(weights))
            g = groups.pop(i)
            weights.pop(i)
            d, e = self.dirs[np.asarray(g)], self.lum[np.asarray(g)]
            axis = int(np.argmax(d.max(axis=0) - d.min(axis=0)))
            by = np.argsort(d[:, axis], kind="stable")
            cum = np.cumsum(e[by])
            k = min(max(1 + int(np.searchsorted(cum, 0.5 * cum[-1])), 1), len(g) - 1)
            for part in (tuple(g[j] for j in by[:k]), tuple(g[j] for j in by[k:])):
                groups.append(part)
                weights.append(self.weight(part) if len(part) > 1 else 0.0)
        return groups

    def merge(self, g: tuple) -> MergedLight:
        moment, e = self.moment(g)
        energy = np.sum([np.asarray(self.lights[i].energy, np.float64) for i in g], axis=0)
        length = float(np.linalg.norm(moment))
        direction = moment / length if length > 0 else np.array([0.0, 1.0, 0.0])
        omega = 2 * math.pi * (1.0 - self.cos_sigma(moment, e))
        if omega <= 0:  # point-like members: the smallest cap of its members
            omega = min(float(self.lights[i].solid_angle) for i in g)
        return MergedLight(direction, omega, energy / omega, energy, tuple(int(i) for i in g))
