"""Benchmark of the LRSM ``gather_scale`` knob (half/quarter-resolution gather + joint bilateral upsample).

For Cornell 320x180 and Sponza 160x90 (one GLContext, renderers from ``renderers.registry``), every
``gather_scale`` in (1, 2, 4): median of ``--frames`` warm frames (after one warm-up frame) of the
frame time (sum of ``Frame.timings_ms``), of ``lrsm.gather`` and of ``lrsm.upsample``; and the image
change: indirect relMSE of each scale against scale 1, and against the Mitsuba reference
(``harness.references.get_reference(scene, spp=256, seed=0)``, cached).  Prints a Markdown table.

    .venv/bin/python bench/gather_scale.py [--frames 3] [--no-sponza]
"""
from __future__ import annotations

import argparse
import statistics

__all__ = ["main", "SCALES", "CASES"]

#: The knob's values, in table order.
SCALES = (1, 2, 4)
#: (scene, width, height) measured.
CASES = (("cornell", 320, 180), ("sponza", 160, 90))
#: Reference samples per pixel and seed (the task's setting).
REFERENCE_SPP = 256
REFERENCE_SEED = 0


def measure(renderer, scene, *, scale: int, frames: int, base_config: dict):
    """Render one warm-up + ``frames`` frames; return (median frame ms, median gather ms, median upsample ms, indirect)."""
    cfg = dict(base_config, gather_scale=scale)
    renderer.render(scene, config=cfg)
    totals, gathers, ups = [], [], []
    frame = None
    for _ in range(frames):
        frame = renderer.render(scene, config=cfg)
        t = frame.timings_ms
        totals.append(sum(t.values()))
        gathers.append(t.get("lrsm.gather", 0.0))
        ups.append(t.get("lrsm.upsample", 0.0))
    return statistics.median(totals), statistics.median(gathers), statistics.median(ups), frame.images["indirect"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=3, help="warm frames per setting (median), >= 3")
    parser.add_argument("--no-sponza", action="store_true", help="skip Sponza")
    args = parser.parse_args(argv)

    from harness.metrics import relmse
    from harness.references import get_reference
    from renderers.gl.context import GLContext
    from renderers.registry import create_renderer
    from scenes import load_scene
    from scenes.errors import AssetNotFoundError

    gl = GLContext()
    renderer = create_renderer("lrsm", gl_context=gl)
    rows = []
    for name, w, h in CASES:
        if name == "sponza" and args.no_sponza:
            continue
        try:
            scene = load_scene(name, size=(w, h))
        except AssetNotFoundError as exc:
            print(f"skipping {name}: {exc}")
            continue
        ref = get_reference(scene, spp=REFERENCE_SPP, seed=REFERENCE_SEED)[0].images["indirect"]
        results = {s: measure(renderer, scene, scale=s, frames=args.frames, base_config={}) for s in SCALES}
        full = results[1][3]
        for s in SCALES:
            total, gather, up, ind = results[s]
            rows.append((f"{name} {w}x{h}", s, total, gather, up, results[1][0] / total,
                         results[1][1] / gather, relmse(full, ind).value, relmse(ref, ind).value))
    renderer.close()
    print(f"LRSM gather_scale (default config otherwise, llvmpipe), median of {args.frames} warm frames; "
          f"reference Mitsuba {REFERENCE_SPP} spp seed {REFERENCE_SEED}")
    print()
    print("| scene | gather_scale | frame ms | lrsm.gather ms | lrsm.upsample ms | frame speed-up | gather speed-up "
          "| indirect relMSE vs scale 1 | indirect relMSE vs Mitsuba |")
    print("|---|---|---|---|---|---|---|---|---|")
    for scene_name, s, total, gather, up, fsu, gsu, r1, rref in rows:
        print(f"| {scene_name} | {s} | {total:.1f} | {gather:.1f} | {up:.1f} | {fsu:.2f}x | {gsu:.2f}x "
              f"| {r1:.2e} | {rref:.4f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
