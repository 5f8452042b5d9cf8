"""LRSM ``gather_scale``: the gather at 1/n resolution + joint bilateral upsample (renderers/gl/passes/upsample.py).

Tolerances are relMSE (absolute eps 1e-2: harness.metrics.relmse with eps=0.01, scale=1) of the scale-n indirect against the scale-1
indirect on Cornell 96x96, RSM 256.  Measured when written (llvmpipe): 8.0e-5 at scale 2, 1.1e-3 at
scale 4 (for scale: the indirect's own error against Mitsuba is 7.2e-3 there).  Two deliberately
broken upsamples were measured too: surface weights off (position sigma 1e6, normal power 0)
4.4e-4 / 1.9e-3 at scale 2 / 4, samples misplaced by half a low-res pixel (offset 0) 3.9e-4 /
1.9e-3.  The bounds sit between: 2.5x the correct value at scale 2 (2.0e-4), 1.35x at scale 4
(1.5e-3; the image is deterministic, so the small margin only has to absorb driver changes).
"""
from __future__ import annotations

import numpy as np
import pytest

from harness.metrics import relmse
from renderers.lrsm.config import LRSMConfig
from renderers.registry import create_renderer
from scenes import load_scene
from scenes.errors import ConfigError

SIZE = (96, 96)
RSM_SIZE = 256
#: Largest indirect relMSE of gather_scale=2 against gather_scale=1 (measured 8.0e-5; 2.5x margin).
MAX_RELMSE_SCALE2 = 2.0e-4
#: Largest indirect relMSE of gather_scale=4 against gather_scale=1 (measured 1.1e-3; broken upsamples 1.9e-3).
MAX_RELMSE_SCALE4 = 1.5e-3


@pytest.fixture(scope="module")
def frames():
    scene = load_scene("cornell", size=SIZE)
    r = create_renderer("lrsm")
    try:
        out = {s: r.render(scene, config={"rsm_size": RSM_SIZE, "gather_scale": s}) for s in (1, 2, 4)}
        out["default"] = r.render(scene, config={"rsm_size": RSM_SIZE})
    finally:
        r.close()
    return out


def test_default_is_scale_two_bit_for_bit(frames):
    """Issue #19 chose gather_scale = 2 as the default (bench/lrsm_cost.py: relMSE vs Mitsuba within 1.02x
    of scale 1 at 320x180); the default frame is the scale-2 frame bit for bit."""
    assert LRSMConfig().gather_scale == 2
    for key in ("direct", "indirect", "total"):
        assert np.array_equal(frames["default"].images[key], frames[2].images[key])
    assert "lrsm.upsample" in frames["default"].timings_ms


@pytest.mark.parametrize("scale,bound", [(2, MAX_RELMSE_SCALE2), (4, MAX_RELMSE_SCALE4)])
def test_low_res_gather_close_to_full(frames, scale, bound):
    full = frames[1].images["indirect"]
    low = frames[scale].images["indirect"]
    assert low.shape == full.shape
    assert "lrsm.upsample" in frames[scale].timings_ms
    # it really is a different (low-res) gather, not the full one
    assert not np.array_equal(low, full)
    err = relmse(full, low, eps=0.01, scale=1.0).value
    assert err < bound, f"gather_scale={scale}: relMSE {err:.2e} vs scale 1 exceeds {bound:.1e}"


def test_invalid_scale_rejected_naming_knob():
    with pytest.raises(ConfigError) as info:
        LRSMConfig.from_mapping({"gather_scale": 3})
    assert "gather_scale" in str(info.value)
