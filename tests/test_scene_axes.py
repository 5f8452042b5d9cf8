"""A scene's own box frame (renderers/gl/axes.py): the axes of LRSM's facing textures (knob ``facing_axes``)
and of VCT's voxel grid (knob ``grid_axes``).

Known truths: every shipped scene is built on the world axes, so its frame is exactly the identity (its
images are bit for bit those of the world axes); a box scene turned about a tilted axis has the turned
frame, in which its surfaces are as axis-aligned as before; and both techniques then render the turned box
as the untouched one, which they did not with world axes (an outside probe: Cornell turned 35 degrees about
(0.6, 0.7, 0.2) read 1.32x Mitsuba's mean indirect with LRSM, 0.96x untouched; VCT 0.75x, 0.86x untouched).
"""
from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from harness.metrics import relmse
from renderers.gl.axes import _normals_areas, axes_score, scene_axes
from scenes import load_scene
from scenes.loader import load_scene_dict
from scenes.transform import transform_scene_data

DATA = Path(__file__).resolve().parents[1] / "scenes" / "data"
TILT = dict(rotate_y=35.0, axis=(0.6, 0.7, 0.2))


@pytest.fixture(scope="module")
def lrsm_renderer():
    from renderers.registry import create_renderer

    r = create_renderer("lrsm")
    yield r
    r.close()


@pytest.mark.parametrize("name", ["cornell", "cornell-glossy", "occluder", "leak-thin", "leak-thick", "leak-window",
                                  "sponza"])
def test_shipped_scenes_keep_the_world_axes(name):
    from scenes.errors import AssetNotFoundError

    try:
        scene = load_scene(name, size=(32, 24))
    except AssetNotFoundError:
        pytest.skip("the Sponza asset is not installed (LRSM_ASSETS)")
    assert np.array_equal(scene_axes(scene), np.eye(3))


@pytest.mark.parametrize("name", ["cornell", "occluder"])
def test_a_tilted_box_gets_its_turned_frame(name):
    d = tomllib.loads((DATA / f"{name}.toml").read_text())
    a, b = load_scene_dict(d, size=(32, 24)), load_scene_dict(transform_scene_data(d, **TILT), size=(32, 24))
    na, aa = _normals_areas(a)
    nb, ab = _normals_areas(b)
    assert axes_score(np.eye(3), nb, ab) > axes_score(np.eye(3), na, aa) + 0.15  # world axes: far off
    r = scene_axes(b)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-9)
    assert np.linalg.det(r) == pytest.approx(1.0)
    assert axes_score(r, nb, ab) == pytest.approx(axes_score(np.eye(3), na, aa), abs=1e-4)
    # r undoes the turn up to the axes' order and signs: r @ turn is a signed permutation
    import oracle

    turn = oracle.rotation(TILT["axis"], TILT["rotate_y"])
    np.testing.assert_allclose(np.abs(r @ turn), np.round(np.abs(r @ turn)), atol=1e-3)


@pytest.mark.parametrize("name, scene_bound, world_floor", [("cornell", 0.03, 0.1), ("occluder", 0.1, 1.0)])
def test_lrsm_renders_a_tilted_box_as_the_untouched_one(lrsm_renderer, name, scene_bound, world_floor):
    """Camera and light turn with the box, so the true image is the same: with the scene's axes (the default)
    LRSM's stays close (measured relMSE 0.014 Cornell, 0.044 occluder at 64x48); with world axes it did not
    (0.149, 2.14: tilted walls over-bright, mean 1.38x / 2.44x)."""
    d = tomllib.loads((DATA / f"{name}.toml").read_text())
    a = load_scene_dict(d, size=(64, 48))
    b = load_scene_dict(transform_scene_data(d, **TILT), size=(64, 48))
    ref = lrsm_renderer.render(a).images["indirect"]
    scene = lrsm_renderer.render(b).images["indirect"]
    world = lrsm_renderer.render(b, config={"facing_axes": "world"}).images["indirect"]
    assert relmse(ref, scene).value < scene_bound and relmse(ref, world).value > world_floor
    assert abs(scene.mean() / ref.mean() - 1.0) < 0.3 and world.mean() / ref.mean() > 1.3


@pytest.fixture(scope="module")
def vct_renderer():
    from renderers.registry import create_renderer

    r = create_renderer("vct")
    yield r
    r.close()


@pytest.mark.parametrize("name, scene_bound, world_floor", [("cornell", 0.015, 0.025), ("occluder", 0.1, 1.0)])
def test_vct_renders_a_tilted_box_as_the_untouched_one(vct_renderer, name, scene_bound, world_floor):
    """VCT's grid in the scene's frame (the default): measured relMSE 0.0046 Cornell, 0.032 occluder at 64x48
    against the untouched box; the world-aligned grid 0.037 / 1.78 (Cornell's mean 0.86x the untouched)."""
    d = tomllib.loads((DATA / f"{name}.toml").read_text())
    a = load_scene_dict(d, size=(64, 48))
    b = load_scene_dict(transform_scene_data(d, **TILT), size=(64, 48))
    ref = vct_renderer.render(a).images["indirect"]
    scene = vct_renderer.render(b).images["indirect"]
    assert not np.array_equal(np.asarray(vct_renderer.grid.frame), np.eye(3).reshape(-1))
    world = vct_renderer.render(b, config={"grid_axes": "world"}).images["indirect"]
    assert relmse(ref, scene).value < scene_bound and relmse(ref, world).value > world_floor


def test_vct_grid_in_the_scene_frame_conserves_area(vct_renderer):
    """Known truth: voxelized in the tilted box's frame, the voxels' areas add up to the scene's surface
    area, and its walls lie on the grid's axes again (projected areas = area, as for the untouched box)."""
    from renderers.vct.passes.grid import AREA_SCALE

    VOX_AREA, VOX_PROJ = 0, 1  # slots of glsl/voxel_grid.glsl

    d = tomllib.loads((DATA / "cornell.toml").read_text())
    out = {}
    for label, data in (("untouched", d), ("tilted", transform_scene_data(d, **TILT))):
        s = load_scene_dict(data, size=(32, 24))
        vct_renderer.render(s, config={"resolution": 32, "rsm_size": 64})
        acc = vct_renderer.read_accumulators().astype(np.float64)
        g = vct_renderer.grid
        out[label] = (acc[..., VOX_AREA].sum() / AREA_SCALE * g.voxel_size ** 2,
                      acc[..., VOX_PROJ:VOX_PROJ + 6].sum() / AREA_SCALE * g.voxel_size ** 2)
    total = sum(0.5 * np.linalg.norm(np.cross(m.positions[m.faces[:, 1]] - m.positions[m.faces[:, 0]],
                                              m.positions[m.faces[:, 2]] - m.positions[m.faces[:, 0]]), axis=1).sum()
                for m in load_scene_dict(d, size=(32, 24)).meshes)
    assert out["tilted"][0] == pytest.approx(total, rel=0.03)
    assert out["tilted"][1] == pytest.approx(out["untouched"][1], rel=0.03)


def test_one_tilted_plane_gets_its_own_frame():
    """A scene whose only direction is one tilted floor has no pair of orthogonal dominant normals: its frame
    comes from that normal alone (completed by a world axis), which puts the floor on an axis (score 1)."""
    s = load_scene_dict({
        "name": "tilted-floor",
        "camera": {"position": [0.0, 3.0, 3.0], "target": [0.0, 0.0, 0.0], "fov": 60.0, "resolution": [32, 32]},
        "light": {"type": "directional", "direction": [0.0, -1.0, 0.0], "irradiance": [3.0] * 3},
        "materials": {"grey": {"albedo": [0.6] * 3}},
        "shapes": [{"name": "floor", "type": "rectangle", "material": "grey",
                    "to_world": [{"rotate": [1, 0, 0, -90]}, {"rotate": [0.3, 0.2, 1.0, 28.0]}]}]})
    n, a = _normals_areas(s)
    assert axes_score(np.eye(3), n, a) > 1.2
    assert axes_score(scene_axes(s), n, a) == pytest.approx(1.0, abs=1e-6)
