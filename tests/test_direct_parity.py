"""Direct-light parity: GL ``direct`` vs the numpy oracle (1 %) and vs Mitsuba (the issue-3 bars)."""
from __future__ import annotations

import numpy as np
import pytest

import oracle
from harness.parity import BARS, edge_mask, run_parity
from renderers.gl.context import GLContext
from renderers.gl.direct import DirectRenderer
from scenes import load_scene
from scenes.model import DirectionalLight

CI_SIZE = (96, 96)
#: Mitsuba spp for the CI-size parity: direct light from a delta light is nearly noise-free.
CI_SPP = 32
#: GL vs oracle tolerance (issue 3: within 1 %).
ORACLE_REL_TOL = 0.01
#: Pixels checked per scene against the oracle.
ORACLE_PIXELS = 24


@pytest.fixture(scope="module")
def renderer():
    r = DirectRenderer(GLContext.shared())
    yield r
    r.close()


# -- the oracle itself -----------------------------------------------------------------------------

def test_oracle_spot_falloff_matches_mitsuba_definition():
    cut, beam = 60.0, 45.0
    c = np.cos(np.radians([0.0, 45.0, 52.5, 59.0, 60.0, 80.0]))
    f = oracle.spot_falloff(c, cut, beam)
    assert f[0] == 1.0 and f[1] == pytest.approx(1.0)
    assert f[2] == pytest.approx(0.5, abs=1e-9)
    assert f[3] == pytest.approx(1.0 / 15.0, rel=1e-6)
    assert f[4] == 0.0 and f[5] == 0.0


def test_oracle_ggx_is_normalised_and_smith_bounded():
    # int D(m) cos(theta_m) dw = 1 for GGX
    for alpha in (0.15, 0.5):
        t = np.linspace(0.0, np.pi / 2, 200001)
        integrand = oracle.ggx_D(np.cos(t), alpha) * np.cos(t) * np.sin(t) * 2 * np.pi
        assert np.trapezoid(integrand, t) == pytest.approx(1.0, rel=2e-3)
    g = oracle.smith_g1(np.array([1.0, 0.5, 0.05]), np.array([1.0, 0.5, 0.05]), 0.15)
    assert g[0] == 1.0 and 0.0 < g[2] < g[1] < 1.0


def test_oracle_bsdf_is_one_sided():
    n = np.array([[0.0, 0.0, 1.0]])
    up, down = np.array([[0.0, 0.6, 0.8]]), np.array([[0.0, 0.6, -0.8]])
    assert oracle.bsdf_eval(n, up, down, [[0.5, 0.5, 0.5]], 0.5, 0.2).max() == 0.0
    assert oracle.bsdf_eval(n, down, up, [[0.5, 0.5, 0.5]], 0.5, 0.2).max() == 0.0
    assert oracle.bsdf_eval(n, up, up, [[0.5, 0.5, 0.5]], 0.0, 0.2)[0, 0] == pytest.approx(0.5 / np.pi * 0.8)


# -- GL vs oracle ----------------------------------------------------------------------------------

def _check_against_oracle(renderer, scene, *, must_include_material: str | None = None):
    f = renderer.render(scene, config={"supersample": 1}, capture_buffers=True)
    b = f.aux["buffers"]
    cam = scene.camera
    band = edge_mask(b, cam.position, width=cam.width, height=cam.height)
    ok = (b["position"][..., 3] > 0) & ~band
    rng = np.random.default_rng(7)
    ys, xs = np.nonzero(ok)
    idx = list(rng.choice(len(ys), ORACLE_PIXELS, replace=False))
    mids = np.rint(b["normal"][..., 3]).astype(int)
    if must_include_material is not None:
        mid = [m.name for m in scene.materials].index(must_include_material)
        cand = np.flatnonzero(mids[ys, xs] == mid)
        assert len(cand) > 20
        idx += list(rng.choice(cand, ORACLE_PIXELS // 2, replace=False))
    y, x = ys[idx], xs[idx]
    exp = oracle.direct_radiance(scene, b["position"][y, x, :3], b["normal"][y, x, :3], mids[y, x], cam.position)
    got = f.images["direct"][y, x].astype(np.float64)
    lit = exp.max(axis=1) > 0
    assert lit.sum() >= ORACLE_PIXELS // 3, "too few lit pixels sampled"
    np.testing.assert_allclose(got[lit], exp[lit], rtol=ORACLE_REL_TOL, atol=1e-6)
    assert np.abs(got[~lit]).max(initial=0.0) < 1e-6
    return got, exp


def test_gl_matches_oracle_cornell(renderer):
    _check_against_oracle(renderer, load_scene("cornell", size=CI_SIZE))


def test_gl_matches_oracle_glossy_floor(renderer):
    got, exp = _check_against_oracle(renderer, load_scene("cornell-glossy", size=CI_SIZE),
                                     must_include_material="white-glossy")
    assert exp.max() > 0.05


def test_gl_matches_oracle_directional_light(renderer):
    # sun through the open front of the box: exercises the orthographic shadow map and irradiance
    scene = load_scene("cornell", size=CI_SIZE).with_light(
        DirectionalLight(tuple(np.array([0.35, -0.5, -1.0]) / np.linalg.norm([0.35, -0.5, -1.0])), (2.0, 1.8, 1.5)))
    _check_against_oracle(renderer, scene)


# -- GL vs Mitsuba ---------------------------------------------------------------------------------

def _assert_bars(res):
    assert res.bars, f"no bars for {res.scene}"
    for metric, b in res.bars.items():
        assert b["pass"], f"{res.scene}: {metric} = {b['value']:.5f}, bar {b['op']} {b['threshold']}"


@pytest.mark.parametrize("name", ["cornell", "cornell-glossy"])
def test_mitsuba_parity_cornell(renderer, tmp_path, name):
    scene = load_scene(name, size=CI_SIZE)
    res, imgs = run_parity(scene, spp=CI_SPP, renderer=renderer, cache_dir=tmp_path)
    assert set(res.bars) == set(BARS[name])
    _assert_bars(res)
    # global brightness agrees to 2 % (edges included): no exposure/gamma/orientation slip
    np.testing.assert_allclose(res.mean_gl, res.mean_ref, rtol=0.02)
    assert 0.02 < res.edge_fraction < 0.3


@pytest.mark.sponza
@pytest.mark.slow
def test_mitsuba_parity_sponza(renderer, tmp_path):
    # 320x180 is the smallest size at which pixels are not dominated by sub-pixel geometry
    scene = load_scene("sponza", size=(320, 180))
    res, _ = run_parity(scene, spp=64, renderer=renderer, cache_dir=tmp_path)
    _assert_bars(res)
