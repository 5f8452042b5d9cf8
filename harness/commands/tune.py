"""``lrsm tune CONFIG.toml``: equal-budget tuning of every technique, then a held-out evaluation.

Every technique gets the same number of evaluations (its default first, then seeded Sobol or
random points of its knob space) on the tuning scenes; the best of each becomes its ``tuned``
preset (``<out>/<name>/tuned-presets.toml``), which is then evaluated with the defaults on the
evaluation scenes.  Resumable: finished jobs are skipped, so rerun the same command after an
interruption.  Example: ``harness/configs/tune-small.toml``.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

__all__ = ["add_parser", "run"]


def add_parser(sub):
    p = sub.add_parser(
        "tune", help="equal-budget tuning of every technique + held-out evaluation (resumable)",
        description=__doc__.split("\n\n", 1)[1].split("\n\n")[0].replace("\n", " "))
    p.add_argument("config", metavar="CONFIG.toml", help="tuning config (e.g. harness/configs/tune-small.toml)")
    p.add_argument("--out", default="reports", metavar="DIR", help="output root; the run goes to DIR/<name>/")
    p.add_argument("--force", action="store_true", help="recompute finished jobs")
    p.add_argument("--cache-dir", default=None, metavar="DIR",
                   help="reference cache (default: the config's reference.cache_dir, else $LRSM_CACHE/references "
                   "or ~/.cache/lrsm/references)")
    return p


def _progress(event: str, info: dict) -> None:
    if event == "warning":
        print(f"lrsm tune: warning: {info['message']}", file=sys.stderr)
    elif event == "plan":
        print(f"lrsm tune: {info['jobs']} jobs over {', '.join(info['scenes'])}; {info['done']} already finished",
              file=sys.stderr)
    elif event == "job_failed":
        print(f"lrsm tune: job {info['job'].job_id} failed: {info['error']}", file=sys.stderr)


def run(args) -> int:
    from harness.tune import load_tune_config, run_tuning

    cfg = load_tune_config(Path(args.config))
    for w in cfg.warnings:
        print(f"lrsm tune: warning: {w}", file=sys.stderr)
    t0 = time.perf_counter()
    res = run_tuning(cfg, out_dir=Path(args.out), progress=_progress, force=args.force, cache_dir=args.cache_dir)
    for r, ch in res.chosen.items():
        knobs = ", ".join(f"{k}={v}" for k, v in ch["knobs"].items()) or "defaults"
        print(f"{r}: {res.evaluations_per_technique.get(r, 0)} evaluations, tuned {cfg.objective} "
              f"{ch['score']:.4g} ({knobs})")
    for w in res.warnings[len(cfg.warnings):]:
        print(f"lrsm tune: warning: {w}", file=sys.stderr)
    print(f"presets: {res.presets_path}")
    print(f"page: {res.page_path}")
    print(f"lrsm tune: {time.perf_counter() - t0:.0f} s")
    return 0
