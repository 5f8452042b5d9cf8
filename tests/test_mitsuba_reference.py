"""The Mitsuba one-bounce reference against closed-form radiance, and its bookkeeping.

Analytic cases: a Lambert plane under a directional light (rho E cos / pi), under
a spot light inside the beam and in the falloff band (rho I f(theta) cos / (pi d^2)
with Mitsuba's linear falloff), a closed white box (indirect > 0) and the same
box with a black bounce surface (indirect = 0).  Also: textures survive without
sRGB decoding and with v = 0 at the top, blendbsdf lobe order, alpha masks,
determinism, the halves, the variant choice.
"""
from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from renderers.mitsuba import scene_builder
from renderers.mitsuba.renderer import MitsubaConfig, integrator_kind, pass_seed, split_spp
from renderers.mitsuba.variant import activate
from scenes import load_scene, load_scene_dict
from scenes.model import Material, Texture

LIBLLVM19 = Path("/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1")
LIBLLVM15 = Path("/usr/lib/x86_64-linux-gnu/libLLVM-15.so.1")


def _plane(light: dict, *, albedo=(0.2, 0.5, 0.8), camera=None, size=(16, 16), extra_shapes=(),
           extra_materials=None) -> object:
    """A 2x2 Lambert rectangle at z = 0 (normal +Z) seen head-on from +Z, filling the image."""
    cam = camera or {"position": [0, 0, 1.0], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 90.0}
    mats = {"plane": {"albedo": list(albedo)}}
    mats.update(extra_materials or {})
    return load_scene_dict({
        "name": "plane",
        "camera": {**cam, "resolution": list(size)},
        "light": light,
        "materials": mats,
        "shapes": [{"name": "plane", "type": "rectangle", "material": "plane"}, *extra_shapes],
    })


# -- analytic direct light ------------------------------------------------------------------------

def test_directional_light_on_lambert_plane(mitsuba_renderer):
    rho = np.array([0.2, 0.5, 0.8])
    e = np.array([2.0, 3.0, 4.0])
    theta = math.radians(35.0)
    light = {"type": "directional", "direction": [math.sin(theta), 0.0, -math.cos(theta)], "irradiance": list(e)}
    f = mitsuba_renderer.render(_plane(light, albedo=rho), config={"spp": 4})
    expected = rho * e * math.cos(theta) / math.pi
    # A delta light on a plane that fills the image: every sample sees the same radiance.
    np.testing.assert_allclose(f.images["direct"], np.broadcast_to(expected, (16, 16, 3)), rtol=2e-5)
    # A single plane cannot light itself: no indirect light at all.
    assert np.abs(f.images["indirect"]).max() == 0.0
    np.testing.assert_array_equal(f.images["total"], f.images["direct"])


def _spot_expected(scene, *, rho, intensity, d, cutoff, beam, sub=12) -> np.ndarray:
    """Box-filtered analytic image rho I f(theta) cos / (pi r^2) (mean over sub x sub points per pixel),
    the per-pixel standard deviation of that radiance over the pixel, and theta (deg) at every point."""
    cam = scene.camera
    r, u, fwd = cam.basis()
    tx = math.tan(math.radians(cam.fov) / 2)
    ty = tx / cam.aspect
    offs = (np.arange(sub) + 0.5) / sub
    xs = ((np.arange(cam.width)[:, None] + offs[None, :]).ravel() / cam.width * 2 - 1) * tx
    ys = (1 - (np.arange(cam.height)[:, None] + offs[None, :]).ravel() / cam.height * 2) * ty
    dirs = fwd + xs[None, :, None] * r + ys[:, None, None] * u  # (H*sub, W*sub, 3)
    o = np.asarray(cam.position)
    t = -o[2] / dirs[..., 2]
    p = o + t[..., None] * dirs  # points on z = 0
    to_p = p - np.array([0.0, 0.0, d])
    dist = np.linalg.norm(to_p, axis=-1)
    theta = np.degrees(np.arccos(np.clip(-to_p[..., 2] / dist, -1, 1)))
    falloff = np.where(theta <= beam, 1.0, np.clip((cutoff - theta) / (cutoff - beam), 0.0, 1.0))
    cos_i = d / dist
    lum = falloff * cos_i / (math.pi * dist**2)
    per_pixel = lum.reshape(cam.height, sub, cam.width, sub)
    scale = (np.asarray(rho) * np.asarray(intensity))[None, None, :]
    return per_pixel.mean(axis=(1, 3))[..., None] * scale, per_pixel.std(axis=(1, 3))[..., None] * scale, theta


def test_spot_light_inside_beam_and_in_falloff_band(mitsuba_renderer):
    rho, inten, d, cutoff, beam = (0.7, 0.6, 0.5), (3.0, 2.0, 1.0), 1.0, 40.0, 20.0
    light = {"type": "spot", "position": [0, 0, d], "target": [0, 0, 0], "cutoff_angle": cutoff,
             "beam_width": beam, "intensity": list(inten)}
    cam = {"position": [0, 0, 3.0], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 60.0}
    w, h = 40, 24  # not square: checks fov_axis 'x' and the aspect ratio too
    scene = _plane(light, albedo=rho, camera=cam, size=(w, h))
    spp = 1024
    f = mitsuba_renderer.render(scene, config={"spp": spp})
    expected, spread, theta_sub = _spot_expected(scene, rho=rho, intensity=inten, d=d, cutoff=cutoff, beam=beam)
    theta = theta_sub.reshape(h, 12, w, 12).mean(axis=(1, 3))
    img = f.images["direct"]
    # the pixel nearest theta = 10 deg (flat part of the beam) and theta = 30 deg (middle of the falloff band)
    for target, tol in ((10.0, 2e-3), (30.0, 1e-2)):
        iy, ix = np.unravel_index(np.argmin(np.abs(theta - target)), theta.shape)
        assert abs(theta[iy, ix] - target) < 1.5
        np.testing.assert_allclose(img[iy, ix], expected[iy, ix], rtol=tol, err_msg=f"theta={target}")
    # closed form at the beam pixel, without the box average: rho I cos^3 / (pi d^2)
    iy, ix = np.unravel_index(np.argmin(np.abs(theta - 10.0)), theta.shape)
    th = math.radians(theta[iy, ix])
    np.testing.assert_allclose(img[iy, ix], np.multiply(rho, inten) * math.cos(th) ** 3 / math.pi, rtol=5e-3)
    # the whole image: the only noise is where in the pixel a sample lands (the light is a delta light),
    # so each pixel is within 5 standard errors of the box-filtered closed form; nothing lit past the cut-off
    stderr = spread / math.sqrt(spp)
    assert np.all(np.abs(img - expected) <= 5 * stderr + 1e-5 * expected.max())
    assert stderr.max() < 0.02 * expected.max()  # the bound is tight enough to catch a wrong falloff
    assert np.all(img[theta > cutoff + 3.0] == 0.0)


def _box(*, floor_albedo, wall_albedo, size=(24, 24)) -> object:
    """A closed 2x2x2 box with inward-facing walls, a downward spot lighting only the floor."""
    inward = [  # rectangles face +Z before these steps
        ("floor", [{"rotate": [1, 0, 0, -90]}, {"translate": [0, -1, 0]}], "floor"),
        ("ceiling", [{"rotate": [1, 0, 0, 90]}, {"translate": [0, 1, 0]}], "wall"),
        ("back", [{"translate": [0, 0, -1]}], "wall"),
        ("front", [{"rotate": [0, 1, 0, 180]}, {"translate": [0, 0, 1]}], "wall"),
        ("left", [{"rotate": [0, 1, 0, 90]}, {"translate": [-1, 0, 0]}], "wall"),
        ("right", [{"rotate": [0, 1, 0, -90]}, {"translate": [1, 0, 0]}], "wall"),
    ]
    return load_scene_dict({
        "name": "box",
        "camera": {"position": [0, 0, 0.9], "target": [0, 0, -1], "up": [0, 1, 0], "fov": 100.0,
                   "resolution": list(size)},
        # a 25 deg cut-off from y = 0.9 reaches the floor (y = -1) within a radius 1.9 tan(25) = 0.89 < 1:
        # the walls and the ceiling get no direct light
        "light": {"type": "spot", "position": [0, 0.9, 0], "target": [0, -1, 0], "cutoff_angle": 25.0,
                  "beam_width": 20.0, "intensity": [5.0, 5.0, 5.0]},
        "materials": {"floor": {"albedo": list(floor_albedo)}, "wall": {"albedo": list(wall_albedo)}},
        "shapes": [{"name": n, "type": "rectangle", "material": m, "to_world": tw} for n, tw, m in inward],
    })


def test_closed_white_box_has_indirect_light_black_bounce_surface_has_none(mitsuba_renderer):
    white = mitsuba_renderer.render(_box(floor_albedo=(0.8,) * 3, wall_albedo=(0.8,) * 3), config={"spp": 64})
    top = slice(0, 6)  # image rows that see the ceiling and upper walls: no direct light reaches them
    assert white.images["direct"][top].max() == 0.0
    assert white.images["indirect"][top].mean() > 1e-3
    assert white.images["indirect"].min() >= 0.0
    # one bounce from a lit 0.8 floor: the unlit walls get a fraction of the floor's direct radiance
    assert white.images["indirect"][top].mean() < white.images["direct"].max()
    black = mitsuba_renderer.render(_box(floor_albedo=(0.0,) * 3, wall_albedo=(0.8,) * 3), config={"spp": 64})
    # the only lit surface is black: nothing bounces, so indirect is zero everywhere (and so is direct)
    assert np.abs(black.images["indirect"]).max() < 1e-7
    assert np.abs(black.images["total"]).max() < 1e-7


# -- materials: textures, uv orientation, blend order, alpha masks ---------------------------------

def _textured_plane(size=(16, 16)):
    """2x2 colour blocks (each 2x2 texels, so bilinear lookups inside a block are exact) on the plane."""
    block = np.array([[[0.123456, 0.654321, 0.25], [0.9, 0.05, 0.333]],
                      [[0.01, 0.2, 0.7], [0.5, 0.5, 0.0625]]], np.float32)  # row 0 = top
    tex = np.repeat(np.repeat(block, 2, axis=0), 2, axis=1)
    base = _plane({"type": "directional", "direction": [0, 0, -1], "irradiance": [math.pi] * 3}, size=size)
    mat = dataclasses.replace(base.materials[0], albedo_texture=Texture("blocks", tex))
    return dataclasses.replace(base, materials=(mat,)), block


def test_texture_values_survive_and_v0_is_top_row(mitsuba_renderer):
    scene, block = _textured_plane()
    img = mitsuba_renderer.render(scene, config={"spp": 4}).images["direct"]
    # irradiance pi head-on: radiance = albedo.  Pixels 2..5 / 10..13 lie inside each block's constant region.
    for by, rows in ((0, slice(2, 6)), (1, slice(10, 14))):
        for bx, cols in ((0, slice(2, 6)), (1, slice(10, 14))):
            np.testing.assert_allclose(img[rows, cols], np.broadcast_to(block[by, bx], (4, 4, 3)), rtol=1e-5,
                                       err_msg=f"block row {by} col {bx}")


def test_texture_lookup_at_uv_matches_the_array(mitsuba_variant):
    """Straight through the built BSDF: reflectance at the uv of texel (row 0, col 1) is that texel."""
    mi = activate(mitsuba_variant)
    scene, block = _textured_plane()
    bsdf = scene_builder.build_bsdf(mi, scene.materials[0])
    si = mi.SurfaceInteraction3f()
    si.uv = mi.Point2f(0.75, 0.25)  # top-right block
    refl = np.array(bsdf.eval_diffuse_reflectance(si)).ravel()
    np.testing.assert_allclose(refl, block[0, 1], rtol=1e-6)


def test_blendbsdf_weight_selects_diffuse_then_glossy(mitsuba_variant):
    mi = activate(mitsuba_variant)
    rho = 0.6
    ctx = mi.BSDFContext()
    si = mi.SurfaceInteraction3f()
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.wi = mi.Vector3f(0, 0, 1)
    wo = mi.Vector3f(math.sin(1.0), 0, math.cos(1.0))  # 57 deg away from the mirror direction
    vals = {}
    for w in (0.0, 0.5, 1.0):
        bsdf = scene_builder.build_bsdf(mi, Material("m", albedo=(rho,) * 3, glossy_weight=w, glossy_alpha=0.05))
        vals[w] = float(np.array(bsdf.eval(ctx, si, wo)).ravel()[0])
    ggx = mi.load_dict({"type": "roughconductor", "material": "none", "distribution": "ggx", "alpha": 0.05})
    glossy = float(np.array(ggx.eval(ctx, si, wo)).ravel()[0])
    lambert = rho / math.pi * math.cos(1.0)
    assert glossy < 0.05 * lambert  # far from the mirror direction a sharp GGX lobe is small
    assert vals[0.0] == pytest.approx(lambert, rel=1e-5)  # weight 0 = first nested = diffuse
    assert vals[1.0] == pytest.approx(glossy, rel=1e-5)  # weight 1 = second nested = GGX, F = 1
    assert vals[0.5] == pytest.approx(0.5 * lambert + 0.5 * glossy, rel=1e-5)


def _leaf_scene(alpha: np.ndarray, *, cutoff=0.5):
    """A red leaf quad at z = 0.5 over a grey floor, sun at 45 deg (leaf shadow shifted off the leaf)."""
    leaf = {"name": "leaf", "type": "rectangle", "material": "leaf", "to_world": [{"translate": [0, 0, 0.5]}]}
    base = _plane({"type": "directional", "direction": [1, 0, -1], "irradiance": [1.0] * 3}, albedo=(0.5,) * 3,
                  camera={"position": [0, 0, 2.0], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 30.0},
                  extra_shapes=[leaf], extra_materials={"leaf": {"albedo": [0.9, 0.1, 0.1]}})
    mats = list(base.materials)
    mats[1] = dataclasses.replace(mats[1], alpha_mask=Texture("alpha", alpha), alpha_cutoff=cutoff)
    return dataclasses.replace(base, materials=tuple(mats))


def test_alpha_mask_holes_pass_light(mitsuba_renderer):
    """A leaf transparent on its left half (alpha 0.49 < 0.5), opaque on its right (0.51), nearest lookup."""
    scene = _leaf_scene(np.array([[0.49, 0.51]], np.float32))
    assert integrator_kind(scene) == "volpath"
    f = mitsuba_renderer.render(scene, config={"spp": 8})
    d = f.images["direct"]
    floor = 0.5 * 1.0 * math.cos(math.radians(45)) / math.pi
    leaf = np.array([0.9, 0.1, 0.1]) * math.cos(math.radians(45)) / math.pi
    # left: the floor through the hole, lit through the transparent part of the leaf (shadow rays pass);
    # with Mitsuba 3.9.1's `path` integrator this pixel is black at max_depth=2 (the crossing counts as a bounce)
    np.testing.assert_allclose(d[8, 3], floor, rtol=1e-4)
    np.testing.assert_allclose(d[8, 12], leaf, rtol=1e-4)  # right: the opaque leaf
    assert np.all(f.images["indirect"] >= 0)


def test_path_integrator_for_scenes_without_masks():
    assert integrator_kind(load_scene("cornell", size=(8, 8))) == "path"


# -- the renderer's bookkeeping ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def cornell_frames(mitsuba_renderer):
    scene = load_scene("cornell", size=(40, 40))
    a = mitsuba_renderer.render(scene, config={"spp": 32, "seed": 3})
    b = mitsuba_renderer.render(scene, config={"spp": 32, "seed": 3})
    c = mitsuba_renderer.render(scene, config={"spp": 32, "seed": 4})
    return scene, a, b, c


def test_deterministic_for_a_seed(cornell_frames):
    _, a, b, c = cornell_frames
    for comp in ("direct", "indirect", "total"):
        np.testing.assert_array_equal(a.images[comp], b.images[comp])
        assert not np.array_equal(a.images[comp], c.images[comp])


def test_indirect_is_total_minus_direct_and_never_negative(cornell_frames):
    _, a, _, _ = cornell_frames
    np.testing.assert_allclose(a.images["indirect"], a.images["total"] - a.images["direct"], atol=1e-6)
    assert a.images["indirect"].min() >= 0.0  # same seeds: the direct part of the noise cancels exactly
    assert a.images["indirect"].mean() > 0.2 * a.images["direct"].mean()


def test_halves_are_independent_and_average_to_the_image(cornell_frames):
    _, a, _, _ = cornell_frames
    assert a.aux["spp_halves"] == (16, 16)
    for comp in ("direct", "indirect", "total"):
        h0, h1 = a.aux["halves"][comp]
        np.testing.assert_allclose((h0 + h1) / 2, a.images[comp], atol=1e-6)
        assert not np.array_equal(h0, h1)
    # noise of a half-spp estimate: the halves differ, but far less than the signal
    t0, t1 = a.aux["halves"]["total"]
    assert 0 < np.abs(t0 - t1).mean() < np.abs(a.images["total"]).mean()


def test_frame_metadata(cornell_frames, mitsuba_variant):
    _, a, _, _ = cornell_frames
    assert a.renderer == "mitsuba" and a.device == mitsuba_variant
    assert a.config == {"spp": 32, "seed": 3, "variant": mitsuba_variant}
    import mitsuba

    assert a.stats["mitsuba_version"] == mitsuba.__version__
    assert a.stats["spp"] == 32 and a.stats["seconds"] > 0
    assert {"half0.direct", "half0.total", "half1.direct", "half1.total"} <= set(a.timings_ms)


def test_odd_spp_halves_are_weighted(mitsuba_renderer):
    f = mitsuba_renderer.render(load_scene("cornell", size=(8, 8)), config={"spp": 5})
    assert f.aux["spp_halves"] == (3, 2)
    h0, h1 = f.aux["halves"]["total"]
    np.testing.assert_allclose(f.images["total"], 0.6 * h0 + 0.4 * h1, atol=1e-6)


def test_built_scene_reused_when_only_the_camera_changes(mitsuba_renderer):
    scene = load_scene("cornell", size=(16, 16))
    mitsuba_renderer.render(scene, config={"spp": 2})
    moved = scene.with_camera(dataclasses.replace(scene.camera, position=(0.1, 0.0, 3.5)))
    f = mitsuba_renderer.render(moved, config={"spp": 2})
    assert f.timings_ms["build_scene"] == 0.0


def test_image_orientation_red_wall_left(cornell_frames):
    """Camera right = image +x and row 0 = top: Cornell's red wall (x = -1) is on the left."""
    _, a, _, _ = cornell_frames
    t = a.images["total"]
    left, right = t[15:25, 1].mean(axis=0), t[15:25, -2].mean(axis=0)
    assert left[0] > 3 * left[1] and right[1] > 2 * right[0]
    assert t[-2, 20].sum() > t[1, 20].sum()  # the lit floor (bottom rows) is brighter than the ceiling


def test_progress_reaches_one(mitsuba_renderer):
    seen = []
    mitsuba_renderer.render(load_scene("cornell", size=(8, 8)), config={"spp": 4}, progress=seen.append)
    assert seen == sorted(seen) and seen[-1] == pytest.approx(1.0) and len(seen) >= 4


def test_pass_split_and_seeds():
    assert split_spp(256, 512 * 512, max_samples=2**24) == [64, 64, 64, 64]
    assert split_spp(10, 100, max_samples=300) == [3, 3, 2, 2]
    assert sum(split_spp(1023, 640 * 360)) == 1023
    seeds = {pass_seed(s, h, j) for s in (0, 1) for h in (0, 1) for j in range(3)}
    assert len(seeds) == 12 and all(0 <= s < 2**32 for s in seeds)


def test_config_rejects_bad_knobs():
    from scenes.errors import ConfigError

    with pytest.raises(ConfigError, match="minimum 2"):
        MitsubaConfig.from_mapping({"spp": 1})
    with pytest.raises(ConfigError, match="did you mean 'spp'"):
        MitsubaConfig.from_mapping({"sps": 4})
    with pytest.raises(ConfigError, match="variant"):
        MitsubaConfig.from_mapping({"variant": "llvm_rgb"})


# -- variant choice ------------------------------------------------------------------------------------

@pytest.mark.skipif(not LIBLLVM19.exists(), reason="libLLVM 19 not installed")
def test_llvm_variant_chosen_when_libllvm19_is_installed(mitsuba_variant):
    assert mitsuba_variant in ("llvm_ad_rgb", "cuda_ad_rgb")


@pytest.mark.skipif(not LIBLLVM15.exists(), reason="needs Debian's too-old libLLVM 15 to provoke the abort")
def test_too_old_libllvm_falls_back_to_scalar_with_a_warning():
    code = ("import warnings; warnings.simplefilter('error');\n"
            "from renderers.mitsuba.variant import choose_variant, ScalarFallbackWarning\n"
            "try:\n    choose_variant()\nexcept ScalarFallbackWarning as w:\n    print('WARNED', w)\n")
    env = dict(os.environ, DRJIT_LIBLLVM_PATH=str(LIBLLVM15))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=240,
                       cwd=Path(__file__).resolve().parent.parent)
    assert r.returncode == 0, r.stderr  # the parent survives the child's LLVM abort
    assert "WARNED" in r.stdout and "scalar_rgb" in r.stdout
    assert "libllvm19" in r.stdout and "DRJIT_LIBLLVM_PATH" in r.stdout


def test_requested_variant_that_cannot_run_raises_with_the_fix(mitsuba_variant):
    from renderers.mitsuba.variant import MitsubaVariantError, choose_variant
    from scenes.errors import ConfigError

    if mitsuba_variant == "cuda_ad_rgb":
        pytest.skip("CUDA works here")
    with pytest.raises(MitsubaVariantError, match="cuda_ad_rgb.*NVIDIA GPU"):
        choose_variant("cuda_ad_rgb")
    with pytest.raises(ConfigError, match="did you mean 'llvm_ad_rgb'"):
        choose_variant("llvm_ad_rgbb")


# -- Sponza ---------------------------------------------------------------------------------------------

@pytest.mark.sponza
def test_sponza_renders_with_textures_and_masks(mitsuba_renderer):
    scene = load_scene("sponza", size=(32, 18))
    assert integrator_kind(scene) == "volpath"
    f = mitsuba_renderer.render(scene, config={"spp": 4})
    for comp in ("direct", "indirect", "total"):
        assert np.isfinite(f.images[comp]).all()
    assert f.images["indirect"].min() >= 0.0
    # "most of the visible image is indirect light" (scenes/data/sponza.toml)
    assert f.images["indirect"].mean() > 0.3 * f.images["direct"].mean()


def test_scalar_variant_renders_mesh_scenes_like_llvm():
    """The scalar fallback (no libLLVM >= 16) builds meshes too; its direct image matches the JIT variant's.

    Run in a subprocess: the Mitsuba variant is process-wide.  Direct light from a delta spot is
    nearly noise-free (only the pixel-area integration is random), so the means agree closely.
    """
    import json
    import subprocess
    import sys

    code = (
        "import json, numpy as np\n"
        "from scenes import load_scene\n"
        "from renderers.registry import create_renderer\n"
        "s = load_scene('cornell', size=(24, 24))\n"
        "out = {}\n"
        "for v in ('scalar_rgb', 'llvm_ad_rgb'):\n"
        "    try:\n"
        "        f = create_renderer('mitsuba').render(s, config={'spp': 8, 'variant': v})\n"
        "    except Exception as exc:\n"
        "        out[v] = repr(exc)\n"
        "        continue\n"
        "    out[v] = float(f.images['direct'].mean())\n"
        "print(json.dumps(out))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert isinstance(out["scalar_rgb"], float), out["scalar_rgb"]
    if isinstance(out["llvm_ad_rgb"], float):
        assert out["scalar_rgb"] == pytest.approx(out["llvm_ad_rgb"], rel=0.02)
