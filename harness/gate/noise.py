"""How much a gated metric moves with the Monte Carlo noise of its reference: the source of its tolerance.

The GL renderers are deterministic, so on one machine a gated quality metric
repeats bit for bit; what moves it without any code change is the *reference*:
rebuilding the committed Mitsuba reference (another seed, another machine)
draws a new noisy estimate.  :func:`metric_noise` measures that spread for each
metric of one job by a parametric bootstrap of the reference:

* the per-pixel variance of each reference component is estimated from its two
  halves, ``Var(m) ~ (a - b)^2 / 4`` pooled over a 3x3 neighbourhood
  (:func:`harness.gate.statistics.half_variance`, the estimator the reference
  z-test uses);
* ``draws`` perturbed references are made, ``direct* = direct + N(0, Var_direct)``,
  ``indirect* = indirect + N(0, Var_indirect)``, ``total* = direct* + indirect*``
  (clipped at 0; seeded, so the result repeats);
* every metric is computed against each perturbed reference through
  :func:`harness.comparison.compare_frames` (so it follows the project's metric
  definitions), and its standard deviation over the draws is the metric's
  reference noise ``sigma``.

A tolerance derived from it (:func:`noise_tolerance`) is ``z * sqrt(2) * sigma``:
the baseline and a later run may each have been measured against an independent
reference draw (``sqrt(2)``), and ``z`` (the suite's ``gate.noise_z``) sets the
false-alarm rate.
"""
from __future__ import annotations

import math

import numpy as np

from renderers.frame import Frame

from .statistics import half_variance

__all__ = ["metric_noise", "noise_tolerance", "perturbed_reference", "DEFAULT_DRAWS"]

#: Bootstrap draws per job (sigma's relative standard error is ~1/sqrt(2*(draws-1)) = 18 % at 16).
DEFAULT_DRAWS = 16


def perturbed_reference(reference: Frame, rng: np.random.Generator) -> Frame:
    """One draw of the reference with fresh noise of its own measured per-pixel variance (see module docstring)."""
    halves = reference.aux["halves"]
    out = {}
    for c in ("direct", "indirect"):
        img = np.asarray(reference.images[c], np.float64)
        sd = np.sqrt(np.maximum(half_variance(*halves[c]), 0.0))  # pooling may round to tiny negatives
        out[c] = np.maximum(img + rng.standard_normal(img.shape) * sd, 0.0)
    out["total"] = out["direct"] + out["indirect"]
    return Frame(images={k: v.astype(np.float32) for k, v in out.items()}, renderer=reference.renderer,
                 device=reference.device)


def metric_noise(reference: Frame, test: Frame, metrics, *, exposure: float, draws: int = DEFAULT_DRAWS,
                 seed: int = 0) -> dict[str, float]:
    """Standard deviation of each of ``metrics`` over ``draws`` bootstrap draws of the reference.

    Parameters
    ----------
    reference : Frame
        Mitsuba reference with ``aux['halves']`` for ``direct`` and ``indirect``.
    test : Frame
        The technique's frame.
    metrics : iterable of str
        ``"<component>.<name>"`` keys of :func:`harness.comparison.compare_frames`.
    exposure : float, keyword-only
    draws : int, keyword-only
    seed : int, keyword-only

    Returns
    -------
    dict
        metric -> sigma (same unit as the metric); NaN where the metric is undefined in a draw.
    """
    from harness.comparison import compare_frames

    metrics = list(metrics)
    comps = tuple(sorted({m.split(".", 1)[0] for m in metrics}))
    rng = np.random.default_rng(seed)
    vals: dict[str, list[float]] = {m: [] for m in metrics}
    for _ in range(draws):
        ref = perturbed_reference(reference, rng)
        res = compare_frames(ref, test, exposure=exposure, maps_dir=None, flip=False, components=comps,
                             noise_floor=False)
        for m in metrics:
            vals[m].append(float(res.metrics.get(m, math.nan)))
    out = {}
    for m, v in vals.items():
        a = np.asarray(v, np.float64)
        out[m] = float(np.std(a, ddof=1)) if np.all(np.isfinite(a)) and a.size > 1 else math.nan
    return out


def noise_tolerance(sigma: float, *, z: float) -> float:
    """Allowed move of a metric with reference noise ``sigma``: ``z * sqrt(2) * sigma``."""
    return float(z) * math.sqrt(2.0) * float(sigma)
