"""bench/gate_cost_baselines.py: cost baselines as the median over separate processes.

The processes are replaced by scripted ones (known ratios), so the test checks what the script writes:
the per-job median into the cost metric of the baseline file with a tolerance no narrower than 1.5x its
largest between-process deviation, every other value and tolerance kept, and its refusal of fewer than three
processes; ``lrsm gate --update`` keeps such a wider cost tolerance.
"""
from __future__ import annotations

import importlib.util
import shutil
from pathlib import Path

import pytest

from harness.gate import baselines as bl

ROOT = Path(__file__).resolve().parent.parent
METRIC = "cost.vs_direct"


def _module():
    spec = importlib.util.spec_from_file_location("gate_cost_baselines", ROOT / "bench" / "gate_cost_baselines.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_median_of_the_processes_is_written_and_nothing_else(tmp_path, monkeypatch, capsys):
    gate = tmp_path / "gate"
    shutil.copytree(ROOT / "gate", gate)
    before, _ = bl.read_baselines(gate / "baselines.toml")
    costs = {job: m[METRIC][0] for job, m in before.items() if METRIC in m}
    assert len(costs) >= 9
    factors = iter([0.9, 1.3, 1.0, 1.1, 0.95])  # process k records every ratio x factors[k]; median 1.0
    mod = _module()

    def scripted(suite_file, work):
        f = next(factors)
        return {j: v * f for j, v in costs.items()}, "llvmpipe on the test's CPU"

    monkeypatch.setattr(mod, "one_process", scripted)
    assert mod.main(["--suite", str(gate / "suite.toml"), "--processes", "5", "--write"]) == 0
    out = capsys.readouterr().out
    after, _ = bl.read_baselines(gate / "baselines.toml")
    assert set(after) == set(before)
    for job, metrics in before.items():
        for m, (value, tol) in metrics.items():
            got, got_tol = after[job][m]
            if m == METRIC:
                assert got == pytest.approx(value, rel=1e-5)  # the median process (x 1.0), 6 digits
                # the x1.3 process is 30 % from the median: the tolerance becomes 1.5 x 30 % = 45 %
                assert (got_tol.better, got_tol.abs, got_tol.rel) == (tol.better, tol.abs, 0.45)
            else:
                assert got_tol == tol
                assert got == value or (got != got and value != value)  # NaN stays NaN
    assert "| median | spread | max dev |" in out and "30.0%" in out  # the x1.3 process: 30 % from the median
    _, meta = bl.read_baselines(gate / "baselines.toml")
    assert meta[bl.COST_MACHINE_KEY] == "llvmpipe on the test's CPU"  # the costs hold on that machine only
    assert "measured on: llvmpipe on the test's CPU" in out


def test_processes_on_different_machines_are_refused(tmp_path, monkeypatch):
    gate = tmp_path / "gate"
    shutil.copytree(ROOT / "gate", gate)
    before = (gate / "baselines.toml").read_text()
    machines = iter(["machine A", "machine B", "machine A"])
    mod = _module()
    monkeypatch.setattr(mod, "one_process", lambda suite_file, work: ({"cornell/lrsm": 1.0}, next(machines)))
    with pytest.raises(SystemExit, match="different machines"):
        mod.main(["--suite", str(gate / "suite.toml"), "--processes", "3", "--write"])
    assert (gate / "baselines.toml").read_text() == before  # nothing written


def test_fewer_than_three_processes_are_refused(tmp_path):
    with pytest.raises(SystemExit):
        _module().main(["--suite", str(ROOT / "gate" / "suite.toml"), "--processes", "2"])


def test_the_tolerance_is_the_suites_unless_the_processes_spread_wider():
    mod = _module()
    assert mod.noise_rel(0.05, 0.15) == 0.15          # 1.5 x 5 % = 7.5 %: the suite's 15 % stands
    assert mod.noise_rel(0.10, 0.15) == 0.15          # exactly 15 %
    assert mod.noise_rel(0.129, 0.15) == 0.20         # 19.35 % rounded up to a whole per cent
    assert mod.noise_rel(0.145, 0.15) == 0.22


def test_gate_update_keeps_a_wider_recorded_cost_tolerance():
    from harness.gate.run import _kept_cost_tolerance
    from harness.gate.suite import load_suite
    from harness.gate.verdict import Tolerance

    suite = load_suite(ROOT / "gate" / "suite.toml")
    fresh = Tolerance("either", rel=0.15)
    assert _kept_cost_tolerance(suite, METRIC, fresh, (3.0, Tolerance("either", rel=0.22))).rel == 0.22
    assert _kept_cost_tolerance(suite, METRIC, fresh, (3.0, Tolerance("either", rel=0.10))).rel == 0.15
    assert _kept_cost_tolerance(suite, METRIC, fresh, None) is fresh
    other = Tolerance("lower", abs=1e-3)
    assert _kept_cost_tolerance(suite, "total.relmse", other, (0.1, Tolerance("lower", rel=0.5))) is other
