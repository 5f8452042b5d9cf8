"""``lrsm compare REFERENCE TEST``: every metric of two images, with 95 % intervals and noise floors."""
from __future__ import annotations

import json
import math
from pathlib import Path

__all__ = ["add_parser", "run"]


def add_parser(sub):
    p = sub.add_parser(
        "compare", help="compare two images (EXR/PNG or reference folders): metrics, intervals, floors",
        description="Compare TEST with REFERENCE: PSNR, SSIM (Wang et al. 2004), FLIP, CIEDE2000 on the "
        "tone-mapped images and relMSE, MARE on linear radiance, each with a 95 %% block-bootstrap interval. "
        "When REFERENCE is a folder written by `lrsm reference` or a run's references/<key>/ with its halves "
        "(half0.<component>.exr, half1.<component>.exr), the noise floor of each metric is printed too: the "
        "score a perfect technique would get against this reference. Exit 2 on unusable input.")
    p.add_argument("reference", type=Path, metavar="REFERENCE", help="linear EXR, or a reference folder")
    p.add_argument("test", type=Path, metavar="TEST", help="EXR or PNG (PNG is decoded with the sRGB curve), "
                   "or a folder of <component>.exr")
    p.add_argument("--exposure", type=float, default=None, metavar="X",
                   help="tone-map exposure of the LDR metrics (default: the reference folder's "
                   "provenance.json preview_exposure, else 1)")
    p.add_argument("--component", action="append", default=None, metavar="NAME",
                   help="component(s) to compare: total (default for files), direct, indirect; folders: every "
                   "component both hold")
    p.add_argument("--json", action="store_true", help="print one JSON object whose keys are the results table's "
                   "column names (total.ssim, total.ssim.lo, noise.total.ssim, ...)")
    p.add_argument("--maps", type=Path, default=None, metavar="DIR", help="folder for the artifact maps as PNGs (created if missing)")
    p.add_argument("--floor-reference", type=Path, default=None, metavar="DIR",
                   help="an independent reference folder with many more samples (16x validated) and its halves: "
                   "every metric's floor then comes from it, relMSE and MARE included (docs/NOISE_FLOORS.md)")
    p.add_argument("--no-flip", action="store_true", help="skip FLIP (the slowest metric)")
    p.add_argument("--hdr-flip", nargs="*", type=float, default=None, metavar="STOPS",
                   help="also compute HDR-FLIP (<component>.flip_hdr); optionally START STOP exposures in stops "
                   "(default: the range of the reference's lit pixels)")
    p.add_argument("--png-reference", action="store_true",
                   help="accept an 8-bit PNG as the reference (decoded with the sRGB curve)")
    return p


def _components(args) -> tuple[str, ...]:
    from renderers.frame import COMPONENTS

    if args.component:
        return tuple(args.component)
    if args.reference.is_dir() and args.test.is_dir():
        both = tuple(c for c in COMPONENTS if (args.reference / f"{c}.exr").is_file()
                     and (args.test / f"{c}.exr").is_file())
        return both or ("total",)
    return ("total",)


def _exposure(args) -> tuple[float, str]:
    from harness.image_inputs import InputImageError

    if args.exposure is not None:
        if not (math.isfinite(args.exposure) and args.exposure > 0):
            raise InputImageError(f"--exposure must be a positive number, got {args.exposure} (fix: e.g. 1.0)")
        return float(args.exposure), "--exposure"
    prov = args.reference / "provenance.json" if args.reference.is_dir() else None
    if prov is not None and prov.is_file():
        try:
            e = json.loads(prov.read_text(encoding="utf-8")).get("preview_exposure")
            if e is not None and math.isfinite(float(e)) and float(e) > 0:
                return float(e), str(prov)
        except (ValueError, TypeError, AttributeError):
            pass
    return 1.0, "default"


def _hdr_flip(args) -> bool | tuple[float, float]:
    """``--hdr-flip``: False (not given), True (the reference's range) or (START, STOP) in stops;
    :class:`InputImageError` (exit 2) unless it is no value or two finite numbers with START <= STOP."""
    from harness.image_inputs import InputImageError

    if args.hdr_flip is None:
        return False
    if len(args.hdr_flip) not in (0, 2):
        raise InputImageError(f"--hdr-flip takes no value or START STOP (two numbers), got {args.hdr_flip} "
                              f"(fix: e.g. --hdr-flip -2 6)")
    if not args.hdr_flip:
        return True
    start, stop = (float(v) for v in args.hdr_flip)
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise InputImageError(f"--hdr-flip: START and STOP must be finite numbers, got {start:g} {stop:g} "
                              f"(fix: e.g. --hdr-flip -2 6)")
    if stop < start:  # the text of harness.metrics.flip's check, before any image is loaded
        raise InputImageError(f"--hdr-flip: stop_exposure ({stop:g}) is below start_exposure ({start:g}) "
                              f"(fix: pass start <= stop, in stops, e.g. --hdr-flip {stop:g} {start:g})")
    return start, stop


def run(args) -> int:
    from harness.atomic import make_dir, output_option
    from harness.comparison import METRIC_NAMES, compare_frames
    from harness.confine import check_output_root
    from harness.image_inputs import load_pair

    flip_hdr = _hdr_flip(args)
    if args.maps is not None:
        check_output_root(args.maps, option="--maps")  # a file, or /proc: exit 2 before any metric
    comps = _components(args)
    exposure, source = _exposure(args)
    ref, tst, info = load_pair(args.reference, args.test, components=comps, png_reference=args.png_reference)
    floor_ref = None
    if args.floor_reference is not None:
        from harness.image_inputs import InputImageError

        floor_ref, _, finfo = load_pair(args.floor_reference, args.floor_reference, components=comps)
        missing = [c for c in comps if c not in finfo["halves"]]
        if missing:
            raise InputImageError(f"{args.floor_reference}: no halves half0.{missing[0]}.exr / half1.{missing[0]}.exr "
                                  f"(fix: export the floor reference with `lrsm reference`, which writes them)")
        if floor_ref.images[comps[0]].shape != ref.images[comps[0]].shape:
            raise InputImageError(f"{args.floor_reference}: floor reference size differs from the reference's "
                                  f"(fix: render it at the same size)")
    with output_option("--maps"):  # a refused write's fix names --maps, the option that chose the folder
        if args.maps is not None:
            make_dir(args.maps)
        res = compare_frames(ref, tst, exposure=exposure, maps_dir=args.maps, flip=not args.no_flip,
                             components=comps, flip_hdr=flip_hdr, floor_reference=floor_ref)
    out = {k: (v if math.isfinite(v) else None) for k, v in res.metrics.items()}
    warns = list(res.params.get("warnings") or [])
    if args.json:
        print(json.dumps({**out, **({"warnings": warns} if warns else {})}, sort_keys=True))
        return 0
    for w in warns:  # failures first
        print(f"lrsm compare: warning: {w}")
    print(f"lrsm compare: reference {', '.join(info['files']['reference'].values())}")
    print(f"              test      {', '.join(info['files']['test'].values())}")
    print(f"              exposure {exposure:g} ({source}); 95 % intervals: block bootstrap over 16 px tiles")
    for c in comps:
        has_floor = c in info["halves"]
        print(f"\n{c}" + ("" if has_floor else "  (no noise floor: the reference has no halves)"))
        print(f"  {'metric':<12} {'value':>10}  {'95 % interval':>23}  {'floor':>10}")
        for m in METRIC_NAMES + (("flip_hdr",) if flip_hdr else ()):
            v = res.metrics.get(f"{c}.{m}", float("nan"))
            lo, hi = res.metrics.get(f"{c}.{m}.lo", float("nan")), res.metrics.get(f"{c}.{m}.hi", float("nan"))
            fl = res.metrics.get(f"noise.{c}.{m}", float("nan"))
            iv = f"[{lo:.4g}, {hi:.4g}]" if math.isfinite(lo) else "—"
            fs = f"{fl:.4g}" if math.isfinite(fl) else "—"
            print(f"  {m:<12} {v:>10.4g}  {iv:>23}  {fs:>10}")
    if args.maps is not None:
        print(f"\nmaps: {args.maps}")
    return 0
