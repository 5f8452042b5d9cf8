"""``lrsm gate`` as a library call: the fixed suite through the batch machinery, judged against baselines.

Steps of :func:`run_gate` (nothing is rendered before every check passed):

1. plan the suite with :func:`harness.batch.runner.plan_run` (loads the scenes at the suite's sizes,
   skips optional scenes whose assets are missing, expands the jobs with their content-hash ids);
2. load each scene's *committed* reference (:mod:`harness.gate.references`), failing with
   :data:`~harness.gate.references.STALE_MESSAGE` when a scene changed -- or, with
   ``rebuild_references``, render and commit fresh ones;
   Each committed reference must also carry the current reference fingerprint
   (:mod:`harness.gate.fingerprint`), and a fresh ``sample_spp`` Mitsuba render of each scene is
   z-tested against it (:func:`~harness.gate.references.check_sample`); either failure raises
   (exit 1) with the scene, what differs and the regeneration command;
3. prime the batch worker's reference cache with them and run every job with
   :func:`harness.batch.worker.execute_job` through an :class:`~harness.batch.executors.Executor`
   (render, images, ``compare_frames``, the row); records go into an ordinary run folder
   ``<out>/<suite name>/`` (``run.json``, ``results.csv/parquet``, ``references/``, ``jobs/``);
4. time ``timing_repeats`` rounds, each rendering every job of the scene once in turn (the job's own
   render above was the warm-up), and gate the **median over rounds of the per-round ratio** of the
   job's frame cost to the cost-base renderer's (absolute milliseconds are not comparable between
   machines or loads; a ratio within one round sees the same load); the clock is the suite's
   ``cost_clock`` (see :func:`frame_cost_ms`); ``update`` times :data:`UPDATE_ROUNDS_FACTOR` times more
   rounds, so the recorded baseline is more precise than one judging run.  A scene with a cost ratio
   outside its tolerance is re-timed once with ``confirm_repeats`` fresh rounds, and those rounds are
   judged (the first ratio is kept as ``cost.vs_<base>.first`` and in ``gate.json``'s ``retimed``):
   a load spike does not fail the gate, a regression does (``tests/test_gate_retime.py``).  With
   ``machine_factor`` every ratio is judged after dividing by M, the median of measured / baseline over
   the gated ratios, and M is gated around 1 as ``suite/machine`` (another machine moves every ratio
   alike; ``tests/test_gate_machine.py``); the re-timing is decided after all scenes are timed, on the
   ratios divided by M of the first timings.  The first timed frame also gives the ``direct.*``
   metrics against Mitsuba's *direct* image (the batch row compares ``total`` and ``indirect``);
5. judge every gated metric against the reviewed baseline file (:mod:`harness.gate.verdict`), or,
   with ``update``, rewrite the baseline file from this run and return its diff; tolerances of the
   metrics marked ``from_noise`` are then ``noise_z * sqrt(2) * sigma`` with ``sigma`` the metric's
   spread under the reference's own Monte Carlo noise (:mod:`harness.gate.noise`).

The gate always measures afresh: the previous gate run folder (marked by ``gate.json``) is replaced.
"""
from __future__ import annotations

import dataclasses
import math
import shutil
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from harness.atomic import write_json
from harness.perf.interleaved import cost_ratios, round_order
from renderers.frame import Frame
from scenes.errors import ConfigError

from . import baselines as bl
from .references import check_sample, load_committed, reference_dir, render_reference, write_committed
from .suite import (MACHINE_FACTOR_MIN_JOBS, MACHINE_JOB, MACHINE_METRIC, SCENE_FACTOR_MIN_JOBS, SCENE_METRIC,
                    GateSuite, job_name, scene_job)
from .noise import metric_noise, noise_tolerance
from .verdict import NOT_COMPARABLE, Check, Tolerance, judge, judge_all, sort_checks

__all__ = ["GateResult", "run_gate", "frame_cost_ms", "regenerate_hint", "GATE_FILE", "DEFAULT_OUT"]

#: Marker and summary of a gate run folder (a folder without it is never deleted).
GATE_FILE = "gate.json"
#: Default output root of ``lrsm gate``.
DEFAULT_OUT = Path("reports") / "gate"

Progress = Callable[[str, dict], None]


@dataclass
class GateResult:
    """Outcome of :func:`run_gate`.

    Attributes
    ----------
    checks : list of Check
        Failures first (:func:`~harness.gate.verdict.sort_checks`).
    run_dir : Path
    warnings : list of str
        E.g. an optional scene skipped because its asset is missing.
    job_errors : dict
        Job name -> error text, for jobs that raised.
    job_ids, scene_keys : dict
        Job name -> batch job id (its folder under ``jobs/``) and scene key (under ``references/``).
    diff : str
        The unified diff of the baseline file (``update`` only; empty when unchanged).
    updated : bool
        The baseline file was rewritten.
    rebuilt : list of str
        Scenes whose committed reference was re-rendered.
    seconds : float
        Wall-clock time of the whole gate.
    retimed : dict
        Job name -> ``{"first", "rounds_first", "judged", "rounds_judged"}`` for the jobs of a re-timed scene
        (``gate.confirm_repeats``): the cost ratio first measured, and the one the check judges (re-timed rounds).
    """

    checks: list[Check]
    run_dir: Path
    warnings: list[str] = field(default_factory=list)
    job_errors: dict = field(default_factory=dict)
    diff: str = ""
    updated: bool = False
    rebuilt: list[str] = field(default_factory=list)
    seconds: float = 0.0
    job_ids: dict = field(default_factory=dict)
    scene_keys: dict = field(default_factory=dict)
    retimed: dict = field(default_factory=dict)
    machine: dict | None = None

    @property
    def failed(self) -> list[Check]:
        return [c for c in self.checks if c.failed]

    @property
    def passed(self) -> bool:
        return not self.failed and not self.job_errors


def _emit(progress: Progress | None, event: str, **info) -> None:
    if progress is not None:
        progress(event, info)


def _fresh_run_dir(store) -> None:
    """Remove the previous gate run folder (only if it is one: it holds ``gate.json``)."""
    root = store.root
    if root.exists():
        if not (root / GATE_FILE).is_file() and any(root.iterdir()):
            raise ConfigError("--out", str(root), "folder exists and is not a gate run folder (no gate.json)",
                              "choose another --out or remove the folder")
        shutil.rmtree(root)
    root.mkdir(parents=True, exist_ok=True)
    write_json(root / GATE_FILE, {"state": "running"})


def _scenes_for_only(suite: GateSuite):
    """The suite's run config without the scenes ``--only`` rules out (they are not even loaded).

    A shipped scene is named in the config as it is named in job names; a scene given by file path
    is kept (its name is only known once loaded) and filtered after planning.
    """
    import dataclasses

    from scenes.loader import shipped_scenes

    if not suite.only:
        return suite.run
    shipped = set(shipped_scenes())
    keep = tuple(s for s in suite.run.scenes
                 if s.source not in shipped or any(suite.selected(job_name(s.name, r)) for r in suite.renderer_names()))
    if not keep:
        raise ConfigError("--only", ",".join(suite.only), "no job of the suite matches",
                          "jobs are named <scene>/<renderer>, e.g. --only 'cornell/*'")
    return dataclasses.replace(suite.run, scenes=keep)


def frame_cost_ms(renderer, scene, knobs: dict, clock: str):
    """Milliseconds one frame costs: process CPU time of ``render()`` (``cpu``) or its frame time (``frame``).

    ``cpu`` is :func:`time.process_time` (all threads of this process: with llvmpipe, the rasterizer's
    worker threads do the GL work), which other processes' load hardly changes; ``frame`` is the sum
    of the renderer's synchronised pass timings (``Frame.total_ms``), the right clock on a real GPU.
    Returns ``(ms, frame)``.
    """
    p0 = time.process_time()
    frame = renderer.render(scene, config=dict(knobs))
    cpu = time.process_time() - p0
    return (cpu * 1e3 if clock == "cpu" else float(frame.total_ms)), frame


#: ``--update`` times this many times more rounds than a judging run: a baseline carries its own timing noise
#: into every later verdict, so it is measured more precisely (same protocol, median over more rounds).
UPDATE_ROUNDS_FACTOR = 3

#: Components the batch row compares (harness.batch.worker); the gate adds the others it gates.
_ROW_COMPONENTS = ("total", "indirect")


def _extra_components(suite: GateSuite) -> tuple[str, ...]:
    """Components some gated metric needs beyond the batch row's (e.g. ``direct``)."""
    comps = {m.split(".", 1)[0] for lst in suite.metrics.values() for m in lst if not m.startswith("cost.")}
    return tuple(sorted(comps - set(_ROW_COMPONENTS)))


def _median(xs):
    import statistics

    return statistics.median(xs) if xs else None


def regenerate_hint(suite: GateSuite) -> str:
    """The exact command that regenerates this suite's committed references."""
    return f"lrsm gate {_relative(suite.file)} --rebuild-references"


def run_gate(suite: GateSuite, *, out_dir: Path | str = DEFAULT_OUT, update: bool = False,
             rebuild_references: bool = False, executor=None, progress: Progress | None = None) -> GateResult:
    """Run the gate suite; see the module docstring.

    Parameters
    ----------
    suite : GateSuite
        From :func:`harness.gate.suite.load_suite`.
    out_dir : Path, keyword-only
        Output root; the run folder is ``out_dir / <suite name>`` (replaced on every run).
    update : bool, keyword-only
        Rewrite the baseline file from this run (tolerances from the suite) instead of judging.
    rebuild_references : bool, keyword-only
        Re-render the committed references of the suite's scenes (Mitsuba) before running.
    executor : harness.batch.executors.Executor, keyword-only, optional
        Default: in-process.
    progress : callable, keyword-only, optional
        ``progress(event, info)``; events ``warning``, ``reference``, ``job``, ``timing``.

    Raises
    ------
    StaleReferenceError, MissingReferenceError
        Before anything is rendered, when a committed reference is stale or missing.
    ConfigError, SceneError
        For any problem with the suite or its scenes.
    """
    from harness import provenance
    from harness.batch.executors import InProcessExecutor
    from harness.batch.runner import build_table, plan_run, write_table
    from harness.batch.store import RunStore
    from harness.batch.worker import STATE, WorkItem, execute_job
    from harness.references import write_reference_dir

    t_start = time.perf_counter()
    cfg = _scenes_for_only(suite)
    plan = plan_run(cfg)
    warnings = list(plan.warnings)
    for w in warnings:
        _emit(progress, "warning", message=w)
    by_scene = {ps.key: ps for ps in plan.scenes}
    name_of = {j.job_id: job_name(by_scene[j.scene_key].name, j.renderer) for j in plan.jobs}
    selected = [j for j in plan.jobs if suite.selected(name_of[j.job_id])]
    if not selected:
        raise ConfigError("--only", ",".join(suite.only), "no job of the suite matches",
                          "jobs are named <scene>/<renderer>, e.g. --only 'cornell/*'")
    # the cost base of a scene runs whenever a selected job of that scene gates its cost
    needed = {j.job_id for j in selected}
    for j in selected:
        if suite.cost_metric in suite.gated_metrics(j.renderer):
            needed |= {b.job_id for b in plan.jobs if b.scene_key == j.scene_key and b.renderer == suite.cost_base}
    jobs = [j for j in plan.jobs if j.job_id in needed]
    scene_keys = [ps.key for ps in plan.scenes if any(j.scene_key == ps.key for j in jobs)]

    ref = cfg.reference
    rebuilt = []
    if rebuild_references:
        from renderers.registry import create_renderer

        mitsuba = create_renderer("mitsuba")
        try:
            for key in scene_keys:
                ps = by_scene[key]
                t0 = time.perf_counter()
                frame = render_reference(ps.scene, spp=ref.spp, seed=ref.seed, variant=ref.variant, renderer=mitsuba)
                write_committed(suite.references, ps.scene, frame, spp=ref.spp, seed=ref.seed)
                rebuilt.append(ps.name)
                _emit(progress, "reference", scene=ps.name, rebuilt=True, seconds=time.perf_counter() - t0)
        finally:
            mitsuba.close()
    hint = regenerate_hint(suite)
    variant_now = None
    if scene_keys:
        from renderers.mitsuba.variant import choose_variant

        variant_now = choose_variant(ref.variant)[0]
    refs = {key: load_committed(suite.references, by_scene[key].scene, spp=ref.spp, seed=ref.seed,
                                variant=variant_now, command=hint)
            for key in scene_keys}  # every staleness check before anything is rendered
    samples = {}
    if suite.sample_spp and scene_keys:  # drift the fingerprint cannot see: a fresh cheap sample, z-tested
        from renderers.registry import create_renderer

        mitsuba = create_renderer("mitsuba")
        try:
            for key in scene_keys:
                ps = by_scene[key]
                t0 = time.perf_counter()
                res = check_sample(ps.scene, refs[key][0], spp=suite.sample_spp, seed=suite.sample_seed,
                                   variant=variant_now, renderer=mitsuba,
                                   folder=reference_dir(suite.references, ps.name), command=hint)
                samples[ps.name] = {c: {"outlier_fraction": r.outlier_fraction, "mean_z2": r.mean_z2}
                                    for c, r in res.items()}
                _emit(progress, "sample", scene=ps.name, seconds=time.perf_counter() - t0, summary=res.describe())
        finally:
            mitsuba.close()

    store = RunStore(Path(out_dir), cfg.name)
    _fresh_run_dir(store)
    prov = provenance.collect()
    run_json = {"config": cfg.to_dict(), "provenance": prov, "warnings": warnings, "gate": True,
                "scenes": [{"name": by_scene[k].name, "key": k, "hash": by_scene[k].content_hash,
                            "size": list(by_scene[k].spec.size), "source": by_scene[k].spec.source}
                           for k in scene_keys],
                "jobs": [j.job_id for j in jobs], "status": {"state": "running"}}
    write_json(store.run_json, run_json)

    executor = executor or InProcessExecutor()
    errors: dict[str, str] = {}
    records: dict[str, dict] = {}
    rounds_ms: dict[str, list[float]] = {}
    extra = _extra_components(suite)
    noise: dict[str, dict[str, float]] = {}
    first_ms: dict[str, list[float]] = {}  # a re-timed job's first rounds (see confirm_repeats)
    timed_of: dict[str, list] = {}  # scene key -> its jobs that rendered (the timed ones)
    old_text = suite.baselines.read_text(encoding="utf-8") if suite.baselines.is_file() else ""
    baselines, meta = bl.read_baselines(suite.baselines)
    try:
        for key in scene_keys:
            ps = by_scene[key]
            frame, rprov = refs[key]
            write_reference_dir(store.reference_dir(key), frame, {**rprov, "committed": str(suite.references)},
                                exposure=ps.scene.exposure)
            STATE.references[(ps.content_hash, ref.spp, ref.seed, ref.variant)] = (frame, rprov)
            STATE.scenes[(ps.spec.source, tuple(ps.spec.size))] = ps.scene
            items = [WorkItem(job=j, out_dir=str(store.out_dir), run_name=cfg.name)
                     for j in jobs if j.scene_key == key]
            for item, outcome in executor.map_unordered(execute_job, items):
                j = item.job
                name = name_of[j.job_id]
                if isinstance(outcome, BaseException):
                    errors[name] = f"{type(outcome).__name__}: {outcome}"
                    write_json(store.job_dir(j.job_id) / "error.json",
                               {"job": j.to_dict(), "error": errors[name],
                                "traceback": "".join(traceback.format_exception(outcome))})
                    _emit(progress, "job", job=name, error=errors[name])
                    continue
                records[j.job_id] = outcome
                _emit(progress, "job", job=name, error=None)
            # timing: the job's render above was the warm-up (shader compilation, uploads)
            timed = [j for j in jobs if j.scene_key == key and j.job_id in records]

            def first_frame(j, tframe):  # each job's first timed frame: the extra components, the noise
                if extra:
                    _add_component_metrics(records[j.job_id]["row"], frame, tframe, extra, ps.scene.exposure)
                if update and j in selected:
                    want = [m for m in suite.gated_metrics(j.renderer)
                            if m in suite.noise_metrics and not m.startswith("cost.")]
                    if want:
                        noise[name_of[j.job_id]] = metric_noise(frame, tframe, want, exposure=ps.scene.exposure,
                                                                draws=suite.noise_draws, seed=ref.seed)

            n_rounds = suite.timing_repeats * (UPDATE_ROUNDS_FACTOR if update else 1)
            rounds_ms.update(_time_rounds(timed, ps.scene, n_rounds, suite=suite, store=store, name_of=name_of,
                                          errors=errors, on_first=first_frame))
            timed_of[key] = timed
        # a cost ratio outside its tolerance is re-timed once with more rounds before it may fail: a load
        # spike on a shared machine moves a ratio for minutes (CI once saw +16 % on cornell/rsm, an
        # unchanged tree); a real regression stays.  The first measurement is kept in the row.  This runs
        # after every scene is timed, so that "outside" means what the verdict will mean: after dividing by
        # the machine factor of the first timings (see machine_factor below)
        # cost baselines hold only on the machine that measured them (baselines meta.cost_machine)
        here = bl.cost_machine(_gl_renderer_of(records))
        recorded = meta.get(bl.COST_MACHINE_KEY)
        costs_comparable = update or recorded is None or recorded == here
        if not costs_comparable:
            warnings.append(f"cost checks not judged: the cost baselines in {_relative(suite.baselines)} were "
                            f"measured on {recorded!r}, this is {here!r} (a software rasterizer's cost ratios "
                            "move with the CPU). Measure them on this machine with "
                            f"`.venv/bin/python bench/gate_cost_baselines.py --suite {_relative(suite.file)} "
                            "--write` to gate costs here")
            _emit(progress, "warning", message=warnings[-1])
        if not update and suite.confirm_repeats and costs_comparable:
            first_ratios = _cost_ratios_so_far(suite, jobs, rounds_ms, name_of, selected, errors)
            factors = (_judge_factors(_machine_factor(suite, first_ratios, baselines))
                       if suite.machine_factor else {})
            for key in scene_keys:
                timed = timed_of.get(key, [])
                outside = _costs_outside(suite, [name_of[j.job_id] for j in timed], first_ratios, baselines,
                                         factors=factors)
                if not outside:
                    continue
                _emit(progress, "retime", scene=by_scene[key].name, jobs=outside, rounds=suite.confirm_repeats)
                # the renderers last drew another scene (mesh uploads, pass textures of another size): warm up
                again = _time_rounds(timed, by_scene[key].scene, suite.confirm_repeats, suite=suite, store=store,
                                     name_of=name_of, errors=errors, warm_up=True)
                for j in timed:
                    if j.job_id in again and len(again[j.job_id]) == suite.confirm_repeats:
                        first_ms[j.job_id] = rounds_ms.get(j.job_id, [])
                        rounds_ms[j.job_id] = again[j.job_id]
        for j in jobs:
            if j.job_id in records:
                _emit(progress, "timing", job=name_of[j.job_id], ms=_median(rounds_ms.get(j.job_id, [])))
    finally:
        STATE.close()
        executor.close()

    # cost ratios, measured in this run: per round, job / cost base of the same scene; the median counts
    base_ms = {j.scene_key: rounds_ms.get(j.job_id) for j in jobs if j.renderer == suite.cost_base}
    first_base = {j.scene_key: first_ms.get(j.job_id) for j in jobs if j.renderer == suite.cost_base}
    measured: dict[str, dict[str, float]] = {}
    retimed: dict[str, dict] = {}  # job name -> its first ratio and round counts (gate.json, GateResult.retimed)
    for j in jobs:
        if j.job_id not in records:
            continue
        row = records[j.job_id]["row"]
        b = base_ms.get(j.scene_key) or []
        mine = rounds_ms.get(j.job_id) or []
        # the per-round ratio's median (harness.perf.interleaved.cost_ratios); none if a round is missing
        ratio = _ratio_estimate(mine, b)
        row["time.gate_median_ms"] = _median(mine)
        row["time.gate_rounds"] = len(mine)
        row[suite.cost_metric] = ratio.median if ratio else _median([])
        row[suite.cost_metric + ".spread"] = (ratio.relative_spread if ratio and len(mine) > 1 and ratio.median > 0
                                              else None)
        row["cost.retimed"] = j.job_id in first_ms
        if j.job_id in first_ms:
            first = _cost_ratio(first_ms[j.job_id], first_base.get(j.scene_key) or [])
            row[suite.cost_metric + ".first"] = first
            if j.renderer != suite.cost_base:  # the unit's ratio is 1
                retimed[name_of[j.job_id]] = {"first": first, "rounds_first": len(first_ms[j.job_id]),
                                              "judged": row[suite.cost_metric], "rounds_judged": len(mine)}
        if j not in selected:
            continue
        vals = {}
        for m in suite.gated_metrics(j.renderer):
            v = row.get(m)
            vals[m] = float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan
        measured[name_of[j.job_id]] = vals
    gated_jobs = [name_of[j.job_id] for j in selected]
    for key in scene_keys:  # the metrics themselves, on a fixed pair: a changed definition moves them
        pname = job_name(by_scene[key].name, PROBE_RENDERER)
        if suite.metrics_probe and suite.selected(pname):
            measured[pname] = probe_metrics(refs[key][0], probe_metric_names(suite), exposure=by_scene[key].scene.exposure)
            gated_jobs.append(pname)
    for name in gated_jobs:  # a job that raised has every gated metric missing
        if name not in measured:
            renderer = name.split("/", 1)[1]
            measured[name] = {m: math.nan for m in suite.gated_metrics(renderer)}

    # another machine weighs the passes differently from the one that recorded the baselines (CI once measured
    # every cost ratio 0-15 % above them, an unchanged tree): the common shift is divided out of each ratio and
    # gated on its own (suite/machine), so one technique's regression is judged against the others'
    # A scene's cost unit (its direct-only frame) also moves on its own between processes and machines (CI
    # put every occluder ratio 19-23 % above its baseline, Sponza's 5-7 % below, with M = 1.065, an unchanged
    # tree): with scene_factor, that scene's median shift beyond M is divided out too and gated per scene
    machine = None
    if suite.machine_factor and not update and costs_comparable:
        machine = _machine_factor(suite, measured, baselines)
        if machine is not None:
            factors = _judge_factors(machine)
            row_of = {name_of[j.job_id]: records[j.job_id]["row"] for j in jobs if j.job_id in records}
            for name, vals in measured.items():
                v = vals.get(suite.cost_metric)
                if v is None or not math.isfinite(v) or name not in factors:
                    continue
                vals[suite.cost_metric] = v / factors[name]
                if name in row_of:
                    row_of[name][suite.cost_metric + ".judged"] = v / factors[name]
                    row_of[name][MACHINE_METRIC] = machine["factor"]
                    scene = _scene_of(name)
                    if scene in machine["scenes"]:
                        row_of[name][SCENE_METRIC] = machine["scenes"][scene]["factor"]
            measured[MACHINE_JOB] = {MACHINE_METRIC: machine["factor"]}
            baselines = {**baselines, MACHINE_JOB: {MACHINE_METRIC: (
                1.0, Tolerance("either", rel=suite.machine_tolerance))}}
            gated_jobs.append(MACHINE_JOB)
            for scene, sf in machine["scenes"].items():
                measured[scene_job(scene)] = {SCENE_METRIC: sf["factor"]}
                baselines[scene_job(scene)] = {SCENE_METRIC: (1.0, Tolerance("either", rel=suite.scene_tolerance))}
                gated_jobs.append(scene_job(scene))

    result = GateResult(checks=[], run_dir=store.root, warnings=warnings, job_errors=errors, rebuilt=rebuilt,
                        job_ids={name_of[j.job_id]: j.job_id for j in jobs},
                        scene_keys={name_of[j.job_id]: j.scene_key for j in jobs})
    if update:
        new = {k: v for k, v in baselines.items() if k not in measured}
        for name, vals in measured.items():
            if name in errors:
                raise ConfigError(str(suite.baselines), name, f"cannot update: the job failed ({errors[name]})",
                                  "fix the renderer first")
            if name.endswith("/" + PROBE_RENDERER):
                new[name] = {m: (v, PROBE_TOLERANCE) for m, v in vals.items()}
                continue
            new[name] = {m: (v, _kept_cost_tolerance(suite, m, _tolerance(suite, m, noise.get(name, {}).get(m)),
                                                     baselines.get(name, {}).get(m)))
                         for m, v in vals.items()}
        meta = {"suite": cfg.name, "scenes": sorted({n.split("/", 1)[0] for n in new}),
                "renderers": sorted({n.split("/", 1)[1] for n in new}), bl.COST_MACHINE_KEY: here}
        label = _relative(suite.file)
        text = bl.render_baselines(new, meta=meta, suite_label=label)
        result.diff = bl.diff_text(old_text, text, path=_relative(suite.baselines))
        if text != old_text:
            bl.write_baselines(suite.baselines, text)
            result.updated = True
        baselines = new
    checks = judge_all(measured, baselines, jobs=gated_jobs, failed_jobs=set(errors))
    if not costs_comparable:
        checks = [dataclasses.replace(c, verdict=NOT_COMPARABLE)
                  if c.metric == suite.cost_metric and c.job not in errors else c for c in checks]
    result.checks = sort_checks(checks)

    # job records with their verdicts; the table lists jobs with a failing check first (so does the report)
    failing = {c.job for c in result.checks if c.failed} | set(errors)
    for j in jobs:
        if j.job_id not in records:
            continue
        name = name_of[j.job_id]
        row = records[j.job_id]["row"]
        row["gate.job"] = name
        if name in gated_jobs:
            bad = sorted(c.metric for c in result.checks if c.job == name and c.failed)
            row["gate.verdict"] = "FAIL" if name in failing else "pass"
            row["gate.failing_metrics"] = ", ".join(bad)
        else:
            row["gate.verdict"] = "cost base only"
            row["gate.failing_metrics"] = ""
        records[j.job_id]["gate_checks"] = [c.to_row() for c in result.checks if c.job == name]
        store.write_job(j.job_id, records[j.job_id])
    order = sorted(jobs, key=lambda j: (name_of[j.job_id] not in failing, name_of[j.job_id]))
    df = build_table(store.rows([j.job_id for j in order]))
    write_table(df, store)
    result.seconds = time.perf_counter() - t_start
    summary = {"state": "finished", "passed": result.passed, "seconds": result.seconds,
               "checks": [c.to_row() for c in result.checks], "job_errors": errors, "warnings": warnings,
               "baselines": str(suite.baselines), "references": str(suite.references),
               "updated": result.updated, "rebuilt_references": rebuilt, "reference_samples": samples,
               "metric_noise": noise,
               "retimed": retimed, "machine": machine}
    result.retimed = retimed
    result.machine = machine
    write_json(store.root / GATE_FILE, summary)
    run_json["status"] = {"state": "finished", "computed": len(records), "failed": sorted(errors)}
    write_json(store.run_json, run_json)
    return result


def _gl_renderer_of(records: dict) -> str:
    """The GL renderer string the jobs' rows recorded (the first one found), or ``provenance.UNKNOWN``."""
    from harness.provenance import UNKNOWN

    for rec in records.values():
        g = rec.get("row", {}).get("gl_renderer")
        if isinstance(g, str) and g:
            return g
    return UNKNOWN


def _machine_factor(suite: GateSuite, measured: dict, baselines: dict) -> dict | None:
    """The machine factor: median over gated cost ratios of measured / baseline (None with too few).

    Returns ``{"factor": M, "jobs": n, "shifts": {job: measured / baseline}, "cost_metric": name,
    "scenes": {scene: {"factor": S, "jobs": k}}}``.  The median ignores a minority of regressed jobs (its
    breakdown point is 50 %), so it estimates what the machine, not a change, did to every ratio.  With
    ``suite.scene_factor``, S is the median of a scene's shifts divided by M, for each scene with at
    least :data:`SCENE_FACTOR_MIN_JOBS` of them (otherwise ``scenes`` is empty): one regressed technique
    of three cannot move it.
    """
    shifts = {}
    for name, vals in measured.items():
        v = vals.get(suite.cost_metric)
        b = baselines.get(name, {}).get(suite.cost_metric)
        if v is None or b is None or not math.isfinite(v) or not (math.isfinite(b[0]) and b[0] > 0):
            continue
        shifts[name] = v / b[0]
    if len(shifts) < MACHINE_FACTOR_MIN_JOBS:
        return None
    m = _median(list(shifts.values()))
    scenes = {}
    if suite.scene_factor:
        by_scene: dict[str, list[float]] = {}
        for name, v in shifts.items():
            by_scene.setdefault(_scene_of(name), []).append(v)
        scenes = {sc: {"factor": _median(vs) / m, "jobs": len(vs)} for sc, vs in sorted(by_scene.items())
                  if len(vs) >= SCENE_FACTOR_MIN_JOBS}
    return {"factor": m, "jobs": len(shifts), "shifts": shifts, "cost_metric": suite.cost_metric, "scenes": scenes}


def _scene_of(name: str) -> str:
    """The scene part of a job name ``<scene>/<renderer>``."""
    return name.rsplit("/", 1)[0]


def _judge_factors(machine: dict | None) -> dict[str, float]:
    """Job name -> what its cost ratio is divided by before it is judged: M, times its scene's S where the
    scene has one (empty without a machine factor)."""
    if not machine:
        return {}
    return {name: machine["factor"] * machine["scenes"].get(_scene_of(name), {}).get("factor", 1.0)
            for name in machine["shifts"]}


def _ratio_estimate(mine: list[float], base: list[float]):
    """The per-round cost ratio (:func:`harness.perf.interleaved.cost_ratios`), or None without paired rounds."""
    if mine and len(mine) == len(base) and min(base) > 0:
        return cost_ratios({"job": mine, "base": base}, "base")["job"]
    return None


def _cost_ratio(mine: list[float], base: list[float]) -> float:
    """Median per-round ratio of ``mine`` to ``base`` (NaN without paired rounds)."""
    r = _ratio_estimate(mine, base)
    return r.median if r else math.nan


def _cost_ratios_so_far(suite: GateSuite, jobs, rounds_ms, name_of, selected, errors) -> dict[str, dict[str, float]]:
    """Job name -> {cost metric: ratio} of the rounds timed so far, for the selected jobs that gate a cost
    (NaN where a job or its cost base lacks paired rounds)."""
    base = {j.scene_key: rounds_ms.get(j.job_id) or [] for j in jobs if j.renderer == suite.cost_base}
    gates = [j for j in jobs if j in selected and name_of[j.job_id] not in errors
             and suite.cost_metric in suite.gated_metrics(j.renderer)]
    return {name_of[j.job_id]: {suite.cost_metric: _cost_ratio(rounds_ms.get(j.job_id) or [],
                                                            base.get(j.scene_key) or [])}
            for j in gates}


def _time_rounds(timed, scene, n_rounds: int, *, suite: GateSuite, store, name_of, errors, warm_up: bool = False,
                 on_first=None) -> dict[str, list[float]]:
    """Job id -> the frame costs (ms) of ``n_rounds`` interleaved rounds of a scene's jobs.

    Each round renders every job once, order rotated (no job is always first), so a change of machine load
    hits a round's frames alike.  ``warm_up``: one untimed frame per job first; ``on_first(job, frame)`` is
    called with each job's first timed frame.  A job that raises is recorded in ``errors`` (it rendered
    before, so this is a failure) and not timed further.
    """
    from harness.batch.worker import STATE, confined_knobs

    got: dict[str, list[float]] = {}
    # jobs of one technique on this scene time on one renderer each: a shared one reallocates its arrays when
    # consecutive jobs differ in a size (layers, rsm_size, grid resolution), and the rounds switch every frame
    shared = {r for r in {j.renderer for j in timed} if sum(j.renderer == r for j in timed) > 1}
    for rnd in range(-1 if warm_up else 0, n_rounds):
        for j in (timed if rnd < 0 else round_order(timed, rnd)):
            name = name_of[j.job_id]
            if name in errors:
                continue
            try:
                renderer = STATE.renderer(j.renderer, j.job_id if j.renderer in shared else "")
                knobs = confined_knobs(j, store.job_dir(j.job_id))
                if rnd < 0:
                    renderer.render(scene, config=dict(knobs))
                    continue
                ms, frame = frame_cost_ms(renderer, scene, knobs, suite.cost_clock)
                if rnd == 0 and on_first is not None:
                    on_first(j, frame)
            except Exception as exc:  # a renderer that rendered once but not again is a failure
                errors[name] = f"timing: {type(exc).__name__}: {exc}"
                continue
            got.setdefault(j.job_id, []).append(ms)
    return got


def _costs_outside(suite: GateSuite, names: list[str], ratios: dict, baselines, *,
                   factors: dict[str, float] | None = None) -> list[str]:
    """Those of ``names`` (one scene's jobs) whose cost ratio in ``ratios`` (:func:`_cost_ratios_so_far`) lies
    outside its baseline's tolerance (worth re-timing).

    ``factors``: job name -> what the verdict will divide its ratio by (:func:`_judge_factors`; a job not in
    it is judged raw).
    """
    out = []
    for name in names:
        if name not in ratios:
            continue
        value, tol = baselines.get(name, {}).get(suite.cost_metric, (None, None))
        if value is None or tol is None or not math.isfinite(value):
            continue
        ratio = ratios[name][suite.cost_metric]
        if factors and factors.get(name):
            ratio = ratio / factors[name]
        if judge(name, suite.cost_metric, value, ratio, tol).failed:
            out.append(name)
    return out


def _add_component_metrics(row: dict, reference, frame, components, exposure: float) -> None:
    """Add ``<component>.<metric>`` of ``frame`` against ``reference`` for ``components`` (e.g. direct) to ``row``."""
    from harness.comparison import compare_frames

    res = compare_frames(reference, frame, exposure=exposure, maps_dir=None, flip=False, components=tuple(components),
                         noise_floor=False)
    for k, v in res.metrics.items():
        if k.split(".", 1)[0] in components and isinstance(v, (int, float)):
            row[k] = float(v)


#: Pseudo-renderer of the metrics probe job ``<scene>/probe``.
PROBE_RENDERER = "probe"
#: Tolerance of a probe metric: the pair is fixed and the computation deterministic, so only a changed metric
#: definition (or numerics) moves it; 1e-4 relative sits far above float64 rounding and the 6 stored digits (5e-7).
PROBE_TOLERANCE = Tolerance(better="either", abs=1e-9, rel=1e-4)


def probe_metric_names(suite: GateSuite) -> list[str]:
    """Every quality metric the suite gates for any renderer (what the probe job measures)."""
    return sorted({m for lst in suite.metrics.values() for m in lst if not m.startswith("cost.")})


def probe_metrics(reference, metrics, *, exposure: float) -> dict[str, float]:
    """The metrics of the reference's first half (as a test frame) against the whole reference.

    A fixed, noisy-but-committed pair whose metric values depend only on the metric definitions: the probe
    job ``<scene>/probe`` that catches a changed or broken metric (which might otherwise read as an
    improvement and pass).
    """
    from harness.comparison import compare_frames

    halves = reference.aux["halves"]
    test = Frame(images={c: np.asarray(halves[c][0], np.float32) for c in ("direct", "indirect", "total")},
                 renderer="mitsuba-half0", device=reference.device)
    comps = tuple(sorted({m.split(".", 1)[0] for m in metrics}))
    res = compare_frames(reference, test, exposure=exposure, maps_dir=None, flip=False, components=comps,
                         noise_floor=False)
    return {m: float(res.metrics.get(m, math.nan)) for m in metrics}


def _tolerance(suite: GateSuite, metric: str, sigma: float | None) -> Tolerance:
    """The tolerance ``--update`` writes: noise-derived for ``from_noise`` metrics with sigma > 0, else the suite's."""
    tol = suite.tolerances[metric]
    if metric in suite.noise_metrics and sigma is not None and math.isfinite(sigma) and sigma > 0:
        return Tolerance(better=tol.better, abs=float(f"{noise_tolerance(sigma, z=suite.noise_z):.3g}"), rel=0.0)
    return tol


def _kept_cost_tolerance(suite: GateSuite, metric: str, tol: Tolerance, previous) -> Tolerance:
    """The cost metric keeps a wider relative tolerance the baseline file already records: one measured from the
    spread between separate processes by ``bench/gate_cost_baselines.py --write`` (a job whose ratio moves more
    than the suite's 15 % between processes on one machine), which one process's ``--update`` cannot measure."""
    if metric != suite.cost_metric or previous is None:
        return tol
    prev_tol = previous[1]
    return Tolerance(better=tol.better, abs=tol.abs, rel=prev_tol.rel) if prev_tol.rel > tol.rel else tol


def _relative(p: Path) -> str:
    try:
        return str(Path(p).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p)
