"""The CI regression gate (``lrsm gate``): suite, committed references, baselines, verdicts, statistics."""
from .baselines import read_baselines, render_baselines
from .references import MissingReferenceError, StaleReferenceError, STALE_MESSAGE, load_committed
from .run import GateResult, run_gate
from .statistics import ConsistencyResult, consistency_test
from .suite import GateSuite, job_name, load_suite
from .verdict import Check, Tolerance, judge

__all__ = [
    "read_baselines", "render_baselines",
    "MissingReferenceError", "StaleReferenceError", "STALE_MESSAGE", "load_committed",
    "GateResult", "run_gate",
    "ConsistencyResult", "consistency_test",
    "GateSuite", "job_name", "load_suite",
    "Check", "Tolerance", "judge",
]
