"""The hostile-input corpus (issue 18): every bad input or fault in ``tests/hostile/cases.toml`` gives its
documented exit status and a clear message (never a traceback), and nothing already on disk changes
outside the case's allowed output paths.

Each case runs ``lrsm`` in this process (``harness.cli.main``) in its own folder, which is also the
working directory, so a write that escaped the output folder would change the hashed tree.  Setups
that need another process (a lock holder, a run killed with SIGKILL, a concurrent run) start one.
Renders are tiny (Cornell 16x16, 4 spp references from one shared cache, direct-only, no maps, no FLIP).
"""
from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import time
import tomllib
import zlib
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parent.parent
CASES_FILE = Path(__file__).resolve().parent / "hostile" / "cases.toml"
CASES = tomllib.loads(CASES_FILE.read_text(encoding="utf-8"))["case"]

TINY = """name = "tiny"
size = [16, 16]
[reference]
spp = 4
seed = 1
cache_dir = "{cache}"
[equal_quality]
enabled = false
[comparison]
flip = false
maps = false
[timing]
warmup = 0
[[scenes]]
name = "cornell"
[renderers.direct]
include_base = false
[[renderers.direct.sweep]]
shadow_map_size = {sizes}
"""
HOLDER = """import sys, time
from harness.batch.lock import run_lock
with run_lock(sys.argv[1], what="test holder"):
    print("locked", flush=True)
    time.sleep(float(sys.argv[2]))
"""


def _sub_env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _tiny(cache: Path, sizes=(128, 256)) -> str:
    return TINY.format(cache=cache.as_posix(), sizes=list(sizes))


@functools.lru_cache(maxsize=1)
def _can_mount() -> str | None:
    """None when a small tmpfs can be mounted here (tried once), else why not."""
    if os.geteuid() != 0 or not shutil.which("mount"):
        return "mounting a tmpfs needs root and mount(8)"
    import tempfile

    d = tempfile.mkdtemp(prefix="lrsm-tmpfs-probe-")
    try:
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", d], capture_output=True, text=True)
        if r.returncode != 0:
            return f"mount -t tmpfs failed here ({r.stderr.strip() or r.returncode}); e.g. an unprivileged container"
        subprocess.run(["umount", d], check=False)
        return None
    finally:
        os.rmdir(d)


def _png_header(w: int, h: int) -> bytes:
    """A PNG whose IHDR claims w x h pixels (PIL checks the size when opening, before any pixel)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b"")


def tree_hash(d: Path, allowed: list[str]) -> dict[str, str]:
    """path -> sha256 (files), link target (symlinks) or "dir", for everything under ``d`` not in ``allowed``."""
    out = {}
    for dirpath, dirs, files in os.walk(d):
        for name in dirs + files:
            p = Path(dirpath) / name
            rel = p.relative_to(d).as_posix()
            if any(rel == a or rel.startswith(a.rstrip("/") + "/") or (a.endswith("*") and rel.startswith(a[:-1]))
                   for a in allowed):
                continue
            if p.is_symlink():
                out[rel] = "link:" + os.readlink(p)
            elif p.is_dir():
                out[rel] = "dir"
            else:
                out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
        dirs[:] = [x for x in dirs if not (Path(dirpath) / x).is_symlink()]
    return out


class Ctx:
    """A case's folder, placeholders, helper processes and mounts (undone at the end)."""

    def __init__(self, d: Path, cache: Path):
        self.d, self.cache = d, cache
        self.procs: list[subprocess.Popen] = []
        self.mounts: list[Path] = []
        self.values = {"d": d.as_posix(), "cache": cache.as_posix(), "root": ROOT.as_posix(), "holder_pid": "?"}
        self.holder: subprocess.Popen | None = None

    def fmt(self, s: str) -> str:
        for k, v in self.values.items():
            s = s.replace("{" + k + "}", str(v))
        return s

    def spawn(self, args, **kw) -> subprocess.Popen:
        p = subprocess.Popen(args, cwd=self.d, env=_sub_env(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True, **kw)
        self.procs.append(p)
        return p

    def holder_lock(self, seconds: float) -> None:
        p = self.spawn([sys.executable, "-c", HOLDER, str(self.d / "out" / "tiny"), str(seconds)])
        assert p.stdout.readline().strip() == "locked"
        self.holder = p
        self.values["holder_pid"] = p.pid

    def mount(self, where: Path, size: str) -> None:
        where.mkdir(parents=True, exist_ok=True)
        subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)], check=True)
        self.mounts.append(where)

    def close(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                p.kill()
            p.wait(timeout=30)
            if p.stdout:
                p.stdout.close()
        for m in reversed(self.mounts):
            subprocess.run(["umount", "-l", str(m)], check=False)


def _fill(folder: Path, leave: int) -> None:
    st = os.statvfs(folder)
    free = st.f_bavail * st.f_frsize
    with open(folder / "filler.bin", "wb") as fh:
        fh.write(b"\0" * max(0, free - leave))
    with contextlib.suppress(OSError):  # tmpfs rounds to pages: top up byte by byte until truly full
        if leave == 0:
            with open(folder / "filler2.bin", "wb") as fh:
                while True:
                    fh.write(b"\0" * 4096)
                    fh.flush()


def _remount_ro(where: Path) -> None:
    subprocess.run(["mount", "-o", "remount,ro", str(where)], check=True)


def _job_files(ctx: Ctx) -> list[Path]:
    return sorted((ctx.d / "out" / "tiny" / "jobs").glob("*/job.json"))


def _dead_pid() -> int:
    p = subprocess.Popen(["true"])
    p.wait()
    return p.pid


# -- setups -----------------------------------------------------------------------------------------

def s_out_link_to_victim(ctx):
    (ctx.d / "victim").mkdir(exist_ok=True)
    (ctx.d / "victim" / "keep.txt").write_text("mine")
    (ctx.d / "out").mkdir(exist_ok=True)
    (ctx.d / "out" / "link").symlink_to(ctx.d / "victim")


def s_symlink_loop(ctx):
    (ctx.d / "loop.toml").symlink_to(ctx.d / "loop.toml")


def s_dangling_link(ctx):
    (ctx.d / "gone.toml").symlink_to(ctx.d / "nowhere.toml")


def s_png_outside(ctx):
    from PIL import Image

    (ctx.d / "outside").mkdir(parents=True, exist_ok=True)
    Image.new("RGB", (2, 2), (200, 10, 10)).save(ctx.d / "outside" / "t.png")
    (ctx.d / "scene").mkdir(exist_ok=True)


def s_scene_link_to_outside_png(ctx):
    (ctx.d / "scene" / "t.png").symlink_to(ctx.d / "outside" / "t.png")


def s_bomb_png(ctx):
    (ctx.d / "scene").mkdir(exist_ok=True)
    (ctx.d / "scene" / "bomb.png").write_bytes(_png_header(30000, 30000))  # > 2 x PIL's MAX_IMAGE_PIXELS: error


def s_bomb_png_warning(ctx):
    (ctx.d / "scene").mkdir(exist_ok=True)
    (ctx.d / "scene" / "bomb.png").write_bytes(_png_header(10000, 10000))  # between 1x and 2x: PIL only warns


def s_torn_tables(ctx):
    run = ctx.d / "out" / "tiny"
    (run / "results.parquet").write_bytes(b"PAR1 torn")
    csv = (run / "results.csv").read_bytes()
    (run / "results.csv").write_bytes(csv[: len(csv) - len(csv.splitlines()[-1]) // 2])  # cut the last row


def s_truncate_record(ctx):
    f = _job_files(ctx)[0]
    f.write_bytes(f.read_bytes()[:100])


def s_empty_record(ctx):
    _job_files(ctx)[0].write_text("{}")


def s_tables_disagree(ctx):
    run = ctx.d / "out" / "tiny"
    df = pd.read_csv(run / "results.csv")
    df.iloc[:1].to_csv(run / "results.csv", index=False)  # as if the CSV was rewritten and the parquet was not


def s_lock_holder(ctx):
    ctx.holder_lock(120)


def s_lock_holder_3s(ctx):
    ctx.holder_lock(3)


def s_stale_lock(ctx):
    (ctx.d / "out" / "tiny" / "run.lock").write_text(json.dumps(
        {"pid": _dead_pid(), "host": socket.gethostname(), "command": "lrsm run", "started": "earlier"}))


def s_temp_files(ctx):
    run = ctx.d / "out" / "tiny"
    live = ctx.spawn([sys.executable, "-c", "import time; time.sleep(120)"])
    ctx.values["holder_pid"] = live.pid
    (run / ".results.csv.999999999.deadxx.tmp.csv").write_text("torn")
    (run / "report" / "jobs" / f".page.html.{live.pid}.livexx.tmp.html").write_text("in flight")
    (run / "report" / "jobs" / ".user-notes.html").write_text("mine")


def s_kill9_run(ctx):
    (ctx.d / "tiny.toml").write_text(_tiny(ctx.cache, sizes=(128, 256, 512, 1024)))
    p = ctx.spawn([sys.executable, "-m", "harness.cli", "run", str(ctx.d / "tiny.toml"), "--out", str(ctx.d / "out"),
                   "--no-progress"])
    t0 = time.monotonic()
    while not _job_files(ctx):
        assert p.poll() is None, p.stdout.read()
        assert time.monotonic() - t0 < 240, "the run wrote no job record in 240 s"
        time.sleep(0.02)
    p.send_signal(signal.SIGKILL)
    p.wait()
    ctx.values["holder_pid"] = p.pid


def s_concurrent_run(ctx):
    (ctx.d / "tiny.toml").write_text(_tiny(ctx.cache, sizes=(128, 256, 512, 1024)))
    p = ctx.spawn([sys.executable, "-m", "harness.cli", "run", str(ctx.d / "tiny.toml"), "--out", str(ctx.d / "out"),
                   "--no-progress"])
    lock = ctx.d / "out" / "tiny" / "run.lock"
    t0 = time.monotonic()
    while f'"pid": {p.pid}' not in (lock.read_text() if lock.is_file() else ""):
        assert p.poll() is None, p.stdout.read()
        assert time.monotonic() - t0 < 120, "the first run did not take the lock in 120 s"
        time.sleep(0.01)
    ctx.holder = p
    ctx.values["holder_pid"] = p.pid


def s_tmpfs_out_40k(ctx):
    ctx.mount(ctx.d / "out", "2m")
    _fill(ctx.d / "out", 40 * 1024)


def s_tmpfs_out_0k(ctx):
    ctx.mount(ctx.d / "out", "1m")
    _fill(ctx.d / "out", 0)


def s_tmpfs_out_ro(ctx):
    ctx.mount(ctx.d / "out", "1m")
    _remount_ro(ctx.d / "out")


def _tiny_on_tmpfs(ctx):
    keep = ctx.d / "tiny-copy"
    shutil.copytree(ctx.d / "out" / "tiny", keep, symlinks=True)
    shutil.rmtree(ctx.d / "out")
    ctx.mount(ctx.d / "out", "16m")
    shutil.copytree(keep, ctx.d / "out" / "tiny", symlinks=True)
    shutil.rmtree(keep)


def s_tiny_on_full_tmpfs(ctx):
    _tiny_on_tmpfs(ctx)
    _fill(ctx.d / "out", 0)


def s_tiny_on_ro_tmpfs(ctx):
    _tiny_on_tmpfs(ctx)
    _remount_ro(ctx.d / "out")


def s_out_not_writable(ctx):
    (ctx.d / "out").mkdir()
    (ctx.d / "out").chmod(0o500)


def _gate_suite(ctx, baselines: str):
    text = (ROOT / "gate" / "suite.toml").read_text(encoding="utf-8")
    text = text.replace('baselines = "baselines.toml"', f'baselines = "{baselines}"')
    text = text.replace('references = "references"', f'references = "{(ROOT / "gate" / "references").as_posix()}"')
    (ctx.d / "suite.toml").write_text(text, encoding="utf-8")


def s_gate_suite(ctx):
    _gate_suite(ctx, (ROOT / "gate" / "baselines.toml").as_posix())


def s_gate_suite_misspelt(ctx):
    _gate_suite(ctx, "baselnes.toml")  # the reviewer meant baselines.toml


SETUPS = {k[2:]: v for k, v in dict(globals()).items() if k.startswith("s_")}


# -- checks -----------------------------------------------------------------------------------------

def _tables_agree(run: Path) -> None:
    csv, pq = run / "results.csv", run / "results.parquet"
    assert csv.is_file() == pq.is_file(), f"only one of the two tables exists in {run}"
    if not csv.is_file():
        return
    a, b = pd.read_csv(csv), pd.read_parquet(pq)
    assert list(a["job_id"]) == list(b["job_id"])
    jobs = json.loads((run / "run.json").read_text())["jobs"]
    done = [j for j in jobs if (run / "jobs" / j / "job.json").is_file()]
    assert sorted(a["job_id"]) == sorted(done), "the table does not list exactly the finished jobs"
    for col in ("total.psnr", "total.relmse"):
        if col in a:
            assert a[col].notna().all() and (abs(a[col] - b[col]) <= 1e-9 * abs(b[col]).max()).all()


def run_check(ctx: Ctx, check: str) -> None:
    kind, _, arg = check.partition(":")
    arg = ctx.fmt(arg)
    if kind == "exists":
        assert (ctx.d / arg).exists(), f"{arg} should exist"
    elif kind == "glob":
        assert list(ctx.d.glob(arg)), f"nothing matches {arg}"
    elif kind == "absent":
        assert not (ctx.d / arg).exists(), f"{arg} should not exist"
    elif kind == "state":
        path, _, state = arg.partition("=")
        status = json.loads((ctx.d / path).read_text())["status"]
        assert status["state"] == state, status
        if state == "failed":
            assert status.get("error"), status
    elif kind == "contains":
        path, _, text = arg.partition("=")
        assert text in (ctx.d / path).read_text(encoding="utf-8"), f"{path} lacks {text!r}"
    elif kind == "tables_agree":
        _tables_agree(ctx.d / arg)
    elif kind == "no_temps":
        from harness.atomic import is_temp_name

        left = [p for p in (ctx.d / arg).rglob(".*") if is_temp_name(p.name)]
        assert not left, f"temp files left behind: {left}"
    elif check.startswith("holder_rc="):
        out, _ = ctx.holder.communicate(timeout=300)
        assert ctx.holder.returncode == int(check.split("=")[1]), out
    else:
        raise AssertionError(f"unknown check {check!r}")


# -- the corpus -------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def hostile_cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("hostile-cache")


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory, hostile_cache) -> Path:
    """A finished tiny run (2 direct jobs) to copy into the cases that need one."""
    from harness.cli import main

    base = tmp_path_factory.mktemp("tiny")
    (base / "tiny.toml").write_text(_tiny(hostile_cache / "references"))
    assert main(["run", str(base / "tiny.toml"), "--out", str(base / "out"), "--no-progress"]) == 0
    return base / "out" / "tiny"


def _skip_reason(case) -> str | None:
    req = case.get("requires")
    if req is None:
        return None
    if req == "tmpfs":
        return _can_mount()
    if req == "non-root" and os.geteuid() == 0:
        return case.get("reason", "needs a non-root user")
    return None


def test_corpus_is_large_and_well_formed():
    ids = [c["id"] for c in CASES]
    assert len(ids) == len(set(ids)), "duplicate case ids"
    assert len(CASES) >= 60
    areas = {c["area"] for c in CASES}
    assert areas >= {"config", "scene", "texture", "obj", "cli", "cache", "table", "report", "gate", "kill",
                     "concurrent", "disk"}
    for c in CASES:
        assert isinstance(c["cmd"], list) and isinstance(c["rc"], int), c["id"]
        assert c["rc"] == 0 or c.get("expect"), f"{c['id']}: a failing case must name its message"
        for s in c.get("setup", []):
            assert s in SETUPS, f"{c['id']}: unknown setup {s}"


def test_tree_hash_sees_every_change(tmp_path):
    """The instrument itself: a changed byte, a new file, a changed link and a removed folder all show."""
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "f").write_text("x")
    (tmp_path / "l").symlink_to("a")
    (tmp_path / "out").mkdir()
    h0 = tree_hash(tmp_path, ["out"])
    (tmp_path / "out" / "new").write_text("allowed")
    assert tree_hash(tmp_path, ["out"]) == h0
    (tmp_path / "a" / "f").write_text("y")
    assert tree_hash(tmp_path, ["out"]) != h0
    (tmp_path / "a" / "f").write_text("x")
    (tmp_path / "a" / "g").write_text("")
    assert tree_hash(tmp_path, ["out"]) != h0
    (tmp_path / "a" / "g").unlink()
    (tmp_path / "l").unlink()
    (tmp_path / "l").symlink_to("out")
    assert tree_hash(tmp_path, ["out"]) != h0


@pytest.mark.parametrize("case", CASES, ids=[c["id"] for c in CASES])
def test_hostile_case(case, tmp_path, hostile_cache, request, monkeypatch, capsys):
    reason = _skip_reason(case)
    if reason:
        pytest.skip(reason)
    from harness.cli import main

    d = tmp_path / "case"
    d.mkdir()
    ctx = Ctx(d, hostile_cache / "references")
    try:
        (d / "tiny.toml").write_text(_tiny(ctx.cache))
        if case.get("base") == "tiny":
            shutil.copytree(request.getfixturevalue("tiny_run"), d / "out" / "tiny", symlinks=True)
        for rel, text in case.get("files", {}).items():
            (d / rel).parent.mkdir(parents=True, exist_ok=True)
            (d / rel).write_text(ctx.fmt(text), encoding="utf-8")
        for rel, hexdata in case.get("hexfiles", {}).items():
            (d / rel).parent.mkdir(parents=True, exist_ok=True)
            (d / rel).write_bytes(bytes.fromhex(hexdata))
        for s in case.get("setup", []):
            SETUPS[s](ctx)
        monkeypatch.chdir(d)
        monkeypatch.setenv("LRSM_CACHE", str(hostile_cache))
        for k, v in case.get("env", {}).items():
            monkeypatch.setenv(k, ctx.fmt(v))
        allowed = [ctx.fmt(a) for a in case.get("allowed", ["out"])]
        before = tree_hash(d, allowed)
        capsys.readouterr()
        try:
            rc = main([ctx.fmt(a) for a in case["cmd"]])
        except SystemExit as exc:  # argparse rejecting an option
            rc = exc.code
        except BaseException as exc:  # noqa: BLE001 - a traceback is exactly what the corpus forbids
            pytest.fail(f"{case['id']}: traceback instead of a message: {type(exc).__name__}: {exc}")
        out = capsys.readouterr()
        text = out.out + out.err
        assert "Traceback" not in text, text
        assert rc == case["rc"], f"exit status {rc}, expected {case['rc']}:\n{text}"
        for frag in case.get("expect", []):
            assert ctx.fmt(frag) in text, f"missing {ctx.fmt(frag)!r} in:\n{text}"
        if rc != 0:  # one clear line: the first line names the problem (no multi-line dump before it)
            err_lines = [ln for ln in out.err.splitlines() if "error:" in ln]
            assert err_lines, out.err
        after = tree_hash(d, allowed)
        changed = sorted(set(before) ^ set(after) | {k for k in before if k in after and before[k] != after[k]})
        assert not changed, f"changed outside the allowed output paths {allowed}: {changed}"
        for check in case.get("check", []):
            run_check(ctx, check)
    finally:
        ctx.close()
