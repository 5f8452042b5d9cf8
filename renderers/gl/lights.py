"""Light uniforms and light-view matrices shared by every GL pass (spot and directional)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from scenes.model import DirectionalLight, Scene, SpotLight

__all__ = ["LightView", "light_view", "set_light_uniforms", "set_uniforms", "mat_bytes", "look_at", "perspective",
           "orthographic", "MAX_SPOT_FOV_DEG", "RECEIVER_PAD"]

#: A single perspective shadow map cannot cover a cone of half-angle >= 90 deg; the map's full fov
#: (2 x cutoff) is clamped to this many degrees (the loader allows cutoff up to 90).
MAX_SPOT_FOV_DEG = 178.0
#: Near plane of a spot light's map as a fraction of the scene's bounding-box diagonal.
SPOT_NEAR_FRACTION = 1e-3
#: Relative padding of a receiver-fitted directional map (fraction of the receivers' extent): covers
#: normal-offset lookups and PCF kernels beyond the outermost visible point.
RECEIVER_PAD = 0.02
#: Relative padding of fitted light frusta so geometry exactly on the bounds is not clipped.
FRUSTUM_PAD = 1e-3


def look_at(eye, target, up) -> np.ndarray:
    """World -> view matrix (OpenGL convention, view looks down -Z)."""
    eye = np.asarray(eye, dtype=np.float64)
    f = np.asarray(target, dtype=np.float64) - eye
    f /= np.linalg.norm(f)
    up = np.asarray(up, dtype=np.float64)
    if abs(np.dot(f, up / np.linalg.norm(up))) > 0.999:
        up = np.array([1.0, 0.0, 0.0]) if abs(f[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    r = np.cross(f, up)
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = r, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fov_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL perspective with full horizontal fov ``fov_deg`` (degrees)."""
    tx = math.tan(math.radians(fov_deg) / 2.0)
    ty = tx / aspect
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = 1.0 / tx, 1.0 / ty
    m[2, 2] = -(far + near) / (far - near)
    m[2, 3] = -2.0 * far * near / (far - near)
    m[3, 2] = -1.0
    return m


def orthographic(left, right, bottom, top, near, far) -> np.ndarray:
    """OpenGL orthographic projection."""
    m = np.eye(4)
    m[0, 0] = 2.0 / (right - left)
    m[1, 1] = 2.0 / (top - bottom)
    m[2, 2] = -2.0 / (far - near)
    m[0, 3] = -(right + left) / (right - left)
    m[1, 3] = -(top + bottom) / (top - bottom)
    m[2, 3] = -(far + near) / (far - near)
    return m


@dataclass(frozen=True)
class LightView:
    """The light's shadow-map camera.

    Attributes
    ----------
    view, proj : ndarray (4, 4) float64
        World -> light view, light view -> clip (OpenGL conventions).
    ortho : bool
        True for a directional light (orthographic map).
    near, far : float
        Clip planes along the light's view axis, world units.
    texel_scale : float
        World size of one texel for a map of ``size`` texels: ortho: the texel width;
        perspective: the texel width per unit of depth (multiply by depth).
    size : int
        Map resolution in texels (square).
    extent : tuple
        Ortho: (left, right, bottom, top); perspective: (fov_deg, 1.0).
    """

    view: np.ndarray
    proj: np.ndarray
    ortho: bool
    near: float
    far: float
    texel_scale: float
    size: int
    extent: tuple

    @property
    def view_proj(self) -> np.ndarray:
        return self.proj @ self.view


def _corners(lo, hi) -> np.ndarray:
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def light_view(scene: Scene, *, size: int, receivers: np.ndarray | None = None) -> LightView:
    """Shadow-map camera: perspective (fov = 2 x cutoff) for a spot, ortho for a directional light.

    Parameters
    ----------
    scene : Scene
    size : int, keyword-only
        Map resolution (texels per side).
    receivers : ndarray (N, 3), keyword-only, optional
        Directional light only: world points that must be covered (e.g. the camera's visible
        G-buffer positions).  The map's x/y extent is fitted to them (much finer texels than a
        whole-scene fit when the camera sees part of the scene); its depth range still spans
        the scene bounds towards the light so every occluder is in it.  None: fit the whole scene.
    """
    lo, hi = scene.bounds()
    diag = float(np.linalg.norm(hi - lo))
    corners = _corners(lo, hi)
    light = scene.light
    if isinstance(light, SpotLight):
        pos = np.asarray(light.position, dtype=np.float64)
        view = look_at(pos, pos + light.direction, light.up)
        fov = min(2.0 * light.cutoff_angle, MAX_SPOT_FOV_DEG)
        zs = -(np.c_[corners, np.ones(8)] @ view.T)[:, 2]
        far = max(float(zs.max()), 0.0) * (1.0 + FRUSTUM_PAD) + FRUSTUM_PAD * diag
        near = SPOT_NEAR_FRACTION * diag
        proj = perspective(fov, 1.0, near, max(far, 2.0 * near))
        texel = 2.0 * math.tan(math.radians(fov) / 2.0) / size
        return LightView(view, proj, False, near, far, texel, size, (fov, 1.0))
    if isinstance(light, DirectionalLight):
        d = light.unit_direction
        centre = 0.5 * (lo + hi)
        eye = centre - d * diag
        up = np.array([0.0, 1.0, 0.0]) if abs(d[1]) < 0.9 else np.array([0.0, 0.0, 1.0])
        view = look_at(eye, centre, up)
        pv = np.c_[corners, np.ones(8)] @ view.T
        pad = FRUSTUM_PAD * diag
        l, r = pv[:, 0].min() - pad, pv[:, 0].max() + pad
        b, t = pv[:, 1].min() - pad, pv[:, 1].max() + pad
        near, far = max(-pv[:, 2].max() - pad, 0.0), -pv[:, 2].min() + pad
        if receivers is not None and len(receivers):
            rv = np.c_[np.asarray(receivers, dtype=np.float64), np.ones(len(receivers))] @ view.T
            rl, rr = rv[:, 0].min(), rv[:, 0].max()
            rb, rt = rv[:, 1].min(), rv[:, 1].max()
            rpad = RECEIVER_PAD * max(rr - rl, rt - rb) + pad
            l, r = max(l, rl - rpad), min(r, rr + rpad)
            b, t = max(b, rb - rpad), min(t, rt + rpad)
        # square texels: use the larger extent on both axes
        half = 0.5 * max(r - l, t - b)
        cx, cy = 0.5 * (l + r), 0.5 * (b + t)
        l, r, b, t = cx - half, cx + half, cy - half, cy + half
        proj = orthographic(l, r, b, t, near, far)
        return LightView(view, proj, True, near, far, (r - l) / size, size, (l, r, b, t))
    raise TypeError(f"unsupported light type {type(light).__name__}")


def set_light_uniforms(program, light) -> None:
    """Set the ``u_light_*`` uniforms of ``glsl/light.glsl`` that ``program`` uses."""
    if isinstance(light, SpotLight):
        vals = {"u_light_type": 0, "u_light_position": tuple(light.position),
                "u_light_direction": tuple(light.direction), "u_light_intensity": tuple(light.intensity),
                "u_light_cutoff": math.radians(light.cutoff_angle), "u_light_beam": math.radians(light.beam_width)}
    else:
        vals = {"u_light_type": 1, "u_light_position": (0.0, 0.0, 0.0),
                "u_light_direction": tuple(light.unit_direction), "u_light_intensity": tuple(light.irradiance),
                "u_light_cutoff": 0.0, "u_light_beam": 0.0}
    set_uniforms(program, vals)


def set_uniforms(program, values: dict) -> None:
    """Set the uniforms of ``values`` that ``program`` actually uses (others are optimised away)."""
    for k, v in values.items():
        if k in program:
            u = program[k]
            if isinstance(v, np.ndarray):
                u.write(np.ascontiguousarray(v, dtype=np.float32).tobytes())
            else:
                u.value = v


def mat_bytes(m: np.ndarray) -> bytes:
    """A row-major numpy 4x4 as the column-major bytes GL expects."""
    return np.ascontiguousarray(np.asarray(m, dtype=np.float32).T).tobytes()
