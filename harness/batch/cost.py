"""The per-scene cost task: the default configurations of the scene's GL techniques, interleaved in one process.

A job's ``time.total_ms`` is the median of its own frames, timed whenever the executor ran it; two
jobs timed minutes apart see different machine load (on a shared 2-core machine one LRSM frame was
measured at 1500 ms in one run and 2050–4156 ms repeated), so a ratio of two jobs' medians can be
off by more than the differences it judges.  This task renders every technique's default
configuration once per round, rotating the order every round, all in one process and one GL
context (:func:`harness.perf.interleaved.interleaved_frames`), and forms each ratio within a round
before taking the median (:func:`harness.perf.interleaved.cost_ratios`).  The result goes to
``references/<scene>/cost.json`` and becomes the columns ``cost.vs_<base>`` (median),
``cost.vs_<base>.lo`` / ``.hi`` (smallest and largest per-round ratio: two default runs' medians differed by
more than one run's quartiles, 1.80x vs 1.97x on Cornell, but each lay in the other's range), ``cost.rounds`` and
``cost.batches`` of those jobs' rows; the report's claim "faster than VCT" is judged on them.  The rounds run in
``timing.cost_batches`` batches at different points of the run (:func:`combine_batches` pools them): on the
shared 2-core machine three runs of the same code put a scene's median up to 16 % apart, with disjoint ranges.

Like the other scene tasks it takes plain data and communicates through the file system; a stored
result whose identity (jobs, knobs, rounds) matches is reused.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from harness.atomic import write_json

from .scene_tasks import SceneItem
from .store import RunStore
from .worker import STATE, _without_write_paths

__all__ = ["CostItem", "cost_task", "cost_columns", "combine_batches", "cost_file", "COST_BASES", "COST_FILE"]

#: Baselines a ratio is formed against, in order, when the scene ran them: VCT (the paper's claim) and direct-only.
COST_BASES = ("vct", "direct")
#: File name of the task's result in ``references/<scene>/``.
COST_FILE = "cost.json"


@dataclass(frozen=True)
class CostItem:
    """One scene's interleaved cost measurement.

    Attributes
    ----------
    scene : SceneItem
        The planned scene (loaded by a worker that has not loaded it).
    entries : tuple of (str, str, dict)
        ``(renderer, job_id, knobs)`` of each GL technique's default job on this scene.
    warmup, rounds : int
        Discarded frames per technique first; timed rounds (one frame per technique each).
    force : bool
        Measure again even when ``cost.json`` matches.
    batch : int
        Which of the scene's ``timing.cost_batches`` batches this is (0: ``cost.json``, b: ``cost.b.json``);
        :func:`combine_batches` pools them.
    """

    scene: SceneItem
    entries: tuple
    warmup: int
    rounds: int
    force: bool = False
    batch: int = 0


def cost_file(batch: int) -> str:
    """File name of batch ``batch``'s result in ``references/<scene>/``."""
    return COST_FILE if batch == 0 else f"cost.{int(batch)}.json"


def _identity(item: CostItem) -> str:
    d = {"jobs": [[r, j, k] for r, j, k in item.entries], "rounds": item.rounds, "warmup": item.warmup,
         "scene": item.scene.scene_hash}
    if item.batch:
        d["batch"] = item.batch
    blob = json.dumps(d, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def combine_batches(results: list[dict]) -> dict:
    """One result from a scene's batches: their rounds in batch order, ratios formed per round as before.

    The median and range then run over every round of every batch, so a range covers the machine's
    state at each point of the run a batch was measured, not only the seconds of one batch.
    """
    results = [r for r in results if r]
    if len(results) <= 1:
        return dict(results[0], batches=1) if results else {}
    names = [n for n in results[0]["frames_ms"] if all(n in r["frames_ms"] for r in results)]
    frames = {n: [ms for r in results for ms in r["frames_ms"][n]] for n in names}
    return {"identity": "+".join(r.get("identity", "") for r in results), "rounds": len(frames[names[0]]) if names else 0,
            "frames_ms": frames, "ratios": _ratios(frames), "jobs": dict(results[0].get("jobs") or {}),
            "batches": len(results)}


def _ratios(frames: dict) -> dict:
    """``{base: {name: Stats dict}}``: per-round ratios of every technique to each base of :data:`COST_BASES` run."""
    from harness.perf.interleaved import cost_ratios

    return {base: {n: st.to_dict() for n, st in cost_ratios(frames, base).items()}
            for base in COST_BASES if base in frames}


def cost_task(item: CostItem) -> dict:
    """Frame times of every entry over ``rounds`` interleaved rounds and their per-round ratios to each base.

    Returns (and writes to ``references/<scene>/cost.json``) ``{"identity", "rounds", "frames_ms":
    {renderer: [ms per round]}, "ratios": {base: {renderer: Stats.to_dict()}}}``.
    """
    from harness.perf.interleaved import interleaved_frames

    ident = _identity(item)
    path = RunStore(Path(item.scene.out_dir), item.scene.run_name).reference_dir(item.scene.scene_key) / cost_file(item.batch)
    if path.is_file() and not item.force:
        try:
            d = json.loads(path.read_text())
            if d.get("identity") == ident:
                return d
        except ValueError:
            pass  # unreadable: measure again
    scene = STATE.scene(item.scene)

    def render(name, knobs):
        renderer = STATE.renderer(name)
        return lambda: renderer.render(scene, config=dict(knobs))

    renders = {name: render(name, _without_write_paths(knobs)) for name, _job, knobs in item.entries}
    frames = interleaved_frames(renders, warmup=item.warmup, rounds=item.rounds)
    d = {"identity": ident, "rounds": item.rounds, "frames_ms": frames, "ratios": _ratios(frames),
         "jobs": {name: job for name, job, _k in item.entries}, "batch": int(item.batch)}
    write_json(path, d)
    return d


def cost_columns(result: dict, renderer: str) -> dict:
    """The ``cost.*`` columns of ``renderer``'s default job from a :func:`cost_task` result."""
    out = {}
    for base, by_name in (result.get("ratios") or {}).items():
        s = by_name.get(renderer)
        if s is None or base == renderer:
            continue
        out[f"cost.vs_{base}"] = s["median"]
        out[f"cost.vs_{base}.lo"] = s["min"]
        out[f"cost.vs_{base}.hi"] = s["max"]
    if out:
        out["cost.rounds"] = int(result.get("rounds", 0))
        out["cost.batches"] = int(result.get("batches", 1))
    return out
