"""Leaked light, blocked fraction and the region leak map (issue 15), on synthetic known answers."""
from __future__ import annotations

import numpy as np
import pytest

from harness.maps import region_leak_map
from harness.metrics import blocked_fraction, leaked_light


def _regions(h=64, w=96):
    zero = np.zeros((h, w), bool)
    lit = np.zeros((h, w), bool)
    zero[8:40, 8:40] = True
    lit[8:56, 56:88] = True
    return zero, lit


def test_leaked_light_exact_on_constant_regions():
    zero, lit = _regions()
    img = np.zeros(zero.shape + (3,))
    img[lit] = [0.3, 0.3, 0.3]
    img[zero] = [0.03, 0.03, 0.03]
    r = leaked_light(img, zero, lit)
    assert r.value == pytest.approx(0.1)
    assert r.low == pytest.approx(0.1) and r.high == pytest.approx(0.1)  # no spread: no width
    assert r.n_tiles == 16 + 24


def test_leaked_light_is_zero_for_the_truth_and_nan_for_a_dark_lit_region():
    zero, lit = _regions()
    img = np.zeros(zero.shape + (3,))
    img[lit] = 1.0
    assert leaked_light(img, zero, lit).value == 0.0
    assert np.isnan(leaked_light(np.zeros_like(img), zero, lit).value)


def test_leaked_light_interval_covers_the_truth():
    """Noisy regions with a known mean ratio of 0.2: the 95 % interval covers it in most seeds."""
    zero, lit = _regions()
    covered, widths = 0, []
    for seed in range(20):
        rng = np.random.default_rng(seed)
        y = np.where(zero, 0.2, 0.0) + np.where(lit, 1.0, 0.0)
        y = y * rng.exponential(1.0, size=y.shape)  # heavy per-pixel noise, mean preserved
        r = leaked_light(y, zero, lit, seed=seed)
        covered += r.low <= 0.2 <= r.high
        widths.append(r.high - r.low)
        assert r.low <= r.value <= r.high
    assert covered >= 16
    assert 0.005 < np.mean(widths) < 0.1


def test_leaked_light_rejects_bad_masks():
    zero, lit = _regions()
    with pytest.raises(ValueError, match="overlap"):
        leaked_light(np.ones(zero.shape), zero, zero)
    with pytest.raises(ValueError, match="selects no pixel"):
        leaked_light(np.ones(zero.shape), np.zeros_like(zero), lit)
    with pytest.raises(ValueError, match="does not match"):
        leaked_light(np.ones((4, 4)), zero, lit)


def test_blocked_fraction_known_answers():
    zero, _ = _regions()
    without = np.where(zero, 0.4, 0.0)
    assert blocked_fraction(np.zeros_like(without), without, zero).value == pytest.approx(1.0)  # the truth
    assert blocked_fraction(without, without, zero).value == pytest.approx(0.0)  # no occlusion (plain RSM)
    r = blocked_fraction(0.25 * without, without, zero)
    assert r.value == pytest.approx(0.75) and r.low == pytest.approx(0.75) and r.high == pytest.approx(0.75)
    assert blocked_fraction(1.5 * without, without, zero).value == pytest.approx(-0.5)  # adds light


def test_blocked_fraction_interval_orders_and_covers():
    zero, _ = _regions()
    rng = np.random.default_rng(3)
    without = np.where(zero, 1.0, 0.0) * rng.exponential(1.0, zero.shape)
    withocc = np.where(zero, 0.4, 0.0) * rng.exponential(1.0, zero.shape)  # true fraction 0.6
    r = blocked_fraction(withocc, without, zero, seed=1)
    assert r.low < r.value < r.high and r.low < 0.6 < r.high
    again = blocked_fraction(withocc, without, zero, seed=1)
    assert (again.low, again.high) == (r.low, r.high)  # seeded


def test_region_leak_map_matches_the_metric():
    zero, lit = _regions()
    img = np.zeros(zero.shape + (3,))
    img[lit] = 0.5
    img[zero] = 0.05
    img[20, 20] = 0.5  # one bright leaking pixel
    m = region_leak_map(img, zero, lit)
    assert m.values[20, 20] == pytest.approx(1.0) and m.values[10, 10] == pytest.approx(0.1)
    assert m.values[~zero].max() == 0.0
    assert m.summary["leaked_light"] == pytest.approx(leaked_light(img, zero, lit).value)
    assert m.rgb.shape == zero.shape + (3,) and m.rgb.dtype == np.uint8
    assert (m.rgb[lit] == 64).all() and m.rgb[20, 20].sum() > m.rgb[10, 10].sum()


def test_batch_job_on_a_leak_scene_writes_the_leak_columns(tmp_path):
    """A run over leak-thin: RSM (no visibility) blocks ~nothing; the reference's columns are the truth."""
    from harness.batch import load_run_config, run_batch

    cfg = tmp_path / "run.toml"
    cfg.write_text(f"""
name = "leak"
size = [64, 36]
[reference]
spp = 16
seed = 1
cache_dir = "{(tmp_path / 'cache').as_posix()}"
[equal_quality]
max_spp = 2
seed = 5
[comparison]
flip = false
[[scenes]]
name = "leak-thin"
[renderers.rsm]
""")
    result = run_batch(load_run_config(cfg), out_dir=tmp_path / "out")
    df = result.table
    row = df[df["renderer"] == "rsm"].iloc[0]
    assert row["leak.ref_leaked_light"] == 0.0 and row["leak.ref_blocked_fraction"] == 1.0
    assert row["leak.leaked_light"] > 0.1  # plain RSM lights the receiver through the wall
    assert row["leak.leaked_light.lo"] <= row["leak.leaked_light"] <= row["leak.leaked_light.hi"]
    assert abs(row["leak.blocked_fraction"]) < 0.05  # RSM has no visibility: the wall changes nothing
    assert row["leak.lit_ratio"] > 0
    assert list((tmp_path / "out").rglob("indirect.region_leak.png"))
