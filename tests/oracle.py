"""Numpy oracle of the direct-light formulas (twin of renderers/gl/glsl/{spot,light,brdf}.glsl).

Written independently of the GL code from Mitsuba 3's sources:
``src/emitters/spot.cpp`` (falloff_curve), ``src/emitters/directional.cpp``,
``src/bsdfs/diffuse.cpp``, ``src/bsdfs/roughconductor.cpp`` (eval, material
'none' => F = 1), ``include/mitsuba/render/microfacet.h`` (GGX ``eval`` and
``smith_g1``), ``src/bsdfs/blendbsdf.cpp``.  Conventions as Mitsuba's:
``wi`` points to the viewer, ``wo`` to the light, ``eval`` includes cos(theta_o).
Visibility is an exact ray/triangle test against the scene's triangles
(Moller-Trumbore), not a shadow map.
"""
from __future__ import annotations

import numpy as np

from scenes.model import DirectionalLight, Scene, SpotLight

__all__ = ["spot_falloff", "light_incident", "ggx_D", "smith_g1", "bsdf_eval", "occluded", "direct_radiance", "floor_bounce"]


def rotation(axis, degrees: float) -> np.ndarray:
    """3x3 right-handed rotation about ``axis`` by ``degrees`` (Rodrigues: I + sin t K + (1 - cos t) K^2),
    written independently of scenes.geometry.rotate so a turned scene can be checked against it."""
    k = np.asarray(axis, dtype=np.float64)
    k = k / np.linalg.norm(k)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    t = np.radians(degrees)
    return np.eye(3) + np.sin(t) * K + (1.0 - np.cos(t)) * K @ K


def spot_falloff(cos_theta, cutoff_deg: float, beam_deg: float):
    """Mitsuba spot falloff for the cosine between the spot axis and light->point."""
    c = np.asarray(cos_theta, dtype=np.float64)
    cutoff, beam = np.radians(cutoff_deg), np.radians(beam_deg)
    theta = np.arccos(np.clip(c, -1.0, 1.0))
    f = np.where(c >= np.cos(beam), 1.0, (cutoff - theta) / (cutoff - beam))
    return np.where(c > np.cos(cutoff), f, 0.0)


def light_incident(light, p):
    """(incident (N,3) radiance-like term, unit direction to the light (N,3), distance (N,))."""
    p = np.atleast_2d(np.asarray(p, dtype=np.float64))
    if isinstance(light, SpotLight):
        d = p - np.asarray(light.position)
        dist = np.linalg.norm(d, axis=1)
        dirn = d / dist[:, None]
        f = spot_falloff(dirn @ light.direction, light.cutoff_angle, light.beam_width)
        return np.asarray(light.intensity)[None, :] * (f / dist**2)[:, None], -dirn, dist
    if isinstance(light, DirectionalLight):
        n = len(p)
        return (np.tile(np.asarray(light.irradiance, dtype=np.float64), (n, 1)),
                np.tile(-light.unit_direction, (n, 1)), np.full(n, np.inf))
    raise TypeError(type(light).__name__)


def ggx_D(cos_m, alpha):
    """GGX normal distribution (isotropic) of a microfacet with cos(theta_m) = cos_m."""
    c2 = np.asarray(cos_m, dtype=np.float64) ** 2
    a2 = alpha * alpha
    d = 1.0 / (np.pi * a2 * ((1.0 - c2) / a2 + c2) ** 2)
    return np.where(d * cos_m > 1e-20, d, 0.0)


def smith_g1(cos_v, v_dot_m, alpha):
    """Smith G1 for GGX: 2 / (1 + sqrt(1 + alpha^2 tan^2 theta_v)), with Mitsuba's special cases."""
    cos_v = np.asarray(cos_v, dtype=np.float64)
    xy = alpha * alpha * np.maximum(1.0 - cos_v**2, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = 2.0 / (1.0 + np.sqrt(1.0 + xy / cos_v**2))
    g = np.where(xy == 0.0, 1.0, g)
    return np.where(np.asarray(v_dot_m) * cos_v <= 0.0, 0.0, g)


def bsdf_eval(n, wi, wo, albedo, glossy_weight, glossy_alpha):
    """(1 - w) * albedo/pi * cos_o + w * D G / (4 cos_i); 0 unless cos_i > 0 and cos_o > 0.  Shapes (N,3)."""
    n, wi, wo = (np.atleast_2d(np.asarray(x, dtype=np.float64)) for x in (n, wi, wo))
    albedo = np.atleast_2d(np.asarray(albedo, dtype=np.float64))
    cos_i = np.sum(n * wi, axis=1)
    cos_o = np.sum(n * wo, axis=1)
    ok = (cos_i > 0) & (cos_o > 0)
    diffuse = albedo / np.pi * cos_o[:, None]
    h = wi + wo
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    D = ggx_D(np.sum(n * h, axis=1), glossy_alpha)
    G = smith_g1(cos_i, np.sum(wi * h, axis=1), glossy_alpha) * smith_g1(cos_o, np.sum(wo * h, axis=1), glossy_alpha)
    with np.errstate(divide="ignore", invalid="ignore"):
        spec = np.where(ok, D * G / (4.0 * cos_i), 0.0)
    w = np.asarray(glossy_weight, dtype=np.float64)
    f = (1.0 - w)[..., None] * diffuse + (w * spec)[:, None]
    return np.where(ok[:, None], f, 0.0)


def _triangles(scene: Scene) -> np.ndarray:
    return np.concatenate([m.positions.astype(np.float64)[m.faces] for m in scene.meshes])


def occluded(scene: Scene, origins, directions, max_dist, *, eps: float = 1e-4) -> np.ndarray:
    """True where a segment origin + t*dir, eps*scale < t < max_dist*(1-eps), hits a triangle."""
    tri = _triangles(scene)
    v0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    lo, hi = scene.bounds()
    scale = float(np.linalg.norm(hi - lo))
    out = np.zeros(len(origins), dtype=bool)
    for k, (o, d, tmax) in enumerate(zip(np.asarray(origins, float), np.asarray(directions, float), max_dist)):
        pv = np.cross(d, e2)
        det = np.sum(e1 * pv, axis=1)
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = o - v0
        u = np.sum(tv * pv, axis=1) * inv
        qv = np.cross(tv, e1)
        v = (qv @ d) * inv
        t = np.sum(e2 * qv, axis=1) * inv
        tmax_eff = min(float(tmax), 10.0 * scale)
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > eps * scale) & (t < tmax_eff * (1 - eps))
        out[k] = bool(hit.any())
    return out


def direct_radiance(scene: Scene, position, normal, material_ids, camera_position, *, albedo=None,
                    shadows: bool = True) -> np.ndarray:
    """Expected direct radiance (N,3) at surface points with shading normals and material ids."""
    p = np.atleast_2d(np.asarray(position, dtype=np.float64))
    n = np.atleast_2d(np.asarray(normal, dtype=np.float64))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    mats = [scene.materials[int(i)] for i in np.atleast_1d(material_ids)]
    alb = np.array([m.albedo for m in mats]) if albedo is None else np.atleast_2d(albedo)
    gw = np.array([m.glossy_weight for m in mats])
    ga = np.array([m.glossy_alpha for m in mats])
    wi = np.asarray(camera_position, dtype=np.float64)[None, :] - p
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    li, wo, dist = light_incident(scene.light, p)
    out = np.zeros_like(p)
    for alpha in np.unique(ga):
        sel = ga == alpha
        out[sel] = bsdf_eval(n[sel], wi[sel], wo[sel], alb[sel], gw[sel], float(alpha))
    out *= li
    if shadows:
        vis = ~occluded(scene, p, wo, dist)
        out *= vis[:, None]
    return out


def floor_bounce(scene, pts, normal, albedo, floor="lit-floor", n=200):
    """Known truth: one-bounce radiance at ``pts`` (receiver normal, albedo) from the lit floor rectangle
    alone, unoccluded, by midpoint quadrature over n x n cells; the floor's radiance from the spot by the
    direct-light oracle above (issue 15)."""
    m = next(x for x in scene.meshes if x.name == floor)
    lo, hi = m.positions.min(0), m.positions.max(0)
    alb_f = np.asarray(scene.materials[int(m.material_ids[0])].albedo)
    xs = lo[0] + (np.arange(n) + 0.5) / n * (hi[0] - lo[0])
    zs = lo[2] + (np.arange(n) + 0.5) / n * (hi[2] - lo[2])
    gx, gz = np.meshgrid(xs, zs)
    q = np.stack([gx.ravel(), np.full(gx.size, lo[1]), gz.ravel()], -1)
    d_area = (hi[0] - lo[0]) * (hi[2] - lo[2]) / gx.size
    li, to_light, _ = light_incident(scene.light, q)
    lq = alb_f[None] / np.pi * li * np.maximum(to_light[:, 1], 0)[:, None]  # floor normal +y
    out = np.zeros((len(pts), 3))
    for i in range(0, len(pts), 64):
        v = q[None] - pts[i:i + 64, None]
        r2 = np.sum(v * v, axis=-1)
        vn = v / np.sqrt(r2)[..., None]
        g = np.maximum(vn @ np.asarray(normal, float), 0) * np.maximum(-vn[..., 1], 0) / r2 * d_area
        out[i:i + 64] = np.asarray(albedo)[None] / np.pi * (g @ lq)
    return out
