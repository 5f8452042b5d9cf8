"""Where VCT's missing energy went (issue 16): cones that cross walls instead of stopping on them.

Known truth: inside a closed box every cone of every receiver must end on a wall, so the
cosine-weighted share of the diffuse cone set that ends unblocked (``VCTRenderer.cone_transmittance``)
is exactly 0.  Measured on the closed Cornell box (64x48), mean share:

* opacity interpolated (Crassin et al. 2011, the default before this change): 0.127.  A one-texel
  opaque wall is spread over two texels by trilinear filtering; summed along the cone with the step
  correction its opacity is 1 - e^-2 at best, and the dir^2 blend makes a wall crossed at angle theta
  ~cos^2(theta) opaque per texel, so cones leave the grid: Cornell mean indirect 0.72x Mitsuba's.
* optical depth interpolated (``opacity_interp='optical_depth'``, the default): 0.077; Cornell 0.86x.
* plus the projected blend (``aniso_blend='projected'``): 0.015, but it over-blocks Cornell's open
  side and over-brightens lit regions (Cornell 1.12x; renderers/vct/README.md).
"""
from __future__ import annotations

import tomllib

import numpy as np
import pytest

from harness.references import get_reference
from renderers.registry import create_renderer
from scenes import load_scene
from scenes.errors import ConfigError
from scenes.loader import load_scene_dict, scene_path


@pytest.fixture(scope="module")
def vct():
    r = create_renderer("vct")
    yield r
    r.close()


def _closed_box():
    """Cornell with its open side closed by a white wall and the camera inside, looking at the back wall."""
    path = scene_path("cornell")
    data = tomllib.loads(path.read_text())
    data["camera"]["resolution"] = [64, 48]
    data["camera"]["position"] = [0.0, 0.0, 0.95]
    data["shapes"].append({"name": "front", "type": "rectangle", "material": "white",
                           "to_world": [{"rotate": [0, 1, 0, 180]}, {"translate": [0, 0, 1]}]})
    return load_scene_dict(data, file=path)


@pytest.fixture(scope="module")
def closed_box_open_share(vct):
    scene = _closed_box()
    out = {}
    for name, cfg in (("default", {}), ("opacity", {"opacity_interp": "opacity"}),
                      ("projected", {"aniso_blend": "projected"}), ("lod-1", {"lod_bias": -1.0})):
        share, covered = vct.cone_transmittance(scene, config=cfg)
        assert covered.sum() == covered.size  # the camera sees walls only
        out[name] = share[covered]
    return out


def test_closed_box_cones_end_on_the_walls(closed_box_open_share):
    d = closed_box_open_share["default"]
    # measured: mean 0.077, max 0.23 (truth 0); almost all of it is cones that left the grid
    assert d[:, 0].mean() < 0.1
    assert d[:, 0].max() < 0.35
    np.testing.assert_array_less(d[:, 1] + d[:, 2], d[:, 0] + 1e-6)  # parts never exceed the total


def test_opacity_interpolation_lets_cones_through_walls(closed_box_open_share):
    """The old model (opacity interpolated), kept as a knob: measured mean 0.127, 1.6x the default's."""
    old, new = closed_box_open_share["opacity"][:, 0], closed_box_open_share["default"][:, 0]
    assert old.mean() > 0.1
    assert old.mean() > 1.4 * new.mean()


def test_projected_blend_closes_oblique_walls(closed_box_open_share):
    """|dir_i|-weighted optical depths keep a wall opaque at every angle: measured 0.015 vs 0.077."""
    pr, new = closed_box_open_share["projected"][:, 0], closed_box_open_share["default"][:, 0]
    assert pr.mean() < 0.03
    assert pr.mean() < 0.4 * new.mean()


def test_cornell_energy_matches_mitsuba(vct):
    """Mean indirect over the image vs Mitsuba at 96x72 (64 spp): measured 0.868 (opacity
    interpolated, the old default: 0.722; the issue's target is 0.85-1.15)."""
    scene = load_scene("cornell", size=(96, 72))
    ref = get_reference(scene, spp=64, seed=0)[0].images["indirect"]
    ratios = {name: float(vct.render(scene, config=cfg).images["indirect"].mean() / ref.mean())
              for name, cfg in (("default", {}), ("opacity", {"opacity_interp": "opacity"}))}
    assert 0.85 <= ratios["default"] <= 1.15
    assert ratios["opacity"] < 0.8


def test_new_knobs_validated(vct):
    with pytest.raises(ConfigError, match="aniso_blend"):
        vct.make_config({"aniso_blend": "dir3"})
    with pytest.raises(ConfigError, match="opacity_interp"):
        vct.make_config({"opacity_interp": "alpha"})
    cfg = vct.make_config({})
    assert (cfg.aniso_blend, cfg.opacity_interp) == ("dir2", "optical_depth")


def test_opaque_optical_depth_constant_matches_the_shaders():
    import math
    import re
    from pathlib import Path

    from renderers.vct.passes.inject import TAU_OPAQUE

    glsl = (Path(__file__).parent.parent / "renderers" / "vct" / "glsl" / "voxel_grid.glsl").read_text()
    value = float(re.search(r"const float TAU_OPAQUE = ([0-9.]+);", glsl).group(1))
    assert value == pytest.approx(TAU_OPAQUE, abs=1e-6)
    assert TAU_OPAQUE == pytest.approx(-math.log(0.01), rel=1e-6)  # one opaque texel leaves 1 %


def test_finer_lod_keeps_the_closed_box_closed(closed_box_open_share):
    """``lod_bias = -1`` reads one level finer than the footprint and counts the step's optical depth in
    texels of that level, so a wall stays as opaque: the open share must not rise (measured 0.058 vs
    the default's 0.077; with the step's opacity left in texels of the footprint's level, Cornell's
    mean indirect fell from 0.87x to 0.74x Mitsuba's at 160x120)."""
    fine, new = closed_box_open_share["lod-1"][:, 0], closed_box_open_share["default"][:, 0]
    assert fine.mean() < 0.1
    assert fine.mean() <= new.mean()


def _leaked_light_by_lod_bias(vct, name):
    """{lod_bias: leaked light} of VCT on leak scene ``name`` at 96x54, for the default level and -1."""
    from harness.metrics import leaked_light
    from scenes.leak import region_masks

    scene = load_scene(name, size=(96, 54))
    zero, lit = region_masks(scene)
    return {lb: leaked_light(vct.render(scene, config={"lod_bias": lb}).images["indirect"], zero, lit,
                             n_boot=1).value for lb in (0.0, -1.0)}


@pytest.mark.parametrize("name", ["leak-thin", "leak-thick"])
def test_finer_lod_leaks_less_through_walls(vct, name):
    """A lookup at the footprint's level spreads over +-1 texel, one diameter past the sample's sphere,
    so a cone beside a wall reads the floor behind it; at ``lod_bias = -1`` the support is the sphere.
    Known truth: the zero region's light is 0 (docs/LEAK_SCENES.md).  Measured at 96x54: leaked light
    leak-thin 0.46 -> 0.18, leak-thick 0.49 -> 0.14 (the same at 160x90)."""
    leak = _leaked_light_by_lod_bias(vct, name)
    assert leak[-1.0] < 0.6 * leak[0.0]
    assert leak[-1.0] < 0.3


def test_finer_lod_leaks_less_on_the_held_out_door(vct):
    """The same on the held-out doorway (scenes/data/leak-door.toml, added after the knob was measured on
    the three leak scenes): measured 0.46 -> 0.29 at 96x54 (160x90: 0.47 -> 0.29)."""
    leak = _leaked_light_by_lod_bias(vct, "leak-door")
    assert leak[-1.0] < 0.8 * leak[0.0]


def test_lod_bias_validated(vct):
    with pytest.raises(ConfigError, match="lod_bias"):
        vct.make_config({"lod_bias": -5.0})
    assert vct.make_config({}).lod_bias == 0.0  # Crassin et al.'s level, log2(diameter / voxel)
