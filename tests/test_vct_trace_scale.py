"""VCT ``trace_scale``: the cone trace at 1/n resolution + the GL core's joint bilateral upsample
(renderers/gl/passes/upsample.py, shared with LRSM's ``gather_scale``).

relMSE with absolute eps 1e-2 (harness.metrics.relmse eps=0.01, scale=1) of the scale-n indirect against
the scale-1 indirect on Cornell 96x96.  Measured when written (llvmpipe): 1.2e-4 at scale 2, 3.5e-3 at
scale 4, against the indirect's own error vs Mitsuba (scale-free relMSE) of 0.040 at scale 1, 0.040 at
scale 2, 0.062 at scale 4.  Bounds: 2.5x the measured value at scale 2 (3e-4), 1.4x at scale 4 (5e-3).
"""
from __future__ import annotations

import numpy as np
import pytest

from harness.metrics import relmse
from renderers.registry import create_renderer
from renderers.vct.config import VCTConfig
from scenes import load_scene
from scenes.errors import ConfigError

SIZE = (96, 96)
MAX_RELMSE = {2: 3.0e-4, 4: 5.0e-3}


@pytest.fixture(scope="module")
def frames():
    scene = load_scene("cornell", size=SIZE)
    r = create_renderer("vct")
    try:
        out = {s: r.render(scene, config={"trace_scale": s}) for s in (1, 2, 4)}
        out["default"] = r.render(scene)
        out["transmittance"] = r.cone_transmittance(scene)
        out["transmittance_s1"] = r.cone_transmittance(scene, config={"trace_scale": 1})
    finally:
        r.close()
    return out


def test_default_is_scale_two_as_lrsm(frames):
    """The same gather resolution as LRSM's default gather_scale = 2 (a fair cost comparison)."""
    assert VCTConfig().trace_scale == 2
    assert np.array_equal(frames["default"].images["indirect"], frames[2].images["indirect"])
    assert "vct.upsample" in frames["default"].timings_ms and "vct.upsample" not in frames[1].timings_ms


@pytest.mark.parametrize("scale", [2, 4])
def test_low_res_trace_close_to_full(frames, scale):
    full, low = frames[1].images["indirect"], frames[scale].images["indirect"]
    assert low.shape == full.shape and not np.array_equal(low, full)
    err = relmse(full, low, eps=0.01, scale=1.0).value
    assert err < MAX_RELMSE[scale], f"trace_scale={scale}: relMSE {err:.2e} vs scale 1"


def test_cone_transmittance_diagnostic_stays_per_full_res_pixel(frames):
    share, covered = frames["transmittance"]
    assert share.shape[:2] == (SIZE[1], SIZE[0]) and covered.shape == (SIZE[1], SIZE[0])
    assert np.array_equal(share, frames["transmittance_s1"][0])


def test_invalid_scale_rejected_naming_knob():
    with pytest.raises(ConfigError) as info:
        VCTConfig.from_mapping({"trace_scale": 3})
    assert "trace_scale" in str(info.value)
