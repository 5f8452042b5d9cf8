"""Relative mean squared error of linear HDR images, free of the radiance scale."""
from __future__ import annotations

import numpy as np

from ._scale import reference_scale
from ._validate import MetricResult, validate_pair

__all__ = ["relmse", "RELMSE_EPSILON"]

#: Relative stabiliser: ``RELMSE_EPSILON * m**2`` is added to ``reference**2`` in the
#: denominator, ``m`` being the reference's mean radiance (all pixels and channels): pixels
#: brighter than the image's mean are judged by their relative error, darker ones as if they
#: had the mean's brightness.  Relative to ``m`` so that scaling both images by any k > 0 leaves
#: the score unchanged (an absolute 0.01 made scene exposures incomparable).  1.0, not the 0.01
#: of the literature's absolute form: with 0.01 m² single fireflies in dark reference pixels
#: dominate, and the error of 2..16-spp Mitsuba renders fell 11.6x (Cornell 32², theory 6.6x)
#: and 5.3x (64²); with 1.0 7.4x and 6.1x (docs/NOISE_FLOORS.md).  On Cornell (m ≈ 0.1) the
#: old absolute 0.01 was about 1.0 m², so Cornell's numbers barely move.
RELMSE_EPSILON = 1.0


def relmse(reference: np.ndarray, test: np.ndarray, *, eps: float = RELMSE_EPSILON,
           scale: float | None = None) -> MetricResult:
    """Relative MSE ``mean((t - r)^2 / (r^2 + eps m^2))`` on linear radiance.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Linear HDR radiance, float, (H, W) or (H, W, C) with C in {1, 3},
        non-negative (see :func:`~harness.metrics._validate.validate_pair`).
    eps : float, keyword-only
        Relative stabiliser (dimensionless, > 0).
    scale : float, optional, keyword-only
        ``m`` in radiance units; default the mean of ``reference`` over all
        pixels and channels (1.0 for an all-black reference, flagged in
        ``params['scale_fallback']``).  ``scale=1`` gives the absolute-epsilon
        form ``r^2 + eps`` of Rousselle et al. (with ``eps=0.01``), which depends on exposure.

    Returns
    -------
    MetricResult
        ``value``: dimensionless, range [0, inf), **lower is better**, 0 for
        identical images, invariant to scaling both images by one factor.
        Convention: the ratio is formed per pixel and per channel, then
        averaged over all pixels and channels.  ``map``: the per-pixel ratio
        averaged over channels.  ``params``: ``eps``, ``scale`` (m) and
        ``eps_abs`` (``eps m^2``, radiance^2).

    References
    ----------
    .. [1] F. Rousselle, C. Knaus, M. Zwicker, "Adaptive sampling and
       reconstruction using greedy error minimization", ACM TOG 30(6), 2011.
    """
    if not eps > 0:
        raise ValueError(f"eps must be > 0, got {eps} (fix: use RELMSE_EPSILON = {RELMSE_EPSILON})")
    ref, tst = validate_pair(reference, test, kind="linear")
    r = ref.astype(np.float64)
    m, fallback = reference_scale(r, scale)
    eps_abs = float(eps) * m * m
    ratio = (tst.astype(np.float64) - r) ** 2 / (r * r + eps_abs)
    pix = ratio if ratio.ndim == 2 else ratio.mean(axis=2)
    return MetricResult(value=float(ratio.mean()),
                        params={"eps": float(eps), "scale": m, "eps_abs": eps_abs, "scale_fallback": fallback},
                        map=pix, stats={})
