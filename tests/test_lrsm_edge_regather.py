"""LRSM ``edge_regather`` (renderers/lrsm/passes/regather.py): the half-resolution gather's upsample lists
the pixels none of whose low-res samples lies on their surface, and a compute pass re-gathers exactly
those at full resolution.

Known truths: listing every pixel (threshold above the largest possible weight, 1) must give the
full-resolution gather bit for bit, and so must its work counters (the same cones, samples and
lookups); with the blur off, the image of any threshold is the full-resolution gather at the listed
pixels and the plain half-resolution one everywhere else; a threshold of 0 runs no re-gather and differs from the
default (0.02) only at the pixels the default lists.
"""
from __future__ import annotations

import numpy as np
import pytest

from renderers.gl.context import GLContext
from renderers.lrsm.config import LRSMConfig
from renderers.registry import create_renderer
from scenes import load_scene
from scenes.errors import ConfigError

from edge_lists import check_listed_split, listed_mask

W, H = 64, 48
BASE = {"supersample": 1, "rsm_size": 256}


@pytest.fixture(scope="module")
def renderer():
    r = create_renderer("lrsm", gl_context=GLContext.shared())
    yield r
    r.close()


@pytest.fixture(scope="module")
def scene():
    # the thick occluder stands on the floor: silhouettes and a contact edge, where the upsample fails
    return load_scene("leak-thick", size=(W, H))


def _listed(renderer) -> np.ndarray:
    """The last frame's listed pixels as a (H, W) bool mask, row 0 at the top."""
    return listed_mask(renderer.regather_pass.pixel_list, H, W)


@pytest.mark.parametrize("knobs", [{}, {"gather_scale": 4}, {"interleave": 2, "blur": 3}, {"mip_filter": "dither"}],
                         ids=["default", "scale4", "interleave2", "dither"])
def test_listing_every_pixel_is_the_full_resolution_gather(renderer, scene, knobs):
    """Whatever the low-res gather did (scale 4, interleaved cones), a re-gather of every pixel traces all
    cones at full resolution: the image of gather_scale 1 with every cone (interleave 1)."""
    for blur in (0, knobs.get("blur", 2)):
        full = renderer.render(scene, config={**BASE, **knobs, "gather_scale": 1, "interleave": 1, "blur": blur})
        every = renderer.render(scene, config={**BASE, **knobs, "edge_regather": 1.01, "blur": blur},
                                capture_buffers=True)
        covered = every.aux["buffers"]["position"][..., 3] > 0
        assert renderer.regather_pass.pixel_list.count() == int(covered.sum())
        np.testing.assert_array_equal(every.images["indirect"], full.images["indirect"])
        np.testing.assert_array_equal(every.images["total"], full.images["total"])


def test_counters_of_a_full_regather_are_the_full_gather(renderer, scene):
    full = renderer.render(scene, config={**BASE, "gather_scale": 1, "counters": True}, capture_buffers=True)
    every = renderer.render(scene, config={**BASE, "edge_regather": 1.01, "counters": True})
    g = full.aux["counters"]["passes"]["lrsm.gather"]
    rg = every.aux["counters"]["passes"]["lrsm.regather"]
    covered = int((full.aux["buffers"]["position"][..., 3] > 0).sum())
    assert rg["fragments"] == covered                   # one invocation per listed (covered) pixel
    assert g["fragments"] == W * H                      # the full-screen gather shades every pixel
    assert rg["samples"] == g["samples"] > 0
    for name in ("moments", "directional", "glossy"):
        assert rg["lookups"][name] == g["lookups"][name]
    assert rg["lookups"]["gbuffer"] == covered * 4 == g["lookups"]["gbuffer"] - (W * H - covered)
    assert every.stats["work.lrsm.regather.samples_per_px"] == pytest.approx(g["samples"] / (W * H))


def test_listed_pixels_take_the_full_gather_and_the_rest_the_half_resolution_one(renderer, scene):
    off = {**BASE, "blur": 0}
    full = renderer.render(scene, config={**off, "gather_scale": 1}).images["indirect"]
    half = renderer.render(scene, config={**off, "edge_regather": 0.0}).images["indirect"]
    check_listed_split(lambda t: renderer.render(scene, config={**off, "edge_regather": t}).images["indirect"],
                       renderer.regather_pass.pixel_list, full, half)


def test_zero_runs_no_regather_and_differs_from_the_default_only_at_its_listed_pixels(renderer, scene):
    off = {**BASE, "blur": 0}
    default = renderer.render(scene, config=off)
    listed = _listed(renderer)
    assert LRSMConfig().edge_regather > 0 and "lrsm.regather" in default.timings_ms and listed.any()
    zero = renderer.render(scene, config={**off, "edge_regather": 0.0})
    assert "lrsm.regather" not in zero.timings_ms
    changed = np.any(zero.images["indirect"] != default.images["indirect"], axis=-1)
    assert changed.any() and not changed[~listed].any()
    # at full resolution there is no upsample, so nothing to re-gather: the knob changes nothing
    a = renderer.render(scene, config={**BASE, "gather_scale": 1, "edge_regather": 0.0}).images["total"]
    b = renderer.render(scene, config={**BASE, "gather_scale": 1, "edge_regather": 0.5}).images["total"]
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("value", [-0.1, 2.0])
def test_out_of_range_threshold_is_refused_with_its_name(value):
    with pytest.raises(ConfigError) as ei:
        LRSMConfig.from_mapping({"edge_regather": value})
    assert "edge_regather" in str(ei.value)
