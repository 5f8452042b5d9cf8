"""Leaked light: a technique's light where the truth is zero, relative to its own lit-region light."""
from __future__ import annotations

import numpy as np

from .interval import REGION_BOOTSTRAP_SAMPLES, REGION_TILE_PX, RatioEstimate, bootstrap_ratio, tile_sums

__all__ = ["leaked_light"]

_Y = np.array([0.2126, 0.7152, 0.0722])


def _luminance(image: np.ndarray) -> np.ndarray:
    a = np.asarray(image, dtype=np.float64)
    if a.ndim == 3 and a.shape[2] == 3:
        return a @ _Y
    if a.ndim == 2:
        return a
    raise ValueError(f"expected an (H, W) or (H, W, 3) image, got shape {a.shape}")


def _check_masks(y: np.ndarray, *masks: np.ndarray) -> list[np.ndarray]:
    out = []
    for m in masks:
        m = np.asarray(m, dtype=bool)
        if m.shape != y.shape:
            raise ValueError(f"region mask shape {m.shape} does not match the image's {y.shape}")
        if not m.any():
            raise ValueError("a region mask selects no pixel")
        out.append(m)
    return out


def leaked_light(image: np.ndarray, zero: np.ndarray, lit: np.ndarray, *, tile: int = REGION_TILE_PX,
                 n_boot: int = REGION_BOOTSTRAP_SAMPLES, seed: int = 0) -> RatioEstimate:
    """Mean luminance in the zero region divided by the mean luminance in the lit region.

    Parameters
    ----------
    image : numpy.ndarray
        A technique's (or the reference's) linear **indirect** radiance, (H, W, 3) or (H, W).
    zero, lit : numpy.ndarray
        Boolean (H, W) masks: where the true light is zero because of occlusion alone, and a region
        with true light > 0 to normalise by (see :func:`scenes.leak.region_masks`).
    tile : int, keyword-only
        Bootstrap tile side in pixels.
    n_boot : int, keyword-only
        Bootstrap resamples (>= 1).
    seed : int, keyword-only
        Seed of the resampling (``numpy.random.default_rng``).

    Returns
    -------
    RatioEstimate
        ``value`` dimensionless, range [0, inf), **lower is better**, 0 for a technique that puts no
        light in the zero region (the truth), NaN when the lit region is dark.  ``low``/``high``: 95 %
        percentile interval of the same ratio over tiles resampled with replacement.

    Notes
    -----
    Normalising by the technique's *own* lit-region light makes the figure independent of its
    overall brightness: a technique that is 2x too dark everywhere does not "leak half as much".
    """
    if tile < 1 or n_boot < 1:
        raise ValueError(f"tile and n_boot must be >= 1, got {tile} and {n_boot}")
    y = _luminance(image)
    zero, lit = _check_masks(y, zero, lit)
    if np.any(zero & lit):
        raise ValueError("the zero and lit regions overlap")
    zs, zc = tile_sums(y, zero, tile)
    ls, lc = tile_sums(y, lit, tile)
    return bootstrap_ratio(zs, zc, ls, lc, n_boot=n_boot, seed=seed)
