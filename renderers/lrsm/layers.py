"""Layer split: K light-space depth intervals derived from the scene's depth distribution.

The layered RSM splits the scene by *linear light depth* (the depth the core's
shadow map stores: distance along the light axis for a spot, along the light
direction from the near plane for a directional light) into ``K`` slabs
``[b_k, b_{k+1})``.  The paper gives no formula, only the intent ("where
objects are more concentrated, they are more stratified"), so three rules are
offered (knob ``split``):

``'quantile'`` (default)
    Boundaries at the ``k / K`` quantiles of the depth histogram of *all*
    surface fragments seen from the light (every rasterised fragment counts,
    not just the nearest one, so hidden surfaces also shape the split).  Each
    layer then holds about the same projected surface area.  No histogram bin
    may hold more than ``1 / K`` of the weight (bins above are capped,
    :func:`cap_bins`): a surface at one light depth facing the light (a ground
    plane under a spot) would otherwise take ``K - 1`` boundaries and leave
    the rest of the scene in one layer.
``'quantile_raw'``
    The same quantiles without the cap (this rule's behaviour before the cap).
``'kmeans'``
    1-D weighted k-means (Lloyd) on the histogram bins, deterministic (best of
    a quantile and an even initialisation); boundaries are the midpoints
    between neighbouring centres.  Layers then follow clusters of depth.
``'even'``
    ``K`` equal slabs between the nearest and farthest occupied depth.

The histogram is built on the GPU every frame (``passes/histogram.py``): nothing
is precomputed per scene or per light position.  Everything here is plain
numpy so it can be tested without a GL context; ``layer_index`` is the twin of
``layerOf`` in ``glsl/lrsm_layers.glsl``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "SPLIT_MODES",
    "LayerSplit",
    "split_even",
    "split_quantile",
    "cap_bins",
    "split_kmeans",
    "compute_split",
    "layer_index",
    "MIN_LAYER_FRACTION",
    "KMEANS_ITERATIONS",
]

#: Split rules offered by the ``split`` knob.
SPLIT_MODES = ("quantile", "quantile_raw", "kmeans", "even")
#: The thinnest allowed layer, as a fraction of the occupied depth range: quantiles of a histogram
#: with a few dominant bins (a flat floor facing the light) would otherwise give zero-width layers.
MIN_LAYER_FRACTION = 1e-3
#: Lloyd iterations of the 1-D k-means (it converges in far fewer on a 256-bin histogram).
KMEANS_ITERATIONS = 64


@dataclass(frozen=True)
class LayerSplit:
    """``K`` depth slabs.

    Attributes
    ----------
    boundaries : ndarray, float64 (K + 1,)
        Strictly increasing linear light depths (world units); layer ``k`` is
        ``[boundaries[k], boundaries[k + 1])``.  Depths below the first (above the
        last) boundary belong to the first (last) layer.
    mode : str
        The rule that produced them (one of :data:`SPLIT_MODES`).
    """

    boundaries: np.ndarray
    mode: str

    @property
    def count(self) -> int:
        return int(len(self.boundaries) - 1)

    def uniform_array(self, max_layers: int) -> np.ndarray:
        """float32 (max_layers + 1,) boundaries padded with the last one (for ``u_layer_bounds``)."""
        out = np.full(max_layers + 1, self.boundaries[-1], dtype=np.float32)
        out[: len(self.boundaries)] = self.boundaries
        return out


def _occupied_range(counts: np.ndarray, edges: np.ndarray) -> tuple[float, float] | None:
    nz = np.flatnonzero(counts > 0)
    if nz.size == 0:
        return None
    return float(edges[nz[0]]), float(edges[nz[-1] + 1])


def _enforce_increasing(b: np.ndarray) -> np.ndarray:
    """Make boundaries strictly increasing with a minimum layer width (keeps the end points)."""
    b = np.asarray(b, dtype=np.float64).copy()
    k = len(b) - 1
    lo, hi = b[0], b[-1]
    gap = MIN_LAYER_FRACTION * max(hi - lo, 1e-12)
    for i in range(1, k + 1):
        b[i] = max(b[i], b[i - 1] + gap)
    # pushing up may overshoot the end: pull back from the top, keeping the minimum gap
    b[k] = max(hi, b[k - 1] + gap) if b[k] > hi else hi
    for i in range(k - 1, 0, -1):
        b[i] = min(b[i], b[i + 1] - gap)
    return b


def split_even(z_min: float, z_max: float, k: int) -> np.ndarray:
    """``k`` equal slabs over ``[z_min, z_max]`` (world units); returns ``k + 1`` boundaries."""
    if k < 1:
        raise ValueError(f"layer count must be >= 1, got {k}")
    if not z_max > z_min:
        z_max = z_min + 1e-6
    return np.linspace(float(z_min), float(z_max), k + 1)


def cap_bins(counts: np.ndarray, k: int) -> np.ndarray:
    """Histogram weights with every bin capped so that none holds more than ``1 / k`` of the total.

    The cap is the level ``tau`` at which a capped bin holds exactly ``1 / k`` of the capped total,
    ``sum(min(counts, tau)) = k tau``.  Counts are returned unchanged when no bin holds more than
    ``1 / k`` already, when ``k <= 1``, or when ``k`` or fewer bins are occupied (no ``tau`` exists).

    Why: quantiles of a histogram in which one bin holds a share ``p`` of the fragments put about
    ``p k`` boundaries inside that bin.  A ground plane under a spot light (one light depth, most of
    the fragments) then took 4 of 5 layers and left every other surface in one; that layer's mips
    mixed the bright tops of walls near the light into the depth windows of samples far below them,
    and the LRSM's mean indirect in ``leak-window`` with an albedo-0 ground plane went to 11.6x
    Mitsuba's (1.48x capped; 1.69x without the plane).  Scenes without such a bin are unchanged.
    """
    c = np.asarray(counts, dtype=np.float64)
    top = float(c.max(initial=0.0))
    if k <= 1 or top <= 0.0 or np.count_nonzero(c) <= k or c.sum() >= k * top:
        return c
    # exactly: with the bins sorted down, capping the j largest gives j tau + (sum of the rest) = k tau,
    # tau = rest / (k - j), for the smallest j whose tau lies at or above the (j+1)-th largest bin
    d = np.sort(c)[::-1]
    rest = np.cumsum(d[::-1])[::-1]  # rest[j] = sum of d[j:]
    for j in range(1, k):
        tau = rest[j] / (k - j)
        if tau >= d[j]:
            return np.minimum(c, tau)
    raise AssertionError("unreachable: more than k bins are occupied and one exceeds 1/k")


def split_quantile(counts: np.ndarray, edges: np.ndarray, k: int, *, cap: bool = True) -> np.ndarray:
    """Boundaries at the ``i / k`` quantiles of a depth histogram.

    Parameters
    ----------
    counts : ndarray (B,)
        Fragment count per depth bin (any non-negative weights).
    edges : ndarray (B + 1,)
        Bin edges, increasing, world units.
    k : int
        Number of layers, >= 1.
    cap : bool
        Cap every bin at ``1 / k`` of the weight first (:func:`cap_bins`); False is ``'quantile_raw'``.

    Returns
    -------
    ndarray (k + 1,)
        The first/last boundary are the ends of the occupied depth range; inner ones are the
        quantiles, linearly interpolated inside their bin, made strictly increasing.
    """
    counts = np.asarray(counts, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.float64)
    rng = _occupied_range(counts, edges)
    if rng is None:
        return split_even(edges[0], edges[-1], k)
    if cap:
        counts = cap_bins(counts, k)
    cdf = np.concatenate([[0.0], np.cumsum(counts)])
    cdf /= cdf[-1]
    q = np.arange(1, k) / k
    inner = np.interp(q, cdf, edges) if k > 1 else np.zeros(0)
    b = np.concatenate([[rng[0]], inner, [rng[1]]])
    return _enforce_increasing(b)


def _lloyd(x: np.ndarray, w: np.ndarray, centres: np.ndarray, iterations: int, tol: float) -> tuple[np.ndarray, float]:
    """Weighted 1-D Lloyd iterations; returns sorted centres and the weighted within-cluster SSE."""
    k = len(centres)
    for _ in range(int(iterations)):
        mids = 0.5 * (centres[:-1] + centres[1:])
        owner = np.searchsorted(mids, x)
        wsum = np.bincount(owner, weights=w, minlength=k)
        xsum = np.bincount(owner, weights=w * x, minlength=k)
        new = np.sort(np.where(wsum > 0, xsum / np.maximum(wsum, 1e-300), centres))
        done = np.allclose(new, centres, rtol=0, atol=tol)
        centres = new
        if done:
            break
    owner = np.searchsorted(0.5 * (centres[:-1] + centres[1:]), x)
    return centres, float(np.sum(w * (x - centres[owner]) ** 2))


def split_kmeans(counts: np.ndarray, edges: np.ndarray, k: int, *, iterations: int = KMEANS_ITERATIONS) -> np.ndarray:
    """Boundaries from 1-D weighted k-means on the histogram's bin centres.

    Deterministic (no seed): Lloyd is run from two initialisations -- the centres of the quantile
    layers and of ``k`` even slabs of the occupied range -- and the result with the smaller
    within-cluster sum of squares wins (quantile starts alone get stuck splitting one heavy cluster).
    Boundaries are midpoints between sorted neighbouring centres; ends are the occupied range.
    """
    counts = np.asarray(counts, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.float64)
    rng = _occupied_range(counts, edges)
    if rng is None:
        return split_even(edges[0], edges[-1], k)
    x = 0.5 * (edges[:-1] + edges[1:])
    tol = 1e-12 * max(1.0, abs(rng[1]))
    best = None
    for init in (split_quantile(counts, edges, k, cap=False), split_even(rng[0], rng[1], k)):
        c, sse = _lloyd(x, counts, 0.5 * (init[:-1] + init[1:]), iterations, tol)
        if best is None or sse < best[1] - tol:
            best = (c, sse)
    centres = best[0]
    b = np.concatenate([[rng[0]], 0.5 * (centres[:-1] + centres[1:]), [rng[1]]])
    return _enforce_increasing(b)


def compute_split(mode: str, counts: np.ndarray, edges: np.ndarray, k: int) -> LayerSplit:
    """The ``k``-layer split of ``mode`` (one of :data:`SPLIT_MODES`) for a depth histogram."""
    if mode == "quantile":
        b = split_quantile(counts, edges, k)
    elif mode == "quantile_raw":
        b = split_quantile(counts, edges, k, cap=False)
    elif mode == "kmeans":
        b = split_kmeans(counts, edges, k)
    elif mode == "even":
        rng = _occupied_range(np.asarray(counts), np.asarray(edges)) or (float(edges[0]), float(edges[-1]))
        b = split_even(rng[0], rng[1], k)
    else:
        raise ValueError(f"split mode must be one of {SPLIT_MODES}, got {mode!r}")
    return LayerSplit(np.asarray(b, dtype=np.float64), mode)


def layer_index(z, boundaries) -> np.ndarray:
    """Layer of linear light depth(s) ``z``: ``k`` with ``b_k <= z < b_{k+1}``, clamped to ``[0, K-1]``."""
    b = np.asarray(boundaries, dtype=np.float64)
    k = len(b) - 1
    idx = np.searchsorted(b[1:-1], np.asarray(z, dtype=np.float64), side="right")
    return np.clip(idx, 0, k - 1)
