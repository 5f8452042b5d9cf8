"""The self-contained HTML quality report of one run folder (``lrsm report RUN_DIR``).

``write_report(run_dir)`` reads the folder ``lrsm run`` wrote (layout in
:mod:`harness.report.model`), writes ``RUN_DIR/index.html`` (overview, paper
claims, plots, provenance) and one page per job under ``RUN_DIR/report/``,
and returns the path of ``index.html``.  The pages open from the file system
with no server and no network: CSS and JS are inlined, images are relative
files inside the run folder.  Missing pieces become visible notes.
"""
from __future__ import annotations

from pathlib import Path

from .model import ReportError, load_run
from .pages import REPORT_DIR, write_pages

__all__ = ["write_report", "ReportError", "REPORT_DIR"]


def write_report(run_dir: Path | str) -> Path:
    """Write the HTML report of ``run_dir``; returns ``run_dir/index.html``.

    Parameters
    ----------
    run_dir : path
        A run folder written by ``lrsm run`` (``reports/<run-name>/``).

    Raises
    ------
    ReportError
        If ``run_dir`` does not exist or the report cannot be written there.
    """
    model = load_run(run_dir)
    try:
        return write_pages(model)
    except PermissionError as exc:
        raise ReportError(f"{run_dir}: cannot write the report ({exc}) (fix: make the run folder "
                          f"writable or copy it somewhere writable)") from exc
