"""Is a freshly rendered Monte Carlo reference consistent with the committed one?

A per-pixel z-test in the spirit of Mitsuba 3's own render tests
(``src/render/tests/test_renders.py`` compares a render with a reference
through ``z = |mean - ref| / sqrt(var / spp)``).  Here *both* images are
noisy estimates, and each brings the two half-spp renders it was averaged
from (``frame.aux['halves']``), which give the noise without any extra
rendering:

* for an image ``m = (a + b) / 2`` made of two independent halves ``a`` and
  ``b`` (each at half the spp), ``E[(a - b)^2] = 4 Var(m)``, so the per-pixel
  variance of ``m`` is estimated by ``(a - b)^2 / 4``;
* one pixel's estimate has a single degree of freedom, far too noisy to
  divide by, so it is pooled over a ``(2 r + 1)^2`` neighbourhood
  (:data:`POOL_RADIUS`) before use;
* ``z = (fresh - committed) / sqrt(Var(fresh) + Var(committed))`` per pixel
  and colour channel; under the hypothesis "both estimate the same image"
  ``z`` is roughly standard normal (Student-t-like through the pooled
  variance).

The test fails when either

* the fraction of ``|z| > Z_OUTLIER`` exceeds :data:`MAX_OUTLIER_FRACTION`
  (localised differences: a moved object, a broken light), or
* the mean of ``z^2`` exceeds :data:`MAX_MEAN_Z2` (a chi-square-style test of
  small but global differences: a 5 % brighter light moves every pixel a
  little).

Pixels whose pooled variance is below :data:`VARIANCE_FLOOR` in both images
use the floor (as Mitsuba sanitises its variance images), so an exact match
of noiseless pixels gives ``z = 0`` and an exact mismatch a huge ``z``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "ConsistencyResult",
    "half_variance",
    "z_scores",
    "consistency_test",
    "Z_OUTLIER",
    "MAX_OUTLIER_FRACTION",
    "MAX_MEAN_Z2",
    "POOL_RADIUS",
    "VARIANCE_FLOOR",
]

#: |z| beyond which a pixel channel counts as an outlier (P(|N(0,1)| > 4) = 6.3e-5).
Z_OUTLIER = 4.0
#: Allowed fraction of outliers.  Under the null the pooled variance has ~9 degrees of freedom and
#: P(|t_9| > 4) = 3.1e-3.  Measured (Cornell 64x64, committed 4096 spp vs fresh 64 spp, 20 seeds):
#: null fractions 0.0042-0.0075 (total), 0.0029-0.0058 (indirect), up to 0.0094 (direct); a 5 %
#: brighter total gives 0.026.  The bound leaves a 2x margin over the worst null value.
MAX_OUTLIER_FRACTION = 0.02
#: Allowed mean of z^2.  Null expectation for t_9 is 9/7 = 1.29; measured null 1.18-1.44 (total),
#: 1.13-1.30 (indirect), 0.68-1.75 (direct); a 5 % brighter total gives 2.85, 3 % gives 1.79.
MAX_MEAN_Z2 = 2.0
#: Neighbourhood radius (pixels) over which the per-pixel variance estimate is averaged.
POOL_RADIUS = 1
#: Smallest variance used (radiance^2): only keeps noiseless pixels (exact zeros) from dividing by 0.
VARIANCE_FLOOR = 1e-12


@dataclass(frozen=True)
class ConsistencyResult:
    """Outcome of :func:`consistency_test`.

    Attributes
    ----------
    passed : bool
    outlier_fraction : float
        Fraction of pixel channels with ``|z| > Z_OUTLIER``.
    mean_z2 : float
        Mean of ``z^2`` over pixels and channels.
    z : ndarray
        float32 (H, W, 3) signed z-scores.
    reasons : tuple of str
        Why it failed (empty when it passed).
    bounds : dict
        ``z_outlier``, ``max_outlier_fraction``, ``max_mean_z2``, ``pool_radius`` used.
    """

    passed: bool
    outlier_fraction: float
    mean_z2: float
    z: np.ndarray
    reasons: tuple[str, ...]
    bounds: dict

    def summary(self) -> str:
        b = self.bounds
        return (f"outliers(|z|>{b['z_outlier']:g}) = {self.outlier_fraction:.2e} "
                f"(max {b['max_outlier_fraction']:g}), mean z^2 = {self.mean_z2:.3f} (max {b['max_mean_z2']:g})")


def _pool(a: np.ndarray, radius: int) -> np.ndarray:
    if radius <= 0:
        return a
    from scipy.ndimage import uniform_filter

    size = (2 * radius + 1, 2 * radius + 1) + (1,) * (a.ndim - 2)
    return uniform_filter(a, size=size, mode="nearest")


def half_variance(a: np.ndarray, b: np.ndarray, *, pool_radius: int = POOL_RADIUS) -> np.ndarray:
    """Variance (radiance^2) of ``(a + b) / 2`` per pixel and channel, from its two halves, pooled."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    if a.shape != b.shape:
        raise ValueError(f"halves have different shapes {a.shape} and {b.shape}")
    return _pool((a - b) ** 2 / 4.0, pool_radius)


def z_scores(fresh: np.ndarray, fresh_var: np.ndarray, committed: np.ndarray,
             committed_var: np.ndarray) -> np.ndarray:
    """Signed per-pixel, per-channel z of the difference of two independent estimates."""
    f = np.asarray(fresh, dtype=np.float64)
    c = np.asarray(committed, dtype=np.float64)
    if f.shape != c.shape:
        raise ValueError(f"images have different shapes {f.shape} and {c.shape}")
    var = np.maximum(np.asarray(fresh_var, np.float64) + np.asarray(committed_var, np.float64), VARIANCE_FLOOR)
    return ((f - c) / np.sqrt(var)).astype(np.float32)


def consistency_test(fresh: np.ndarray, fresh_halves: tuple[np.ndarray, np.ndarray],
                     committed: np.ndarray, committed_halves: tuple[np.ndarray, np.ndarray], *,
                     z_outlier: float = Z_OUTLIER, max_outlier_fraction: float = MAX_OUTLIER_FRACTION,
                     max_mean_z2: float = MAX_MEAN_Z2, pool_radius: int = POOL_RADIUS) -> ConsistencyResult:
    """Test whether ``fresh`` and ``committed`` estimate the same image (see the module docstring).

    Parameters
    ----------
    fresh, committed : ndarray
        float (H, W, 3) linear radiance, each the mean of its two halves.
    fresh_halves, committed_halves : (ndarray, ndarray)
        The half-spp renders each image was averaged from.
    z_outlier, max_outlier_fraction, max_mean_z2, pool_radius : keyword-only
        The test's bounds (defaults: the module constants).
    """
    vf = half_variance(*fresh_halves, pool_radius=pool_radius)
    vc = half_variance(*committed_halves, pool_radius=pool_radius)
    z = z_scores(fresh, vf, committed, vc)
    z64 = z.astype(np.float64)
    frac = float(np.mean(np.abs(z64) > z_outlier))
    mz2 = float(np.mean(z64 ** 2))
    reasons = []
    if not np.isfinite(mz2):
        reasons.append("non-finite z (NaN or inf in an image)")
    if frac > max_outlier_fraction:
        reasons.append(f"{frac:.2e} of pixel channels have |z| > {z_outlier:g} (max {max_outlier_fraction:g})")
    if mz2 > max_mean_z2:
        reasons.append(f"mean z^2 = {mz2:.3f} > {max_mean_z2:g}")
    bounds = {"z_outlier": z_outlier, "max_outlier_fraction": max_outlier_fraction, "max_mean_z2": max_mean_z2,
              "pool_radius": pool_radius}
    return ConsistencyResult(passed=not reasons, outlier_fraction=frac, mean_z2=mz2, z=z, reasons=tuple(reasons),
                             bounds=bounds)
