"""Signed luminance error map: where the technique is too bright or too dark."""
from __future__ import annotations

import numpy as np

from .colormaps import MapResult, apply_colormap, luminance

__all__ = ["signed_error_map", "SIGNED_ERROR_PERCENTILE", "SIGNED_ERROR_CMAP", "SIGNED_ERROR_DEADBAND"]

#: The symmetric colour range is ±(this percentile of |error|), so a few
#: outliers (fireflies of the reference) do not wash out the rest.
SIGNED_ERROR_PERCENTILE = 99.0

#: Diverging colormap: blue = test too dark, white = 0, red = test too bright.
SIGNED_ERROR_CMAP = "RdBu_r"

#: Errors within this fraction of the colour range count as "equal" in the
#: ``frac_brighter`` / ``frac_darker`` summary (they are drawn near-white, too).
SIGNED_ERROR_DEADBAND = 0.01

#: Range used when the error is zero everywhere (the colour bar needs vmax > vmin).
_EMPTY_RANGE = 1e-6


def signed_error_map(reference: np.ndarray, test: np.ndarray, *, exposure: float = 1.0,
                     vmax: float | None = None,
                     percentile: float = SIGNED_ERROR_PERCENTILE) -> MapResult:
    """``exposure * (Y(test) - Y(reference))`` on linear luminance, diverging colours.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Linear radiance (H, W, 3) (or (H, W) luminance), validated by the caller.
    exposure : float, keyword-only
        Scale applied to the error so its units are display-linear (1 = white).
    vmax : float, optional, keyword-only
        Half-width of the symmetric colour range; by default the
        ``percentile``-th percentile of ``|error|``.
    percentile : float, keyword-only
        Percentile used when ``vmax`` is None, in (0, 100].

    Returns
    -------
    MapResult
        ``values``: signed error (display-linear units).  ``summary``:
        ``bias`` (mean signed error), ``bias_rel`` (sum of the error / sum of
        the reference luminance: relative energy too much (+) or too little
        (−)), ``mean_abs``, ``frac_brighter`` (fraction of pixels where the
        test is brighter than the reference by more than
        ``SIGNED_ERROR_DEADBAND`` of the range; ``frac_darker`` likewise) and
        the legend range ``vmax``.  ``legend``: ``vmin = -vmax``, ``vmax``.
    """
    yr = luminance(reference) * float(exposure)
    yt = luminance(test) * float(exposure)
    err = yt - yr
    absmax = np.abs(err)
    if vmax is None:
        if not 0.0 < percentile <= 100.0:
            raise ValueError(f"percentile must be in (0, 100], got {percentile}")
        vmax = float(np.percentile(absmax, percentile))
    vmax = max(float(vmax), _EMPTY_RANGE)
    total_ref = float(yr.sum())
    summary = {
        "bias": float(err.mean()),
        "bias_rel": float(err.sum() / total_ref) if total_ref > 0 else float("nan"),
        "mean_abs": float(absmax.mean()),
        "frac_brighter": float((err > SIGNED_ERROR_DEADBAND * vmax).mean()),
        "frac_darker": float((err < -SIGNED_ERROR_DEADBAND * vmax).mean()),
        "vmax": vmax,
    }
    return MapResult(
        values=err,
        rgb=apply_colormap(err, cmap=SIGNED_ERROR_CMAP, vmin=-vmax, vmax=vmax),
        summary=summary,
        description=(f"red: technique brighter than the reference, blue: darker, white: equal; "
                     f"luminance x exposure, colour range ±{vmax:.3g} (the {percentile:g}th "
                     f"percentile of |error|)"),
        legend={"cmap": SIGNED_ERROR_CMAP, "vmin": -vmax, "vmax": vmax,
                "label": "exposure x (Y_test - Y_reference), display-linear"},
    )
