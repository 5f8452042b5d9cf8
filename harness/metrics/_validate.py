"""Input checks shared by every metric, run *before* any library is called.

Third-party metric code fails badly on bad input: ``flip_evaluator`` calls
``sys.exit`` on some invalid arguments (1.6, 1.7; Fortran-ordered arrays give the
same result as C-ordered ones there), scikit-image raises terse messages.  Every metric in
this package therefore validates its two images here first and gets back
C-contiguous floating-point copies it may hand to any library.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "NEGATIVE_ABS_TOLERANCE",
    "NEGATIVE_REL_TOLERANCE",
    "LDR_TOLERANCE",
    "MetricResult",
    "negative_tolerance",
    "validate_pair",
]

#: Absolute part of the tolerance for negative linear radiance (W sr^-1 m^-2).
#: Mitsuba's ``indirect = total - direct`` is a difference of two float32
#: estimates; with shared sample seeds it is non-negative up to rounding, which
#: is ~1e-7 of the pixel value.  1e-4 is far above float32 rounding at the
#: radiances our scenes produce (<= ~100) and far below any visible light.
NEGATIVE_ABS_TOLERANCE = 1e-4

#: Relative part of the negative-radiance tolerance, as a fraction of the
#: image's largest value: allows rounding noise of bright images (float32 has
#: ~6e-8 relative precision; 1e-3 leaves four orders of margin).
NEGATIVE_REL_TOLERANCE = 1e-3

#: Values of display-referred (LDR) images may exceed [0, 1] by this much
#: (float32 rounding in the sRGB curve); they are then clipped to [0, 1].
LDR_TOLERANCE = 1e-5

_ROLES = ("reference", "test")


@dataclass(frozen=True)
class MetricResult:
    """The score of one metric and everything needed to reproduce it.

    Attributes
    ----------
    value : float
        The headline score (see each metric for units, range and direction).
    params : dict
        Parameters actually used (constants, library defaults that applied).
    map : numpy.ndarray or None
        Per-pixel (H, W) float64 map of the same quantity, where the metric has one.
    stats : dict
        Further summary numbers (e.g. percentiles), str -> float.
    """

    value: float
    params: dict
    map: np.ndarray | None = None
    stats: dict | None = None

    def __float__(self) -> float:
        return float(self.value)


def negative_tolerance(image: np.ndarray) -> float:
    """Most negative value accepted in a linear radiance image, as a positive number.

    ``NEGATIVE_ABS_TOLERANCE + NEGATIVE_REL_TOLERANCE * max(image)`` (radiance units).
    """
    finite_max = float(np.max(image)) if image.size else 0.0
    return NEGATIVE_ABS_TOLERANCE + NEGATIVE_REL_TOLERANCE * max(finite_max, 0.0)


def _check_one(image, role: str, *, channels: tuple[int, ...]) -> np.ndarray:
    if not isinstance(image, np.ndarray):
        raise ValueError(f"{role} image must be a numpy array, got {type(image).__name__} "
                         f"(fix: pass np.asarray(image, dtype=np.float32))")
    if not np.issubdtype(image.dtype, np.floating):
        raise ValueError(f"{role} image has dtype {image.dtype}; metrics need floating-point images "
                         f"(fix: convert 8-bit data with image.astype(np.float32) / 255, or pass the "
                         f"linear float32 image of the Frame)")
    if image.ndim == 2:
        c = 1
    elif image.ndim == 3:
        c = image.shape[2]
    else:
        raise ValueError(f"{role} image has shape {image.shape}; expected (H, W) or (H, W, C)")
    if c not in channels:
        want = " or ".join(str(x) for x in channels)
        fix = ("np.repeat(image[..., None], 3, axis=-1) for a grey image"
               if 3 in channels and 1 not in channels else "image[..., :3] to drop alpha")
        raise ValueError(f"{role} image has {c} channel(s) (shape {image.shape}); this metric needs "
                         f"{want} (fix: {fix})")
    if image.shape[0] == 0 or image.shape[1] == 0:
        raise ValueError(f"{role} image is empty (shape {image.shape})")
    bad = ~np.isfinite(image)
    if bad.any():
        npix = int(bad.reshape(image.shape[0], image.shape[1], -1).any(axis=2).sum())
        nnan = int(np.isnan(image).sum())
        ninf = int(bad.sum()) - nnan
        raise ValueError(f"{role} image has {npix} pixel(s) with non-finite values ({nnan} NaN, "
                         f"{ninf} Inf values) of {image.shape[0] * image.shape[1]} pixels "
                         f"(fix: find the renderer pass that produced them; e.g. a division by a zero "
                         f"PDF or an uninitialised buffer)")
    return np.ascontiguousarray(image)


def validate_pair(
    reference: np.ndarray,
    test: np.ndarray,
    *,
    kind: str,
    channels: tuple[int, ...] = (1, 3),
    min_size: int = 1,
) -> tuple[np.ndarray, np.ndarray]:
    """Check a (reference, test) image pair and return clean float copies.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Floating-point images of equal shape, (H, W) or (H, W, C).
    kind : {"ldr", "linear"}
        ``"ldr"``: display-referred values in [0, 1] (tone-mapped); values
        outside by more than :data:`LDR_TOLERANCE` are an error, the rest are
        clipped.  ``"linear"``: HDR radiance >= 0; values down to
        ``-negative_tolerance(image)`` are clamped to 0 (rounding noise of
        ``total - direct``), more negative values are an error for either image.
    channels : tuple of int, keyword-only
        Accepted channel counts (a 2-D image counts as 1 channel).
    min_size : int, keyword-only
        Smallest accepted height and width in pixels (e.g. the SSIM window).

    Returns
    -------
    reference, test : numpy.ndarray
        C-contiguous copies with the dtype of the input, clamped as described.

    Raises
    ------
    ValueError
        With a message naming the image (``reference`` or ``test``), the
        problem (shape, dtype, number of NaN/Inf pixels, range) and the fix.
    """
    if kind not in ("ldr", "linear"):
        raise ValueError(f"kind must be 'ldr' or 'linear', got {kind!r}")
    ref = _check_one(reference, "reference", channels=channels)
    tst = _check_one(test, "test", channels=channels)
    if ref.shape != tst.shape:
        raise ValueError(f"reference and test images differ in shape: {ref.shape} vs {tst.shape} "
                         f"(fix: render both at the same --size)")
    h, w = ref.shape[:2]
    if min(h, w) < min_size:
        raise ValueError(f"images are {w}x{h} pixels; this metric needs at least {min_size}x{min_size}")
    out = []
    for role, img in zip(_ROLES, (ref, tst)):
        if kind == "ldr":
            lo, hi = float(img.min()), float(img.max())
            if lo < -LDR_TOLERANCE or hi > 1.0 + LDR_TOLERANCE:
                n = int(((img < -LDR_TOLERANCE) | (img > 1.0 + LDR_TOLERANCE)).sum())
                raise ValueError(f"{role} image is not display-referred: {n} value(s) outside [0, 1] "
                                 f"(min {lo:.4g}, max {hi:.4g}) (fix: tone-map linear images with "
                                 f"harness.tonemap.tonemap(linear, exposure) first)")
            out.append(np.clip(img, 0.0, 1.0))
        else:
            tol = negative_tolerance(img)
            lo = float(img.min())
            if lo < -tol:
                n = int((img < -tol).sum())
                raise ValueError(f"{role} image has {n} negative radiance value(s) below -{tol:.3g} "
                                 f"(min {lo:.4g}); radiance cannot be negative (fix: for a reference "
                                 f"'indirect = total - direct', render both with the same seed; for a "
                                 f"technique, clamp or fix the pass that subtracts)")
            out.append(np.maximum(img, 0.0) if lo < 0 else img)
    return out[0], out[1]
