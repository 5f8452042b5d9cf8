"""Which noise-floor estimator each metric gets, and where it was validated.

The floor of a metric is the score a perfect technique (the noise-free image) would get
against this reference.  ``bench/floor_validation.py`` measured every estimator of
:mod:`harness.metrics.noise_floor` against converged references (Cornell 64x64, Sponza
96x54, 16/64/256 spp; table and tolerances in ``docs/NOISE_FLOORS.md``).  Only estimators
within tolerance are used, and only from the smallest reference spp at which they passed;
elsewhere the floor is NaN and :func:`floor_notes` says why.

Two sources:

* the reference's halves (always rendered): :data:`HALVES_FLOORS`;
* a *floor reference* ``H``, an independent reference of many more samples (16x in the
  validation) with its own halves: :data:`FLOOR_REFERENCE_FLOORS`, every metric.
"""
from __future__ import annotations

import math

import numpy as np

from . import metrics as _metrics
from .tonemap import tonemap

__all__ = ["SSIM_NC_MIN", "HALVES_FLOORS", "FLOOR_REFERENCE_FLOORS", "NO_HALVES_FLOOR_REASON", "floor_notes",
           "floors_from_halves", "floors_from_reference"]

#: metric -> (estimator, smallest validated reference spp) using the reference's halves, or None.
#: ``"halves"`` is ``metric(R, A)``; ``"ssim_nc"`` :func:`harness.metrics.ssim_noise_floor`.
HALVES_FLOORS: dict[str, tuple[str, int] | None] = {
    "psnr": ("halves", 256),
    "ssim": ("ssim_nc", 16),
    "relmse": None,
    "mare": None,
    "flip": ("halves", 64),
    "de2000_mean": ("halves", 256),
    "de2000_p95": ("halves", 256),
}

#: The noise-corrected SSIM floor is used only where it is at least this high: on very noisy
#: references (16 spp: true floors 0.48-0.66) it overestimated the floor by 0.05-0.11 (estimates
#: 0.56-0.71); at and above 0.75 it was within 0.015 in every validated case (Cornell and Sponza
#: 64/256 spp, synthetic Monte Carlo noise).
SSIM_NC_MIN = 0.75

#: metric -> estimator with a floor reference ``H`` (validated at 16x the reference's spp):
#: ``"hi_ref_c"`` the error against ``H`` less ``H``'s own noise (relMSE, PSNR), ``"hi_ref"``
#: ``metric(R, H)``.
#: None: the floor reference does not help (ΔE00 p95: ``metric(R, H)`` 5.1 % high on Sponza 64 spp
#: indirect), the halves' estimator and its spp rule apply.
FLOOR_REFERENCE_FLOORS = {"psnr": "hi_ref_c", "ssim": "hi_ref", "relmse": "hi_ref_c", "mare": "hi_ref",
                          "flip": "hi_ref", "de2000_mean": "hi_ref", "de2000_p95": None}

#: Why a metric has no floor from the halves alone.
NO_HALVES_FLOOR_REASON = {
    "relmse": "metric(R, A) is 0.44-0.97x the true floor (Monte Carlo noise is skewed and correlated "
              "with R, which relMSE divides by); give a floor reference (16x spp) for one",
    "mare": "metric(R, A) is 0.55-0.97x the true floor (0.94x on Sponza at 256 spp); give a floor "
            "reference (16x spp) for one",
}


def floor_notes(spp: float | None) -> dict[str, str]:
    """metric -> how its floor is obtained from the halves of a ``spp`` reference, or why it is NaN."""
    out = {}
    for m, spec in HALVES_FLOORS.items():
        if spec is None:
            out[m] = "none: " + NO_HALVES_FLOOR_REASON[m]
        elif spp is not None and spp < spec[1]:
            out[m] = f"none: the {spec[0]} estimator is validated from {spec[1]} spp, this reference has {spp:g}"
        elif spp is None and spec[1] > 16:
            out[m] = f"none: the reference's spp is unknown and the {spec[0]} estimator is validated from {spec[1]} spp"
        else:
            out[m] = {"halves": "metric(R, A) of the reference halves (harness.metrics.noise_floor)",
                      "ssim_nc": f"noise-corrected SSIM of the halves (harness.metrics.ssim_noise_floor); NaN "
                                 f"where it is below {SSIM_NC_MIN} (too noisy a reference for the estimator)"
                      }[spec[0]]
    return out


def floors_from_halves(values_of, half_a: np.ndarray, half_b: np.ndarray, *, weights: tuple[float, float],
                       spp: float | None, exposure: float) -> dict[str, float]:
    """Floors of :data:`HALVES_FLOORS` (NaN where :func:`floor_notes` says none).

    ``values_of(reference, test)`` returns the metric dict of a linear pair (the comparison's own
    metric code, so the floor is measured exactly as the score).
    """
    notes = floor_notes(spp)
    nr, nt = _metrics.noise_floor_pair(half_a, half_b, weights=weights)
    vals = values_of(nr, nt)
    out = {}
    for m in HALVES_FLOORS:
        if notes[m].startswith("none:"):
            out[m] = float("nan")
        elif HALVES_FLOORS[m][0] == "ssim_nc":
            v = _metrics.ssim_noise_floor(half_a, half_b, weights=weights,
                                          transform=lambda x: tonemap(x, exposure)).value
            out[m] = v if v >= SSIM_NC_MIN else float("nan")
        else:
            out[m] = float(vals[m])
    return out


def floors_from_reference(values_of, reference: np.ndarray, hi_a: np.ndarray, hi_b: np.ndarray, *,
                          weights: tuple[float, float], exposure: float) -> dict[str, float]:
    """Floors from a floor reference ``H = w_a H_A + w_b H_B``: the metrics of :data:`FLOOR_REFERENCE_FLOORS`
    that are not None (the caller takes the others from :func:`floors_from_halves`)."""
    hr, _ = _metrics.noise_floor_pair(hi_a, hi_b, weights=weights)
    vals = values_of(reference, hr)
    out = {m: float(vals[m]) for m, e in FLOOR_REFERENCE_FLOORS.items() if e is not None}
    out["relmse"] = _metrics.relmse_floor_hi(reference, hi_a, hi_b, weights=weights).value
    out["psnr"] = _metrics.psnr_floor_hi(reference, hi_a, hi_b, weights=weights,
                                         transform=lambda x: tonemap(x, exposure)).value
    return {k: (v if math.isfinite(v) or k == "psnr" else float("nan")) for k, v in out.items()}
