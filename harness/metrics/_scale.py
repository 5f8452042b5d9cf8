"""The reference's own radiance scale, shared by the scale-free relative errors."""
from __future__ import annotations

import numpy as np

__all__ = ["reference_scale"]


def reference_scale(reference: np.ndarray, scale: float | None = None) -> tuple[float, bool]:
    """Mean of ``reference`` over all pixels and channels (radiance units), or ``scale`` if given.

    Parameters
    ----------
    reference : numpy.ndarray
        Validated linear radiance, non-negative.
    scale : float, optional
        Use this scale instead (> 0); e.g. ``1.0`` gives the older absolute-epsilon form.

    Returns
    -------
    (scale, fallback) : (float, bool)
        ``fallback`` is True when the reference is all black (mean 0) and 1.0 was used.
    """
    if scale is not None:
        s = float(scale)
        if not (np.isfinite(s) and s > 0):
            raise ValueError(f"scale must be a positive finite number, got {scale!r} "
                             f"(fix: leave it None for the reference's mean)")
        return s, False
    m = float(np.mean(reference, dtype=np.float64))
    if not m > 0:
        return 1.0, True
    return m, False
