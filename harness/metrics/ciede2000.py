"""CIEDE2000 colour difference of display-referred sRGB images."""
from __future__ import annotations

import warnings

import numpy as np

from ._validate import MetricResult, validate_pair

__all__ = ["ciede2000", "srgb_to_lab", "DE2000_PERCENTILE"]

#: Upper percentile reported beside the mean (``stats['p95']``): the error of
#: the worst 5 % of pixels, which a mean over a mostly correct image hides.
DE2000_PERCENTILE = 95.0


def _colour():
    with warnings.catch_warnings():
        # colour-science warns at import when optional packages (matplotlib...) are absent.
        warnings.simplefilter("ignore")
        import colour
    return colour


def srgb_to_lab(srgb: np.ndarray) -> np.ndarray:
    """sRGB-encoded [0, 1] (H, W, 3) -> CIE L*a*b* (L in [0, 100]), D65 white, 2° observer."""
    colour = _colour()
    white = colour.RGB_COLOURSPACES["sRGB"].whitepoint
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        xyz = colour.sRGB_to_XYZ(srgb, illuminant=white, apply_cctf_decoding=True)
        return np.asarray(colour.XYZ_to_Lab(xyz, illuminant=white), dtype=np.float64)


def ciede2000(reference: np.ndarray, test: np.ndarray, *,
              percentile: float = DE2000_PERCENTILE) -> MetricResult:
    """Mean CIEDE2000 colour difference, its upper percentile and per-pixel map.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Tone-mapped sRGB images in [0, 1], float (H, W, 3).
    percentile : float, keyword-only
        Percentile of the per-pixel ΔE reported as ``stats['p<percentile>']``
        (``stats['p95']`` by default), in [0, 100].

    Returns
    -------
    MetricResult
        ``value``: mean ΔE00 over pixels, range [0, ~100+], **lower is
        better**, 0 for identical images; ΔE00 ≈ 1 is about one just
        noticeable difference.  ``stats``: ``mean`` and ``p<percentile>``.
        ``map``: per-pixel ΔE00 (H, W).

    Notes
    -----
    sRGB -> XYZ (sRGB decoding curve, D65) -> L*a*b* (D65 reference white)
    -> ``colour.delta_E(lab1, lab2, method="CIE 2000")`` with kL = kC = kH = 1.

    References
    ----------
    .. [1] G. Sharma, W. Wu, E. N. Dalal, "The CIEDE2000 color-difference
       formula: implementation notes, supplementary test data, and mathematical
       observations", Color Res. Appl. 30(1), 2005.
    """
    if not 0.0 <= percentile <= 100.0:
        raise ValueError(f"percentile must be in [0, 100], got {percentile}")
    ref, tst = validate_pair(reference, test, kind="ldr", channels=(3,))
    colour = _colour()
    de = np.asarray(colour.delta_E(srgb_to_lab(ref.astype(np.float64)), srgb_to_lab(tst.astype(np.float64)),
                                   method="CIE 2000"), dtype=np.float64)
    mean = float(de.mean())
    key = f"p{percentile:g}"
    return MetricResult(value=mean,
                        params={"method": "CIE 2000", "white": "D65", "percentile": float(percentile)},
                        map=de, stats={"mean": mean, key: float(np.percentile(de, percentile))})
