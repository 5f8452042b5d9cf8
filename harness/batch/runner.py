"""``lrsm run`` as a library call: plan, references, spp curves, jobs, table.

:func:`run_batch` validates the whole config (:mod:`harness.batch.config`),
loads every scene and expands the jobs before anything is rendered; then it
hands an executor (:mod:`harness.batch.executors`) a task graph: per scene a
reference task (render or fetch from the cache, write ``references/<scene>/``),
a task measuring the equal-quality spp curve, and the scene's unfinished jobs,
which depend on the reference task (:mod:`harness.batch.scene_tasks`).  The
in-process executor runs them scene by scene in that order; pool and Dask
executors run them in parallel.  Each job's record is written as soon as the
job finishes.  Finally the results table is rebuilt from the job records
(the ``eq.*`` columns always from the scene's curve, which a parallel
executor may finish after some of the scene's jobs).

A run folder is identified by the run's name: rerunning a changed config
under the same name keeps every job whose id is unchanged, computes the new
ones, and lists only the current config's jobs in the table (records of
jobs no longer in the config stay on disk, unused).

Progress is reported through an optional callback ``progress(event, info)``
(the CLI turns it into a tqdm bar); this module never prints.  Events:
``plan`` (``jobs``, ``done``, ``scenes``), ``warning`` (``message``),
``reference`` (``scene``, ``hit``, ``seconds``), ``curve`` (``scene``, ``done``, ``total``),
``job_skip`` / ``job_done`` / ``job_failed`` (``job``, plus ``record`` or ``error``),
``table`` (``path``).
"""
from __future__ import annotations

import math
import traceback
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

from harness import provenance
from harness.atomic import atomic_path, disk_error, write_json
from harness.confine import check_cache_dir, check_output_root
from scenes.errors import AssetNotFoundError, ConfigError, LrsmError

from .config import RunConfig, resolve_frames
from .executors import DependencyError, Executor, InProcessExecutor, Task
from .jobs import PRESET_ALIASES_COLUMN, JobSpec, PlannedScene, expand_jobs
from .store import RunStore, safe_name
from .cost import CostItem, combine_batches, cost_columns, cost_task
from .scene_tasks import SceneItem, curve_task, reference_task
from .worker import STATE, WorkItem, execute_job

__all__ = ["run_batch", "plan_run", "RunPlan", "RunResult", "BatchError", "build_table", "write_table",
           "CACHE_SUBDIR", "check_cache_dir", "check_output_root"]

#: Former default reference cache under the output root.  Runs now share the one reference cache of
#: ``lrsm reference`` and ``lrsm parity`` (:func:`harness.references.default_cache_dir`), so a reference
#: is rendered once whichever command asks first; the config's ``reference.cache_dir`` or ``--cache-dir``
#: choose another folder (``OUT/.cache/references`` keeps a run self-contained).
CACHE_SUBDIR = Path(".cache") / "references"

Progress = Callable[[str, dict], None]


class BatchError(LrsmError):
    """Jobs of a batch failed (their errors are in ``jobs/<id>/error.json``)."""

    exit_code = 1


@dataclass
class RunPlan:
    """What a run will do: loaded scenes, jobs, and warnings (e.g. an optional scene skipped)."""

    config: RunConfig
    scenes: list[PlannedScene]
    jobs: list[JobSpec]
    warnings: list[str] = field(default_factory=list)


@dataclass
class RunResult:
    """Outcome of :func:`run_batch`.

    Attributes
    ----------
    run_dir : Path
        ``<out>/<run name>``.
    table : pandas.DataFrame
        One row per finished job.
    computed, skipped, failed : list of str
        Job ids computed now, skipped as already finished, failed.
    warnings : list of str
    """

    run_dir: Path
    table: object
    computed: list[str]
    skipped: list[str]
    failed: list[str]
    warnings: list[str]


def _emit(progress: Progress | None, event: str, **info) -> None:
    if progress is not None:
        progress(event, info)


def plan_run(config: RunConfig) -> RunPlan:
    """Load every scene (skipping optional ones whose assets are missing) and expand the jobs."""
    from scenes.loader import load_scene

    scenes, warnings, keys = [], [], set()
    for spec in config.scenes:
        try:
            scene = load_scene(spec.source, size=spec.size, camera=spec.camera)
        except AssetNotFoundError as exc:
            if not spec.optional:
                raise
            warnings.append(f"scene '{spec.name}' skipped: asset '{exc.asset}' not found "
                            f"(looked in {', '.join(exc.searched)}); set LRSM_ASSETS or pass --assets DIR to include it")
            continue
        if getattr(scene, "leak", None) is not None:  # a leak box that misses the view: found before anything renders
            from scenes.leak import region_masks

            region_masks(scene)
        key = base = safe_name(scene.name, fallback="scene")
        n = 2
        while key in keys:
            key, n = f"{base}-{n}", n + 1
        keys.add(key)
        frames = resolve_frames(config, spec, scene.frame_count, animated=scene.animation is not None)
        if frames is None:
            scenes.append(PlannedScene(spec=spec, key=key, content_hash=scene.content_hash(), scene=scene))
            continue
        STATE.scenes[STATE.scene_key(spec.source, spec.size, camera=spec.camera)] = scene  # workers derive frames from it
        for t in frames:  # a sequence: one planned scene (own reference, own jobs) per frame
            st = scene.at_frame(t)
            fkey = f"{key}-f{t:03d}"
            keys.add(fkey)
            scenes.append(PlannedScene(spec=spec, key=fkey, content_hash=st.content_hash(), scene=st, frame=t))
    if not scenes:
        raise ConfigError(config.file, "scenes", "no scene left to run: " + "; ".join(warnings),
                          "make the scene's assets available")
    return RunPlan(config=config, scenes=scenes, jobs=expand_jobs(config, scenes), warnings=warnings)


def _task_graph(plan: RunPlan, store: RunStore, cache_dir: Path, done: set, force: bool):
    """The run's tasks: per scene a reference task, a curve task and the unfinished jobs, both after the reference.

    Returns ``(tasks, scene_of)``; ``scene_of`` maps reference and curve task keys to their PlannedScene.
    The scenes loaded here prime this process's worker cache (used by the in-process executor).
    """
    config = plan.config
    tasks, scene_of = [], {}
    for ps in plan.scenes:
        STATE.scenes[STATE.scene_key(ps.spec.source, ps.spec.size, ps.frame, ps.spec.camera)] = ps.scene
        item = SceneItem(scene=ps.name, scene_key=ps.key, scene_source=ps.spec.source, size=tuple(ps.spec.size),
                         frame=ps.frame, scene_hash=ps.content_hash, reference=asdict(config.reference_for(ps.spec)),
                         out_dir=str(store.out_dir), run_name=config.name, cache_dir=str(cache_dir),
                         max_spp=ps.spec.max_spp, curve_seed=config.equal_quality.seed, force=force,
                         camera=ps.spec.camera)
        ref_key = f"reference/{ps.key}"
        tasks.append(Task(key=ref_key, fn=reference_task, arg=item, kind="reference"))
        scene_of[ref_key] = ps
        if config.equal_quality.enabled:
            tasks.append(Task(key=f"curve/{ps.key}", fn=curve_task, arg=item, deps=(ref_key,), kind="curve"))
            scene_of[f"curve/{ps.key}"] = ps
        entries = _cost_entries(plan, ps) if config.timing.interleaved else ()
        batches = int(config.timing.cost_batches) if len(entries) > 1 else 0

        def cost(b):
            key = f"cost/{ps.key}" if b == 0 else f"cost/{ps.key}#{b}"
            scene_of[key] = ps
            return Task(key=key, fn=cost_task, deps=(ref_key,), kind="cost",
                        arg=CostItem(scene=item, entries=entries, warmup=config.timing.warmup,
                                     rounds=config.timing.repeats, force=force, batch=b))

        # batch 0 before the scene's jobs in list order, the others after them: the in-process executor
        # runs them at those points, minutes apart on a large scene (timing.cost_batches)
        if batches > 1:
            tasks.append(cost(0))
        for j in plan.jobs:
            if j.scene_key == ps.key and j.job_id not in done:
                tasks.append(Task(key=j.job_id, fn=execute_job, deps=(ref_key,), kind="job",
                                  arg=WorkItem(job=j, out_dir=str(store.out_dir), run_name=config.name,
                                               cache_dir=str(cache_dir), warmup=config.timing.warmup,
                                               repeats=config.timing.repeats, counters=config.timing.counters)))
        for b in range(1 if batches > 1 else 0, batches):
            tasks.append(cost(b))
    return tasks, scene_of


def _cost_entries(plan: RunPlan, ps) -> tuple:
    """``(renderer, job_id, knobs)`` of each GL technique's default-preset job on ``ps`` (first one per renderer)."""
    from renderers.registry import is_gl

    out, seen = [], set()
    for j in plan.jobs:
        if j.scene_key != ps.key or j.preset != "default" or j.renderer in seen:
            continue
        if is_gl(j.renderer):  # every renderer name was resolved when the run config was read
            seen.add(j.renderer)
            out.append((j.renderer, j.job_id, dict(j.knobs)))
    return tuple(out)


def _eq_columns(row: dict, curve) -> dict:
    from harness.equal_quality import CURVE_METRIC, equal_quality

    nan = math.nan
    if curve is None:
        return {"eq.spp": nan, "eq.seconds": nan, "eq.speedup": nan, "eq.note": "not measured",
                "eq.speedup_bound": nan}
    err = row.get(CURVE_METRIC)
    t = row.get("time.total_ms")
    err = float(err) if isinstance(err, (int, float)) else nan
    t = float(t) / 1000.0 if isinstance(t, (int, float)) else nan
    return equal_quality(curve, err, t).columns()


def build_table(rows: list[dict], curves: dict[str, object] | None = None):
    """DataFrame of ``rows`` (column order: first appearance), ``eq.*`` recomputed from ``curves`` (scene -> curve)."""
    import pandas as pd

    curves = curves or {}
    out = []
    for row in rows:
        r = dict(row)
        if row.get("scene") in curves:  # recompute: the curve may be newer than the record
            r.update(_eq_columns(r, curves[row["scene"]]))
        out.append(r)
    cols: list[str] = []
    seen = set()
    for r in out:
        for k in r:
            if k not in seen:
                seen.add(k)
                cols.append(k)
    return pd.DataFrame(out, columns=cols)


def CSV_FLOAT_FORMAT(v: float) -> str:  # noqa: N802 - a constant-like formatter passed to pandas
    """Full-precision float text for CSV tables: ``repr`` (shortest round-trip form)."""
    return repr(float(v))


def write_table(df, store: RunStore) -> None:
    """Write ``results.csv`` and ``results.parquet`` atomically.

    CSV is for people, diffs and spreadsheets; Parquet (pyarrow) is what programs
    (report, gate) should load: it keeps column types exactly (float NaN vs
    missing vs string, ints stay ints), round-trips without parsing ambiguity and
    loads columns selectively.  Both hold the same rows, and the CSV's floats are the
    shortest text that reads back to the same double (:data:`CSV_FLOAT_FORMAT`), whatever
    numpy's print options are (``import colour`` switches them to legacy 12-digit mode).
    """
    import contextlib

    # both go to temp files first and are renamed only when both are written: a full disk leaves
    # the previous pair in place, never one new table beside an old one
    with contextlib.ExitStack() as stack:
        csv_tmp = stack.enter_context(atomic_path(store.results_csv, ".csv"))
        pq_tmp = stack.enter_context(atomic_path(store.results_parquet, ".parquet"))
        df.to_csv(csv_tmp, index=False, float_format=CSV_FLOAT_FORMAT)
        df.to_parquet(pq_tmp, index=False, engine="pyarrow")


def _cache_dir(config: RunConfig, store: RunStore) -> Path:
    from harness.references import default_cache_dir

    if config.reference.cache_dir:
        p = Path(config.reference.cache_dir).expanduser()
        return p if p.is_absolute() else Path(config.file).resolve().parent / p
    return default_cache_dir()  # the cache `lrsm reference` and `lrsm parity` use ($LRSM_CACHE or ~/.cache/lrsm)


def _write_run_json(store: RunStore, config: RunConfig, plan: RunPlan, prov: dict, status: dict) -> None:
    write_json(store.run_json, {"config": config.to_dict(), "provenance": prov, "warnings": plan.warnings,
                                "scenes": [{"name": p.name, "key": p.key, "hash": p.content_hash,
                                            "size": list(p.spec.size), "source": p.spec.source}
                                           for p in plan.scenes],
                                "jobs": [j.job_id for j in plan.jobs], "status": status})


def _record_failure(store: RunStore, config: RunConfig, plan: RunPlan, prov: dict, state: str, exc) -> None:
    """Best effort: run.json says the run failed and why (in place if a full disk refuses a temp file)."""
    import json
    import os

    status = {"state": state, "error": f"{type(exc).__name__}: {exc}"}
    try:
        _write_run_json(store, config, plan, prov, status)
    except OSError:
        try:  # overwriting in place reuses the old file's blocks
            info = json.loads(store.run_json.read_text(encoding="utf-8"))
            info["status"] = status
            with open(store.run_json, "r+", encoding="utf-8") as fh:
                fh.write(json.dumps(info, indent=2, sort_keys=True, default=str) + "\n")
                fh.truncate()
                fh.flush()
                os.fsync(fh.fileno())
        except (OSError, ValueError):
            pass


def run_batch(config: RunConfig, *, out_dir: Path | str = "reports", force: bool = False,
              executor: Executor | None = None, cache_dir: Path | str | None = None,
              progress: Progress | None = None, fail_fast: bool = False, lock: bool = True,
              wait: bool = False) -> RunResult:
    """Run every job of ``config`` that is not finished yet; return the results.

    Parameters
    ----------
    config : RunConfig
        From :func:`harness.batch.config.load_run_config`.
    out_dir : Path, keyword-only
        Output root; the run folder is ``out_dir / safe_name(config.name)``.
    force : bool, keyword-only
        Recompute finished jobs and spp curves (references still come from the cache).
    executor : Executor, keyword-only, optional
        Default :class:`InProcessExecutor`.
    cache_dir : Path, keyword-only, optional
        Reference cache; default ``config.reference.cache_dir`` (relative to the config file), else the
        shared cache of every command (:func:`harness.references.default_cache_dir`).
    progress : callable, keyword-only, optional
        ``progress(event, info)``, see the module docstring.
    fail_fast : bool, keyword-only
        Stop at the first failed job (default: record it and go on); the table is still written.
    lock : bool, keyword-only
        Hold the run folder's lock (:mod:`harness.batch.lock`) while running (default); false when
        the caller holds it already.
    wait : bool, keyword-only
        With ``lock``: wait for another writer of the folder instead of failing.

    Raises
    ------
    ConfigError, SceneError
        Before anything is rendered, for any problem in the config or its scenes.
    BatchError
        After the run (table written), when some jobs failed.
    RunLockedError
        Another live process writes the run folder (and ``wait`` is false).
    DiskError
        The output folder is full, read-only or not writable (run.json then says "failed" and why,
        where it can still be written).
    """
    import contextlib

    from harness.atomic import remove_stale_temps

    from .lock import run_lock

    store = RunStore(Path(out_dir), config.name)
    check_output_root(Path(out_dir))
    plan = plan_run(config)
    for w in plan.warnings:
        _emit(progress, "warning", message=w)
    cache_dir = check_cache_dir(Path(cache_dir) if cache_dir is not None else _cache_dir(config, store))
    with run_lock(store.root, wait=wait, note=lambda m: _emit(progress, "warning", message=m)) \
            if lock else contextlib.nullcontext():
        remove_stale_temps(store.root)  # temp files of killed writers (never a live writer's)
        prov = provenance.collect()
        _write_run_json(store, config, plan, prov, {"state": "running"})
        try:
            return _run_locked(config, plan, store, prov, cache_dir=cache_dir, force=force, executor=executor,
                               progress=progress, fail_fast=fail_fast)
        except BatchError:
            raise
        except KeyboardInterrupt as exc:
            _record_failure(store, config, plan, prov, "interrupted", exc)
            raise
        except Exception as exc:
            _record_failure(store, config, plan, prov, "failed", exc)
            raise


def _run_locked(config: RunConfig, plan: RunPlan, store: RunStore, prov: dict, *, cache_dir: Path, force: bool,
                executor: Executor | None, progress: Progress | None, fail_fast: bool) -> RunResult:
    done = {j.job_id for j in plan.jobs if store.is_done(j.job_id)} if not force else set()
    _emit(progress, "plan", jobs=len(plan.jobs), done=len(done), scenes=[p.name for p in plan.scenes])

    executor = executor or InProcessExecutor()
    computed, skipped, failed, curves, costs = [], [], [], {}, {}
    gl_renderer, variant = provenance.UNKNOWN, provenance.UNKNOWN
    tasks, scene_of = _task_graph(plan, store, cache_dir, done, force)
    for j in plan.jobs:
        if j.job_id in done:
            skipped.append(j.job_id)
            _emit(progress, "job_skip", job=j)
    try:
        for task, outcome in executor.run(tasks):
            if task.kind == "cost":  # the interleaved cost: its failure is a warning, never the end of the run
                ps = scene_of[task.key]
                if isinstance(outcome, BaseException):
                    err = disk_error(outcome, store.reference_dir(ps.key)) if isinstance(outcome, Exception) else None
                    if err is not None:
                        raise err from outcome
                    plan.warnings.append(f"interleaved cost of scene '{ps.name}' failed: "
                                         f"{type(outcome).__name__}: {outcome}")
                    _emit(progress, "warning", message=plan.warnings[-1])
                else:
                    costs.setdefault(ps.key, []).append(outcome)
                    _emit(progress, "cost", scene=ps.name, rounds=outcome.get("rounds"))
                continue
            if task.kind != "job":  # a scene's reference or curve: its failure stops the run, as before
                ps = scene_of[task.key]
                if isinstance(outcome, BaseException):
                    from scenes.leak import LeakSceneError

                    if isinstance(outcome, LeakSceneError):  # the scene is wrong, not the run: the others go on
                        plan.warnings.append(f"scene '{ps.name}' not evaluated: {outcome}")
                        _emit(progress, "warning", message=plan.warnings[-1])
                        continue  # its jobs come back failed (DependencyError naming this error)
                    if isinstance(outcome, DependencyError) and isinstance(outcome.cause, LeakSceneError):
                        continue  # the scene's spp curve: not run, for the reason reported above
                    raise outcome
                if task.kind == "reference":
                    variant = outcome["variant"]
                    _emit(progress, "reference", scene=ps.name, hit=outcome["hit"], seconds=outcome["seconds"])
                else:
                    from harness.equal_quality import SppCurve

                    curves[ps.name] = SppCurve.from_dict(outcome)
                    n = len(curves[ps.name].spp)
                    _emit(progress, "curve", scene=ps.name, done=n, total=n)
                continue
            j = task.arg.job
            err = disk_error(outcome, store.job_dir(j.job_id)) if isinstance(outcome, Exception) else None
            if err is not None:
                raise err from outcome  # every later job would fail too
            if isinstance(outcome, BaseException):
                failed.append(j.job_id)
                write_json(store.job_dir(j.job_id) / "error.json",
                           {"job": j.to_dict(), "error": f"{type(outcome).__name__}: {outcome}",
                            "traceback": "".join(traceback.format_exception(outcome))})
                _emit(progress, "job_failed", job=j, error=outcome)
                if fail_fast:
                    break
                continue
            # the curve may still be running on another worker: then the table (rebuilt below) fills eq.*
            outcome["row"].update(_eq_columns(outcome["row"], curves.get(scene_of[task.deps[0]].name)))
            outcome["row"] = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                              for k, v in outcome["row"].items()}
            store.write_job(j.job_id, outcome)
            stale = store.job_dir(j.job_id) / "error.json"
            if stale.is_file():
                stale.unlink()
            if outcome["row"].get("gl_renderer"):
                gl_renderer = outcome["row"]["gl_renderer"]
            computed.append(j.job_id)
            _emit(progress, "job_done", job=j, record=outcome)
    finally:
        STATE.close()
        executor.close()
    if not config.equal_quality.enabled:
        curves = {ps.name: None for ps in plan.scenes}

    # the preset label is not part of a job's id: take it from this run's plan, not the stored record
    labels = {j.job_id: j.preset for j in plan.jobs}
    also = {j.job_id: ",".join(j.preset_aliases) for j in plan.jobs}
    rows = [{**row, "preset": labels.get(row.get("job_id"), row.get("preset", "")),
             PRESET_ALIASES_COLUMN: also.get(row.get("job_id"), "")}
            for row in store.rows([j.job_id for j in plan.jobs])]
    # cost.* columns of the jobs a scene's interleaved cost measured (its default job per technique)
    pooled = [combine_batches(sorted(batch, key=lambda r: r.get("batch", 0))) for batch in costs.values()]
    cost_cols = {job: cost_columns(res, renderer) for res in pooled
                 for renderer, job in (res.get("jobs") or {}).items()}
    rows = [{**row, **cost_cols.get(row.get("job_id"), {})} for row in rows]
    df = build_table(rows, curves)
    write_table(df, store)
    _emit(progress, "table", path=store.results_parquet)
    if any(j.frame is not None for j in plan.jobs):  # sequences: frame-to-frame metrics (temporal.csv)
        from harness.temporal import write_temporal_tables

        _emit(progress, "temporal", path=write_temporal_tables(store, df))
    if gl_renderer == provenance.UNKNOWN and "gl_renderer" in df.columns:  # all jobs skipped: from the records
        known = [g for g in df["gl_renderer"] if isinstance(g, str) and g]
        gl_renderer = known[0] if known else gl_renderer
    prov.update(gl_renderer=gl_renderer, mitsuba_variant=str(variant))
    _write_run_json(store, config, plan, prov, {"state": "finished", "computed": len(computed),
                                                "skipped": len(skipped), "failed": failed})
    result = RunResult(run_dir=store.root, table=df, computed=computed, skipped=skipped, failed=failed,
                       warnings=plan.warnings)
    if failed:
        err = BatchError(f"{len(failed)} of {len(plan.jobs)} jobs failed (see {store.root}/jobs/<id>/error.json): "
                         + ", ".join(failed[:5]) + (" ..." if len(failed) > 5 else ""))
        err.result = result
        raise err
    return result

