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
from harness.gate.suite import MACHINE_JOB, MACHINE_METRIC, load_suite
from scenes.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
METRIC = "cost.vs_direct"
SCENES = ("cornell", "cornell-glossy")  # 6 gated cost ratios (lrsm, rsm, vct each), >= MACHINE_FACTOR_MIN_JOBS
ROUNDS = 2


def _suite(tmp_path, *, factor: bool = True, tol: str = "0.15") -> Path:
    dst = tmp_path / "gate"
    shutil.copytree(ROOT / "gate", dst)
    suite = dst / "suite.toml"
    text = suite.read_text()
    for old, new in (("machine_factor = true", f"machine_factor = {'true' if factor else 'false'}"),
                     ("machine_tolerance = 0.15", f"machine_tolerance = {tol}"),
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

    On a machine 12 % dearer, a momentary 0.92x of cornell/rsm's baseline is inside 15 % raw but 0.82x after
    the factor: it must be re-timed (and then passes), not failed on its first rounds.
    """
    suite = _suite(tmp_path)
    text = suite.read_text().replace("confirm_repeats = 0", "confirm_repeats = 3")
    suite.write_text(text)
    mult = {j: 1.12 for j in _jobs()}
    mult["cornell/rsm"] = [0.92] * ROUNDS + [1.12] * 3
    base = _scripted_clock(monkeypatch, suite, mult)
    rc, out, summary, checks = _run(suite, tmp_path, capsys)
    assert rc == 0, out
    assert summary["machine"]["factor"] == pytest.approx(1.12, rel=1e-9)
    assert set(summary["retimed"]) == {"cornell/lrsm", "cornell/rsm", "cornell/vct"}  # its scene, interleaved
    r = summary["retimed"]["cornell/rsm"]
    assert r["first"] == pytest.approx(base["cornell/rsm"][METRIC][0] * 0.92, rel=1e-9) and r["rounds_judged"] == 3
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
