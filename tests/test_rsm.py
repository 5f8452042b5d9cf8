"""Plain RSM (renderers/rsm): sample pattern, flux units of the map, the gather against a numpy oracle,
and rendering every shipped scene through the registry."""
from __future__ import annotations

import math

import numpy as np
import pytest

from renderers.gl.lights import light_view
from renderers.registry import create_renderer
from renderers.rsm.pattern import sample_pattern
from scenes import load_scene
from scenes.loader import load_scene_dict

PLANE_ALBEDO = 0.5


def _plane_scene(light: dict, *, scale: float) -> object:
    return load_scene_dict({
        "name": "plane",
        "camera": {"position": [0.0, 3.0, 3.0], "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0],
                   "fov": 60.0, "resolution": [64, 48]},
        "light": light,
        "materials": {"grey": {"albedo": [PLANE_ALBEDO] * 3}},
        "shapes": [{"name": "floor", "type": "rectangle", "material": "grey",
                    "to_world": [{"scale": [scale, scale, 1.0]}, {"rotate": [1, 0, 0, -90]}]}],
    })


@pytest.fixture(scope="module")
def rsm():
    r = create_renderer("rsm")
    yield r
    r.close()


def _read(tex) -> np.ndarray:
    w, h = tex.size
    return np.frombuffer(tex.read(), dtype=np.float32).reshape(h, w, tex.components)


def test_pattern_weights_and_density():
    p = sample_pattern(samples=400, radius=0.25, rsm_size=256, seed=3, weighting="paper")
    r = np.linalg.norm(p.offsets, axis=1)
    assert p.offsets.shape == (400, 2) and p.weights.shape == (400,)
    assert r.max() <= 0.25 + 1e-6
    assert abs(float(p.weights.sum()) - 1.0) < 1e-5
    # paper weights are xi1^2 = (r / r_max)^2, normalised
    np.testing.assert_allclose(p.weights, (r / 0.25) ** 2 / np.sum((r / 0.25) ** 2), rtol=1e-4)
    assert p.density == pytest.approx(math.pi * (0.25 * 256) ** 2)
    # denser near the centre: half the samples lie within r_max / 2 (a quarter of the disc's area)
    assert np.mean(r < 0.125) == pytest.approx(0.5, abs=0.08)
    q = sample_pattern(samples=400, radius=0.25, rsm_size=256, seed=3, weighting="unbiased")
    np.testing.assert_allclose(q.weights, r / r.sum(), rtol=1e-4)
    assert not np.array_equal(sample_pattern(samples=400, radius=0.25, rsm_size=256, seed=4).offsets, p.offsets)


def _map_flux(r, scene, size):
    r.render(scene, config={"rsm_size": size, "supersample": 1})
    maps = r.map_pass.run(r.resources, scene, light_view(scene, size=size))
    return _read(maps.flux), _read(maps.position)


def test_spot_map_flux_sums_to_reflected_power(rsm):
    # A spot 1 m above a huge plane: every texel inside the cone sees the plane, so the map's
    # total flux is albedo * the spot's emitted power 2 pi I int_0^cutoff f(theta) sin(theta) dtheta.
    cutoff, beam, intensity = 40.0, 30.0, 6.0
    scene = _plane_scene({"type": "spot", "position": [0.0, 1.0, 0.0], "target": [0.0, 0.0, 0.0],
                          "cutoff_angle": cutoff, "beam_width": beam, "intensity": [intensity] * 3}, scale=20.0)
    flux, pos = _map_flux(rsm, scene, 256)
    th = np.linspace(0.0, math.radians(cutoff), 200001)
    f = np.clip((math.radians(cutoff) - th) / math.radians(cutoff - beam), 0.0, 1.0)
    power = 2.0 * math.pi * intensity * np.trapezoid(f * np.sin(th), th)
    assert pos[..., 3].min() == 1.0  # the plane fills the map
    assert flux[..., :3].sum(axis=(0, 1)) == pytest.approx([PLANE_ALBEDO * power] * 3, rel=0.01)


def test_sun_map_flux_sums_to_reflected_power(rsm):
    d = np.array([0.3, -1.0, 0.12])
    d /= np.linalg.norm(d)
    e = np.array([9.0, 8.5, 7.5])
    scene = _plane_scene({"type": "directional", "direction": d.tolist(), "irradiance": e.tolist()}, scale=1.0)
    flux, _ = _map_flux(rsm, scene, 512)
    expected = PLANE_ALBEDO * e * 4.0 * abs(d[1])  # 2 x 2 plane, irradiance on it is E cos
    np.testing.assert_allclose(flux[..., :3].sum(axis=(0, 1)), expected, rtol=0.01)


def test_gather_matches_numpy_oracle(rsm):
    scene = load_scene("cornell", size=(48, 48))
    cfg = {"supersample": 1, "samples": 64, "rsm_size": 128, "radius": 0.4, "seed": 7}
    frame = rsm.render(scene, config=cfg)
    c = rsm.make_config(cfg)
    lv = light_view(scene, size=c.rsm_size)
    maps = rsm.map_pass.run(rsm.resources, scene, lv)
    flux, nrm, pos = _read(maps.flux), _read(maps.normal), _read(maps.position)
    g = rsm.gbuffer_pass.run(rsm.resources, scene.camera, width=48, height=48)
    gp, gn, ga = g.read("position"), g.read("normal"), g.read("albedo")
    pat = sample_pattern(samples=c.samples, radius=c.radius, rsm_size=c.rsm_size, seed=c.seed)
    lo, hi = scene.bounds()
    md2 = (c.min_distance * np.linalg.norm(hi - lo)) ** 2
    vp = lv.view_proj
    rng = np.random.default_rng(0)
    ys, xs = np.nonzero(gp[..., 3] > 0.5)
    checked = 0
    for k in rng.choice(len(ys), 40, replace=False):
        y, x = ys[k], xs[k]
        p = gp[y, x, :3].astype(np.float64)
        n = gn[y, x, :3] / np.linalg.norm(gn[y, x, :3])
        clip = vp @ np.r_[p, 1.0]
        if clip[3] <= 0:
            expected = np.zeros(3)
        else:
            cuv = clip[:2] / clip[3] * 0.5 + 0.5
            uv = cuv[None, :] + pat.offsets.astype(np.float64)
            ok = np.all((uv >= 0) & (uv < 1), axis=1)
            t = np.floor(uv[ok] * c.rsm_size).astype(int)
            xp, npl, fl = pos[t[:, 1], t[:, 0]], nrm[t[:, 1], t[:, 0]], flux[t[:, 1], t[:, 0]]
            valid = xp[:, 3] > 0.5
            dv = p[None, :] - xp[:, :3]
            d2 = np.maximum(np.sum(dv * dv, axis=1), md2)
            gterm = np.maximum(np.sum(npl[:, :3] * dv, 1), 0) * np.maximum(-(dv @ n), 0) / d2 ** 2
            e = (pat.weights[ok][:, None] * (gterm * valid)[:, None] * fl[:, :3]).sum(0) * pat.density / math.pi
            expected = (1.0 - ga[y, x, 3]) * ga[y, x, :3] / math.pi * e
            checked += 1
        np.testing.assert_allclose(frame.images["indirect"][y, x], expected, rtol=2e-3, atol=1e-7)
    assert checked > 20
    assert {"rsm.map", "rsm.gather"} <= set(frame.timings_ms)


@pytest.mark.parametrize("name", ["cornell", "cornell-glossy", "occluder"])
def test_renders_shipped_scenes(rsm, name):
    scene = load_scene(name, size=(64, 48))
    f = rsm.render(scene, config={"samples": 64, "rsm_size": 128})
    ind = f.images["indirect"]
    assert f.renderer == "rsm" and ind.shape == (48, 64, 3)
    assert np.isfinite(ind).all() and ind.min() >= 0.0 and ind.mean() > 0.0
    np.testing.assert_allclose(f.images["total"], f.images["direct"] + ind, rtol=1e-6)
    assert f.stats["gpu_bytes"] > f.stats["rsm_bytes"] > 0


@pytest.mark.sponza
def test_renders_sponza(rsm):
    from scenes.errors import AssetNotFoundError

    try:
        scene = load_scene("sponza", size=(64, 36))
    except AssetNotFoundError:
        pytest.skip("Crytek Sponza asset not found")
    f = rsm.render(scene, config={"samples": 32, "rsm_size": 256})
    assert np.isfinite(f.images["indirect"]).all() and f.images["indirect"].mean() > 0.0


def test_interpolation_matches_full_gather(rsm):
    # the paper's screen-space interpolation: most pixels blended from the 1/4-resolution gather,
    # the rest gathered; the image stays close to the full-resolution gather
    scene = load_scene("cornell", size=(96, 96))
    cfg = {"samples": 128, "rsm_size": 256, "supersample": 1}
    full = rsm.render(scene, config=cfg).images["indirect"]
    f = rsm.render(scene, config={**cfg, "interpolate": True})
    part = f.images["indirect"]
    assert {"rsm.gather_low", "rsm.interpolate", "rsm.gather"} <= set(f.timings_ms)
    assert 0.5 < f.stats["rsm_interpolated_fraction"] < 1.0  # measured 0.73
    assert part.mean() == pytest.approx(full.mean(), rel=0.01)  # measured 1.0005
    # relative error energy, measured 0.029 (blending smooths the corner peaks of the 1/d^2 term)
    assert np.mean((part - full) ** 2) / np.mean(full ** 2) < 0.05
    assert not np.array_equal(part, full)
