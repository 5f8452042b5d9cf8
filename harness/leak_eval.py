"""Leak-scene metrics of one job: leaked light, blocked fraction, lit-region light, the leak map.

For a scene with a ``[leak]`` table (:mod:`scenes.leak`) the batch worker also renders the paired
scene without the occluder with the same technique and knobs, and calls :func:`leak_metrics`.
Columns (all on the **indirect** image; ``.lo``/``.hi`` = 95 % tile-bootstrap interval, seeded):

* ``leak.leaked_light`` (+ ``.lo``, ``.hi``): the technique's zero-region light / its own lit-region
  light (0 = the truth; :func:`harness.metrics.leaked_light`); ``leak.ref_leaked_light``: Mitsuba's.
* ``leak.blocked_fraction`` (+ ``.lo``, ``.hi``): ``1 - with/without`` on the zero region, the light
  only occlusion can remove (1 = the truth; :func:`harness.metrics.blocked_fraction`);
  ``leak.ref_blocked_fraction``: Mitsuba's.
* ``leak.lit_ratio``: the technique's lit-region light / Mitsuba's (1 = right brightness).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["leak_metrics", "LEAK_COLUMNS"]

#: Result columns written for a leak scene, in report order.
LEAK_COLUMNS = ("leak.leaked_light", "leak.leaked_light.lo", "leak.leaked_light.hi", "leak.ref_leaked_light",
                "leak.blocked_fraction", "leak.blocked_fraction.lo", "leak.blocked_fraction.hi",
                "leak.ref_blocked_fraction", "leak.lit_ratio")


def leak_metrics(scene, reference, test, *, reference_without=None, test_without=None,
                 maps_dir: Path | None = None, seed: int = 0) -> tuple[dict, dict]:
    """Leak columns and the leak map of ``test`` (a Frame) on the leak scene ``scene``.

    Parameters
    ----------
    scene : Scene
        With a ``[leak]`` table; its camera is the frames' view.
    reference, test : Frame
        Mitsuba's and the technique's frames of ``scene``.
    reference_without, test_without : Frame, optional
        The same of :func:`scenes.leak.without_occluder` (``scene``); without them the
        blocked-fraction columns are NaN.
    maps_dir : Path, optional
        Where ``indirect.region_leak.png`` goes (no file when None).
    seed : int
        Bootstrap seed.

    Returns
    -------
    (metrics, maps) : (dict, dict)
        :data:`LEAK_COLUMNS` -> float, and ``{"indirect.region_leak": MapInfo}`` (its PNG path when
        ``maps_dir`` is given).
    """
    from harness.maps import region_leak_map
    from harness.metrics import blocked_fraction, leaked_light
    from scenes.leak import region_masks

    zero, lit = region_masks(scene)
    ref, tst = reference.images["indirect"], test.images["indirect"]
    out = dict.fromkeys(LEAK_COLUMNS, float("nan"))
    lk = leaked_light(tst, zero, lit, seed=seed)
    out.update(lk.as_dict("leak.leaked_light"))
    out["leak.ref_leaked_light"] = leaked_light(ref, zero, lit, seed=seed).value
    from harness.maps.colormaps import LUMINANCE_WEIGHTS

    y = lambda a: np.asarray(a, np.float64) @ np.array(LUMINANCE_WEIGHTS)  # noqa: E731
    rl = float(y(ref)[lit].mean())
    out["leak.lit_ratio"] = float(y(tst)[lit].mean() / rl) if rl > 0 else float("nan")
    if reference_without is not None and test_without is not None:
        out.update(blocked_fraction(tst, test_without.images["indirect"], zero, seed=seed)
                   .as_dict("leak.blocked_fraction"))
        out["leak.ref_blocked_fraction"] = blocked_fraction(ref, reference_without.images["indirect"], zero,
                                                            seed=seed).value
    from harness.comparison import MapInfo

    m = region_leak_map(tst, zero, lit)
    path = None
    if maps_dir is not None:
        from harness.imageio import write_png

        Path(maps_dir).mkdir(parents=True, exist_ok=True)
        path = Path(maps_dir) / "indirect.region_leak.png"
        write_png(path, m.rgb)
    return out, {"indirect.region_leak": MapInfo(path=path, description=m.description, summary=m.summary,
                                                 legend=m.legend)}
