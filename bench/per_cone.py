"""Where a cone-traced gather goes wrong, cone by cone: each LRSM cone's share of a pixel's indirect light
against the exact share, from the direct renderer's hemicube at the pixel's surface point
(renderers/gl/hemicube.py; its one-bounce light is checked against Mitsuba's converged one in
tests/test_hemicube.py and tests/test_cone_spread.py).

For each point: the pixel nearest to it, the exact one-bounce light there and the cone set's quadrature of
it, the LRSM's and VCT's indirect light at the pixel (full-resolution gather / trace, no blur), then one row
per cone: its axis, the exact share (its weight times the mean direct radiance over its directions times
the albedo), LRSM's and VCT's shares (``LRSMRenderer.cone_images``, ``VCTRenderer.cone_images``; VCT at its
defaults with the same cone count) and their ratios per channel.  ``--without NAME``
removes a shape (both the truth and the techniques lose it): an occluder the technique does not see shows as
a cone whose exact share moves and whose LRSM share does not.

    .venv/bin/python bench/per_cone.py [--scene cornell] [--size 96x96]
        [--point -0.9,-1,0.5:0,1,0:white ...] [--without large-box] [--set solid=true ...]

Measured (2026-12-25, Cornell 96x96, the default points): beside the red wall (x = -0.9) LRSM's floor gets 1.56x
the exact green; cones 4 and 5 (towards the back wall past the large box) read 2.3-2.9x their exact share.
Without the large box the exact green there doubles (0.0036 -> 0.0078) while LRSM's rises by a quarter
(0.0056 -> 0.0070): the box, whose sides are edge-on to the spot above, hides from those cones only a fifth of
the light it hides from the truth.
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

__all__ = ["main", "DEFAULT_POINTS", "parse_point"]

#: (point, normal, material) of Cornell: the floor beside the red wall, mid-floor, beside the green wall.
DEFAULT_POINTS = ("-0.9,-1,0.5:0,1,0:white", "-0.5,-1,0.5:0,1,0:white", "0.7,-1,0.5:0,1,0:white")


def parse_point(text: str):
    """``x,y,z:nx,ny,nz:material`` -> (point, normal, material name)."""
    try:
        p, n, m = text.split(":")
        return (np.array([float(v) for v in p.split(",")]), np.array([float(v) for v in n.split(",")]), m)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"point {text!r}: expected x,y,z:nx,ny,nz:material ({exc})") from None


def _fmt(v) -> str:
    return " ".join(f"{float(c):.4f}" for c in v)


def main(argv=None) -> int:
    from bench.lrsm_cost import parse_config
    from renderers.gl.cones import cone_set, tangent_frame
    from renderers.gl.context import GLContext
    from renderers.gl.hemicube import hemicube
    from renderers.registry import create_renderer
    from scenes import load_scene

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default="cornell")
    ap.add_argument("--size", default="96x96", help="WxH (default 96x96)")
    ap.add_argument("--point", action="append", type=parse_point, default=None,
                    help="x,y,z:nx,ny,nz:material (repeatable; default three Cornell floor points)")
    ap.add_argument("--without", action="append", default=[], help="remove the shape of this name (repeatable)")
    ap.add_argument("--set", action="append", default=[], help="an LRSM knob, knob=value (repeatable)")
    args = ap.parse_args(argv)
    w, h = (int(v) for v in args.size.lower().split("x"))
    points = args.point or [parse_point(p) for p in DEFAULT_POINTS]
    scene = load_scene(args.scene, size=(w, h))
    names = {m.name for m in scene.meshes}
    for name in args.without:
        if name not in names:
            ap.error(f"--without {name}: the scene has no shape of that name (it has: {', '.join(sorted(names))})")
    scene = dataclasses.replace(scene, meshes=tuple(m for m in scene.meshes if m.name not in args.without))
    _, _, knobs = parse_config("lrsm:" + ",".join(args.set))
    knobs = {"gather_scale": 1, "blur": 0, **knobs}
    albedo = {m.name: np.asarray(m.albedo, dtype=np.float64) for m in scene.materials}
    gl = GLContext.shared()
    direct, vct, lrsm = (create_renderer(t, gl_context=gl) for t in ("direct", "vct", "lrsm"))
    try:
        buf = direct.render(scene, capture_buffers=True).aux["buffers"]
        s = buf["supersample"]
        pos = buf["position"][s // 2::s, s // 2::s]
        frame, cones = lrsm.cone_images(scene, config=knobs)
        vframe, vcones = vct.cone_images(scene, config={"trace_scale": 1, "cones": knobs.get("cones", 9)})
        cfg = lrsm.make_config(knobs)
        cs = cone_set(cfg.cones, cfg.arrangement)
        half = np.radians(cfg.aperture) if cfg.aperture > 0 else cs.half_angle
        print(f"# per-cone one-bounce light, {scene.name} {w}x{h}"
              + (f" without {', '.join(args.without)}" if args.without else "")
              + f"; LRSM knobs {knobs}; {cs.n} cones, half-angle {np.degrees(half):.1f} deg\n")
        for p, n, material in points:
            if material not in albedo:
                raise SystemExit(f"per_cone: --point material {material!r} is not one of {sorted(albedo)}")
            n = n / np.linalg.norm(n)
            dist = np.linalg.norm(pos[..., :3] - p, axis=-1)
            dist[pos[..., 3] <= 0] = np.inf
            i, j = np.unravel_index(np.argmin(dist), dist.shape)
            q = pos[i, j, :3]
            cube = hemicube(direct, scene, q + 1e-3 * n, n)
            exact = cube.one_bounce(albedo[material])
            shares = cube.cone_quadrature(cs, albedo[material], half_angle=half)
            print(f"## point {_fmt(p)} -> pixel ({i}, {j}) at {_fmt(q)} ({dist[i, j]:.3f} away)\n")
            print(f"exact {_fmt(exact)}; cone quadrature {_fmt(shares.sum(0))}; "
                  f"LRSM {_fmt(frame.images['indirect'][i, j])}; VCT {_fmt(vframe.images['indirect'][i, j])}\n")
            print("| cone | axis | exact share (rgb) | LRSM share (rgb) | LRSM / exact | VCT share (rgb) | VCT / exact |")
            print("|---|---|---|---|---|---|---|")
            axes = (tangent_frame(n) @ cs.directions.T).T
            for k in range(cs.n):
                row = f"| {k} | {_fmt(axes[k])} | {_fmt(shares[k])} |"
                for images in (cones, vcones):
                    mine = images[k][i, j] if k < len(images) else np.full(3, np.nan)
                    ratio = np.where(shares[k] > 1e-6, mine / np.maximum(shares[k], 1e-12), np.nan)
                    row += f" {_fmt(mine)} | " + " ".join("-" if not np.isfinite(r) else f"{r:.2f}" for r in ratio) + " |"
                print(row)
            print()
    finally:
        for r in (direct, vct, lrsm):
            r.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
