"""Environment maps on the CPU: the cube the split works on (docs/lecture.md, slide 2.2) and its
texel geometry. lights/environment/envmap.py loads and writes them (built-in maps, OpenEXR files).

Cube convention: OpenGL's, so that `faces[i]` uploads as it is to GL cube face i (row 0 is the
first row uploaded). With s = 2 (col + 0.5) / n - 1 and t = 2 (row + 0.5) / n - 1 the texel's
(unnormalised) direction is
    +X (1, -t, -s)   -X (-1, -t, s)   +Y (s, 1, t)   -Y (s, -1, -t)   +Z (s, -t, 1)   -Z (-s, -t, -1)
in scene coordinates (y up).

Lat-long (equirectangular) convention: row 0 is the zenith (+Y); the polar angle of row r of H is
theta = pi (r + 0.5) / H, the azimuth of column u of W is phi = 2 pi (u + 0.5) / W, and the
direction is (sin theta cos phi, cos theta, sin theta sin phi): the left edge of the picture
looks along +X, a quarter of the way across along +Z. Seen from inside the sphere the picture
is not mirrored (with y up, +Z is to the right of +X).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from lesson_app.errors import LessonError, near_miss

FACE_ORDER = ("+X", "-X", "+Y", "-Y", "+Z", "-Z")
FACE_FILES = ("px", "nx", "py", "ny", "pz", "nz")  # part names and `{face}` in file names
BUILTINS = ("sky", "studio", "white", "sun", "stage")
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709, linear RGB

# d = FACE_MATRIX[f] @ (s, t, 1): each face's direction formula above as a signed permutation,
# so its inverse (direction -> s, t) is its transpose.
FACE_MATRIX = np.array([
    [[0, 0, 1], [0, -1, 0], [-1, 0, 0]],   # +X (1, -t, -s)
    [[0, 0, -1], [0, -1, 0], [1, 0, 0]],   # -X (-1, -t, s)
    [[1, 0, 0], [0, 0, 1], [0, 1, 0]],     # +Y (s, 1, t)
    [[1, 0, 0], [0, 0, -1], [0, -1, 0]],   # -Y (s, -1, -t)
    [[1, 0, 0], [0, -1, 0], [0, 0, 1]],    # +Z (s, -t, 1)
    [[-1, 0, 0], [0, -1, 0], [0, 0, -1]],  # -Z (-s, -t, -1)
], dtype=np.float64)


# --- texel geometry --------------------------------------------------------------------------

def rect_solid_angle(u0, v0, u1, v1):
    """Exact solid angle of the rectangle [u0, u1] x [v0, v1] of a cube face (face coordinates in
    [-1, 1], the face at distance 1): F(u, v) = atan(u v / sqrt(1 + u^2 + v^2)) is the solid angle
    of [0, u] x [0, v], and a rectangle is four of them, with signs."""
    def f(u, v):
        return np.arctan2(u * v, np.sqrt(1.0 + u * u + v * v))

    return f(u1, v1) - f(u0, v1) - f(u1, v0) + f(u0, v0)


def face_directions(face, s, t) -> np.ndarray:
    """Unit directions of face coordinates (s, t) (arrays of one shape) on cube face(s) `face`."""
    st1 = np.stack(np.broadcast_arrays(np.asarray(s, np.float64), np.asarray(t, np.float64), 1.0), -1)
    d = np.einsum("...ij,...j->...i", FACE_MATRIX[face], st1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _centres(n: int) -> np.ndarray:
    return (np.arange(n) + 0.5) * (2.0 / n) - 1.0


def _compute_directions(n: int):
    s, t = np.meshgrid(_centres(n), _centres(n))  # s along columns, t along rows
    d = np.stack([face_directions(f, s, t) for f in range(6)])
    d.flags.writeable = False
    return d


def _compute_solid_angles(n: int):
    e = np.linspace(-1.0, 1.0, n + 1)
    omega = rect_solid_angle(e[None, :-1], e[:-1, None], e[None, 1:], e[1:, None])
    omega = np.broadcast_to(omega, (6, n, n)).copy()
    omega.flags.writeable = False
    return omega


_cached_directions = lru_cache(maxsize=6)(_compute_directions)
_cached_solid_angles = lru_cache(maxsize=6)(_compute_solid_angles)


def texel_directions(n: int) -> np.ndarray:
    """(6, n, n, 3) float64 unit directions of the texel centres (read-only). Faces up to 512^2
    are kept (38 MB at most each); larger ones are made when asked for."""
    n = int(n)
    return _cached_directions(n) if n <= 512 else _compute_directions(n)


def texel_solid_angles(n: int) -> np.ndarray:
    """(6, n, n) float64 exact solid angles of the texels; they sum to 4 pi. A corner texel of a
    64^2 face subtends about a fifth of a centre texel's (read-only)."""
    n = int(n)
    return _cached_solid_angles(n) if n <= 512 else _compute_solid_angles(n)


# FACE_MATRIX's transpose as gathers: q_i = sign * d[axis], (face, i) -> which component of d
# and its sign; exact, and many times faster over millions of directions than the matrices.
_AXIS = np.argmax(np.abs(FACE_MATRIX), axis=1)  # (6, 3): for output i, the j with M[j, i] != 0
_SIGN = np.take_along_axis(FACE_MATRIX, _AXIS[:, None, :], axis=1)[:, 0, :]  # (6, 3)


def direction_to_texel(d: np.ndarray, n: int):
    """(face, row, col) integer arrays of the texels that directions d (..., 3) fall in."""
    d = np.asarray(d, dtype=np.float64)
    a = np.abs(d)
    major = np.argmax(a, axis=-1)  # 0 x, 1 y, 2 z (ties: the first)
    positive = np.take_along_axis(d, major[..., None], -1)[..., 0] > 0
    face = 2 * major + np.where(positive, 0, 1)
    # (s m, t m, m) = FACE_MATRIX[face]^T d, m = |d[major]|
    m = np.take_along_axis(a, major[..., None], -1)[..., 0]
    sm = _SIGN[face, 0] * np.take_along_axis(d, _AXIS[face, 0][..., None], -1)[..., 0]
    tm = _SIGN[face, 1] * np.take_along_axis(d, _AXIS[face, 1][..., None], -1)[..., 0]
    s, t = sm / m, tm / m
    col = np.clip(np.floor((s + 1.0) * 0.5 * n), 0, n - 1).astype(np.int64)
    row = np.clip(np.floor((t + 1.0) * 0.5 * n), 0, n - 1).astype(np.int64)
    return face, row, col


def latlong_directions(theta, phi) -> np.ndarray:
    """Directions of polar angle theta (from +Y) and azimuth phi (from +X towards +Z). The sines
    and cosines are taken before broadcasting: a row's theta and a column's phi once each."""
    theta, phi = np.asarray(theta, np.float64), np.asarray(phi, np.float64)
    st, ct, cp, sp = np.sin(theta), np.cos(theta), np.cos(phi), np.sin(phi)
    x = st * cp
    return np.stack([x, np.broadcast_to(ct, x.shape), st * sp], -1)


def latlong_solid_angles(h: int, w: int) -> np.ndarray:
    """(h,) exact solid angle of one texel in each row of an h x w lat-long map."""
    edges = np.cos(np.pi * np.arange(h + 1) / h)
    return (edges[:-1] - edges[1:]) * (2.0 * np.pi / w)


# --- the map ----------------------------------------------------------------------------------

@dataclass(eq=False)
class EnvMap:
    """A cube map of linear radiance; `faces` is a read-only copy, so `key()` stays true."""

    faces: np.ndarray  # (6, n, n, 3) float32, FACE_ORDER
    name: str
    _key: tuple | None = field(default=None, init=False, repr=False)

    def __post_init__(self):
        faces = np.array(self.faces, dtype=np.float32)  # a copy: nobody else holds it
        if faces.ndim != 4 or faces.shape[0] != 6 or faces.shape[1] != faces.shape[2] \
                or faces.shape[3] != 3 or faces.shape[1] == 0:
            raise ValueError(f"EnvMap faces must be (6, n, n, 3), not {faces.shape}")
        if not np.isfinite(faces).all() or (faces < 0).any():
            raise ValueError("EnvMap radiance must be finite and non-negative (load_env cleans files)")
        faces.flags.writeable = False
        self.faces = faces

    @property
    def size(self) -> int:
        return self.faces.shape[1]

    def directions(self) -> np.ndarray:
        return texel_directions(self.size)

    def solid_angles(self) -> np.ndarray:
        return texel_solid_angles(self.size)

    def energy(self) -> np.ndarray:
        """(3,) sum of radiance times solid angle over all texels, in float64."""
        return np.einsum("fijc,fij->c", self.faces.astype(np.float64), self.solid_angles())

    def key(self) -> tuple:
        if self._key is None:
            digest = hashlib.blake2b(self.faces.tobytes(), digest_size=16).hexdigest()
            self._key = (self.name, self.size, digest)
        return self._key


def cube_cross(per_texel: np.ndarray, fill=0) -> np.ndarray:
    """(6, n, n, ...) -> (3n, 4n, ...): the cube unfolded as a cross, seen from inside with y up,
    the -Z face in the middle ([+Y] above; [-X] [-Z] [+X] [+Z] across; [-Y] below). Every tile
    is looked up through the direction of its pixels, so the cross is seamless whatever the
    faces' orientation (GL's faces come out mirrored)."""
    per_texel = np.asarray(per_texel)
    n = per_texel.shape[1]
    out = np.full((3 * n, 4 * n) + per_texel.shape[3:], fill, dtype=per_texel.dtype)
    a, b = np.meshgrid(_centres(n), _centres(n))  # a to the right, b down
    one = np.ones_like(a)
    tiles = {  # (tile row, tile col): the direction of tile pixel (a, b)
        (0, 1): (a, one, -b), (1, 0): (-one, -b, -a), (1, 1): (a, -b, -one),
        (1, 2): (one, -b, a), (1, 3): (-a, -b, one), (2, 1): (a, -one, b),
    }
    for (ty, tx), d in tiles.items():
        f, r, c = direction_to_texel(np.stack(d, -1), n)
        out[ty * n:(ty + 1) * n, tx * n:(tx + 1) * n] = per_texel[f, r, c]
    return out


# --- lat-long to cube -------------------------------------------------------------------------

PEAK = 16.0  # texels brighter than PEAK x the map's mean luminance are carried as energy


def latlong_to_cube(img: np.ndarray, size: int) -> np.ndarray:
    """(H, W, 3) lat-long radiance -> (6, size, size, 3) cube radiance, by solid angle.

    Two parts of the map travel two ways:
    - the bright peaks (a sun: the part of a texel above PEAK x the mean) as energy: each of
      their lat-long texels cut into 8 x 8 sub-texels, each carrying its exact solid angle
      dOmega to the cube texel its centre falls in, L dOmega summed per cube texel and divided
      by the texel's solid angle: their energy is kept exactly, however few texels they cover;
    - the rest as each cube texel's mean of k x k point samples over it (k at least 2, and as
      many as the lat-long texels across a cube texel at a face's centre), then scaled as a
      whole to its exact lat-long energy: a uniform map stays uniform, a smooth one is
      resampled to within its gradient times a sample's spacing. The samples are gathered per
      face, a few numpy passes over (k size)^2 directions, not a loop over texels.
    Together: the cube's energy equals sum L dOmega over the lat-long map."""
    img = np.asarray(img, dtype=np.float32)
    h, w = img.shape[:2]
    n = int(size)
    band = latlong_solid_angles(h, w)
    lum = img @ LUMINANCE.astype(np.float32)
    cap = PEAK * float(lum.sum(axis=1, dtype=np.float64) @ band) / (4 * np.pi)
    rows, cols = np.nonzero(lum > cap)
    smooth = img.copy()  # the peaks' texels cut to the cap, the part above it carried apart
    smooth[rows, cols] *= (cap / lum[rows, cols])[:, None]
    peaks = img[rows, cols] - smooth[rows, cols]

    k = max(2, math.ceil(w / (4 * n)), math.ceil(h / (2 * n)))
    rad = _gather(smooth, n, k).reshape(-1, 3).astype(np.float64)
    omega = texel_solid_angles(n).reshape(-1)
    want = band @ smooth.sum(axis=1, dtype=np.float64)
    got = rad.T @ omega
    rad *= np.where(got > 0, want / np.where(got > 0, got, 1.0), 1.0)

    for at in range(0, len(rows), 65536):  # in chunks, so that memory stays small
        pe = _splat(peaks[at:at + 65536], h, w, n, 8, rows[at:at + 65536], cols[at:at + 65536])
        rad += pe / omega[:, None]
    return rad.reshape(6, n, n, 3).astype(np.float32)


def _gather(img, n, k):
    """(6, n, n, 3): per cube texel, the mean of the lat-long texels under its k x k sample
    points. The faces' formulas (module doc) make most of the trigonometry one-dimensional:
    with r = |(s, t, 1)|, the side faces' up component is -t / r (one polar angle for the four)
    and their azimuth a function of s alone (+X: -atan s, -X: pi - atan s, +Z: pi/2 - atan s,
    -Z: -pi/2 - atan s); only +Y and -Y need an arccos and an atan2 per sample."""
    h, w = img.shape[:2]
    c = ((np.arange(n * k) + 0.5) * (2.0 / (n * k)) - 1.0).astype(np.float32)
    s, t = c[None, :], c[:, None]
    r = np.sqrt(s * s + t * t + 1.0)

    def row(up):  # lat-long row (times w) of the polar angle arccos(up)
        return np.minimum((np.arccos(np.clip(up, -1.0, 1.0)) * (h / np.pi)).astype(np.int64), h - 1) * w

    def col(phi):
        return np.floor(phi * (w / (2 * np.pi))).astype(np.int64) % w

    side, atan_s = row(-t / r), np.arctan(s)
    index = {0: side + col(-atan_s), 1: side + col(np.pi - atan_s),
             4: side + col(np.pi / 2 - atan_s), 5: side + col(-np.pi / 2 - atan_s),
             2: row(1.0 / r) + col(np.arctan2(t, s)),  # +Y (s, 1, t)
             3: row(-1.0 / r) + col(np.arctan2(-t, s))}  # -Y (s, -1, -t)
    flat = img.reshape(-1, 3)
    out = np.zeros((6, n, n, 3), np.float32)
    for f in range(6):
        for a in range(k):  # the k x k samples of each texel, one strided grid at a time
            for b in range(k):
                out[f] += np.take(flat, index[f][a::k, b::k], axis=0)
    return out * (1.0 / (k * k))


def _splat(value, h, w, n, ss, rows, cols):
    """(6 n n, 3): sum L dOmega of ss x ss sub-texels of the h x w lat-long map's texels
    (rows[i], cols[i]) of radiance value[i] into the cube texels their centres fall in; one
    bincount per channel over all of them."""
    r, c = np.asarray(rows), np.asarray(cols)
    i, j = np.meshgrid(np.arange(ss), np.arange(ss), indexing="ij")
    t0 = np.pi * (r[:, None] + i.reshape(1, -1) / ss) / h  # (texels, ss^2)
    t1 = t0 + np.pi / (h * ss)
    domega = (np.cos(t0) - np.cos(t1)) * (2 * np.pi / (w * ss))
    phi = 2 * np.pi * (c[:, None] + (j.reshape(1, -1) + 0.5) / ss) / w
    f, rr, cc = direction_to_texel(latlong_directions(0.5 * (t0 + t1), phi), n)
    idx = ((f * n + rr) * n + cc).reshape(-1)
    value = np.asarray(value, np.float64)  # (texels, 3)
    return np.stack([np.bincount(idx, (value[:, k:k + 1] * domega).reshape(-1), 6 * n * n)
                     for k in range(3)], -1)


def unknown_map(name: str):
    return LessonError(f"unknown environment map '{name}'{near_miss(name, BUILTINS)}: "
                       f"a built-in ({', '.join(BUILTINS)}) or an EXR file")
