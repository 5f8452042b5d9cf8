"""The exact one-bounce light at a point from the direct renderer: a hemicube of its direct radiance.

A diffuse point's one-bounce indirect light is ``albedo / pi`` times the cosine integral of the *direct*
radiance it sees.  Five 90-degree views from the point drawn by the GL direct renderer (no indirect light,
no noise) give that integral to the views' pixel quadrature: checked against Mitsuba's converged one-bounce
light at three Cornell floor pixels, 1.003 / 1.019 / 1.010 of it at 4096 spp (tests/test_cone_spread.py).
The same views averaged over each cone's directions give what a perfect lookup of that cone would return,
so a cone-traced technique's per-cone output can be judged cone by cone (``bench/per_cone.py``).

Units: radiance as the direct renderer writes it (Mitsuba's); solid angles in steradians.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .cones import ConeSet, tangent_frame

__all__ = ["Hemicube", "hemicube", "DEFAULT_FACE"]

#: Pixels per side of each of the five views.
DEFAULT_FACE = 48


@dataclasses.dataclass(frozen=True)
class Hemicube:
    """Directions, direct radiance and solid angles of every pixel of the five views around ``normal``.

    Attributes
    ----------
    directions : ndarray (n, 3)
        Unit world directions from the point.
    radiance : ndarray (n, 3)
        Direct radiance seen along each direction (the direct renderer's pixel).
    solid_angles : ndarray (n,)
        Solid angle of each pixel, sr (they sum to 10 pi / 3 over the five views: the whole upper hemisphere
        plus the lower halves of the four side views, which :meth:`one_bounce` weights by 0).
    normal : ndarray (3,)
        The receiver's unit normal.
    """

    directions: np.ndarray
    radiance: np.ndarray
    solid_angles: np.ndarray
    normal: np.ndarray

    def one_bounce(self, albedo) -> np.ndarray:
        """The exact one-bounce indirect radiance (rgb) leaving a Lambertian point of ``albedo`` (rgb, [0, 1])."""
        cos = np.clip(self.directions @ self.normal, 0.0, None)
        return np.asarray(albedo, dtype=np.float64) * (self.radiance * (cos * self.solid_angles)[:, None]).sum(0) / np.pi

    def cone_quadrature(self, cones: ConeSet, albedo, *, half_angle: float | None = None) -> np.ndarray:
        """Per cone (rows, in the cone set's order) the light a perfect lookup of that cone would contribute:
        its weight times the mean radiance over its directions (in the upper hemisphere) times ``albedo``; the
        rows sum to the cone set's quadrature of :meth:`one_bounce`.  The cones are placed around the normal
        by :func:`renderers.gl.cones.tangent_frame`, as the techniques' shaders place them."""
        axes = (tangent_frame(self.normal) @ cones.directions.T).T
        cos_half = np.cos(cones.half_angle if half_angle is None else half_angle)
        up = self.directions @ self.normal > 0.0
        out = np.zeros((cones.n, 3))
        for k in range(cones.n):
            m = (self.directions @ axes[k] >= cos_half) & up
            if m.any():
                w = self.solid_angles[m]
                out[k] = cones.weights[k] * (self.radiance[m] * w[:, None]).sum(0) / w.sum()
        return np.asarray(albedo, dtype=np.float64) * out


def hemicube(direct, scene, point, normal=(0.0, 1.0, 0.0), *, face: int = DEFAULT_FACE) -> Hemicube:
    """Render the five views from ``point`` around ``normal`` with ``direct`` (a GL direct renderer).

    ``point`` should sit just off the surface (e.g. 1e-3 along the normal) so the views do not start inside
    it.  The top view looks along the normal; the four side views along the tangent frame's +-t, +-b with the
    normal up (for the normal +y: +x, -x, +z, -z)."""
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    p = np.asarray(point, dtype=np.float64)
    # the cones' own frame with its tangents swapped: for n = +y the side views look along +x, -x, +z, -z (the
    # views the cone-spread test was measured with)
    frame = tangent_frame(n)
    b, t = frame[:, 0], frame[:, 1]
    views = ((n, -b), (t, n), (-t, n), (b, n), (-b, n))
    u = (np.arange(face) + 0.5) / face * 2.0 - 1.0
    x, y = np.meshgrid(u, -u)  # image row 0 looks along +up
    dirs, rad, dw = [], [], []
    for fwd, up in views:
        cam = dataclasses.replace(scene.camera, position=tuple(p), target=tuple(p + fwd), up=tuple(up), fov=90.0,
                                  width=face, height=face)
        img = direct.render(scene, camera=cam).images["direct"]
        d = fwd + x[..., None] * np.cross(fwd, up) + y[..., None] * up
        r2 = (d ** 2).sum(-1)
        dirs.append((d / np.sqrt(r2)[..., None]).reshape(-1, 3))
        rad.append(img.reshape(-1, 3).astype(np.float64))
        dw.append(((2.0 / face) ** 2 / r2 ** 1.5).ravel())
    return Hemicube(np.concatenate(dirs), np.concatenate(rad), np.concatenate(dw), n)
