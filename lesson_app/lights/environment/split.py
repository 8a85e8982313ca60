"""Splitting an environment map into area lights (docs/lecture.md, slide 2.2), the
pre-computation of Annen et al. 2008.

The slides' greedy split, per cube face, until the face is covered:
1. take the brightest texel not yet covered (by the luminance of its radiance);
2. grow a rectangle around it while E_delta / E_total > t: E_delta is the energy of the strip
   (one row or one column on one side) that the growth would add, E_total the energy of the
   rectangle so far; each step takes the side whose strip has the largest ratio, and a strip
   may hold only uncovered texels of the face;
3. the light's radiance is E_total over its solid angle.
Energies are luminance times solid angle: radiance integrated over the texels. The slide
counts pixels instead (E_res = E_total / N); on a cube map that is wrong, because a texel at a
face's corner subtends about a fifth of the solid angle of one at its centre (3^(-3/2)): a pixel
count would weigh the corners five times too much, and the lights would not keep the map's
energy. With solid angles they keep it exactly: radiance times solid angle is, for each light,
the energy of its texels.

Zero energy: a black texel is taken only when every texel with energy on its face is covered
(the order is by brightness). It grows over black strips (the longest first) as far as it
can, and the rectangle goes to `dark`, not to `lights`: lights and dark rectangles together
cover every texel exactly once, and a black map gives no lights at all. A light never absorbs a
black strip (its ratio 0 is not above t > 0). t lies in (0, 1]: at t = 1 a light grows only
by a strip of more energy than itself (lights of a texel or two); smaller t gives larger, fewer
lights. That is a trend, not a law of the greedy algorithm: between thresholds less than about
1.6 times apart the count can dip by a few lights, where a larger first rectangle leaves an
awkward remainder (sky: 16 lights at t = 0.0045, 15 at 0.0046); over factors of two it rises
with t on every map tested (tests/test_split.py).

Debevec's median cut (2005), for comparison (`splitter = "median_cut"`): the faces are cut,
region by region, across their longer side at the energy median (solid-angle weighted, as
above), always cutting the region of most energy next, until there are as many lights as the
greedy split has for the same t, so that the two compare at equal light counts. Debevec puts a
point light at each region's energy centroid; here a light is an area light, so each region is
first trimmed to the bounding box of its lit texels (the black margin goes to `dark`): a region
that is mostly black would otherwise smear its energy, and its direction, over the black."""

from __future__ import annotations

import heapq
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from lesson_app.errors import LessonError, near_miss
from lesson_app.lights.environment import split_store
from lesson_app.lights.environment.cube import texel_directions
from lesson_app.lights.environment.envmap import LUMINANCE, EnvMap

SPLITTERS = ("greedy", "median_cut")


@dataclass
class AreaLight:
    face: int
    rect: tuple  # (x0, y0, x1, y1) texels of the face, x1 and y1 exclusive; x is the column
    texels: int
    solid_angle: float
    direction: np.ndarray  # (3,) unit: the solid-angle centroid of the texels
    radiance: np.ndarray  # (3,) energy / solid_angle
    energy: np.ndarray  # (3,) sum of radiance * solid angle over the texels


@dataclass
class Split:
    face_size: int  # of the faces the split worked on (split_faces): its rectangles' texels
    threshold: float
    splitter: str
    total_energy: np.ndarray  # (3,) the map's
    lights: list  # [AreaLight]
    dark: list  # [AreaLight] of zero energy: with `lights` they cover every texel once

    def rect_on(self, light: AreaLight, n: int) -> tuple:
        """The light's rectangle in texels of a face of n texels (the map's own, when the split
        worked on its faces summed in blocks; n a multiple of face_size)."""
        f = n // self.face_size
        return tuple(int(v) * f for v in light.rect)


def check_threshold(t, label: str = "threshold") -> float:
    try:
        t = float(t)
    except (TypeError, ValueError):
        raise LessonError(f"{label} {t!r}: not a number") from None
    if not 0.0 < t <= 1.0:  # also refuses NaN
        raise LessonError(f"{label} {t:g}: must be in (0, 1] (smaller t: larger, fewer lights)")
    return t


class SplitCache:
    """Splits kept per (map, threshold, splitter), the most recent 32: a split is the
    pre-computation, done once while the map and its knobs stay, however many frames use it;
    and on disk between commands (lights/environment/split_store.py), by the map's content and the settings.
    `computed` counts the splits actually made (what the pass graph reports as ran or cached)."""

    SIZE = 32

    def __init__(self):
        self._splits: OrderedDict = OrderedDict()
        self.computed = 0

    def get(self, env: EnvMap, threshold: float, splitter: str = "greedy") -> tuple[Split, bool | str]:
        """(the split, True if it came from this process's cache, "disk" if from the disk's,
        False if computed now). The split is shared: not to be changed."""
        t = check_threshold(threshold)
        if splitter not in SPLITTERS:
            raise LessonError(f"unknown splitter '{splitter}'{near_miss(splitter, SPLITTERS)}: "
                              f"one of {', '.join(SPLITTERS)}")
        key = (env.key(), t, splitter)
        if key in self._splits:
            self._splits.move_to_end(key)
            return self._splits[key], True
        stored = split_store.key(env.key()[2], env.size, t, splitter)
        kept = split_store.load(stored, AreaLight, Split)
        if kept is not None:
            self._remember(key, kept)
            return kept, "disk"
        faces = split_faces(env)
        if splitter == "greedy":
            rects = [(f.index, r) for f in faces for r in _greedy(f, t)]
        else:  # median cut at the greedy split's light count
            count = len(self.get(env, t, "greedy")[0].lights)
            rects = cut_faces(faces, count)
        self.computed += 1
        lights, dark = [], []
        for face, rect in rects:
            light = faces[face].light(rect)
            (lights if faces[face].has_energy(rect) else dark).append(light)
        total = np.sum([f.energy.sum(axis=(0, 1)) for f in faces], axis=0)  # = env.energy()
        result = Split(faces[0].n, t, splitter, total, lights, dark)
        self._remember(key, result)
        split_store.save(stored, result)
        return result, False

    def _remember(self, key, split: Split) -> None:
        self._splits[key] = split
        while len(self._splits) > self.SIZE:
            self._splits.popitem(last=False)


SPLITS = SplitCache()  # the process's splits, shared by every renderer and command


def split_env(env: EnvMap, threshold: float, splitter: str = "greedy") -> Split:
    """The map's area lights, from the process's cache (SPLITS)."""
    return SPLITS.get(env, threshold, splitter)[0]


# The split works on faces of at most this many texels a side: a 2k map's 512^2 faces are
# summed 2 x 2 (energies and solid angles add exactly), so its split costs what a 1k map's does;
# the lights are as many as a 1k map's, and the picture keeps the map's own resolution.
SPLIT_FACE = 256


def split_faces(env: EnvMap) -> list["_Face"]:
    """The six faces the split works on: the map's own, or, on a map of faces larger than
    SPLIT_FACE, blocks of f x f texels summed (f the smallest whole factor of the size that
    brings it within SPLIT_FACE and no smaller than half of it; none, as for a prime size: the
    map's own)."""
    n = env.size
    f = next((f for f in range(2, n + 1) if n % f == 0 and SPLIT_FACE // 2 <= n // f <= SPLIT_FACE), 1) \
        if n > SPLIT_FACE else 1
    return [split_face(env, i, n // f) for i in range(6)]


def split_face(env: EnvMap, index: int, m: int) -> "_Face":
    """Face `index` of the map as the split works on it, m texels a side (m divides the map's
    face size; blocks of texels summed where m is smaller)."""
    n = env.size
    omega = env.solid_angles()[index]
    if m == n:
        return _Face(index, env.faces[index].astype(np.float64), omega, env.directions()[index])
    f = n // m

    def blocks(a):  # (n, n, ...) -> (m, m, ...): sums over f x f blocks, as strided slices
        rows = sum(a[j::f] for j in range(1, f)) + a[0::f]
        return sum(rows[:, j::f] for j in range(1, f)) + rows[:, 0::f]

    energy = blocks(env.faces[index].astype(np.float64) * omega[..., None])
    w_sum = blocks(omega)
    # the block's centre (as a map of m^2 faces has it)
    return _Face(index, energy / w_sum[..., None], w_sum, texel_directions(m)[index])


class _Face:
    """One face's tables: per-texel energy, and prefix sums along rows and columns, so that a
    strip's energy (and whether it holds any energy at all, counted exactly in integers) costs
    two look-ups whatever its length. `radiance` (n, n, 3) float64, `omega` its texels' solid
    angles, `directions` their centres' directions."""

    def __init__(self, index: int, radiance: np.ndarray, omega: np.ndarray, directions: np.ndarray):
        self.index = index
        self.n = radiance.shape[0]
        self.omega = omega
        self.radiance = radiance
        self.energy = self.radiance * self.omega[..., None]  # (n, n, 3)
        self.brightness = self.radiance @ LUMINANCE  # the seed order: radiance, as on the slide
        self.lum = self.energy @ LUMINANCE  # the growth test: energy
        self.weighted_dir = directions * self.omega[..., None]
        nonzero = (self.lum > 0).astype(np.int64)
        zero_row = np.zeros((self.n, 1))
        self.row_sum = np.concatenate([zero_row, np.cumsum(self.lum, axis=1)], axis=1)  # (n, n+1)
        self.col_sum = np.concatenate([zero_row.T, np.cumsum(self.lum, axis=0)], axis=0)  # (n+1, n)
        self.row_nz = np.concatenate([zero_row.astype(np.int64), np.cumsum(nonzero, axis=1)], axis=1)
        self.col_nz = np.concatenate([zero_row.T.astype(np.int64), np.cumsum(nonzero, axis=0)], axis=0)
        # The growth reads them one scalar at a time, tens of thousands of times a face: as
        # Python lists (the same float64 values), a look-up costs a fraction of numpy's.
        self._rows = (self.row_sum.tolist(), self.row_nz.tolist())
        self._cols = (self.col_sum.T.tolist(), self.col_nz.T.tolist())  # indexed [x][y]

    def row_strip(self, y, x0, x1):
        """(energy, texels with energy) of row y, columns x0..x1-1."""
        s, nz = self._rows[0][y], self._rows[1][y]
        return s[x1] - s[x0], nz[x1] - nz[x0]

    def col_strip(self, x, y0, y1):
        s, nz = self._cols[0][x], self._cols[1][x]
        return s[y1] - s[y0], nz[y1] - nz[y0]

    def has_energy(self, rect) -> bool:
        x0, y0, x1, y1 = rect
        return bool((self.lum[y0:y1, x0:x1] > 0).any())

    def light(self, rect) -> AreaLight:
        """The rectangle's sums taken directly (not from the prefix sums), in float64."""
        x0, y0, x1, y1 = rect
        energy = self.energy[y0:y1, x0:x1].sum(axis=(0, 1))
        omega = float(self.omega[y0:y1, x0:x1].sum())
        d = self.weighted_dir[y0:y1, x0:x1].sum(axis=(0, 1))
        return AreaLight(self.index, (int(x0), int(y0), int(x1), int(y1)), int((x1 - x0) * (y1 - y0)),
                         omega, d / np.linalg.norm(d), energy / omega, energy)


class _Cover:
    """The texels the face's rectangles cover: as a boolean array (the seeds are skipped in
    chunks by it) and as one bit set per row and per column (a strip is free when its bits
    are 0: a shift and a mask instead of a numpy slice)."""

    def __init__(self, n: int):
        self.texels = np.zeros(n * n, dtype=bool)
        self.rows, self.cols = [0] * n, [0] * n
        self.n = n

    def add(self, x0, y0, x1, y1) -> None:
        self.texels.reshape(self.n, self.n)[y0:y1, x0:x1] = True
        across, down = ((1 << (x1 - x0)) - 1) << x0, ((1 << (y1 - y0)) - 1) << y0
        for y in range(y0, y1):
            self.rows[y] |= across
        for x in range(x0, x1):
            self.cols[x] |= down

    def row_free(self, y, x0, x1) -> bool:
        return not (self.rows[y] >> x0) & ((1 << (x1 - x0)) - 1)

    def col_free(self, x, y0, y1) -> bool:
        return not (self.cols[x] >> y0) & ((1 << (y1 - y0)) - 1)


def _greedy(face: _Face, t: float) -> list[tuple]:
    n = face.n
    cover = _Cover(n)
    flat = cover.texels
    rects = []
    order = np.argsort(-face.brightness, axis=None, kind="stable")  # ties: row-major order
    for at in range(0, order.size, 4096):
        # Most seeds are covered by the time they come: skip those of a chunk at once, and
        # look again at each of the rest (a rectangle grown in this chunk may cover it).
        chunk = order[at:at + 4096]
        for seed in chunk[~flat[chunk]].tolist():
            if flat[seed]:
                continue
            y, x = divmod(seed, n)
            rect = _grow(face, cover, x, y, t)
            cover.add(*rect)
            rects.append(rect)
    return rects


def _grow(face: _Face, cover: _Cover, x: int, y: int, t: float) -> tuple:
    """Step 2 of the slide, from seed texel (x, y). The strips are scored from the prefix sums,
    and a strip holding covered texels is not taken; of the others, the largest score wins
    (ties: left, right, top, bottom)."""
    n = face.n
    x0, y0, x1, y1 = x, y, x + 1, y + 1
    total = float(face.lum[y, x])
    dark = total <= 0.0
    while True:
        best, best_score, best_energy = None, -1.0, 0.0
        # The four strips: (which side, its energy and count of lit texels, its length), each
        # inside the face and free of covered texels
        strips = []
        if x0 > 0 and cover.col_free(x0 - 1, y0, y1):
            strips.append((0, *face.col_strip(x0 - 1, y0, y1), y1 - y0))
        if x1 < n and cover.col_free(x1, y0, y1):
            strips.append((1, *face.col_strip(x1, y0, y1), y1 - y0))
        if y0 > 0 and cover.row_free(y0 - 1, x0, x1):
            strips.append((2, *face.row_strip(y0 - 1, x0, x1), x1 - x0))
        if y1 < n and cover.row_free(y1, x0, x1):
            strips.append((3, *face.row_strip(y1, x0, x1), x1 - x0))
        for side, energy, lit, length in strips:
            if dark:  # black grows over black, the longest strip first
                if lit:
                    continue
                score = length
            else:
                score = energy / total
                if not score > t:
                    continue
            if score > best_score:
                best, best_score, best_energy = side, score, energy
        if best is None:
            return x0, y0, x1, y1
        total += best_energy
        if best == 0:
            x0 -= 1
        elif best == 1:
            x1 += 1
        elif best == 2:
            y0 -= 1
        else:
            y1 += 1


def median_cut(env: EnvMap, count: int) -> list[AreaLight]:
    """Debevec's median cut of the whole map into `count` regions with energy (fewer only when
    fewer texels have any), each trimmed to its lit texels: the regions alone, without the
    greedy split's count (brute force's directions, bench/brute_force.py)."""
    faces = split_faces(env)
    return [faces[f].light(r) for f, r in cut_faces(faces, count) if faces[f].has_energy(r)]


def cut_faces(faces: list[_Face], count: int) -> list[tuple]:
    """Debevec 2005 on the cube: [(face, rect)], `count` of them with energy (fewer only when
    there are fewer lit texels), plus the black pieces the cuts leave."""
    heap, done, dark = [], [], []
    order = 0

    def add(face, rect):
        nonlocal order
        x0, y0, x1, y1 = rect
        energy = float(faces[face].lum[y0:y1, x0:x1].sum())
        if energy > 0:
            heapq.heappush(heap, (-energy, order, face, rect))
            order += 1
        else:
            dark.append((face, rect))

    for f in faces:
        add(f.index, (0, 0, f.n, f.n))
    while heap and len(heap) + len(done) < count:
        _, _, face, rect = heapq.heappop(heap)
        x0, y0, x1, y1 = rect
        if (x1 - x0) * (y1 - y0) == 1:
            done.append((face, rect))  # a single texel is not cut
            continue
        for half in _median(faces[face].lum, rect):
            add(face, half)
    out = list(dark)
    for face, rect in [(f, r) for _, _, f, r in heap] + done:
        trimmed, margins = _trim(faces[face].lum, rect)
        out += [(face, trimmed)] + [(face, m) for m in margins]
    return sorted(out, key=lambda fr: (fr[0], fr[1][1], fr[1][0]))


def _median(lum: np.ndarray, rect: tuple) -> tuple[tuple, tuple]:
    """The rectangle's two halves cut across its longer side (columns when square) at the
    energy median of `lum` (the face's), as Debevec's median cut cuts a region."""
    x0, y0, x1, y1 = rect
    region = lum[y0:y1, x0:x1]
    across = x1 - x0 >= y1 - y0
    profile = region.sum(axis=0) if across else region.sum(axis=1)
    cum = np.cumsum(profile)[:-1]  # energy before each possible cut 1..len-1
    k = 1 + int(np.argmin(np.abs(cum - 0.5 * profile.sum())))
    if across:
        return (x0, y0, x0 + k, y1), (x0 + k, y0, x1, y1)
    return (x0, y0, x1, y0 + k), (x0, y0 + k, x1, y1)


def cut_light(env: EnvMap, split: Split, light: AreaLight, face: "_Face | None" = None) -> list[AreaLight]:
    """The light's rectangle cut in two at its energy median (_median), each half that has
    energy a light of its own: their energies add up to the light's (a half without energy
    carries none). A light of one texel is not cut. `face`: the light's face as the split
    works on it (split_face), where the caller keeps it for several cuts."""
    x0, y0, x1, y1 = light.rect
    if (x1 - x0) * (y1 - y0) <= 1:
        return [light]
    face = face or split_face(env, light.face, split.face_size)
    return [face.light(r) for r in _median(face.lum, light.rect) if face.has_energy(r)]


def _trim(lum: np.ndarray, rect: tuple):
    """The bounding box of the rectangle's lit texels, and the black margins around it as up to
    four rectangles (top and bottom full width, then left and right)."""
    x0, y0, x1, y1 = rect
    rows = np.nonzero((lum[y0:y1, x0:x1] > 0).any(axis=1))[0]
    cols = np.nonzero((lum[y0:y1, x0:x1] > 0).any(axis=0))[0]
    bx0, bx1, by0, by1 = x0 + cols[0], x0 + cols[-1] + 1, y0 + rows[0], y0 + rows[-1] + 1
    margins = [(x0, y0, x1, by0), (x0, by1, x1, y1), (x0, by0, bx0, by1), (bx1, by0, x1, by1)]
    return (bx0, by0, bx1, by1), [m for m in margins if m[2] > m[0] and m[3] > m[1]]


def to_json(split: Split) -> dict:
    def light(a: AreaLight) -> dict:
        return {"face": a.face, "rect": list(a.rect), "texels": a.texels,
                "solid_angle": a.solid_angle, "direction": [float(v) for v in a.direction],
                "radiance": [float(v) for v in a.radiance], "energy": [float(v) for v in a.energy]}

    return {"face_size": split.face_size, "threshold": split.threshold, "splitter": split.splitter,
            "total_energy": [float(v) for v in split.total_energy],
            "lights": [light(a) for a in split.lights], "dark": [light(a) for a in split.dark]}


def save_png(path, env: EnvMap, split: Split) -> None:
    from lesson_app.lights.environment.split_picture import save

    save(path, env, split)
