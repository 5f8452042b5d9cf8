"""``lrsm run``: config validation, job ids, resumable store, sanitised paths, results table.

Tiny renders (Cornell at 48x48, reference 16 spp, equal-quality cap 4 spp) with
the real direct-only GL renderer and the real Mitsuba reference.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pandas as pd
import pytest

from harness.batch import load_run_config, run_batch, safe_name
from harness.batch.jobs import job_hash
from harness.batch.store import JOB_FILE
from harness.cli import main as cli_main
from scenes.loader import shipped_scenes

ROOT = Path(__file__).resolve().parent.parent
#: Columns that depend on wall-clock time, or on when the run happened (the team commits while tests
#: run), excluded when comparing tables of two runs.
TIME_DEPENDENT = ("eq.seconds", "eq.speedup", "eq.speedup_bound", "git_commit")

QUICK = """
name = "{name}"
size = [48, 48]
[reference]
spp = 16
seed = 3
cache_dir = "{cache}"
[equal_quality]
max_spp = 4
seed = 50
[comparison]
flip = false
[[scenes]]
name = "{scene}"
[renderers.direct]
[[renderers.direct.sweep]]
shadow_map_size = [128, 256, 512]
"""


def write_config(folder: Path, *, name="quick", scene="cornell", cache=None, text=None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / "run.toml"
    p.write_text(text if text is not None else
                 QUICK.format(name=name, scene=scene, cache=cache or (folder / "cache").as_posix()))
    return p


def comparable(df: pd.DataFrame) -> pd.DataFrame:
    drop = [c for c in df.columns if c.startswith("time.") or c in TIME_DEPENDENT]
    return df.drop(columns=drop).reset_index(drop=True)


@pytest.fixture(scope="module")
def shared_cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("refcache")


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory, shared_cache):
    """One complete run (the table the interrupted run must reproduce)."""
    folder = tmp_path_factory.mktemp("full")
    cfg = write_config(folder, cache=shared_cache.as_posix())
    result = run_batch(load_run_config(cfg), out_dir=folder / "out")
    return folder, result


# -- the resumable store -------------------------------------------------------------------------

DRIVER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from harness.batch import load_run_config, run_batch

    def progress(event, info):
        if event == "job_done":
            tmp = Path(sys.argv[3] + ".tmp")  # write then rename: the test must never read it half-written
            tmp.write_text(info["job"].job_id)
            tmp.rename(sys.argv[3])
            time.sleep(600)  # the test SIGKILLs us here, after the first job's record is written

    run_batch(load_run_config(sys.argv[1]), out_dir=sys.argv[2], progress=progress)
""")


def test_killed_run_resumes_to_the_same_table(tmp_path, shared_cache, uninterrupted):
    cfg = write_config(tmp_path, cache=shared_cache.as_posix())
    out = tmp_path / "out"
    signal_file = tmp_path / "first-job-done"
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, str(driver), str(cfg), str(out), str(signal_file)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 180
        while not signal_file.exists():
            assert proc.poll() is None, proc.stderr.read().decode()[-3000:]
            assert time.monotonic() < deadline, "first job did not finish within 180 s"
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    run_dir = out / "quick"
    finished = sorted(p.parent.name for p in run_dir.glob(f"jobs/*/{JOB_FILE}"))
    assert finished == [signal_file.read_text()]
    assert not (run_dir / "results.parquet").exists()  # killed before the table was built
    first = run_dir / "jobs" / finished[0] / JOB_FILE
    mtime = first.stat().st_mtime_ns

    # a job that was half written when a process died: images but no record -> recomputed
    all_ids = list(uninterrupted[1].table["job_id"])
    half = next(j for j in all_ids if j not in finished)
    (run_dir / "jobs" / half).mkdir(parents=True, exist_ok=True)
    (run_dir / "jobs" / half / "total.exr").write_bytes(b"truncated")

    result = run_batch(load_run_config(cfg), out_dir=out)
    assert result.skipped == finished
    assert sorted(result.computed) == sorted(set(all_ids) - set(finished))
    assert first.stat().st_mtime_ns == mtime  # the finished job was not recomputed
    resumed = pd.read_parquet(run_dir / "results.parquet")
    full = pd.read_parquet(uninterrupted[0] / "out" / "quick" / "results.parquet")
    assert len(resumed) == 4 and list(resumed["job_id"]) == all_ids
    pd.testing.assert_frame_equal(comparable(resumed), comparable(full))

    # a third run computes nothing
    again = run_batch(load_run_config(cfg), out_dir=out)
    assert again.computed == [] and len(again.skipped) == 4


def test_force_recomputes(tmp_path, shared_cache):
    cfg = write_config(tmp_path, cache=shared_cache.as_posix(),
                       text=QUICK.format(name="f", scene="cornell", cache=shared_cache.as_posix())
                       .replace("shadow_map_size = [128, 256, 512]", "shadow_map_size = [256]"))
    r1 = run_batch(load_run_config(cfg), out_dir=tmp_path / "out")
    r2 = run_batch(load_run_config(cfg), out_dir=tmp_path / "out", force=True)
    assert len(r1.computed) == 2 and sorted(r2.computed) == sorted(r1.computed) and r2.skipped == []


# -- job ids -------------------------------------------------------------------------------------

def test_job_ids_hash_everything_that_changes_the_row():
    base = dict(scene_hash="abc", renderer="direct", knobs={"a": 1, "b": "x"}, size=(48, 48),
                reference={"spp": 16, "seed": 3, "variant": "auto", "cache_dir": "/x"},
                comparison={"flip": False, "maps": True})
    h = job_hash(**base)
    assert job_hash(**{**base, "knobs": {"b": "x", "a": 1}}) == h  # key order does not matter
    assert job_hash(**{**base, "reference": {**base["reference"], "cache_dir": "/elsewhere"}}) == h
    for change in ({"knobs": {"a": 2, "b": "x"}}, {"scene_hash": "abd"}, {"renderer": "rsm"},
                   {"size": (48, 49)}, {"reference": {**base["reference"], "seed": 4}},
                   {"reference": {**base["reference"], "spp": 32}}, {"comparison": {"flip": True, "maps": True}}):
        assert job_hash(**{**base, **change}) != h, change


def test_sweep_expands_grid_union_and_dedups(tmp_path):
    text = QUICK.format(name="g", scene="cornell", cache="c").replace(
        "shadow_map_size = [128, 256, 512]",
        'shadow_map_size = [128, 256]\nshadow = ["hard", "pcf"]\n'
        "[[renderers.direct.sweep]]\nshadow_map_size = [2048, 128]")
    cfg = load_run_config(write_config(tmp_path, text=text))
    (direct,) = cfg.renderers
    combos = [(c["shadow_map_size"], c["shadow"]) for c in direct.configs]
    # base (2048, hard) first, the 2x2 grid, then (2048, hard) and (128, hard) are duplicates
    assert combos == [(2048, "hard"), (128, "hard"), (128, "pcf"), (256, "hard"), (256, "pcf")]
    assert all(set(c) == set(direct.configs[0]) for c in direct.configs)  # complete knob dicts


# -- validation before rendering -----------------------------------------------------------------

BAD = [
    ("[renderers.direct]\nknobs = {shadow_map_siz = 256}", "renderers.direct.knobs",
     ["shadow_map_siz", "did you mean 'shadow_map_size'"]),
    ("[renderers.direct]\n[[renderers.direct.sweep]]\nshadow_mapsize = [256]", "renderers.direct.sweep.shadow_mapsize",
     ["unknown knob 'shadow_mapsize'", "did you mean 'shadow_map_size'"]),
    ("[renderers.direkt]", "renderers.direkt", ["unknown renderer 'direkt'", "did you mean 'direct'"]),
    ("[renderers.direct]\n[[renderers.direct.sweep]]", "renderers.direct.sweep", ["empty sweep"]),
    ("[renderers.direct]\n[[renderers.direct.sweep]]\nshadow_map_size = []", "renderers.direct.sweep.shadow_map_size",
     ["empty sweep"]),
    ("[renderers.direct]\n[[renderers.direct.sweep]]\nshadow_map_size = [8]", "shadow_map_size",
     ["below the minimum"]),
    ("[renderers.direct]\n[[renderers.direct.sweep]]\nshadow = ['hard', 'soft']", "shadow",
     ["'soft' is not one of"]),
    ("[renderers.direct]\nknobs = {supersample = 'two'}", "supersample", ["expected an integer"]),
    ("[renderers.direct]\ncolour = 1", "renderers.direct.colour", ["unknown key 'colour'"]),
]


def _config_text(renderers: str, scene: str = "cornell", extra: str = "") -> str:
    return (f'name = "bad"\nsize = [48, 48]\n{extra}\n[reference]\nspp = 16\n[equal_quality]\nmax_spp = 4\n'
            f'[[scenes]]\nname = "{scene}"\n{renderers}\n')


@pytest.mark.parametrize("renderers, key, fragments", BAD, ids=[b[1] + ":" + b[2][0][:20] for b in BAD])
def test_bad_config_rejected_before_rendering(tmp_path, capsys, renderers, key, fragments):
    cfg = write_config(tmp_path, text=_config_text(renderers))
    out = tmp_path / "out"
    assert cli_main(["run", str(cfg), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert str(cfg) in err and key in err, err
    for f in fragments:
        assert f in err, err
    assert not out.exists()  # nothing rendered, nothing written


@pytest.mark.parametrize("text, key, fragment", [
    (_config_text("[renderers.direct]", scene="cornel"), "scenes[0].name", "did you mean 'cornell'"),
    (_config_text("[renderers.direct]", scene="nowhere/missing.toml"), "scenes[0].name",
     "scene file 'nowhere/missing.toml' not found (looked for "),
    (_config_text("[renderers.direct]").replace("size = [48, 48]", 'size = "big"'), "size", "[width, height]"),
    (_config_text("[renderers.direct]").replace("spp = 16", 'spp = "many"'), "reference.spp", "expected an integer"),
    (_config_text("[renderers.direct]").replace("max_spp = 4", "max_spp = 8"), "equal_quality.max_spp",
     "too close to the reference"),
    (_config_text("[renderers.direct]").replace("max_spp = 4", "max_spp = 3"), "equal_quality.max_spp",
     "power of two"),
    (_config_text("[renderers.direct]", extra="sizes = [1, 2]"), "sizes", "did you mean 'size'"),
    (_config_text(""), "renderers", "missing"),
    (_config_text("[renderers.direct]").replace('[[scenes]]\nname = "cornell"\n', ""), "scenes", "missing"),
    (_config_text("[renderers.direct]\ninclude_base = false"), "renderers.direct", "no configuration to run"),
    ("name = 'x'\n[[scenes]\n", None, "not valid TOML"),
])
def test_bad_run_keys_rejected(tmp_path, text, key, fragment):
    from scenes.errors import ConfigError

    cfg = write_config(tmp_path, text=text)
    with pytest.raises(ConfigError) as ei:
        load_run_config(cfg)
    msg = str(ei.value)
    assert str(cfg) in msg and fragment in msg, msg
    if key:
        assert ei.value.key == key or f"'{key}'" in msg, msg


def test_registered_but_missing_renderer_is_a_config_error(tmp_path, monkeypatch):
    from renderers import registry
    from scenes.errors import ConfigError

    monkeypatch.setitem(registry.RENDERERS, "ghost", "renderers.ghost_not_written_yet:GhostRenderer")
    cfg = write_config(tmp_path, text=_config_text("[renderers.ghost]"))
    with pytest.raises(ConfigError, match="renderer 'ghost' is registered but cannot be imported"):
        load_run_config(cfg)


# -- names and paths -----------------------------------------------------------------------------

@pytest.mark.parametrize("raw", ["../../etc", "/abs/path", "<script>alert(1)</script>", "..", ".", "",
                                 "a/b", "a\\b", "-rf", "name with spaces", "ünïcödé", "x" * 300, "a\x00b"])
def test_safe_name_is_one_harmless_component(raw):
    s = safe_name(raw)
    assert s and len(s) <= 80
    assert "/" not in s and "\\" not in s and "\x00" not in s and ".." not in s
    assert not s.startswith((".", "-"))
    assert all(c.isascii() and (c.isalnum() or c in "._-") for c in s)
    assert safe_name(s) == s  # idempotent


def test_safe_name_keeps_clean_names_and_separates_dirty_ones():
    assert safe_name("cornell-glossy_v2.1") == "cornell-glossy_v2.1"
    assert safe_name("a/b") != safe_name("a_b")
    assert safe_name("../x") != safe_name("x")


def test_hostile_names_stay_inside_the_output_folder(tmp_path, shared_cache, monkeypatch):
    monkeypatch.setenv("LRSM_CACHE", str(tmp_path / "out" / "shared"))  # the one cache of every command
    scene_dir = tmp_path / "scenes"
    scene_dir.mkdir()
    text = shipped_scenes()["cornell"].read_text().replace('name = "cornell"', 'name = "../../<script>x</script>"')
    (scene_dir / "evil.toml").write_text(text)
    cfg = write_config(tmp_path, text=QUICK.format(name="../../../run<script>", scene="scenes/evil.toml",
                                                   cache="unused").replace('cache_dir = "unused"\n', "")
                       .replace("shadow_map_size = [128, 256, 512]", "shadow_map_size = [256]"))
    before = {p for p in tmp_path.rglob("*")}
    out = tmp_path / "out"
    result = run_batch(load_run_config(cfg), out_dir=out)
    created = {p for p in tmp_path.rglob("*")} - before
    assert created and all(out in p.parents or p == out for p in created), sorted(map(str, created - {out}))[:5]
    assert result.run_dir.parent == out.resolve()
    assert "<" not in result.run_dir.name and ".." not in result.run_dir.name
    refs = list((result.run_dir / "references").iterdir())
    assert len(refs) == 1 and refs[0].name == safe_name("../../<script>x</script>")
    # default reference cache: the one `lrsm reference` and `lrsm parity` use
    from harness.references import default_cache_dir

    assert default_cache_dir() == out / "shared" / "references" and any(default_cache_dir().iterdir())
    assert set(result.table["scene"]) == {"../../<script>x</script>"}  # the table keeps the real name


# -- the results -------------------------------------------------------------------------------

def test_results_table_and_layout(uninterrupted):
    import json

    folder, result = uninterrupted
    run_dir = folder / "out" / "quick"
    assert result.run_dir == run_dir.resolve()
    df = pd.read_parquet(run_dir / "results.parquet")
    csv = pd.read_csv(run_dir / "results.csv")
    assert list(csv.columns) == list(df.columns) and len(csv) == len(df) == 4
    assert list(df.columns[:3]) == ["job_id", "scene", "renderer"]
    assert sorted(df["cfg.shadow_map_size"]) == [128, 256, 512, 2048]
    from renderers.registry import renderer_class

    for k in renderer_class("direct").Config.knobs():
        assert f"cfg.{k}" in df.columns
    for c in ("total.relmse", "total.psnr", "total.ssim", "indirect.relmse", "noise.total.relmse",
              "time.total_ms", "ref.spp", "ref.seed", "ver.python", "ver.numpy", "ver.mitsuba", "ver.drjit",
              "ver.moderngl", "gl_renderer", "mitsuba_variant", "git_commit", "eq.spp", "eq.seconds",
              "eq.speedup", "eq.note"):
        assert c in df.columns, c
    assert (df["ref.spp"] == 16).all() and (df["ref.seed"] == 3).all()
    assert (df["time.total_ms"] > 0).all()
    assert df["gl_renderer"].str.len().min() > 0
    assert df["mitsuba_variant"].isin(["scalar_rgb", "llvm_ad_rgb", "cuda_ad_rgb"]).all()
    # direct-only has no indirect light: its indirect error is the whole reference indirect;
    # relMSE has no floor from the halves alone (docs/NOISE_FLOORS.md), PSNR only from 256 spp
    assert df["noise.indirect.relmse"].isna().all() and df["noise.indirect.psnr"].isna().all()
    assert (df["indirect.ssim"] < df["noise.indirect.ssim"].fillna(1.0)).all()
    for m in ("total.relmse", "total.ssim"):   # the 95 % interval brackets the score
        assert (df[f"{m}.lo"] <= df[m]).all() and (df[m] <= df[f"{m}.hi"]).all()
    assert (df["time.repeats"] == 5).all() and (df["time.total_iqr_ms"] >= 0).all()
    # equal quality: a value, or NaN with a bound note
    for _, row in df.iterrows():
        assert (pd.notna(row["eq.spp"]) and row["eq.note"] in ("", None) or pd.isna(row["eq.note"])) or \
            (pd.isna(row["eq.spp"]) and row["eq.note"] in ("<1", ">4"))

    run = json.loads((run_dir / "run.json").read_text())
    for k in ("date", "git_commit", "versions", "gl_renderer", "mitsuba_variant", "cpu"):
        assert run["provenance"][k], k
    assert run["provenance"]["gl_renderer"] == df["gl_renderer"].iloc[0]
    assert run["config"]["reference"]["spp"] == 16 and run["status"]["state"] == "finished"

    ref = run_dir / "references" / "cornell"
    for f in ("direct.exr", "indirect.exr", "total.exr", "total.png", "provenance.json", "spp_curve.json"):
        assert (ref / f).is_file(), f
    curve = json.loads((ref / "spp_curve.json").read_text())
    assert curve["spp"] == [1, 2, 4] and curve["metric"] == "total.relmse"
    job = run_dir / "jobs" / df["job_id"].iloc[0]
    rec = json.loads((job / JOB_FILE).read_text())
    for f in ("total.exr", "total.png", "direct.exr", "indirect.png"):
        assert (job / f).is_file(), f
    assert rec["maps"] and all((job / m["path"]).is_file() and m["description"] for m in rec["maps"].values())
    assert rec["row"]["job_id"] == df["job_id"].iloc[0] and rec["timings_ms"] and rec["config"]


def test_cli_runs_warns_about_a_missing_optional_scene_and_calls_the_report(tmp_path, shared_cache, capsys,
                                                                            monkeypatch):
    import harness.report

    calls = []
    monkeypatch.setattr(harness.report, "write_report", lambda run_dir: calls.append(Path(run_dir)) or
                        Path(run_dir) / "index.html")
    missing = tmp_path / "no-asset.toml"
    missing.write_text(shipped_scenes()["sponza"].read_text().replace("crytek-sponza/sponza.obj",
                                                                      "not-here/nothing.obj"))
    text = QUICK.format(name="cli", scene="cornell", cache=shared_cache.as_posix()).replace(
        "shadow_map_size = [128, 256, 512]", "shadow_map_size = [256]").replace(
        "[renderers.direct]", '[[scenes]]\nname = "no-asset.toml"\noptional = true\n[renderers.direct]')
    cfg = write_config(tmp_path, text=text)
    out = tmp_path / "reports"
    assert cli_main(["run", str(cfg), "--out", str(out), "--name", "renamed", "--no-progress"]) == 0
    captured = capsys.readouterr()
    assert "warning: scene 'no-asset.toml' skipped" in captured.err and "not-here/nothing.obj" in captured.err
    run_dir = (out / "renamed").resolve()
    assert str(run_dir / "results.csv") in captured.out
    df = pd.read_parquet(run_dir / "results.parquet")
    assert set(df["scene"]) == {"cornell"} and len(df) == 2
    assert calls == [run_dir]


def test_default_config_is_the_paper_evaluation():
    from renderers.registry import renderer_class

    cfg = load_run_config()  # what `lrsm run` with no argument runs
    assert [(s.name, s.optional) for s in cfg.scenes] == [
        ("cornell", False), ("cornell-glossy", False), ("occluder", False), ("leak-thin", False),
        ("leak-thick", False), ("leak-window", False), ("sponza", True)]
    names = [r.name for r in cfg.renderers]
    assert set(names) == {"direct", "lrsm", "rsm", "vct"}
    lrsm = cfg.renderers[names.index("lrsm")]
    assert lrsm.configs[0] == renderer_class("lrsm").Config().to_dict()  # the paper's configuration
    # a small sweep plus the paper and tuned presets (issue 16), and the default at three more sample phases
    # (march_phase, a placement knob the claims pool: harness/report/pooling.py)
    base = lrsm.configs[0]
    phases = [c["march_phase"] for c in lrsm.configs
              if c["march_phase"] != base["march_phase"] and {**c, "march_phase": base["march_phase"]} == base]
    assert phases == [0.25, 0.5, 0.75]
    assert 1 < len(lrsm.configs) - len(phases) <= 10
    vct = cfg.renderers[names.index("vct")]
    vbase = vct.configs[0]
    assert [c["grid_phase"] for c in vct.configs if {**c, "grid_phase": 0} == vbase and c["grid_phase"]] == [1, 2, 3]
    assert lrsm.labels[:2] == ("default", "paper") and "occlusion" in lrsm.labels
    from renderers.presets import load_presets_file

    tuned = load_presets_file(ROOT / "harness" / "configs" / "presets" / "tuned-small.toml")
    for r in cfg.renderers:
        if r.name != "direct":
            # every technique is also run tuned; a tuned preset equal to the defaults (LRSM's own tuning
            # kept them) is the same configuration, run once under the label "default"
            assert "tuned" in r.labels or tuned[r.name]["tuned"] == {}, r.name
            if "tuned" not in r.labels:  # and the default job says it stands for the tuned preset too
                assert "tuned" in r.aliases[r.labels.index("default")], r.name
    assert 128 <= cfg.reference.spp <= 256
    for s in cfg.scenes:
        assert s.size[0] * s.size[1] <= 200 * 120


def test_spp_override_lowers_the_curve_cap(tmp_path):
    cfg = write_config(tmp_path)  # reference 16 spp, cap 4
    assert load_run_config(cfg, spp=8).scenes[0].max_spp == 2
    assert load_run_config(cfg, spp=64).scenes[0].max_spp == 4  # not raised
    from scenes.errors import ConfigError

    with pytest.raises(ConfigError, match="too few for the equal-quality curve"):
        load_run_config(cfg, spp=4)


# -- failing jobs --------------------------------------------------------------------------------

from dataclasses import dataclass  # noqa: E402

import numpy as np  # noqa: E402

from renderers.base import Renderer  # noqa: E402
from renderers.config import KnobConfig, knob  # noqa: E402
from renderers.frame import Frame  # noqa: E402


@dataclass(frozen=True)
class FlakyConfig(KnobConfig):
    fail: bool = knob(False, doc="raise instead of rendering")


class FlakyRenderer(Renderer):
    """Test-only technique: black images, or an exception when ``fail``."""

    name = "flaky"
    Config = FlakyConfig

    def _render(self, scene, camera, config):
        if config.fail:
            raise RuntimeError("flaky renderer failed on purpose")
        z = np.zeros((camera.height, camera.width, 3), np.float32)
        return Frame(images={"direct": z, "indirect": z, "total": z}, timings_ms={"all": 1.0},
                     config=config.to_dict(), renderer=self.name, device="none")


def test_failed_job_is_recorded_and_retried(tmp_path, shared_cache, monkeypatch):
    from harness.batch import BatchError
    from renderers import registry

    monkeypatch.setitem(registry.RENDERERS, "flaky", f"{__name__}:FlakyRenderer")
    text = QUICK.format(name="flaky", scene="cornell", cache=shared_cache.as_posix()).split("[renderers.direct]")[0]
    cfg = write_config(tmp_path, text=text + "[renderers.flaky]\n[[renderers.flaky.sweep]]\nfail = [true]\n")
    out = tmp_path / "out"
    with pytest.raises(BatchError, match="1 of 2 jobs failed") as ei:
        run_batch(load_run_config(cfg), out_dir=out)
    res = ei.value.result
    assert len(res.computed) == 1 and len(res.failed) == 1
    err = (res.run_dir / "jobs" / res.failed[0] / "error.json")
    assert "flaky renderer failed on purpose" in err.read_text()
    df = pd.read_parquet(res.run_dir / "results.parquet")
    assert list(df["job_id"]) == res.computed  # the table holds the finished job
    from harness.imageio import read_exr

    ref = read_exr(res.run_dir / "references" / "cornell" / "total.exr").astype(np.float64)
    # a black image's relMSE is mean(r^2 / (r^2 + eps m^2)) over the reference written beside the jobs
    m2 = ref.mean() ** 2
    assert df["total.relmse"].iloc[0] == pytest.approx(np.mean(ref**2 / (ref**2 + 1.0 * m2)), rel=1e-5)
    # rerun: the finished job is skipped, the failed one retried (and fails again)
    with pytest.raises(BatchError) as ei2:
        run_batch(load_run_config(cfg), out_dir=out)
    assert ei2.value.result.skipped == res.computed and ei2.value.result.failed == res.failed


def test_per_scene_reference_spp_and_cap(tmp_path):
    text = QUICK.format(name="ps", scene="cornell", cache="c").replace(
        '[[scenes]]\nname = "cornell"\n', '[[scenes]]\nname = "cornell"\nspp = 64\nmax_spp = 16\n'
        '[[scenes]]\nname = "occluder"\n')
    cfg = load_run_config(write_config(tmp_path, text=text))
    assert [(s.name, s.spp, s.max_spp) for s in cfg.scenes] == [("cornell", 64, 16), ("occluder", 16, 4)]
    assert cfg.reference_for(cfg.scenes[0]).spp == 64 and cfg.reference_for(cfg.scenes[1]).seed == 3
    over = load_run_config(write_config(tmp_path, text=text), spp=32)  # --spp wins, caps follow it
    assert [(s.spp, s.max_spp) for s in over.scenes] == [(32, 8), (32, 4)]
    from scenes.errors import ConfigError

    bad = text.replace("max_spp = 16\n", "max_spp = 32\n")
    with pytest.raises(ConfigError, match="scenes\\[0\\].max_spp.*too close"):
        load_run_config(write_config(tmp_path, text=bad))


def test_run_without_maps_records_maps_without_files(tmp_path, shared_cache):
    """``[comparison] maps = false``: no map PNGs, but the record still has each map's summary."""
    text = QUICK.format(name="nomaps", scene="cornell", cache=shared_cache.as_posix()).replace(
        "[comparison]\nflip = false", "[comparison]\nflip = false\nmaps = false").replace(
        "shadow_map_size = [128, 256, 512]", "shadow_map_size = [256]")
    cfg = write_config(tmp_path, text=text)
    result = run_batch(load_run_config(cfg), out_dir=tmp_path / "out")
    rec_files = list((tmp_path / "out").glob("*/jobs/*/job.json"))
    assert rec_files
    import json

    for f in rec_files:
        rec = json.loads(f.read_text())
        assert rec["maps"], "map summaries are kept even without files"
        assert all(m["path"] is None for m in rec["maps"].values())
    assert not list((tmp_path / "out").rglob("maps/*.png"))
    leak = rec["maps"]["indirect.leak"]["summary"]
    assert all(v is None or isinstance(v, (int, float)) for v in leak.values())  # strict JSON: NaN -> null
    assert result is not None


def test_results_csv_has_full_precision_after_import_colour(tmp_path):
    """CSV == Parquet to the last bit even after `import colour` switched numpy to legacy printing."""
    import warnings

    import numpy as np
    import pandas as pd

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour  # noqa: F401  (sets numpy's legacy print mode, which pandas' CSV writer followed)
    from harness.batch.runner import write_table
    from harness.batch.store import RunStore

    rng = np.random.default_rng(0)
    df = pd.DataFrame({"job_id": ["a", "b", "c"], "total.relmse": rng.uniform(0, 1, 3) / 3,
                       "total.ssim.lo": [1 / 3, np.nan, 1e-300], "n": [1, 2, 3]})
    store = RunStore(tmp_path, "t")
    store.results_csv.parent.mkdir(parents=True, exist_ok=True)
    write_table(df, store)
    csv = pd.read_csv(store.results_csv, float_precision="round_trip")
    pq = pd.read_parquet(store.results_parquet)
    for col in ("total.relmse", "total.ssim.lo"):
        np.testing.assert_array_equal(csv[col].to_numpy(), pq[col].to_numpy())
    assert "0.3333333333333333" in store.results_csv.read_text()


def test_job_row_records_median_and_iqr_of_repeated_frames(monkeypatch):
    """time.<pass>_ms is the median of the timed frames, time.<pass>_iqr_ms their interquartile range."""
    from harness.batch.worker import build_row
    from harness.perf.measure import measure_renderer
    from renderers.frame import Frame

    import numpy as np

    ms = iter([900.0, 100.0, 130.0, 110.0, 400.0, 120.0])      # warm-up, then 5 timed frames
    img = np.zeros((4, 4, 3), np.float32)

    def render():
        t = next(ms)
        return Frame(images={"total": img}, timings_ms={"shadow": t, "gather": 2 * t}, renderer="fake")

    m = measure_renderer(render, warmup=1, repeats=5, min_repeats=5, keep_frame=True)

    class Job:
        job_id, scene, renderer, size, frame, knobs, preset = "j", "s", "direct", (4, 4), None, {}, "default"
        reference = {"spp": 4, "seed": 0, "variant": "scalar_rgb"}

    row = build_row(Job(), m.frame, {}, ref_frame=m.frame, ref_prov={}, timing=m)
    assert row["time.shadow_ms"] == 120.0                       # median of 100, 130, 110, 400, 120
    assert row["time.shadow_iqr_ms"] == pytest.approx(130.0 - 110.0)
    assert row["time.gather_ms"] == 240.0 and row["time.total_ms"] == 360.0
    assert row["time.repeats"] == 5


def test_timing_repeats_config_key(tmp_path):
    from harness.batch.config import load_run_config
    from scenes.errors import ConfigError

    base = 'size = [32, 24]\n[[scenes]]\nname = "cornell"\n[renderers.direct]\n'
    p = tmp_path / "a.toml"
    p.write_text(base)
    assert load_run_config(p).timing.repeats == 5
    p.write_text(base + "[timing]\nrepeats = 3\n")
    assert load_run_config(p).timing.repeats == 3
    p.write_text(base + "[timing]\nrepeats = 0\n")
    with pytest.raises(ConfigError, match="timing.repeats"):
        load_run_config(p)
    assert load_run_config(_write(p, base)).timing.cost_batches == 2
    assert load_run_config(_write(p, base + "[timing]\ncost_batches = 1\n")).timing.cost_batches == 1
    with pytest.raises(ConfigError, match="timing.cost_batches.*below the minimum 1"):
        load_run_config(_write(p, base + "[timing]\ncost_batches = 0\n"))


def _write(p, text):
    p.write_text(text)
    return p


TWO_CAMERAS = """
name = "cams"
size = [24, 24]
[reference]
spp = 8
cache_dir = "{cache}"
[equal_quality]
max_spp = 2
[comparison]
flip = false
[[scenes]]
name = "cornell"
[[scenes]]
name = "cornell"
[scenes.camera]
position = [0.0, 1.0, 2.0]
target = [0.0, 0.0, -1.0]
fov = 70
[renderers.direct]
"""


def test_a_scene_per_camera_renders_from_that_camera(tmp_path, shared_cache):
    """``[scenes.camera]`` replaces the scene's camera: two entries of one scene are two scenes, two references."""
    from scenes.loader import load_scene

    cfg = load_run_config(write_config(tmp_path, text=TWO_CAMERAS.format(cache=shared_cache.as_posix())))
    assert cfg.scenes[0].camera is None and cfg.scenes[1].camera["fov"] == 70.0
    result = run_batch(cfg, out_dir=tmp_path / "out")
    df = result.table
    assert len(df) == 2 and df["job_id"].nunique() == 2
    moved = load_scene("cornell", size=(24, 24), camera=cfg.scenes[1].camera)
    assert [float(x) for x in moved.camera.position] == [0.0, 1.0, 2.0]
    # the two jobs saw different images: the moved camera's total differs from the default view's
    assert df["total.psnr"].nunique() == 2


@pytest.mark.parametrize("camera, key, fragment", [
    ("position = [0, 1]\ntarget = [0, 0, 0]\nfov = 60", "scenes[1].camera.position", "a list of 3 numbers"),
    ("position = [0, 1, nan]\ntarget = [0, 0, 0]\nfov = 60", "scenes[1].camera.position", "finite"),
    ("position = [0, 1, 2]\nfov = 60", "scenes[1].camera.target", "missing"),
    ("position = [0, 1, 2]\ntarget = [0, 0, 0]\nfov = 190", "scenes[1].camera.fov", "must be < 180"),
    ("position = [0, 1, 2]\ntarget = [0, 1, 2]\nfov = 60", "scenes[1].camera.target", "equals its position"),
    # the scene file's rules, with the run config's key (it used to fail later, naming the scene file)
    ("position = [0, 3, 0]\ntarget = [0, 0, 0]\nfov = 60", "scenes[1].camera.up", "parallel to the viewing"),
    ("position = [0, 1, 2]\ntarget = [0, 0, 0]\nfov = 60\nup = [0, 0, 0]", "scenes[1].camera.up", "zero-length"),
    ("position = [0, 1, 2]\ntarget = [0, 0, 0]\nfov = 60\nlens = 2", "scenes[1].camera", "unknown key 'lens'"),
])
def test_bad_scene_camera_is_a_config_error(tmp_path, camera, key, fragment):
    from scenes.errors import ConfigError

    text = TWO_CAMERAS.format(cache=tmp_path.as_posix()).replace(
        "position = [0.0, 1.0, 2.0]\ntarget = [0.0, 0.0, -1.0]\nfov = 70", camera)
    cfg = write_config(tmp_path, text=text)
    with pytest.raises(ConfigError) as ei:
        load_run_config(cfg)
    assert ei.value.key.startswith(key) and fragment in str(ei.value), str(ei.value)
    assert Path(ei.value.source).name == Path(cfg).name  # the run config, never the scene file


def test_the_same_scene_and_camera_twice_is_rejected(tmp_path):
    from scenes.errors import ConfigError

    text = TWO_CAMERAS.format(cache=tmp_path.as_posix()).replace('[[scenes]]\nname = "cornell"\n[[scenes]]', "[[scenes]]", 1)
    text = text.replace("[renderers.direct]", '[[scenes]]\nname = "cornell"\n[scenes.camera]\nposition = [0.0, 1.0, 2.0]\n'
                        'target = [0.0, 0.0, -1.0]\nfov = 70\n[renderers.direct]')
    with pytest.raises(ConfigError, match="same camera"):
        load_run_config(write_config(tmp_path, text=text))


def test_a_worker_that_reloads_the_scene_applies_the_run_configs_camera():
    """Pool/Dask workers start without the planner's scenes: jobs and scene tasks carry the camera."""
    from harness.batch.scene_tasks import SceneItem
    from harness.batch.worker import WorkerState

    cam = {"position": [0.0, 1.0, 2.0], "target": [0.0, 0.0, -1.0], "fov": 70.0}
    item = SceneItem(scene="cornell", scene_key="cornell", scene_source="cornell", size=(24, 24), frame=None,
                     scene_hash="x", reference={}, out_dir="/tmp", run_name="r", cache_dir=None, max_spp=2,
                     curve_seed=0, camera=cam)
    fresh = WorkerState()
    assert [float(x) for x in fresh.scene(item).camera.position] == [0.0, 1.0, 2.0]
    plain = WorkerState().scene(SceneItem(**{**item.__dict__, "camera": None}))
    assert [float(x) for x in plain.camera.position] != [0.0, 1.0, 2.0]


def test_interleaved_cost_columns_are_per_round_ratios_of_the_default_jobs(tmp_path, shared_cache):
    """``timing.interleaved``: cost.json holds each default job's frames; cost.vs_* are medians of per-round ratios."""
    import json
    import statistics

    text = QUICK.format(name="cost", scene="cornell", cache=shared_cache.as_posix()).replace(
        "[renderers.direct]\n[[renderers.direct.sweep]]\nshadow_map_size = [128, 256, 512]\n",
        "[timing]\nrepeats = 3\n[renderers.direct]\n[renderers.rsm]\n[[renderers.rsm.sweep]]\nsamples = [50]\n")
    result = run_batch(load_run_config(write_config(tmp_path, text=text)), out_dir=tmp_path / "out")
    refdir = result.run_dir / "references" / "cornell"
    cost = json.loads((refdir / "cost.json").read_text())
    second = json.loads((refdir / "cost.1.json").read_text())  # timing.cost_batches = 2 (the default)
    assert set(cost["frames_ms"]) == {"direct", "rsm"} and cost["rounds"] == 3 and second["rounds"] == 3
    assert (cost["batch"], second["batch"]) == (0, 1) and second["jobs"] == cost["jobs"]
    # the first batch ran before the scene's jobs, the second after them (in-process executor)
    job_times = [p.stat().st_mtime for p in (result.run_dir / "jobs").glob("*/job.json")]
    assert (refdir / "cost.json").stat().st_mtime <= min(job_times) <= max(job_times) <= (refdir / "cost.1.json").stat().st_mtime
    f = {n: cost["frames_ms"][n] + second["frames_ms"][n] for n in ("rsm", "direct")}  # pooled, batch order
    want = statistics.median(a / b for a, b in zip(f["rsm"], f["direct"]))
    df = result.table.set_index("job_id")
    row = df.loc[cost["jobs"]["rsm"]]
    per_round = [a / b for a, b in zip(f["rsm"], f["direct"])]
    assert row["cost.vs_direct"] == pytest.approx(want)
    assert row["cost.vs_direct.lo"] == pytest.approx(min(per_round)) and row["cost.vs_direct.hi"] == pytest.approx(max(per_round))
    assert int(row["cost.rounds"]) == 6 and int(row["cost.batches"]) == 2
    sweep = df[(df["renderer"] == "rsm") & (df.index != cost["jobs"]["rsm"])]
    assert len(sweep) == 1 and sweep["cost.vs_direct"].isna().all()  # only the default job is measured
    # a resumed run reuses the stored measurement (same identity): the same columns
    again = run_batch(load_run_config(write_config(tmp_path, text=text)), out_dir=tmp_path / "out")
    assert again.table.set_index("job_id").loc[cost["jobs"]["rsm"], "cost.vs_direct"] == pytest.approx(want)



def test_cost_batches_pool_their_rounds():
    """Known truth: batches of known frames pool into one median and range over every round; one batch is
    itself; a technique missing from a batch is left out of the pooled ratios rather than mispaired."""
    from harness.batch.cost import combine_batches, cost_columns

    a = {"identity": "a", "rounds": 2, "frames_ms": {"vct": [10.0, 20.0], "lrsm": [30.0, 40.0]}, "jobs": {"lrsm": "j"}}
    b = {"identity": "b", "rounds": 1, "frames_ms": {"vct": [10.0], "lrsm": [5.0]}, "jobs": {"lrsm": "j"}}
    pooled = combine_batches([a, b])  # per-round ratios 3, 2, 0.5
    assert pooled["rounds"] == 3 and pooled["batches"] == 2 and pooled["frames_ms"]["lrsm"] == [30.0, 40.0, 5.0]
    assert cost_columns(pooled, "lrsm") == {"cost.vs_vct": 2.0, "cost.vs_vct.lo": 0.5, "cost.vs_vct.hi": 3.0,
                                           "cost.rounds": 3, "cost.batches": 2}
    one = combine_batches([a])
    assert one["batches"] == 1 and one["frames_ms"] == a["frames_ms"]
    c = {"identity": "c", "rounds": 1, "frames_ms": {"vct": [10.0], "rsm": [7.0]}, "jobs": {}}
    assert set(combine_batches([a, c])["frames_ms"]) == {"vct"}
    assert combine_batches([]) == {}

def test_cost_task_on_techniques_of_known_cost(tmp_path, monkeypatch):
    """Known truth: techniques whose frames report known pass times give exactly the per-round ratios,
    their median and range, whatever the round order; a stored result with the same identity is reused."""
    import json
    from types import SimpleNamespace

    from harness.batch.cost import CostItem, cost_columns, cost_task
    from harness.batch.scene_tasks import SceneItem
    from harness.batch.worker import STATE

    class Known:
        def __init__(self, frames_ms):
            self.ms = iter(frames_ms)

        def render(self, scene, config=None):
            ms = next(self.ms)  # the frame time is the sum of its passes
            return SimpleNamespace(timings_ms={"a": ms / 4, "b": 3 * ms / 4}, total_ms=ms)

        def close(self):
            pass

    # base frames 10, 20, 10 ms; the technique 30, 40, 20 ms: per-round ratios 3, 2, 2
    monkeypatch.setitem(STATE.renderers, "vct", Known([10.0, 20.0, 10.0]))
    monkeypatch.setitem(STATE.renderers, "lrsm", Known([30.0, 40.0, 20.0]))
    scene = SceneItem(scene="cornell", scene_key="cornell", scene_source="cornell", size=(16, 16), frame=None,
                      scene_hash="h", reference={}, out_dir=str(tmp_path), run_name="r", cache_dir=None,
                      max_spp=2, curve_seed=0)
    item = CostItem(scene=scene, entries=(("vct", "j-vct", {}), ("lrsm", "j-lrsm", {"debug_dir": "x"})),
                    warmup=0, rounds=3)
    res = cost_task(item)
    assert res["frames_ms"] == {"vct": [10.0, 20.0, 10.0], "lrsm": [30.0, 40.0, 20.0]}
    cols = cost_columns(res, "lrsm")
    assert cols == {"cost.vs_vct": 2.0, "cost.vs_vct.lo": 2.0, "cost.vs_vct.hi": 3.0, "cost.rounds": 3, "cost.batches": 1}
    assert cost_columns(res, "vct") == {}  # no ratio of a base to itself
    stored = tmp_path / "r" / "references" / "cornell" / "cost.json"
    assert json.loads(stored.read_text())["identity"] == res["identity"]
    # the same identity is read back, not measured (the known renderers have no frames left)
    assert cost_task(item)["frames_ms"] == res["frames_ms"]
