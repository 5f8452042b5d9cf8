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

Second-order biases, measured against converged references in
``docs/NOISE_FLOORS.md`` (``bench/floor_validation.py``):

* relMSE divides by ``R² + eps m²``, which is correlated with ``R - G`` but not
  with ``A - R`` (for Gaussian noise ``A - B`` and ``A + B`` are independent),
  so its floor is low by a factor of about ``1 - 6 s²``, ``s`` being the
  per-pixel relative noise of ``R``: a Taylor expansion of ``1 / ((G + n)² + eps)``.
* For SSIM ``metric(R, A)`` is far too *optimistic* (too high): ``R`` and ``A``
  share half their noise, which SSIM reads as matching structure (Cornell 64x64, 64 spp,
  Wang SSIM: 0.89 against 0.82 for a converged image).  :func:`ssim_noise_floor` is the
  estimator used instead: it subtracts the local noise variance measured from the
  halves from the reference's local variance (the expected SSIM of ``R`` against
  the noise-free image, to first order).
* MARE, FLIP and ΔE00 are not MSE-like: Monte Carlo noise is skewed at low spp,
  ``A - R`` is symmetric, and the metrics' nonlinearities (absolute value,
  perceptual thresholds) do not commute with the noise.  Whether ``metric(R, A)``
  is within tolerance of the truth is measured per metric in ``docs/NOISE_FLOORS.md``;
  the comparison reports NaN for those that are not (:mod:`harness.floors`).

The floor is the score a perfect technique would get against this reference:
a technique can score at, and by chance slightly beyond, its floor.

We use half ``A`` only: ``A - R = -(B - R)``, so ``B`` gives the same MSE and
nearly the same value for the other metrics, at twice the cost.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ._validate import MetricResult, validate_pair
from .ssim import ssim_window

__all__ = ["noise_floor_pair", "noise_floor", "ssim_noise_floor", "relmse_floor_hi", "psnr_floor_hi"]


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


def ssim_noise_floor(half_a: np.ndarray, half_b: np.ndarray, *, weights: tuple[float, float] = (0.5, 0.5),
                     transform: Callable[[np.ndarray], np.ndarray] | None = None, data_range: float = 1.0,
                     window: str = "gaussian") -> MetricResult:
    """Noise-corrected SSIM floor: the expected SSIM of the reference against the noise-free image.

    Parameters
    ----------
    half_a, half_b : numpy.ndarray
        The reference's two independent halves (linear radiance, (H, W, C)).
    weights : (float, float), keyword-only
        Weights of the halves in the full reference (see :func:`noise_floor_pair`).
    transform : callable, optional, keyword-only
        The tone map applied before SSIM (the same as for the real comparison).
    data_range : float, keyword-only
        As :func:`harness.metrics.ssim`.
    window : {"gaussian", "uniform"}, keyword-only
        As :func:`harness.metrics.ssim`.

    Returns
    -------
    MetricResult
        ``value``: estimated SSIM floor in [-1, 1]; ``map``: its per-pixel map;
        ``params``: the SSIM parameters and ``noise_floor``, the estimator's name.

    Notes
    -----
    With ``x = T(R)`` the tone-mapped reference, ``v`` the local (windowed) mean
    of the per-pixel noise variance of ``x``, estimated as ``w_a w_b (T(A) - T(B))²``
    (the linearised variance of ``w_a A + w_b B``), ``W2 = sum(w_i²)`` of the
    window weights and ``k`` the covariance normalisation, the noise-free image
    ``y`` has, in expectation, ``var_y = cov_xy = var_x - k v (1 - W2)`` and
    ``mu_y² = mu_x² - W2 v``; the map is SSIM's formula with these moments.
    """
    kw = ssim_window(window)
    ref, tst = noise_floor_pair(half_a, half_b, weights=weights)
    a = np.asarray(half_a)
    b = np.asarray(half_b)
    if transform is not None:
        ref, a, b = transform(ref), transform(a), transform(b)
    ref, a = validate_pair(ref, a, kind="ldr", min_size=kw["win_size"])
    _, b = validate_pair(ref, b, kind="ldr", min_size=kw["win_size"])
    from scipy import ndimage

    x = ref.astype(np.float64)
    wa, wb = (float(w) for w in weights)
    noise = wa * wb * (a.astype(np.float64) - b.astype(np.float64)) ** 2
    if x.ndim == 2:
        x, noise = x[..., None], noise[..., None]
    size = kw["win_size"]
    if kw["gaussian_weights"]:
        def filt(img):
            return ndimage.gaussian_filter(img, sigma=kw["sigma"], truncate=3.5, mode="reflect")
        delta = np.zeros((size, size))
        delta[size // 2, size // 2] = 1.0
        w2 = float((filt(delta) ** 2).sum())
        k = 1.0
    else:
        def filt(img):
            return ndimage.uniform_filter(img, size=size)
        npx = size * size
        w2 = 1.0 / npx
        k = npx / (npx - 1)
    c1 = (kw["K1"] * data_range) ** 2
    c2 = (kw["K2"] * data_range) ** 2
    maps = []
    for ch in range(x.shape[2]):
        xc, nc = x[..., ch], noise[..., ch]
        mu = filt(xc)
        var_x = k * (filt(xc * xc) - mu * mu)
        v = filt(nc)
        var_y = np.maximum(var_x - k * v * (1.0 - w2), 0.0)
        mu_y2 = np.maximum(mu * mu - w2 * v, 0.0)
        lum = (2.0 * mu_y2 + c1) / (mu * mu + mu_y2 + c1)
        cs = (2.0 * var_y + c2) / (var_x + var_y + c2)
        maps.append(lum * cs)
    full = np.mean(maps, axis=0)
    pad = (size - 1) // 2
    value = float(full[pad:full.shape[0] - pad, pad:full.shape[1] - pad].mean())
    params = {**kw, "data_range": float(data_range), "window": window, "crop": pad,
              "noise_floor": "noise-corrected SSIM of the reference halves"}
    return MetricResult(value=value, params=params, map=full, stats={})


def relmse_floor_hi(reference: np.ndarray, hi_a: np.ndarray, hi_b: np.ndarray, *,
                    weights: tuple[float, float] = (0.5, 0.5), eps: float | None = None) -> MetricResult:
    """relMSE floor from a higher-spp reference ``H = w_a H_A + w_b H_B`` of independent seed.

    ``relMSE(R, H) - mean(w_a w_b (H_A - H_B)² / (R² + eps m²))``: ``H - G`` is independent of ``R``
    with zero mean, so ``E[relMSE(R, H)] = E[relMSE(R, G)] + E[var_H / (R² + eps m²)]`` and the
    second term is estimated without bias from ``H``'s halves.  Unlike ``relMSE(R, A)`` it does
    not depend on the noise of ``R`` being Gaussian.

    Parameters
    ----------
    reference : numpy.ndarray
        The reference ``R`` (linear radiance).
    hi_a, hi_b : numpy.ndarray
        The halves of the higher-spp reference ``H`` (any spp; more is less noisy).
    weights : (float, float), keyword-only
        Weights of ``H``'s halves.
    eps : float, optional, keyword-only
        As :func:`harness.metrics.relmse` (default its :data:`RELMSE_EPSILON`).

    Returns
    -------
    MetricResult
        ``value`` the floor (dimensionless, lower is better), ``params`` with ``noise_floor``.
    """
    from .relmse import RELMSE_EPSILON, relmse

    e = RELMSE_EPSILON if eps is None else float(eps)
    hr, _ = noise_floor_pair(hi_a, hi_b, weights=weights)
    res = relmse(reference, hr, eps=e)
    wa, wb = (float(w) for w in weights)
    r = np.asarray(reference, dtype=np.float64)
    var_h = wa * wb * (np.asarray(hi_a, dtype=np.float64) - np.asarray(hi_b, dtype=np.float64)) ** 2
    corr = float((var_h / (r * r + res.params["eps_abs"])).mean())
    return MetricResult(value=res.value - corr, params={**res.params, "noise_floor": "relMSE(R, H) - var_H term"},
                        map=None, stats={"uncorrected": res.value, "correction": corr})


def psnr_floor_hi(reference: np.ndarray, hi_a: np.ndarray, hi_b: np.ndarray, *,
                  weights: tuple[float, float] = (0.5, 0.5),
                  transform: Callable[[np.ndarray], np.ndarray] | None = None, data_range: float = 1.0) -> MetricResult:
    """PSNR floor from a higher-spp reference ``H``: the MSE of ``(T(R), T(H))`` less ``H``'s own noise.

    ``MSE(T(R), T(H)) - mean(w_a w_b (T(H_A) - T(H_B))²)`` (``T`` the tone map), then
    ``10 log10(data_range² / MSE)``; as :func:`relmse_floor_hi`, unbiased whatever the noise
    distribution of ``R``, up to the linearisation of ``T`` on ``H``'s (small) noise.

    Returns
    -------
    MetricResult
        ``value``: the PSNR floor (dB, higher is better).
    """
    hr, _ = noise_floor_pair(hi_a, hi_b, weights=weights)
    r, a, b = reference, np.asarray(hi_a), np.asarray(hi_b)
    if transform is not None:
        r, hr, a, b = transform(r), transform(hr), transform(a), transform(b)
    wa, wb = (float(w) for w in weights)
    r64 = np.asarray(r, dtype=np.float64)
    mse = float(((r64 - np.asarray(hr, dtype=np.float64)) ** 2).mean())
    corr = float((wa * wb * (np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)) ** 2).mean())
    m = mse - corr
    value = float(10.0 * np.log10(data_range ** 2 / m)) if m > 0 else float("inf")
    return MetricResult(value=value, params={"data_range": float(data_range), "noise_floor": "PSNR of MSE(R, H) - var_H"},
                        map=None, stats={"mse": m, "correction": corr})
