"""Placement knobs (harness/report/pooling.py): jobs that differ only in VCT's grid_phase are one
configuration for the claims -- their mean, with an interval covering every placement's -- so a sweep
over placements can neither be cherry-picked ("best of the sweep") nor hide its spread."""
from __future__ import annotations

import pytest

from harness.report.claims import evaluate_claims
from harness.report.pooling import placement_knobs, pool_placements


def _vct(phase, rel, lo, hi, preset="default", scene="cornell", **extra):
    return {"scene": scene, "renderer": "vct", "preset": preset, "cfg.grid_phase": phase, "cfg.cones": 9,
            "total.relmse": rel, "total.relmse.lo": lo, "total.relmse.hi": hi, "total.ssim": 0.9,
            "job_id": f"{scene}-vct-{preset}-{phase}", **extra}


def test_vct_and_lrsm_declare_their_placements_and_others_nothing():
    assert placement_knobs("vct") == ("grid_phase",)
    assert placement_knobs("lrsm") == ("march_phase",)
    assert placement_knobs("rsm") == () and placement_knobs("direct") == ()
    assert placement_knobs("no-such-technique") == ()


def test_placements_pool_to_their_mean_with_the_union_of_their_intervals():
    rows = [_vct(0, 0.010, 0.009, 0.011), {"scene": "cornell", "renderer": "lrsm", "total.relmse": 0.02},
            _vct(1, 0.030, 0.028, 0.032), _vct(2, 0.050, 0.047, 0.053),
            dict(_vct(0, 0.008, 0.007, 0.009, preset="tuned"), **{"cfg.cones": 16}),  # other knobs: kept apart
            _vct(1, 0.012, 0.011, 0.013, cones_note=1, scene="sponza")]
    out = pool_placements(rows)
    assert [r.get("renderer") for r in out] == ["vct", "lrsm", "vct", "vct"]
    p = out[0]
    assert p["total.relmse"] == pytest.approx(0.030)
    assert (p["total.relmse.lo"], p["total.relmse.hi"]) == (0.009, 0.053)
    assert p["placements"] == 3 and p["placements.knobs"] == "grid_phase"
    assert p["cfg.grid_phase"] == 0 and p["job_id"] == "cornell-vct-default-0"
    assert out[1] is rows[1] and out[2] is rows[4] and out[3] is rows[5]  # groups of one: untouched
    # a run's sweep points carry no preset label, its base job "default": one configuration all the same
    swept = [_vct(0, 0.010, 0.009, 0.011), dict(_vct(1, 0.030, 0.028, 0.032), preset=""),
             dict(_vct(2, 0.050, 0.047, 0.053), preset="")]
    (one,) = pool_placements(swept)
    assert one["placements"] == 3 and one["preset"] == "default" and one["total.relmse"] == pytest.approx(0.03)
    # rows that do not record the placement knob, or two rows at one placement, are no placement sweep
    bare = [{k: v for k, v in r.items() if k != "cfg.grid_phase"} for r in rows[:3]]
    assert len(pool_placements(bare)) == 3
    assert len(pool_placements([rows[0], dict(rows[0], preset="tuned")])) == 2
    # a knob other than the placement separates configurations
    other = dict(rows[2], **{"cfg.cones": 16})
    assert len(pool_placements([rows[0], other])) == 2


def test_the_vct_claim_judges_the_pooled_placements_not_the_best_one():
    lrsm = {"scene": "cornell", "renderer": "lrsm", "preset": "default", "total.relmse": 0.020,
            "total.relmse.lo": 0.019, "total.relmse.hi": 0.021, "total.ssim": 0.9}
    placements = [_vct(0, 0.010, 0.009, 0.011), _vct(1, 0.030, 0.028, 0.032), _vct(2, 0.050, 0.047, 0.053)]
    alone = evaluate_claims([lrsm, placements[0]])[1]
    pooled = evaluate_claims([lrsm, *placements])[1]
    # placement 0 alone: VCT clearly better (LRSM's relMSE 2x VCT's, intervals apart) -> not similar
    assert alone.verdict == "not supported"
    # pooled: VCT 0.03 [0.009, 0.053]; LRSM's 0.020 lies inside -> the interval decides nothing
    assert pooled.verdict == "not distinguishable"
    assert "0.03 [0.009, 0.053]" in pooled.measured and "0.01 " not in pooled.measured
    assert "VCT: mean of 3 grid_phase placements, interval spanning them" in pooled.measured
    assert "placements" not in alone.measured
    # a pooled LRSM side is said too
    lrsm_phases = [dict(lrsm, **{"cfg.march_phase": p, "total.relmse": v}) for p, v in ((0.0, 0.02), (0.5, 0.04))]
    both = evaluate_claims([*lrsm_phases, *placements])[1]
    assert "LRSM: mean of 2 march_phase placements, interval spanning them" in both.measured
    assert "VCT: mean of 3 grid_phase placements" in both.measured


def test_the_at_a_glance_table_scores_placements_by_their_mean_not_the_luckiest():
    """The report's "best configuration per scene and technique" pools a placement sweep as the claims
    do: in the default run VCT's best row on occluder, leak-window and Sponza had been a lucky grid
    placement (occluder 0.001497 at grid_phase 1 against 0.001605 over the four)."""
    from types import SimpleNamespace

    from harness.report.model import JobView
    from harness.report.pages import _best_table

    def job(row):
        cfg = {k[4:]: v for k, v in row.items() if k.startswith("cfg.")}
        return JobView(job_id=row["job_id"], scene=row["scene"], renderer=row["renderer"], row=row, config=cfg,
                       folder=None)

    default = [_vct(p, rel, rel * 0.9, rel * 1.1) for p, rel in enumerate((0.03, 0.01, 0.05, 0.05))]  # mean 0.035
    for tuned_rel, want_rel, want_note in ((0.02, "0.02", None), (0.04, "0.035", "(mean of 4 placements of grid_phase)")):
        tuned = dict(_vct(0, tuned_rel, tuned_rel * 0.9, tuned_rel * 1.1, preset="tuned"), **{"cfg.cones": 16})
        rows = default + [tuned]
        model = SimpleNamespace(rows=rows, jobs=[job(r) for r in rows])
        cols, out = _best_table(model)
        (best,) = out
        assert best["n"] == 2  # two configurations: the default (four placements) and the tuned preset
        assert best["cells"][cols.index("total.relmse")] == want_rel  # never 0.01, the luckiest placement
        if want_note:
            assert best["config"].endswith(want_note) and "grid_phase" not in best["config"].split(" (")[0]
            assert best["href"].endswith("cornell-vct-default-0.html")
        else:
            assert "cones=16" in best["config"] and "mean of" not in best["config"]
