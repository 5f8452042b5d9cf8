"""VCT ``edge_retrace`` (renderers/vct/passes/retrace.py), the twin of LRSM's ``edge_regather``: the
half-resolution trace's upsample lists the pixels none of whose low-res samples lies on their surface, and a
compute pass re-traces exactly those at full resolution with the trace's own per-pixel code
(``glsl/vct_trace_pixel.glsl``).

Known truths: listing every pixel (threshold above 1) gives the full-resolution trace bit for bit, and its work
counters; the image of any threshold is the full-resolution trace at the listed pixels and the plain
half-resolution one everywhere else; 0 runs no re-trace.
"""
from __future__ import annotations

import numpy as np
import pytest

from renderers.gl.context import GLContext
from renderers.registry import create_renderer
from renderers.vct.config import VCTConfig
from scenes import load_scene
from scenes.errors import ConfigError

from edge_lists import check_listed_split

W, H = 64, 48
#: one G-buffer sample per pixel, so the covered pixels read back are the trace's own
BASE = {"supersample": 1}


@pytest.fixture(scope="module")
def renderer():
    r = create_renderer("vct", gl_context=GLContext.shared())
    yield r
    r.close()


@pytest.fixture(scope="module")
def scene():
    return load_scene("leak-thick", size=(W, H))


def _covered(frame) -> int:
    """Surface pixels (the G-buffer read back; with BASE's supersample 1 it is the trace's)."""
    return int((frame.aux["buffers"]["position"][..., 3] > 0).sum())


@pytest.mark.parametrize("knobs", [{}, {"trace_scale": 4}, {"aniso_blend": "spread"}, {"opacity_model": "projected_area"}],
                         ids=["default", "scale4", "spread", "projected_area"])
def test_listing_every_pixel_is_the_full_resolution_trace(renderer, scene, knobs):
    full = renderer.render(scene, config={**BASE, **knobs, "trace_scale": 1})
    every = renderer.render(scene, config={**BASE, **knobs, "edge_retrace": 1.01}, capture_buffers=True)
    assert renderer.retrace_pass.pixel_list.count() == _covered(every)
    for comp in ("indirect", "total"):
        np.testing.assert_array_equal(every.images[comp], full.images[comp])


def test_glossy_pixels_are_retraced_with_their_specular_cone(renderer):
    s = load_scene("cornell-glossy", size=(W, H))
    full = renderer.render(s, config={**BASE, "trace_scale": 1})
    every = renderer.render(s, config={**BASE, "edge_retrace": 1.01})
    np.testing.assert_array_equal(every.images["indirect"], full.images["indirect"])


def test_counters_of_a_full_retrace_are_the_full_trace(renderer, scene):
    full = renderer.render(scene, config={**BASE, "trace_scale": 1, "counters": True}, capture_buffers=True)
    every = renderer.render(scene, config={**BASE, "edge_retrace": 1.01, "counters": True})
    t = full.aux["counters"]["passes"]["vct.trace"]
    rt = every.aux["counters"]["passes"]["vct.retrace"]
    covered = _covered(full)
    assert rt["fragments"] == covered and t["fragments"] == W * H
    assert rt["samples"] == t["samples"] > 0
    assert rt["lookups"]["voxels"] == t["lookups"]["voxels"]
    assert rt["lookups"]["gbuffer"] == covered * 4 == t["lookups"]["gbuffer"] - (W * H - covered)


def test_listed_pixels_take_the_full_trace_and_the_rest_the_half_resolution_one(renderer, scene):
    full = renderer.render(scene, config={**BASE, "trace_scale": 1}).images["indirect"]
    half = renderer.render(scene, config={**BASE, "edge_retrace": 0.0}).images["indirect"]
    check_listed_split(lambda t: renderer.render(scene, config={**BASE, "edge_retrace": t}).images["indirect"],
                       renderer.retrace_pass.pixel_list, full, half)


def test_zero_runs_no_retrace_and_full_resolution_ignores_the_knob(renderer, scene):
    assert VCTConfig().edge_retrace == 0.02   # LRSM's edge_regather default: the same rule for both
    zero = renderer.render(scene, config={**BASE, "edge_retrace": 0.0})
    assert "vct.retrace" not in zero.timings_ms
    on = renderer.render(scene, config={**BASE, "edge_retrace": 0.02})
    assert "vct.retrace" in on.timings_ms
    a = renderer.render(scene, config={**BASE, "trace_scale": 1, "edge_retrace": 0.0}).images["total"]
    b = renderer.render(scene, config={**BASE, "trace_scale": 1, "edge_retrace": 0.5}).images["total"]
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("value", [-0.1, 2.0])
def test_out_of_range_threshold_is_refused_with_its_name(value):
    with pytest.raises(ConfigError) as ei:
        VCTConfig.from_mapping({"edge_retrace": value})
    assert "edge_retrace" in str(ei.value)
