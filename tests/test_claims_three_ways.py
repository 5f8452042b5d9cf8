"""Claims shown three ways (harness/report/claims.py, issue 16): paper-literal, default and tuned
presets on the metrics each claim judges (total relMSE with its scale-fitted value; the leak claim's
leaked light and blocked fraction), with intervals, from preset-labelled rows."""
from __future__ import annotations

from harness.report.claims import evaluate_claims


def _row(scene, renderer, preset, rel, fit, ssim=0.9):
    return {"scene": scene, "renderer": renderer, "preset": preset, "indirect.relmse": 10 * rel,
            "indirect.relmse_scaled": 10 * fit, "total.relmse": rel, "total.relmse_scaled": fit, "total.ssim": ssim}


def test_vct_claim_lists_paper_default_and_tuned():
    rows = [_row("cornell", "lrsm", "paper", 0.0537, 0.02), _row("cornell", "lrsm", "default", 0.009, 0.008),
            _row("cornell", "lrsm", "tuned", 0.006, 0.005),
            _row("cornell", "vct", "default", 0.0122, 0.0077), _row("cornell", "vct", "tuned", 0.0079, 0.0075)]
    vct = evaluate_claims(rows)[1]
    assert "three ways" in vct.measured
    # VCT has no paper preset: its default stands in
    assert "paper: total.relmse 0.0537 vs 0.0122 (scale-fitted 0.02 vs 0.0077) (VCT: its default, no paper preset run)" \
        in vct.measured
    assert "default: total.relmse 0.009 vs 0.0122" in vct.measured
    assert "tuned: total.relmse 0.006 vs 0.0079 (scale-fitted 0.005 vs 0.0075);" not in vct.measured
    assert vct.measured.rstrip().endswith("tuned: total.relmse 0.006 vs 0.0079 (scale-fitted 0.005 vs 0.0075)]")


def test_default_numbers_are_never_shown_under_another_presets_name():
    # a run of the defaults only (every row labelled "default"): no paper or tuned job, so no three ways
    rows = [_row("cornell", "lrsm", "default", 0.009, 0.008), _row("cornell", "vct", "default", 0.0122, 0.0077)]
    vct = evaluate_claims(rows)[1]
    assert "three ways" not in vct.measured and "paper:" not in vct.measured and "tuned:" not in vct.measured
    # LRSM ran paper but neither ran tuned: paper shown (VCT's default stands in, said), tuned left out
    rows.append(_row("cornell", "lrsm", "paper", 0.0537, 0.02))
    vct = evaluate_claims(rows)[1]
    assert "paper: total.relmse 0.0537 vs 0.0122 (scale-fitted 0.02 vs 0.0077) (VCT: its default, no paper preset run)" \
        in vct.measured
    assert "tuned:" not in vct.measured
    # only VCT ran a tuned job: LRSM's default stands in, said
    rows.append(_row("cornell", "vct", "tuned", 0.0079, 0.0075))
    assert "tuned: total.relmse 0.009 vs 0.0079 (scale-fitted 0.008 vs 0.0075) (LRSM: its default, no tuned preset run)" \
        in evaluate_claims(rows)[1].measured


def test_unlabelled_rows_keep_the_old_text():
    rows = [_row("cornell", "lrsm", "", 0.009, 0.008), _row("cornell", "vct", "", 0.0122, 0.0077)]
    assert "three ways" not in evaluate_claims(rows)[1].measured


def test_a_preset_equal_to_the_defaults_is_the_default_job_and_says_so():
    """The run renders a preset whose knobs equal the defaults once (harness/batch/config.py merges them);
    the default job carries it in ``preset.aliases`` and stands for it, labelled as such."""
    rows = [_row("cornell", "lrsm", "default", 0.009, 0.008), _row("cornell", "vct", "default", 0.0122, 0.0077),
            _row("cornell", "vct", "tuned", 0.0079, 0.0075)]
    rows[0]["preset.aliases"] = "tuned"
    vct = evaluate_claims(rows)[1]
    assert "tuned: total.relmse 0.009 vs 0.0079 (scale-fitted 0.008 vs 0.0075) (LRSM: tuned = its default)" \
        in vct.measured
    assert "no tuned preset run" not in vct.measured


def test_the_batch_records_which_presets_a_job_stands_for(tmp_path):
    from harness.batch import parse_run_config

    presets = tmp_path / "p.toml"
    presets.write_text("[rsm.tuned]\n\n[rsm.small]\nsamples = 100\n")
    cfg = parse_run_config({"name": "a", "size": [16, 16], "presets": str(presets), "scenes": [{"name": "cornell"}],
                            "renderers": {"rsm": {"sweep": [{"preset": ["tuned", "small"]}]}}}, source="x.toml")
    rs = cfg.renderers[0]
    assert rs.labels == ("default", "small") and rs.aliases == (("tuned",), ())


def test_the_results_table_carries_the_aliases(tmp_path):
    import pandas as pd

    from harness.batch import parse_run_config, run_batch

    presets = tmp_path / "p.toml"
    presets.write_text("[rsm.tuned]\n")
    cfg = parse_run_config({"name": "a", "size": [16, 16], "presets": str(presets), "scenes": [{"name": "cornell"}],
                            "reference": {"spp": 4, "cache_dir": str(tmp_path / "cache")},
                            "equal_quality": {"enabled": False}, "comparison": {"flip": False, "maps": False},
                            "timing": {"repeats": 1, "interleaved": False, "counters": False},
                            "renderers": {"rsm": {"knobs": {"rsm_size": 32}, "sweep": [{"preset": ["tuned"]}]}}},
                           source=str(tmp_path / "x.toml"), base_dir=tmp_path)
    res = run_batch(cfg, out_dir=tmp_path / "out")
    df = pd.read_csv(res.run_dir / "results.csv", keep_default_na=False)
    assert list(df["preset"]) == ["default"] and list(df["preset.aliases"]) == ["tuned"]


def test_three_ways_show_the_judged_metric_with_its_interval_not_indirect_relmse():
    """The quality claims judge total relMSE and SSIM; their three ways showed indirect relMSE, which
    scores a black image below one that overshoots (README caveat): a leak scene read 5.2 vs 1.1."""
    rows = [_row("cornell", "lrsm", "default", 0.009, 0.008), _row("cornell", "vct", "default", 0.0122, 0.0077),
            _row("cornell", "lrsm", "tuned", 0.006, 0.005), _row("cornell", "vct", "tuned", 0.0079, 0.0075)]
    rows[2].update({"total.relmse.lo": 0.004, "total.relmse.hi": 0.0081})
    text = evaluate_claims(rows)[1].measured
    assert "tuned: total.relmse 0.006 [0.004, 0.0081] vs 0.0079 (scale-fitted 0.005 vs 0.0075)" in text
    assert "indirect.relmse" not in text


def test_leak_claim_three_ways_show_leaked_light_and_blocked_fraction():
    def leak(renderer, preset, leaked, blocked):
        return {"scene": "leak-thin", "renderer": renderer, "preset": preset, "total.relmse": 0.01,
                "leak.leaked_light": leaked, "leak.leaked_light.lo": leaked * 0.9, "leak.leaked_light.hi": leaked * 1.1,
                "leak.blocked_fraction": blocked, "leak.ref_leaked_light": 0.0, "leak.ref_blocked_fraction": 1.0,
                "leak.lit_ratio": 1.0}
    rows = [leak("lrsm", "default", 0.88, -0.05), leak("rsm", "default", 1.56, 0.0),
            leak("lrsm", "tuned", 0.5, 0.4), leak("rsm", "tuned", 2.0, 0.0)]
    claim = evaluate_claims(rows)[2]
    assert "leak-thin, LRSM vs RSM three ways" in claim.measured
    assert "tuned: leak.leaked_light 0.5 [0.45, 0.55] vs 2 [1.8, 2.2], leak.blocked_fraction 0.4 vs 0" in claim.measured
    assert "relmse" not in claim.measured.split("three ways")[1]


def test_a_dark_presets_leak_figures_are_not_shown_as_a_leak():
    """The paper preset lights leak-thin's lit region at 1e-8 of Mitsuba's: its 'leaked light' (9493) and
    'blocked fraction' are ratios of noise; the three ways say so instead of printing them."""
    def leak(renderer, preset, leaked, lit):
        return {"scene": "leak-thin", "renderer": renderer, "preset": preset, "total.relmse": 0.01,
                "leak.leaked_light": leaked, "leak.blocked_fraction": 0.1, "leak.ref_leaked_light": 0.0,
                "leak.ref_blocked_fraction": 1.0, "leak.lit_ratio": lit}
    rows = [leak("lrsm", "default", 0.88, 1.3), leak("rsm", "default", 1.56, 0.6), leak("lrsm", "paper", 9493.0, 1.2e-8)]
    text = evaluate_claims(rows)[2].measured
    assert "paper: leak.leaked_light n/a (lit-region light 1.2e-08x Mitsuba's: no leak to measure) vs 1.56" in text
    assert "9493" not in text


def test_quality_claims_judge_equal_budget_presets_not_the_best_of_unequal_sweeps():
    """The best of many configurations, chosen on the judged scene, flatters the technique run in more of
    them (the default run: LRSM 10 configurations per scene, VCT 2).  With both techniques' equal-budget
    tuned presets in the run the quality claims compare those; without, the best rows, and say how many
    each was chosen from."""
    from harness.report.claims import NOT_SUPPORTED, SUPPORTED

    sweep = [_row("cornell", "lrsm", "", 0.004 + 0.002 * i, 0.004, ssim=0.95) for i in range(8)]  # lucky 0.004
    rows = sweep + [_row("cornell", "lrsm", "tuned", 0.02, 0.018, ssim=0.85),
                    _row("cornell", "vct", "default", 0.012, 0.011), _row("cornell", "vct", "tuned", 0.008, 0.0075)]
    vct_claim = evaluate_claims(rows)[1]
    assert "equal-budget tuned presets" in vct_claim.measured and "relMSE 0.02 vs 0.008" in vct_claim.measured
    assert vct_claim.verdict == NOT_SUPPORTED  # 0.02 > 1.25 x 0.008 and SSIM 0.05 lower: worse
    assert "equal-budget tuned preset" in vct_claim.basis
    # the same run without tuned presets: the best rows, with the counts they were chosen from
    untuned = [r for r in rows if r["preset"] != "tuned"]
    best = evaluate_claims(untuned)[1]
    assert "best of 8 LRSM and 1 VCT configurations of this run, chosen on this scene" in best.measured
    assert "relMSE 0.004 vs 0.012" in best.measured and best.verdict == SUPPORTED
    # the glossy claim follows the same rule
    g = [dict(r, scene="cornell-glossy") for r in rows]
    glossy = evaluate_claims(g)[5]
    assert "equal-budget tuned presets" in glossy.measured and glossy.verdict == NOT_SUPPORTED
