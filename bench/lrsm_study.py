"""LRSM study: indirect error (relMSE, SSIM) and gather cost vs layers K and cones N (prints tables).

A benchmark, not a test.  For each scene the Mitsuba reference is taken from the reference cache
(rendered once), then LRSM renders the grid K x N (other knobs at their defaults) plus a few
ablations (occlusion off, the paper's G, light-space coverage, linear falloff, split modes).

Usage::

    .venv/bin/python bench/lrsm_study.py [--scenes cornell:96x96 sponza:160x90] [--layers 1 3 5 8]
        [--cones 5 9 16] [--rsm-size 256] [--spp 1024] [--no-ablations]

Sponza is skipped (with the places looked in) when its asset is not found.
Indirect metrics: relMSE = mean((t - r)^2 / (r^2 + 0.01)); SSIM on the tone-mapped indirect image
(exposure: the scene's, times the scale that maps the reference's 99th percentile to 0.8, so the
dim indirect image is not all black); total SSIM on the tone-mapped total at the scene's exposure.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

#: Percentile of the reference indirect image mapped to INDIRECT_DISPLAY_TARGET for the indirect SSIM.
INDIRECT_DISPLAY_PERCENTILE = 99.0
INDIRECT_DISPLAY_TARGET = 0.8

ABLATIONS = [
    ("occlusion=false", {"occlusion": False}),
    ("g_form=paper", {"g_form": "paper"}),
    ("coverage=light", {"coverage": "light"}),
    ("falloff=linear", {"falloff": "linear"}),
    ("split=even", {"split": "even"}),
    ("split=kmeans", {"split": "kmeans"}),
    ("overlap_layers=false", {"overlap_layers": False}),
    ("blur=0", {"blur": 0}),
    ("rsm_widen=40", {"rsm_widen": 40.0}),
]


def _parse_case(text: str):
    name, _, size = text.partition(":")
    w, h = (int(v) for v in (size or "96x96").lower().split("x"))
    return name, (w, h)


def metrics(ref_frame, frame, exposure: float) -> dict:
    from skimage.metrics import structural_similarity

    from harness.metrics import relmse
    from harness.tonemap import tonemap

    r, t = ref_frame.images["indirect"], frame.images["indirect"]
    p = float(np.percentile(r, INDIRECT_DISPLAY_PERCENTILE))
    e_ind = exposure * (INDIRECT_DISPLAY_TARGET / p if p > 0 else 1.0)
    ssim = lambda a, b, e: float(structural_similarity(tonemap(a, e), tonemap(b, e), channel_axis=-1,  # noqa: E731
                                                       data_range=1.0))
    # the harness's validated relMSE (eps relative to the reference's mean); before 2026-12-22 this script
    # used an absolute eps of 0.01, which the issue-14 metric replaced (renderers/lrsm/README.md's older tables)
    return {"relmse": float(relmse(r, t).value),
            "ssim": ssim(r, t, e_ind),
            "total_ssim": ssim(ref_frame.images["total"], frame.images["total"], exposure),
            "ratio": float(t.mean() / r.mean()) if r.mean() > 0 else float("nan"),
            "gather_ms": float(frame.timings_ms.get("lrsm.gather", 0.0)),
            "layers_ms": float(frame.timings_ms.get("lrsm.layers", 0.0))}


def _row(label: str, m: dict) -> str:
    return (f"{label:<24} {m['relmse']:>9.5f} {m['ssim']:>8.4f} {m['total_ssim']:>8.4f} {m['ratio']:>7.3f} "
            f"{m['layers_ms']:>9.1f} {m['gather_ms']:>9.1f}")


HEADER = f"{'config':<24} {'relMSE':>9} {'SSIM':>8} {'SSIM tot':>8} {'ratio':>7} {'layers ms':>9} {'gather ms':>9}"


def study_scene(name: str, size, *, layers, cones, rsm_size: int, spp: int, ablations: bool) -> None:
    from harness.references import get_reference
    from renderers.registry import create_renderer
    from scenes import load_scene
    from scenes.errors import AssetNotFoundError

    try:
        scene = load_scene(name, size=size)
    except AssetNotFoundError as exc:
        print(f"\n## {name}: skipped ({str(exc).splitlines()[0]})")
        return
    t0 = time.perf_counter()
    ref, prov, hit = get_reference(scene, spp=spp, seed=0)
    print(f"\n## {name} {size[0]}x{size[1]}, rsm_size {rsm_size}, reference {spp} spp "
          f"({'cached' if hit else f'rendered in {time.perf_counter() - t0:.0f} s'}, {prov.get('variant')})")
    with create_renderer("lrsm") as r:
        r.render(scene, config={"rsm_size": rsm_size})  # warm-up: shader compilation, uploads
        print("\nindirect error vs layers K (rows) and cones N (columns): relMSE / SSIM")
        grid = {}
        for k in layers:
            for n in cones:
                grid[k, n] = metrics(ref, r.render(scene, config={"rsm_size": rsm_size, "layers": k, "cones": n}),
                                     scene.exposure)
        print("K \\ N".ljust(6) + "".join(f"N={n}".rjust(20) for n in cones))
        for k in layers:
            print(f"{f'K={k}':<6}" + "".join(f"{grid[k, n]['relmse']:>11.5f} / {grid[k, n]['ssim']:.4f}" for n in cones))
        print("\nfull figures")
        print(HEADER)
        for (k, n), m in grid.items():
            print(_row(f"K={k} N={n}", m))
        if ablations:
            print("\nablations (defaults otherwise)")
            print(HEADER)
            print(_row("default", metrics(ref, r.render(scene, config={"rsm_size": rsm_size}), scene.exposure)))
            for label, change in ablations_list():
                print(_row(label, metrics(ref, r.render(scene, config={"rsm_size": rsm_size, **change}),
                                          scene.exposure)))
            if name == "occluder":
                w = scene.camera.width
                ri = ref.images["indirect"][:, w // 2:].mean()
                for label, change in (("default", {}), ("occlusion=false", {"occlusion": False}),
                                      ("rsm_widen=40", {"rsm_widen": 40.0})):
                    f = r.render(scene, config={"rsm_size": rsm_size, **change})
                    print(f"right-half indirect {label:<18} {f.images['indirect'][:, w // 2:].mean():.6f} "
                          f"(reference {ri:.6f})")


def ablations_list():
    return ABLATIONS


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", nargs="+", default=["cornell:96x96", "occluder:128x72", "sponza:160x90"])
    p.add_argument("--layers", nargs="+", type=int, default=[1, 3, 5, 8])
    p.add_argument("--cones", nargs="+", type=int, default=[5, 9, 16])
    p.add_argument("--rsm-size", type=int, default=256)
    p.add_argument("--spp", type=int, default=1024)
    p.add_argument("--no-ablations", action="store_true")
    a = p.parse_args(argv)
    for case in a.scenes:
        name, size = _parse_case(case)
        study_scene(name, size, layers=a.layers, cones=a.cones, rsm_size=a.rsm_size, spp=a.spp,
                    ablations=not a.no_ablations)
    return 0


if __name__ == "__main__":
    sys.exit(main())
