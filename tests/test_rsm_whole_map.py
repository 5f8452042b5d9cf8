"""Whole-map RSM sampling (renderers/rsm/pattern.py, issue 16): unbiased estimators of the sum over
all texels, and receivers behind the spot's plane (Cornell's ceiling) gathering light."""
from __future__ import annotations

import numpy as np
import pytest

from renderers.registry import create_renderer
from renderers.rsm.pattern import whole_map_pattern
from scenes import load_scene


def _estimate(pattern, f):
    size = f.shape[0]
    t = np.floor(pattern.offsets * size).astype(int)
    return float((pattern.weights * pattern.density * f[t[:, 1], t[:, 0]]).sum())


@pytest.mark.parametrize("importance", [False, True])
def test_whole_map_estimators_are_unbiased(importance):
    rng = np.random.default_rng(3)
    size = 32
    flux = rng.uniform(0.0, 1.0, (size, size, 4)) * (rng.random((size, size, 1)) < 0.3)
    f = flux[..., 1] * rng.uniform(0.5, 1.5, (size, size))  # integrand correlated with the flux
    truth = float(f.sum())
    est = [_estimate(whole_map_pattern(samples=64, rsm_size=size, seed=s,
                                       flux=flux if importance else None), f) for s in range(400)]
    mean, se = np.mean(est), np.std(est) / np.sqrt(len(est))
    assert abs(mean - truth) < 4 * se + 1e-9
    if importance:  # proportional to flux: much lower variance than uniform for this integrand
        uni = [_estimate(whole_map_pattern(samples=64, rsm_size=size, seed=s), f) for s in range(400)]
        assert np.std(est) < 0.5 * np.std(uni)


def test_flux_sampling_weights_are_inverse_probabilities():
    flux = np.zeros((4, 4, 4))
    flux[1, 2, :3] = 1.0  # one lit texel: every sample picks it with weight 1 / S
    p = whole_map_pattern(samples=10, rsm_size=4, seed=0, flux=flux)
    np.testing.assert_allclose(p.offsets, [[2.5 / 4, 1.5 / 4]] * 10)
    np.testing.assert_allclose(p.weights, 0.1)


def test_ceiling_behind_the_spot_gathers_with_whole_map_sampling():
    scene = load_scene("cornell", size=(48, 48))
    with create_renderer("rsm") as r:
        out = {}
        for sampling in ("disc", "uniform", "flux"):
            f = r.render(scene, config={"sampling": sampling, "rsm_size": 128}, capture_buffers=True)
            b = f.aux["buffers"]
            s = b["supersample"]
            p = b["position"][s // 2::s, s // 2::s]
            ceiling = (p[..., 3] > 0) & (p[..., 1] > 0.99)
            assert ceiling.sum() > 20
            out[sampling] = float(f.images["indirect"][ceiling].mean())
    assert out["disc"] == 0.0  # the ceiling lies behind the spot's plane: the 2005 gather gives 0
    assert out["uniform"] > 0.0 and out["flux"] > 0.0
    assert out["flux"] == pytest.approx(out["uniform"], rel=0.5)


def test_floor_bleeding_instrument_known_answer():
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("peer_models", Path(__file__).parent.parent / "bench" / "peer_models.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    img = np.zeros((4, 4, 3))
    img[:, :2] = [0.6, 0.1, 0.1]   # red side: R/G 6
    img[:, 2:] = [0.2, 0.4, 0.1]   # green side: R/G 0.5
    red = np.zeros((4, 4), bool)
    red[:, :2] = True
    assert mod.floor_bleeding(img, red, ~red) == pytest.approx((6.0, 0.5))
