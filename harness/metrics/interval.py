"""95 % intervals by block bootstrap over image tiles: of image metrics and of ratios of region means.

One resampling scheme for every interval the harness reports: whole tiles are drawn with replacement
(:func:`_tile_draws`), and a statistic is recomputed from per-tile sums on each draw.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["tile_bootstrap", "tile_sums", "bootstrap_ratio", "RatioEstimate", "BOOTSTRAP_TILE_PX",
           "BOOTSTRAP_SAMPLES", "BOOTSTRAP_LEVEL", "BOOTSTRAP_SEED", "REGION_TILE_PX", "REGION_BOOTSTRAP_SAMPLES"]

#: Side of a bootstrap tile (pixels): larger than SSIM's 11-pixel window and than the
#: correlation length of most artifacts, so tiles are nearly independent.
BOOTSTRAP_TILE_PX = 16
#: Bootstrap resamples: the 2.5/97.5 % quantiles of 400 samples move by ~0.1 standard error.
BOOTSTRAP_SAMPLES = 400
#: Coverage of the interval.
BOOTSTRAP_LEVEL = 0.95
#: Default seed of the resampling (a parameter: the same inputs and seed give the same interval).
BOOTSTRAP_SEED = 0
#: Tile side (pixels) of the region-ratio bootstrap (leak metrics): 8 px tiles keep neighbouring,
#: correlated pixels (filter footprints, blur kernels) in one resampling unit, and a 160x90 region
#: still has tens of tiles.
REGION_TILE_PX = 8
#: Resamples of the region-ratio bootstrap; 1000 gives percentile bounds stable to about 1 % of the width.
REGION_BOOTSTRAP_SAMPLES = 1000


def _tile_index(h: int, w: int, tile: int) -> tuple[np.ndarray, int]:
    """(H, W) row-major tile number of every pixel and the number of tiles (edge tiles are smaller)."""
    tx = -(-w // tile)
    return (np.arange(h)[:, None] // tile) * tx + (np.arange(w)[None, :] // tile), -(-h // tile) * tx


def _tile_draws(n_tiles: int, samples: int, seed: int) -> np.ndarray:
    """(samples, n_tiles) multiplicities: how often each tile is drawn in each bootstrap resample."""
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, n_tiles, size=(samples, n_tiles))
    return np.stack([np.bincount(d, minlength=n_tiles) for d in draws]).astype(np.float64)


def _percentile_interval(stat: np.ndarray, level: float) -> tuple[float, float]:
    stat = stat[np.isfinite(stat)]
    if stat.size == 0:
        return float("nan"), float("nan")
    lo, hi = np.percentile(stat, ((1 - level) / 2 * 100, (1 + level) / 2 * 100))
    return float(lo), float(hi)


def tile_bootstrap(maps: dict[str, np.ndarray], statistics: dict, *, tile: int = BOOTSTRAP_TILE_PX,
                   samples: int = BOOTSTRAP_SAMPLES, level: float = BOOTSTRAP_LEVEL,
                   seed: int = BOOTSTRAP_SEED, valid: np.ndarray | None = None) -> dict[str, tuple[float, float]]:
    """Percentile intervals of image statistics, resampling whole tiles with replacement.

    Parameters
    ----------
    maps : dict
        name -> per-pixel map (H, W), all the same shape.
    statistics : dict
        metric name -> ``(map name, how)`` with ``how`` one of ``"mean"`` (mean of the map
        over the resampled pixels), ``"psnr"`` (``10 log10(1 / mean)``, the map being the
        squared error of a [0, 1] image), ``"p95"`` (95th percentile of the map).
    tile : int, keyword-only
        Tile side (pixels); edge tiles are smaller.
    samples : int, keyword-only
        Bootstrap resamples (>= 20).
    level : float, keyword-only
        Coverage in (0, 1).
    seed : int, keyword-only
        Seed of the resampling.
    valid : numpy.ndarray of bool, optional, keyword-only
        Per-map masks ``{map name: (H, W) bool}`` of the pixels that count (e.g. SSIM's
        interior without the cropped border); all pixels when absent.

    Returns
    -------
    dict
        metric name -> ``(lo, hi)``, the ``(1 - level) / 2`` and ``(1 + level) / 2`` quantiles
        of the bootstrap distribution of the statistic.

    Notes
    -----
    Pixels of neighbouring tiles are correlated (denoising, blur, SSIM windows); resampling
    tiles instead of pixels keeps that correlation inside a sample, so the interval is not
    falsely narrow (Künsch 1989).  The interval describes the spread of the score over the
    image's content at this reference: two techniques whose intervals overlap are not
    distinguishable on this image.
    """
    if samples < 20:
        raise ValueError(f"samples must be >= 20, got {samples}")
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level}")
    if tile < 1:
        raise ValueError(f"tile must be >= 1 pixel, got {tile}")
    valid = valid or {}
    first = next(iter(maps.values()))
    h, w = first.shape[:2]
    tile_id, n = _tile_index(h, w, tile)
    counts = _tile_draws(n, samples, seed)  # (samples, n)
    out: dict[str, tuple[float, float]] = {}
    for metric, (name, how) in statistics.items():
        m = np.asarray(maps[name], dtype=np.float64)
        mask = valid.get(name)
        ids = tile_id if mask is None else tile_id[mask]
        vals = m if mask is None else m[mask]
        ids, vals = ids.ravel(), vals.ravel()
        if how in ("mean", "psnr"):
            sums = np.bincount(ids, weights=vals, minlength=n)
            cnt = np.bincount(ids, minlength=n).astype(np.float64)
            with np.errstate(divide="ignore", invalid="ignore"):
                stat = (counts @ sums) / (counts @ cnt)
            if how == "psnr":
                with np.errstate(divide="ignore"):
                    stat = 10.0 * np.log10(1.0 / stat)
        elif how == "p95":
            order = np.argsort(ids, kind="stable")
            ids_s, vals_s = ids[order], vals[order]
            starts = np.searchsorted(ids_s, np.arange(n))
            ends = np.searchsorted(ids_s, np.arange(n), side="right")
            stat = np.empty(samples)
            for i, c in enumerate(counts.astype(np.int64)):
                sel = np.concatenate([np.tile(vals_s[starts[t]:ends[t]], c[t]) for t in np.nonzero(c)[0]])
                stat[i] = np.percentile(sel, 95.0)
        else:
            raise ValueError(f"unknown statistic {how!r} for {metric} (fix: 'mean', 'psnr' or 'p95')")
        out[metric] = _percentile_interval(stat, level)
    return out


@dataclass(frozen=True)
class RatioEstimate:
    """A ratio of region means and its bootstrap percentile interval.

    Attributes
    ----------
    value : float
        The ratio on the whole image (NaN when the denominator is 0).
    low, high : float
        Bounds of the :data:`BOOTSTRAP_LEVEL` percentile interval over tile resamples.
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
    """Per-tile sum of ``values`` over ``mask`` and per-tile masked pixel count (row-major tile order)."""
    tile_id, n = _tile_index(*mask.shape, tile)
    m = np.asarray(mask, bool)
    s = np.bincount(tile_id[m], weights=np.asarray(values, np.float64)[m], minlength=n)
    c = np.bincount(tile_id[m], minlength=n).astype(np.float64)
    return s, c


def bootstrap_ratio(num: np.ndarray, num_n: np.ndarray, den: np.ndarray, den_n: np.ndarray, *,
                    n_boot: int = REGION_BOOTSTRAP_SAMPLES, seed: int = BOOTSTRAP_SEED,
                    confidence: float = BOOTSTRAP_LEVEL) -> RatioEstimate:
    """Ratio of means ``(sum num / sum num_n) / (sum den / sum den_n)`` with the tile bootstrap.

    All four arrays are per tile (the same tiles, e.g. from :func:`tile_sums`); tiles holding a pixel
    of either region are resampled jointly, with replacement, as in :func:`tile_bootstrap`.
    """
    keep = (num_n > 0) | (den_n > 0)
    num, num_n, den, den_n = (np.asarray(x, np.float64)[keep] for x in (num, num_n, den, den_n))
    n = int(keep.sum())

    def ratio(a, an, b, bn):
        with np.errstate(divide="ignore", invalid="ignore"):
            return (a / an) / (b / bn)

    value = float(ratio(num.sum(), num_n.sum(), den.sum(), den_n.sum())) if den.sum() > 0 else float("nan")
    if n == 0 or not np.isfinite(value):
        return RatioEstimate(value, float("nan"), float("nan"), n)
    c = _tile_draws(n, n_boot, seed)
    lo, hi = _percentile_interval(ratio(c @ num, c @ num_n, c @ den, c @ den_n), confidence)
    return RatioEstimate(value, lo, hi, n)
