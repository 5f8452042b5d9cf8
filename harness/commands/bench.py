"""``lrsm bench``: frame-time benchmark of direct, rsm, vct and lrsm (+ the Mitsuba reference's cost).

A benchmark, not a test: it prints tables and writes ``bench.csv``, ``derived.csv``,
``mitsuba.csv``, ``equal_quality.csv``, ``bench.json``, ``summary.md`` and PNG plots into
``--out`` (default ``reports/bench-<UTC date>/``).  The default run (Cornell at 160x90,
320x180 and 640x360, Sponza at 160x90 when its asset is found, the knob sweeps, the
subdivided-Cornell triangle series, Mitsuba seconds per spp and the equal-quality
curve) is sized for under 10 minutes on the project's 2-core llvmpipe machine;
``--quick`` takes about a minute.  See ``docs/BENCHMARKS.md``.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from scenes.errors import ConfigError

from .common import parse_size

__all__ = ["add_parser", "run", "parse_sizes", "parse_list", "QUICK_REPEATS", "QUICK_MIN_REPEATS"]

#: ``--quick`` timing: timed frames per case (most / fewest).
QUICK_REPEATS = 3
QUICK_MIN_REPEATS = 2


def parse_sizes(text: str) -> list[tuple[int, int]]:
    """``"160x90,320x180"`` -> ``[(160, 90), (320, 180)]`` (ConfigError naming --sizes on a bad entry)."""
    import argparse

    out = []
    for part in (p for p in text.split(",") if p.strip()):
        try:
            out.append(parse_size(part))
        except argparse.ArgumentTypeError as exc:
            raise ConfigError("--sizes", part.strip(), str(exc), "e.g. --sizes 160x90,320x180") from None
    if not out:
        raise ConfigError("--sizes", text, "no sizes given", "e.g. --sizes 160x90,320x180")
    return out


def parse_list(text: str) -> list[str]:
    """``"a,b, c"`` -> ``["a", "b", "c"]``."""
    return [p.strip() for p in text.split(",") if p.strip()]


def add_parser(sub):
    from harness.perf.suite import TECHNIQUES

    p = sub.add_parser(
        "bench", help="benchmark frame time, per-pass cost and memory of the techniques (prints tables)",
        description="Time direct, rsm, vct and lrsm on Cornell (and Sponza when found) at several resolutions "
        "and knob values (median and IQR of each pass over repeated frames after a warm-up), the Mitsuba "
        "reference's seconds per spp and the equal-quality speed-up; derive LRSM/VCT, LRSM/RSM, LRSM over "
        "direct and scaling exponents. Writes CSV, JSON, Markdown and PNG plots into --out.")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default: reports/bench-<UTC date>)")
    p.add_argument("--quick", action="store_true",
                   help="small sizes (64x36, 128x72), two-value sweeps, Cornell only unless --scenes names "
                   "sponza, tiny reference; about a minute here")
    p.add_argument("--repeats", type=int, default=None, metavar="N",
                   help="most timed frames per case after the warm-up (default 5; 3 with --quick)")
    p.add_argument("--min-repeats", type=int, default=None, metavar="N",
                   help="fewest timed frames per case (default 3; 2 with --quick)")
    p.add_argument("--warmup", type=int, default=1, metavar="N", help="discarded frames per case (default 1)")
    p.add_argument("--case-budget", type=float, default=6.0, metavar="S",
                   help="seconds after which a case stops at --min-repeats frames (default 6; 0 = no limit)")
    p.add_argument("--sizes", type=str, default=None, metavar="WxH,...",
                   help="resolutions (default 160x90,320x180,640x360)")
    p.add_argument("--sponza-sizes", type=str, default=None, metavar="WxH,...",
                   help="Sponza resolutions (default: the smallest of --sizes)")
    p.add_argument("--scenes", type=str, default=None, metavar="A,B",
                   help="scenes (default cornell,sponza; --quick: cornell)")
    p.add_argument("--techniques", type=str, default=",".join(TECHNIQUES), metavar="A,B",
                   help=f"techniques (default {','.join(TECHNIQUES)}; also your own package.module:Class or entry point)")
    p.add_argument("--no-sweeps", action="store_true", help="skip the knob sweeps")
    p.add_argument("--no-triangles", action="store_true", help="skip the subdivided-Cornell triangle series")
    p.add_argument("--no-mitsuba", action="store_true", help="skip the Mitsuba seconds-per-spp cases")
    p.add_argument("--no-eq", action="store_true", help="skip the equal-quality curve")
    p.add_argument("--mitsuba", type=str, default=None, metavar="SCENE:WxH:SPP,...",
                   help="Mitsuba timing cases (default cornell:160x90:64, plus sponza:160x90:8 when Sponza is "
                   "benchmarked)")
    p.add_argument("--mitsuba-variant", default="auto",
                   help="Mitsuba variant: auto, llvm_ad_rgb, cuda_ad_rgb, scalar_rgb (default auto)")
    p.add_argument("--eq-scene", default=None, help="scene of the equal-quality curve (default cornell)")
    p.add_argument("--eq-size", type=parse_size, default=None, metavar="WxH",
                   help="size of the equal-quality curve (default: the smallest size)")
    p.add_argument("--eq-max-spp", type=int, default=None, metavar="N", help="curve cap (default 128; 16 quick)")
    p.add_argument("--eq-reference-spp", type=int, default=None, metavar="N",
                   help="reference spp, >= 4 x the cap (default 1024; 64 quick)")
    p.add_argument("--cache-dir", default=None, metavar="DIR",
                   help="reference cache folder (default $LRSM_CACHE/references or ~/.cache/lrsm/references)")
    return p


def _mitsuba_cases(text: str | None, scenes: list[str], quick: bool):
    from harness.perf.suite import LARGE_SCENE, MITSUBA_CASES, QUICK_MITSUBA_CASES, SPONZA_MITSUBA_CASE

    if text is None:
        cases = list(QUICK_MITSUBA_CASES if quick else MITSUBA_CASES)
        if LARGE_SCENE in scenes and not quick:
            cases.append(SPONZA_MITSUBA_CASE)
        return cases
    out = []
    for part in parse_list(text):
        try:
            sc, size, spp = part.split(":")
            out.append((sc, parse_size(size), int(spp)))
        except (ValueError, Exception) as exc:  # argparse.ArgumentTypeError included
            raise ConfigError("--mitsuba", part, f"expected SCENE:WxH:SPP ({exc})", "e.g. cornell:160x90:64") from None
    return out


def run(args) -> int:
    from harness.perf.derived import derive_all
    from harness.perf.plots import write_plots
    from harness.perf.runner import RunOptions, run_suite
    from harness.perf.suite import BASE_SCENE, LARGE_SCENE, build_suite
    from harness.perf.tables import derived_table, eq_table, main_table, mitsuba_table, write_outputs
    from scenes.errors import AssetNotFoundError

    quick = bool(args.quick)
    sizes = parse_sizes(args.sizes) if args.sizes else None
    scenes = parse_list(args.scenes) if args.scenes else ([BASE_SCENE] if quick else [BASE_SCENE, LARGE_SCENE])
    techniques = parse_list(args.techniques)
    defaults = RunOptions()
    repeats = args.repeats if args.repeats is not None else (QUICK_REPEATS if quick else defaults.repeats)
    min_repeats = (args.min_repeats if args.min_repeats is not None
                   else (QUICK_MIN_REPEATS if quick else defaults.min_repeats))
    if repeats < 1 or min_repeats < 1 or args.warmup < 0:
        raise ConfigError("--repeats", str(repeats), "repeats and --min-repeats must be >= 1, --warmup >= 0",
                          "e.g. --repeats 5 --min-repeats 3")
    large_ok = True
    if LARGE_SCENE in scenes:
        try:
            from scenes.assets import resolve_asset
            from scenes.loader import scene_path

            resolve_asset("crytek-sponza/sponza.obj", scene_file=scene_path(LARGE_SCENE), key="shapes[0].file")
        except AssetNotFoundError as exc:
            large_ok = False
            print(f"lrsm bench: note: {LARGE_SCENE} skipped ({str(exc).splitlines()[0]})", file=sys.stderr)
    suite = build_suite(sizes=sizes, quick=quick, techniques=techniques, scenes=scenes,
                        large_scene_available=large_ok, sweeps=not args.no_sweeps, triangles=not args.no_triangles,
                        mitsuba=not args.no_mitsuba, equal_quality=not args.no_eq,
                        mitsuba_cases=_mitsuba_cases(args.mitsuba, scenes if large_ok else
                                                     [s for s in scenes if s != LARGE_SCENE], quick),
                        eq_scene=args.eq_scene, eq_size=args.eq_size, eq_max_spp=args.eq_max_spp,
                        eq_reference_spp=args.eq_reference_spp,
                        large_sizes=parse_sizes(args.sponza_sizes) if args.sponza_sizes else None)
    out = args.out or Path("reports") / f"bench-{time.strftime('%Y-%m-%d', time.gmtime())}"
    from harness.confine import check_output_root

    check_output_root(out)  # a file named as --out: a message before any measuring
    opts = RunOptions(warmup=args.warmup, repeats=repeats, min_repeats=min_repeats,
                      case_budget_s=args.case_budget if args.case_budget and args.case_budget > 0 else None,
                      mitsuba_variant=args.mitsuba_variant, reference_cache=args.cache_dir)
    print(f"lrsm bench: {len(suite.cases)} cases, {len(suite.mitsuba)} Mitsuba timing case(s), "
          f"{len(suite.equal_quality)} equal-quality curve(s) -> {out}", file=sys.stderr)

    def progress(msg: str) -> None:
        print(f"lrsm bench: {msg}", file=sys.stderr, flush=True)

    result = run_suite(suite, options=opts, progress=progress)
    result.derived = derive_all(result.cases, result.rows, mitsuba=result.mitsuba, equal_quality=result.equal_quality)
    paths = write_outputs(result, out)
    plots = write_plots(result, out)
    print(f"\nDevice: {result.environment.get('gl_renderer')}; wall {result.environment.get('wall_s', 0):.0f} s\n")
    print(main_table(result.rows))
    if result.mitsuba:
        print("\nMitsuba reference (seconds of the total one-bounce image)\n")
        print(mitsuba_table(result.mitsuba))
    if result.equal_quality:
        print("\nEqual quality vs the Mitsuba error-vs-spp curve\n")
        print(eq_table(result.equal_quality))
    print("\nDerived figures (same run)\n")
    print(derived_table(result.derived))
    for n in result.notes:
        print(f"note: {n}")
    print(f"\nwrote {', '.join(sorted(paths) + sorted(plots))} to {out}")
    return 0
