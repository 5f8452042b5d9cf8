"""The work one job does, wherever it runs: render, write images, compare, build the row.

:func:`execute_job` is module level and takes plain data (a :class:`WorkItem`),
so any :class:`~harness.batch.executors.Executor` can ship it to another
process.  Loaded scenes, references and renderer instances are cached per
process in :data:`STATE` (the in-process runner primes it with what it has
already loaded, so nothing is loaded twice).

The job's images and maps are written here; the ``job.json`` record that
marks the job finished is written by the runner (parent process) from the
returned record, after adding the equal-quality columns.
"""
from __future__ import annotations

import json
import functools
import math
from dataclasses import dataclass, field
from pathlib import Path

from harness import provenance
from harness.imageio import write_exr, write_preview

from .jobs import JobSpec
from .store import RunStore

__all__ = ["WorkItem", "WorkerState", "STATE", "execute_job", "build_row", "write_components", "confined_knobs"]


@dataclass(frozen=True)
class WorkItem:
    """A job plus where its run folder is (``<out_dir>/<run_name>``), the reference cache,
    how many discarded warm-up renders precede the timed ones and how many are timed (the batch
    runner passes ``timing.repeats``, default 5; other callers such as the gate time separately);
    ``counters``: one more, untimed, render with the counted shaders whose ``work.*`` stats join
    the job's (GL renderers only)."""

    job: JobSpec
    out_dir: str
    run_name: str
    cache_dir: str | None = None
    warmup: int = 1
    repeats: int = 1
    counters: bool = False  # the batch runner passes timing.counters (default true)


@dataclass
class WorkerState:
    """Per-process caches: scenes by :meth:`scene_key`, references by job reference identity, renderers by name."""

    scenes: dict = field(default_factory=dict)
    references: dict = field(default_factory=dict)
    renderers: dict = field(default_factory=dict)

    @staticmethod
    def scene_key(source: str, size, frame: int | None = None, camera: dict | None = None) -> tuple:
        """Cache key of a scene: ``(source, (w, h))``, plus the run config's camera and a sequence frame's index."""
        key = (source, tuple(size)) if camera is None else (source, tuple(size), json.dumps(camera, sort_keys=True))
        return key if frame is None else (*key, int(frame))

    def scene(self, job: JobSpec):
        """The job's scene (a sequence job: the scene at ``job.frame``; the base scene is loaded once)."""
        camera = getattr(job, "camera", None)
        key = self.scene_key(job.scene_source, job.size, job.frame, camera)
        if key not in self.scenes:
            base_key = self.scene_key(job.scene_source, job.size, camera=camera)
            if base_key not in self.scenes:
                from scenes.loader import load_scene

                self.scenes[base_key] = load_scene(job.scene_source, size=tuple(job.size), camera=camera)
            if job.frame is not None:
                self.scenes[key] = self.scenes[base_key].at_frame(job.frame)
        return self.scenes[key]

    @staticmethod
    def reference_key(job: JobSpec) -> tuple:
        r = job.reference
        return (job.scene_hash, r["spp"], r["seed"], r["variant"])

    def reference(self, job: JobSpec, cache_dir: str | None):
        """``(Frame, provenance dict)`` of the job's reference (from the reference cache when not primed)."""
        key = self.reference_key(job)
        if key not in self.references:
            from harness.references import get_reference

            r = job.reference
            frame, prov, _hit = get_reference(self.scene(job), spp=r["spp"], seed=r["seed"],
                                              variant=r["variant"], cache_dir=cache_dir)
            self.references[key] = (frame, prov)
        return self.references[key]

    def renderer(self, name: str, instance: str = ""):
        """This process's renderer ``name``; ``instance`` names a separate one of the same technique (timed
        configurations that differ in a size each keep their own, or every switch reallocates its arrays)."""
        key = f"{name}#{instance}" if instance else name
        if key not in self.renderers:
            from renderers.registry import create_renderer

            self.renderers[key] = create_renderer(name)
        return self.renderers[key]

    def close(self) -> None:
        for r in self.renderers.values():
            r.close()
        self.renderers.clear()


#: This process's caches.
STATE = WorkerState()


@functools.lru_cache(maxsize=1)
def _versions() -> dict:
    return provenance.package_versions()


@functools.lru_cache(maxsize=1)
def _commit() -> str:
    return provenance.git_commit()


def write_components(folder: Path, frame, exposure: float) -> dict[str, dict[str, str]]:
    """Write each component of ``frame`` as ``<c>.exr`` (linear) and ``<c>.png`` (tone-mapped); return the names."""
    out = {}
    for comp, img in frame.images.items():
        write_exr(folder / f"{comp}.exr", img)
        write_preview(folder / f"{comp}.png", img, exposure)
        out[comp] = {"exr": f"{comp}.exr", "png": f"{comp}.png"}
    return out


def _variant(ref_frame, ref_prov) -> str:
    """The Mitsuba variant that rendered the reference (its provenance, else the Frame's device)."""
    if isinstance(ref_prov, dict):
        for k in ("variant", "mitsuba_variant"):
            if ref_prov.get(k):
                return str(ref_prov[k])
    return ref_frame.device or provenance.UNKNOWN


def build_row(job: JobSpec, frame, metrics: dict, *, ref_frame, ref_prov: dict, timing=None) -> dict:
    """One table row: identity, knobs, metrics, per-pass times, reference, versions, devices.

    Columns: ``job_id, scene, renderer, width, height`` (sequence frames add ``sequence, frame,
    scene_key``), ``cfg.<knob>...``, every metric key of
    compare_frames (``total.psnr``, ``indirect.relmse``, ``noise.total.psnr``, ...),
    ``time.<pass>_ms`` and ``time.total_ms`` (milliseconds; with ``timing``, a
    :class:`harness.perf.measure.Measurement`, the median over its timed frames, plus
    ``time.<pass>_iqr_ms``, ``time.total_iqr_ms`` and ``time.repeats``), ``stats.<name>``, ``ref.spp``,
    ``ref.seed``, ``ref.variant``, ``ver.<package>``, ``gl_renderer``, ``mitsuba_variant``,
    ``git_commit``.  The runner appends the ``eq.*`` equal-quality columns.
    """
    from renderers.registry import is_gl

    row = {"job_id": job.job_id, "scene": job.scene, "renderer": job.renderer,
           "width": int(job.size[0]), "height": int(job.size[1])}
    if job.frame is not None:  # a sequence frame: harness.temporal groups rows by sequence and orders by frame
        row.update(sequence=job.sequence, frame=int(job.frame), scene_key=job.scene_key)
    row["preset"] = job.preset
    for k, v in job.knobs.items():
        row[f"cfg.{k}"] = v
    for k, v in metrics.items():
        row[k] = float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v
    if timing is None:
        for p, ms in frame.timings_ms.items():
            row[f"time.{p}_ms"] = float(ms)
        row["time.total_ms"] = float(frame.total_ms)
    else:
        from harness.perf.measure import TOTAL, WALL

        for p, st in timing.passes.items():
            if p == WALL:
                continue
            name = "total" if p == TOTAL else p
            row[f"time.{name}_ms"] = float(st.median)
            row[f"time.{name}_iqr_ms"] = float(st.iqr)
        row["time.repeats"] = int(timing.repeats)
    for k, v in (frame.stats or {}).items():
        if isinstance(v, (int, float, str, bool)):
            row[f"stats.{k}"] = v
    row["ref.spp"] = int(job.reference["spp"])
    row["ref.seed"] = int(job.reference["seed"])
    row["ref.variant"] = job.reference["variant"]
    for k, v in _versions().items():
        row[f"ver.{k}"] = v
    row["gl_renderer"] = frame.device if is_gl(job.renderer) else ""
    row["mitsuba_variant"] = _variant(ref_frame, ref_prov)
    row["git_commit"] = _commit()
    return row


def _without_write_paths(knobs: dict) -> dict:
    """``knobs`` less the write-path ones (``debug_dir``): an extra render must not overwrite the job's views."""
    from harness.confine import WRITE_PATH_KNOBS

    return {k: v for k, v in knobs.items() if k not in WRITE_PATH_KNOBS}


def _add_work_counters(renderer, scene, job: JobSpec, frame) -> None:
    """Render ``job`` once more with ``counters=true`` and copy its ``work.*`` stats into ``frame.stats``."""
    import warnings

    from renderers.gl.counters import CountersUnavailableWarning
    from renderers.registry import is_gl

    if not is_gl(job.renderer) or "counters" not in getattr(renderer.Config, "__dataclass_fields__", {}):
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CountersUnavailableWarning)
        counted = renderer.render(scene, config={**_without_write_paths(job.knobs), "counters": True})
    frame.stats.update({k: v for k, v in counted.stats.items() if k.startswith("work.")})
    if counted.aux.get("counters_error"):
        frame.stats["work.error"] = str(counted.aux["counters_error"])
    if counted.aux.get("counters"):
        frame.aux["counters"] = counted.aux["counters"]


def _json_safe(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _json_safe_tree(v):
    """:func:`_json_safe` applied through dicts and lists (map legends, summaries)."""
    if isinstance(v, dict):
        return {k: _json_safe_tree(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe_tree(x) for x in v]
    return _json_safe(v)


def confined_knobs(job: JobSpec, folder: Path) -> dict:
    """The job's knobs with every write-path knob (``debug_dir``) resolved inside the job's ``folder``.

    Raises :class:`~scenes.errors.ConfigError` if one would leave it (checked again here, symlinks
    resolved, although the run config was checked already).
    """
    from harness.confine import WRITE_PATH_KNOBS, confine

    knobs = dict(job.knobs)
    for k in WRITE_PATH_KNOBS:
        if isinstance(knobs.get(k), str) and knobs[k]:
            knobs[k] = str(confine(knobs[k], folder, source=f"job {job.job_id}", key=k,
                                   base_label=f"the job's folder {folder}"))
    return knobs


def _add_leak_metrics(job: JobSpec, item: WorkItem, scene, renderer, ref_frame, frame, result, maps_dir,
                      knobs: dict) -> None:
    """Leak columns (:mod:`harness.leak_eval`) into ``result``: renders the scene without its occluder too
    (with ``knobs`` less the write-path ones, so its debug views do not overwrite the job's)."""
    from harness.leak_eval import leak_metrics
    from harness.references import get_reference
    from scenes.leak import without_occluder

    bare = without_occluder(scene)
    r = job.reference
    ref_bare, _prov, _hit = get_reference(bare, spp=r["spp"], seed=r["seed"], variant=r["variant"],
                                          cache_dir=item.cache_dir)
    test_bare = renderer.render(bare, config=_without_write_paths(knobs))
    cols, maps = leak_metrics(scene, ref_frame, frame, reference_without=ref_bare, test_without=test_bare,
                              maps_dir=maps_dir, seed=int(r["seed"]))
    result.metrics.update(cols)
    result.maps.update(maps)


def execute_job(item: WorkItem) -> dict:
    """Render the job, write its images and maps, compare with the reference; return its record.

    The record has ``row`` (see :func:`build_row`), ``job`` (the spec), ``timings_ms``,
    ``config`` (knobs the renderer reports having used), ``stats``, ``device``, ``images``,
    ``maps`` (name -> path relative to the job folder, description, summary) and ``params``
    (the comparison's parameters).
    """
    from harness.comparison import compare_frames

    job = item.job
    store = RunStore(Path(item.out_dir), item.run_name)
    folder = store.job_dir(job.job_id)
    folder.mkdir(parents=True, exist_ok=True)
    scene = STATE.scene(job)
    ref_frame, ref_prov = STATE.reference(job, item.cache_dir)
    renderer = STATE.renderer(job.renderer)
    knobs = confined_knobs(job, folder)
    from harness.perf.measure import measure_renderer

    # warm-up frames (shader compilation, allocations) are discarded; the last timed frame is compared
    timing = measure_renderer(lambda: renderer.render(scene, config=dict(knobs)), warmup=item.warmup,
                              repeats=item.repeats, min_repeats=item.repeats, keep_frame=True)
    frame = timing.frame
    if item.counters:
        _add_work_counters(renderer, scene, job, frame)
    images = write_components(folder, frame, scene.exposure)
    maps_dir = folder / "maps" if job.comparison.get("maps", True) else None
    result = compare_frames(ref_frame, frame, exposure=scene.exposure, maps_dir=maps_dir,
                            flip=bool(job.comparison.get("flip", True)))
    if getattr(scene, "leak", None) is not None:  # issue 15: leak scenes also render the scene without its occluder
        _add_leak_metrics(job, item, scene, renderer, ref_frame, frame, result, maps_dir, knobs)
    maps = {}
    for name, info in (result.maps or {}).items():
        rel = None
        if info.path is not None:
            p = Path(info.path)
            try:
                rel = str(p.resolve().relative_to(folder.resolve()))
            except ValueError:
                rel = str(p)
        maps[name] = {"path": rel, "description": info.description,
                      "summary": {k: _json_safe(v) for k, v in (info.summary or {}).items()},
                      "legend": _json_safe_tree(getattr(info, "legend", None))}
    row = build_row(job, frame, result.metrics, ref_frame=ref_frame, ref_prov=ref_prov, timing=timing)
    return {
        "row": {k: _json_safe(v) for k, v in row.items()},
        "job": job.to_dict(),
        "timings_ms": dict(frame.timings_ms),
        "config": dict(frame.config),
        "stats": dict(frame.stats or {}),
        "device": frame.device,
        "images": images,
        "maps": maps,
        "params": _json_safe_tree(dict(result.params or {})),
    }
