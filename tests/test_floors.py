"""CI-sized validation of the noise floors against an exact truth (bench/floor_validation.py: the full table
against converged renders, docs/NOISE_FLOORS.md).

The floor is the score a perfect technique gets: ``metric(R, G)`` with ``G`` the noise-free image.  Here
``G`` is known exactly and the reference is a Monte Carlo estimate with the skewed noise of real renders:
each of N samples per pixel "hits" with probability 0.3 and then carries ``G / 0.3``, else 0 (at 64 spp
19 % relative noise, and zeros wherever no sample hits).  Every floor ``compare_frames`` reports must be
within the tolerance of ``E[metric(R, G)]`` (SSIM +-0.02, PSNR +-0.2 dB, the others +-5 %), and a metric
without a validated estimator must report NaN.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from harness.comparison import FLOOR_METRICS, compare_frames
from harness.floors import FLOOR_REFERENCE_FLOORS, HALVES_FLOORS, SSIM_NC_MIN
from renderers.frame import Frame

SIZE = 48
SEEDS = 3
HIT = 0.3
TOL = {"psnr": ("abs", 0.2), "ssim": ("abs", 0.02), "relmse": ("rel", 0.05), "mare": ("rel", 0.05),
       "flip": ("rel", 0.05), "de2000_mean": ("rel", 0.05), "de2000_p95": ("rel", 0.05)}


def _within(m, est, truth):
    kind, tol = TOL[m]
    return abs(est - truth) <= (tol if kind == "abs" else tol * abs(truth))


def _truth():
    yy, xx = np.mgrid[0:SIZE, 0:SIZE]
    g = np.stack([0.05 + 0.6 * xx / SIZE, 0.05 + 0.5 * yy / SIZE, 0.3 + 0.2 * np.sin(xx / 5) * np.cos(yy / 7)], -1)
    g[:10, :10] *= 0.05                                   # a dark corner
    return {"total": g, "indirect": 0.5 * g[..., ::-1]}


def _mc(rng, g, n):
    return (g * rng.binomial(n, HIT, g.shape) / (n * HIT)).astype(np.float32)


def _reference(rng, n):
    g = _truth()
    a = {c: _mc(rng, v, n // 2) for c, v in g.items()}
    b = {c: _mc(rng, v, n // 2) for c, v in g.items()}
    return Frame(images={c: (a[c] + b[c]) / 2 for c in g}, renderer="mitsuba",
                 aux={"halves": {c: (a[c], b[c]) for c in g}, "spp_halves": (n // 2, n // 2)})


def _means(spp):
    """Means over seeds of metric(R, G) and of the floors (with a 16x floor reference, and from the halves)."""
    truth = Frame(images={c: v.astype(np.float32) for c, v in _truth().items()}, renderer="truth")
    acc = {}
    for seed in range(SEEDS):
        rng = np.random.default_rng(seed)
        ref, hi = _reference(rng, spp), _reference(rng, 16 * spp)
        with_hi = compare_frames(ref, truth, exposure=1.0, intervals=False, floor_reference=hi)
        halves = compare_frames(ref, truth, exposure=1.0, intervals=False)
        for c in ("total", "indirect"):
            for m in FLOOR_METRICS:
                acc.setdefault((c, m), []).append((with_hi.metrics[f"{c}.{m}"], with_hi.metrics[f"noise.{c}.{m}"],
                                                   halves.metrics[f"noise.{c}.{m}"]))
    return {k: np.mean(v, axis=0) for k, v in acc.items()}, halves.params["noise_floor"]


@pytest.mark.parametrize("spp", (64, 256))
def test_every_floor_is_within_tolerance_of_a_perfect_technique(spp):
    means, notes = _means(spp)
    for (c, m), (truth, hi_floor, halves_floor) in means.items():
        if FLOOR_REFERENCE_FLOORS[m] is None:             # the halves' estimator serves both
            assert hi_floor == halves_floor or (math.isnan(hi_floor) and math.isnan(halves_floor)), (c, m)
        else:
            assert _within(m, hi_floor, truth), ("floor reference", spp, c, m, hi_floor, truth)
        spec = HALVES_FLOORS[m]
        if spec is None or spp < spec[1]:
            assert math.isnan(halves_floor), (spp, c, m)
            assert notes[m].startswith("none: ")
        elif m == "ssim" and math.isnan(halves_floor):
            assert truth < SSIM_NC_MIN + 0.02              # withheld only where the estimator is not trusted
        else:
            assert _within(m, halves_floor, truth), ("halves", spp, c, m, halves_floor, truth)


def test_the_old_estimators_fail_the_same_check():
    """metric(R, A): too optimistic for SSIM (R and A share noise), too low for relMSE."""
    from harness import metrics as M
    from harness.tonemap import tonemap

    rng = np.random.default_rng(0)
    ref, g = _reference(rng, 256), _truth()["total"]
    a, b = ref.aux["halves"]["total"]
    tm = tonemap
    got = M.ssim(tm(ref.images["total"]), tm(g)).value
    assert M.noise_floor(M.ssim, a, b, transform=tm).value - got > 0.02
    assert abs(M.ssim_noise_floor(a, b, transform=tm).value - got) <= 0.02
    # relMSE: metric(R, A) is 0.89x the truth at 16 spp here (0.44-0.73x on real Cornell renders)
    ref16 = _reference(np.random.default_rng(0), 16)
    a16, b16 = ref16.aux["halves"]["total"]
    assert M.noise_floor(M.relmse, a16, b16).value < 0.95 * M.relmse(ref16.images["total"], g).value
