"""LRSM ``skip_empty_layers`` (issue 19): the attribute draw records which array layers of the layered RSM it
writes to (``layer_present``, renderers/lrsm/glsl/lrsm_rsm.frag) and the gather skips the lookups of the
others, which are exact zeros at every mip level.

The instrument is checked against the truth read back from the arrays: a recorded bit is set exactly where
the array layer holds a non-zero texel, frame after frame in one renderer (the bits are rebuilt, not kept).
The skip is checked against the gather that makes every lookup (``skip_empty_layers = false``): the same
image bit for bit, with fewer lookups where layers are empty."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from renderers.lrsm.config import LRSMConfig
from renderers.lrsm.passes.layered_rsm import DIRECTIONS, PRESENT_GLOSSY, PRESENT_MOMENTS
from renderers.registry import create_renderer
from scenes import load_scene

SIZE = (64, 36)
CFG = {"rsm_size": 128, "supersample": 1}


@pytest.fixture(scope="module")
def lrsm():
    r = create_renderer("lrsm")
    yield r
    r.close()


def truth_bits(rsm) -> list[int]:
    """Per RSM layer the PRESENT_* bits computed from level 0 of the arrays themselves."""
    s, k = rsm.size, rsm.layers
    d = np.frombuffer(rsm.directional.read(), dtype=np.float16).reshape(DIRECTIONS * k, s, s, 4)
    m = np.frombuffer(rsm.moments.read(), dtype=np.float32).reshape(k, s, s, 4)
    g = np.frombuffer(rsm.glossy.read(), dtype=np.float16).reshape(k, s, s, 4)
    bits = []
    for layer in range(k):
        b = 0
        for j in range(DIRECTIONS):
            if np.any(d[DIRECTIONS * layer + j] != 0):
                b |= 1 << j
        if np.any(g[layer] != 0):
            b |= PRESENT_GLOSSY
        if np.any(m[layer] != 0):
            b |= PRESENT_MOMENTS
        bits.append(b)
    return bits


def test_recorded_bits_are_the_arrays_own_frame_after_frame(lrsm):
    cornell = load_scene("cornell", size=SIZE)
    moved = cornell.with_light(dataclasses.replace(cornell.light, position=(-0.5, 0.9, 0.3), target=(-0.6, -1.0, 0.2)))
    seen = []
    for scene in (cornell, load_scene("cornell-glossy", size=SIZE), moved, load_scene("occluder", size=SIZE), cornell):
        lrsm.render(scene, config=CFG)
        rsm = lrsm.last_rsm
        recorded, truth = rsm.present_bits(), truth_bits(rsm)
        assert recorded == truth, (scene.name, [hex(b) for b in recorded], [hex(b) for b in truth])
        seen.append(recorded)
    # the instrument can fail both ways: some array layers are empty, some are not, and glossy senders show
    flat = [b for frame in seen for b in frame]
    assert any(b & 0x3F != 0x3F for b in flat) and any(b & 0x3F for b in flat)
    assert any(b & PRESENT_GLOSSY for b in seen[1]) and not any(b & PRESENT_GLOSSY for b in seen[0])
    assert seen[2] != seen[0]  # the moved light fills other layers: the bits are the frame's own
    assert seen[4] == seen[0]


@pytest.mark.parametrize("name, knobs", [
    ("cornell", {}),
    ("cornell-glossy", {}),
    ("occluder", {"backface_occlusion": True}),
    ("cornell", {"cone_spread": True}),
    ("cornell", {"coverage": "light", "g_form": "paper"}),
    ("cornell", {"gather_scale": 1}),
    ("leak-thin", {"edge_regather": 1.01}),  # every pixel through the compute re-gather
])
def test_skipping_absent_layers_is_the_full_gather_bit_for_bit_with_fewer_lookups(lrsm, name, knobs):
    assert LRSMConfig().skip_empty_layers is True
    scene = load_scene(name, size=SIZE)
    on = lrsm.render(scene, config={**CFG, **knobs, "counters": True})
    off = lrsm.render(scene, config={**CFG, **knobs, "counters": True, "skip_empty_layers": False})
    for comp in ("indirect", "total"):
        assert np.array_equal(on.images[comp], off.images[comp]), comp
    assert float(on.images["indirect"].max()) > 0.0
    assert on.stats["work.samples_per_px"] == off.stats["work.samples_per_px"]
    assert on.stats["work.fetches_per_px"] < off.stats["work.fetches_per_px"]
