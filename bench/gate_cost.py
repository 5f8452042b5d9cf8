"""Run-to-run spread of the gate's cost ratio ``cost.vs_direct``: the measurement its tolerance comes from.

Runs the gate's cost protocol (:mod:`harness.gate.run`: per scene, every job renders once as warm-up,
then ``--rounds`` rounds render every job once in turn; cost = median over rounds of job frame /
direct-only frame of the same round, clock = the suite's ``cost_clock``) ``--repeats`` times in one
process, and prints per job the ratio of each repetition, its spread ``(max - min) / median`` and the
largest deviation from the median.  The suite's ``cost.vs_direct`` tolerance must exceed that deviation
(no false alarms) and stay below 25 % (a 25 % regression fails).

    .venv/bin/python bench/gate_cost.py [--suite gate/suite.toml] [--repeats 5] [--rounds 5] [--no-sponza]

Timings on this project's shared 2-core machine are disturbed by other processes: say so with the numbers.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

__all__ = ["main", "protocol"]


def protocol(jobs: dict, scene, *, rounds: int, clock: str, base: str) -> dict[str, float]:
    """One run of the gate's cost protocol on one scene: renderer name -> median per-round ratio to ``base``."""
    from harness.gate.run import frame_cost_ms

    for r, knobs in jobs.values():  # warm-up
        r.render(scene, config=dict(knobs))
    ms = {n: [] for n in jobs}
    for _ in range(rounds):
        for n, (r, knobs) in jobs.items():
            ms[n].append(frame_cost_ms(r, scene, knobs, clock)[0])
    return {n: statistics.median(a / b for a, b in zip(ms[n], ms[base])) for n in jobs if n != base}


def main(argv=None) -> int:
    from harness.gate.suite import load_suite
    from renderers.registry import create_renderer
    from scenes.loader import load_scene

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", default="gate/suite.toml")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=None, help="default: the suite's timing_repeats")
    ap.add_argument("--no-sponza", action="store_true")
    ap.add_argument("--scene", action="append", default=[], help="only these scenes (repeatable)")
    args = ap.parse_args(argv)
    suite = load_suite(args.suite)
    rounds = args.rounds or suite.timing_repeats
    renderers = {r.name: (create_renderer(r.name), dict(r.configs[0])) for r in suite.run.renderers}
    print(f"cost protocol: {rounds} rounds after 1 warm-up, clock={suite.cost_clock}, {args.repeats} repeats, "
          f"LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', 'default')}, "
          f"load average at start {os.getloadavg()[0]:.1f}")
    print("| job | ratios (one per repeat) | median | spread (max-min)/median | max dev from median |")
    print("|---|---|---|---|---|")
    worst = 0.0
    t0 = time.perf_counter()
    try:
        for spec in suite.run.scenes:
            if (args.no_sponza and spec.name == "sponza") or (args.scene and spec.name not in args.scene):
                continue
            try:
                scene = load_scene(spec.source, size=spec.size)
            except Exception as exc:  # an optional asset missing
                print(f"| {spec.name} | skipped: {exc} | | | |")
                continue
            runs = [protocol(renderers, scene, rounds=rounds, clock=suite.cost_clock, base=suite.cost_base)
                    for _ in range(args.repeats)]
            for n in runs[0]:
                v = [r[n] for r in runs]
                med = statistics.median(v)
                dev = max(abs(x - med) for x in v) / med
                worst = max(worst, dev)
                print(f"| {spec.name}/{n} | {', '.join(f'{x:.2f}' for x in v)} | {med:.2f} | "
                      f"{(max(v) - min(v)) / med:.1%} | {dev:.1%} |")
    finally:
        for r, _ in renderers.values():
            r.close()
    print(f"\nlargest deviation from the median: {worst:.1%}; {time.perf_counter() - t0:.0f} s; "
          f"load average at end {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
