"""What folding the knob uniforms into constants (renderers/gl/variants.py) does to each technique's cost.

For each scene, every technique renders with folded programs and with uniform ("uber-shader")
programs, interleaved in one process: one warm-up frame of each, then ``--rounds`` rounds in which each
(technique, folded/unfolded) renders one frame.  Prints per technique the median frame ms of both, the
median over rounds of the per-round ratio folded / unfolded with its range, the same for the
technique's most expensive pass, and whether the two images are bit for bit equal (they must be:
``tests/test_program_variants.py``).

    .venv/bin/python bench/constant_folding.py [--scenes cornell sponza] [--size 320x180] [--rounds 5]
"""
from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

__all__ = ["main", "measure"]

TECHNIQUES = ("lrsm", "vct", "rsm")


def measure(scene_name: str, *, size, rounds: int, techniques=TECHNIQUES) -> list[dict]:
    from renderers.gl.variants import folding
    from renderers.registry import create_renderer
    from scenes import load_scene

    scene = load_scene(scene_name, size=size)
    rs = {t: create_renderer(t) for t in techniques}
    rows = {(t, f): {"ms": [], "passes": []} for t in techniques for f in (True, False)}
    images = {}
    try:
        for (t, f) in rows:  # warm-up: compiles both program kinds
            with folding(f):
                images[(t, f)] = rs[t].render(scene).images["indirect"]
        for i in range(rounds):
            order = list(rows)
            order = order[i % len(order):] + order[:i % len(order)]  # rotate: load hits all alike
            for (t, f) in order:
                with folding(f):
                    fr = rs[t].render(scene)
                rows[(t, f)]["ms"].append(sum(fr.timings_ms.values()))
                rows[(t, f)]["passes"].append(dict(fr.timings_ms))
    finally:
        for r in rs.values():
            r.close()
    out = []
    for t in techniques:
        a, b = rows[(t, True)], rows[(t, False)]
        ratio = [x / y for x, y in zip(a["ms"], b["ms"])]
        top = max(b["passes"][0], key=lambda k: b["passes"][0][k])
        pr = [x[top] / y[top] for x, y in zip(a["passes"], b["passes"])]
        out.append({"scene": scene_name, "technique": t, "folded_ms": statistics.median(a["ms"]),
                    "uniform_ms": statistics.median(b["ms"]), "ratio": statistics.median(ratio),
                    "ratio_lo": min(ratio), "ratio_hi": max(ratio), "pass": top,
                    "pass_folded_ms": statistics.median(x[top] for x in a["passes"]),
                    "pass_uniform_ms": statistics.median(x[top] for x in b["passes"]),
                    "pass_ratio": statistics.median(pr), "pass_lo": min(pr), "pass_hi": max(pr),
                    "identical": bool(np.array_equal(images[(t, True)], images[(t, False)]))})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs="+", default=["cornell", "sponza"])
    ap.add_argument("--size", default="320x180")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args(argv)
    w, h = (int(v) for v in args.size.lower().split("x"))
    from harness.provenance import cpu_description
    from renderers.gl.context import GLContext

    print(f"Folded vs uniform programs ({GLContext.shared().renderer_string} on {cpu_description()}), {w}x{h}, median of {args.rounds} "
          "interleaved rounds in one process; ratio = folded / uniform per round, median [min, max]\n")
    print("| scene | technique | folded ms | uniform ms | frame ratio | heaviest pass | pass folded / uniform ms | "
          "pass ratio | same image |")
    print("|---|---|---|---|---|---|---|---|---|")
    from scenes.errors import AssetNotFoundError

    for sc in args.scenes:
        try:
            rows = measure(sc, size=(w, h), rounds=args.rounds)
        except AssetNotFoundError as exc:
            print(f"| {sc} | skipped: {exc} | | | | | | | |")
            continue
        for r in rows:
            print(f"| {sc} | {r['technique']} | {r['folded_ms']:.0f} | {r['uniform_ms']:.0f} | "
                  f"{r['ratio']:.2f} [{r['ratio_lo']:.2f}, {r['ratio_hi']:.2f}] | {r['pass']} | "
                  f"{r['pass_folded_ms']:.0f} / {r['pass_uniform_ms']:.0f} | {r['pass_ratio']:.2f} "
                  f"[{r['pass_lo']:.2f}, {r['pass_hi']:.2f}] | {'yes' if r['identical'] else 'NO'} |", flush=True)
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
