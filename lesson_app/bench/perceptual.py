"""A perceptual error beside the RMSE of V: NVIDIA's FLIP (Andersson et al. 2020, the
`flip-evaluator` package) between the tone-mapped picture and the reference's, with the same
tone mapping on both sides. N hard shadows band where the truth's shadow is smooth; RMSE of V
averages the bands away, FLIP sees their edges. And the picture's own error: the split's
approximation of the lighting shows in the shaded radiance, not in V.

Both pictures are shown as the environment steps show theirs: ACES (Narkowicz's fit, as
glsl/common/compose.frag), then the sRGB curve, whatever the method's own tone mapping knob (step
1's default shows radiance clamped): the error is that of the radiance, not of a display choice."""

from __future__ import annotations

import numpy as np

# FLIP's default observer: 67 pixels per degree (a 0.7 m view of a 24-inch 4K screen).
PERCENTILE = 95


def aces(x: np.ndarray) -> np.ndarray:
    x = np.maximum(np.asarray(x, np.float64), 0.0)
    return np.clip((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0)


def srgb(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def shown(rgb: np.ndarray) -> np.ndarray:
    """Linear radiance (H, W, 3) as it is shown: ACES, then sRGB, float in [0, 1]."""
    rgb = np.nan_to_num(np.asarray(rgb, np.float64), nan=0.0, posinf=1e6, neginf=0.0)
    return srgb(aces(rgb)).astype(np.float32)


def flip_map(test_rgb: np.ndarray, reference_rgb: np.ndarray) -> np.ndarray:
    """FLIP's per-pixel error (H, W) in [0, 1] of the test picture against the reference."""
    import flip_evaluator

    error, _, _ = flip_evaluator.evaluate(shown(reference_rgb), shown(test_rgb), "LDR",
                                          inputsRGB=True, applyMagma=False, computeMeanError=False)
    error = np.asarray(error, np.float32)
    return error[..., 0] if error.ndim == 3 else error


def flip_figures(test_rgb: np.ndarray, reference_rgb: np.ndarray, mask: np.ndarray) -> tuple[dict, np.ndarray]:
    """({flip_mean, flip_p95} over the mask's pixels, the error map)."""
    error = flip_map(test_rgb, reference_rgb)
    values = error[mask] if mask.any() else np.zeros(1, np.float32)
    return {"flip_mean": float(values.mean()),
            "flip_p95": float(np.percentile(values, PERCENTILE))}, error


def worst_window(error: np.ndarray, size: tuple[int, int]) -> tuple[int, int]:
    """(x, y) of the top-left corner of the window of `size` (w, h) with the highest mean
    error (a summed-area table of the map)."""
    w, h = size
    H, W = error.shape
    w, h = min(w, W), min(h, H)
    sat = np.zeros((H + 1, W + 1))
    sat[1:, 1:] = np.cumsum(np.cumsum(error.astype(np.float64), 0), 1)
    sums = sat[h:, w:] - sat[:-h, w:] - sat[h:, :-w] + sat[:-h, :-w]
    y, x = np.unravel_index(int(np.argmax(sums)), sums.shape)
    return int(x), int(y)


def crop_panel(test_rgb, reference_rgb, error, size=(200, 112), scale: int = 2,
               mask: np.ndarray | None = None) -> np.ndarray:
    """8-bit picture: the worst window of the test picture (over the mask's pixels, the lit
    surfaces the figures are taken over), the reference's, and FLIP's map (black 0, white 1),
    side by side, each enlarged `scale` times (nearest)."""
    x, y = worst_window(error if mask is None else error * mask, size)
    w, h = size
    parts = [shown(test_rgb)[y:y + h, x:x + w], shown(reference_rgb)[y:y + h, x:x + w],
             np.repeat(error[y:y + h, x:x + w, None], 3, axis=2)]
    gap = np.ones((parts[0].shape[0], 4, 3), np.float32)
    strip = np.concatenate([parts[0], gap, parts[1], gap, parts[2]], axis=1)
    strip = np.repeat(np.repeat(strip, scale, axis=0), scale, axis=1)
    return np.round(np.clip(strip, 0, 1) * 255).astype(np.uint8)
