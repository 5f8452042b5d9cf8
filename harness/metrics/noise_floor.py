"""Noise floor of a Monte Carlo reference from its two independent halves.

A reference ``R`` rendered with N samples per pixel can be split into two
independent half renders ``A`` and ``B`` (N/2 spp each) with ``R = (A + B) / 2``.
A perfect technique (the noise-free image ``G``) would still score
``metric(R, G)`` against ``R``, not the ideal value, because ``R`` is noisy:
no score better than that is meaningful.

Which pair estimates it
-----------------------
Let ``σ²`` be the per-pixel variance of ``R``; each half has variance ``2σ²``.

* ``metric(A, B)`` (half against half) sees a difference of variance
  ``4σ²``: the floor of a *half-spp* reference compared with another half.
  For MSE it is 4x too large (PSNR 6.02 dB too low); for mean absolute
  errors 2x too large.  We do **not** use it.
* ``metric(R, A)``: ``A - R = (A - B) / 2`` has variance ``(2σ² + 2σ²)/4 = σ²``,
  exactly the variance of ``G - R``, and the reference argument is the full
  reference ``R`` as in the real comparison (so relMSE's ``r² + eps`` and
  the tone curve see the same image).  Hence ``E[MSE(R, A)] = E[MSE(R, G)]``
  with no correction factor, for Gaussian noise ``E|A - R| = E|G - R|``
  (both differences are N(0, σ²)), and the same estimate serves every metric.

Second-order biases:

* relMSE divides by ``R² + eps``, which is correlated with ``R - G`` but not
  with ``A - R`` (for Gaussian noise ``A - B`` and ``A + B`` are independent),
  so its floor is low by a factor of about ``1 - 6 s²``, ``s`` being the
  per-pixel relative noise of ``R`` (6 % at s = 0.1, 1.5 % at s = 0.05):
  a Taylor expansion of ``1 / ((G + n)² + eps)`` to second order in ``n``.
* The test argument ``A`` carries noise of variance ``2σ²`` whereas ``G``
  has none, which makes structure-based metrics (SSIM, FLIP, ΔE00) of the
  floor slightly *worse* than the true floor; the floor is thus conservative
  for them (a technique reaching it is certainly noise-limited).

We use half ``A`` only: ``A - R = -(B - R)``, so ``B`` gives the same MSE and
nearly the same value for the other metrics, at twice the cost.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ._validate import MetricResult

__all__ = ["noise_floor_pair", "noise_floor"]


def noise_floor_pair(half_a: np.ndarray, half_b: np.ndarray, *,
                     weights: tuple[float, float] = (0.5, 0.5)) -> tuple[np.ndarray, np.ndarray]:
    """The (reference, test) pair whose score is the noise floor: ``(w_a A + w_b B, A)``.

    Parameters
    ----------
    half_a, half_b : numpy.ndarray
        Two independent half-spp renders of the reference, linear float of equal shape.
    weights : (float, float), keyword-only
        Weights of the halves in the full reference, summing to 1: their spp
        divided by the total spp (``(0.5, 0.5)`` for even spp; for odd spp the
        halves have ``ceil(spp/2)`` and ``floor(spp/2)`` samples and the
        floor's variance is off by the factor ``floor/ceil``, negligible from
        ~16 spp on).

    Returns
    -------
    reference, test : numpy.ndarray
        The full reference ``w_a A + w_b B`` and ``A``, with the dtype of ``half_a``.
    """
    wa, wb = (float(w) for w in weights)
    if not (wa > 0 and wb > 0 and abs(wa + wb - 1.0) < 1e-9):
        raise ValueError(f"weights must be two positive numbers summing to 1, got {weights} "
                         f"(fix: pass (spp_a / spp, spp_b / spp))")
    a = np.asarray(half_a)
    b = np.asarray(half_b)
    if a.shape != b.shape:
        raise ValueError(f"reference halves differ in shape: {a.shape} vs {b.shape} "
                         f"(fix: render both halves at the reference's size)")
    if not (np.issubdtype(a.dtype, np.floating) and np.issubdtype(b.dtype, np.floating)):
        raise ValueError(f"reference halves must be float images, got {a.dtype} and {b.dtype}")
    mean = (wa * a.astype(np.float64) + wb * b.astype(np.float64)).astype(a.dtype)
    return mean, a


def noise_floor(metric: Callable[..., MetricResult], half_a: np.ndarray, half_b: np.ndarray,
                *, weights: tuple[float, float] = (0.5, 0.5),
                transform: Callable[[np.ndarray], np.ndarray] | None = None, **kwargs) -> MetricResult:
    """Score ``metric`` on the noise-floor pair of a reference's halves.

    Parameters
    ----------
    metric : callable
        One of this package's metrics, ``metric(reference, test, **kwargs)``.
    half_a, half_b : numpy.ndarray
        The reference's two independent halves (linear radiance).
    weights : (float, float), keyword-only
        Weights of the halves in the full reference (see :func:`noise_floor_pair`).
    transform : callable, optional, keyword-only
        Applied to both images before the metric, e.g. the tone map for LDR metrics.
    **kwargs
        Passed to ``metric``.

    Returns
    -------
    MetricResult
        The metric's result, with ``params['noise_floor'] = "metric(w_a A + w_b B, A)"``.
    """
    ref, tst = noise_floor_pair(half_a, half_b, weights=weights)
    if transform is not None:
        ref, tst = transform(ref), transform(tst)
    res = metric(ref, tst, **kwargs)
    return MetricResult(value=res.value, params={**res.params, "noise_floor": "metric(w_a A + w_b B, A)"},
                        map=res.map, stats=res.stats)
