"""Batch evaluation (``lrsm run``): run configs, jobs, the resumable result store, executors, the runner."""
from .config import DEFAULT_CONFIG, RunConfig, load_run_config, parse_run_config
from .executors import EXECUTORS, Executor, InProcessExecutor, create_executor
from .jobs import JobSpec, expand_jobs, job_hash
from .runner import BatchError, RunPlan, RunResult, build_table, plan_run, run_batch
from .store import RunStore, safe_name

__all__ = [
    "DEFAULT_CONFIG", "RunConfig", "load_run_config", "parse_run_config",
    "EXECUTORS", "Executor", "InProcessExecutor", "create_executor",
    "JobSpec", "expand_jobs", "job_hash",
    "BatchError", "RunPlan", "RunResult", "build_table", "plan_run", "run_batch",
    "RunStore", "safe_name",
]
