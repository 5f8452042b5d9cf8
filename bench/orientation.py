"""Orientation study: every technique against Mitsuba on a scene turned about an axis (default vertical).

The true one-bounce image does not depend on how a scene is turned in world space (camera and light
turn with it: Mitsuba's mean indirect stays within 0.1 %), but a technique built on world axes does:
VCT's voxel grid and its six anisotropic directions are axis-aligned, so a box whose walls lie along
the axes (Cornell as shipped) is its best case.  Prints, per angle, each technique's mean indirect
against Mitsuba's and its total relMSE.

Usage::

    .venv/bin/python bench/orientation.py --scenes cornell cornell-glossy occluder --angles 0 15 30 45
    .venv/bin/python bench/orientation.py --axis 0.6 0.7 0.2 --angles 0 20 35   # every wall off the axes
"""
from __future__ import annotations

import argparse
import sys
import tomllib
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

DATA = ROOT / "scenes" / "data"


def turned(name: str, degrees: float, size: tuple[int, int], axis=(0.0, 1.0, 0.0)):
    """Shipped scene ``name`` turned by ``degrees`` about ``axis`` (camera and light included;
    not leak scenes: their zero/lit boxes are world-axis boxes)."""
    from scenes.loader import load_scene_dict
    from scenes.transform import transform_scene_data

    path = DATA / f"{name}.toml"
    try:
        d = transform_scene_data(tomllib.loads(path.read_text()), rotate_y=degrees, axis=axis)
    except ValueError as exc:
        raise SystemExit(f"{name}: {exc}") from None
    d["name"] = f"{name}-turned{degrees:g}"
    return load_scene_dict(d, file=path, size=size)


def main(argv=None) -> int:
    from harness.metrics import relmse
    from harness.references import get_reference
    from renderers.registry import create_renderer

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", nargs="+", default=["cornell", "cornell-glossy", "occluder"])
    p.add_argument("--angles", nargs="+", type=float, default=[0.0, 15.0, 30.0, 45.0])
    p.add_argument("--techniques", nargs="+", default=["lrsm", "vct", "rsm"],
                   help="technique or technique:knob=value,... (e.g. lrsm:facing_axes=scene)")
    p.add_argument("--size", default="160x120")
    p.add_argument("--spp", type=int, default=256)
    p.add_argument("--axis", nargs=3, type=float, default=[0.0, 1.0, 0.0], metavar=("X", "Y", "Z"),
                   help="rotation axis (default +y; a tilted axis turns every wall of a box off the world axes)")
    a = p.parse_args(argv)
    size = tuple(int(v) for v in a.size.lower().split("x"))
    from lrsm_cost import parse_config  # bench/ is this script's folder: one 'tech:knob=value,...' parser

    entries = [parse_config(t) for t in a.techniques]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        renderers = {label: (create_renderer(tech), knobs) for label, tech, knobs in entries}
    print(f"# scenes turned about {tuple(a.axis)}, {size[0]}x{size[1]}, Mitsuba {a.spp} spp; per technique: mean indirect / "
          "Mitsuba's, total relMSE")
    print("| scene | angle | Mitsuba mean / at 0 | " + " | ".join(a.techniques) + " |")
    print("|---|---|---|" + "---|" * len(a.techniques))
    try:
        for name in a.scenes:
            base = None
            for deg in a.angles:
                sc = turned(name, deg, size, tuple(a.axis))
                ref = get_reference(sc, spp=a.spp, seed=0)[0]
                R = ref.images["indirect"]
                base = R.mean() if base is None else base
                cells = []
                for t, (r, knobs) in renderers.items():
                    f = r.render(sc, config=dict(knobs))
                    cells.append(f"{f.images['indirect'].mean() / R.mean():.3f}, "
                                 f"{relmse(ref.images['total'], f.images['total']).value:.4f}")
                print(f"| {name} | {deg:g} | {R.mean() / base:.3f} | " + " | ".join(cells) + " |", flush=True)
    finally:
        for r, _ in renderers.values():
            r.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
