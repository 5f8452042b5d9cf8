"""Validate every noise-floor estimator against a converged truth; print (and write) the table.

Usage::

    .venv/bin/python bench/floor_validation.py                       # Cornell 64x64 + Sponza 64x36
    .venv/bin/python bench/floor_validation.py --scenes cornell --spp 16 64 --seeds 2 --truth-spp 16384
    .venv/bin/python bench/floor_validation.py --markdown docs/NOISE_FLOORS.md

What it measures
----------------
A perfect technique outputs the noise-free image ``G``.  Against a reference ``R`` of ``N`` spp it
scores ``metric(R, G)``: that is the floor.  Here ``G`` is approximated by ``T``, a reference of
``--truth-spp`` samples (cached, as every reference; its own noise is ``N / truth_spp`` of ``R``'s
variance).  For each scene, ``N`` in ``--spp`` and ``--seeds`` independent seeds of ``R``, it
computes ``truth = mean over seeds of metric(R, T)`` and, for every estimator, the mean over seeds
of the estimate made from ``R``'s halves alone (or from a higher-spp reference ``H``):

* ``halves``: ``metric(R, A)`` (:func:`harness.metrics.noise_floor`);
* ``ssim_nc``: the noise-corrected SSIM (:func:`harness.metrics.ssim_noise_floor`), SSIM only;
* ``hi_ref``: ``metric(R, H)``, ``H`` a ``--hi-factor`` x ``N`` spp reference of another seed;
* ``hi_ref_c``: relMSE and PSNR only, the error of ``R`` against ``H`` less ``H``'s own noise
  term (:func:`harness.metrics.relmse_floor_hi`, :func:`harness.metrics.psnr_floor_hi`).

``shipped`` is what :func:`harness.comparison.compare_frames` reports as ``noise.*`` (NaN where
no estimator is trusted).  An estimator passes when it is within the tolerance of the truth at
every spp and scene: SSIM +-0.02 absolute, every other metric +-5 % relative (PSNR: +-0.2 dB).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from harness import metrics as M  # noqa: E402
from harness.comparison import FLOOR_METRICS, compare_frames, metric_values  # noqa: E402
from harness.references import get_reference  # noqa: E402
from harness.tonemap import tonemap  # noqa: E402
from scenes import load_scene  # noqa: E402

__all__ = ["main", "validate", "TOLERANCES", "passes"]

#: (kind, tolerance): "abs" absolute difference, "rel" relative to the truth.
TOLERANCES = {"psnr": ("abs", 0.2), "ssim": ("abs", 0.02), "relmse": ("rel", 0.05), "mare": ("rel", 0.05),
              "flip": ("rel", 0.05), "de2000_mean": ("rel", 0.05), "de2000_p95": ("rel", 0.05)}
SIZES = {"cornell": (64, 64), "sponza": (64, 36)}


def passes(metric: str, estimate: float, truth: float) -> bool:
    """True when ``estimate`` is within :data:`TOLERANCES` of ``truth``."""
    kind, tol = TOLERANCES[metric]
    if not (math.isfinite(estimate) and math.isfinite(truth)):
        return False
    if kind == "abs":
        return abs(estimate - truth) <= tol
    return abs(estimate - truth) <= tol * abs(truth)


def _estimates(ref_frame, hi_frame, truth_frame, comp: str, exposure: float) -> dict[str, dict[str, float]]:
    r = ref_frame.images[comp]
    a, b = ref_frame.aux["halves"][comp]
    w = tuple(x / sum(ref_frame.aux["spp_halves"]) for x in ref_frame.aux["spp_halves"])
    out = {"truth": metric_values(r, truth_frame.images[comp], exposure=exposure)}
    nr, nt = M.noise_floor_pair(a, b, weights=w)
    out["halves"] = metric_values(nr, nt, exposure=exposure)
    out["ssim_nc"] = {"ssim": M.ssim_noise_floor(a, b, weights=w,
                                                 transform=lambda x: tonemap(x, exposure)).value}
    if hi_frame is not None:
        out["hi_ref"] = metric_values(r, hi_frame.images[comp], exposure=exposure)
        ha, hb = hi_frame.aux["halves"][comp]
        hw = tuple(x / sum(hi_frame.aux["spp_halves"]) for x in hi_frame.aux["spp_halves"])
        out["hi_ref_c"] = {"relmse": M.relmse_floor_hi(r, ha, hb, weights=hw).value,
                           "psnr": M.psnr_floor_hi(r, ha, hb, weights=hw,
                                                   transform=lambda x: tonemap(x, exposure)).value}
    res = compare_frames(ref_frame, truth_frame, exposure=exposure, components=(comp,))
    out["shipped"] = {m: res.metrics[f"noise.{comp}.{m}"] for m in FLOOR_METRICS}
    return out


def validate(scenes, spps, seeds: int, truth_spp: int, hi_factor: int, components=("total", "indirect"),
             log=print) -> list[dict]:
    """Rows ``{scene, spp, component, metric, truth, <estimator>...}``: means over ``seeds``."""
    rows = []
    for name in scenes:
        scene = load_scene(name, size=SIZES.get(name, (64, 64)))
        truth, _, _ = get_reference(scene, spp=truth_spp, seed=1000)
        for spp in spps:
            acc: dict = {}
            for seed in range(seeds):
                ref, _, _ = get_reference(scene, spp=spp, seed=seed)
                hi = None
                if hi_factor and spp * hi_factor < truth_spp:
                    hi, _, _ = get_reference(scene, spp=spp * hi_factor, seed=500 + seed)
                for comp in components:
                    est = _estimates(ref, hi, truth, comp, scene.exposure)
                    for e, vals in est.items():
                        for m, v in vals.items():
                            acc.setdefault((comp, m), {}).setdefault(e, []).append(float(v))
            for (comp, m), by in sorted(acc.items()):
                if m not in TOLERANCES:
                    continue
                row = {"scene": name, "size": "x".join(map(str, scene.camera.resolution))
                       if hasattr(scene.camera, "resolution") else f"{scene.camera.width}x{scene.camera.height}",
                       "spp": spp, "component": comp, "metric": m}
                row.update({e: float(np.mean(v)) for e, v in by.items()})
                rows.append(row)
            log(f"{name} {spp} spp done")
    return rows


ESTIMATORS = ("halves", "ssim_nc", "hi_ref", "hi_ref_c", "shipped")


def _fmt(v: float) -> str:
    return "—" if not math.isfinite(v) else (f"{v:.4g}")


def table(rows: list[dict], hi_factor: int, truth_spp: int, seeds: int) -> str:
    """Markdown table; each estimate followed by ok / FAIL against the tolerance."""
    lines = [f"Truth: {truth_spp} spp; means over {seeds} seeds; hi_ref: {hi_factor}x spp.",
             "",
             "| scene | spp | component | metric | truth | " + " | ".join(ESTIMATORS) + " |",
             "|---|---|---|---|---|" + "---|" * len(ESTIMATORS)]
    for r in rows:
        cells = []
        for e in ESTIMATORS:
            v = r.get(e, float("nan"))
            if not math.isfinite(v):
                cells.append("—")
            else:
                cells.append(f"{_fmt(v)} {'ok' if passes(r['metric'], v, r['truth']) else 'FAIL'}")
        lines.append(f"| {r['scene']} | {r['spp']} | {r['component']} | {r['metric']} | {_fmt(r['truth'])} | "
                     + " | ".join(cells) + " |")
    summary = ["", "Estimator passes at every scene, spp and component:", ""]
    for m in TOLERANCES:
        ok = [e for e in ESTIMATORS if all(
            math.isfinite(r.get(e, float("nan"))) and passes(m, r[e], r["truth"])
            for r in rows if r["metric"] == m)]
        summary.append(f"- {m}: {', '.join(ok) if ok else 'none'}")
    shipped = [r for r in rows if math.isfinite(r.get("shipped", float("nan")))]
    bad = [f"{r['scene']} {r['spp']} {r['component']} {r['metric']}" for r in shipped
           if not passes(r["metric"], r["shipped"], r["truth"])]
    summary += ["", f"shipped (compare_frames from the halves): {len(shipped)} of {len(rows)} floors reported, "
                f"{len(shipped) - len(bad)} within tolerance" + (f"; outside: {', '.join(bad)}" if bad else "")]
    return "\n".join(lines + summary) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", nargs="+", default=["cornell", "sponza"])
    p.add_argument("--spp", nargs="+", type=int, default=[16, 64, 256])
    p.add_argument("--seeds", type=int, default=4)
    p.add_argument("--truth-spp", type=int, default=65536)
    p.add_argument("--hi-factor", type=int, default=16)
    p.add_argument("--markdown", type=Path, default=None, help="also write the table to this file")
    a = p.parse_args(argv)
    rows = validate(a.scenes, a.spp, a.seeds, a.truth_spp, a.hi_factor, log=lambda s: print(s, flush=True))
    text = table(rows, a.hi_factor, a.truth_spp, a.seeds)
    print(text)
    if a.markdown:
        from harness.atomic import write_text

        write_text(a.markdown, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
