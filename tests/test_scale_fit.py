"""Scale-fitted relMSE (harness/metrics/scale_fit.py) against known answers."""
from __future__ import annotations

import numpy as np
import pytest

from harness.metrics import relmse, scale_fitted_relmse


def _ref(seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(0.0, 2.0, size=(24, 32, 3)).astype(np.float32)


def test_a_uniformly_dark_image_has_zero_fitted_error_and_the_inverse_factor():
    r = _ref()
    res = scale_fitted_relmse(r, r / 2.5)
    assert res.value == pytest.approx(0.0, abs=1e-12)
    assert res.stats["scale"] == pytest.approx(2.5, rel=1e-6)
    assert relmse(r, r / 2.5).value > 0.1


def test_factor_is_the_minimiser_of_the_weighted_objective():
    r = _ref(1)
    rng = np.random.default_rng(2)
    t = np.clip(0.6 * r + rng.normal(0.0, 0.2, r.shape), 0.0, None).astype(np.float32)
    res = scale_fitted_relmse(r, t)
    ks = np.linspace(0.5, 3.0, 2501)
    brute = [relmse(r, (k * t).astype(np.float64)).value for k in ks]
    i = int(np.argmin(brute))
    assert res.stats["scale"] == pytest.approx(ks[i], abs=2e-3)
    assert res.value == pytest.approx(brute[i], rel=1e-4)
    assert res.value <= relmse(r, t).value


def test_black_test_image_keeps_factor_one():
    r = _ref()
    res = scale_fitted_relmse(r, np.zeros_like(r))
    assert res.stats["scale"] == 1.0
    assert res.value == pytest.approx(relmse(r, np.zeros_like(r)).value)
