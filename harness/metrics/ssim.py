"""Structural similarity (SSIM) of a display-referred image pair."""
from __future__ import annotations

import numpy as np

from ._validate import MetricResult, validate_pair

__all__ = ["ssim", "SSIM_WIN_SIZE"]

#: Side of the square sliding window in pixels: scikit-image's default (7),
#: the uniform-window variant of Wang et al. 2004.
SSIM_WIN_SIZE = 7


def ssim(reference: np.ndarray, test: np.ndarray, *, data_range: float = 1.0,
         win_size: int = SSIM_WIN_SIZE) -> MetricResult:
    """Mean structural similarity index (Wang et al. 2004), with its map.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Tone-mapped ([0, 1]) float images of equal shape, (H, W) or (H, W, C),
        C in {1, 3}; at least ``win_size`` pixels on each side.
    data_range : float, keyword-only
        Peak-to-peak range of the data; 1.0 for tone-mapped images.
    win_size : int, keyword-only
        Odd side of the uniform sliding window in pixels.

    Returns
    -------
    MetricResult
        ``value``: mean SSIM, range [-1, 1], **higher is better**, 1 for
        identical images.  ``map``: per-pixel SSIM (H, W) averaged over
        channels.  ``params``: the scikit-image arguments used.

    Notes
    -----
    :func:`skimage.metrics.structural_similarity` with ``channel_axis=-1``
    for colour images (SSIM per channel, then averaged) and the default
    constants K1 = 0.01, K2 = 0.03, uniform window, sample covariance.

    References
    ----------
    .. [1] Z. Wang, A. C. Bovik, H. R. Sheikh, E. P. Simoncelli, "Image quality
       assessment: from error visibility to structural similarity", IEEE TIP 13(4), 2004.
    """
    if win_size < 3 or win_size % 2 == 0:
        raise ValueError(f"win_size must be an odd integer >= 3, got {win_size}")
    if not data_range > 0:
        raise ValueError(f"data_range must be > 0, got {data_range} (fix: use 1.0 for tone-mapped images)")
    ref, tst = validate_pair(reference, test, kind="ldr", min_size=win_size)
    from skimage.metrics import structural_similarity

    ref = ref.astype(np.float64)
    tst = tst.astype(np.float64)
    if ref.ndim == 3 and ref.shape[2] == 1:
        ref, tst = ref[..., 0], tst[..., 0]
    kwargs = {"data_range": float(data_range), "win_size": int(win_size), "gaussian_weights": False,
              "K1": 0.01, "K2": 0.03, "use_sample_covariance": True}
    if ref.ndim == 3:
        kwargs["channel_axis"] = -1
    mean, full = structural_similarity(ref, tst, full=True, **kwargs)
    pix = full if full.ndim == 2 else full.mean(axis=2)
    return MetricResult(value=float(mean), params=kwargs, map=pix, stats={})
