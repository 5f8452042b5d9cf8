"""renderers/gl/hemicube.py, the exact one-bounce instrument: its quadrature weights on known integrals, and its
one-bounce light against Mitsuba's converged one at points facing other ways than the floor (the floor points
are checked in tests/test_cone_spread.py)."""
from __future__ import annotations

import numpy as np
import pytest

from renderers.gl.cones import cone_set
from renderers.gl.context import GLContext
from renderers.gl.hemicube import Hemicube, hemicube
from renderers.registry import create_renderer
from scenes import load_scene

SIZE = 96


@pytest.fixture(scope="module")
def direct():
    r = create_renderer("direct", gl_context=GLContext.shared())
    yield r
    r.close()


@pytest.mark.parametrize("normal", [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.48, 0.6, 0.64)])
def test_the_views_cover_the_hemisphere_with_the_right_weights(direct, normal):
    """Known integrals: the upper hemisphere's solid angle is 2 pi and its cosine integral pi; a constant
    radiance 1 gives one-bounce light = albedo exactly; the cone quadrature of a constant sums to the cone
    weights (1)."""
    scene = load_scene("cornell", size=(SIZE, SIZE))
    h = hemicube(direct, scene, (0.0, 0.0, 0.0), normal)
    n = h.normal
    up = h.directions @ n > 0
    assert np.allclose(np.linalg.norm(h.directions, axis=1), 1.0)
    assert h.solid_angles.sum() == pytest.approx(10 * np.pi / 3, rel=2e-3)   # five of a cube's six faces
    assert h.solid_angles[up].sum() == pytest.approx(2 * np.pi, rel=2e-2)   # the side views' horizon rows
    flat = Hemicube(h.directions, np.ones_like(h.radiance), h.solid_angles, n)
    assert flat.one_bounce((0.5, 0.25, 1.0)) == pytest.approx([0.5, 0.25, 1.0], rel=5e-3)
    cs = cone_set(9, "rings")
    q = flat.cone_quadrature(cs, (1.0, 1.0, 1.0))
    assert q[:, 0] == pytest.approx(cs.weights, rel=1e-9)
    assert q[:, 0].sum() == pytest.approx(1.0, rel=1e-6)


def test_one_bounce_of_a_wall_point_is_mitsubas(direct):
    """The red wall's points (normal +x) and the back wall's (normal +z): the hemicube's one-bounce light equals
    Mitsuba's converged indirect at their pixels within the reference's noise: |z| < 4 with the standard
    error from the reference's two independent halves (rms of |h0 - h1| / 2 over the 7x7 pixels around).
    Measured when written (4096 spp): ref / exact 1.068, 1.001, 1.012, 1.091 at z = 2.44, 0.18, 0.08, 1.88
    (the two largest both above: a bias of a few per cent at wall points is not excluded by this test)."""
    from harness.references import get_reference

    scene = load_scene("cornell", size=(SIZE, SIZE))
    frame = get_reference(scene, spp=4096, seed=0)[0]
    ref = frame.images["indirect"]
    h0, h1 = frame.aux["halves"]["indirect"]
    se = np.abs(h0 - h1) / 2.0
    buf = direct.render(scene, capture_buffers=True).aux["buffers"]
    s = buf["supersample"]
    pos = buf["position"][s // 2::s, s // 2::s]
    albedo = {m.name: np.asarray(m.albedo) for m in scene.materials}
    zs = []
    for point, normal, material in (((-1.0, -0.3, 0.4), (1, 0, 0), "red"), ((-1.0, 0.3, -0.2), (1, 0, 0), "red"),
                                    ((0.5, 0.2, -1.0), (0, 0, 1), "white"), ((-0.4, 0.5, -1.0), (0, 0, 1), "white")):
        dist = np.linalg.norm(pos[..., :3] - np.asarray(point), axis=-1)
        dist[pos[..., 3] <= 0] = np.inf
        i, j = np.unravel_index(np.argmin(dist), dist.shape)
        assert dist[i, j] < 0.08, f"no camera pixel near {point}"  # the walls are seen at a slant
        q = pos[i, j, :3] + 1e-3 * np.asarray(normal, float)   # the pixel's own surface point
        exact = hemicube(direct, scene, q, normal).one_bounce(albedo[material])
        c = int(np.argmax(exact))  # the channel with the most light
        assert exact[c] > 0.005
        sd = float(np.sqrt((se[max(i - 3, 0):i + 4, max(j - 3, 0):j + 4, c] ** 2).mean()))
        zs.append((float(ref[i, j, c]) - exact[c]) / sd)
    assert max(abs(z) for z in zs) < 4.0, zs
