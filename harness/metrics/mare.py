"""Mean absolute relative error of linear HDR images."""
from __future__ import annotations

import numpy as np

from ._validate import MetricResult, validate_pair

__all__ = ["mare", "MARE_EPSILON"]

#: Added to ``|reference|`` in the denominator (radiance units); same value as
#: :data:`~harness.metrics.relmse.RELMSE_EPSILON` so the two read alike.
MARE_EPSILON = 0.01


def mare(reference: np.ndarray, test: np.ndarray, *, eps: float = MARE_EPSILON) -> MetricResult:
    """Mean absolute relative error ``mean(|t - r| / (|r| + eps))`` on linear radiance.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Linear HDR radiance, float, (H, W) or (H, W, C) with C in {1, 3}, non-negative.
    eps : float, keyword-only
        Stabiliser added to ``|r|``.

    Returns
    -------
    MetricResult
        ``value``: dimensionless, range [0, inf), **lower is better**, 0 for
        identical images.  Per pixel and channel, averaged over all of them.
        ``map``: the per-pixel ratio averaged over channels.
    """
    if not eps > 0:
        raise ValueError(f"eps must be > 0, got {eps} (fix: use MARE_EPSILON = {MARE_EPSILON})")
    ref, tst = validate_pair(reference, test, kind="linear")
    r = ref.astype(np.float64)
    ratio = np.abs(tst.astype(np.float64) - r) / (np.abs(r) + eps)
    pix = ratio if ratio.ndim == 2 else ratio.mean(axis=2)
    return MetricResult(value=float(ratio.mean()), params={"eps": float(eps)}, map=pix, stats={})
