"""The CI regression gate (``lrsm gate``): suite, committed references + fingerprint, baselines, verdicts, noise, statistics."""
from .baselines import read_baselines, render_baselines
from .fingerprint import fingerprint_diff, reference_fingerprint
from .noise import metric_noise
from .references import (MissingReferenceError, ReferenceDriftError, StaleReferenceError, STALE_MESSAGE, check_sample,
                         load_committed)
from .run import GateResult, run_gate
from .statistics import ConsistencyResult, consistency_test
from .suite import GateSuite, job_name, load_suite
from .verdict import Check, Tolerance, judge

__all__ = [
    "read_baselines", "render_baselines",
    "fingerprint_diff", "reference_fingerprint", "metric_noise",
    "MissingReferenceError", "ReferenceDriftError", "StaleReferenceError", "STALE_MESSAGE", "check_sample",
    "load_committed",
    "GateResult", "run_gate",
    "ConsistencyResult", "consistency_test",
    "GateSuite", "job_name", "load_suite",
    "Check", "Tolerance", "judge",
]
