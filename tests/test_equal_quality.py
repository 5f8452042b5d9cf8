"""Equal-quality cost: log-log interpolation on the reference's error-vs-spp curve, bounds, the measured curve."""
from __future__ import annotations

import math

import numpy as np
import pytest

from harness.equal_quality import (
    CURVE_METRIC,
    SppCurve,
    curve_levels,
    equal_quality,
    measure_spp_curve,
    render_seconds,
)


def power_curve(c=0.8, p=1.0, t0=0.01, cap=16) -> SppCurve:
    """error = c / spp^p, seconds = t0 * spp: Monte Carlo's shape, exactly linear in log-log."""
    spp = curve_levels(cap)
    return SppCurve(spp=spp, error=[c / s**p for s in spp], seconds=[t0 * s for s in spp],
                    seeds=list(range(len(spp))))


@pytest.mark.parametrize("target", [1.0, 1.5, 3.0, 5.0, 7.9, 16.0])
def test_interpolation_recovers_spp_on_a_power_law(target):
    curve = power_curve(p=1.0)
    eq = equal_quality(curve, 0.8 / target, 0.002)
    assert eq.note == ""
    assert eq.spp == pytest.approx(target, rel=1e-9)
    assert eq.seconds == pytest.approx(0.01 * target, rel=1e-9)
    assert eq.speedup == pytest.approx(0.01 * target / 0.002, rel=1e-9)
    assert math.isnan(eq.speedup_bound)


def test_interpolation_is_log_log_not_linear():
    # error falls as spp^-0.5 here: halfway in log error between 2 and 4 spp is 2*sqrt(2) spp, not 3
    curve = power_curve(p=0.5)
    e2, e4 = 0.8 / math.sqrt(2), 0.8 / 2
    eq = equal_quality(curve, math.sqrt(e2 * e4), 1.0)
    assert eq.spp == pytest.approx(2 * math.sqrt(2), rel=1e-9)


def test_out_of_range_is_a_bound_not_a_number():
    curve = power_curve(cap=16)
    worse = equal_quality(curve, 0.81, 0.005)   # worse than the 1-spp image
    assert worse.note == "<1" and math.isnan(worse.spp) and math.isnan(worse.seconds) and math.isnan(worse.speedup)
    assert worse.speedup_bound == pytest.approx(0.01 / 0.005)      # at most t(1)/t
    better = equal_quality(curve, 0.8 / 16.5, 0.005)  # better than the cap
    assert better.note == ">16" and math.isnan(better.spp) and math.isnan(better.speedup)
    assert better.speedup_bound == pytest.approx(0.16 / 0.005)     # at least t(cap)/t
    edge = equal_quality(curve, 0.8 / 16, 0.005)  # exactly the cap is in range
    assert edge.note == "" and edge.spp == pytest.approx(16)
    cols = better.columns()
    assert set(cols) == {"eq.spp", "eq.seconds", "eq.speedup", "eq.note", "eq.speedup_bound"}


def test_missing_metric_or_time():
    curve = power_curve()
    assert equal_quality(curve, float("nan"), 1.0).note == "no metric"
    eq = equal_quality(curve, 0.2, 0.0)  # no frame time: spp known, speed-up not
    assert eq.spp == pytest.approx(4.0) and math.isnan(eq.speedup)


def test_noisy_non_monotone_curve_is_made_non_increasing():
    # the 4-spp point is noisier than the 2-spp one; the running minimum treats 2..4 as flat
    curve = SppCurve(spp=[1, 2, 4, 8], error=[0.8, 0.4, 0.45, 0.1], seconds=[1, 2, 4, 8], seeds=[0, 1, 2, 3])
    assert equal_quality(curve, 0.4, 1.0).spp == pytest.approx(2.0)   # first level that reaches it
    assert equal_quality(curve, 0.2, 1.0).spp == pytest.approx(4 * 2 ** (math.log(2) / math.log(4)))
    assert equal_quality(curve, 0.6, 1.0).spp == pytest.approx(2 ** (math.log(0.8 / 0.6) / math.log(2)))


def test_curve_validation_and_levels():
    assert curve_levels(64) == [1, 2, 4, 8, 16, 32, 64]
    with pytest.raises(ValueError):
        curve_levels(48)
    with pytest.raises(ValueError):
        SppCurve(spp=[1, 1], error=[1, 1], seconds=[1, 1], seeds=[0, 1])
    c = power_curve()
    assert SppCurve.from_dict(c.to_dict()) == c


def test_render_seconds_counts_only_the_total_passes():
    from renderers.frame import Frame

    img = np.zeros((2, 2, 3), np.float32)
    fr = Frame(images={"total": img}, timings_ms={"build_scene": 500.0, "half0.direct": 10.0, "half0.total": 30.0,
                                                  "half1.direct": 11.0, "half1.total": 31.0})
    assert render_seconds(fr) == pytest.approx(0.061)
    assert render_seconds(fr, halves=(0,)) == pytest.approx(0.030)
    assert render_seconds(Frame(images={"total": img}, timings_ms={"a": 5.0, "b": 7.0})) == pytest.approx(0.012)


@pytest.fixture(scope="module")
def cornell_reference():
    from harness.references import get_reference
    from scenes import load_scene

    scene = load_scene("cornell", size=(32, 32))
    frame, _prov, _hit = get_reference(scene, spp=64, seed=11, use_cache=False)
    return scene, frame


def test_measured_curve_falls_like_monte_carlo(cornell_reference):
    scene, ref = cornell_reference
    curve = measure_spp_curve(scene, ref, max_spp=8, seed=500)
    assert curve.spp == [1, 2, 4, 8] and curve.metric == CURVE_METRIC
    assert curve.seeds == [500, 501, 502, 503]
    assert all(b < a for a, b in zip(curve.error, curve.error[1:])), curve.error
    # variance ~ 1/spp plus the 64-spp reference's own: e(1)/e(8) ~ (1 + 1/64) / (1/8 + 1/64) = 7.2
    ratio = curve.error[0] / curve.error[-1]
    assert 4.0 < ratio < 10.0, curve.error
    assert all(s > 0 for s in curve.seconds)
    # a technique exactly as good as the 4-spp image is placed at 4 spp
    assert equal_quality(curve, curve.error[2], 1.0).spp == pytest.approx(4.0)


def test_curve_metric_is_the_comparison_total_relmse(cornell_reference):
    """The curve's error and a job's ``total.relmse`` are the same number for the same image."""
    from harness.comparison import compare_frames
    from harness.metrics import relmse
    from renderers.registry import create_renderer

    scene, ref = cornell_reference
    with create_renderer("mitsuba") as r:
        test = r.render(scene, config={"spp": 4, "seed": 77})
    res = compare_frames(ref, test, exposure=scene.exposure, flip=False)
    assert res.metrics[CURVE_METRIC] == pytest.approx(float(relmse(ref.images["total"], test.images["total"])),
                                                      rel=1e-12)
