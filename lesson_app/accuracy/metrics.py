"""The figures of one case: a step's V against the truth's, over the pixels that receive light
(seen, unshadowed irradiance above 0: the mask of `render --against-reference`), split into the
regions where shadow methods fail differently.

- leak: the share of the true umbra (truth V < UMBRA) where the step shows V > LEAK_V: light
  through a blocker, the failure a viewer sees first (CSM's smooth step at contacts, a bias).
- shadow RMSE: over the pixels where either V is below LIT_V, so that a large lit floor does
  not dilute the error where the shadow is (or where a method invents one).
- lit RMSE: over the whole lit-facing frame, the figure `render --against-reference` prints.
- mean V on truly lit: the step's mean V where the truth is lit: below 1 is acne or a ghost.
"""

from __future__ import annotations

import numpy as np

UMBRA = 0.1  # truth V below this: the umbra
LEAK_V = 0.3  # a step's V above this inside the umbra: a leak
LIT_V = 0.99  # truth V above this: lit (and either V below it: the shadow region)

FIGURES = ("leak", "shadow_rmse", "lit_rmse", "mean_v_lit")
# Which way each figure is better: a bound is a maximum for these, a minimum for the others.
LOWER_IS_BETTER = {"leak": True, "shadow_rmse": True, "lit_rmse": True, "mean_v_lit": False}


def _rmse(a: np.ndarray, b: np.ndarray) -> float | None:
    return float(np.sqrt(np.mean((a - b) ** 2))) if a.size else None


def case_metrics(v: np.ndarray, truth_v: np.ndarray, seen: np.ndarray, irradiance: np.ndarray) -> dict:
    """The figures (None where their region is empty) and each region's pixel count. `seen` and
    `irradiance` are the truth's A and E; a figure of an empty region says nothing, so it is
    None rather than 0 (a perfect leak of 0 over no umbra would pass any bound)."""
    v = np.asarray(v, dtype=np.float64)
    t = np.asarray(truth_v, dtype=np.float64)
    mask = (np.asarray(seen) > 0) & (np.asarray(irradiance) > 0)
    umbra = mask & (t < UMBRA)
    shadow = mask & ((t < LIT_V) | (v < LIT_V))
    lit = mask & (t > LIT_V)
    return {
        "leak": float(np.mean(v[umbra] > LEAK_V)) if umbra.any() else None,
        "shadow_rmse": _rmse(v[shadow], t[shadow]),
        "lit_rmse": _rmse(v[mask], t[mask]),
        "mean_v_lit": float(np.mean(v[lit])) if lit.any() else None,
        "pixels": int(mask.sum()), "umbra_pixels": int(umbra.sum()),
        "shadow_pixels": int(shadow.sum()), "lit_pixels": int(lit.sum()),
    }


def signed_error(v: np.ndarray, truth_v: np.ndarray, seen: np.ndarray, irradiance: np.ndarray) -> np.ndarray:
    """Step minus truth where the mask holds, NaN elsewhere: below 0 the step is too dark."""
    mask = (np.asarray(seen) > 0) & (np.asarray(irradiance) > 0)
    return np.where(mask, np.asarray(v, np.float64) - np.asarray(truth_v, np.float64), np.nan)
