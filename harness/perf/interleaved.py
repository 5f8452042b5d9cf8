"""Cost ratios between techniques from frames interleaved round-robin in one process.

On a shared machine the time of one frame swings by up to 3x with the other processes' load
(measured: one LRSM job 1500 ms in a run, 2050-4156 ms repeated).  A ratio of two techniques
timed minutes apart inherits that swing; timed in the same round, one frame each, machine load
hits both alike and largely cancels.  :func:`interleaved_frames` renders every technique once per
round, rotating the order each round (so none is always first after an idle pause), and
:func:`cost_ratios` forms the ratio *within each round* before taking the median.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping

from .measure import Stats, summarize

__all__ = ["interleaved_frames", "sequential_frames", "cost_ratios", "round_order"]


def _frame_ms(frame) -> float:
    return float(sum(frame.timings_ms.values()))


def round_order(items: list, i: int) -> list:
    """``items`` rotated to start at ``i mod len(items)``: round ``i``'s order, so none is always first."""
    k = i % len(items) if items else 0
    return items[k:] + items[:k]


def interleaved_frames(renders: Mapping[str, Callable[[], object]], *, warmup: int = 1, rounds: int = 5
                       ) -> dict[str, list[float]]:
    """Frame times (ms, the sum of the frame's passes) of each technique, one frame per round each.

    Parameters
    ----------
    renders : mapping
        Technique name -> ``render() -> Frame``.
    warmup : int, keyword-only
        Discarded frames of each technique first (shader compilation), >= 0.
    rounds : int, keyword-only
        Timed rounds, >= 1; round ``i`` starts with technique ``i mod n``.

    Returns
    -------
    dict
        name -> list of ``rounds`` frame times, index = round.
    """
    if warmup < 0 or rounds < 1:
        raise ValueError(f"need warmup >= 0 and rounds >= 1, got {warmup}, {rounds}")
    names = list(renders)
    for name in names:
        for _ in range(warmup):
            renders[name]()
    out: dict[str, list[float]] = {n: [] for n in names}
    for i in range(rounds):
        for name in round_order(names, i):
            out[name].append(_frame_ms(renders[name]()))
    return out


def sequential_frames(renders: Mapping[str, Callable[[], object]], *, warmup: int = 1, rounds: int = 5
                      ) -> dict[str, list[float]]:
    """The same frames as :func:`interleaved_frames`, but all of one technique before the next (for comparison)."""
    out = {}
    for name, render in renders.items():
        for _ in range(warmup):
            render()
        out[name] = [_frame_ms(render()) for _ in range(rounds)]
    return out


def cost_ratios(frames: Mapping[str, list[float]], baseline: str) -> dict[str, Stats]:
    """Median and spread of ``frames[name][i] / frames[baseline][i]`` over rounds ``i``.

    Raises
    ------
    ValueError
        ``baseline`` missing, or the techniques have different round counts.
    """
    if baseline not in frames:
        raise ValueError(f"baseline '{baseline}' is not among the techniques {sorted(frames)}")
    base = frames[baseline]
    out = {}
    for name, vals in frames.items():
        if len(vals) != len(base):
            raise ValueError(f"'{name}' has {len(vals)} rounds, '{baseline}' {len(base)}")
        out[name] = summarize([v / b for v, b in zip(vals, base)])
    return out
