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

__all__ = ["SamplePattern", "sample_pattern", "whole_map_pattern", "SAMPLINGS"]

#: Where the VPLs come from: ``disc`` (the 2005 polar pattern around the pixel's projection),
#: ``uniform`` (the whole map, every texel equally likely) or ``flux`` (the whole map, texels drawn
#: proportionally to their flux luminance).  Whole-map patterns hold absolute texel coordinates, so a
#: receiver that projects off the map or lies behind the light's plane still gathers.
SAMPLINGS = ("disc", "uniform", "flux")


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


def whole_map_pattern(*, samples: int, rsm_size: int, seed: int, flux=None) -> SamplePattern:
    """Whole-map VPL sampling: an unbiased estimate of the sum over *all* RSM texels.

    Parameters
    ----------
    samples : int, keyword-only
        S >= 1 texels, drawn with replacement.
    rsm_size : int, keyword-only
        RSM width in texels (the map is ``rsm_size`` x ``rsm_size``).
    seed : int, keyword-only
        numpy ``default_rng`` seed.
    flux : ndarray, float (rsm_size, rsm_size, >= 3), optional
        The flux map (row = texel y); texels are then drawn with probability proportional to their
        luminance (``p = Y / sum Y``), else uniformly (``p = 1 / rsm_size^2``).

    Returns
    -------
    SamplePattern
        ``offsets``: absolute texel-centre coordinates in [0, 1)^2 (x, y); ``weights``:
        ``1 / (S p_k)``; ``density`` 1, so ``sum_k weights_k f(t_k)`` estimates ``sum_t f(t)``.
    """
    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    rng = np.random.default_rng(seed)
    n = rsm_size * rsm_size
    if flux is None:
        idx = rng.integers(0, n, size=samples)
        w = np.full(samples, n / samples, dtype=np.float64)
    else:
        f = np.asarray(flux, dtype=np.float64)
        if f.shape[:2] != (rsm_size, rsm_size):
            raise ValueError(f"flux map is {f.shape[:2]}, expected ({rsm_size}, {rsm_size})")
        y = np.clip(0.2126 * f[..., 0] + 0.7152 * f[..., 1] + 0.0722 * f[..., 2], 0.0, None).ravel()
        total = y.sum()
        if not total > 0:  # nothing lit: no texel carries light, any choice gives 0
            idx = rng.integers(0, n, size=samples)
            w = np.zeros(samples)
        else:
            p = y / total
            idx = rng.choice(n, size=samples, p=p)
            w = 1.0 / (samples * p[idx])
    tx, ty = idx % rsm_size, idx // rsm_size
    uv = np.stack([(tx + 0.5) / rsm_size, (ty + 0.5) / rsm_size], axis=1)
    return SamplePattern(uv.astype(np.float32), w.astype(np.float32), 1.0)
