"""95 % intervals of image metrics by block bootstrap over image tiles."""
from __future__ import annotations

import numpy as np

__all__ = ["tile_bootstrap", "BOOTSTRAP_TILE_PX", "BOOTSTRAP_SAMPLES", "BOOTSTRAP_LEVEL", "BOOTSTRAP_SEED"]

#: Side of a bootstrap tile (pixels): larger than SSIM's 11-pixel window and than the
#: correlation length of most artifacts, so tiles are nearly independent.
BOOTSTRAP_TILE_PX = 16
#: Bootstrap resamples: the 2.5/97.5 % quantiles of 400 samples move by ~0.1 standard error.
BOOTSTRAP_SAMPLES = 400
#: Coverage of the interval.
BOOTSTRAP_LEVEL = 0.95
#: Default seed of the resampling (a parameter: the same inputs and seed give the same interval).
BOOTSTRAP_SEED = 0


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
    ty, tx = -(-h // tile), -(-w // tile)
    n = ty * tx
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, n, size=(samples, n))
    counts = np.stack([np.bincount(d, minlength=n) for d in draws])  # (samples, n)
    q = ((1 - level) / 2 * 100, (1 + level) / 2 * 100)
    tile_id = (np.arange(h)[:, None] // tile) * tx + (np.arange(w)[None, :] // tile)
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
            for i, c in enumerate(counts):
                sel = np.concatenate([np.tile(vals_s[starts[t]:ends[t]], c[t]) for t in np.nonzero(c)[0]])
                stat[i] = np.percentile(sel, 95.0)
        else:
            raise ValueError(f"unknown statistic {how!r} for {metric} (fix: 'mean', 'psnr' or 'p95')")
        stat = stat[np.isfinite(stat)] if np.isfinite(stat).any() else stat
        lo, hi = np.percentile(stat, q) if np.isfinite(stat).all() and stat.size else (np.nan, np.nan)
        out[metric] = (float(lo), float(hi))
    return out
