"""Print cost ratios between techniques from interleaved frames, and their run-to-run spread.

Usage::

    .venv/bin/python bench/cost_ratios.py --scene cornell --size 96x72 --techniques direct rsm lrsm --trials 3

Each trial renders every technique ``--rounds`` times round-robin in this one process (after
``--warmup`` discarded frames each; :func:`harness.perf.interleaved.interleaved_frames`) and
takes the median of the per-round ratios to the ``--baseline``.  The same is done with the
techniques timed one after the other (:func:`~harness.perf.interleaved.sequential_frames`).
The table gives, per technique, each trial's median ratio and the trials' spread
(max / min - 1): the run-to-run spread a cost tolerance must allow.  On a shared machine the
absolute frame times swing with the other processes' load; compare the ratios.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from harness.perf.interleaved import cost_ratios, interleaved_frames, sequential_frames  # noqa: E402
from renderers.registry import create_renderer  # noqa: E402
from scenes import load_scene  # noqa: E402

__all__ = ["main"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default="cornell")
    p.add_argument("--size", default="96x72")
    p.add_argument("--techniques", nargs="+", default=["direct", "rsm", "lrsm"])
    p.add_argument("--baseline", default=None, help="default: the first technique")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--warmup", type=int, default=1)
    p.add_argument("--trials", type=int, default=3)
    a = p.parse_args(argv)
    w, h = (int(v) for v in a.size.lower().split("x"))
    scene = load_scene(a.scene, size=(w, h))
    base = a.baseline or a.techniques[0]
    rs = {t: create_renderer(t) for t in a.techniques}
    try:
        renders = {t: (lambda r=r: r.render(scene)) for t, r in rs.items()}
        res = {"interleaved": [], "sequential": []}
        for trial in range(a.trials):
            res["interleaved"].append(cost_ratios(interleaved_frames(renders, warmup=a.warmup, rounds=a.rounds), base))
            res["sequential"].append(cost_ratios(sequential_frames(renders, warmup=a.warmup, rounds=a.rounds), base))
            print(f"trial {trial + 1}/{a.trials} done", flush=True)
    finally:
        for r in rs.values():
            r.close()
    print(f"\n{a.scene} {w}x{h}, cost ratio to {base} (median of {a.rounds} per-round ratios), {a.trials} trials\n")
    print(f"| technique | mode | {' | '.join(f'trial {i + 1}' for i in range(a.trials))} | spread (max/min-1) |")
    print("|---|---|" + "---|" * a.trials + "---|")
    for t in a.techniques:
        if t == base:
            continue
        for mode, trials in res.items():
            meds = [tr[t].median for tr in trials]
            print(f"| {t} | {mode} | " + " | ".join(f"{m:.3f}" for m in meds)
                  + f" | {max(meds) / min(meds) - 1:.1%} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
