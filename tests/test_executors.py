"""Executors of ``lrsm run``: task-graph semantics, and the same table from in-process, pool and Dask runs.

A tiny grid (Cornell at 32x32, direct-only with a 5-value sweep = 6 jobs, reference 8 spp,
curve cap 2 spp, FLIP off) run in-process, on a Dask ``LocalCluster`` of 2 worker
processes on 127.0.0.1, on Dask with one worker SIGKILLed in the middle of the run, and on
a process pool with one worker SIGKILLed.  Each run renders its own reference (own cache).
"""
from __future__ import annotations

import json
import math
import operator
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from harness.batch import BatchError, load_run_config, run_batch
from harness.batch.executors import (DependencyError, Task, WorkerLostError, asset_dirs, check_graph, create_executor,
                                     set_asset_dirs)
from harness.batch.store import JOB_FILE
from harness.imageio import read_exr
from renderers.gl.context import GLContext
from scenes.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
#: Columns that depend on wall-clock time or on when/where the run happened: not compared between runs.
PROVENANCE = ("eq.seconds", "eq.speedup", "eq.speedup_bound", "git_commit")
#: Seconds the kill callbacks wait for a worker to be busy with a job before giving up.
BUSY_WAIT_S = 60
N_JOBS = 6

TINY = """
name = "tiny"
size = [32, 32]
[reference]
spp = 8
seed = 3
cache_dir = "{cache}"
[equal_quality]
max_spp = 2
seed = 50
[comparison]
flip = false
[[scenes]]
name = "cornell"
[renderers.direct]
[[renderers.direct.sweep]]
shadow_map_size = [64, 128, 256, 512, 1024]
"""


def tiny_config(folder: Path):
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / "run.toml"
    p.write_text(TINY.format(cache=(folder / "cache").as_posix()))
    return load_run_config(p)


def comparable(df: pd.DataFrame) -> pd.DataFrame:
    drop = [c for c in df.columns if c.startswith("time.") or c in PROVENANCE]
    return df.drop(columns=drop).sort_values("job_id").reset_index(drop=True)


def assert_same_results(run_dir: Path, base_dir: Path) -> None:
    """Same table (exactly, timing/provenance columns aside) and bit-identical GL and reference images."""
    got = pd.read_parquet(run_dir / "results.parquet")
    want = pd.read_parquet(base_dir / "results.parquet")
    assert len(got) == N_JOBS
    pd.testing.assert_frame_equal(comparable(got), comparable(want), check_exact=True)
    for job_id in want["job_id"]:
        for comp in ("direct", "indirect", "total"):
            a = read_exr(run_dir / "jobs" / job_id / f"{comp}.exr")
            b = read_exr(base_dir / "jobs" / job_id / f"{comp}.exr")
            assert np.array_equal(a, b), (job_id, comp)
    for comp in ("direct", "indirect", "total"):  # same seed: Mitsuba renders the same reference
        a = read_exr(run_dir / "references" / "cornell" / f"{comp}.exr")
        b = read_exr(base_dir / "references" / "cornell" / f"{comp}.exr")
        assert a.mean() > 0 and np.array_equal(a, b), comp


@pytest.fixture(scope="module")
def inprocess_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("inprocess")
    result = run_batch(tiny_config(folder), out_dir=folder / "out")
    assert len(result.computed) == N_JOBS and not result.failed
    return result.run_dir


# -- graph semantics (no rendering) --------------------------------------------------------------

GRAPH = [Task("a", math.sqrt, 4.0), Task("b", math.sqrt, -1.0), Task("c", math.sqrt, 9.0, deps=("b",)),
         Task("d", math.sqrt, 16.0, deps=("a",)), Task("e", math.sqrt, 25.0, deps=("c",))]


#: An ``--assets`` folder set in the parent (need not exist): worker processes must search it too.
PROBE_ASSETS = "/nonexistent/lrsm-assets-probe"


@pytest.fixture
def probe_assets():
    saved = asset_dirs()
    set_asset_dirs([PROBE_ASSETS])
    yield
    set_asset_dirs(saved)


@pytest.mark.parametrize("name", ["inprocess", "pool", "dask"])
def test_tasks_wait_for_prerequisites_and_failures_propagate(name, probe_assets, request):
    if name == "dask":  # the module's LocalCluster (started with the probe --assets folder)
        ex = request.getfixturevalue("dask_executor")
    else:
        ex = create_executor(name, **({"workers": 2} if name == "pool" else {}))
    with ex:
        out = {t.key: o for t, o in ex.run([*GRAPH, Task("assets", operator.call, asset_dirs)])}
    assert out.pop("assets") == [PROBE_ASSETS]  # --assets reaches the worker processes
    assert sorted(out) == ["a", "b", "c", "d", "e"]  # every task yielded exactly once
    assert out["a"] == 2.0 and out["d"] == 4.0
    assert isinstance(out["b"], ValueError)
    assert isinstance(out["c"], DependencyError) and out["c"].dep == "b"
    assert isinstance(out["e"], DependencyError) and out["e"].dep == "c"  # transitively
    assert "prerequisite 'b' failed" in str(out["c"])


def test_graph_must_be_in_dependency_order():
    with pytest.raises(ValueError, match="not earlier"):
        check_graph([Task("x", abs, 1, deps=("y",)), Task("y", abs, 2)])
    with pytest.raises(ValueError, match="duplicate"):
        check_graph([Task("x", abs, 1), Task("x", abs, 2)])


def test_executor_options_are_checked():
    with pytest.raises(ConfigError, match="--workers does not apply to the 'inprocess'"):
        create_executor("inprocess", workers=2)
    with pytest.raises(ConfigError, match="unknown executor 'dsak'.*dask"):
        create_executor("dsak")
    with pytest.raises(ConfigError, match="expected 1..256 worker processes"):
        create_executor("pool", workers=0)
    with pytest.raises(ConfigError, match="local cluster only"):
        create_executor("dask", scheduler="tcp://127.0.0.1:1", workers=2)
    with pytest.raises(ConfigError, match="--scheduler does not apply to the 'pool'"):
        create_executor("pool", scheduler="tcp://127.0.0.1:1")


def test_default_executor_does_not_import_dask():
    code = ("import sys\nfrom harness.batch import create_executor, run_batch\n"
            "from harness.commands import run\n"
            "assert list(create_executor().map_unordered(abs, [-2])) == [(-2, 2)]\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed'))\n"
            "assert not bad, bad\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]


# -- real runs -----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def dask_executor():
    """One LocalCluster of 2 workers for the Dask tests (run_batch's close is deferred to the end)."""
    saved = asset_dirs()
    set_asset_dirs([PROBE_ASSETS])
    try:
        ex = create_executor("dask", workers=2)
    finally:
        set_asset_dirs(saved)
    close = ex.close
    ex.close = lambda: None
    yield ex
    close()
    assert ex.client is None


def _gl_context_ids(ex) -> dict[str, int | None]:
    """``{worker address: id of its GL context}`` (None: none created yet)."""
    return ex.client.run(lambda: None if GLContext._shared is None else id(GLContext._shared))


def test_dask_local_cluster_gives_the_in_process_table(tmp_path, inprocess_run, dask_executor):
    ex = dask_executor
    assert ex.address.startswith("tcp://127.0.0.1:")
    assert all(addr.startswith("tcp://127.0.0.1:") for addr in ex.worker_pids())
    assert set(ex.client.nthreads().values()) == {1}
    assert list(ex.client.run(asset_dirs).values()) == [[PROBE_ASSETS]] * 2  # the client's --assets
    events = []
    result = run_batch(tiny_config(tmp_path), out_dir=tmp_path / "out", executor=ex,
                       progress=lambda e, i: events.append(e))
    assert len(result.computed) == N_JOBS and not result.failed
    assert all(v is not None for v in _gl_context_ids(ex).values())  # each worker made its own, lazily
    assert events.count("reference") == 1 and events.count("curve") == 1 and events.count("job_done") == N_JOBS
    assert events.index("reference") < events.index("job_done")
    assert_same_results(result.run_dir, inprocess_run)
    prov = json.loads((result.run_dir / "references" / "cornell" / "provenance.json").read_text())
    assert prov["cache_hit"] is False  # rendered once, by a worker, into this run's own cache


def _busy_worker(ex, *, prefix: str) -> str:
    """Address of a worker that has a job task (key starting with ``prefix``) assigned."""
    deadline = time.monotonic() + BUSY_WAIT_S
    while time.monotonic() < deadline:
        for addr, keys in ex.client.processing().items():
            if any(str(k).startswith(prefix) for k in keys):
                return addr
        time.sleep(0.02)
    raise AssertionError("no worker was busy with a job")


def test_dask_run_survives_a_killed_worker_and_rerun_redoes_nothing(tmp_path, inprocess_run, dask_executor):
    ex = dask_executor
    killed = {}
    contexts = _gl_context_ids(ex)

    def progress(event, info):
        if event == "job_done" and not killed:
            addr = _busy_worker(ex, prefix="lrsm-job-")
            pid = ex.worker_pids()[addr]
            os.kill(pid, signal.SIGKILL)  # a real kill, in the middle of the run
            killed.update(addr=addr, pid=pid, done=len(list(run_dir.glob(f"jobs/*/{JOB_FILE}"))))

    cfg = tiny_config(tmp_path)
    run_dir = tmp_path / "out" / "tiny"
    result = run_batch(cfg, out_dir=tmp_path / "out", executor=ex, progress=progress)
    assert killed and killed["done"] < N_JOBS
    ex.client.wait_for_workers(2, timeout=60)
    assert killed["pid"] not in ex.worker_pids().values()  # the nanny started a fresh worker process
    assert list(ex.client.run(asset_dirs).values()) == [[PROBE_ASSETS]] * 2  # the plugin set up the new one too
    # GL contexts are reused across runs (the earlier test's run made them; run alone, nothing to compare)
    survivors = {a: c for a, c in _gl_context_ids(ex).items() if contexts.get(a) and a != killed["addr"]}
    assert all(contexts[a] == c for a, c in survivors.items())
    assert len(result.computed) == N_JOBS and not result.failed  # Dask ran the lost task again
    assert_same_results(result.run_dir, inprocess_run)

    mtimes = {p: p.stat().st_mtime_ns for p in run_dir.glob(f"jobs/*/{JOB_FILE}")}
    assert len(mtimes) == N_JOBS
    again = run_batch(cfg, out_dir=tmp_path / "out")
    assert again.computed == [] and len(again.skipped) == N_JOBS
    assert {p: p.stat().st_mtime_ns for p in mtimes} == mtimes


def test_pool_run_with_a_killed_worker_stops_clearly_and_rerun_completes(tmp_path, inprocess_run):
    ex = create_executor("pool", workers=2)
    killed = []

    def progress(event, info):
        if event == "job_done" and not killed:
            pid = next(iter(ex._pool._processes))
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    cfg = tiny_config(tmp_path)
    with pytest.raises(BatchError) as err:
        run_batch(cfg, out_dir=tmp_path / "out", executor=ex, progress=progress)
    first = err.value.result
    assert killed and first.failed and len(first.computed) + len(first.failed) == N_JOBS
    record = json.loads((first.run_dir / "jobs" / first.failed[0] / "error.json").read_text())
    assert record["error"].startswith(WorkerLostError.__name__) and "rerun the same command" in record["error"]

    mtimes = {j: (first.run_dir / "jobs" / j / JOB_FILE).stat().st_mtime_ns for j in first.computed}
    again = run_batch(cfg, out_dir=tmp_path / "out")
    assert sorted(again.computed) == sorted(first.failed) and sorted(again.skipped) == sorted(first.computed)
    assert {j: (first.run_dir / "jobs" / j / JOB_FILE).stat().st_mtime_ns for j in first.computed} == mtimes
    assert_same_results(again.run_dir, inprocess_run)


def test_cli_executor_options(tmp_path, capsys):
    from harness.cli import main as cli_main

    tiny_config(tmp_path)
    cfg, out = str(tmp_path / "run.toml"), str(tmp_path / "out")
    assert cli_main(["run", cfg, "--out", out, "--workers", "2", "--no-progress"]) == 2
    assert "--workers does not apply to the 'inprocess' executor" in capsys.readouterr().err
    assert cli_main(["run", cfg, "--out", out, "--executor", "pool", "--scheduler", "tcp://127.0.0.1:1",
                     "--no-progress"]) == 2
    assert "--scheduler does not apply to the 'pool' executor" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:
        cli_main(["run", cfg, "--executor", "threads"])
    assert exit_.value.code == 2 and "invalid choice: 'threads'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()  # refused before anything ran
