"""Measured metrics vs reviewed baselines: direction-aware, per-metric tolerances.

A :class:`Tolerance` says which direction is *better* for a metric and how far
a value may move the other way before it is a regression::

    allowed slack = abs + rel * |baseline|
    better = "higher" (e.g. SSIM):   FAIL when measured < baseline - slack
    better = "lower"  (e.g. relMSE): FAIL when measured > baseline + slack

    better = "either" (e.g. a signed bias): FAIL when |measured - baseline| > slack

A move in the better direction by more than the slack still passes, but is
reported as ``improved`` (so the baseline can be tightened with
``lrsm gate --update``).  Every number comes from the suite or baseline file;
this module holds no thresholds.

A metric that is undefined (NaN) in the baseline, such as the leak fraction
of a reference without dark pixels, passes only while it stays undefined.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from scenes.errors import ConfigError

__all__ = [
    "Tolerance",
    "Check",
    "PASS",
    "IMPROVED",
    "FAIL",
    "NO_BASELINE",
    "NOT_MEASURED",
    "NOT_COMPARABLE",
    "FAILING",
    "judge",
    "judge_all",
    "sort_checks",
    "format_value",
]

def format_value(v, *, missing: str = "-") -> str:
    """A baseline or measured value for the gate's table and page: 6 significant digits, ``nan``, ``missing``."""
    if v is None:
        return missing
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    return f"{v:.6g}"


PASS = "pass"
IMPROVED = "improved"
FAIL = "FAIL"
#: The job/metric has no reviewed baseline: a new job must be reviewed (``--update``) before it gates.
NO_BASELINE = "FAIL:no-baseline"
#: The baseline names a metric this run did not produce (or produced NaN).
NOT_MEASURED = "FAIL:not-measured"
#: A cost check on another machine than the one its baseline was measured on (baselines ``meta.cost_machine``):
#: shown with both values, not judged (a software rasterizer's cost ratios move with the CPU).
NOT_COMPARABLE = "not comparable"
#: Verdicts that make the gate exit 1.
FAILING = frozenset({FAIL, NO_BASELINE, NOT_MEASURED})
_DIRECTIONS = ("higher", "lower", "either")


@dataclass(frozen=True)
class Tolerance:
    """How far a metric may move in its worse direction.

    Attributes
    ----------
    better : {"higher", "lower", "either"}
        The direction of an improvement; ``either``: a signed quantity (e.g. ``direct.bias_rel``)
        that may move neither way.
    abs : float
        Absolute slack, in the metric's unit (>= 0).
    rel : float
        Relative slack, a fraction of ``|baseline|`` (>= 0; 0.1 = 10 %).
    """

    better: str
    abs: float = 0.0
    rel: float = 0.0

    @classmethod
    def from_mapping(cls, data, *, source: str, key: str) -> "Tolerance":
        """Validate ``{"better": ..., "abs": ..., "rel": ...}`` from a suite or baseline file."""
        if not isinstance(data, dict):
            raise ConfigError(source, key, f"expected a table {{better = ..., abs = ..., rel = ...}}, got {data!r}")
        unknown = set(data) - {"better", "abs", "rel", "value"}
        if unknown:
            raise ConfigError(source, f"{key}.{sorted(unknown)[0]}", "unknown tolerance key",
                              "allowed: better, abs, rel (and value in a baseline file)")
        better = data.get("better")
        if better not in _DIRECTIONS:
            raise ConfigError(source, f"{key}.better", f"expected 'higher', 'lower' or 'either', got {better!r}",
                              'e.g. better = "lower" for an error metric')
        vals = {}
        for k in ("abs", "rel"):
            v = data.get(k, 0.0)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ConfigError(source, f"{key}.{k}", f"expected a finite number >= 0, got {v!r}")
            vals[k] = float(v)
        if vals["abs"] == 0.0 and vals["rel"] == 0.0:
            raise ConfigError(source, key, "tolerance is zero (abs = rel = 0): any noise would fail the gate",
                              "give abs and/or rel")
        return cls(better=better, abs=vals["abs"], rel=vals["rel"])

    def slack(self, baseline: float) -> float:
        """Allowed move in the worse direction, in the metric's unit."""
        return self.abs + self.rel * abs(baseline)

    def describe(self) -> str:
        """Short human form, e.g. ``"may rise <= 10% + 0.0001"``."""
        verb = {"higher": "may drop", "lower": "may rise", "either": "may move"}[self.better]
        parts = []
        if self.rel:
            parts.append(f"{self.rel * 100:g}%")
        if self.abs:
            parts.append(f"{self.abs:g}")
        return f"{verb} <= {' + '.join(parts)}"

    def to_dict(self) -> dict:
        return {"better": self.better, "abs": self.abs, "rel": self.rel}


@dataclass(frozen=True)
class Check:
    """One row of the gate table."""

    job: str
    metric: str
    baseline: float | None
    measured: float | None
    tolerance: Tolerance | None
    verdict: str

    @property
    def failed(self) -> bool:
        return self.verdict in FAILING

    def to_row(self) -> dict:
        return {
            "job": self.job,
            "metric": self.metric,
            "baseline": self.baseline,
            "measured": self.measured,
            "tolerance": self.tolerance.describe() if self.tolerance else "",
            "verdict": self.verdict,
        }


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def judge(job: str, metric: str, baseline: float | None, measured: float | None,
          tolerance: Tolerance | None) -> Check:
    """Verdict of one metric of one job (see the module docstring)."""
    if baseline is None or tolerance is None:
        return Check(job, metric, None, measured, tolerance, NO_BASELINE)
    if math.isnan(baseline):
        # undefined at baseline time (e.g. leak fraction of a reference without dark pixels): it must stay so
        undefined = isinstance(measured, float) and math.isnan(measured)
        return Check(job, metric, baseline, measured, tolerance, PASS if undefined else FAIL)
    if not _finite(measured):
        return Check(job, metric, baseline, measured, tolerance, NOT_MEASURED)
    slack = tolerance.slack(baseline)
    if tolerance.better == "either":
        verdict = FAIL if abs(measured - baseline) > slack else PASS
        return Check(job, metric, float(baseline), float(measured), tolerance, verdict)
    worse = (baseline - measured) if tolerance.better == "higher" else (measured - baseline)
    if worse > slack:
        verdict = FAIL
    elif -worse > slack:
        verdict = IMPROVED
    else:
        verdict = PASS
    return Check(job, metric, float(baseline), float(measured), tolerance, verdict)


def judge_all(measured: dict[str, dict[str, float]], baselines: dict[str, dict[str, tuple[float, Tolerance]]],
              *, jobs: list[str], failed_jobs=()) -> list[Check]:
    """Checks for every job in ``jobs``: each baseline metric, plus gated metrics without a baseline.

    Parameters
    ----------
    measured : dict
        job -> metric -> measured value (the gated metrics of this run).
    baselines : dict
        job -> metric -> (baseline value, tolerance), as read from the baseline file.
    jobs : list of str
        The jobs this run covers (a baseline job outside it is not judged).
    failed_jobs : collection of str, keyword-only
        Jobs that raised: each of their metrics is :data:`NOT_MEASURED`, whatever its baseline.
    """
    checks = []
    for job in jobs:
        base = baselines.get(job, {})
        got = measured.get(job, {})
        for metric in sorted(set(base) | set(got)):
            if job in failed_jobs:
                value, tol = base.get(metric, (None, None))
                checks.append(Check(job, metric, value, None, tol, NOT_MEASURED))
            elif metric in base:
                value, tol = base[metric]
                checks.append(judge(job, metric, value, got.get(metric), tol))
            else:
                checks.append(judge(job, metric, None, got.get(metric), None))
    return checks


def sort_checks(checks: list[Check]) -> list[Check]:
    """Failures first, then improvements, then passes; stable by job and metric within each group."""
    rank = {IMPROVED: 1, PASS: 2}
    return sorted(checks, key=lambda c: (0 if c.failed else rank.get(c.verdict, 3), c.job, c.metric))
