"""The on-disk layout of one batch run and its resumable, atomic result store.

Layout under ``<out>/<run-name>/``::

    run.json                     validated config + provenance
    results.csv, results.parquet the table, rebuilt from the job files
    references/<scene>/          reference EXR + PNG per component, provenance.json, spp_curve.json
    jobs/<job_id>/               component EXR + PNG, maps/, job.json (the row + details)

Why one JSON file per finished job rather than an append-only JSONL log:

* ``jobs/<id>/job.json`` is written with :func:`harness.atomic.write_json`
  (temp file, fsync, rename) as the *last* step of a job, so it either exists
  complete or not at all: a SIGKILL at any instant leaves no torn record and
  needs no tolerant reader, and "is this job finished?" is one ``is_file``;
* workers of a process pool or a Dask cluster can finish jobs concurrently
  without sharing (and locking) one log file;
* a job's images and maps live beside its record, so a half-finished job
  (images written, no ``job.json``) is simply recomputed on the next run.

The results table is derived data: it is rebuilt from the job files at the
end of every run (and can be rebuilt at any time with :meth:`RunStore.rows`).

Every path component that comes from a configuration (run name, scene name)
goes through :func:`safe_name`, and every path is checked to stay inside the
run folder (:meth:`RunStore.inside`).
"""
from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

from harness.atomic import write_json
from scenes.errors import LrsmError

__all__ = ["safe_name", "RunStore", "StoreError", "JOB_FILE", "MAX_NAME_LENGTH", "read_record"]

#: The completion marker and record of a finished job.
JOB_FILE = "job.json"
#: Longest sanitised name (well under the 255-byte file-name limit of ext4, leaving room for suffixes).
MAX_NAME_LENGTH = 80
_SUFFIX_LENGTH = 9  # "-" + 8 hex digits of sha256
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def read_record(path: Path) -> dict | None:
    """A job record (``job.json``) if it exists and is readable: a JSON object with a ``row`` table, else None.

    A record that cannot be read (missing, truncated by hand or by a broken disk, not JSON, no ``row``)
    counts as not finished: the job is recomputed and its record rewritten.
    """
    try:
        rec = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return rec if isinstance(rec, dict) and isinstance(rec.get("row"), dict) else None


class StoreError(LrsmError):
    """A run folder is unusable (a path escapes it, or a record is unreadable)."""


def safe_name(text: str, *, fallback: str = "unnamed") -> str:
    """A file-system-safe, non-escaping single path component for ``text``.

    Characters outside ``[A-Za-z0-9._-]`` become ``_``, runs of dots become
    one dot, and ``.``, ``_``, ``-`` are stripped from both ends (no ``..``, no
    hidden files, no option-like names); the result is at most
    :data:`MAX_NAME_LENGTH` characters.  When anything was changed, a short
    hash of the original is appended so that two different names never map to
    the same folder (``a/b`` vs ``a_b``).  Idempotent: a safe name is kept as is.

    Parameters
    ----------
    text : str
        Any name taken from a configuration file or the command line.
    fallback : str, keyword-only
        Used when nothing printable is left (e.g. ``"../"``).
    """
    raw = str(text)
    s = _UNSAFE.sub("_", raw)
    s = re.sub(r"\.{2,}", ".", s).strip("._-")
    if not raw:
        return fallback
    changed = s != raw or len(s) > MAX_NAME_LENGTH
    if changed:
        s = s[:MAX_NAME_LENGTH - _SUFFIX_LENGTH].rstrip("._-") or fallback
        s = f"{s}-{hashlib.sha256(raw.encode('utf-8', 'surrogatepass')).hexdigest()[:_SUFFIX_LENGTH - 1]}"
    return s


class RunStore:
    """Paths and records of one run folder ``<out>/<safe run name>/``.

    Parameters
    ----------
    out_dir : Path
        The output root (``--out``, default ``reports/``).
    run_name : str
        The run's name; sanitised with :func:`safe_name`.
    """

    def __init__(self, out_dir: Path, run_name: str):
        self.out_dir = Path(out_dir).resolve()
        self.name = safe_name(run_name, fallback="run")
        self.root = self.inside(self.out_dir / self.name, base=self.out_dir)

    # -- paths ---------------------------------------------------------------------------------
    def inside(self, path: Path, *, base: Path | None = None) -> Path:
        """Return ``path`` resolved, raising :class:`StoreError` if it is not under ``base`` (the run root)."""
        base = (base or self.root).resolve()
        p = Path(path).resolve()
        if p != base and base not in p.parents:
            raise StoreError(f"refusing to write {p}: outside the run folder {base}")
        return p

    @property
    def run_json(self) -> Path:
        return self.root / "run.json"

    @property
    def results_csv(self) -> Path:
        return self.root / "results.csv"

    @property
    def results_parquet(self) -> Path:
        return self.root / "results.parquet"

    def reference_dir(self, scene_key: str) -> Path:
        return self.inside(self.root / "references" / safe_name(scene_key))

    def job_dir(self, job_id: str) -> Path:
        return self.inside(self.root / "jobs" / safe_name(job_id))

    def job_file(self, job_id: str) -> Path:
        return self.job_dir(job_id) / JOB_FILE

    # -- records -------------------------------------------------------------------------------
    def is_done(self, job_id: str) -> bool:
        """True when the job's record exists and is readable (it is written atomically, last; :func:`read_record`)."""
        return read_record(self.job_file(job_id)) is not None

    def write_job(self, job_id: str, record: dict) -> Path:
        """Atomically write the job's record; this marks the job finished.

        ``record["row"]`` is the table row; its column order is kept in ``record["columns"]``.
        """
        path = self.job_file(job_id)
        write_json(path, {**record, "columns": list(record["row"])})
        return path

    def read_job(self, job_id: str) -> dict:
        """The record of a finished job; :class:`StoreError` if it is unreadable."""
        path = self.job_file(job_id)
        try:
            rec = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise StoreError(f"{path}: cannot read job record ({exc}); rerun `lrsm run` to recompute it") from exc
        if not isinstance(rec, dict) or not isinstance(rec.get("row"), dict):
            raise StoreError(f"{path}: job record has no 'row' table; rerun `lrsm run` to recompute it")
        return rec

    def rows(self, job_ids) -> list[dict]:
        """The table rows of the finished jobs among ``job_ids``, in that order."""
        out = []
        for j in job_ids:
            rec = read_record(self.job_file(j))  # read once: is_done + read_job parsed the file twice
            if rec is not None:
                row = rec["row"]
                order = [c for c in rec.get("columns", []) if c in row]  # JSON files are key-sorted
                out.append({**{c: row[c] for c in order}, **row})
        return out
