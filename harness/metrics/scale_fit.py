"""Scale-fitted relative MSE: the error left after the best single global factor.

Separates *wrong energy* (a technique that is uniformly too dark or too bright) from *wrong shape*
(light in the wrong places): ``relmse(reference, k * test)`` minimised over one scalar ``k``.
"""
from __future__ import annotations

import numpy as np

from ._validate import MetricResult, validate_pair
from ._scale import reference_scale
from .relmse import RELMSE_EPSILON

__all__ = ["scale_fitted_relmse"]


def scale_fitted_relmse(reference: np.ndarray, test: np.ndarray, *, eps: float = RELMSE_EPSILON,
                        scale: float | None = None) -> MetricResult:
    """``min_k mean((k t - r)^2 / (r^2 + eps m^2))`` on linear radiance, with its minimiser ``k``.

    The objective is quadratic in ``k``; with weights ``w = 1 / (r^2 + eps)`` the minimiser is
    ``k = sum(w t r) / sum(w t^2)`` (``k = 1`` when the test image is black).

    Parameters
    ----------
    reference, test : numpy.ndarray
        Linear HDR radiance, float, (H, W) or (H, W, C) with C in {1, 3}, non-negative.
    eps : float, keyword-only
        Stabiliser: ``eps m^2`` is added to ``r^2``, ``m`` the reference's mean (or ``scale``), exactly
        as in :func:`~harness.metrics.relmse.relmse`, so ``k = 1`` reproduces relMSE.
    scale : float, optional, keyword-only
        As in :func:`~harness.metrics.relmse.relmse`.

    Returns
    -------
    MetricResult
        ``value``: dimensionless, range [0, relmse(reference, test)], **lower is better**, 0 when
        the test image is the reference times a constant.  ``stats['scale']``: the factor ``k``
        (dimensionless, > 0; > 1 means the test image is too dark).  ``map``: per-pixel ratio of
        the scaled image, averaged over channels.

    References
    ----------
    .. [1] Least squares with weights; relMSE as in F. Rousselle, C. Knaus, M. Zwicker, "Adaptive
       sampling and reconstruction using greedy error minimization", ACM TOG 30(6), 2011.
    """
    if not eps > 0:
        raise ValueError(f"eps must be > 0, got {eps} (fix: use RELMSE_EPSILON = {RELMSE_EPSILON})")
    ref, tst = validate_pair(reference, test, kind="linear")
    r = ref.astype(np.float64)
    t = tst.astype(np.float64)
    m, _fallback = reference_scale(r, scale)  # the same scale-free epsilon as relmse()
    eps_abs = float(eps) * m * m
    w = 1.0 / (r * r + eps_abs)
    den = float((w * t * t).sum())
    k = float((w * t * r).sum()) / den if den > 0 else 1.0
    ratio = (k * t - r) ** 2 * w
    pix = ratio if ratio.ndim == 2 else ratio.mean(axis=2)
    return MetricResult(value=float(ratio.mean()), params={"eps": float(eps), "scale": m, "eps_abs": eps_abs},
                        map=pix, stats={"scale": k})
