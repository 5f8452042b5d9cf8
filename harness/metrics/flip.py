"""NVIDIA FLIP: a perceptual difference evaluator for alternating images."""
from __future__ import annotations

import numpy as np

from ._validate import MetricResult, validate_pair

__all__ = ["flip", "FLIP_TONEMAPPERS"]

#: Tone mappers FLIP's HDR mode accepts (``flip_evaluator`` exits the process on any other).
FLIP_TONEMAPPERS = ("aces", "hable", "reinhard")

#: Keys of FLIP's parameter dictionary that only HDR-FLIP uses.
_HDR_ONLY_PARAMS = ("startExposure", "stopExposure", "numExposures", "tonemapper")


def flip(reference: np.ndarray, test: np.ndarray, *, dynamic_range: str = "LDR",
         ppd: float | None = None, tonemapper: str | None = None) -> MetricResult:
    """Mean FLIP error and the FLIP error map.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Float images (H, W, 3).  ``dynamic_range="LDR"``: tone-mapped sRGB
        values in [0, 1] (use :func:`harness.tonemap.tonemap`).
        ``dynamic_range="HDR"``: linear radiance >= 0 (slow: one LDR-FLIP per
        exposure step).
    dynamic_range : {"LDR", "HDR"}, keyword-only
        Which FLIP variant to run.
    ppd : float, optional, keyword-only
        Pixels per degree of visual angle; FLIP's default (67, a 0.7 m
        distance to a 24" 4K display) when None.
    tonemapper : {"aces", "hable", "reinhard"}, optional, keyword-only
        HDR-FLIP only: the tone mapper FLIP assumes; its default (ACES) when None.

    Returns
    -------
    MetricResult
        ``value``: mean FLIP error, range [0, 1], **lower is better**, 0 for
        identical images.  ``map``: per-pixel FLIP error (H, W) in [0, 1].
        ``params``: the parameter dictionary FLIP reports (``ppd``; for HDR
        also ``startExposure``, ``stopExposure``, ``numExposures``,
        ``tonemapper``) plus ``dynamic_range``.

    Notes
    -----
    ``flip_evaluator`` calls ``sys.exit`` on invalid arguments, so everything
    is validated here and the library receives C-contiguous float32 (H, W, 3)
    arrays only.

    References
    ----------
    .. [1] P. Andersson, J. Nilsson, T. Akenine-Möller, M. Oskarsson, K. Åström,
       M. D. Fairchild, "FLIP: A Difference Evaluator for Alternating Images",
       Proc. ACM CGIT 3(2), 2020.  HDR-FLIP: Andersson et al., HPG 2021.
    """
    dr = str(dynamic_range).upper()
    if dr not in ("LDR", "HDR"):
        raise ValueError(f"dynamic_range must be 'LDR' or 'HDR', got {dynamic_range!r}")
    params: dict = {}
    if ppd is not None:
        if not (np.isfinite(ppd) and ppd > 0):
            raise ValueError(f"ppd (pixels per degree) must be a positive number, got {ppd} "
                             f"(fix: leave it None for FLIP's default of 67)")
        params["ppd"] = float(ppd)
    if tonemapper is not None:
        if dr != "HDR":
            raise ValueError("tonemapper applies to dynamic_range='HDR' only (fix: drop it for LDR-FLIP)")
        if str(tonemapper).lower() not in FLIP_TONEMAPPERS:
            raise ValueError(f"tonemapper must be one of {FLIP_TONEMAPPERS}, got {tonemapper!r}")
        params["tonemapper"] = str(tonemapper).lower()
    ref, tst = validate_pair(reference, test, kind="ldr" if dr == "LDR" else "linear", channels=(3,))
    ref = np.ascontiguousarray(ref, dtype=np.float32)
    tst = np.ascontiguousarray(tst, dtype=np.float32)
    import flip_evaluator

    err, mean, used = flip_evaluator.evaluate(ref, tst, dr, applyMagma=False, computeMeanError=True,
                                              parameters=params)
    err = np.asarray(err, dtype=np.float64)
    if err.ndim == 3:
        err = err[..., 0]
    out = {k: (float(v) if isinstance(v, (int, float, np.floating)) else v) for k, v in dict(used).items()}
    if dr == "LDR":
        # FLIP reports its HDR exposure range as inf/-1 and its HDR tone mapper for LDR input too;
        # they do not apply, and inf is not valid JSON.
        for k in _HDR_ONLY_PARAMS:
            out.pop(k, None)
    out["dynamic_range"] = dr
    return MetricResult(value=float(mean), params=out, map=err, stats={})
