"""Repeat frames after a warm-up and summarise each pass by a median and a robust spread.

A benchmark frame's time is the sum of its GPU-synchronised passes
(``Frame.timings_ms``: ``ctx.finish()`` + ``perf_counter`` on llvmpipe, GL timer
queries on a GPU); the wall-clock time of the whole ``render()`` call (Python
overhead, readback and the synchronisation included) is kept beside it.  The
first ``warmup`` frames of a case are discarded: they compile shaders and
allocate textures for a new configuration or size.

Spread is given two ways, both robust to the occasional frame slowed by another
process on a shared machine: the interquartile range (IQR, ``q3 - q1`` with
linear interpolation, numpy's default) and the median absolute deviation (MAD,
unscaled).
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Stats", "Measurement", "summarize", "measure_renderer", "TOTAL", "WALL"]

#: Name of the summed-pass frame time in :attr:`Measurement.passes`.
TOTAL = "total"
#: Name of the wall-clock time of the ``render()`` call in :attr:`Measurement.passes`.
WALL = "wall"


@dataclass(frozen=True)
class Stats:
    """Summary of repeated measurements of one quantity (milliseconds for times).

    Attributes
    ----------
    n : int
        Number of samples (>= 1).
    median, q1, q3, min, max : float
        Order statistics (quartiles by linear interpolation).
    iqr : float
        ``q3 - q1`` (>= 0).
    mad : float
        Median absolute deviation from the median (unscaled, >= 0).
    """

    n: int
    median: float
    q1: float
    q3: float
    iqr: float
    mad: float
    min: float
    max: float

    @property
    def relative_spread(self) -> float:
        """``iqr / median`` (NaN for a zero median): how noisy the quantity was."""
        return self.iqr / self.median if self.median > 0 else math.nan

    def to_dict(self) -> dict:
        return {"n": self.n, "median": self.median, "q1": self.q1, "q3": self.q3, "iqr": self.iqr,
                "mad": self.mad, "min": self.min, "max": self.max}


def summarize(values: Sequence[float]) -> Stats:
    """Median, quartiles, IQR and MAD of ``values``.

    Parameters
    ----------
    values : sequence of float
        At least one finite value.

    Raises
    ------
    ValueError
        Empty input or a non-finite value (a broken timer must not become a median).
    """
    a = np.asarray(list(values), dtype=np.float64)
    if a.size == 0:
        raise ValueError("summarize() needs at least one value")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"summarize() got non-finite values: {a.tolist()}")
    q1, med, q3 = (float(v) for v in np.percentile(a, [25.0, 50.0, 75.0]))
    mad = float(np.median(np.abs(a - med)))
    return Stats(n=int(a.size), median=med, q1=q1, q3=q3, iqr=q3 - q1, mad=mad,
                 min=float(a.min()), max=float(a.max()))


@dataclass
class Measurement:
    """Timings of one case: every pass over the timed frames.

    Attributes
    ----------
    passes : dict
        Pass name -> :class:`Stats` of its milliseconds, in the renderer's pass order, plus
        :data:`TOTAL` (sum of the passes of each frame) and :data:`WALL` (``render()`` wall clock).
    samples : dict
        Pass name -> the raw milliseconds of each timed frame (same keys as ``passes``).
    warmup_ms : list of float
        Wall-clock milliseconds of each discarded warm-up frame.
    stats : dict
        ``Frame.stats`` of the last frame (e.g. ``gpu_bytes``).
    device : str
        ``Frame.device`` (GL renderer string or Mitsuba variant).
    frame : Frame or None
        The last timed frame (for quality metrics), when ``keep_frame`` was set.
    """

    passes: dict
    samples: dict
    warmup_ms: list
    stats: dict = field(default_factory=dict)
    device: str = ""
    frame: object = None

    @property
    def repeats(self) -> int:
        return self.passes[TOTAL].n

    @property
    def total(self) -> Stats:
        return self.passes[TOTAL]


def measure_renderer(render: Callable[[], object], *, warmup: int = 1, repeats: int = 5,
                     min_repeats: int = 3, budget_s: float | None = None, keep_frame: bool = False,
                     clock: Callable[[], float] = time.perf_counter) -> Measurement:
    """Call ``render()`` ``warmup`` times (discarded), then up to ``repeats`` timed times.

    Parameters
    ----------
    render : callable
        ``render() -> Frame``; e.g. ``lambda: renderer.render(scene, config=cfg)``.
    warmup : int, keyword-only
        Discarded frames first (>= 0).
    repeats : int, keyword-only
        Most timed frames (>= 1).
    min_repeats : int, keyword-only
        Fewest timed frames; once this many are done, repeating stops when the case has
        used ``budget_s`` (warm-up included).  Clipped to ``repeats``.
    budget_s : float, keyword-only, optional
        Seconds a case may take before it stops at ``min_repeats``; None = always ``repeats``.
    keep_frame : bool, keyword-only
        Keep the last timed frame in :attr:`Measurement.frame`.
    clock : callable, keyword-only
        Seconds counter (a parameter so tests can drive it).

    Returns
    -------
    Measurement

    Raises
    ------
    ValueError
        ``warmup < 0``, ``repeats < 1`` or ``min_repeats < 1``.
    """
    if warmup < 0 or repeats < 1 or min_repeats < 1:
        raise ValueError(f"need warmup >= 0, repeats >= 1, min_repeats >= 1; got {warmup}, {repeats}, {min_repeats}")
    min_repeats = min(min_repeats, repeats)
    start = clock()
    warm_ms = []
    for _ in range(warmup):
        t0 = clock()
        render()
        warm_ms.append((clock() - t0) * 1e3)
    per_pass: dict[str, list[float]] = {}
    totals, walls = [], []
    frame = None
    for i in range(repeats):
        if i >= min_repeats and budget_s is not None and clock() - start >= budget_s:
            break
        t0 = clock()
        frame = render()
        walls.append((clock() - t0) * 1e3)
        timings: Mapping[str, float] = frame.timings_ms
        for name in timings:
            per_pass.setdefault(name, [math.nan] * i)
        for name, vals in per_pass.items():
            vals.append(float(timings.get(name, 0.0)))
        totals.append(float(sum(timings.values())))
    samples = {name: [0.0 if math.isnan(v) else v for v in vals] for name, vals in per_pass.items()}
    samples[TOTAL] = totals
    samples[WALL] = walls
    passes = {name: summarize(vals) for name, vals in samples.items()}
    return Measurement(passes=passes, samples=samples, warmup_ms=warm_ms, stats=dict(frame.stats),
                       device=str(frame.device), frame=frame if keep_frame else None)
