"""Compare a technique's Frame with a reference Frame: metrics, noise floor, artifact maps.

What is measured on which image
-------------------------------
For every component (``total`` and ``indirect`` by default):

* PSNR, SSIM, FLIP (LDR) and CIEDE2000 on the tone-mapped images
  ``harness.tonemap.tonemap(linear, exposure)`` with the **scene exposure**,
  for the indirect component too: its metrics judge the indirect light as it
  contributes to the displayed image, not magnified.
* relMSE and MARE on the linear radiance.
* The noise floor ``noise.<component>.<metric>``: the score a perfect technique
  would get against this reference, from the reference's own halves or from a
  higher-spp floor reference, by the estimator validated for that metric
  (:mod:`harness.floors`, docs/NOISE_FLOORS.md); NaN when the reference Frame has no
  ``aux['halves']`` or no estimator is trusted (``params['noise_floor']`` says why).
* A 95 % interval ``<component>.<metric>.lo`` / ``.hi`` for every metric
  (block bootstrap over image tiles, :func:`harness.metrics.tile_bootstrap`).
* Maps: signed luminance error, SSIM, FLIP, ΔE00 and stripes for every
  component, the leak map for ``indirect``.

The indirect component is faint at the scene exposure, so for *display*
(report previews) it gets its own exposure, :func:`display_exposure`: the
scale that maps the 99th percentile of the reference's per-pixel maximum
channel to 0.8 (linear, before the sRGB curve), so at most 1 % of its pixels
clip.  It is returned in ``params['display_exposure']``; no metric uses it.

Negative radiance: values down to ``-harness.metrics.negative_tolerance``
(rounding noise of ``indirect = total - direct``) are clamped to 0 in both
images before any metric; more negative values raise :class:`ComparisonError`.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from renderers.frame import Frame
from scenes.errors import LrsmError

from . import floors as _floors
from . import maps as _maps
from . import metrics as _metrics
from .imageio import write_png
from .tonemap import DISPLAY_PERCENTILE, DISPLAY_TARGET, display_exposure, tonemap

__all__ = [
    "MapInfo",
    "ComparisonResult",
    "ComparisonError",
    "compare_frames",
    "display_exposure",
    "METRIC_NAMES",
    "DISPLAY_PERCENTILE",
    "DISPLAY_TARGET",
    "MIN_IMAGE_PX",
    "FLOOR_METRICS",
    "metric_values",
    "metric_intervals",
]

#: Metrics computed per component (keys ``<component>.<name>``), in report order.
METRIC_NAMES = ("psnr", "ssim", "relmse", "mare", "flip", "de2000_mean", "de2000_p95")

#: Smallest image side compared (pixels): the stripe detector needs 8, SSIM's Gaussian window 11.
MIN_IMAGE_PX = 11

#: Metrics that get a noise floor ``noise.<component>.<metric>``: every one of :data:`METRIC_NAMES`.
FLOOR_METRICS = METRIC_NAMES

class ComparisonError(LrsmError, ValueError):
    """Two Frames cannot be compared (missing component, shape, NaN, negative radiance...)."""


@dataclass
class MapInfo:
    """One artifact map as written by :func:`compare_frames`.

    Attributes
    ----------
    path : Path or None
        The PNG (``<maps_dir>/<name>.png``), None when no ``maps_dir`` was given.
    description : str
        One line saying how to read the picture.
    summary : dict
        Summary numbers of the map, str -> float (plus the legend range).
    """

    path: Path | None
    description: str
    summary: dict[str, float]
    legend: dict = field(default_factory=dict)


@dataclass
class ComparisonResult:
    """Everything :func:`compare_frames` measured.

    Attributes
    ----------
    metrics : dict
        ``"<component>.<metric>"`` -> float for metric in :data:`METRIC_NAMES`
        (``flip`` is NaN when FLIP was skipped), ``"noise.<component>.<metric>"``
        (NaN without reference halves), ``"<component>.stripe_score"`` (fraction
        of the high-passed error energy in spectral peaks, 0..1),
        ``"<component>.bias_rel"`` (sum of the luminance error / sum of the
        reference's), and when ``indirect`` is compared ``"indirect.leak_fraction"``
        (share of the reference's dark pixels the technique lights) and
        ``"indirect.leak_mean"`` (mean leaked luminance of those pixels, radiance units).
    maps : dict
        ``"<component>.signed_error"``, ``".ssim"``, ``".flip"`` (if FLIP ran),
        ``".de2000"``, ``".stripes"``, and ``"indirect.leak"`` -> :class:`MapInfo`.
    params : dict
        Parameters actually used: exposure, display exposures, epsilons,
        thresholds, the FLIP and SSIM parameters, clamped pixel counts, timings;
        ``warnings`` (list of str, only when there are any): inputs under which a metric
        is not what its name says (a black reference component).
    """

    metrics: dict[str, float]
    maps: dict[str, MapInfo]
    params: dict


def _image(frame: Frame, component: str, role: str) -> np.ndarray:
    try:
        return frame.images[component]
    except KeyError:
        have = ", ".join(sorted(frame.images)) or "none"
        raise ComparisonError(f"{role} frame (renderer '{frame.renderer or '?'}') has no '{component}' "
                              f"image (it has: {have}) (fix: compare only components both frames "
                              f"carry, e.g. components=('total',))") from None


def _halves_weights(reference: Frame) -> tuple[float, float]:
    """Weights of the two halves in the reference image, from ``aux['spp_halves']`` if given."""
    spp = (reference.aux or {}).get("spp_halves")
    if spp is None:
        return (0.5, 0.5)
    try:
        na, nb = (float(x) for x in spp)
    except (TypeError, ValueError):
        raise ComparisonError(f"reference aux['spp_halves'] must be two sample counts, got {spp!r}") from None
    if not (na > 0 and nb > 0):
        raise ComparisonError(f"reference aux['spp_halves'] must be positive, got {spp!r}")
    return (na / (na + nb), nb / (na + nb))


def metric_values(reference: np.ndarray, test: np.ndarray, *, exposure: float, flip: bool = True) -> dict[str, float]:
    """The scalar metrics :data:`METRIC_NAMES` of one linear (H, W, 3) pair, as :func:`compare_frames` computes them.

    Parameters
    ----------
    reference, test : numpy.ndarray
        Linear radiance, non-negative.
    exposure : float, keyword-only
        The tone map's exposure for the LDR metrics.
    flip : bool, keyword-only
        Compute FLIP (NaN otherwise).

    Returns
    -------
    dict
        metric name -> value.
    """
    ref, tst = _metrics.validate_pair(reference, test, kind="linear", channels=(3,), min_size=MIN_IMAGE_PX)
    return _ldr_metrics(ref, tst, exposure=float(exposure), flip=flip, flip_hdr=False, params={})[0]


def _reference_spp(reference: Frame) -> float | None:
    """Total spp of the reference from ``aux['spp_halves']``, None when not recorded."""
    spp = (reference.aux or {}).get("spp_halves")
    try:
        return float(sum(float(x) for x in spp)) if spp is not None else None
    except (TypeError, ValueError):
        return None


def _ldr_metrics(ref: np.ndarray, tst: np.ndarray, *, exposure: float, flip: bool, flip_hdr: bool | tuple,
                 params: dict) -> tuple[dict[str, float], dict]:
    """All scalar metrics of one validated linear pair, and the per-pixel maps they made."""
    ldr_r, ldr_t = tonemap(ref, exposure), tonemap(tst, exposure)
    out: dict[str, float] = {}
    pix: dict = {"ldr": (ldr_r, ldr_t)}
    r = _metrics.psnr(ldr_r, ldr_t)
    out["psnr"], pix["sqerr"] = r.value, r.map
    r = _metrics.ssim(ldr_r, ldr_t)
    out["ssim"], pix["ssim"], pix["ssim_crop"] = r.value, r.map, r.params["crop"]
    params.setdefault("ssim", r.params)
    r = _metrics.relmse(ref, tst)
    out["relmse"], pix["relmse"] = r.value, r.map
    params.setdefault("relmse_eps", r.params["eps"])
    params.setdefault("relmse_eps_abs", r.params["eps_abs"])
    r = _metrics.scale_fitted_relmse(ref, tst)  # wrong energy vs wrong shape (issue 16)
    out["relmse_scaled"], out["relmse_scale"] = r.value, r.stats["scale"]
    r = _metrics.mare(ref, tst)
    out["mare"], pix["mare"] = r.value, r.map
    params.setdefault("mare_eps", r.params["eps"])
    params.setdefault("mare_eps_abs", r.params["eps_abs"])
    if flip:
        r = _metrics.flip(ldr_r, ldr_t)
        out["flip"], pix["flip"] = r.value, r.map
        params.setdefault("flip", r.params)
    else:
        out["flip"] = float("nan")
    if flip_hdr:
        rng = flip_hdr if isinstance(flip_hdr, tuple) else (None, None)
        r = _metrics.flip(ref * exposure, tst * exposure, dynamic_range="HDR", start_exposure=rng[0],
                          stop_exposure=rng[1])
        out["flip_hdr"] = r.value
        params.setdefault("flip_hdr", r.params)
    r = _metrics.ciede2000(ldr_r, ldr_t)
    out["de2000_mean"], out["de2000_p95"], pix["de2000"] = r.value, r.stats["p95"], r.map
    return out, pix


#: Metric -> (per-pixel map, statistic) for :func:`harness.metrics.tile_bootstrap`.
_INTERVAL_STATS = {"psnr": ("sqerr", "psnr"), "ssim": ("ssim", "mean"), "relmse": ("relmse", "mean"),
                   "mare": ("mare", "mean"), "flip": ("flip", "mean"), "de2000_mean": ("de2000", "mean"),
                   "de2000_p95": ("de2000", "p95")}


def metric_intervals(pix: dict, *, seed: int = _metrics.BOOTSTRAP_SEED) -> dict[str, tuple[float, float]]:
    """95 % block-bootstrap intervals of the metrics whose per-pixel maps ``pix`` holds (see :func:`_ldr_metrics`)."""
    stats = {m: v for m, v in _INTERVAL_STATS.items() if v[0] in pix}
    h, w = pix["ssim"].shape
    c = int(pix["ssim_crop"])
    inner = np.zeros((h, w), bool)
    inner[c:h - c, c:w - c] = True
    return _metrics.tile_bootstrap({k: pix[k] for k in {v[0] for v in stats.values()}}, stats, seed=seed,
                                   valid={"ssim": inner})


def compare_frames(reference: Frame, test: Frame, *, exposure: float, maps_dir: Path | None = None,
                   flip: bool = True, components=("total", "indirect"),
                   flip_hdr: bool | tuple[float, float] = False, noise_floor: bool = True, intervals: bool = True,
                   interval_seed: int = _metrics.BOOTSTRAP_SEED, floor_reference: Frame | None = None
                   ) -> ComparisonResult:
    """Compare ``test`` with ``reference``: metrics, noise floor and artifact maps.

    Parameters
    ----------
    reference : Frame
        The reference (usually Mitsuba).  ``aux['halves'][component] = (a, b)``,
        two independent half-spp renders, enables the noise floor.
    test : Frame
        The technique's frame, same size.
    exposure : float, keyword-only
        The scene's exposure (> 0): the tone map of every LDR metric.
    maps_dir : Path, optional, keyword-only
        Where the map PNGs go (``<maps_dir>/<component>.<map>.png``); no files when None.
    flip : bool, keyword-only
        Compute LDR-FLIP (the slowest metric: ~3 s per 1280x720 image on one core).
    components : sequence of str, keyword-only
        Frame components to compare (``total``, ``indirect``, ``direct``).
    flip_hdr : bool or (float, float), keyword-only
        Also compute HDR-FLIP on ``exposure * linear`` (``<component>.flip_hdr``; slow); True: the
        exposure range from the reference's lit pixels (:func:`harness.metrics.flip_exposure_range`),
        ``(start, stop)``: that range in stops.
    noise_floor : bool, keyword-only
        Compute the ``noise.*`` metrics from the reference halves (doubles the
        metric cost); when False they are NaN, as for a reference without halves.
    floor_reference : Frame, optional, keyword-only
        An independent reference of many more samples (validated: 16x) with its own
        ``aux['halves']``: every metric's floor then comes from it (:mod:`harness.floors`);
        without it, the floors that the reference's halves alone support (relMSE and MARE: none).
    intervals : bool, keyword-only
        Add ``<component>.<metric>.lo`` / ``.hi``: the 95 % interval of every metric of
        :data:`METRIC_NAMES` by block bootstrap over 16-pixel tiles
        (:func:`harness.metrics.tile_bootstrap`).
    interval_seed : int, keyword-only
        Seed of the bootstrap.

    Returns
    -------
    ComparisonResult

    Raises
    ------
    ComparisonError
        A component is missing, the images differ in shape, contain NaN/Inf or
        negative radiance; the message names the component, frame and fix.
    """
    try:
        exposure = float(exposure)
    except (TypeError, ValueError):
        exposure = float("nan")
    if not (math.isfinite(exposure) and exposure > 0):
        raise ComparisonError(f"exposure must be a positive finite number, got {exposure!r} "
                              f"(fix: pass the scene's exposure, scene.exposure)")
    comps = tuple(components)
    if not comps:
        raise ComparisonError("components is empty (fix: e.g. components=('total', 'indirect'))")
    maps_dir = Path(maps_dir) if maps_dir is not None else None
    halves_all = (reference.aux or {}).get("halves") or {}
    metrics: dict[str, float] = {}
    maps: dict[str, MapInfo] = {}
    params: dict = {
        "exposure": float(exposure),
        "metric_exposure": "scene exposure for every component (display_exposure is for previews only)",
        "display_exposure": {},
        "negative_tolerance": {"abs": _metrics.NEGATIVE_ABS_TOLERANCE, "rel": _metrics.NEGATIVE_REL_TOLERANCE},
        "clamped_negative": {},
        "noise_floor": {**_floors.floor_notes(_reference_spp(reference)),
                        **({m: f"{e} from the floor reference (harness.floors)"
                            for m, e in _floors.FLOOR_REFERENCE_FLOORS.items() if e is not None}
                           if floor_reference is not None else {})},
        "leak": {"dark_relative": _maps.LEAK_DARK_RELATIVE, "lit_relative": _maps.LEAK_LIT_RELATIVE,
                 "blur_px": _maps.LEAK_REFERENCE_BLUR_PX},
        "stripes": {"min_period_px": _maps.STRIPE_MIN_PERIOD_PX, "max_period_px": _maps.STRIPE_MAX_PERIOD_PX,
                    "flank_bins": _maps.STRIPE_FLANK_BINS, "peak_factor": _maps.STRIPE_PEAK_FACTOR},
        "timings_ms": {},
        "interval": {"method": "block bootstrap over image tiles (harness.metrics.tile_bootstrap)",
                     "tile_px": _metrics.BOOTSTRAP_TILE_PX, "samples": _metrics.BOOTSTRAP_SAMPLES,
                     "level": _metrics.BOOTSTRAP_LEVEL, "seed": int(interval_seed)} if intervals else None,
    }

    def add_map(name: str, m: _maps.MapResult) -> None:
        path = None
        if maps_dir is not None:
            path = maps_dir / f"{name}.png"
            write_png(path, m.rgb)
        maps[name] = MapInfo(path=path, description=m.description, summary=dict(m.summary),
                             legend=dict(m.legend))

    for comp in comps:
        t0 = time.perf_counter()
        raw_r, raw_t = _image(reference, comp, "reference"), _image(test, comp, "test")
        where = (f"comparing '{comp}' of test (renderer '{test.renderer or '?'}') with reference "
                 f"(renderer '{reference.renderer or '?'}')")
        try:
            ref, tst = _metrics.validate_pair(raw_r, raw_t, kind="linear", channels=(3,), min_size=MIN_IMAGE_PX)
        except ValueError as exc:
            raise ComparisonError(f"{where}: {exc}") from exc
        params["clamped_negative"][comp] = {"reference": int((raw_r < 0).sum()), "test": int((raw_t < 0).sum())}
        params["display_exposure"][comp] = display_exposure(ref)
        if not float(ref.max()) > 0.0:  # relMSE / MARE normalise by the reference's mean: undefined here
            params.setdefault("warnings", []).append(
                f"the reference's '{comp}' image is black (every pixel 0): relMSE and MARE fall back to scale 1 "
                "(an absolute, exposure-dependent error, not a relative one) and PSNR/SSIM compare against "
                "black; check that the reference file is the intended one")

        vals, pix = _ldr_metrics(ref, tst, exposure=exposure, flip=flip, flip_hdr=flip_hdr, params=params)
        for k, v in vals.items():
            metrics[f"{comp}.{k}"] = float(v)
        if intervals:
            for k, (lo, hi) in metric_intervals(pix, seed=interval_seed).items():
                metrics[f"{comp}.{k}.lo"], metrics[f"{comp}.{k}.hi"] = lo, hi

        halves = halves_all.get(comp) if noise_floor else None
        weights = _halves_weights(reference)
        if halves is not None:
            try:
                a, b = halves
                nr, nt = _metrics.noise_floor_pair(np.asarray(a), np.asarray(b), weights=weights)
                nr, nt = _metrics.validate_pair(nr, nt, kind="linear", channels=(3,), min_size=MIN_IMAGE_PX)
                if nr.shape != ref.shape:
                    raise ValueError(f"halves are {nr.shape[:2]}, the reference image is {ref.shape[:2]}")
            except (ValueError, TypeError) as exc:
                raise ComparisonError(f"reference aux['halves']['{comp}'] is unusable: {exc} (fix: store "
                                      f"two float32 (H, W, 3) half-spp renders as a tuple (a, b))") from exc
            def values_of(r_, t_):
                return _ldr_metrics(r_, t_, exposure=exposure, flip=flip, flip_hdr=False, params={})[0]
            fr_halves = ((floor_reference.aux or {}).get("halves") or {}).get(comp) if floor_reference else None
            if floor_reference is not None and fr_halves is None:
                raise ComparisonError(f"floor reference (renderer '{floor_reference.renderer or '?'}') has no "
                                      f"halves for '{comp}' (fix: pass a reference rendered by lrsm, with halves)")
            if fr_halves is not None:
                ha, hb = (np.asarray(x) for x in fr_halves)
                if ha.shape != ref.shape:
                    raise ComparisonError(f"floor reference is {ha.shape[1]}x{ha.shape[0]}, the reference "
                                          f"{ref.shape[1]}x{ref.shape[0]} (fix: render it at the same size)")
            nvals = _floors.floors_from_halves(values_of, np.asarray(a), np.asarray(b), weights=weights,
                                               spp=_reference_spp(reference), exposure=exposure)
            if fr_halves is not None:
                nvals.update(_floors.floors_from_reference(values_of, ref, ha, hb,
                                                           weights=_halves_weights(floor_reference), exposure=exposure))
            npix = {"ldr": (tonemap(nr, exposure), tonemap(nt, exposure))}
            params.setdefault("halves_mean_max_abs_diff", {})[comp] = float(np.max(np.abs(
                nr.astype(np.float64) - ref.astype(np.float64))))
            metrics[f"noise.{comp}.stripe_score"] = _maps.stripe_map(*npix["ldr"]).summary["stripe_score"]
        else:
            nvals = {}
            metrics[f"noise.{comp}.stripe_score"] = float("nan")
        for k in FLOOR_METRICS:  # not the scale fit (relmse_scaled/_scale): no floor estimator exists for it
            metrics[f"noise.{comp}.{k}"] = float(nvals.get(k, float("nan")))

        signed = _maps.signed_error_map(ref, tst, exposure=exposure)
        add_map(f"{comp}.signed_error", signed)
        metrics[f"{comp}.bias_rel"] = signed.summary["bias_rel"]
        add_map(f"{comp}.ssim", _maps.ssim_map(pix["ssim"], crop=pix["ssim_crop"]))
        if "flip" in pix:
            add_map(f"{comp}.flip", _maps.flip_map(pix["flip"]))
        add_map(f"{comp}.de2000", _maps.de2000_map(pix["de2000"]))
        stripes = _maps.stripe_map(*pix["ldr"])
        add_map(f"{comp}.stripes", stripes)
        metrics[f"{comp}.stripe_score"] = stripes.summary["stripe_score"]
        if comp == "indirect":
            leak = _maps.leak_map(ref, tst)
            add_map("indirect.leak", leak)
            metrics["indirect.leak_fraction"] = leak.summary["leak_fraction"]
            metrics["indirect.leak_mean"] = leak.summary["leak_mean"]
        params["timings_ms"][comp] = (time.perf_counter() - t0) * 1000.0
    return ComparisonResult(metrics=metrics, maps=maps, params=params)
