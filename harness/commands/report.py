"""``lrsm report RUN_DIR``: (re)write the HTML quality report of a run folder."""
from __future__ import annotations

from pathlib import Path

__all__ = ["add_parser", "run"]


def add_parser(sub):
    p = sub.add_parser(
        "report", help="write the HTML report of a run folder",
        description="Write RUN_DIR/index.html (overview table, paper claims, plots, provenance) and one page "
        "per job under RUN_DIR/report/. The report opens from the file system, with no server or network.")
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a folder written by `lrsm run`, e.g. reports/default")
    return p


def run(args) -> int:
    from harness.report import write_report

    index = write_report(args.run_dir)
    print(f"lrsm report: wrote {index}")
    return 0
