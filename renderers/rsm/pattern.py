"""The fixed polar sample pattern of Dachsbacher & Stamminger (2005), Sec. 3.

Samples ``(xi1, xi2)`` uniform in [0, 1)^2 give RSM offsets
``r_max * xi1 * (sin 2 pi xi2, cos 2 pi xi2)``: the sample density falls off
like ``1/r`` from the centre (denser near the pixel's own projection), and a
sample's weight compensates with ``xi1^2`` (the paper) or ``xi1`` (the exact
inverse density).  Weights are normalised to sum 1; the gather multiplies by
``density`` = the number of RSM texels inside the disc, so the weighted sum
estimates the sum over *all* texels of the disc.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["SamplePattern", "sample_pattern"]


@dataclass(frozen=True)
class SamplePattern:
    """One fixed sample pattern.

    Attributes
    ----------
    offsets : ndarray, float32 (S, 2)
        Offsets in RSM texture coordinates (fraction of the map, so ``|offset| <= radius``).
    weights : ndarray, float32 (S,)
        Normalised weights (sum 1).
    density : float
        RSM texels inside the sampling disc, ``pi * (radius * rsm_size)^2``.
    """

    offsets: np.ndarray
    weights: np.ndarray
    density: float

    def packed(self) -> np.ndarray:
        """float32 (S, 4): ``xy`` offset, ``z`` weight, ``w`` 0 (the std430 SSBO layout of rsm_gather.frag)."""
        a = np.zeros((len(self.weights), 4), np.float32)
        a[:, :2] = self.offsets
        a[:, 2] = self.weights
        return a


def sample_pattern(*, samples: int, radius: float, rsm_size: int, seed: int,
                   weighting: str = "paper") -> SamplePattern:
    """Build the pattern.

    Parameters
    ----------
    samples : int, keyword-only
        S >= 1.
    radius : float, keyword-only
        r_max as a fraction of the RSM width, in (0, 1].
    rsm_size : int, keyword-only
        RSM width in texels (for ``density``).
    seed : int, keyword-only
        numpy ``default_rng`` seed.
    weighting : {'paper', 'unbiased'}, keyword-only
        ``xi1**2`` or ``xi1`` weights.
    """
    if weighting not in ("paper", "unbiased"):
        raise ValueError(f"weighting must be 'paper' or 'unbiased', got {weighting!r}")
    rng = np.random.default_rng(seed)
    xi = rng.random((samples, 2))
    xi1, xi2 = xi[:, 0], xi[:, 1]
    ang = 2.0 * math.pi * xi2
    offsets = radius * xi1[:, None] * np.stack([np.sin(ang), np.cos(ang)], axis=1)
    w = xi1 ** 2 if weighting == "paper" else xi1
    w = w / w.sum()
    density = math.pi * (radius * rsm_size) ** 2
    return SamplePattern(offsets.astype(np.float32), w.astype(np.float32), float(density))
