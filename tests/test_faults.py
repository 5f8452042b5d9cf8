"""Fault handling instruments of issue 18, each checked against a case with a known outcome:
temp-file names and their cleanup, the disk-error conversion, the two-phase table write, the
run-folder lock, confinement of write paths and assets, and unreadable job records."""
from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pandas as pd
import pytest

from harness.atomic import atomic_path, disk_error, is_temp_name, remove_stale_temps, write_text
from scenes.errors import ConfigError, DiskError, SceneError

ROOT = Path(__file__).resolve().parent.parent


def test_atomic_temp_names_carry_the_pid_and_match_the_cleanup_pattern(tmp_path):
    with atomic_path(tmp_path / "results.csv") as tmp:
        assert is_temp_name(tmp.name) and f".{os.getpid()}." in tmp.name and tmp.name.endswith(".csv")
        tmp.write_text("a")
    assert (tmp_path / "results.csv").read_text() == "a"
    assert [p.name for p in tmp_path.iterdir()] == ["results.csv"]
    for name in ("results.csv", ".results.csv", ".results.csv.abc.html", ".notes.html"):
        assert not is_temp_name(name)


def test_cleanup_removes_only_dead_writers_temp_files(tmp_path):
    dead = subprocess.Popen(["true"])
    dead.wait()
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (tmp_path / "sub").mkdir()
        f_dead = tmp_path / "sub" / f".page.html.{dead.pid}.k2j3h.tmp.html"
        f_live = tmp_path / "sub" / f".page.html.{live.pid}.k2j3h.tmp.html"
        f_own = tmp_path / f".run.json.{os.getpid()}.x9.tmp.json"
        f_user = tmp_path / ".page.html"
        for f in (f_dead, f_live, f_own, f_user):
            f.write_text("x")
        assert remove_stale_temps(tmp_path) == [f_dead]
        assert f_live.exists() and f_own.exists() and f_user.exists() and not f_dead.exists()
    finally:
        live.kill()
        live.wait()


@pytest.mark.parametrize("code, fragment", [(errno.ENOSPC, "no space left"), (errno.EROFS, "read-only"),
                                            (errno.EACCES, "permission denied")])
def test_disk_errors_name_the_destination_and_keep_the_old_file(tmp_path, code, fragment):
    target = tmp_path / "t.txt"
    target.write_text("old")
    with pytest.raises(DiskError) as info:
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise OSError(code, os.strerror(code), str(tmp))
    assert str(target) in str(info.value) and fragment in str(info.value) and "fix:" in str(info.value)
    assert info.value.exit_code == 3
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["t.txt"]
    assert disk_error(ValueError("x"), target) is None and disk_error(OSError(errno.ENOENT, "x"), target) is None


def test_table_write_is_two_phase(tmp_path, monkeypatch):
    from harness.batch.runner import write_table
    from harness.batch.store import RunStore

    store = RunStore(tmp_path, "r")
    store.root.mkdir(parents=True)
    old = pd.DataFrame({"job_id": ["a"], "v": [1.0]})
    write_table(old, store)
    csv0, pq0 = store.results_csv.read_bytes(), store.results_parquet.read_bytes()

    def full(self, *a, **kw):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_parquet", full)
    with pytest.raises(DiskError, match="results.parquet"):
        write_table(pd.DataFrame({"job_id": ["a", "b"], "v": [1.0, 2.0]}), store)
    # the CSV was written first, but neither table was replaced: the pair still agrees
    assert store.results_csv.read_bytes() == csv0 and store.results_parquet.read_bytes() == pq0
    assert sorted(p.name for p in store.root.iterdir()) == ["results.csv", "results.parquet"]


def test_unreadable_job_records_count_as_unfinished(tmp_path):
    from harness.batch.store import RunStore, StoreError

    store = RunStore(tmp_path, "r")
    good = {"row": {"job_id": "a", "x": 1.0}}
    store.write_job("a", good)
    assert store.is_done("a")
    for bad in ('{"row": {"job_id": "a", "x": 1', "{}", "[1, 2]", ""):
        store.job_file("a").write_text(bad)
        assert not store.is_done("a")
        assert store.rows(["a"]) == []
        with pytest.raises(StoreError, match="rerun `lrsm run`"):
            store.read_job("a")


LOCKER = textwrap.dedent("""
    import sys, time
    from harness.batch.lock import run_lock
    with run_lock(sys.argv[1]):
        print("locked", flush=True)
        time.sleep(float(sys.argv[2]))
""")


def test_run_lock_refuses_waits_and_takes_over(tmp_path):
    from harness.batch.lock import RunLockedError, read_lock, run_lock

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-c", LOCKER, str(tmp_path), "2"], stdout=subprocess.PIPE, text=True,
                         env=env)
    try:
        assert p.stdout.readline().strip() == "locked"
        assert read_lock(tmp_path)["pid"] == p.pid
        with pytest.raises(RunLockedError, match=f"PID {p.pid}"):
            with run_lock(tmp_path):
                pass
        notes = []
        with run_lock(tmp_path, wait=True, note=notes.append) as info:  # returns once the holder exits
            assert info["pid"] == os.getpid() and p.wait(timeout=30) == 0  # the holder had finished
        assert any(f"waiting for PID {p.pid}" in n for n in notes)
    finally:
        p.kill()
        p.wait()
    # a killed holder: its PID stays in the file, the kernel dropped its flock
    k = subprocess.Popen([sys.executable, "-c", LOCKER, str(tmp_path), "60"], stdout=subprocess.PIPE, text=True,
                         env=env)
    assert k.stdout.readline().strip() == "locked"
    k.kill()
    k.wait()
    notes = []
    with run_lock(tmp_path, note=notes.append):
        pass
    assert any(f"took over the stale lock of dead PID {k.pid}" in n for n in notes)
    assert (tmp_path / "run.lock").read_text() == ""  # released cleanly: nothing stale left


def test_write_paths_are_confined(tmp_path):
    from harness.confine import check_relative, confine

    base = tmp_path / "job"
    base.mkdir()
    assert confine("debug", base, source="s", key="k") == (base / "debug").resolve()
    assert confine(base / "a" / "b", base, source="s", key="k") == (base / "a" / "b").resolve()
    (base / "link").symlink_to(tmp_path)
    for bad in ("../x", "/etc", "link/x", str(tmp_path / "x")):
        with pytest.raises(ConfigError, match="outside"):
            confine(bad, base, source="s", key="k")
    assert check_relative("a/b", source="s", key="k", base_label="b") == "a/b"
    for bad, msg in (("/etc", "absolute"), ("a/../../x", "leaves"), ("..", "leaves")):
        with pytest.raises(ConfigError, match=msg):
            check_relative(bad, source="f.toml", key="renderers.lrsm.knobs.debug_dir", base_label="b")


def test_assets_are_read_only_from_the_scene_and_asset_folders(tmp_path):
    from scenes.assets import resolve_asset

    scene = tmp_path / "scene"
    scene.mkdir()
    (tmp_path / "secret.png").write_bytes(b"x")
    (scene / "ok.png").write_bytes(b"x")
    (scene / "link.png").symlink_to(tmp_path / "secret.png")
    f = scene / "s.toml"
    assert resolve_asset("ok.png", scene_file=f, key="k") == scene / "ok.png"
    for rel in ("../secret.png", "link.png", str(tmp_path / "secret.png")):
        with pytest.raises(SceneError, match="outside"):
            resolve_asset(rel, scene_file=f, key="materials.a.albedo_texture")
    assert resolve_asset(str(scene / "ok.png"), scene_file=f, key="k") == scene / "ok.png"
    from scenes.assets import check_asset_inside

    assert check_asset_inside(scene / "ok.png", [scene], file="m.mtl", key="map_Kd") == scene / "ok.png"
    with pytest.raises(SceneError, match="m.mtl: key 'map_Kd'.*outside the allowed asset folders"):
        check_asset_inside(scene / "link.png", [scene], file="m.mtl", key="map_Kd")


def test_report_rebuilds_a_torn_table_from_the_records(tmp_path):
    from harness.report.model import load_run

    run = tmp_path / "run"
    rows = [{"job_id": f"j{i}", "scene": "cornell", "renderer": "direct", "total.psnr": 30.0 + i,
             "total.relmse": 0.01 * (i + 1), "eq.note": ""} for i in range(3)]
    for r in rows:
        write_text(run / "jobs" / r["job_id"] / "job.json", json.dumps({"row": r}))
    write_text(run / "run.json", json.dumps({"jobs": [r["job_id"] for r in rows]}))
    pd.DataFrame(rows).to_csv(run / "results.csv", index=False)
    assert load_run(run).rows[2]["total.psnr"] == 32.0 and not any("disagreed" in n for n in load_run(run).notes)
    text = (run / "results.csv").read_text()
    (run / "results.csv").write_text(text[: text.rindex("32.0") + 1])  # cut mid-row: "32", then nothing
    (run / "results.parquet").write_bytes(b"PAR1 torn")
    model = load_run(run)
    assert [r["job_id"] for r in model.rows] == ["j0", "j1", "j2"]
    assert model.rows[2]["total.relmse"] == pytest.approx(0.03)
    assert any("disagreed with the job records (1 torn or changed row(s), 0 missing)" in n for n in model.notes)
