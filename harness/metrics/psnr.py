"""Peak signal-to-noise ratio of a display-referred image pair."""
from __future__ import annotations

import numpy as np

from ._validate import MetricResult, validate_pair

__all__ = ["psnr"]


def psnr(reference: np.ndarray, test: np.ndarray, *, data_range: float = 1.0) -> MetricResult:
    """Peak signal-to-noise ratio ``10 log10(data_range^2 / MSE)`` in dB.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Tone-mapped (display-referred, [0, 1]) float images of equal shape,
        (H, W) or (H, W, C) with C in {1, 3}.  MSE is averaged over pixels and channels.
    data_range : float, keyword-only
        Peak-to-peak range of the data; 1.0 for tone-mapped images.

    Returns
    -------
    MetricResult
        ``value`` in dB, range (-inf, inf], **higher is better**; ``inf`` for
        identical images.  ``stats['mse']`` is the mean squared error;
        ``map`` is the per-pixel squared error averaged over channels.

    Notes
    -----
    Computed with :func:`skimage.metrics.peak_signal_noise_ratio`, except that
    identical images return ``inf`` without a division warning.

    References
    ----------
    .. [1] https://en.wikipedia.org/wiki/Peak_signal-to-noise_ratio
    """
    if not data_range > 0:
        raise ValueError(f"data_range must be > 0, got {data_range} (fix: use 1.0 for tone-mapped images)")
    ref, tst = validate_pair(reference, test, kind="ldr")
    diff2 = (tst.astype(np.float64) - ref.astype(np.float64)) ** 2
    mse = float(diff2.mean())
    if mse == 0.0:
        value = float("inf")
    else:
        from skimage.metrics import peak_signal_noise_ratio

        value = float(peak_signal_noise_ratio(ref.astype(np.float64), tst.astype(np.float64),
                                              data_range=data_range))
    pix = diff2 if diff2.ndim == 2 else diff2.mean(axis=2)
    return MetricResult(value=value, params={"data_range": float(data_range)}, map=pix,
                        stats={"mse": mse})
