"""``lrsm reference``: render (or fetch from the cache) the Mitsuba one-bounce reference of a scene."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import add_camera_arg, add_size_arg

__all__ = ["add_parser", "run"]


def _int_at_least(lo: int):
    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if v < lo:
            raise argparse.ArgumentTypeError(f"must be >= {lo}, got {v}")
        return v

    return parse


def add_parser(sub):
    from scenes.loader import shipped_scenes

    p = sub.add_parser(
        "reference",
        help="render the Mitsuba 3 one-bounce reference of a scene (cached)",
        description="Render the Mitsuba 3 one-bounce reference of a scene: direct (path, max_depth=2), "
        "total (max_depth=3) and indirect = total - direct, each as linear EXR plus a tone-mapped PNG preview, "
        "and provenance.json (inputs, versions, timings, sha256 of every EXR). References are cached by the hash "
        "of every input in $LRSM_CACHE/references (default ~/.cache/lrsm/references) and verified on load.",
    )
    p.add_argument("--scene", required=True, metavar="NAME|FILE",
                   help=f"shipped scene name ({', '.join(sorted(shipped_scenes()))}; `lrsm scenes` lists them) "
                   "or a scene .toml / .gltf / .glb file")
    p.add_argument("--spp", type=_int_at_least(2), default=256, metavar="N",
                   help="samples per pixel in all, >= 2, rendered as two independent halves that give a noise "
                   "estimate (default: 256)")
    add_size_arg(p)
    add_camera_arg(p)
    p.add_argument("--seed", type=_int_at_least(0), default=0, metavar="S",
                   help="base random seed, >= 0; the same seed gives the same image (default: 0)")
    p.add_argument("--variant", default="auto",
                   choices=["auto", "cuda_ad_rgb", "llvm_ad_rgb", "scalar_rgb"],
                   help="Mitsuba variant; auto picks cuda_ad_rgb if a GPU works, else llvm_ad_rgb, else scalar_rgb "
                   "(~5x slower, with a warning saying how to fix it) (default: auto)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="folder for direct/indirect/total .exr (linear) and .png (tone-mapped) and provenance.json; "
                   "created if missing, files in it are replaced")
    p.add_argument("--cache-dir", type=Path, default=None, metavar="DIR",
                   help="reference cache folder (default: $LRSM_CACHE/references or ~/.cache/lrsm/references)")
    p.add_argument("--no-cache", action="store_true", help="render even if a cached reference exists, and do not write the cache")
    p.add_argument("--exposure", type=float, default=None, metavar="X",
                   help="exposure multiplier of the PNG previews (default: the scene's exposure)")
    return p


def run(args) -> int:
    import warnings

    from tqdm import tqdm

    from harness.references import get_reference, write_reference_dir
    from scenes.errors import ConfigError
    from scenes.loader import load_scene

    if args.exposure is not None and not args.exposure > 0:
        raise ConfigError("--exposure", "exposure", f"must be > 0, got {args.exposure}")
    from harness.confine import check_cache_dir, check_output_root
    from harness.references import default_cache_dir

    check_output_root(args.out)
    check_cache_dir(args.cache_dir if args.cache_dir is not None else default_cache_dir(),
                    source="--cache-dir" if args.cache_dir is not None else "reference cache")
    scene = load_scene(args.scene, size=args.size, camera=args.camera)
    cam = scene.camera
    print(f"reference: {scene.name} {cam.width}x{cam.height}, {args.spp} spp, seed {args.seed}", file=sys.stderr)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with tqdm(total=100, desc="mitsuba", unit="%", file=sys.stderr, leave=False,
                  bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}") as bar:
            def progress(frac: float) -> None:
                bar.update(round(frac * 100) - bar.n)

            frame, prov, hit = get_reference(scene, spp=args.spp, seed=args.seed, variant=args.variant,
                                             cache_dir=args.cache_dir, use_cache=not args.no_cache,
                                             progress=progress)
    for w in caught:
        print(f"lrsm reference: warning: {w.message}", file=sys.stderr)
    exposure = args.exposure if args.exposure is not None else scene.exposure
    written = write_reference_dir(args.out, frame, prov, exposure=exposure)
    how = "from cache" if hit else f"rendered in {prov['seconds']:.1f} s"
    print(f"reference: {how} with {prov['variant']} ({prov.get('integrator', 'path')}); key {prov['key'][:16]}",
          file=sys.stderr)
    for label, path in written.items():
        print(path)
    return 0
