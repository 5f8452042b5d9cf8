"""``lrsm bench``: frame-time benchmarks of the GL techniques and the Mitsuba reference.

Layers: :mod:`.suite` (what to measure), :mod:`.geometry` (subdivided scene variants),
:mod:`.measure` (warm-up, repeats, median and spread per pass), :mod:`.runner` (one GL
context, the cases, Mitsuba seconds per spp, equal quality), :mod:`.derived` (ratios and
log-log scaling exponents), :mod:`.tables` (CSV / JSON / Markdown / text) and :mod:`.plots`.
"""
from .derived import Derived, Exponent, derive_all, fit_exponent, ratio
from .measure import Measurement, Stats, measure_renderer, summarize
from .runner import BenchResult, RunOptions, run_suite
from .suite import BenchCase, Suite, build_suite

__all__ = [
    "Derived", "Exponent", "derive_all", "fit_exponent", "ratio",
    "Measurement", "Stats", "measure_renderer", "summarize",
    "BenchResult", "RunOptions", "run_suite",
    "BenchCase", "Suite", "build_suite",
]
