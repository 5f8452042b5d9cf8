"""The one tone-mapping function: exposure, clip, sRGB transfer curve.

Every PNG preview, every LDR metric (PSNR, SSIM, FLIP, CIEDE2000) and the
report use :func:`tonemap`, so "tone-mapped image" means the same thing
everywhere.  The GLSL twin lives in ``renderers/gl/glsl/tonemap.glsl``.
"""
from __future__ import annotations

import numpy as np

from scenes.textures import linear_to_srgb

__all__ = ["tonemap", "to_uint8"]


def tonemap(linear: np.ndarray, exposure: float = 1.0) -> np.ndarray:
    """Linear HDR radiance -> display-referred sRGB in [0, 1] (float32).

    ``out = srgb_oetf(clip(linear * exposure, 0, 1))``.  NaN maps to 0.
    """
    a = np.nan_to_num(np.asarray(linear, dtype=np.float32), nan=0.0, posinf=1.0, neginf=0.0)
    return linear_to_srgb(a * np.float32(exposure))


def to_uint8(ldr: np.ndarray) -> np.ndarray:
    """[0, 1] float -> uint8 with rounding."""
    return np.clip(np.rint(np.asarray(ldr) * 255.0), 0, 255).astype(np.uint8)
