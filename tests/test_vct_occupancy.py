"""VCT opacity models (renderers/vct, issue 16): occupancy leaves are opaque whatever the wall's
slope, conservative voxelization marks every voxel a triangle touches, and a thin wall removes most
of the light the cones gather behind it (``occluder``: Mitsuba's receiver indirect is exactly 0)."""
from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from renderers.registry import create_renderer
from scenes.loader import load_scene_dict, scene_path

# the world-aligned grid: these tests need a wall tilted against the grid (in its own frame, the default
# grid_axes = "scene", the tilted plane lies on the grid's axes; tests/test_scene_axes.py)
SMALL = {"resolution": 32, "rsm_size": 256, "supersample": 1, "grid_axes": "world"}


@pytest.fixture(scope="module")
def vct():
    r = create_renderer("vct")
    yield r
    r.close()



def _tilted_plane(angle_deg: float):
    """A 2 x 2 plane through the origin, facing +y tilted by ``angle_deg`` about z, under a sun."""
    return load_scene_dict({
        "name": "tilted",
        "camera": {"position": [0.0, 3.0, 3.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0],
                   "fov": 60.0, "resolution": [32, 32]},
        "light": {"type": "directional", "direction": [0.0, -1.0, 0.0], "irradiance": [3.0] * 3},
        "materials": {"grey": {"albedo": [0.6] * 3}},
        "shapes": [
            {"name": "plane", "type": "rectangle", "material": "grey",
             "to_world": [{"rotate": [1, 0, 0, -90]}, {"rotate": [0, 0, 1, angle_deg]}]},
            # a small far box makes the grid larger than the plane (voxels are not the plane's cells)
            {"name": "box", "type": "cube", "material": "grey",
             "to_world": [{"scale": [0.05, 0.05, 0.05]}, {"translate": [1.6, 1.3, 1.1]}]},
        ],
    })


def _plane_voxels(grid, normal, margin: float):
    """Voxel masks (z, y, x): voxels whose cube the plane through the origin crosses with its
    signed distance below ``margin`` times the cube's support (1 = touching)."""
    r = grid.resolution
    idx = np.arange(r) + 0.5
    z, y, x = np.meshgrid(idx, idx, idx, indexing="ij")
    c = np.stack([x, y, z], -1) * grid.voxel_size + np.asarray(grid.origin)
    d = np.abs(c @ normal)
    support = 0.5 * grid.voxel_size * np.abs(normal).sum()
    # stay away from the rectangle's border (|u|, |v| < 0.8 in its own frame)
    t = np.cross(normal, [0.0, 0.0, 1.0])
    t /= np.linalg.norm(t)
    inside = (np.abs(c @ t) < 0.8) & (np.abs(c[..., 2]) < 0.8)
    return inside & (d < margin * support)


@pytest.mark.parametrize("angle", [25.0, 40.0])
def test_occupancy_makes_a_tilted_wall_opaque_and_projected_area_does_not(vct, angle):
    scene = _tilted_plane(angle)
    a = math.radians(angle)
    normal = np.array([-math.sin(a), math.cos(a), 0.0])
    alphas = {}
    for model in ("occupancy", "projected_area"):
        vct.render(scene, config={**SMALL, "opacity_model": model})
        res = vct.grid.resolution
        hit = _plane_voxels(vct.grid, normal, 0.9)
        assert hit.sum() > 200
        # rays travelling -y and +x meet the plane's front: textures 3 and 0
        alphas[model] = np.concatenate([vct.read_level0(vct.storage.aniso[k])[hit][:, 3] for k in (3, 0)])
        # rays travelling +y meet its back: transparent, except voxels that got injected flux but
        # no rasterised area (resolve.comp's fallback makes them a full voxel; measured 0-8 %)
        up = vct.read_level0(vct.storage.aniso[2])[hit][:, 3]
        print(model, "back-opaque fraction", float((up > 0).mean()))
        assert (up > 0).mean() < 0.12
    assert alphas["occupancy"].min() == pytest.approx(1.0, abs=1e-3)  # every crossed voxel is opaque
    # partly crossed voxels are partly transparent in the old model (measured mean %.2f)
    print({k: round(float(v.mean()), 3) for k, v in alphas.items()})
    assert alphas["projected_area"].mean() < 0.9


def test_conservative_voxelization_marks_every_touched_voxel(vct):
    scene = _tilted_plane(35.0)
    a = math.radians(35.0)
    normal = np.array([-math.sin(a), math.cos(a), 0.0])
    occupied = {}
    for conservative in (True, False):
        vct.render(scene, config={**SMALL, "conservative": conservative})
        occupied[conservative] = vct.read_accumulators()[..., 0] > 0  # voxelized area or mark
        touched = _plane_voxels(vct.grid, normal, 0.9)
        missed = touched & ~occupied[conservative]
        if conservative:
            assert missed.sum() == 0, f"conservative voxelization missed {missed.sum()} touched voxels"
        else:
            assert missed.sum() > 0  # a centre-sampled raster drops voxels the plane only clips
    # the over-estimate stays near the plane: no voxel beyond 1.5 supports is marked
    far = ~_plane_voxels(vct.grid, normal, 1.5) & _plane_voxels(vct.grid, normal, 1e9)
    assert (occupied[True] & far).sum() == 0


def _occluder(*, wall: bool):
    path = scene_path("occluder")
    data = tomllib.loads(path.read_text())
    data["camera"]["resolution"] = [96, 54]
    if not wall:
        data["shapes"] = [s for s in data["shapes"] if s["name"] != "wall"]
    return load_scene_dict(data, file=path)


def test_thin_wall_blocks_the_cones(vct):
    """Receiver right of the occluder's wall (x > 0.1): its indirect with the wall, as a fraction of
    the same renderer's indirect without it.  Mitsuba: exactly 0."""
    scene, open_scene = _occluder(wall=True), _occluder(wall=False)
    cam = scene.camera
    fractions = {}
    for model in ("occupancy", "projected_area"):
        img = vct.render(scene, config={"opacity_model": model}).images["indirect"]
        pos = vct.gbuffer_pass.run(vct.resources, cam, width=cam.width, height=cam.height).read("position")
        receiver = (pos[..., 3] > 0.5) & (pos[..., 0] > 0.1)
        assert receiver.sum() > 300
        open_img = vct.render(open_scene, config={"opacity_model": model}).images["indirect"]
        fractions[model] = float(img[receiver].mean() / open_img[receiver].mean())
    print(f"receiver leak (with wall / without): {fractions}")
    # measured at 96x54 (defaults: grid_border exit, optical-depth interpolation): occupancy 0.059,
    # projected_area 0.093 (0.097 / 0.133 with opacity interpolated) -- the wall removes ~94 % of
    # what the cones gather; the rest is the coarse-mip leak of wide cones
    # (renderers/vct/README.md)
    assert fractions["occupancy"] < 0.5
    assert fractions["occupancy"] <= fractions["projected_area"] * 1.02
