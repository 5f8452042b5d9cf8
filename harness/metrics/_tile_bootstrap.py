"""Seeded bootstrap over image tiles for ratios of region sums (shared by the leak metrics).

The same block bootstrap as :mod:`harness.metrics.interval` (whole tiles resampled with
replacement, percentile interval at :data:`~harness.metrics.interval.BOOTSTRAP_LEVEL`), for a
statistic that is a ratio of two region means rather than a per-pixel map's mean.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .interval import BOOTSTRAP_LEVEL

__all__ = ["RatioEstimate", "tile_sums", "bootstrap_ratio", "REGION_TILE_PX", "REGION_BOOTSTRAP_SAMPLES"]

#: Tile side (pixels) of the region bootstrap (the image-metric bootstrap uses 16): 8 px tiles keep neighbouring, correlated pixels (filter
#: footprints, blur kernels) in one resampling unit, and a 160x90 region still has tens of tiles.
REGION_TILE_PX = 8
#: Bootstrap resamples; 1000 gives percentile bounds stable to about 1 % of the interval width.
REGION_BOOTSTRAP_SAMPLES = 1000


@dataclass(frozen=True)
class RatioEstimate:
    """A ratio of region sums and its bootstrap percentile interval.

    Attributes
    ----------
    value : float
        The ratio on the whole image (NaN when the denominator is 0).
    low, high : float
        Bounds of the :data:`~harness.metrics.interval.BOOTSTRAP_LEVEL` percentile interval over tile resamples.
    n_tiles : int
        Number of tiles that hold a pixel of either region (the resampling units).
    """

    value: float
    low: float
    high: float
    n_tiles: int

    def as_dict(self, prefix: str) -> dict[str, float]:
        return {prefix: self.value, f"{prefix}.lo": self.low, f"{prefix}.hi": self.high}


def tile_sums(values: np.ndarray, mask: np.ndarray, tile: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-tile sum of ``values`` over ``mask`` and per-tile masked pixel count (flattened tile order)."""
    h, w = mask.shape
    th, tw = -(-h // tile), -(-w // tile)
    v = np.zeros((th * tile, tw * tile))
    m = np.zeros((th * tile, tw * tile))
    v[:h, :w] = np.where(mask, values, 0.0)
    m[:h, :w] = mask
    s = v.reshape(th, tile, tw, tile).sum(axis=(1, 3)).ravel()
    c = m.reshape(th, tile, tw, tile).sum(axis=(1, 3)).ravel()
    return s, c


def bootstrap_ratio(num: np.ndarray, num_n: np.ndarray, den: np.ndarray, den_n: np.ndarray, *,
                    n_boot: int, seed: int, confidence: float = BOOTSTRAP_LEVEL) -> RatioEstimate:
    """Ratio of means ``(sum num / sum num_n) / (sum den / sum den_n)`` with a tile bootstrap.

    All four arrays are per-tile (same tiles); tiles are resampled jointly, with replacement.
    """
    keep = (num_n > 0) | (den_n > 0)
    num, num_n, den, den_n = num[keep], num_n[keep], den[keep], den_n[keep]
    n = int(keep.sum())

    def ratio(a, an, b, bn):
        with np.errstate(divide="ignore", invalid="ignore"):
            return (a / an) / (b / bn)

    value = float(ratio(num.sum(), num_n.sum(), den.sum(), den_n.sum())) if den.sum() > 0 else float("nan")
    if n == 0 or not np.isfinite(value):
        return RatioEstimate(value, float("nan"), float("nan"), n)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n, size=(n_boot, n))
    r = ratio(num[idx].sum(1), num_n[idx].sum(1), den[idx].sum(1), den_n[idx].sum(1))
    r = r[np.isfinite(r)]
    if r.size == 0:
        return RatioEstimate(value, float("nan"), float("nan"), n)
    a = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(r, [a, 1.0 - a])
    return RatioEstimate(value, float(lo), float(hi), n)
