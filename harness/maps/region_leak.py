"""Leak map of a leak scene: a technique's indirect light in the declared zero region.

Unlike :func:`harness.maps.leak_map` (which guesses "dark" pixels from the reference), this
map uses the scene's declared regions (:func:`scenes.leak.region_masks`): the zero region,
where the true indirect light is zero because of occlusion alone, and the lit region the
leak is normalised by.
"""
from __future__ import annotations

import numpy as np

from .colormaps import MapResult, apply_colormap, luminance

__all__ = ["region_leak_map", "REGION_LEAK_DISPLAY_MAX"]

#: Ratio to the technique's own lit-region mean shown as the top of the colour bar: a leak of
#: 50 % of the lit light is saturated yellow.
REGION_LEAK_DISPLAY_MAX = 0.5

_LIT_GREY = 64


def region_leak_map(test_indirect: np.ndarray, zero: np.ndarray, lit: np.ndarray, *,
                    vmax: float = REGION_LEAK_DISPLAY_MAX) -> MapResult:
    """Per-pixel indirect luminance in the zero region / the technique's mean in the lit region.

    Parameters
    ----------
    test_indirect : numpy.ndarray
        Linear indirect radiance (H, W, 3) or luminance (H, W).
    zero, lit : numpy.ndarray
        Boolean (H, W) region masks.
    vmax : float, keyword-only
        Ratio at the top of the colour bar (> 0).

    Returns
    -------
    MapResult
        ``values``: the ratio (dimensionless, >= 0, 0 = no leak) on zero-region pixels, 0 elsewhere.
        ``summary``: ``leaked_light`` (mean of the values over the zero region = the
        :func:`~harness.metrics.leaked_light` point value), ``leak_p95`` (95th percentile over the
        zero region), ``lit_mean`` (radiance units).
    """
    if not vmax > 0:
        raise ValueError(f"vmax must be > 0, got {vmax}")
    y = luminance(test_indirect).astype(np.float64)
    zero, lit = np.asarray(zero, bool), np.asarray(lit, bool)
    if zero.shape != y.shape or lit.shape != y.shape:
        raise ValueError(f"region masks {zero.shape}/{lit.shape} do not match the image {y.shape}")
    if not zero.any() or not lit.any():
        raise ValueError("a region mask selects no pixel")
    lit_mean = float(y[lit].mean())
    ratio = np.where(zero, y / lit_mean if lit_mean > 0 else 0.0, 0.0)
    rgb = apply_colormap(ratio, cmap="magma", vmin=0.0, vmax=vmax)
    rgb[~zero] = 0
    rgb[lit] = _LIT_GREY
    summary = {"leaked_light": float(ratio[zero].mean()), "leak_p95": float(np.percentile(ratio[zero], 95)),
               "lit_mean": lit_mean, "vmax": float(vmax)}
    return MapResult(values=ratio, rgb=rgb, summary=summary,
                     description=(f"grey: the lit region (normaliser); black-to-yellow: the zero region, the "
                                  f"technique's indirect light there / its mean in the lit region (yellow = "
                                  f"{vmax:g}; the truth is black)"),
                     legend={"cmap": "magma", "vmin": 0.0, "vmax": float(vmax),
                             "label": "leaked indirect / own lit-region mean"})
