"""Light-leak map: indirect light a technique puts where the reference has none.

Voxel and shadow-map techniques leak light through thin walls and into
occluded corners.  Such pixels are dark in the path-traced reference's
*indirect* image but lit in the technique's.
"""
from __future__ import annotations

import numpy as np

from .colormaps import MapResult, apply_colormap, luminance

__all__ = ["leak_map", "LEAK_DARK_RELATIVE", "LEAK_LIT_RELATIVE", "LEAK_REFERENCE_BLUR_PX"]

#: A reference pixel is "dark" when its (blurred) indirect luminance is below
#: this fraction of the reference image's mean indirect luminance.  2 % is
#: below the indirect light of any directly-visible surface in our scenes'
#: references and above their Monte Carlo noise in truly unlit regions.
LEAK_DARK_RELATIVE = 0.02

#: A dark pixel "leaks" when the technique's indirect luminance exceeds this
#: fraction of the reference's mean indirect luminance: 5x the dark threshold,
#: so a technique is not flagged for the reference's own residual noise.
LEAK_LIT_RELATIVE = 0.10

#: Radius (pixels) of the box filter applied to the reference luminance before
#: thresholding: a 3x3 mean, so a single noisy low-spp pixel in a lit region
#: is not taken for an unlit one.
LEAK_REFERENCE_BLUR_PX = 1

#: Scale floor (radiance units) used when the reference has no indirect light
#: at all, so the thresholds stay positive.
_MIN_MEAN = 1e-12

#: Colour of dark reference pixels that do not leak (so the dark region is visible).
_DARK_GREY = 48

#: Fraction of the magma colormap skipped at its dark end for leaking pixels.
_LEAK_CMAP_START = 0.25


def leak_map(reference_indirect: np.ndarray, test_indirect: np.ndarray, *,
             dark_relative: float = LEAK_DARK_RELATIVE, lit_relative: float = LEAK_LIT_RELATIVE,
             blur_px: int = LEAK_REFERENCE_BLUR_PX) -> MapResult:
    """Find pixels dark in the reference's indirect light but lit in the technique's.

    Parameters
    ----------
    reference_indirect, test_indirect : numpy.ndarray
        Linear indirect radiance (H, W, 3) (or (H, W) luminance), validated by the caller.
    dark_relative : float, keyword-only
        Dark threshold as a fraction of the reference's mean indirect luminance.
    lit_relative : float, keyword-only
        Leak threshold as a fraction of the same mean; must exceed ``dark_relative``.
    blur_px : int, keyword-only
        Box-filter radius applied to the reference luminance before thresholding (0: none).

    Returns
    -------
    MapResult
        ``values``: leaked luminance ``max(Y_test - Y_ref, 0)`` on leaking
        pixels, 0 elsewhere (radiance units).  ``summary``: ``leak_fraction`` (leaking
        / dark pixels, in [0, 1], lower is better, NaN when the reference has
        no dark pixel), ``leak_mean`` (mean leaked luminance over the *leaking*
        pixels: how bright the leak is, radiance units, lower is better, 0
        when nothing leaks), ``leak_mean_dark`` (mean leaked luminance over
        all dark pixels = ``leak_fraction * leak_mean``), ``leak_mean_relative``
        (``leak_mean`` / the reference's mean indirect luminance over its
        non-dark pixels: the leak's brightness relative to the real indirect
        light, NaN when the reference has no lit pixel), ``dark_fraction``
        (dark / all pixels) and the thresholds in radiance units.
    """
    if not 0.0 < dark_relative < lit_relative:
        raise ValueError(f"need 0 < dark_relative < lit_relative, got {dark_relative} and {lit_relative}")
    if blur_px < 0:
        raise ValueError(f"blur_px must be >= 0, got {blur_px}")
    yr = luminance(reference_indirect)
    yt = luminance(test_indirect)
    if yr.shape != yt.shape:
        raise ValueError(f"reference and test indirect images differ in shape: {yr.shape} vs {yt.shape}")
    if blur_px > 0:
        from scipy.ndimage import uniform_filter

        yr_s = uniform_filter(yr, size=2 * blur_px + 1, mode="nearest")
    else:
        yr_s = yr
    mean_ref = float(yr.mean())
    scale = max(mean_ref, _MIN_MEAN)
    dark_t = dark_relative * scale
    lit_t = lit_relative * scale
    dark = yr_s < dark_t
    leaking = dark & (yt > lit_t)
    leaked = np.where(leaking, np.maximum(yt - yr, 0.0), 0.0)
    n_dark = int(dark.sum())
    leak_fraction = float(leaking.sum() / n_dark) if n_dark else float("nan")
    n_leak = int(leaking.sum())
    leak_mean = float(leaked[leaking].mean()) if n_leak else 0.0
    leak_mean_dark = float(leaked[dark].mean()) if n_dark else float("nan")
    lit_mean = float(yr[~dark].mean()) if n_dark < yr.size else float("nan")
    vmax = float(leaked.max()) if leaking.any() else lit_t
    vmax = max(vmax, lit_t, _MIN_MEAN)
    # Leaking pixels use the upper part of magma (from _LEAK_CMAP_START) so even a weak
    # leak stands out from the black/grey background.
    lo = -vmax * _LEAK_CMAP_START / (1.0 - _LEAK_CMAP_START)
    rgb = apply_colormap(leaked, cmap="magma", vmin=lo, vmax=vmax)
    rgb[~leaking] = 0
    rgb[dark & ~leaking] = _DARK_GREY
    summary = {
        "leak_fraction": leak_fraction,
        "leak_mean": leak_mean,
        "leak_mean_dark": leak_mean_dark,
        "leak_mean_relative": leak_mean / lit_mean if lit_mean > 0 else float("nan"),
        "dark_fraction": n_dark / yr.size,
        "dark_threshold": dark_t,
        "lit_threshold": lit_t,
        "vmax": vmax,
    }
    return MapResult(
        values=leaked,
        rgb=rgb,
        summary=summary,
        description=(f"black: reference has indirect light (not tested); grey: reference dark "
                     f"(< {dark_relative:g} x its mean indirect) and the technique too; purple-to-yellow: "
                     f"light leaked by the technique (> {lit_relative:g} x mean), yellow = "
                     f"{vmax:.3g} radiance"),
        legend={"cmap": "magma", "vmin": 0.0, "vmax": vmax, "cmap_start": _LEAK_CMAP_START,
                "label": "leaked indirect luminance (W sr^-1 m^-2)"},
    )
