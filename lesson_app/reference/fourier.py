"""The truncated Fourier series of the shadow test in numpy: the function the CSM shaders are
tested against (glsl/common/csm.glsl), and the one the lecture's figures plot.

    f_M(d, z) = 1/2 - 2 sum_{k=1..M} sigma_k (1/c_k) sin(c_k (s(d) - s(z))),  c_k = pi (2k - 1)

with damping sigma_k = exp(-alpha (k/M)^2) and the depth squeeze s(z) = 0.1 + 0.8 z that keeps
d - z away from the series' wrap at 1; a depth-map texel with no caster (z = 1) goes to 1.0."""

from __future__ import annotations

import numpy as np

CSM_RANGE = 0.8  # as glsl/common/csm.glsl
RECEIVER_MIN = -0.1  # as glsl/common/csm.glsl: how far the offset may move a receiver past 0


def offset_receiver(d, offset: float, M: int):
    """A receiver's depth less CSM's offset (in widths 1/M), clamped as the shaders do."""
    return np.clip(np.asarray(d, dtype=np.float64) - offset / M, RECEIVER_MIN, 1.0)


def squeeze(d):
    """A receiver's depth, squeezed into [0.1, 0.9]."""
    return 0.5 * (1.0 - CSM_RANGE) + CSM_RANGE * np.asarray(d, dtype=np.float64)


def squeeze_caster(z):
    """A depth-map value, squeezed; the empty map's 1 goes to 1.0, beyond every receiver."""
    z = np.asarray(z, dtype=np.float64)
    return np.where(z >= 1.0, 1.0, squeeze(z))


def ck(M: int, two_pi: bool = False) -> np.ndarray:
    """c_k for k = 1..M; `two_pi` gives the slide's other (wrong) version, 2 pi (2k - 1)."""
    k = np.arange(1, M + 1)
    return (2.0 if two_pi else 1.0) * np.pi * (2 * k - 1)


def damping(M: int, alpha: float) -> np.ndarray:
    k = np.arange(1, M + 1)
    return np.exp(-alpha * (k / M) ** 2)


def fourier_step(d, z, M: int, alpha: float = 0.0, *, squeeze_depths: bool = True,
                 two_pi: bool = False) -> np.ndarray:
    """f_M(d, z), elementwise over broadcast d and z (no scale, no clamp)."""
    d = np.asarray(d, dtype=np.float64)
    z = np.asarray(z, dtype=np.float64)
    x = squeeze(d) - squeeze_caster(z) if squeeze_depths else d - z
    c = ck(M, two_pi)
    s = damping(M, alpha)
    return 0.5 - 2.0 * np.sum((s / c) * np.sin(np.multiply.outer(x, c)), axis=-1)


def empty_kernel(d, M: int, alpha: float = 0.0) -> np.ndarray:
    """f_M for a kernel with no caster (every texel at the empty map's depth)."""
    return fourier_step(d, np.ones_like(np.asarray(d, dtype=np.float64)), M, alpha)


def finish(f, scale: float, empty=None) -> np.ndarray:
    """The scale-and-clamp of the reconstruction, about 1/2; with `empty`, f is first divided
    by the empty kernel's value (the `normalise` knob)."""
    f = np.asarray(f, dtype=np.float64)
    if empty is not None:
        f = f / np.maximum(empty, 0.5)
    return np.clip(scale * (f - 0.5) + 0.5, 0.0, 1.0)


def step_function(d, z) -> np.ndarray:
    """The exact test of slide 2.3.1: 1 if d - z <= 0 else 0."""
    return (np.asarray(d) - np.asarray(z) <= 0).astype(np.float64)
