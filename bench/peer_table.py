"""Print the peer-technique comparison table: every technique x scene against Mitsuba, one run.

Usage::

    .venv/bin/python bench/peer_table.py --size 160x120 --spp 64
    .venv/bin/python bench/peer_table.py --scenes cornell occluder --techniques rsm vct

For each scene (cornell, cornell-glossy, occluder, sponza when the asset is found) and technique
(direct, rsm, vct, lrsm when importable), all at the same resolution: indirect and total error
against the Mitsuba one-bounce reference (relMSE on linear radiance, SSIM on the tone-mapped
image, both from :func:`harness.comparison.compare_frames`), the indirect mean ratio
(technique / reference), per-pass milliseconds of a warm frame (the second of two renders, so
shader compilation is excluded) and ``Frame.stats['gpu_bytes']``.  Timings on llvmpipe are
software-rasterizer times: compare techniques with each other, not with the paper's GPU.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from harness.comparison import compare_frames  # noqa: E402
from harness.references import get_reference  # noqa: E402
from renderers.registry import create_renderer  # noqa: E402
from scenes import load_scene  # noqa: E402
from scenes.errors import AssetNotFoundError, LrsmError  # noqa: E402

__all__ = ["main", "measure"]

SCENES = ("cornell", "cornell-glossy", "occluder", "sponza")
TECHNIQUES = ("direct", "rsm", "vct", "lrsm")
#: Passes shared by every GL technique (printed first, in this order).
SHARED_PASSES = ("upload", "shadow", "gbuffer", "gbuffer_gather", "direct", "readback")


def _parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 160x120, got {text!r}") from None
    if w < 16 or h < 16:
        raise argparse.ArgumentTypeError(f"size {w}x{h} is below 16x16")
    return w, h


def _available(name: str) -> bool:
    from renderers.registry import RENDERERS

    try:
        importlib.import_module(RENDERERS[name].split(":")[0])
        return True
    except ImportError:
        return False


def measure(scene_names, techniques, *, size, spp: int, seed: int) -> list[dict]:
    """One row per (scene, technique): metrics, timings, memory.  Scenes whose asset is missing are skipped."""
    rows = []
    renderers = {t: create_renderer(t) for t in techniques}
    try:
        for sname in scene_names:
            try:
                scene = load_scene(sname, size=size)
            except AssetNotFoundError as exc:
                rows.append({"scene": sname, "skipped": str(exc).splitlines()[0]})
                continue
            t0 = time.perf_counter()
            ref, _prov, hit = get_reference(scene, spp=spp, seed=seed)
            ref_s = time.perf_counter() - t0
            ref_mean = float(ref.images["indirect"].mean())
            for tname, r in renderers.items():
                r.render(scene)  # warm-up: shader compilation, uploads
                frame = r.render(scene)
                res = compare_frames(ref, frame, exposure=scene.exposure, flip=False, noise_floor=False)
                m = res.metrics
                rows.append({
                    "scene": sname, "technique": tname,
                    "ind_relmse": m["indirect.relmse"], "ind_ssim": m["indirect.ssim"],
                    "tot_relmse": m["total.relmse"], "tot_ssim": m["total.ssim"],
                    "ind_ratio": (float(frame.images["indirect"].mean()) / ref_mean) if ref_mean > 0 else float("nan"),
                    "timings": dict(frame.timings_ms), "gpu_mb": frame.stats.get("gpu_bytes", 0) / 2 ** 20,
                    "ref_cached": hit, "ref_s": ref_s,
                    "iv": {k: (m.get(f"{k}.lo", float("nan")), m.get(f"{k}.hi", float("nan")))
                           for k in ("indirect.relmse", "indirect.ssim", "total.relmse", "total.ssim")},
                })
    finally:
        for r in renderers.values():
            r.close()
    return rows


def _format(rows, *, size, spp) -> str:
    out = [f"peer table: {size[0]}x{size[1]}, Mitsuba reference {spp} spp; relMSE on linear radiance, "
           f"SSIM on tone-mapped (scene exposure); ms of a warm frame", ""]
    head = f"{'scene':15s} {'technique':9s} {'ind.relMSE':>10s} {'ind.SSIM':>8s} {'tot.relMSE':>10s} " \
           f"{'tot.SSIM':>8s} {'ind/ref':>7s} {'GPU MB':>7s} {'frame ms':>8s}  passes (ms)"
    out += [head, "-" * len(head)]
    for r in rows:
        if "skipped" in r:
            out.append(f"{r['scene']:15s} skipped: {r['skipped']}")
            continue
        t = r["timings"]
        own = [k for k in t if k not in SHARED_PASSES]
        passes = " ".join(f"{k} {t[k]:.0f}" for k in list(SHARED_PASSES) + own if k in t)
        out.append(f"{r['scene']:15s} {r['technique']:9s} {r['ind_relmse']:10.4f} {r['ind_ssim']:8.4f} "
                   f"{r['tot_relmse']:10.4f} {r['tot_ssim']:8.4f} {r['ind_ratio']:7.3f} {r['gpu_mb']:7.1f} "
                   f"{sum(t.values()):8.0f}  {passes}")
        iv = r.get("iv") or {}
        out.append(f"{'':25s} 95 % intervals: " + ", ".join(f"{k} [{lo:.4g}, {hi:.4g}]" for k, (lo, hi) in iv.items()))
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=_parse_size, default=(160, 120), help="WxH for every scene (default 160x120)")
    ap.add_argument("--spp", type=int, default=64, help="Mitsuba reference samples per pixel (default 64)")
    ap.add_argument("--seed", type=int, default=0, help="reference seed (default 0)")
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), help=f"default: {' '.join(SCENES)}")
    ap.add_argument("--techniques", nargs="+", default=None,
                    help=f"default: those of {' '.join(TECHNIQUES)} that import")
    args = ap.parse_args(argv)
    techniques = args.techniques or [t for t in TECHNIQUES if _available(t)]
    try:
        rows = measure(args.scenes, techniques, size=args.size, spp=args.spp, seed=args.seed)
    except LrsmError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    print(_format(rows, size=args.size, spp=args.spp))
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
