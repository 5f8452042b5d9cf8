"""The gate's machine factor (``gate.machine_factor``), on a clock whose truth is known.

CI once failed an unchanged tree on ``occluder/vct cost.vs_direct`` (1.15x its baseline, twice in a row, with
every other cost ratio 0.99-1.09x its own): the CI machine weighs the passes differently from the one that
recorded the baselines.  The gate therefore divides every cost ratio by the median of measured / baseline over
the run's gated cost ratios (the machine factor M) before judging it, and gates M itself around 1.  These
tests replace the gate's frame clock by a scripted one (renders, images and quality metrics stay real), so
every ratio is known exactly:

* a machine on which every technique is 10 % dearer and one 22 % dearer passes, and M = 1.10 is reported;
  with the factor off, the same run fails on that job (so the factor is what lets it pass);
* one technique 30 % dearer on that machine still fails (1.3 / 1.1 = 1.18 > 1.15);
* a cost unit that got twice as dear (every ratio halved) fails on ``suite/machine``, not on the jobs;
* with fewer than ``MACHINE_FACTOR_MIN_JOBS`` gated ratios (an ``--only`` run of one job) no factor is used.

And the scene factor (``gate.scene_factor``): a fresh-clone CI run put every occluder ratio 19-23 % above its
baseline and Sponza's 5-7 % below with M = 1.065 (an unchanged tree; occluder/vct failed): a scene's cost unit
moves on its own.  Each scene's median shift beyond M is divided out as well and gated as ``<scene>/scene``:

* a scene whose three ratios all moved by +40 % (and another's not at all) passes with it, fails without it;
* one technique 30 % dearer inside such a scene still fails, alone;
* a scene shift beyond ``scene_tolerance`` fails on ``<scene>/scene``, not on the jobs.
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

import harness.gate.run as gate_run
from harness import cli
from harness.gate import baselines as bl
from harness.gate.suite import MACHINE_JOB, MACHINE_METRIC, SCENE_METRIC, load_suite, scene_job
from scenes.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
METRIC = "cost.vs_direct"
SCENES = ("cornell", "cornell-glossy")  # 6 gated cost ratios (lrsm, rsm, vct each), >= MACHINE_FACTOR_MIN_JOBS
ROUNDS = 2


@pytest.fixture(autouse=True)
def _scripted_machine_is_the_recorded_one(monkeypatch):
    """The scripted clock plays the machine that recorded the baselines (meta.cost_machine), so cost is judged."""
    _, meta = bl.read_baselines(ROOT / "gate" / "baselines.toml")
    recorded = meta.get(bl.COST_MACHINE_KEY, "unrecorded")
    monkeypatch.setattr(bl, "cost_machine", lambda gl_renderer: recorded)


def _suite(tmp_path, *, factor: bool = True, tol: str = "0.15", scene: bool | None = None) -> Path:
    dst = tmp_path / "gate"
    shutil.copytree(ROOT / "gate", dst)
    suite = dst / "suite.toml"
    text = suite.read_text()
    scene = factor if scene is None else scene
    for old, new in (("machine_factor = true", f"machine_factor = {'true' if factor else 'false'}"),
                     ("machine_tolerance = 0.15", f"machine_tolerance = {tol}"),
                     ("scene_factor = true", f"scene_factor = {'true' if scene else 'false'}"),
                     ("confirm_repeats = 10", "confirm_repeats = 0")):  # re-timing is tested elsewhere
        assert old in text
        text = text.replace(old, new)
    suite.write_text(text)
    return suite


def _scripted_clock(monkeypatch, suite: Path, mult: dict, *, unit_ms: float = 10.0):
    """Direct-only costs ``unit_ms``; job ``scene/tech`` costs baseline ratio x ``mult[job]`` (default 1) x 10 ms.

    ``mult[job]`` may be a list: its k-th entry is the multiplier of the job's k-th timed frame.
    """
    base, _ = bl.read_baselines(suite.parent / "baselines.toml")
    real = gate_run.frame_cost_ms
    seen: dict[str, int] = {}

    def clock(renderer, scene, knobs, clock_name):
        _, frame = real(renderer, scene, knobs, clock_name)
        job = f"{scene.name}/{renderer.name}"
        k = seen[job] = seen.get(job, -1) + 1
        if job not in base or METRIC not in base[job]:
            return unit_ms, frame  # the cost unit
        m = mult.get(job, 1.0)
        return 10.0 * base[job][METRIC][0] * (m[k] if isinstance(m, list) else m), frame

    monkeypatch.setattr(gate_run, "frame_cost_ms", clock)
    return base


def _run(suite, tmp_path, capsys, only=SCENES, *, report=False):
    pats = [a for s in only for a in ("--only", s if "/" in s else f"{s}/*")]
    rc = cli.main(["gate", str(suite), *pats, "--timing-repeats", str(ROUNDS), "--out", str(tmp_path / "out"),
                   *([] if report else ["--no-report"])])
    captured = capsys.readouterr()
    summary = json.loads((tmp_path / "out" / "gate" / "gate.json").read_text())
    checks = {(c["job"], c["metric"]): c for c in summary["checks"]}
    return rc, captured.out + captured.err, summary, checks


def _jobs(tech=("lrsm", "rsm", "vct")):
    return [f"{s}/{t}" for s in SCENES for t in tech]


def test_a_machine_shift_is_divided_out_and_reported(tmp_path, capsys, monkeypatch):
    suite = _suite(tmp_path)
    mult = {j: 1.10 for j in _jobs()}
    mult["cornell/vct"] = 1.22  # alone 22 % over its baseline: outside 15 % before the factor, 1.109 after
    base = _scripted_clock(monkeypatch, suite, mult)
    rc, out, summary, checks = _run(suite, tmp_path, capsys, report=True)
    assert summary["machine"]["factor"] == pytest.approx(1.10, rel=1e-9)
    assert summary["machine"]["jobs"] == 6
    assert rc == 0, out
    c = checks[("cornell/vct", METRIC)]
    assert c["verdict"] == "pass"
    assert c["measured"] == pytest.approx(base["cornell/vct"][METRIC][0] * 1.22 / 1.10, rel=1e-9)
    m = checks[(MACHINE_JOB, MACHINE_METRIC)]
    assert m["verdict"] == "pass" and m["baseline"] == 1.0 and m["measured"] == pytest.approx(1.10, rel=1e-9)
    assert "machine factor 1.1" in out
    page = (tmp_path / "out" / "gate" / "gate.html").read_text()
    assert "machine factor 1.1" in page and MACHINE_JOB in page
    assert f"its row as {METRIC}, the judged one as {METRIC}.judged" in page
    table = pd.read_csv(tmp_path / "out" / "gate" / "results.csv").set_index("gate.job")
    row = table.loc["cornell/vct"]  # the results table keeps the raw ratio beside the judged one and M
    assert row[METRIC] == pytest.approx(base["cornell/vct"][METRIC][0] * 1.22, rel=1e-6)
    assert row[METRIC + ".judged"] == pytest.approx(c["measured"], rel=1e-6)
    assert row[MACHINE_METRIC] == pytest.approx(1.10, rel=1e-6)


def test_without_the_factor_the_same_machine_fails(tmp_path, capsys, monkeypatch):
    suite = _suite(tmp_path, factor=False)
    mult = {j: 1.10 for j in _jobs()}
    mult["cornell/vct"] = 1.22
    _scripted_clock(monkeypatch, suite, mult)
    rc, out, summary, checks = _run(suite, tmp_path, capsys)
    assert summary["machine"] is None and (MACHINE_JOB, MACHINE_METRIC) not in checks
    assert rc == 1 and checks[("cornell/vct", METRIC)]["verdict"] == "FAIL"
    assert checks[("cornell/lrsm", METRIC)]["verdict"] == "pass"  # 1.10 is inside 15 %


def test_a_regression_on_a_shifted_machine_still_fails(tmp_path, capsys, monkeypatch):
    suite = _suite(tmp_path)
    mult = {j: 1.10 for j in _jobs()}
    mult["cornell-glossy/lrsm"] = 1.10 * 1.30  # a real +30 % regression of one job
    _scripted_clock(monkeypatch, suite, mult)
    rc, out, summary, checks = _run(suite, tmp_path, capsys)
    assert summary["machine"]["factor"] == pytest.approx(1.10, rel=1e-9)
    assert rc == 1
    failed = {k for k, c in checks.items() if c["verdict"] == "FAIL"}
    assert failed == {("cornell-glossy/lrsm", METRIC)}


def test_a_dearer_cost_unit_fails_on_the_machine_factor(tmp_path, capsys, monkeypatch):
    suite = _suite(tmp_path)
    _scripted_clock(monkeypatch, suite, {}, unit_ms=20.0)  # direct-only renders twice: every ratio halves
    rc, out, summary, checks = _run(suite, tmp_path, capsys)
    assert summary["machine"]["factor"] == pytest.approx(0.5, rel=1e-9)
    assert rc == 1
    failed = {k for k, c in checks.items() if c["verdict"] == "FAIL"}
    assert failed == {(MACHINE_JOB, MACHINE_METRIC)}  # each job's judged ratio equals its baseline


def test_a_drop_that_only_the_factor_puts_outside_is_retimed(tmp_path, capsys, monkeypatch):
    """Re-timing is decided after every scene is timed, on the ratio the verdict judges (divided by M).

    On a machine 12 % dearer, a momentary drop of cornell/rsm to 1.12 x (1 - tol - 3 %) of its baseline (tol: its
    recorded tolerance, 18 % on this machine) is inside the tolerance raw but outside it after the factor: it must
    be re-timed (and then passes), not failed on its first rounds.
    """
    suite = _suite(tmp_path)
    text = suite.read_text().replace("confirm_repeats = 0", "confirm_repeats = 3")
    suite.write_text(text)
    tol = bl.read_baselines(suite.parent / "baselines.toml")[0]["cornell/rsm"][METRIC][1].rel
    drop = 1.12 * (1.0 - tol - 0.03)
    assert abs(drop - 1.0) < tol < abs(drop / 1.12 - 1.0)  # inside raw, outside once the factor is divided out
    mult = {j: 1.12 for j in _jobs()}
    mult["cornell/rsm"] = [drop] * ROUNDS + [1.12] * 3
    base = _scripted_clock(monkeypatch, suite, mult)
    rc, out, summary, checks = _run(suite, tmp_path, capsys)
    assert rc == 0, out
    assert summary["machine"]["factor"] == pytest.approx(1.12, rel=1e-9)
    assert set(summary["retimed"]) == {"cornell/lrsm", "cornell/rsm", "cornell/vct"}  # its scene, interleaved
    r = summary["retimed"]["cornell/rsm"]
    assert r["first"] == pytest.approx(base["cornell/rsm"][METRIC][0] * drop, rel=1e-9) and r["rounds_judged"] == 3
    assert checks[("cornell/rsm", METRIC)]["measured"] == pytest.approx(base["cornell/rsm"][METRIC][0], rel=1e-9)
    assert "re-timed cornell/rsm" in out


def test_too_few_cost_ratios_use_no_factor(tmp_path, capsys, monkeypatch):
    suite = _suite(tmp_path)
    base = _scripted_clock(monkeypatch, suite, {"cornell/lrsm": 1.10})
    rc, out, summary, checks = _run(suite, tmp_path, capsys, only=("cornell/lrsm",))
    assert summary["machine"] is None and "machine factor" not in out
    assert rc == 0  # judged raw: 1.10x its baseline, inside 15 %
    assert checks[("cornell/lrsm", METRIC)]["measured"] == pytest.approx(base["cornell/lrsm"][METRIC][0] * 1.10,
                                                                         rel=1e-9)


def test_on_another_machine_cost_is_not_comparable_and_quality_still_gates(tmp_path, capsys, monkeypatch):
    """Cost baselines hold only on the machine in meta.cost_machine: on a software rasterizer the CPU
    reweighs the passes (an unchanged tree: cornell/lrsm 9.38 -> 5.59 x direct-only on an AMD EPYC, with the
    machine factor divided out).  On another machine every cost check is shown, not judged."""
    suite = _suite(tmp_path)
    _, meta = bl.read_baselines(suite.parent / "baselines.toml")
    recorded = meta[bl.COST_MACHINE_KEY]
    monkeypatch.setattr(bl, "cost_machine", lambda gl_renderer: "softpipe on a CPU of another generation")
    mult = {j: 2.0 for j in _jobs()}
    mult["cornell/lrsm"] = 0.5  # far outside 15 % either way, and a machine factor of 2
    _scripted_clock(monkeypatch, suite, mult)
    rc, out, summary, checks = _run(suite, tmp_path, capsys)
    assert rc == 0, out
    costs = {k: c for k, c in checks.items() if k[1] == METRIC}
    assert len(costs) == 6 and {c["verdict"] for c in costs.values()} == {"not comparable"}
    assert summary["machine"] is None and summary["retimed"] == {}  # neither divided out nor re-timed
    assert (MACHINE_JOB, MACHINE_METRIC) not in checks
    quality = [c for k, c in checks.items() if k[1] != METRIC]
    assert quality and all(c["verdict"] in ("pass", "improved") for c in quality)  # still judged
    assert recorded in out and "softpipe on a CPU of another generation" in out
    assert "bench/gate_cost_baselines.py" in out and "6 cost checks not comparable" in out
    assert any(recorded in w for w in summary["warnings"])


def test_a_quality_regression_fails_on_another_machine(tmp_path, capsys, monkeypatch):
    suite = _suite(tmp_path)
    monkeypatch.setattr(bl, "cost_machine", lambda gl_renderer: "another machine")
    _scripted_clock(monkeypatch, suite, {})
    rc = cli.main(["gate", str(suite), "--only", "cornell/lrsm", "--set", "lrsm.max_steps=1", "--timing-repeats", "1",
                   "--out", str(tmp_path / "out"), "--no-report"])
    out = capsys.readouterr().out
    assert rc == 1 and "GATE FAILED" in out and "total.relmse" in out


def test_update_records_this_machine_and_a_legacy_file_is_judged(tmp_path, capsys, monkeypatch):
    suite = _suite(tmp_path)
    path = suite.parent / "baselines.toml"
    monkeypatch.setattr(bl, "cost_machine", lambda gl_renderer: "llvmpipe on the machine of this test")
    _scripted_clock(monkeypatch, suite, {})
    assert cli.main(["gate", str(suite), "--only", "cornell/lrsm", "--only", "cornell/direct", "--update",
                     "--timing-repeats", "1", "--out", str(tmp_path / "out"), "--no-report"]) == 0
    capsys.readouterr()
    _, meta = bl.read_baselines(path)
    assert meta[bl.COST_MACHINE_KEY] == "llvmpipe on the machine of this test"
    # a file from before cost_machine existed (no key) is judged as it always was: a +50 % cost fails
    base, meta = bl.read_baselines(path)
    meta.pop(bl.COST_MACHINE_KEY)
    path.write_text(bl.render_baselines(base, meta=meta))
    _scripted_clock(monkeypatch, suite, {"cornell/lrsm": 1.5})
    rc, out, summary, checks = _run(suite, tmp_path, capsys, only=("cornell/lrsm",))
    assert rc == 1 and checks[("cornell/lrsm", METRIC)]["verdict"] == "FAIL"


@pytest.mark.parametrize("key, value, fragment", [("machine_factor", "1", "true or false"),
                                                  ("machine_tolerance", "0", "between 0 and 1"),
                                                  ("machine_tolerance", "1.5", "between 0 and 1")])
def test_machine_keys_are_validated(tmp_path, key, value, fragment):
    suite = _suite(tmp_path)
    text = suite.read_text()
    text = text.replace("machine_factor = true", f"machine_factor = {value}") if key == "machine_factor" else \
        text.replace("machine_tolerance = 0.15", f"machine_tolerance = {value}")
    suite.write_text(text)
    with pytest.raises(ConfigError) as e:
        load_suite(suite)
    assert f"gate.{key}" in str(e.value) and fragment in str(e.value)


SCENES3 = SCENES + ("occluder",)  # three scenes: M is the unmoved majority's shift


def _jobs3():
    return [f"{s}/{t}" for s in SCENES3 for t in ("lrsm", "rsm", "vct")]


def test_a_scene_whose_cost_unit_moved_is_divided_out(tmp_path, capsys, monkeypatch):
    mult = {j: (1.22 if j.startswith("cornell/") else 1.0) for j in _jobs3()}
    suite = _suite(tmp_path)
    base = _scripted_clock(monkeypatch, suite, mult)
    rc, out, summary, checks = _run(suite, tmp_path, capsys, only=SCENES3, report=True)
    m = summary["machine"]
    assert m["factor"] == pytest.approx(1.0, rel=1e-9)  # the median of (1 x 6, 1.22 x 3)
    assert m["scenes"]["cornell"] == {"factor": pytest.approx(1.22, rel=1e-9), "jobs": 3}
    assert m["scenes"]["occluder"]["factor"] == pytest.approx(1.0, rel=1e-9)
    assert rc == 0, out
    for j in _jobs3():  # each judged ratio equals its baseline: the scene's shift was its cost unit's
        assert checks[(j, METRIC)]["measured"] == pytest.approx(base[j][METRIC][0], rel=1e-9)
    sc = checks[(scene_job("cornell"), SCENE_METRIC)]
    assert sc["verdict"] == "pass" and sc["baseline"] == 1.0 and sc["measured"] == pytest.approx(1.22)
    assert "scene factor cornell 1.22" in out
    assert "each also divided by its scene" in (tmp_path / "out" / "gate" / "gate.html").read_text()
    row = pd.read_csv(tmp_path / "out" / "gate" / "results.csv").set_index("gate.job").loc["cornell/vct"]
    assert row[SCENE_METRIC] == pytest.approx(1.22, rel=1e-6)
    # with the machine factor alone the same run fails on cornell's three jobs (1.22 > 1.15)
    suite2 = _suite(tmp_path / "off", scene=False)
    _scripted_clock(monkeypatch, suite2, mult)
    rc2, _, summary2, checks2 = _run(suite2, tmp_path / "off", capsys, only=SCENES3)
    assert rc2 == 1 and summary2["machine"]["scenes"] == {}
    assert {k for k, c in checks2.items() if c["verdict"] == "FAIL"} == {(f"cornell/{t}", METRIC)
                                                                         for t in ("lrsm", "rsm", "vct")}


def test_a_regression_inside_a_shifted_scene_still_fails(tmp_path, capsys, monkeypatch):
    mult = {j: (1.20 if j.startswith("cornell/") else 1.0) for j in _jobs()}
    mult["cornell/lrsm"] = 1.20 * 1.30  # a real +30 % regression in the scene whose unit moved
    suite = _suite(tmp_path)
    _scripted_clock(monkeypatch, suite, mult)
    rc, out, summary, checks = _run(suite, tmp_path, capsys)
    assert summary["machine"]["scenes"]["cornell"]["factor"] == pytest.approx(1.20 / 1.10, rel=1e-9)
    assert rc == 1
    assert {k for k, c in checks.items() if c["verdict"] == "FAIL"} == {("cornell/lrsm", METRIC)}
    assert checks[("cornell/lrsm", METRIC)]["measured"] / checks[("cornell/lrsm", METRIC)]["baseline"] \
        == pytest.approx(1.30, rel=1e-9)


def test_a_scene_shift_beyond_its_tolerance_fails_on_the_scene(tmp_path, capsys, monkeypatch):
    mult = {j: (1.30 if j.startswith("cornell/") else 1.0) for j in _jobs3()}
    suite = _suite(tmp_path)
    _scripted_clock(monkeypatch, suite, mult)
    rc, out, summary, checks = _run(suite, tmp_path, capsys, only=SCENES3)
    assert rc == 1  # M = 1: cornell's cost unit moved by 30 %, beyond 25 %
    assert {k for k, c in checks.items() if c["verdict"] == "FAIL"} == {(scene_job("cornell"), SCENE_METRIC)}


@pytest.mark.parametrize("edit, key, fragment", [
    (("scene_factor = true", "scene_factor = 2"), "gate.scene_factor", "true or false"),
    (("scene_tolerance = 0.25", "scene_tolerance = 0"), "gate.scene_tolerance", "between 0 and 1"),
    (("machine_factor = true", "machine_factor = false"), "gate.scene_factor", "relative to the machine factor"),
])
def test_scene_keys_are_validated(tmp_path, edit, key, fragment):
    suite = _suite(tmp_path)
    suite.write_text(suite.read_text().replace(*edit))
    with pytest.raises(ConfigError) as e:
        load_suite(suite)
    assert key in str(e.value) and fragment in str(e.value)
