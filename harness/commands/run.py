"""``lrsm run [CONFIG.toml]``: batch evaluation of techniques against the Mitsuba reference.

With no file it runs ``harness/configs/default.toml`` (Cornell + Sponza, the
paper's LRSM configuration with a small sweep, RSM, VCT and direct-only).
Everything is validated before anything renders; finished jobs are skipped,
so an interrupted run is resumed by running the same command again.
"""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from .common import add_size_arg

__all__ = ["add_parser", "run"]


def add_parser(sub):
    p = sub.add_parser(
        "run", help="batch-evaluate techniques against the Mitsuba reference (resumable)",
        description="Run every (scene, renderer, configuration) job of a run config, compare each with the "
        "Mitsuba one-bounce reference and write reports/<name>/results.{csv,parquet}. Finished jobs are "
        "skipped: rerun the same command to resume an interrupted run. The config schema is documented in "
        "harness/configs/default.toml.")
    p.add_argument("config", nargs="?", default=None, metavar="CONFIG.toml",
                   help="run config (default: harness/configs/default.toml)")
    p.add_argument("--out", default="reports", metavar="DIR",
                   help="output root; the run goes to DIR/<name>/ (default: reports/ in the current folder)")
    p.add_argument("--name", default=None, help="run name (default: the config's 'name')")
    add_size_arg(p)
    p.add_argument("--spp", type=int, default=None, metavar="N", help="reference samples per pixel (overrides the config; the equal-quality cap is lowered to "
                   "spp/4 when it would be higher)")
    p.add_argument("--force", action="store_true", help="recompute finished jobs and spp curves")
    p.add_argument("--cache-dir", default=None, metavar="DIR",
                   help="reference cache folder (default: the config's reference.cache_dir, else the cache "
                   "`lrsm reference` and `lrsm parity` share: $LRSM_CACHE/references or ~/.cache/lrsm/references)")
    p.add_argument("--executor", default="inprocess", choices=("inprocess", "pool", "dask"),
                   help="where jobs run: inprocess (default), pool (local worker processes) or dask (Dask "
                   "distributed: a local cluster, or the scheduler given by --scheduler; see docs/CLUSTER.md)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of --executor pool or of the local Dask cluster (default: CPU count)")
    p.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                   help="with --executor dask: address of a running Dask scheduler (its workers started with "
                   "--nthreads 1) instead of a local cluster")
    p.add_argument("--fail-fast", action="store_true", help="stop at the first failed job")
    p.add_argument("--wait", action="store_true",
                   help="if another lrsm run writes the same run folder, wait for it to finish (default: refuse, "
                   "naming its PID; a lock left by a killed run is taken over)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


class _Bar:
    """tqdm over jobs (stderr) fed by the runner's progress events."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self.bar = None

    def __call__(self, event: str, info: dict) -> None:
        if event == "warning":
            self.write(f"lrsm run: warning: {info['message']}")
        elif event == "plan":
            self.write(f"lrsm run: {info['jobs']} jobs over {len(info['scenes'])} scene(s) "
                       f"({', '.join(info['scenes'])}); {info['done']} already finished")
            if self.enabled:
                from tqdm import tqdm

                self.bar = tqdm(total=info["jobs"], unit="job", file=sys.stderr, dynamic_ncols=True)
        elif event == "reference":
            self.write(f"lrsm run: reference '{info['scene']}' "
                       f"{'from cache' if info['hit'] else 'rendered'} ({info['seconds']:.1f} s)")
        elif event == "curve" and info["done"] == info["total"]:
            self.write(f"lrsm run: equal-quality spp curve for '{info['scene']}' measured")
        elif event == "cost":
            self.write(f"lrsm run: interleaved cost of '{info['scene']}' ({info['rounds']} rounds)")
        elif event in ("job_skip", "job_done", "job_failed"):
            if event == "job_failed":
                self.write(f"lrsm run: job {info['job'].job_id} failed: {info['error']}")
            if self.bar is not None:
                self.bar.update(1)
                self.bar.set_postfix_str(info["job"].job_id[-40:], refresh=False)

    def write(self, msg: str) -> None:
        if self.bar is not None:
            self.bar.write(msg, file=sys.stderr)
        else:
            print(msg, file=sys.stderr)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def run(args) -> int:
    from harness.batch import BatchError, RunStore, create_executor, load_run_config, run_batch
    from harness.batch.lock import RunLockedError, run_lock
    from scenes.errors import ConfigError, DiskError
    from harness.confine import check_output_root

    config = load_run_config(Path(args.config) if args.config else None, name=args.name,
                             size=args.size, spp=args.spp)
    check_output_root(Path(args.out))
    executor = create_executor(args.executor, workers=args.workers, scheduler=args.scheduler)  # options checked
    bar = _Bar(enabled=not args.no_progress)
    try:
        with run_lock(RunStore(Path(args.out), config.name).root, wait=args.wait,
                      note=lambda m: bar.write(f"lrsm run: {m}")):  # held through the report below
            return _run_locked(args, config, bar, BatchError, executor, run_batch)
    except (RunLockedError, DiskError, ConfigError):  # refused before run_batch took the executor over
        executor.close()  # idempotent; the lock is held, or the run folder cannot be created or written
        raise


def _run_locked(args, config, bar, BatchError, executor, run_batch) -> int:
    failed = None
    try:
        result = run_batch(config, out_dir=Path(args.out), force=args.force, executor=executor,
                           cache_dir=args.cache_dir,
                           progress=bar, fail_fast=args.fail_fast, lock=False)
    except BatchError as exc:
        failed, result = exc, exc.result
    finally:
        bar.close()
    print(f"lrsm run: {len(result.computed)} jobs computed, {len(result.skipped)} skipped (already finished), "
          f"{len(result.failed)} failed")
    print(f"results: {result.run_dir / 'results.csv'}")
    print(f"results: {result.run_dir / 'results.parquet'}")
    status = 0
    if importlib.util.find_spec("harness.report") is not None:
        import harness.report as report

        if hasattr(report, "write_report"):
            try:
                print(f"report: {report.write_report(result.run_dir)}")
            except Exception as exc:  # the results above are written; a report bug must not hide them
                from scenes.errors import DiskError

                if isinstance(exc, DiskError):  # a full / read-only disk: exit status 3, path and fix named
                    raise
                print(f"lrsm run: error: the HTML report failed ({type(exc).__name__}: {exc}); the results "
                      f"are complete, run 'lrsm report {result.run_dir}' once it is fixed", file=sys.stderr)
                status = 1
    if failed is not None:
        print(f"lrsm run: error: {failed}", file=sys.stderr)
        return failed.exit_code
    return status
