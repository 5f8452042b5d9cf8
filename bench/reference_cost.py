"""What a Mitsuba reference costs on this machine: prints a table (a benchmark, not a test).

Default cases: Cornell 320x240 and Sponza 640x360 at 1024 spp each, with the
variant ``choose_variant()`` picks (``llvm_ad_rgb`` on the project's CPU
machines).  Each case is timed after a 2-spp warm-up render, so the JIT
compile is reported separately from the steady rendering cost.  A case whose
projected time (from a short probe render) exceeds ``--budget-s`` is measured
at ``--fallback-spp`` and extrapolated linearly in spp; the table says so.

Usage::

    .venv/bin/python bench/reference_cost.py [--cases cornell:320x240:1024 sponza:640x360:1024]
        [--variant auto] [--budget-s 480] [--fallback-spp 256]
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

DEFAULT_CASES = ["cornell:320x240:1024", "sponza:640x360:1024"]
#: spp of the probe render that projects a case's full cost (cheap, but long enough to time).
PROBE_SPP = 16
#: Default time budget per case: the task's "more than ~8 min" rule.
DEFAULT_BUDGET_S = 480.0


def _parse_case(text: str) -> tuple[str, int, int, int]:
    try:
        name, size, spp = text.split(":")
        w, h = (int(x) for x in size.lower().split("x"))
        return name, w, h, int(spp)
    except ValueError:
        raise argparse.ArgumentTypeError(f"case must look like SCENE:WxH:SPP, got {text!r}") from None


def _render(renderer, scene, spp: int, variant: str) -> tuple[float, float, object]:
    """Wall seconds, CPU seconds of this process (all threads) and the frame of one reference render."""
    t0, c0 = time.perf_counter(), time.process_time()
    frame = renderer.render(scene, config={"spp": spp, "seed": 0, "variant": variant})
    return time.perf_counter() - t0, time.process_time() - c0, frame


def run_case(name: str, w: int, h: int, spp: int, *, variant: str, budget_s: float, fallback_spp: int) -> dict:
    from renderers.mitsuba.renderer import MitsubaRenderer
    from scenes import load_scene

    t0 = time.perf_counter()
    scene = load_scene(name, size=(w, h))
    load_s = time.perf_counter() - t0
    with MitsubaRenderer() as r:
        warm_s, _, frame = _render(r, scene, 2, variant)  # scene build + JIT compile + 2 spp
        build_s = frame.timings_ms["build_scene"] / 1e3
        probe_s, _, _ = _render(r, scene, PROBE_SPP, variant)
        projected = probe_s * spp / PROBE_SPP
        measured_spp = spp if projected <= budget_s else min(spp, fallback_spp)
        load0 = os.getloadavg()[0]
        render_s, cpu_s, frame = _render(r, scene, measured_spp, variant)
        load1 = os.getloadavg()[0]
    full_s = render_s * spp / measured_spp
    return {
        "scene": name, "size": f"{w}x{h}", "spp": spp, "measured_spp": measured_spp,
        "variant": frame.device, "integrator": frame.stats["integrator"], "triangles": scene.triangle_count,
        "load_s": load_s, "build_s": build_s, "warmup_s": warm_s, "render_s": render_s, "full_s": full_s,
        "cpu_s": cpu_s, "cpu_full_s": cpu_s * spp / measured_spp, "loadavg": (load0, load1),
        "msamples_per_s": w * h * measured_spp * 2 / render_s / 1e6,  # direct + total renders
        "extrapolated": measured_spp != spp,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", nargs="+", type=_parse_case, default=[_parse_case(c) for c in DEFAULT_CASES],
                    metavar="SCENE:WxH:SPP", help=f"cases to time (default: {' '.join(DEFAULT_CASES)})")
    ap.add_argument("--variant", default="auto", help="Mitsuba variant (default: auto)")
    ap.add_argument("--budget-s", type=float, default=DEFAULT_BUDGET_S,
                    help="measure at --fallback-spp and extrapolate when the projected time exceeds this (s)")
    ap.add_argument("--fallback-spp", type=int, default=256, help="spp measured for over-budget cases")
    args = ap.parse_args(argv)

    import drjit
    import mitsuba

    print(f"# Mitsuba reference cost: mitsuba {mitsuba.__version__}, drjit {drjit.__version__}, "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, python {platform.python_version()}")
    print("# render = direct (max_depth 2) + total (max_depth 3) over both halves, after a 2-spp warm-up "
          "(scene build + JIT compile); Msamples/s counts camera samples of both renders;")
    print(f"# CPU s = CPU time of all render threads (load-independent); on an idle machine wall ~ CPU s / "
          f"{os.cpu_count()} cores. loadavg = 1-min load before/after the timed render (others' jobs inflate wall)")
    rows = []
    for name, w, h, spp in args.cases:
        print(f"# timing {name} {w}x{h} {spp} spp ...", file=sys.stderr, flush=True)
        rows.append(run_case(name, w, h, spp, variant=args.variant, budget_s=args.budget_s,
                             fallback_spp=args.fallback_spp))
    head = ("scene", "size", "spp", "variant", "integrator", "load s", "build s", "warm-up s", "measured",
            "render s", "CPU s", "loadavg", "Msamples/s", "wall at spp", "CPU s at spp")
    print("| " + " | ".join(head) + " |")
    print("|" + "|".join("---" for _ in head) + "|")
    for r in rows:
        measured = f"{r['measured_spp']} spp"
        full = f"{r['full_s']:.1f} s" + (" (linear extrapolation)" if r["extrapolated"] else "")
        print(f"| {r['scene']} | {r['size']} | {r['spp']} | {r['variant']} | {r['integrator']} | {r['load_s']:.1f} | "
              f"{r['build_s']:.1f} | {r['warmup_s']:.1f} | {measured} | {r['render_s']:.1f} | {r['cpu_s']:.1f} | "
              f"{r['loadavg'][0]:.1f}/{r['loadavg'][1]:.1f} | {r['msamples_per_s']:.2f} | {full} | "
              f"{r['cpu_full_s']:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
