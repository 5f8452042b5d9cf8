"""Voxel cone tracing (renderers/vct): conservation of area and flux through voxelize/inject,
level-0 radiance of a lit plane, one-sidedness of the directional voxels, shared cone sets, and
rendering every shipped scene through the registry."""
from __future__ import annotations

import math

import numpy as np
import pytest

from renderers.gl.cones import ARRANGEMENTS, CONE_COUNTS, cone_set, tangent_frame
from renderers.gl.lights import light_view
from renderers.registry import create_renderer
from renderers.vct.passes.grid import AREA_SCALE, grid_phase_offset, voxel_grid
from renderers.vct.passes.inject import flux_scale
from scenes import load_scene
from scenes.errors import ConfigError
from scenes.loader import load_scene_dict

# SSBO slots (renderers/vct/glsl/voxel_grid.glsl)
VOX_AREA, VOX_PROJ, VOX_FLUX, VOX_DIR_FLUX = 0, 1, 7, 10
SMALL = {"resolution": 32, "rsm_size": 128, "supersample": 1}


@pytest.fixture(scope="module")
def vct():
    r = create_renderer("vct")
    yield r
    r.close()


def _surface_area(scene) -> float:
    total = 0.0
    for m in scene.meshes:
        p = m.positions.astype(np.float64)[m.faces]
        total += 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum()
    return total



def _rsm_flux_total(r, scene, size) -> np.ndarray:
    maps = r.map_pass.run(r.resources, scene, light_view(scene, size=size))
    w, h = maps.flux.size
    return np.frombuffer(maps.flux.read(), dtype=np.float32).reshape(h, w, 4)[..., :3].sum(axis=(0, 1))


@pytest.mark.parametrize("voxel_supersample,grid_phase", [(1, 0), (2, 0), (2, 3)])
def test_voxelize_conserves_area_and_inject_conserves_flux(vct, voxel_supersample, grid_phase):
    scene = load_scene("cornell", size=(32, 32))
    vct.render(scene, config={**SMALL, "voxel_supersample": voxel_supersample, "grid_phase": grid_phase})
    acc = vct.read_accumulators().astype(np.float64)
    g = vct.grid
    area = acc[..., VOX_AREA].sum() / AREA_SCALE * g.voxel_size ** 2
    assert area == pytest.approx(_surface_area(scene), rel=0.03)
    # every surface of the closed box is axis-aligned up to the boxes' rotation: the projected areas
    # of the six directions add up to sum A (|nx| + |ny| + |nz|) >= A
    proj = acc[..., VOX_PROJ:VOX_PROJ + 6].sum() / AREA_SCALE * g.voxel_size ** 2
    assert area <= proj <= math.sqrt(3) * area
    scale = flux_scale(scene, light_view(scene, size=SMALL["rsm_size"]))
    injected = acc[..., VOX_FLUX:VOX_FLUX + 3].sum(axis=(0, 1, 2)) / scale
    np.testing.assert_allclose(injected, _rsm_flux_total(vct, scene, SMALL["rsm_size"]), rtol=2e-3)


def test_grid_phase_places_the_grid_by_sub_voxel_shifts(vct):
    assert grid_phase_offset(0) == (0.0, 0.0, 0.0)
    pts = np.array([grid_phase_offset(i) for i in range(1, 65)])
    assert np.all(pts >= -0.5) and np.all(pts < 0.5)
    # low discrepancy: along every axis each quarter of [-0.5, 0.5) holds 16 +- 4 of the first 64 placements,
    # and placements 1..7 (a sweep 0..7) put at least 3 on either side of 0 per axis
    for axis in range(3):
        assert np.all(np.abs(np.histogram(pts[:, axis], np.linspace(-0.5, 0.5, 5))[0] - 16) <= 4)
    assert np.all((pts[:7] > 0).sum(axis=0) >= 3) and np.all((pts[:7] < 0).sum(axis=0) >= 3)
    scene = load_scene("cornell", size=(32, 24))
    g0 = voxel_grid(scene, 32)
    g5 = voxel_grid(scene, 32, grid_phase_offset(5))
    np.testing.assert_allclose(np.subtract(g5.origin, g0.origin), np.multiply(grid_phase_offset(5), g0.voxel_size),
                               rtol=0, atol=1e-12)
    lo, hi = scene.bounds()  # the scene stays at least half a voxel inside the shifted grid
    assert np.all(lo - np.array(g5.origin) >= 0.5 * g5.voxel_size - 1e-9)
    assert np.all(np.array(g5.origin) + g5.extent - hi >= 0.5 * g5.voxel_size - 1e-9)
    with pytest.raises(ValueError, match="grid phase"):
        voxel_grid(scene, 32, (0.6, 0.0, 0.0))
    base = vct.render(scene, config=SMALL)
    same = vct.render(scene, config={**SMALL, "grid_phase": 0})
    moved = vct.render(scene, config={**SMALL, "grid_phase": 5})
    np.testing.assert_array_equal(base.images["indirect"], same.images["indirect"])
    assert moved.stats["voxel_grid_phase"] == pytest.approx(list(grid_phase_offset(5)))
    assert not np.array_equal(base.images["indirect"], moved.images["indirect"])
    with pytest.raises(ConfigError, match="grid_phase"):
        vct.render(scene, config={**SMALL, "grid_phase": -1})


def test_lit_plane_level0_radiance_and_one_sidedness(vct):
    # A 2 x 2 plane facing +y under a vertical sun: radiance albedo * E / pi seen by rays travelling
    # down (-y), nothing and no opacity for rays travelling up (they meet its back).
    albedo, e = 0.6, 3.0
    scene = load_scene_dict({
        "name": "plane",
        "camera": {"position": [0.0, 3.0, 3.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0],
                   "fov": 60.0, "resolution": [32, 32]},
        "light": {"type": "directional", "direction": [0.0, -1.0, 0.0], "irradiance": [e] * 3},
        "materials": {"grey": {"albedo": [albedo] * 3}},
        "shapes": [{"name": "floor", "type": "rectangle", "material": "grey",
                    "to_world": [{"rotate": [1, 0, 0, -90]}]}],
    })
    vct.render(scene, config={"resolution": 32, "rsm_size": 512, "supersample": 1})
    res = vct.grid.resolution
    down, up = vct.read_level0(vct.storage.aniso[3]), vct.read_level0(vct.storage.aniso[2])
    iso = vct.read_level0(vct.storage.texture)
    occupied = iso[..., 3] > 0.99
    # interior voxels of the plane (the outermost ring is partly covered)
    interior = occupied.copy()
    interior[:, :, :2] = interior[:, :, -2:] = interior[:2] = interior[-2:] = False
    assert interior.sum() > 400
    expected = albedo * e / math.pi
    assert down[interior][:, 0].mean() == pytest.approx(expected, rel=0.02)
    assert iso[interior][:, 0].mean() == pytest.approx(expected, rel=0.02)
    assert np.all(down[interior][:, 3] > 0.99)
    assert np.abs(up[occupied]).max() == 0.0
    for k in (0, 1, 4, 5):  # rays parallel to the plane: no opacity, no light
        assert np.abs(vct.read_level0(vct.storage.aniso[k])[occupied]).max() < 1e-3


@pytest.mark.parametrize("n", CONE_COUNTS)
@pytest.mark.parametrize("arrangement", ARRANGEMENTS)
def test_cone_sets(n, arrangement):
    c = cone_set(n, arrangement)
    assert c.directions.shape == (n, 3) and c.weights.shape == (n,)
    np.testing.assert_allclose(np.linalg.norm(c.directions, axis=1), 1.0, atol=1e-6)
    assert c.directions[:, 2].min() > 0.0
    assert c.weights.sum() == pytest.approx(1.0, abs=1e-5) and c.weights.min() > 0.0
    mean = (c.weights[:, None] * c.directions).sum(0)
    assert np.abs(mean[:2]).max() < 0.03
    if arrangement == "vxgi":
        # the public voxel cone tracers' set: normal + n-1 at 60 deg, half-angle 30 deg, weights 1/4 and the rest
        # shared (n = 6: pi/4 and 3 pi/20 over pi, as published); its mean cosine is 1/4 + 3/4 cos 60 = 0.625,
        # under the hemisphere's 2/3 (a coarser quadrature than the cell-weighted sets)
        assert math.degrees(c.half_angle) == pytest.approx(30.0)
        np.testing.assert_allclose(np.degrees(np.arccos(c.directions[1:, 2])), 60.0, atol=1e-4)
        assert c.weights[0] == pytest.approx(0.25) and np.allclose(c.weights[1:], 0.75 / (n - 1))
        if n == 6:
            np.testing.assert_allclose(c.weights * math.pi, [math.pi / 4] + [3 * math.pi / 20] * 5, rtol=1e-6)
        assert mean[2] == pytest.approx(0.625, abs=1e-6)
    else:
        assert math.cos(c.half_angle) == pytest.approx(1.0 - 1.0 / n)
        # cosine-weighted mean direction of the hemisphere is (0, 0, 2/3); one direction per cell is a
        # quadrature of it: balanced sideways, and within 0.07 along z (measured 0.697..0.727)
        assert 2.0 / 3.0 <= mean[2] < 2.0 / 3.0 + 0.07
    u = c.uniform_array()
    assert u.shape == (16, 4) and np.all(u[n:] == 0.0)
    if arrangement == "rings":
        ring = c.weights[1:n if n != 16 else 6]
        np.testing.assert_allclose(ring, ring[0], rtol=1e-2)


def test_tangent_frame_orthonormal():
    for nrm in ([0, 0, 1], [1, 0, 0], [0.3, -0.9, 0.2], [0, -1, 0]):
        f = tangent_frame(nrm)
        np.testing.assert_allclose(f.T @ f, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(f[:, 2], np.asarray(nrm) / np.linalg.norm(nrm), atol=1e-12)


def test_knobs_validated(vct):
    with pytest.raises(ConfigError, match="resolution"):
        vct.make_config({"resolution": 100})
    with pytest.raises(ConfigError, match="cones"):
        vct.make_config({"cones": 7})


@pytest.mark.parametrize("name", ["cornell", "cornell-glossy", "occluder"])
def test_renders_shipped_scenes(vct, name):
    scene = load_scene(name, size=(64, 48))
    f = vct.render(scene, config={"rsm_size": 256})
    ind = f.images["indirect"]
    assert f.renderer == "vct" and ind.shape == (48, 64, 3)
    assert np.isfinite(ind).all() and ind.min() >= 0.0 and ind.mean() > 0.0
    np.testing.assert_allclose(f.images["total"], f.images["direct"] + ind, rtol=1e-6)
    assert {"vct.voxelize", "vct.inject", "vct.mipmap", "vct.trace"} <= set(f.timings_ms)
    r = f.stats["voxel_resolution"]
    levels = int(math.log2(r)) + 1
    chain = sum(8 * (r >> i) ** 3 for i in range(levels))
    # SSBO + the isotropic texture, the six directional ones and the axis-occupancy one, whole mip chains
    assert f.stats["voxel_bytes"] == 28 * 4 * r ** 3 + 8 * chain
    assert f.stats["gpu_bytes"] >= f.stats["voxel_bytes"]


def test_specular_cone_only_adds_on_glossy(vct):
    scene = load_scene("cornell-glossy", size=(48, 48))
    on = vct.render(scene, config={"rsm_size": 256}).images["indirect"]
    off = vct.render(scene, config={"rsm_size": 256, "specular": False}).images["indirect"]
    plain = load_scene("cornell", size=(48, 48))
    p_on = vct.render(plain, config={"rsm_size": 256}).images["indirect"]
    p_off = vct.render(plain, config={"rsm_size": 256, "specular": False}).images["indirect"]
    np.testing.assert_array_equal(p_on, p_off)  # no glossy material: the knob changes nothing
    assert on.sum() > off.sum() * 1.02


@pytest.mark.sponza
def test_renders_sponza(vct):
    from scenes.errors import AssetNotFoundError

    try:
        scene = load_scene("sponza", size=(64, 36))
    except AssetNotFoundError:
        pytest.skip("Crytek Sponza asset not found")
    f = vct.render(scene, config={"rsm_size": 256})
    assert np.isfinite(f.images["indirect"]).all() and f.images["indirect"].mean() > 0.0
