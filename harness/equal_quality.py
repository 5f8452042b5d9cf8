"""Equal-quality cost: how many Mitsuba samples (and seconds) match a technique's error.

For each scene the reference renderer is run at 1, 2, 4, ... ``max_spp``
samples per pixel, each with an independent seed, and every image's error is
measured against the high-spp reference with the **same** metric the batch
uses for techniques: relative MSE of the linear *total* image,
``total.relmse`` of :func:`harness.comparison.compare_frames`.  This gives the
reference's error-versus-spp curve and the render seconds of each point.

A technique with error ``E`` is placed on that curve by log-log
interpolation: between the two neighbouring points, ``log spp`` is linear in
``log relmse`` (Monte Carlo error falls as a power of spp, so the curve is
close to a straight line in log-log), and ``log seconds`` is linear in
``log spp``.  The speed-up is ``seconds at equal quality / technique frame
seconds``.

Outside the measured range no number is invented: a technique worse than the
1-spp image gets ``spp = NaN`` and note ``"<1"``, one better than the cap
gets ``NaN`` and note ``">CAP"`` (e.g. ``">64"``); ``speedup_bound`` then
carries the one-sided bound the curve does support (at most ``t(1) / t`` for
``"<1"``, at least ``t(cap) / t`` for ``">CAP"``).

Caveats: the curve's errors include the reference's own noise (the same
noise every technique's error includes, so the comparison is consistent);
the config requires ``max_spp <= reference spp / MIN_REFERENCE_TO_CAP_RATIO``.
Noise can make a point slightly worse than the one before; the curve is made
non-increasing by a running minimum, which can only *lower* the equivalent
spp (a conservative speed-up).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

__all__ = [
    "SppCurve",
    "EqualQuality",
    "curve_levels",
    "measure_spp_curve",
    "equal_quality",
    "render_seconds",
    "CURVE_METRIC",
    "MIN_REFERENCE_TO_CAP_RATIO",
    "NOTE_WORSE",
]

#: The metric key of compare_frames the curve reproduces.
CURVE_METRIC = "total.relmse"
#: Reference spp must be at least this many times the curve's cap: the reference's own variance is then
#: at most 1/4 of the capped image's, i.e. it adds at most ~20 % to the curve's error at the cap.
MIN_REFERENCE_TO_CAP_RATIO = 4
#: Note for a technique worse than the 1-spp reference image.
NOTE_WORSE = "<1"


@dataclass(frozen=True)
class SppCurve:
    """Error of the reference renderer versus samples per pixel, for one scene.

    Attributes
    ----------
    spp : list of int
        1, 2, 4, ... max_spp.
    error : list of float
        ``total.relmse`` of each image against the reference (dimensionless, >= 0).
    seconds : list of float
        Render seconds of each image's total pass (wall clock, after a discarded warm-up render;
        see :func:`render_seconds`).
    seeds : list of int
        Seed of each image (independent of each other and of the reference).
    metric : str
        :data:`CURVE_METRIC`.
    identity : dict
        What the curve depends on (scene hash, reference spp/seed/variant, cap, seed), for caching.
    device : str
        Mitsuba variant used.
    """

    spp: list
    error: list
    seconds: list
    seeds: list
    metric: str = CURVE_METRIC
    identity: dict | None = None
    device: str = ""

    def __post_init__(self):
        n = len(self.spp)
        if n < 2 or len(self.error) != n or len(self.seconds) != n:
            raise ValueError(f"spp curve needs >= 2 points of equal length, got {len(self.spp)}/"
                             f"{len(self.error)}/{len(self.seconds)}")
        if any(b <= a for a, b in zip(self.spp, self.spp[1:])):
            raise ValueError(f"spp curve levels must increase, got {self.spp}")

    @property
    def cap(self) -> int:
        return int(self.spp[-1])

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "SppCurve":
        return cls(**{k: d[k] for k in ("spp", "error", "seconds", "seeds", "metric", "identity", "device")
                      if k in d})


@dataclass(frozen=True)
class EqualQuality:
    """A technique placed on an :class:`SppCurve` (NaN outside the measured range, see ``note``)."""

    spp: float
    seconds: float
    speedup: float
    note: str
    speedup_bound: float

    def columns(self) -> dict:
        """Table columns ``eq.spp``, ``eq.seconds``, ``eq.speedup``, ``eq.note``, ``eq.speedup_bound``."""
        return {"eq.spp": self.spp, "eq.seconds": self.seconds, "eq.speedup": self.speedup,
                "eq.note": self.note, "eq.speedup_bound": self.speedup_bound}


def curve_levels(max_spp: int) -> list[int]:
    """``[1, 2, 4, ..., max_spp]`` (``max_spp`` a power of two >= 2)."""
    if max_spp < 2 or max_spp & (max_spp - 1):
        raise ValueError(f"max_spp must be a power of two >= 2, got {max_spp}")
    return [1 << k for k in range(int(math.log2(max_spp)) + 1)]


def _ratio(a: float, b: float) -> float:
    return a / b if (b > 0 and math.isfinite(a) and math.isfinite(b)) else math.nan


def equal_quality(curve: SppCurve, error: float, frame_seconds: float) -> EqualQuality:
    """Place a technique with ``error`` (same metric as the curve) and ``frame_seconds`` on ``curve``.

    Parameters
    ----------
    curve : SppCurve
        The scene's reference error curve.
    error : float
        The technique's ``total.relmse`` (dimensionless).
    frame_seconds : float
        The technique's frame time in seconds (``time.total_ms / 1000``).

    Returns
    -------
    EqualQuality
        ``spp`` and ``seconds`` interpolated log-log; ``speedup = seconds / frame_seconds``.
        Out of range: NaN with note ``"<1"`` or ``">CAP"``, and ``speedup_bound`` set.
    """
    nan = math.nan
    if error is None or not math.isfinite(error) or error < 0:
        return EqualQuality(nan, nan, nan, "no metric", nan)
    s = np.asarray(curve.spp, dtype=np.float64)
    e = np.minimum.accumulate(np.maximum(np.asarray(curve.error, dtype=np.float64), np.finfo(np.float64).tiny))
    t = np.maximum(np.asarray(curve.seconds, dtype=np.float64), np.finfo(np.float64).tiny)
    if error > e[0]:
        return EqualQuality(nan, nan, nan, NOTE_WORSE, _ratio(float(t[0]), frame_seconds))
    if error < e[-1]:
        return EqualQuality(nan, nan, nan, f">{curve.cap}", _ratio(float(t[-1]), frame_seconds))
    i = int(np.nonzero(e <= error)[0][0])  # first level at least as good as the technique
    if i == 0 or e[i] == error:
        ls, lt = math.log(s[i]), math.log(t[i])
    else:
        le0, le1, lE = math.log(e[i - 1]), math.log(e[i]), math.log(max(error, np.finfo(np.float64).tiny))
        f = (le0 - lE) / (le0 - le1)
        ls = math.log(s[i - 1]) + f * (math.log(s[i]) - math.log(s[i - 1]))
        lt = math.log(t[i - 1]) + f * (math.log(t[i]) - math.log(t[i - 1]))
    eq_spp, eq_sec = math.exp(ls), math.exp(lt)
    return EqualQuality(eq_spp, eq_sec, _ratio(eq_sec, frame_seconds), "", nan)


def measure_spp_curve(scene, reference, *, max_spp: int, seed: int, variant: str = "auto",
                      metric: Callable | None = None, renderer=None, identity: dict | None = None,
                      progress: Callable[[int, int], None] | None = None) -> SppCurve:
    """Render the reference renderer at 1, 2, 4, ... ``max_spp`` spp and measure each image's error.

    Parameters
    ----------
    scene : scenes.model.Scene
        The scene, at the run's resolution.
    reference : renderers.frame.Frame
        The high-spp reference (its ``total`` image is the target).
    max_spp : int, keyword-only
        The cap (power of two).
    seed : int, keyword-only
        Image ``k`` uses seed ``seed + k``; one more seed (``seed + len(levels)``) warms the renderer up.
        (The renderer derives its pass seeds from these with a SeedSequence, so they are independent.)
    variant : str, keyword-only
        Mitsuba variant (``auto`` lets the renderer choose).
    metric : callable, keyword-only, optional
        ``metric(reference_total, test_total) -> float``; default the comparison module's relMSE
        (:func:`harness.metrics.relmse`, which compare_frames uses for ``total.relmse``).
    renderer : Renderer, keyword-only, optional
        A Mitsuba renderer to reuse; default one is created (and closed).
    identity : dict, keyword-only, optional
        Stored in the curve for cache checks.
    progress : callable, keyword-only, optional
        ``progress(done, total)`` after each image.
    """
    if metric is None:
        from harness.metrics import relmse as metric
    levels = curve_levels(max_spp)
    own = renderer is None
    if own:
        from renderers.registry import create_renderer

        renderer = create_renderer("mitsuba")
    try:
        ref_total = reference.images["total"]
        # warm-up (JIT compilation, scene upload) so the first point's time is a render time
        renderer.render(scene, config={"spp": 2, "seed": seed + len(levels), "variant": variant})
        errs, secs, seeds, device = [], [], [], ""
        for k, spp in enumerate(levels):
            image, sec, device = _render_level(renderer, scene, spp, seed + k, variant)
            errs.append(float(metric(ref_total, image)))
            secs.append(sec)
            seeds.append(seed + k)
            if progress is not None:
                progress(k + 1, len(levels))
    finally:
        if own:
            renderer.close()
    return SppCurve(spp=levels, error=errs, seconds=secs, seeds=seeds, identity=identity, device=device)


def _render_level(renderer, scene, spp: int, seed: int, variant: str):
    """``(total image at spp samples, its render seconds, device)``.

    The reference renderer needs spp >= 2 (it splits samples into two halves,
    ``frame.aux['halves']``); a 1-spp image is the first half of a 2-spp render.
    """
    fr = renderer.render(scene, config={"spp": max(2, spp), "seed": seed, "variant": variant})
    if spp == 1:
        return fr.aux["halves"]["total"][0], render_seconds(fr, halves=(0,)), fr.device
    return fr.images["total"], render_seconds(fr), fr.device


def render_seconds(frame, *, halves: tuple[int, ...] = (0, 1)) -> float:
    """Seconds the reference renderer spent on the *total* image of ``frame``.

    The Mitsuba renderer times each half's passes per component
    (``timings_ms['half<h>.total']``, ``['half<h>.direct']``); a plain path tracer
    producing only the total image would not render the direct-only pass, so only
    the ``total`` passes of the used ``halves`` count.  Frames without those keys
    (other renderers) count their whole ``total_ms``.
    """
    keys = [f"half{h}.total" for h in halves]
    if all(k in frame.timings_ms for k in keys):
        return float(sum(frame.timings_ms[k] for k in keys)) / 1000.0
    return float(frame.total_ms) / 1000.0
