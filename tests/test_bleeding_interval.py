"""The floor colour-bleeding contrast of issue 16 (bench/peer_models.py) with its reference-noise
interval: validated against the spread over independent Mitsuba seeds (the known truth of a noise
estimate), and its known answer on a noiseless image."""
from __future__ import annotations

import importlib.util
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from scenes import load_scene
from scenes.leak import first_hits


def _peer_models():
    spec = importlib.util.spec_from_file_location("peer_models", Path(__file__).parent.parent / "bench" / "peer_models.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _floor_sides(scene):
    pts, which = first_hits(scene)
    x, y = pts[..., 0], pts[..., 1]
    floor = (which >= 0) & (y < -0.99)
    return floor & (x < -0.6), floor & (x > 0.6)


def test_noiseless_reference_gives_a_zero_width_interval_and_the_known_contrast():
    mod = _peer_models()
    img = np.zeros((4, 4, 3))
    img[:, :2] = [0.6, 0.1, 0.1]   # red side R/G 6, green side R/G 0.5: contrast 12
    img[:, 2:] = [0.2, 0.4, 0.1]
    red = np.zeros((4, 4), bool)
    red[:, :2] = True
    ref = SimpleNamespace(images={"indirect": img}, aux={"halves": {"indirect": (img, img)}})
    test = img.copy()
    test[:, :2, 0] *= 0.5          # half the red on the red side: contrast 0.5 of the reference's
    out = mod.bleeding_contrast(ref, test, red, ~red)
    assert out["contrast"] == pytest.approx(0.5) and out["lo"] == out["hi"] == pytest.approx(0.5)
    assert out["sd_log"] == 0.0 and out["ref_bleeding"] == pytest.approx((6.0, 0.5))


def test_reference_noise_interval_matches_the_spread_over_independent_seeds(mitsuba_renderer):
    """Sixteen references of Cornell at independent seeds against one fixed test image: the standard
    deviation of log contrast over the seeds must match the estimate from each reference's halves
    (its mean over seeds) within the sampling error of a 16-sample standard deviation (about 18 %, heavier-tailed here:
    the bound 0.55-1.8x). An estimator that forgot the /2 of the half difference (2x too wide) fails;
    one off by less than ~1.5x may pass (the test's resolution). Measured: 0.78 here; 0.90 at 160x120, 64 spp."""
    from renderers.mitsuba.renderer import MitsubaConfig

    mod = _peer_models()
    scene = load_scene("cornell", size=(64, 48))
    red, green = _floor_sides(scene)
    assert red.sum() > 20 and green.sum() > 20
    logs, sds, fixed = [], [], None
    for seed in range(16):
        f = mitsuba_renderer.render(scene, scene.camera, MitsubaConfig.from_mapping({"spp": 16, "seed": 101 + seed},
                                                                                     source="test"))
        if fixed is None:
            fixed = f.images["indirect"] * np.array([0.7, 1.0, 1.0], np.float32)  # any deterministic image
        out = mod.bleeding_contrast(f, fixed, red, green)
        logs.append(np.log(out["contrast"]))
        sds.append(out["sd_log"])
    empirical, estimated = float(np.std(logs, ddof=1)), float(np.mean(sds))
    assert 0.55 < empirical / estimated < 1.8, (empirical, estimated)
    assert 0.75 < float(np.median(sds)) / estimated < 1.35  # each reference's own estimate is usable alone
