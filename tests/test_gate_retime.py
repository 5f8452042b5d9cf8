"""The gate's cost re-timing (``gate.confirm_repeats``), on a clock whose truth is known.

CI once failed an unchanged tree on one cost ratio (``cornell/rsm`` +16 %: a load spike on the shared
machine).  A cost outside its tolerance is therefore re-timed once with fresh rounds, and those are judged.
These tests replace the gate's frame clock by a scripted one (the renders, images and quality metrics stay
real), so the ratio of every round is known exactly:

* a spike in the first rounds only is re-timed and passes, and the first ratio is reported;
* a regression in every round fails after the re-timing (it is not forgiven);
* a cost inside its tolerance is not re-timed (the gate does not get slower);
* ``confirm_repeats = 0`` turns the re-timing off.
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

import harness.gate.run as gate_run
from harness import cli
from harness.gate import baselines as bl
from harness.gate.suite import load_suite
from scenes.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
JOB = "cornell/lrsm"
METRIC = "cost.vs_direct"
FIRST, CONFIRM = 2, 4  # timed rounds, re-timing rounds (small: every round renders 64x64 for real)


@pytest.fixture(autouse=True)
def _scripted_machine_is_the_recorded_one(monkeypatch):
    """The scripted clock plays the machine that recorded the baselines (meta.cost_machine), so cost is judged."""
    _, meta = bl.read_baselines(ROOT / "gate" / "baselines.toml")
    recorded = meta.get(bl.COST_MACHINE_KEY, "unrecorded")
    monkeypatch.setattr(bl, "cost_machine", lambda gl_renderer: recorded)


def _suite(tmp_path, confirm: int) -> Path:
    dst = tmp_path / "gate"
    shutil.copytree(ROOT / "gate", dst)
    suite = dst / "suite.toml"
    text = suite.read_text()
    assert "confirm_repeats = 10" in text
    suite.write_text(text.replace("confirm_repeats = 10", f"confirm_repeats = {confirm}"))
    return suite


def _baseline(suite: Path) -> float:
    base, _ = bl.read_baselines(suite.parent / "baselines.toml")
    return base[JOB][METRIC][0]


def _scripted_clock(monkeypatch, ratios: list[float]):
    """Frame costs: direct-only 10 ms; the LRSM job ``ratios[k] * 10`` ms at its k-th timed frame."""
    real = gate_run.frame_cost_ms
    seen = {"lrsm": 0, "direct": 0}

    def clock(renderer, scene, knobs, clock_name):
        _, frame = real(renderer, scene, knobs, clock_name)
        kind = "lrsm" if "lrsm" in type(renderer).__name__.lower() else "direct"
        k = seen[kind]
        seen[kind] += 1
        return (10.0 * ratios[k] if kind == "lrsm" else 10.0), frame

    monkeypatch.setattr(gate_run, "frame_cost_ms", clock)
    return seen


def _run(suite, tmp_path, capsys, *, report: bool = False):
    rc = cli.main(["gate", str(suite), "--only", JOB, "--timing-repeats", str(FIRST),
                   "--out", str(tmp_path / "out"), *([] if report else ["--no-report"])])
    captured = capsys.readouterr()
    summary = json.loads((tmp_path / "out" / "gate" / "gate.json").read_text())
    check = next(c for c in summary["checks"] if c["job"] == JOB and c["metric"] == METRIC)
    return rc, captured.out + captured.err, summary, check


def test_a_spike_in_the_first_rounds_is_retimed_and_passes(tmp_path, capsys, monkeypatch):
    suite = _suite(tmp_path, CONFIRM)
    b = _baseline(suite)
    seen = _scripted_clock(monkeypatch, [1.5 * b] * FIRST + [1.02 * b] * CONFIRM)
    rc, out, summary, check = _run(suite, tmp_path, capsys, report=True)
    assert seen == {"lrsm": FIRST + CONFIRM, "direct": FIRST + CONFIRM}
    assert rc == 0, out
    assert check["verdict"] == "pass"
    assert check["measured"] == pytest.approx(1.02 * b, rel=1e-9)  # the re-timed rounds are judged
    assert set(summary["retimed"]) == {JOB}  # the cost unit (cornell/direct) was re-timed too, but has no ratio
    r = summary["retimed"][JOB]
    assert r == {"first": pytest.approx(1.5 * b, rel=1e-9), "rounds_first": FIRST,
                 "judged": pytest.approx(1.02 * b, rel=1e-9), "rounds_judged": CONFIRM}
    assert f"re-timed {JOB}" in out and "fresh rounds" in out
    page = (tmp_path / "out" / "gate" / "gate.html").read_text()  # the gate's page says it too
    assert f"cost of {JOB} re-timed" in page and f"over {CONFIRM} fresh rounds" in page


def test_a_regression_in_every_round_fails_after_retiming(tmp_path, capsys, monkeypatch):
    suite = _suite(tmp_path, CONFIRM)
    b = _baseline(suite)
    seen = _scripted_clock(monkeypatch, [1.3 * b] * (FIRST + CONFIRM))
    rc, out, summary, check = _run(suite, tmp_path, capsys)
    assert seen["lrsm"] == FIRST + CONFIRM
    assert rc == 1 and "GATE FAILED" in out
    assert check["verdict"] == "FAIL" and check["measured"] == pytest.approx(1.3 * b, rel=1e-9)
    assert summary["retimed"][JOB]["first"] == pytest.approx(1.3 * b, rel=1e-9)


def test_a_cost_inside_its_tolerance_is_not_retimed(tmp_path, capsys, monkeypatch):
    suite = _suite(tmp_path, CONFIRM)
    b = _baseline(suite)
    seen = _scripted_clock(monkeypatch, [1.1 * b] * (FIRST + CONFIRM))  # tolerance 15 %
    rc, out, summary, check = _run(suite, tmp_path, capsys)
    assert seen["lrsm"] == FIRST
    assert rc == 0 and check["verdict"] == "pass" and summary["retimed"] == {}
    assert "re-timed" not in out


def test_confirm_repeats_zero_fails_on_the_first_measurement(tmp_path, capsys, monkeypatch):
    suite = _suite(tmp_path, 0)
    b = _baseline(suite)
    seen = _scripted_clock(monkeypatch, [1.5 * b] * FIRST + [1.0 * b] * CONFIRM)
    rc, out, summary, check = _run(suite, tmp_path, capsys)
    assert seen["lrsm"] == FIRST
    assert rc == 1 and check["verdict"] == "FAIL" and summary["retimed"] == {}


def test_confirm_repeats_is_validated(tmp_path):
    suite = _suite(tmp_path, 1)
    with pytest.raises(ConfigError) as e:
        load_suite(suite)
    assert "gate.confirm_repeats" in str(e.value) and ">= 2" in str(e.value)
    assert load_suite(_suite(tmp_path / "b", 10)).confirm_repeats == 10


def test_jobs_of_one_technique_on_a_scene_time_on_their_own_renderers(monkeypatch):
    """Two gate jobs of one technique on a scene (a sweep: 5 and 8 layers) rendered round-robin on one renderer
    reallocate its arrays at every switch (on llvmpipe the default LRSM's layers pass took 216 ms next to an
    8-layer configuration and ~55 ms alone); each gets its own instance, a lone technique the shared one."""
    from types import SimpleNamespace

    from harness.batch import worker

    asked = []
    monkeypatch.setattr(worker.STATE, "renderer", lambda name, instance="": asked.append((name, instance)) or name)
    monkeypatch.setattr(worker, "confined_knobs", lambda job, folder: {})
    monkeypatch.setattr(gate_run, "frame_cost_ms", lambda renderer, scene, knobs, clock: (1.0, None))
    jobs = [SimpleNamespace(renderer="lrsm", job_id="a"), SimpleNamespace(renderer="lrsm", job_id="b"),
            SimpleNamespace(renderer="vct", job_id="c")]
    store = SimpleNamespace(job_dir=lambda job_id: None)
    got = gate_run._time_rounds(jobs, None, 2, suite=SimpleNamespace(cost_clock="cpu"), store=store,
                                name_of={j.job_id: j.job_id for j in jobs}, errors={})
    assert got == {"a": [1.0, 1.0], "b": [1.0, 1.0], "c": [1.0, 1.0]}
    assert set(asked) == {("lrsm", "a"), ("lrsm", "b"), ("vct", "")}
