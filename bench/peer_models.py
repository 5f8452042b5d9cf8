"""Print the per-model tables of the VCT and RSM READMEs: each opacity model / sampling mode against
Mitsuba on Cornell (issue 16).

Usage::

    .venv/bin/python bench/peer_models.py --technique vct --size 160x120 --spp 16384
    .venv/bin/python bench/peer_models.py --technique rsm --rounds 3

Columns: indirect mean ratio (technique / Mitsuba), indirect relMSE, scale-fitted relMSE with its
factor k (harness/metrics/scale_fit.py: the error left after the best single global factor),
floor colour bleeding (R/G of the mean indirect on the floor near the red wall, x < -0.6, and near
the green wall, x > 0.6; ``contrast`` = (R/G red side) / (R/G green side) relative to Mitsuba's)
and cost: median frame ms over ``--rounds`` rounds in which every model renders once in turn
(round-robin in one process, so the load of other processes hits all models alike), and that
median relative to the first row's.

``--grid-phases n`` (VCT): every VCT model is also rendered at grid placements 1..n-1 (the knob
``grid_phase``: sub-voxel shifts of the grid, Roberts' R3 points in [-0.5, 0.5)^3 voxels) and each
image column shows the value at placement 0 followed by the mean and range over the n placements:
how much of a VCT figure is owed to where its voxels happen to fall.  The bracketed reference-noise
interval of the bleeding is placement 0's.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

__all__ = ["MODELS", "floor_bleeding", "bleeding_contrast", "main"]

#: Named configurations per technique (the first is the default).
MODELS = {
    "vct": [
        ("default (occupancy, conservative, offsets 3/3, grid_border exit, aniso_blend dir2, "
         "opacity_interp optical_depth)", {}),
        ("opacity_interp opacity (Crassin's interpolation; the default before this change)",
         {"opacity_interp": "opacity"}),
        ("aniso_blend projected", {"aniso_blend": "projected"}),
        ("aniso_blend projected, opacity_interp opacity", {"aniso_blend": "projected", "opacity_interp": "opacity"}),
        ("aniso_blend spread (the cone's direction moments, not its axis's)", {"aniso_blend": "spread"}),
        ("aniso_blend spread, lod_bias -1", {"aniso_blend": "spread", "lod_bias": -1.0}),
        ("grid_border stop", {"grid_border": "stop"}),
        ("grid_border clamp", {"grid_border": "clamp"}),
        ("not conservative", {"conservative": False}),
        ("opacity_model projected_area", {"opacity_model": "projected_area"}),
        ("projected_area, offsets 1/1, not conservative, stop, dir2 (pre-issue-16 default)",
         {"opacity_model": "projected_area", "conservative": False, "start_offset": 1.0, "normal_offset": 1.0,
          "grid_border": "stop", "aniso_blend": "dir2", "opacity_interp": "opacity"}),
        ("solid (Crassin: opaque from every side)", {"opacity_model": "solid"}),
        ("step 0.25", {"step": 0.25}),
        ("arrangement fibonacci", {"arrangement": "fibonacci"}),
        ("cones 16", {"cones": 16}),
        ("cones 6 vxgi (the public implementations' set: normal + 5 at 60 deg, 30 deg half-angle)",
         {"cones": 6, "arrangement": "vxgi"}),
        ("cones 6 rings (normal + 5, equal-cosine ring, 33.6 deg)", {"cones": 6}),
        ("lod_bias -0.5", {"lod_bias": -0.5}),
        ("lod_bias -1 (trilinear support = the sample's sphere)", {"lod_bias": -1.0}),
        ("lod_bias -1.5", {"lod_bias": -1.5}),
        ("lod_bias -2", {"lod_bias": -2.0}),
    ],
    "rsm": [
        ("default: 2005 disc, xi1^2 weights, 400 samples", {}),
        ("disc, unbiased xi1 weights", {"weighting": "unbiased"}),
        ("whole map uniform, 400", {"sampling": "uniform"}),
        ("whole map flux, 400", {"sampling": "flux"}),
        ("whole map uniform, 2048", {"sampling": "uniform", "samples": 2048}),
        ("whole map flux, 2048", {"sampling": "flux", "samples": 2048}),
    ],
}


def floor_bleeding(image: np.ndarray, red_side: np.ndarray, green_side: np.ndarray) -> tuple[float, float]:
    """(R/G of the mean of ``image`` over ``red_side``, R/G over ``green_side``); masks are (H, W) bool."""
    r, g = image[red_side].mean(axis=0), image[green_side].mean(axis=0)
    return float(r[0] / r[1]), float(g[0] / g[1])


def bleeding_contrast(reference, test: np.ndarray, red_side: np.ndarray, green_side: np.ndarray, *,
                      z: float = 1.96) -> dict:
    """Floor colour-bleeding contrast of ``test`` relative to the reference, with its reference-noise interval.

    contrast = [(R/G of ``test`` over ``red_side``) / (R/G over ``green_side``)] / the same of the
    reference's indirect image (1 = Mitsuba's contrast).  ``test`` is deterministic; the spread is the
    reference's Monte Carlo noise, from its two independent halves (``reference.aux['halves']``): per
    pixel d = (a - b) / 2 has the variance of the full-spp pixel (equal halves), and the delta method on
    log contrast gives var = sum over the red side of (d_R / (n M_R) - d_G / (n M_G))^2 plus the same over
    the green side (M: the region's mean of that channel, n: its pixel count).  Returns ``contrast``,
    ``lo``/``hi`` (``contrast * exp(-/+ z sd)``), ``sd_log`` and ``ref_bleeding`` / ``bleeding`` (the
    (red-side R/G, green-side R/G) pairs).  Validated against independent reference seeds in
    ``tests/test_bleeding_interval.py`` (the spread over 16 seeds is 0.78-0.90x this estimate).
    """
    R = reference.images["indirect"]
    a, b = (np.asarray(h, np.float64) for h in reference.aux["halves"]["indirect"])
    d = 0.5 * (a - b)
    var = 0.0
    for mask in (red_side, green_side):
        m = R[mask].astype(np.float64).mean(axis=0)
        n = int(mask.sum())
        var += float(np.sum((d[mask][:, 0] / (n * m[0]) - d[mask][:, 1] / (n * m[1])) ** 2))
    ref_b, test_b = floor_bleeding(R, red_side, green_side), floor_bleeding(test, red_side, green_side)
    c = (test_b[0] / test_b[1]) / (ref_b[0] / ref_b[1])
    sd = float(np.sqrt(var))
    return {"contrast": float(c), "lo": float(c * np.exp(-z * sd)), "hi": float(c * np.exp(z * sd)),
            "sd_log": sd, "ref_bleeding": ref_b, "bleeding": test_b}


def _floor_masks(frame):
    b = frame.aux["buffers"]
    s = b["supersample"]
    p = b["position"][s // 2::s, s // 2::s]
    x, y, cov = p[..., 0], p[..., 1], p[..., 3] > 0
    floor = cov & (y < -0.99)
    return floor & (x < -0.6), floor & (x > 0.6)


def measure(technique: str, *, size, spp: int, rounds: int, scene_name: str = "cornell",
            lrsm_row: bool = True, grid_phases: int = 1, only: tuple[str, ...] = ()) -> list[dict]:
    from harness.metrics import relmse, scale_fitted_relmse
    from harness.references import get_reference
    from renderers.registry import create_renderer
    from scenes import load_scene

    scene = load_scene(scene_name, size=size)
    ref, _, _ = get_reference(scene, spp=spp, seed=0)
    R = ref.images["indirect"]
    from renderers.presets import builtin_presets

    lrsm_rows = [("lrsm", "LRSM default", {}), ("lrsm", "LRSM paper preset", builtin_presets("lrsm").get("paper", {})),
                 ("lrsm", "LRSM cone_spread (the cone's direction moments, as VCT's spread blend)", {"cone_spread": True})]
    own = [(technique, n, c) for i, (n, c) in enumerate(MODELS[technique])
           if i == 0 or not only or any(o in n for o in only)]  # the default always: it is the cost unit
    models = own + (lrsm_rows if lrsm_row else [])
    renderers = {t: create_renderer(t) for t in {m[0] for m in models}}
    rows = [{"technique": t, "model": n, "config": c, "ms": []} for t, n, c in models]
    try:
        for row in rows:  # warm-up + the measured images
            r = renderers[row["technique"]]
            r.render(scene, config=row["config"])
            f = r.render(scene, config=row["config"], capture_buffers=True)
            T = f.images["indirect"]
            fit = scale_fitted_relmse(R, T)
            row.update(ratio=float(T.mean() / R.mean()), relmse=relmse(R, T).value, fit=fit.value,
                       k=fit.stats["scale"])
            red, green = _floor_masks(f)
            bc = bleeding_contrast(ref, T, red, green)
            row.update(bleed_ref=bc["ref_bleeding"], bleed=bc["bleeding"], bleed_lo=bc["lo"], bleed_hi=bc["hi"])
            row["phases"] = [{"ratio": row["ratio"], "relmse": row["relmse"], "bleeding": bc["contrast"]}]
            if row["technique"] == "vct":
                for i in range(1, grid_phases):
                    T = r.render(scene, config={**row["config"], "grid_phase": i}).images["indirect"]
                    row["phases"].append({"ratio": float(T.mean() / R.mean()), "relmse": relmse(R, T).value,
                                          "bleeding": bleeding_contrast(ref, T, red, green)["contrast"]})
        # timed on one renderer per model: a shared one reallocates its grid or maps whenever consecutive
        # models differ in a size (resolution, rsm_size, layers), and the round-robin switches every frame
        timed = [renderers.setdefault(f"timing:{i}", create_renderer(row["technique"])) for i, row in enumerate(rows)]
        for row, r in zip(rows, timed):
            r.render(scene, config=row["config"])  # warm-up (shader variants, allocation)
        for _ in range(rounds):
            for row, r in zip(rows, timed):
                t0 = time.perf_counter()
                r.render(scene, config=row["config"])
                row["ms"].append(1e3 * (time.perf_counter() - t0))
    finally:
        for r in renderers.values():
            r.close()
    return rows


def _format(rows, *, size, spp, rounds) -> str:
    out = [f"cornell {size[0]}x{size[1]}, Mitsuba {spp} spp; cost: median of {rounds} round-robin frames "
           "(llvmpipe, shared machine)", "",
           "| model | ind/ref | relMSE | scale-fitted relMSE (k) | floor R/G red -> green (Mitsuba) | "
           "bleeding contrast vs Mitsuba [95 % reference noise] | frame ms | cost vs first |", "|---|---|---|---|---|---|---|---|"]
    base = float(np.median(rows[0]["ms"])) if rows[0]["ms"] else float("nan")

    def spread(r, key, fmt):
        v = [p[key] for p in r.get("phases", [])]
        if len(v) < 2:
            return ""
        return f" (over {len(v)} grid placements: {fmt.format(np.mean(v))}, {fmt.format(min(v))}-{fmt.format(max(v))})"

    for r in rows:
        (br, bg), (tr, tg) = r["bleed_ref"], r["bleed"]
        ms = float(np.median(r["ms"])) if r["ms"] else float("nan")
        out.append(f"| {r['model']} | {r['ratio']:.3f}{spread(r, 'ratio', '{:.3f}')} | "
                   f"{r['relmse']:.4f}{spread(r, 'relmse', '{:.4f}')} | {r['fit']:.4f} ({r['k']:.2f}) | "
                   f"{tr:.2f} -> {tg:.2f} ({br:.2f} -> {bg:.2f}) | {(tr / tg) / (br / bg):.3f}x "
                   f"[{r['bleed_lo']:.3f}, {r['bleed_hi']:.3f}]{spread(r, 'bleeding', '{:.3f}x')} | {ms:.0f} | "
                   f"{ms / base:.2f}x |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--technique", choices=sorted(MODELS), required=True)
    ap.add_argument("--size", default="160x120", help="WxH (default 160x120)")
    ap.add_argument("--spp", type=int, default=4096,
                    help="Mitsuba reference spp (default 4096: the floor's R/G is a ratio of noisy means, which a "
                         "256-spp reference over-states by ~1.5 %%; 16384 for the README tables, ~80 s at 160x120)")
    ap.add_argument("--rounds", type=int, default=3, help="round-robin timing rounds (default 3)")
    ap.add_argument("--json", default=None, help="also write the rows to this JSON file")
    ap.add_argument("--grid-phases", type=int, default=1,
                    help="VCT: also render every model at grid placements 1..n-1 (knob grid_phase) and show mean "
                         "and range over the n placements (default 1: placement 0 only)")
    ap.add_argument("--models", nargs="+", default=(),
                    help="only the models whose label contains one of these strings (the default is always run)")
    args = ap.parse_args(argv)
    if args.grid_phases < 1:
        ap.error("--grid-phases must be >= 1")
    w, h = (int(v) for v in args.size.lower().split("x"))
    rows = measure(args.technique, size=(w, h), spp=args.spp, rounds=args.rounds, grid_phases=args.grid_phases,
                   only=tuple(args.models))
    print(_format(rows, size=(w, h), spp=args.spp, rounds=args.rounds))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1, default=float))
    return 0


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(main())
