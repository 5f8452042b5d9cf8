"""``lrsm parity``: GL direct light vs Mitsuba's direct light (max_depth=2), with the acceptance bars."""
from __future__ import annotations

from pathlib import Path

from .common import add_camera_arg, add_size_arg, parse_sets

__all__ = ["add_parser", "run"]


def add_parser(sub):
    from harness.parity import BAR_METRICS, BARS, DEFAULT_BARS, DEFAULT_SPP

    p = sub.add_parser("parity", help="compare GL direct light with Mitsuba's (acceptance bars)",
                       description="Render the GL 'direct' image (hard shadows, supersampled box filter) and the "
                       "Mitsuba direct reference (cached), report relMSE and SSIM with and without the edge band, "
                       "and check the bars: " + "; ".join(
                           f"{s}: " + ", ".join(f"{m} {op} {t}" for m, (op, t) in b.items()) for s, b in BARS.items())
                       + "; any other scene (yours): " + ", ".join(f"{m} {op} {t}" for m, (op, t) in DEFAULT_BARS.items())
                       + " (mean_rel_diff = largest relative difference of the R, G, B image means), or the --bar "
                       "given.  Exit status 1 when a bar fails.")
    p.add_argument("--scene", nargs="+", default=["cornell"], metavar="NAME",
                   help="scene name(s) or .toml path(s) (default: cornell)")
    add_size_arg(p)
    add_camera_arg(p)
    p.add_argument("--spp", type=int, default=DEFAULT_SPP, help=f"Mitsuba samples per pixel (default {DEFAULT_SPP})")
    p.add_argument("--seed", type=int, default=0, help="Mitsuba base seed (default 0)")
    p.add_argument("--set", action="append", default=[], metavar="KNOB=VALUE", help="GL direct renderer knob")
    p.add_argument("--bar", action="append", default=[], metavar="METRIC>=VALUE",
                   help="replace the scene's bars, repeatable; METRIC is one of " + ", ".join(BAR_METRICS)
                   + " (e.g. --bar ssim>=0.97 --bar mean_rel_diff<=0.02)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="write parity.json and gl/ref/diff/edge PNGs + EXRs per scene into DIR")
    p.add_argument("--cache-dir", "--cache", dest="cache", type=Path, default=None, metavar="DIR",
                   help="reference cache folder (default: the one `lrsm reference` and `lrsm run` share, "
                   "$LRSM_CACHE/references or ~/.cache/lrsm/references)")
    p.add_argument("--no-cache", action="store_true", help="render the reference without the cache")
    return p


def run(args) -> int:
    import numpy as np

    from harness.atomic import write_json
    from harness.imageio import write_exr, write_png, write_preview
    from harness.parity import BARS, DEFAULT_BARS, parse_bar, run_parity
    from renderers.gl.direct import DirectRenderer
    from renderers.registry import create_renderer
    from scenes import load_scene
    from scenes.errors import ConfigError

    if args.spp < 2:
        raise ConfigError("--spp", None, f"spp must be >= 2, got {args.spp}", "e.g. --spp 256")
    bars = None
    if args.bar:
        bars = {}
        for b in args.bar:
            try:
                metric, rule = parse_bar(b)
            except ValueError as exc:
                raise ConfigError("--bar", b, str(exc), "e.g. --bar ssim>=0.95") from None
            bars[metric] = rule
    knobs = parse_sets(args.set)
    DirectRenderer.Config.from_mapping(knobs, source="--set")  # reject bad knobs before any work
    if args.out is not None:
        from harness.confine import check_output_root

        check_output_root(args.out)
    renderer = create_renderer("direct")
    results = []
    try:
        for name in args.scene:
            scene = load_scene(name, size=args.size, camera=args.camera)
            res, imgs = run_parity(scene, spp=args.spp, seed=args.seed, gl_config=knobs, renderer=renderer,
                                   cache_dir=args.cache, use_cache=not args.no_cache, bars=bars)
            origin = ("--bar" if bars is not None else f"the '{scene.name}' bars" if scene.name in BARS
                      else "the default bar for scenes without their own")
            print(f"lrsm parity: {scene.name}: bar = {origin}: "
                  + ", ".join(f"{m} {op} {t}" for m, (op, t) in (bars or BARS.get(scene.name, DEFAULT_BARS)).items()))
            results.append(res)
            if args.out is not None:
                d = args.out / res.scene
                write_exr(d / "gl_direct.exr", imgs["gl"])
                write_exr(d / "ref_direct.exr", imgs["ref"])
                write_preview(d / "gl_direct.png", imgs["gl"], scene.exposure)
                write_preview(d / "ref_direct.png", imgs["ref"], scene.exposure)
                diff = np.abs(imgs["gl"] - imgs["ref"]).mean(axis=2)
                scale = float(np.percentile(diff, 99.5)) or 1.0
                write_png(d / "absdiff.png", np.repeat(np.clip(diff / scale, 0, 1)[..., None], 3, axis=2))
                write_png(d / "edge_mask.png", np.repeat(imgs["edge_mask"][..., None].astype(np.float32), 3, axis=2))
    finally:
        renderer.close()
    hdr = (f"{'scene':16s} {'size':>9s} {'spp':>5s} {'relMSE':>9s} {'relMSE*':>9s} {'SSIM':>7s} {'SSIM*':>7s} "
           f"{'mean%':>6s} {'edge%':>6s}  bars")
    print(hdr)
    print("-" * len(hdr))
    for r in results:
        bars = ", ".join(f"{m} {b['value']:.4g} {b['op']} {b['threshold']} {'PASS' if b['pass'] else 'FAIL'}"
                         for m, b in r.bars.items()) or "(none)"
        print(f"{r.scene:16s} {f'{r.width}x{r.height}':>9s} {r.spp:5d} {r.relmse:9.2e} {r.relmse_masked:9.2e} "
              f"{r.ssim:7.4f} {r.ssim_masked:7.4f} {100 * r.mean_rel_diff:6.2f} {100 * r.edge_fraction:6.1f}  {bars}")
    print("* = outside the edge band (silhouettes, creases, material and hard-shadow boundaries); "
          "mean% = largest relative difference of the R, G, B image means")
    if args.out is not None:
        write_json(args.out / "parity.json", {"results": [r.to_dict() for r in results]})
        print(f"wrote {args.out / 'parity.json'}")
    return 0 if all(r.passed for r in results) else 1
