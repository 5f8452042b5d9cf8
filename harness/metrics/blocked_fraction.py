"""Blocked fraction: the share of occlusion-removable light that a technique's occlusion removes."""
from __future__ import annotations

import dataclasses

import numpy as np

from .interval import REGION_BOOTSTRAP_SAMPLES, REGION_TILE_PX, RatioEstimate, bootstrap_ratio, tile_sums
from .leaked_light import _check_masks, _luminance

__all__ = ["blocked_fraction"]


def blocked_fraction(with_occluder: np.ndarray, without_occluder: np.ndarray, region: np.ndarray, *,
                     tile: int = REGION_TILE_PX, n_boot: int = REGION_BOOTSTRAP_SAMPLES, seed: int = 0) -> RatioEstimate:
    """``1 - L_with / L_without``: mean luminance in ``region`` with the occluder over without it.

    Parameters
    ----------
    with_occluder, without_occluder : numpy.ndarray
        The same technique's linear **indirect** radiance of a leak scene and of its paired scene with
        the occluder removed (:func:`scenes.leak.without_occluder`), (H, W, 3) or (H, W), same view.
    region : numpy.ndarray
        Boolean (H, W) mask of the light only occlusion can remove: the leak scene's zero region
        (the occluder shadows none of it directly, so only indirect light changes there).
    tile, n_boot, seed : keyword-only
        As in :func:`harness.metrics.leaked_light`.

    Returns
    -------
    RatioEstimate
        ``value`` dimensionless, range (-inf, 1], **higher is better**: 1 = all the light the occluder
        should block is blocked (the reference's value on a leak scene), 0 = the technique's occlusion
        removes nothing (plain RSM's expectation), < 0 = it adds light.  NaN when the region is dark
        without the occluder.  ``low``/``high``: 95 % tile-bootstrap interval.
    """
    if tile < 1 or n_boot < 1:
        raise ValueError(f"tile and n_boot must be >= 1, got {tile} and {n_boot}")
    yw, yo = _luminance(with_occluder), _luminance(without_occluder)
    if yw.shape != yo.shape:
        raise ValueError(f"with/without images differ in shape: {yw.shape} vs {yo.shape}")
    (region,) = _check_masks(yw, region)
    ws, wc = tile_sums(yw, region, tile)
    os_, oc = tile_sums(yo, region, tile)
    r = bootstrap_ratio(ws, wc, os_, oc, n_boot=n_boot, seed=seed)
    # 1 - ratio is monotone decreasing: the bounds swap
    return dataclasses.replace(r, value=1.0 - r.value, low=1.0 - r.high, high=1.0 - r.low)
