"""LRSM gather: a layer outside the cone sample's depth window reads no facing texels (knob ``g_skip``, issue 19).

The truth is the gather that reads every overlapped non-empty layer (``g_skip = -1``):

* ``g_skip = 0`` skips only layers whose depth share G is exactly 0, which add exactly nothing: the image is
  the same bit for bit, with fewer lookups;
* the default (``1e-3``) also skips layers with G < 1e-3; each would add at most G of its light and opacity,
  so the image moves by far less than the reference noise (mean |change| < 1e-3 of the mean: measured
  1.5e-4 to 3e-4 with 16 cones, ~1e-5 at the defaults; the gate's relMSE tolerances are ~4 % of the value),
  and the lookups fall further;
* the 'paper' G (a density, not a share) skips only exact zeros whatever ``g_skip`` says;
* occlusion off (G = 1) never skips.
"""
from __future__ import annotations

import numpy as np
import pytest

from renderers.registry import create_renderer
from scenes.loader import load_scene

SIZE = (64, 36)
#: the 16-cone configuration marches more layers (issue 15's best point): the skip matters most there
BEST = {"cones": 16, "aperture": 15.0, "backface_occlusion": True}


@pytest.fixture(scope="module")
def lrsm():
    r = create_renderer("lrsm")
    yield r
    r.close()


def _frame(r, scene, **knobs):
    f = r.render(scene, config=dict(knobs, counters=True, rsm_size=256))
    return f.images["indirect"], f.stats["work.lrsm.gather.fetches_per_px"], f.stats["work.lrsm.gather.texels_per_px"]


@pytest.mark.parametrize("name", ["cornell", "occluder", "leak-thin"])
def test_exact_zero_skip_is_lossless_and_the_default_nearly(lrsm, name):
    scene = load_scene(name, size=SIZE)
    full, f_full, t_full = _frame(lrsm, scene, g_skip=-1.0, **BEST)
    exact, f_exact, t_exact = _frame(lrsm, scene, g_skip=0.0, **BEST)
    dflt, f_dflt, t_dflt = _frame(lrsm, scene, **BEST)
    assert np.array_equal(exact, full)
    assert f_exact < f_full and t_exact < t_full
    assert f_dflt < f_exact and t_dflt < t_exact
    change = np.abs(dflt - full).mean() / np.abs(full).mean()
    assert change < 1e-3, change


def test_paper_density_and_no_occlusion_are_not_thresholded(lrsm):
    scene = load_scene("cornell", size=SIZE)
    paper = {"g_form": "paper", "coverage": "light", "overlap_layers": False, "falloff": "linear"}
    exact, f0, _ = _frame(lrsm, scene, g_skip=0.0, **paper)
    big, f1, _ = _frame(lrsm, scene, g_skip=0.1, **paper)
    assert np.array_equal(exact, big) and f0 == f1
    off_full, g0, _ = _frame(lrsm, scene, g_skip=-1.0, occlusion=False)
    off_skip, g1, _ = _frame(lrsm, scene, g_skip=0.1, occlusion=False)
    assert np.array_equal(off_full, off_skip) and g0 == g1


def test_glossy_texels_are_read_only_where_a_glossy_sender_is(lrsm):
    """Moments.w (GGX alpha x coverage of glossy senders) is > 0 exactly where a glossy sender is; elsewhere
    the gather reads no glossy texel: none on Cornell (no glossy material), some on cornell-glossy."""
    def glossy_lookups(name):
        f = lrsm.render(load_scene(name, size=SIZE), config={"counters": True, "rsm_size": 256})
        return f.aux["counters"]["passes"]["lrsm.gather"]["lookups"]["glossy"]

    assert glossy_lookups("cornell") == 0
    assert glossy_lookups("cornell-glossy") > 0
