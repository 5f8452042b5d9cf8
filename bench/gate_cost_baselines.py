"""Record the gate's cost baselines as the median over separate processes (``cost.vs_<base>``).

One process's cost ratio is not the ratio of another on the same machine: on llvmpipe a job's ratio moved
by up to +-9 % between six gate processes run back to back (occluder/vct 5.97-6.88, cornell/lrsm 12.3-14.7),
while repeated rounds inside one process agree within a few per cent.  ``lrsm gate --update`` times one
process, so a baseline it writes can sit at the edge of that spread (one update wrote occluder/vct = 7.50
where the six processes' median was about 6.2).  This script runs ``lrsm gate SUITE --update`` in
``--processes`` separate processes, each on a copy of the suite's folder in a temporary directory (the
real baseline file is not touched by them), prints every job's ratio per process with the median, the
spread (max - min) / median and the largest deviation from the median, and with ``--write`` replaces the
cost values of the real baseline file by the medians and each cost tolerance by the suite's or, where wider,
1.5x that largest deviation (:func:`noise_rel`; ``lrsm gate --update`` keeps it; every other value and
tolerance is kept) and
records the machine they were measured on (``meta.cost_machine``: GL renderer and CPU; on another machine
the gate shows its cost checks as "not comparable" instead of judging them).

    .venv/bin/python bench/gate_cost_baselines.py [--suite gate/suite.toml] [--processes 5] [--write]

Review the printed diff before committing, as after ``lrsm gate --update``.
"""
from __future__ import annotations

import argparse
import math
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from harness.gate import baselines as bl  # noqa: E402
from harness.gate.verdict import Tolerance  # noqa: E402
from harness.gate.suite import load_suite  # noqa: E402

__all__ = ["main", "one_process", "noise_rel", "NOISE_MARGIN"]


#: A job's cost tolerance is at least this many times the largest deviation of one process from the median.
NOISE_MARGIN = 1.5


def noise_rel(max_dev: float, suite_rel: float) -> float:
    """The relative cost tolerance written for a job: the suite's, or NOISE_MARGIN x the largest deviation of one
    process's ratio from the median (rounded up to a whole per cent) where that is wider -- a check whose own
    between-process spread reaches its tolerance fails without a defect."""
    return max(float(suite_rel), math.ceil(NOISE_MARGIN * float(max_dev) * 100.0 - 1e-9) / 100.0)


def one_process(suite_file: Path, work: Path) -> tuple[dict[str, float], str]:
    """``lrsm gate --update`` on a copy of the suite's folder: (job -> recorded cost ratio, the machine it
    recorded as ``meta.cost_machine``)."""
    suite = load_suite(suite_file)
    copy = work / suite_file.parent.name
    shutil.copytree(suite_file.parent, copy)
    cmd = [sys.executable, "-m", "harness.cli", "gate", str(copy / suite_file.name), "--update", "--no-report",
           "--out", str(work / "out")]
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if res.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {res.returncode}:\n{res.stderr[-2000:]}")
    written, meta = bl.read_baselines(copy / suite.baselines.relative_to(suite_file.parent.resolve()))
    return ({job: m[suite.cost_metric][0] for job, m in written.items() if suite.cost_metric in m},
            str(meta.get(bl.COST_MACHINE_KEY, "")))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--suite", default="gate/suite.toml")
    ap.add_argument("--processes", type=int, default=5)
    ap.add_argument("--write", action="store_true", help="write the medians into the suite's baseline file")
    args = ap.parse_args(argv)
    if args.processes < 3:
        ap.error("--processes must be >= 3 (a median of fewer is no better than one process)")
    suite_file = Path(args.suite).resolve()
    suite = load_suite(suite_file)
    runs: list[dict[str, float]] = []
    machines = set()
    for i in range(args.processes):
        with tempfile.TemporaryDirectory(prefix="lrsm-gate-cost-") as tmp:
            costs, machine = one_process(suite_file, Path(tmp))
        runs.append(costs)
        machines.add(machine)
        print(f"process {i + 1}/{args.processes} done", file=sys.stderr, flush=True)
    if len(machines) != 1:
        raise SystemExit(f"the processes recorded different machines {sorted(machines)}: run them on one machine")
    (machine,) = machines
    print(f"measured on: {machine}")
    jobs = sorted(set().union(*runs))
    old, meta = bl.read_baselines(suite.baselines)
    suite_rel = suite.tolerances[suite.cost_metric].rel
    print(f"| job | {' | '.join(f'p{i + 1}' for i in range(len(runs)))} | median | spread | max dev | tolerance "
          f"| old baseline |")
    print("|---|" + "---|" * (len(runs) + 5))
    medians, rels = {}, {}
    for job in jobs:
        vals = [r[job] for r in runs if job in r]
        med = statistics.median(vals)
        medians[job] = med
        dev = max(abs(v / med - 1) for v in vals)
        rels[job] = noise_rel(dev, suite_rel)
        was = old.get(job, {}).get(suite.cost_metric, (None,))[0]
        print(f"| {job} | {' | '.join(f'{v:.4g}' for v in vals)} | {med:.4g} | {(max(vals) - min(vals)) / med:.1%} "
              f"| {dev:.1%} | {rels[job]:.0%} | {'-' if was is None else f'{was:.4g}'} |")
    if args.write:
        new = {job: dict(m) for job, m in old.items()}
        for job, med in medians.items():
            if job in new and suite.cost_metric in new[job]:
                tol = new[job][suite.cost_metric][1]
                new[job][suite.cost_metric] = (med, Tolerance(better=tol.better, abs=tol.abs, rel=rels[job]))
        meta = {**meta, bl.COST_MACHINE_KEY: machine}  # the costs hold on this machine only
        text = bl.render_baselines(new, meta=meta, suite_label=str(Path(args.suite)))
        old_text = suite.baselines.read_text(encoding="utf-8")
        label = suite.baselines.relative_to(ROOT) if suite.baselines.is_relative_to(ROOT) else suite.baselines
        print(bl.diff_text(old_text, text, path=str(label)) or "unchanged")
        bl.write_baselines(suite.baselines, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
