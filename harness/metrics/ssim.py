"""Structural similarity (SSIM) of a display-referred image pair."""
from __future__ import annotations

import numpy as np

from ._validate import MetricResult, validate_pair

__all__ = ["ssim", "ssim_window", "SSIM_WINDOWS", "SSIM_WIN_SIZE", "SSIM_SIGMA", "SSIM_UNIFORM_WIN_SIZE"]

#: Window shapes: ``"gaussian"`` is Wang et al. 2004 (11x11, sigma 1.5, population
#: covariance), the convention of the rendering literature; ``"uniform"`` is scikit-image's
#: default (7x7 box, sample covariance), this project's earlier convention.
SSIM_WINDOWS = ("gaussian", "uniform")
#: Side of the Gaussian window (pixels): scikit-image's ``2 * int(3.5 * sigma + 0.5) + 1``.
SSIM_WIN_SIZE = 11
#: Standard deviation of the Gaussian window (pixels), Wang et al. 2004.
SSIM_SIGMA = 1.5
#: Side of the uniform window (pixels).
SSIM_UNIFORM_WIN_SIZE = 7


def ssim_window(window: str = "gaussian") -> dict:
    """The :func:`skimage.metrics.structural_similarity` arguments of a window shape.

    Parameters
    ----------
    window : {"gaussian", "uniform"}

    Returns
    -------
    dict
        ``win_size``, ``gaussian_weights``, ``sigma`` (gaussian only),
        ``use_sample_covariance``, ``K1``, ``K2``.
    """
    if window == "gaussian":
        return {"win_size": SSIM_WIN_SIZE, "gaussian_weights": True, "sigma": SSIM_SIGMA,
                "use_sample_covariance": False, "K1": 0.01, "K2": 0.03}
    if window == "uniform":
        return {"win_size": SSIM_UNIFORM_WIN_SIZE, "gaussian_weights": False,
                "use_sample_covariance": True, "K1": 0.01, "K2": 0.03}
    raise ValueError(f"SSIM window must be one of {SSIM_WINDOWS}, got {window!r} "
                     f"(fix: 'gaussian' for Wang et al. 2004, 'uniform' for a 7x7 box)")


def ssim(reference: np.ndarray, test: np.ndarray, *, data_range: float = 1.0,
         window: str = "gaussian") -> MetricResult:
    """Mean structural similarity index (Wang et al. 2004), with its map.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Tone-mapped ([0, 1]) float images of equal shape, (H, W) or (H, W, C),
        C in {1, 3}; at least the window's side on each side.
    data_range : float, keyword-only
        Peak-to-peak range of the data; 1.0 for tone-mapped images.
    window : {"gaussian", "uniform"}, keyword-only
        ``"gaussian"`` (default): 11x11 Gaussian, sigma 1.5, population covariance,
        as Wang et al. 2004.  ``"uniform"``: 7x7 box, sample covariance.

    Returns
    -------
    MetricResult
        ``value``: mean SSIM, range [-1, 1], **higher is better**, 1 for
        identical images.  ``map``: per-pixel SSIM (H, W) averaged over
        channels.  ``params``: the scikit-image arguments used plus ``window``
        and ``crop`` (pixels): ``value`` is the mean of ``map`` without a border
        of ``crop`` pixels, where the window leaves the image.

    Notes
    -----
    :func:`skimage.metrics.structural_similarity` with ``channel_axis=-1``
    for colour images (SSIM per channel, then averaged), constants K1 = 0.01, K2 = 0.03.

    References
    ----------
    .. [1] Z. Wang, A. C. Bovik, H. R. Sheikh, E. P. Simoncelli, "Image quality
       assessment: from error visibility to structural similarity", IEEE TIP 13(4), 2004.
    """
    kwargs = ssim_window(window)
    if not data_range > 0:
        raise ValueError(f"data_range must be > 0, got {data_range} (fix: use 1.0 for tone-mapped images)")
    ref, tst = validate_pair(reference, test, kind="ldr", min_size=kwargs["win_size"])
    from skimage.metrics import structural_similarity

    ref = ref.astype(np.float64)
    tst = tst.astype(np.float64)
    if ref.ndim == 3 and ref.shape[2] == 1:
        ref, tst = ref[..., 0], tst[..., 0]
    kwargs["data_range"] = float(data_range)
    call = dict(kwargs)
    if ref.ndim == 3:
        call["channel_axis"] = -1
    mean, full = structural_similarity(ref, tst, full=True, **call)
    pix = full if full.ndim == 2 else full.mean(axis=2)
    params = {**call, "window": window, "crop": (kwargs["win_size"] - 1) // 2}
    return MetricResult(value=float(mean), params=params, map=pix, stats={})
