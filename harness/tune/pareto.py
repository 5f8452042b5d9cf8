"""Pareto front of (cost, error) points: lower is better on both axes."""
from __future__ import annotations

import numpy as np

__all__ = ["pareto_front"]


def pareto_front(cost, error) -> np.ndarray:
    """Indices of the non-dominated points, by increasing cost.

    A point is dominated when another has cost <= and error <= with at least one strictly lower.
    NaN points are never on the front.

    Parameters
    ----------
    cost, error : array_like, float (n,)
        E.g. milliseconds per frame and relMSE.

    Returns
    -------
    numpy.ndarray, int
        Indices into the inputs.
    """
    c = np.asarray(cost, dtype=np.float64)
    e = np.asarray(error, dtype=np.float64)
    if c.shape != e.shape or c.ndim != 1:
        raise ValueError(f"cost and error must be 1-D of one length, got {c.shape} and {e.shape}")
    ok = np.flatnonzero(np.isfinite(c) & np.isfinite(e))
    order = ok[np.lexsort((e[ok], c[ok]))]  # by cost, ties by error
    front, best = [], np.inf
    for i in order:
        if e[i] < best:
            front.append(int(i))
            best = e[i]
    return np.asarray(front, dtype=int)
