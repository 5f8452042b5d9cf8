"""Per-frame cost of a renderer over an animation sequence: prints tables (a benchmark, not a test).

One long-lived renderer renders every frame of each sequence ``--cycles`` times in
a row (after one discarded warm-up pass over the sequence, which compiles shaders
and allocates).  For each frame it reports the MEDIAN over the cycles of every
pass's time (ms), then the GL object count and GPU bytes after the frame, and
finally the cost trend over the sequence (least-squares slope / median, per frame:
0 = no growth; :func:`harness.temporal.time_trend`) and the counters' growth from
the first to the last frame render of the whole benchmark (0 = nothing leaks).
The LRSM rebuilds its layers every frame, so its per-frame cost is the full cost.

Usage::

    .venv/bin/python bench/sequence_cost.py [--renderers lrsm rsm vct]
        [--sequences cornell-spot-sweep cornell-box-move] [--size 160x120] [--cycles 3]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

DEFAULT_SEQUENCES = ["cornell-spot-sweep", "cornell-box-move"]
DEFAULT_RENDERERS = ["lrsm"]
#: Counters of Frame.stats (renderers/gl/base.py) whose growth is checked.
COUNTERS = ("gl_objects", "gpu_bytes", "scene_gpu_bytes")


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
        return w, h
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like WxH, got {text!r}") from None


def main(argv=None) -> int:
    import numpy as np

    from harness.temporal import time_trend
    from renderers.registry import create_renderer
    from scenes import load_scene

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--renderers", nargs="+", default=DEFAULT_RENDERERS)
    ap.add_argument("--sequences", nargs="+", default=DEFAULT_SEQUENCES)
    ap.add_argument("--size", type=_size, default=(160, 120))
    ap.add_argument("--cycles", type=int, default=3, help="timed passes over each sequence (median)")
    args = ap.parse_args(argv)
    for seq in args.sequences:
        base = load_scene(seq, size=args.size)
        scenes = [base.at_frame(t) for t in range(base.frame_count)]
        for name in args.renderers:
            r = create_renderer(name)
            try:
                for s in scenes:  # warm-up pass
                    first = r.render(s)
                first_stats = dict(first.stats)
                times: list[list[dict]] = [[] for _ in scenes]
                stats = []
                for _ in range(args.cycles):
                    for i, s in enumerate(scenes):
                        f = r.render(s)
                        times[i].append(dict(f.timings_ms, total=f.total_ms))
                        stats.append(dict(f.stats))
            finally:
                r.close()
            passes = list(times[0][0])
            print(f"\n{seq} / {name} at {args.size[0]}x{args.size[1]}, median of {args.cycles} cycles (ms)")
            print("frame " + " ".join(f"{p:>14}" for p in passes) + " " + " ".join(f"{c:>16}" for c in COUNTERS))
            med = []
            for i, ts in enumerate(times):
                m = {p: float(np.median([t[p] for t in ts])) for p in passes}
                med.append(m)
                last = stats[(args.cycles - 1) * len(scenes) + i]
                print(f"{i:>5} " + " ".join(f"{m[p]:14.1f}" for p in passes) + " "
                      + " ".join(f"{last[c]:16d}" for c in COUNTERS))
            frames = list(range(len(scenes)))
            print("trend " + " ".join(f"{time_trend(frames, [m[p] for m in med]):+14.3f}" for p in passes)
                  + "   (slope / median per frame)")
            print("growth after first warm-up frame -> last frame: "
                  + ", ".join(f"{c} {stats[-1][c] - first_stats[c]:+d}" for c in COUNTERS))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
