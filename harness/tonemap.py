"""The one tone-mapping function: exposure, clip, sRGB transfer curve.

Every PNG preview, every LDR metric (PSNR, SSIM, FLIP, CIEDE2000) and the
report use :func:`tonemap`, so "tone-mapped image" means the same thing
everywhere.  The GLSL twin lives in ``renderers/gl/glsl/tonemap.glsl``.
"""
from __future__ import annotations

import numpy as np

from scenes.textures import linear_to_srgb

__all__ = ["tonemap", "to_uint8", "display_exposure", "DISPLAY_PERCENTILE", "DISPLAY_TARGET"]

#: Percentile of the reference's per-pixel max channel that :func:`display_exposure` maps to
#: :data:`DISPLAY_TARGET`: only the brightest 1 % of pixels may clip.
DISPLAY_PERCENTILE = 99.0

#: Linear display value (before the sRGB curve) the :data:`DISPLAY_PERCENTILE` pixel maps to;
#: 0.8 (sRGB 0.91) keeps headroom below white.  The one constant: the exposure recorded in each
#: job (``params['display_exposure']``) is the one the report's indirect previews use.
DISPLAY_TARGET = 0.8


def tonemap(linear: np.ndarray, exposure: float = 1.0) -> np.ndarray:
    """Linear HDR radiance -> display-referred sRGB in [0, 1] (float32).

    ``out = srgb_oetf(clip(linear * exposure, 0, 1))``.  NaN maps to 0.
    """
    a = np.nan_to_num(np.asarray(linear, dtype=np.float32), nan=0.0, posinf=1.0, neginf=0.0)
    return linear_to_srgb(a * np.float32(exposure))


def to_uint8(ldr: np.ndarray) -> np.ndarray:
    """[0, 1] float -> uint8 with rounding."""
    return np.clip(np.rint(np.asarray(ldr) * 255.0), 0, 255).astype(np.uint8)


def display_exposure(linear: np.ndarray, *, percentile: float = DISPLAY_PERCENTILE,
                     target: float = DISPLAY_TARGET) -> float:
    """Exposure that maps the ``percentile`` of the per-pixel max channel to ``target``.

    Parameters
    ----------
    linear : numpy.ndarray
        Linear radiance (H, W, 3).
    percentile : float, keyword-only
        In (0, 100].
    target : float, keyword-only
        Linear display value in (0, 1].

    Returns
    -------
    float
        The exposure (1/radiance units); 1.0 for an all-black image.
    """
    a = np.asarray(linear, dtype=np.float64)
    peak = a.max(axis=2) if a.ndim == 3 else a
    p = float(np.percentile(peak[np.isfinite(peak)], percentile)) if np.isfinite(peak).any() else 0.0
    return float(target / p) if p > 0 else 1.0
