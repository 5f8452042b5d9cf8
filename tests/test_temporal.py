"""Temporal metrics (harness.temporal) on synthetic image sequences."""
import math

import numpy as np
import pytest

from harness.temporal import pair_metrics, summarize_series, temporal_series, time_trend


def _moving_light(n=6, h=24, w=32):
    """A smooth blob of light sliding right by 2 px a frame (a true lighting change)."""
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    out = []
    for t in range(n):
        g = np.exp(-((xx - 8 - 2 * t) ** 2 + (yy - 12) ** 2) / 40.0)
        out.append(np.stack([0.5 * g + 0.1, 0.3 * g + 0.1, 0.2 * g + 0.1], -1))
    return out


def test_identical_technique_has_zero_flicker_and_unit_correlation():
    ref = _moving_light()
    series = temporal_series([r.copy() for r in ref], ref)
    assert len(series) == len(ref) - 1
    for s in series:
        assert s["flicker"] == 0.0
        assert s["change_error"] == 0.0
        assert s["change_corr"] == pytest.approx(1.0, abs=1e-12)
        assert s["ref_change"] > 0.01  # the light really moved
        assert s["tech_change"] == pytest.approx(s["ref_change"])
    summ = summarize_series(series)
    assert summ["flicker_max"] == 0.0 and summ["change_corr_min"] == pytest.approx(1.0)
    assert summ["pairs"] == len(ref) - 1


def test_static_scene_with_flicker_noise_has_flicker():
    rng = np.random.default_rng(7)
    still = _moving_light(1)[0]
    ref = [still] * 5
    sigma = 0.02
    tech = [still + rng.normal(0.0, sigma, still.shape) for _ in ref]
    series = temporal_series(tech, ref)
    level = float(np.mean(still))
    for s in series:
        # the difference of two independent noises has rms sigma*sqrt(2); relative to the mean level
        assert s["flicker"] == pytest.approx(sigma * math.sqrt(2) / level, rel=0.1)
        assert s["ref_change"] == 0.0
        assert math.isnan(s["change_error"]) and math.isnan(s["change_corr"])  # no true change to relate to
    # a technique that is static as well has no flicker
    assert pair_metrics(still, still, still, still)["flicker"] == 0.0


def test_scaled_change_keeps_correlation_but_not_error():
    ref = _moving_light(2)
    base = ref[0]
    tech = [base, base + 0.5 * (ref[1] - base)]  # follows the change at half the amplitude
    m = pair_metrics(tech[0], tech[1], ref[0], ref[1])
    assert m["change_corr"] == pytest.approx(1.0, abs=1e-9)
    assert m["change_error"] == pytest.approx(0.5, abs=1e-9)
    assert m["tech_change"] == pytest.approx(0.5 * m["ref_change"], rel=1e-9)


def test_unrelated_change_has_low_correlation():
    rng = np.random.default_rng(3)
    ref = _moving_light(2)
    tech = [ref[0], ref[0] + rng.normal(0.0, 0.05, ref[0].shape)]
    m = pair_metrics(*tech, *ref)
    assert abs(m["change_corr"]) < 0.1
    assert m["change_error"] > 1.0


def test_inverted_change_is_anticorrelated():
    ref = _moving_light(2)
    tech = [ref[1], ref[0]]
    m = pair_metrics(*tech, *ref)
    assert m["change_corr"] == pytest.approx(-1.0, abs=1e-9)
    assert m["change_error"] == pytest.approx(2.0, abs=1e-9)


def test_series_uses_given_frame_indices_and_rejects_mismatch():
    ref = _moving_light(3)
    s = temporal_series(ref, ref, [0, 3, 7])
    assert [(x["prev_frame"], x["frame"]) for x in s] == [(0, 3), (3, 7)]
    with pytest.raises(ValueError, match="reference frames"):
        temporal_series(ref, ref[:2])
    with pytest.raises(ValueError, match="shape"):
        pair_metrics(ref[0], ref[1][:, :-1], ref[0], ref[1])


def test_time_trend_is_relative_slope():
    assert time_trend([0, 1, 2, 3], [100.0, 100.0, 100.0, 100.0]) == pytest.approx(0.0, abs=1e-12)
    # +10 ms a frame around a median of 115 ms
    assert time_trend([0, 1, 2, 3], [100.0, 110.0, 120.0, 130.0]) == pytest.approx(10.0 / 115.0)
    assert math.isnan(time_trend([0], [5.0])) and math.isnan(time_trend([0, 1], [None, 5.0]))
