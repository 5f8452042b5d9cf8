"""Pool result rows that differ only in a technique's placement knobs into one row per configuration.

A placement knob chooses something arbitrary that the technique's result should not depend on but
does: VCT's ``grid_phase`` (where the voxel grid lies, to a fraction of a voxel) moved Cornell's floor
colour bleeding between 0.418x and 0.600x Mitsuba's over 8 placements, more than the reference noise
interval of one placement (+-0.002). A technique declares such knobs in its config class
(``Config.PLACEMENT_KNOBS``, a tuple of knob names; none by default, ``renderers.config.KnobConfig``);
a run that sweeps them gets, per configuration, one pooled row for the claims:

* every numeric column is the mean over the placements;
* a metric's interval ``<metric>.lo`` / ``<metric>.hi`` becomes the smallest ``lo`` and the largest
  ``hi`` of the placements -- it covers each placement's own 95 % interval, so a verdict drawn from it
  holds whatever the placement;
* ``placements`` holds their number and ``placements.knobs`` the knob names.

Rows of one placement are returned unchanged (``placements`` = 1 is not added), and so are rows that
do not record their placement knobs, or a group with two rows at one placement (not a placement sweep).
"""
from __future__ import annotations

import math

__all__ = ["placement_knobs", "pool_placements"]


def placement_knobs(renderer: str) -> tuple[str, ...]:
    """The placement knobs ``renderer``'s config class declares (``()`` for an unknown renderer)."""
    from renderers.registry import renderer_class
    from scenes.errors import ConfigError

    try:
        return tuple(renderer_class(renderer).Config.PLACEMENT_KNOBS)
    except ConfigError:  # a results table may name a technique this installation lacks
        return ()


def _number(v) -> float | None:
    if isinstance(v, bool) or v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _group_key(row: dict, knobs: tuple[str, ...]) -> tuple:
    # the knob values, not the preset label: a sweep's points carry no label while the base job is
    # "default", and the batch never runs one knob set under two labels (harness/batch/config.py)
    cfg = tuple(sorted((k, str(v)) for k, v in row.items()
                       if k.startswith("cfg.") and k[4:] not in knobs))
    return (row.get("scene_key") or row.get("scene"), row.get("renderer"), cfg)


def _pool(group: list[dict], knobs: tuple[str, ...]) -> dict:
    first = min(group, key=lambda r: tuple(_number(r.get(f"cfg.{k}")) or 0.0 for k in knobs))  # the lowest placement
    out = dict(first)
    keys = {k for r in group for k in r}
    for k in keys:
        if k.startswith("cfg.") or k in ("job_id",):
            continue
        vals = [_number(r.get(k)) for r in group]
        if any(v is None for v in vals):
            continue  # text, or missing / NaN in some placement: keep the first placement's value
        if k.endswith(".lo"):
            out[k] = min(vals)
        elif k.endswith(".hi"):
            out[k] = max(vals)
        else:
            out[k] = sum(vals) / len(vals)
    out["placements"] = len(group)
    out["placements.knobs"] = ",".join(knobs)
    return out


def pool_placements(rows: list[dict]) -> list[dict]:
    """Rows with each group of placements (same scene, renderer and every other knob) pooled; the
    pooled row keeps the lowest placement's labels (``preset``, ``job_id``).

    Parameters
    ----------
    rows : list of dict
        Result rows (``results.csv``: ``scene``/``scene_key``, ``renderer``, ``preset``, ``cfg.<knob>``
        and metric columns with optional ``.lo``/``.hi`` intervals).

    Returns
    -------
    list of dict
        In the order of each group's first row; a group of one row is that row itself.
    """
    knobs_of: dict[str, tuple[str, ...]] = {}
    groups: dict[tuple, list[dict]] = {}  # in the order of each group's first row (dict order)
    for r in rows:
        name = str(r.get("renderer") or "")
        if name not in knobs_of:
            knobs_of[name] = placement_knobs(name) if name else ()
        knobs = knobs_of[name]
        placed = bool(knobs) and all(f"cfg.{k}" in r for k in knobs)  # a row that records its placement
        key = _group_key(r, knobs) if placed else ("row", id(r))
        groups.setdefault(key, []).append(r)
    out = []
    for g in groups.values():
        knobs = knobs_of[str(g[0].get("renderer") or "")]
        places = [tuple(str(r.get(f"cfg.{k}")) for k in knobs) for r in g]
        if len(g) == 1 or len(set(places)) < len(places):  # one job, or not one job per placement: as they are
            out.extend(g)
        else:
            out.append(_pool(g, knobs))
    return out
