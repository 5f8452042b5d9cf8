"""NVIDIA FLIP: a perceptual difference evaluator for alternating images."""
from __future__ import annotations

import numpy as np

from ._validate import MetricResult, validate_pair

__all__ = ["flip", "flip_exposure_range", "FLIP_TONEMAPPERS", "FLIP_LIT_FRACTION"]

#: Tone mappers FLIP's HDR mode accepts (``flip_evaluator`` exits the process on any other).
FLIP_TONEMAPPERS = ("aces", "hable", "reinhard")

#: A pixel is "lit" for the automatic HDR exposure range when its luminance exceeds this
#: fraction of the image's maximum luminance.
FLIP_LIT_FRACTION = 1e-4

#: Keys of FLIP's parameter dictionary that only HDR-FLIP uses.
_HDR_ONLY_PARAMS = ("startExposure", "stopExposure", "numExposures", "tonemapper")


_XMAX: dict[str, float] = {}


def _tonemapper_xmax(tonemapper: str) -> float:
    """FLIP's ``x_max`` (the exposed value its tone mapper maps to 0.85), read back from FLIP itself:
    for a constant image of luminance 1 its start exposure is ``log2(x_max)``."""
    if tonemapper not in _XMAX:
        import flip_evaluator

        one = np.ones((8, 8, 3), np.float32)
        _, _, used = flip_evaluator.evaluate(one, one, "HDR", applyMagma=False, computeMeanError=True,
                                             parameters={"tonemapper": tonemapper})
        _XMAX[tonemapper] = float(2.0 ** float(used["startExposure"]))
    return _XMAX[tonemapper]


def flip_exposure_range(reference: np.ndarray, *, tonemapper: str = "aces",
                        lit_fraction: float = FLIP_LIT_FRACTION) -> tuple[float, float, int]:
    """HDR-FLIP's exposure range computed from the *lit* pixels of ``reference``.

    FLIP's own rule is ``start = log2(x_max / Y_max)``, ``stop = log2(x_max / median(Y))``; when
    half the image is black (a shadowed scene, an indirect-only image) the median is 0 and the
    range runs to absurd exposures (the occluder scene: 23 exposures up to +24 stops).  Here the
    median is taken over pixels with ``Y > lit_fraction * Y_max``.

    Returns
    -------
    (start, stop, count) : (float, float, int)
        Exposures in stops and their number ``max(2, ceil(stop - start))``; ``(0, 0, 2)`` for a black image.
    """
    a = np.asarray(reference, dtype=np.float64)
    y = 0.2126 * a[..., 0] + 0.7152 * a[..., 1] + 0.0722 * a[..., 2]
    ymax = float(y.max()) if y.size else 0.0
    if not ymax > 0:
        return 0.0, 0.0, 2
    lit = y[y > lit_fraction * ymax]
    xmax = _tonemapper_xmax(tonemapper)
    start = float(np.log2(xmax / ymax))
    stop = float(np.log2(xmax / float(np.median(lit))))
    return start, stop, int(max(2, np.ceil(stop - start)))


def flip(reference: np.ndarray, test: np.ndarray, *, dynamic_range: str = "LDR",
         ppd: float | None = None, tonemapper: str | None = None, start_exposure: float | None = None,
         stop_exposure: float | None = None, num_exposures: int | None = None) -> MetricResult:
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
    start_exposure, stop_exposure : float, optional, keyword-only
        HDR-FLIP only: the exposure range in stops; each one not given comes from
        :func:`flip_exposure_range` (the lit pixels of ``reference``), not from FLIP's own rule.
    num_exposures : int, optional, keyword-only
        HDR-FLIP only: exposures evaluated (>= 2); default ``max(2, ceil(stop - start))``.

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
    given = {k: v for k, v in (("start_exposure", start_exposure), ("stop_exposure", stop_exposure),
                               ("num_exposures", num_exposures)) if v is not None}
    if given and dr != "HDR":
        raise ValueError(f"{', '.join(given)} apply to dynamic_range='HDR' only (fix: drop them for LDR-FLIP)")
    if dr == "HDR":
        for k, v in given.items():
            if not np.isfinite(v):
                raise ValueError(f"{k} must be finite, got {v}")
        auto = flip_exposure_range(ref, tonemapper=params.get("tonemapper", "aces"))
        start = float(start_exposure) if start_exposure is not None else auto[0]
        stop = float(stop_exposure) if stop_exposure is not None else auto[1]
        if stop < start:
            raise ValueError(f"stop_exposure ({stop:g}) is below start_exposure ({start:g}) "
                             f"(fix: pass start <= stop, in stops)")
        count = int(num_exposures) if num_exposures is not None else int(max(2, np.ceil(stop - start)))
        if count < 2:
            raise ValueError(f"num_exposures must be >= 2, got {num_exposures}")
        params.update(startExposure=start, stopExposure=stop, numExposures=count)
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
    if dr == "HDR":
        out["exposure_range"] = ("given" if start_exposure is not None and stop_exposure is not None
                                 else f"from lit pixels (Y > {FLIP_LIT_FRACTION:g} Y_max) of the reference")
    return MetricResult(value=float(mean), params=out, map=err, stats={})
