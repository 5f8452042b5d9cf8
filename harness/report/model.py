"""Read one run folder (the output of ``lrsm run``) into plain data for the report.

Layout assumed (written by :mod:`harness.batch`, see :mod:`harness.batch.store`)::

    run.json                      ``{"config", "provenance", "scenes", "status", "warnings", "jobs"}``
                                  (any JSON object works: unknown layouts are shown whole)
    results.parquet | results.csv one row per job (``job_id``, ``scene``, ``renderer``, ``cfg.<knob>``,
                                  metric columns ``total.*`` / ``indirect.*`` / ``direct.*``,
                                  noise floors ``noise.<metric>``, ``time.<pass>_ms``, ``eq.*`` ...)
    references/<scene key>/       ``direct|indirect|total`` ``.exr`` + ``.png``, provenance.json,
                                  spp_curve.json (:class:`harness.equal_quality.SppCurve` as a dict)
    jobs/<safe job id>/           component ``.exr`` + ``.png``, ``maps/<name>.png``, job.json
                                  (``{"row": {...}, "maps": {name: {path, description, summary[, legend]}},
                                  "timings_ms": {...}, "config": {...}, "images": {...}, ...}``)

Assumptions shared with ``lrsm run`` (harness/batch/worker.py): component images are
``<component>.png`` / ``.exr`` in the job and reference folders; map paths in job.json are
relative to the job folder; ``summary`` is a dict of numbers; ``status.failed`` lists failed
jobs and ``warnings`` is a list of strings (both shown as notes); ``time.<pass>_ms`` columns
are the per-pass times and ``time.total_ms`` the frame time.

Every piece is optional: what is missing becomes a human-readable entry in
``notes`` (of the run or of the job) instead of an exception, so a partial run
still gets a report.  Only a folder that does not exist at all is an error
(:class:`ReportError`).

The table is read from ``results.parquet`` (exact dtypes), then ``results.csv``,
then rebuilt from the job records if neither exists.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from harness.batch.store import JOB_FILE, read_record
from scenes.errors import LrsmError

__all__ = [
    "ReportError",
    "MapView",
    "JobView",
    "ReferenceView",
    "RunModel",
    "load_run",
    "COMPONENTS",
    "is_number",
    "job_folder_name",
]

#: Image components a renderer writes (see renderers/frame.py).
COMPONENTS = ("direct", "indirect", "total")


class ReportError(LrsmError):
    """The report cannot be written (the run folder does not exist or cannot be written to)."""


def is_number(v) -> bool:
    """True for a finite int/float (bools and NaN excluded)."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def job_folder_name(job_id: str) -> str:
    """The folder name of a job under ``jobs/`` (the batch store's :func:`safe_name`)."""
    try:
        from harness.batch.store import safe_name
    except ImportError:  # the batch layer not installed: job ids are already safe names there
        return str(job_id)
    return safe_name(str(job_id))


@dataclass(frozen=True)
class MapView:
    """One artifact map of a job.

    Attributes
    ----------
    name : str
        E.g. ``"total.signed_error"``.
    src : str or None
        Image path relative to the run folder (POSIX), None when the file is missing.
    description : str
        One-line explanation (from the comparison module).
    summary : str
        Short numeric summary, may be empty.
    legend : dict
        ``cmap`` (matplotlib name), ``vmin``, ``vmax``, ``label`` (see :class:`harness.maps.MapResult`);
        empty when the record has none.
    values : dict
        The summary numbers (str -> float) when the record gives them as a dict.
    """

    name: str
    src: str | None
    description: str
    summary: str
    legend: dict = field(default_factory=dict)
    values: dict = field(default_factory=dict)


@dataclass
class JobView:
    """One job: its table row, images (paths relative to the run folder), maps, timings and notes."""

    job_id: str
    scene: str
    renderer: str
    row: dict
    config: dict
    folder: Path | None
    images: dict = field(default_factory=dict)
    exrs: dict = field(default_factory=dict)
    maps: list = field(default_factory=list)
    timings: dict = field(default_factory=dict)
    record: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)


@dataclass
class ReferenceView:
    """The reference of one scene: component images, provenance, spp curve (None when missing)."""

    key: str
    folder: Path | None
    images: dict = field(default_factory=dict)
    exrs: dict = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)
    spp_curve: dict | None = None
    notes: list = field(default_factory=list)


@dataclass
class RunModel:
    """Everything the report shows about one run."""

    run_dir: Path
    name: str
    run_info: dict
    rows: list
    columns: list
    jobs: list
    references: dict
    notes: list = field(default_factory=list)

    def reference_for(self, job: JobView) -> ReferenceView | None:
        """The reference of ``job``'s scene (looked up by the row's scene key, then by name)."""
        for key in (job.row.get("scene_key"), job.scene):
            if key is None:
                continue
            for k in (str(key), job_folder_name(str(key))):
                if k in self.references:
                    return self.references[k]
        return None


def _rel(run_dir: Path, p: Path) -> str:
    return p.resolve().relative_to(run_dir.resolve()).as_posix()


def _read_json(path: Path, notes: list, what: str):
    if not path.is_file():
        notes.append(f"{what}: {path.name} is missing")
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        notes.append(f"{what}: {path.name} is unreadable ({exc})")
        return None


def _clean(v):
    """pandas/numpy scalars -> plain Python; NaN -> None."""
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        try:
            v = v.item()
        except (ValueError, AttributeError):
            pass
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _read_table(run_dir: Path, notes: list) -> list[dict] | None:
    import pandas as pd

    for name, reader in (("results.parquet", pd.read_parquet), ("results.csv", pd.read_csv)):
        path = run_dir / name
        if not path.is_file():
            continue
        try:
            df = reader(path)
        except Exception as exc:  # pyarrow/pandas raise many types for a torn file
            notes.append(f"{name} is unreadable ({type(exc).__name__}: {exc}); trying the next source")
            continue
        return [{str(k): _clean(v) for k, v in rec.items()} for rec in df.to_dict(orient="records")]
    return None


def _same(a, b) -> bool:
    """Table value ``a`` equals record value ``b`` (CSV round trip: 12 digits, "" read back as empty)."""
    if a in (None, "") or b in (None, ""):
        return a in (None, "") and b in (None, "")
    if is_number(a) and is_number(b):
        return math.isclose(float(a), float(b), rel_tol=1e-6, abs_tol=1e-12)
    return str(a) == str(b)


def _check_table(run_dir: Path, rows: list[dict], info: dict, notes: list) -> list[dict]:
    """The table's rows, with every row that is torn or disagrees with its job record replaced by the
    record's row (``eq.*`` columns, recomputed when the table is written, are not compared), and the
    finished jobs of ``run.json``'s job list that the table lacks appended from their records.
    Rows without a record are kept as they are."""
    jobs_dir = run_dir / "jobs"
    if not jobs_dir.is_dir():
        return rows

    def record(job_id):
        if not isinstance(job_id, str) or not job_id:
            return None
        rec = read_record(jobs_dir / job_folder_name(job_id) / JOB_FILE)
        return {k: _clean(v) for k, v in rec["row"].items()} if rec is not None else None

    listed = info.get("jobs") if isinstance(info.get("jobs"), list) else []
    out, fixed, seen = [], 0, set()
    for row in rows:
        if listed and row.get("job_id") not in listed:  # a torn id, or a row run.json does not know
            fixed += 1
            continue
        rec = record(row.get("job_id"))
        seen.add(row.get("job_id"))
        if rec is not None and any(not k.startswith("eq.") and not _same(row.get(k), v) for k, v in rec.items()):
            fixed += 1
            row = {**rec, **{k: v for k, v in row.items() if k.startswith("eq.") and v is not None}}
        out.append(row)
    added = 0
    for job_id in listed:
        if job_id not in seen:
            rec = record(job_id)
            if rec is not None:
                out.append(rec)
                added += 1
    if fixed or added:
        notes.append(f"the results table disagreed with the job records ({fixed} torn or changed row(s), "
                     f"{added} missing); the table shown was rebuilt from the records (rerun `lrsm run` to "
                     "rewrite results.csv/.parquet)")
    return out


def _find_image(folder: Path, stem: str, ext: str) -> Path | None:
    p = folder / f"{stem}{ext}"
    return p if p.is_file() else None


def _load_maps(run_dir: Path, folder: Path, record: dict, notes: list) -> list[MapView]:
    """Maps listed in the job record (name -> {path, description, summary}), plus any other PNG in maps/."""
    out: list[MapView] = []
    seen: set[str] = set()
    listed = record.get("maps") or {}
    if isinstance(listed, list):  # tolerate a list of {"name": ...} entries
        listed = {str(m.get("name", i)): m for i, m in enumerate(listed) if isinstance(m, dict)}
    if not isinstance(listed, dict):
        listed = {}
    for name, info in listed.items():
        info = info if isinstance(info, dict) else {"path": info}
        raw = info.get("path") or f"maps/{name}.png"
        path = Path(raw)
        if not path.is_absolute():
            path = folder / path
        if not path.is_file():
            alt = folder / "maps" / f"{name}.png"
            path = alt if alt.is_file() else None
        src = None
        if path is not None:
            try:
                src = _rel(run_dir, path)
            except ValueError:
                notes.append(f"map {name}: {raw} lies outside the run folder; not shown")
        if src is None and path is None:
            notes.append(f"map {name}: image {raw} is missing")
        summ = info.get("summary", "")
        values = {str(k): v for k, v in summ.items() if is_number(v)} if isinstance(summ, dict) else {}
        if isinstance(summ, dict):
            summ = ", ".join(f"{k} {_fmt_num(v)}" for k, v in summ.items())
        legend = info.get("legend") if isinstance(info.get("legend"), dict) else {}
        out.append(MapView(str(name), src, str(info.get("description", "") or ""), str(summ or ""), legend, values))
        seen.add(str(name))
    maps_dir = folder / "maps"
    if maps_dir.is_dir():
        for p in sorted(maps_dir.glob("*.png")):
            if p.stem not in seen and not p.name.startswith("."):  # never a writer's in-flight temp file
                out.append(MapView(p.stem, _rel(run_dir, p), "", ""))
    out.sort(key=_map_order)
    if not out:
        notes.append("no artifact maps were written for this job")
    return out


#: Display order of maps: component, then kind (unknown kinds last, by name).
_MAP_COMPONENTS = ("total", "indirect", "direct")
_MAP_KINDS = ("signed_error", "ssim", "flip", "de2000", "stripes", "region_leak", "leak")


def _map_order(m: MapView):
    comp, _, kind = m.name.partition(".")
    return (_MAP_COMPONENTS.index(comp) if comp in _MAP_COMPONENTS else len(_MAP_COMPONENTS),
            _MAP_KINDS.index(kind) if kind in _MAP_KINDS else len(_MAP_KINDS), m.name)


def _fmt_num(v) -> str:
    return f"{v:.4g}" if is_number(v) else str(v)


def _timings(row: dict, record: dict) -> dict:
    """Per-pass times (ms) from the row's ``time.<pass>_ms`` columns (``time.total_ms`` excluded)."""
    out = {}
    for k, v in row.items():
        if (k.startswith("time.") and k.endswith("_ms") and not k.endswith("_iqr_ms") and k != "time.total_ms"
                and is_number(v)):
            out[k[len("time."):-len("_ms")]] = float(v)
    rec_t = record.get("timings_ms") if isinstance(record.get("timings_ms"), dict) else record.get("timings")
    if not out and isinstance(rec_t, dict):
        for k, v in rec_t.items():
            if k != "total" and is_number(v):
                out[str(k).removesuffix("_ms")] = float(v)
    return out


def _load_job(run_dir: Path, row: dict) -> JobView:
    job_id = str(row.get("job_id", "") or "")
    notes: list[str] = []
    folder = run_dir / "jobs" / job_folder_name(job_id) if job_id else None
    record: dict = {}
    if folder is None or not folder.is_dir():
        notes.append("the job folder is missing: no images, maps or details")
        folder = None
    else:
        rec = _read_json(folder / "job.json", notes, "job record")
        record = rec if isinstance(rec, dict) else {}
    # a table of several renderers has every renderer's cfg columns: None means "not this renderer's knob"
    config = {k[len("cfg."):]: v for k, v in row.items() if k.startswith("cfg.") and v is not None}
    if not config and isinstance(record.get("config"), dict):
        config = dict(record["config"])
    job = JobView(job_id=job_id, scene=str(row.get("scene", "")), renderer=str(row.get("renderer", "")),
                  row=row, config=config, folder=folder, record=record, notes=notes)
    if folder is not None:
        missing = _load_component_images(run_dir, folder, job.images, job.exrs)
        if missing:
            notes.append("missing component images: " + ", ".join(missing))
        job.maps = _load_maps(run_dir, folder, record, notes)
    job.timings = _timings(row, record)
    return job


def _load_component_images(run_dir: Path, folder: Path, images: dict, exrs: dict) -> list[str]:
    """Fill ``images`` (PNG paths relative to ``run_dir``) and ``exrs`` per component; return the missing ones."""
    for comp in COMPONENTS:
        png = _find_image(folder, comp, ".png")
        images[comp] = _rel(run_dir, png) if png else None
        exrs[comp] = _find_image(folder, comp, ".exr")
    return [c for c in COMPONENTS if images[c] is None]


def _load_reference(run_dir: Path, folder: Path) -> ReferenceView:
    ref = ReferenceView(key=folder.name, folder=folder)
    missing = _load_component_images(run_dir, folder, ref.images, ref.exrs)
    if missing:
        ref.notes.append("missing reference images: " + ", ".join(missing))
    prov = _read_json(folder / "provenance.json", ref.notes, "reference provenance")
    ref.provenance = prov if isinstance(prov, dict) else {}
    curve_path = folder / "spp_curve.json"
    if curve_path.is_file():
        curve = _read_json(curve_path, ref.notes, "spp curve")
        if isinstance(curve, dict) and isinstance(curve.get("spp"), list) and isinstance(curve.get("error"), list):
            ref.spp_curve = curve
        elif curve is not None:
            ref.notes.append("spp_curve.json has no 'spp' and 'error' lists; curve not plotted")
    else:
        ref.notes.append("no spp_curve.json (equal-quality curve not measured)")
    return ref


def _run_notes(info: dict) -> list[str]:
    """Warnings, failed jobs and an unfinished state recorded by ``lrsm run`` in run.json."""
    out = [f"run warning: {w}" for w in info.get("warnings") or [] if w]
    status = info.get("status") if isinstance(info.get("status"), dict) else {}
    failed = status.get("failed") or []
    if failed:
        def one(f):
            if isinstance(f, dict):
                return f"{f.get('job_id', '?')}: {f.get('error', f.get('message', ''))}".rstrip(": ")
            return str(f)
        out.append(f"{len(failed)} job(s) failed: " + "; ".join(one(f) for f in failed))
    state = status.get("state")
    if state and state != "finished":
        out.append(f"the run's state is '{state}': results may be incomplete")
    return out


def load_run(run_dir: Path | str) -> RunModel:
    """Read ``run_dir`` into a :class:`RunModel`.

    Parameters
    ----------
    run_dir : path
        A run folder written by ``lrsm run`` (``reports/<run-name>/``).

    Raises
    ------
    ReportError
        If ``run_dir`` is not an existing folder.  Everything else that is
        missing or unreadable becomes a note.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ReportError(f"{run_dir}: run folder not found (fix: pass the folder `lrsm run` wrote, "
                          f"e.g. reports/<run-name>)")
    notes: list[str] = []
    info = _read_json(run_dir / "run.json", notes, "run")
    info = info if isinstance(info, dict) else {}
    notes.extend(_run_notes(info))
    rows = _read_table(run_dir, notes)
    if rows is not None:
        rows = _check_table(run_dir, rows, info, notes)
    if rows is None:
        rows = []
        jobs_dir = run_dir / "jobs"
        for jf in sorted(jobs_dir.glob("*/job.json")) if jobs_dir.is_dir() else []:
            rec = _read_json(jf, notes, f"job {jf.parent.name}")
            if isinstance(rec, dict) and isinstance(rec.get("row"), dict):
                rows.append({k: _clean(v) for k, v in rec["row"].items()})
        notes.append("no results.parquet or results.csv; the table was rebuilt from "
                     f"{len(rows)} job record(s)")
    if not rows:
        notes.append("the run has no finished jobs")
    columns: list[str] = []
    for r in rows:
        for k in r:
            if k not in columns:
                columns.append(k)
    jobs = [_load_job(run_dir, r) for r in rows]
    refs = {}
    refs_dir = run_dir / "references"
    if refs_dir.is_dir():
        for d in sorted(p for p in refs_dir.iterdir() if p.is_dir()):
            refs[d.name] = _load_reference(run_dir, d)
    name = str(info.get("name") or (info.get("config") or {}).get("name") or run_dir.name) \
        if isinstance(info.get("config", {}), dict) else run_dir.name
    return RunModel(run_dir=run_dir, name=name, run_info=info, rows=rows, columns=columns, jobs=jobs,
                    references=refs, notes=notes)
