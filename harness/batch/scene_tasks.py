"""The per-scene tasks of a run's graph: the reference and the equal-quality spp curve.

Like :func:`harness.batch.worker.execute_job` they are module level, take plain
data (a :class:`SceneItem`) and run wherever the executor puts them, caching
the loaded scene, the reference frame and the Mitsuba renderer in the
process's :data:`~harness.batch.worker.STATE`.  They communicate through the
file system only: the reference task writes the reference into the reference
cache and ``references/<scene>/`` of the run folder, the curve task reads it
back (a cache hit) and writes ``references/<scene>/spp_curve.json``; both
return small JSON-able dicts to the runner.  The runner makes every job of the
scene depend on the scene's reference task, so each reference is rendered
once per run, never by two workers at the same time.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

from harness.atomic import write_json

from .store import RunStore
from .worker import STATE, _variant

__all__ = ["SceneItem", "reference_task", "curve_task"]


@dataclass(frozen=True)
class SceneItem:
    """Plain data naming one planned scene (a still scene or one frame of a sequence) and its reference.

    Attributes
    ----------
    scene : str
        Display name.
    scene_key : str
        Folder key under ``references/``.
    scene_source : str
        Shipped name or scene file path (reloaded by a worker that has not loaded it).
    size : (int, int)
        Resolution (width, height), pixels.
    frame : int, optional
        Animation frame of a sequence scene; None for a still scene.
    scene_hash : str
        ``Scene.content_hash()`` of the planned scene.
    reference : dict
        ``{"spp", "seed", "variant", "cache_dir"}`` (as in :class:`~harness.batch.jobs.JobSpec`).
    out_dir, run_name : str
        The run folder is ``<out_dir>/<run_name>``.
    cache_dir : str, optional
        Reference cache root.
    max_spp, curve_seed : int
        Equal-quality curve cap (spp) and base seed.
    force : bool
        Measure the curve again even when ``spp_curve.json`` matches.
    camera : dict, optional
        The run config's ``[scenes.camera]`` (a worker that reloads the scene applies it).
    """

    scene: str
    scene_key: str
    scene_source: str
    size: tuple[int, int]
    frame: int | None
    scene_hash: str
    reference: dict
    out_dir: str
    run_name: str
    cache_dir: str | None
    max_spp: int
    curve_seed: int
    force: bool = False
    camera: dict | None = None


def _reference_frame(item: SceneItem, *, memo: bool = True):
    """``(frame, provenance, hit)``: from this process's cache (``memo``), else the reference cache (or a render,
    which the reference cache then keeps)."""
    from harness.references import get_reference

    key = STATE.reference_key(item)
    if memo and key in STATE.references:
        return (*STATE.references[key], True)
    r = item.reference
    frame, prov, hit = get_reference(STATE.scene(item), spp=r["spp"], seed=r["seed"], variant=r["variant"],
                                     cache_dir=item.cache_dir, renderer=STATE.renderer("mitsuba"))
    STATE.references[key] = (frame, prov)
    return frame, prov, hit


def reference_task(item: SceneItem) -> dict:
    """Fetch or render the scene's reference and write ``references/<scene>/``.

    Returns
    -------
    dict
        ``hit`` (bool: from the reference cache), ``seconds`` (wall time of this task), ``variant``
        (the Mitsuba variant that rendered it).
    """
    from harness.references import write_reference_dir

    t0 = time.perf_counter()
    frame, prov, hit = _reference_frame(item, memo=False)  # through the cache: a fresh render is stored there
    folder = RunStore(Path(item.out_dir), item.run_name).reference_dir(item.scene_key)
    write_reference_dir(folder, frame, {**prov, "run_scene_key": item.scene_key, "cache_hit": bool(hit),
                                        "variant_requested": item.reference["variant"]},
                        exposure=STATE.scene(item).exposure)
    halves = (frame.aux or {}).get("halves", {})
    if item.frame is not None and "indirect" in halves:  # a sequence frame: the flicker noise floor needs a half
        from harness.imageio import write_exr
        from harness.temporal import REFERENCE_HALF_EXR

        write_exr(folder / REFERENCE_HALF_EXR, halves["indirect"][0])
    return {"hit": bool(hit), "seconds": time.perf_counter() - t0, "variant": _variant(frame, prov)}


def curve_identity(item: SceneItem) -> dict:
    """What ``spp_curve.json`` must match to be reused."""
    r = item.reference
    return {"scene_hash": item.scene_hash, "reference_spp": r["spp"], "reference_seed": r["seed"],
            "variant": r["variant"], "max_spp": item.max_spp, "seed": item.curve_seed}


def curve_task(item: SceneItem) -> dict:
    """The scene's equal-quality spp curve (``SppCurve.to_dict()``): reused from ``spp_curve.json`` when its
    identity matches (and not ``force``), else measured and written there."""
    from harness.equal_quality import SppCurve, measure_spp_curve

    ident = curve_identity(item)
    path = RunStore(Path(item.out_dir), item.run_name).reference_dir(item.scene_key) / "spp_curve.json"
    if path.is_file() and not item.force:
        try:
            d = json.loads(path.read_text())
            if SppCurve.from_dict(d).identity == ident:
                return d
        except (ValueError, KeyError, TypeError):
            pass  # unreadable or old: measure again
    ref_frame, _prov, _hit = _reference_frame(item)
    curve = measure_spp_curve(STATE.scene(item), ref_frame, max_spp=item.max_spp, seed=item.curve_seed,
                              variant=item.reference["variant"], renderer=STATE.renderer("mitsuba"),
                              identity=ident)
    d = curve.to_dict()
    write_json(path, d)
    return d
