"""Relative mean squared error of linear HDR images."""
from __future__ import annotations

import numpy as np

from ._validate import MetricResult, validate_pair

__all__ = ["relmse", "RELMSE_EPSILON"]

#: Added to ``reference^2`` in the denominator (radiance^2 units), so that
#: black reference pixels do not dominate; 0.01 is the value customary in the
#: rendering literature (e.g. Rousselle et al. 2011, Vogels et al. 2018).
RELMSE_EPSILON = 0.01


def relmse(reference: np.ndarray, test: np.ndarray, *, eps: float = RELMSE_EPSILON) -> MetricResult:
    """Relative MSE ``mean((t - r)^2 / (r^2 + eps))`` on linear radiance.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Linear HDR radiance, float, (H, W) or (H, W, C) with C in {1, 3},
        non-negative (see :func:`~harness.metrics._validate.validate_pair`).
    eps : float, keyword-only
        Stabiliser added to ``r^2``.

    Returns
    -------
    MetricResult
        ``value``: dimensionless, range [0, inf), **lower is better**, 0 for
        identical images.  Convention: the ratio is formed per pixel and per
        channel, then averaged over all pixels and channels.  ``map``: the
        per-pixel ratio averaged over channels.

    References
    ----------
    .. [1] F. Rousselle, C. Knaus, M. Zwicker, "Adaptive sampling and
       reconstruction using greedy error minimization", ACM TOG 30(6), 2011.
    """
    if not eps > 0:
        raise ValueError(f"eps must be > 0, got {eps} (fix: use RELMSE_EPSILON = {RELMSE_EPSILON})")
    ref, tst = validate_pair(reference, test, kind="linear")
    r = ref.astype(np.float64)
    ratio = (tst.astype(np.float64) - r) ** 2 / (r * r + eps)
    pix = ratio if ratio.ndim == 2 else ratio.mean(axis=2)
    return MetricResult(value=float(ratio.mean()), params={"eps": float(eps)}, map=pix, stats={})
