"""Cone spread: VCT's ``aniso_blend = "spread"`` and LRSM's ``cone_spread`` weight the directional / facing
textures by the second moments of the cone's own directions, not by its axis's
(renderers/vct/glsl/trace.frag, renderers/lrsm/glsl/lrsm_cone.glsl).

Known truth: the one-bounce light a floor point receives is the cosine integral of the *direct* radiance
it sees, which the GL direct renderer draws exactly; five 90-degree views from the point (a hemicube)
give it (checked against Mitsuba's converged one-bounce light at those pixels, last test), and the
same views averaged over each cone of the cone set give what a perfect cone lookup would return.  Beside Cornell's red wall that 9-cone quadrature is within 1-8 % of the exact integral,
so the cone set is not why VCT's floor there gets too little red; the axis-only (Crassin) blend is: the
cone along the normal returns no red at all, although half its rays end on the lit wall (LRSM's facing
textures, weighted by the axis's |dir_i|, likewise).
"""
from __future__ import annotations


import numpy as np
import pytest

from renderers.gl.context import GLContext
from renderers.gl.cones import cone_set
from renderers.gl.hemicube import hemicube
from renderers.registry import create_renderer
from scenes import load_scene

SIZE = 96   # camera resolution of the VCT frames
FLOOR_ALBEDO_R = 0.885809   # Cornell's white (scenes/data/cornell.toml)


@pytest.fixture(scope="module")
def near_wall():
    """Per floor point beside the red wall: exact red, 9-cone quadrature red, VCT red (dir2, spread) and
    LRSM red (axis weights, cone_spread; full-resolution gather)."""
    gl = GLContext.shared()
    scene = load_scene("cornell", size=(SIZE, SIZE))
    direct, vct = create_renderer("direct", gl_context=gl), create_renderer("vct", gl_context=gl)
    lrsm = create_renderer("lrsm", gl_context=gl)
    try:
        frames = {b: vct.render(scene, config={"trace_scale": 1, "aniso_blend": b}, capture_buffers=True)
                  for b in ("dir2", "spread")}
        frames.update({f"lrsm-{b}": lrsm.render(scene, config={"gather_scale": 1, "cone_spread": b})
                       for b in (False, True)})
        buf = frames["dir2"].aux["buffers"]
        s = buf["supersample"]
        pos = buf["position"][s // 2::s, s // 2::s]
        cs = cone_set(9, "rings")
        rows = []
        for x in (-0.9, -0.8, -0.7):
            p = np.array([x, -1.0 + 1e-3, 0.5])
            h = hemicube(direct, scene, p)
            exact = float(h.one_bounce((FLOOR_ALBEDO_R, 0.0, 0.0))[0])
            # the cone set around the floor's normal +y, placed as glsl/cones.glsl's tangentFrame places it
            quad = float(h.cone_quadrature(cs, (FLOOR_ALBEDO_R, 0.0, 0.0))[:, 0].sum())
            dist = np.linalg.norm(pos[..., :3] - p, axis=-1)
            dist[pos[..., 3] <= 0] = np.inf
            i, j = np.unravel_index(np.argmin(dist), dist.shape)
            assert dist[i, j] < 0.03, "no camera pixel on the floor point"
            rows.append((exact, quad, {b: float(f.images["indirect"][i, j, 0]) for b, f in frames.items()}))
    finally:
        direct.close()
        vct.close()
        lrsm.close()
    return rows


def test_the_cone_quadrature_of_the_exact_radiance_is_right_beside_the_wall(near_wall):
    for exact, quad, _ in near_wall:
        assert exact > 0.02                       # the red wall lights this floor
        assert quad == pytest.approx(exact, rel=0.08)


def test_spread_blend_recovers_red_that_the_axis_only_blend_loses(near_wall):
    """Measured when written (VCT / exact red at x = -0.9, -0.8, -0.7): dir2 0.73, 0.62, 0.58; spread 0.95,
    0.68, 0.63.  The bounds: better at every point by at least half the smallest gain, and the point
    nearest the wall (where the normal cone is half wall) within 10 % with spread, not with dir2."""
    for exact, _, vct in near_wall:
        dir2, spread = vct["dir2"] / exact, vct["spread"] / exact
        assert dir2 < 0.8                         # Crassin's axis-only blend: too little red beside the wall
        assert spread > dir2 + 0.025              # the cones' side rays see the wall
        assert abs(1.0 - spread) < abs(1.0 - dir2)
    exact, _, vct = near_wall[0]
    assert vct["spread"] / exact > 0.9 > vct["dir2"] / exact


def test_lrsm_cone_spread_recovers_red_that_the_axis_weights_lose(near_wall):
    """Measured when written (LRSM / exact red at x = -0.9, -0.8, -0.7): axis weights 0.78, 0.76, 0.75;
    cone_spread 0.95, 0.87, 0.84.  (Its total relMSE on Cornell is worse, 0.0146 -> 0.0174 at 320x180: the
    knob is opt-in; renderers/lrsm/README.md.)"""
    for exact, _, img in near_wall:
        axis, spread = img["lrsm-False"] / exact, img["lrsm-True"] / exact
        assert axis < 0.85
        assert spread > axis + 0.045              # half the smallest measured gain (0.089)
        assert abs(1.0 - spread) < abs(1.0 - axis)


def test_the_hemicube_truth_is_mitsubas_one_bounce_light():
    """The instrument itself against the converged reference: at the floor points beside the red wall the
    hemicube's exact red equals Mitsuba's one-bounce indirect at that pixel (measured when written, 4096 spp:
    1.003, 1.019, 1.010; the bound 5 % covers one pixel's Monte Carlo noise)."""
    from harness.references import get_reference

    gl = GLContext.shared()
    scene = load_scene("cornell", size=(SIZE, SIZE))
    ref = get_reference(scene, spp=4096, seed=0)[0].images["indirect"]
    direct = create_renderer("direct", gl_context=gl)
    try:
        buf = direct.render(scene, capture_buffers=True).aux["buffers"]
        s = buf["supersample"]
        pos = buf["position"][s // 2::s, s // 2::s]
        for x in (-0.9, -0.8, -0.7):
            p = np.array([x, -1.0 + 1e-3, 0.5])
            exact = float(hemicube(direct, scene, p).one_bounce((FLOOR_ALBEDO_R, 0.0, 0.0))[0])
            dist = np.linalg.norm(pos[..., :3] - p, axis=-1)
            dist[pos[..., 3] <= 0] = np.inf
            i, j = np.unravel_index(np.argmin(dist), dist.shape)
            assert ref[i, j, 0] == pytest.approx(exact, rel=0.05)
    finally:
        direct.close()
