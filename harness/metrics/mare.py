"""Mean absolute relative error of linear HDR images, free of the radiance scale."""
from __future__ import annotations

import numpy as np

from ._scale import reference_scale
from ._validate import MetricResult, validate_pair

__all__ = ["mare", "MARE_EPSILON"]

#: Relative stabiliser: ``MARE_EPSILON * m`` is added to ``|reference|``, ``m`` the
#: reference's mean radiance; same value and convention as
#: :data:`~harness.metrics.relmse.RELMSE_EPSILON` so the two read alike.
MARE_EPSILON = 1.0


def mare(reference: np.ndarray, test: np.ndarray, *, eps: float = MARE_EPSILON,
         scale: float | None = None) -> MetricResult:
    """Mean absolute relative error ``mean(|t - r| / (|r| + eps m))`` on linear radiance.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Linear HDR radiance, float, (H, W) or (H, W, C) with C in {1, 3}, non-negative.
    eps : float, keyword-only
        Relative stabiliser (dimensionless, > 0).
    scale : float, optional, keyword-only
        ``m`` (radiance units); default the reference's mean over all pixels and
        channels (see :func:`~harness.metrics.relmse.relmse`).

    Returns
    -------
    MetricResult
        ``value``: dimensionless, range [0, inf), **lower is better**, 0 for
        identical images, invariant to a common scale.  Per pixel and channel,
        averaged over all of them.  ``map``: the per-pixel ratio averaged over channels.
    """
    if not eps > 0:
        raise ValueError(f"eps must be > 0, got {eps} (fix: use MARE_EPSILON = {MARE_EPSILON})")
    ref, tst = validate_pair(reference, test, kind="linear")
    r = ref.astype(np.float64)
    m, fallback = reference_scale(r, scale)
    eps_abs = float(eps) * m
    ratio = np.abs(tst.astype(np.float64) - r) / (np.abs(r) + eps_abs)
    pix = ratio if ratio.ndim == 2 else ratio.mean(axis=2)
    return MetricResult(value=float(ratio.mean()),
                        params={"eps": float(eps), "scale": m, "eps_abs": eps_abs, "scale_fallback": fallback},
                        map=pix, stats={})
