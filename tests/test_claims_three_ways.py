"""Claims shown three ways (harness/report/claims.py, issue 16): paper-literal, default and tuned
presets with each side's scale-fitted error, from preset-labelled rows."""
from __future__ import annotations

from harness.report.claims import evaluate_claims


def _row(scene, renderer, preset, rel, fit, ssim=0.9):
    return {"scene": scene, "renderer": renderer, "preset": preset, "indirect.relmse": rel,
            "indirect.relmse_scaled": fit, "total.relmse": rel, "total.ssim": ssim}


def test_vct_claim_lists_paper_default_and_tuned():
    rows = [_row("cornell", "lrsm", "paper", 0.0537, 0.02), _row("cornell", "lrsm", "default", 0.009, 0.008),
            _row("cornell", "lrsm", "tuned", 0.006, 0.005),
            _row("cornell", "vct", "default", 0.0122, 0.0077), _row("cornell", "vct", "tuned", 0.0079, 0.0075)]
    vct = evaluate_claims(rows)[1]
    assert "three ways" in vct.measured
    # VCT has no paper preset: its default stands in
    assert "paper: indirect.relmse 0.0537 vs 0.0122 (scale-fitted 0.02 vs 0.0077)" in vct.measured
    assert "default: indirect.relmse 0.009 vs 0.0122" in vct.measured
    assert "tuned: indirect.relmse 0.006 vs 0.0079 (scale-fitted 0.005 vs 0.0075)" in vct.measured


def test_unlabelled_rows_keep_the_old_text():
    rows = [_row("cornell", "lrsm", "", 0.009, 0.008), _row("cornell", "vct", "", 0.0122, 0.0077)]
    assert "three ways" not in evaluate_claims(rows)[1].measured
