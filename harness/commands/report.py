"""``lrsm report RUN_DIR``: (re)write the HTML quality report of a run folder."""
from __future__ import annotations

from pathlib import Path

__all__ = ["add_parser", "run"]


def add_parser(sub):
    p = sub.add_parser(
        "report", help="write the HTML report of a run folder",
        description="Write RUN_DIR/index.html (overview table, paper claims, plots, provenance) and one page "
        "per job under RUN_DIR/report/. The report opens from the file system, with no server or network. "
        "RUN_DIR must be a run folder (it holds run.json); only files an earlier report listed in "
        "report/manifest.json are ever removed. When results.csv/.parquet are torn or disagree with the job "
        "records, the table is rebuilt from the records.")
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a folder written by `lrsm run`, e.g. reports/default")
    return p


def run(args) -> int:
    from harness.batch.lock import run_lock
    from harness.report import write_report
    from scenes.errors import ConfigError

    run_dir: Path = args.run_dir
    if run_dir.exists() and not run_dir.is_dir():
        raise ConfigError(str(run_dir), None, "is a file, not a run folder",
                          "pass the folder `lrsm run` wrote (it holds run.json), e.g. reports/<run-name>, "
                          "not the run config")
    if not run_dir.is_dir():
        raise ConfigError(str(run_dir), None, "run folder not found",
                          "pass the folder `lrsm run` wrote, e.g. reports/<run-name>")
    if not (run_dir / "run.json").is_file():
        raise ConfigError(str(run_dir), None, "not a run folder (no run.json); nothing was written",
                          "pass the folder `lrsm run` wrote, e.g. reports/<run-name>")
    with run_lock(run_dir, what="lrsm report"):  # never beside a running `lrsm run` of the same folder
        index = write_report(run_dir)
    print(f"lrsm report: wrote {index}")
    return 0
