"""Plain-data scene model consumed by every renderer.

All quantities are in the scene's world units and linear RGB.  Conventions
(shared by the GL renderers and the Mitsuba reference, so both see the same
scene):

* triangles are counter-clockwise seen from the side their normal points to;
* ``uvs`` use the image convention ``v = 0`` at the *top* row of the texture
  (the OBJ loader flips OBJ's bottom-up ``v``), which is what Mitsuba's
  ``bitmap`` texture and a GL texture uploaded row 0 first both expect;
* texture data is linear float32, row 0 = top; albedo textures are decoded
  from sRGB exactly as Mitsuba's ``bitmap`` plugin does;
* a spot light is Mitsuba's ``spot`` (intensity in W/sr, half-angles in
  degrees); a directional light is Mitsuba's ``directional`` (irradiance in
  W/m^2 on a surface facing it, ``direction`` is the direction light travels).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "Texture",
    "Material",
    "Mesh",
    "SpotLight",
    "DirectionalLight",
    "Light",
    "Camera",
    "Scene",
]


def _frozen(a: np.ndarray, dtype) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=dtype)
    a.setflags(write=False)
    return a


def _vec3(v) -> tuple[float, float, float]:
    x, y, z = (float(c) for c in v)
    return (x, y, z)


@dataclass(frozen=True, eq=False)
class Texture:
    """A decoded texture: ``data`` is float32 (H, W, C), linear, row 0 = top."""

    name: str
    data: np.ndarray
    source: str = ""

    def __post_init__(self):
        object.__setattr__(self, "data", _frozen(self.data, np.float32))

    @property
    def shape(self) -> tuple[int, int, int]:
        h, w = self.data.shape[:2]
        return h, w, (self.data.shape[2] if self.data.ndim == 3 else 1)

    def digest(self) -> str:
        return hashlib.sha256(self.data.tobytes()).hexdigest()


@dataclass(frozen=True, eq=False)
class Material:
    """Diffuse + optional GGX glossy lobe + optional alpha mask.

    The BSDF is Mitsuba's ``blendbsdf(weight=glossy_weight, diffuse(albedo),
    roughconductor(material='none', distribution='ggx', alpha=glossy_alpha))``,
    i.e. ``f = (1 - w) * albedo / pi + w * f_ggx`` with a perfect (F = 1)
    conductor.  ``glossy_weight == 0`` is plain Lambert.
    """

    name: str
    albedo: tuple[float, float, float] = (0.5, 0.5, 0.5)
    albedo_texture: Texture | None = None
    glossy_weight: float = 0.0
    glossy_alpha: float = 0.15
    alpha_mask: Texture | None = None  # single channel, 1 = opaque
    alpha_cutoff: float = 0.5

    @property
    def is_glossy(self) -> bool:
        return self.glossy_weight > 0.0

    def digest_dict(self) -> dict:
        return {
            "name": self.name,
            "albedo": list(self.albedo),
            "albedo_texture": self.albedo_texture.digest() if self.albedo_texture else None,
            "glossy_weight": self.glossy_weight,
            "glossy_alpha": self.glossy_alpha,
            "alpha_mask": self.alpha_mask.digest() if self.alpha_mask else None,
            "alpha_cutoff": self.alpha_cutoff,
        }


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh in world space with per-vertex attributes.

    positions (V, 3) float32, normals (V, 3) float32 (unit), uvs (V, 2)
    float32, faces (F, 3) uint32, material_ids (F,) int32 indexing
    ``Scene.materials``.
    """

    name: str
    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    faces: np.ndarray
    material_ids: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "positions", _frozen(self.positions, np.float32))
        object.__setattr__(self, "normals", _frozen(self.normals, np.float32))
        object.__setattr__(self, "uvs", _frozen(self.uvs, np.float32))
        object.__setattr__(self, "faces", _frozen(self.faces, np.uint32))
        object.__setattr__(self, "material_ids", _frozen(self.material_ids, np.int32))

    @property
    def triangle_count(self) -> int:
        return int(self.faces.shape[0])

    def transformed(self, matrix: np.ndarray) -> "Mesh":
        """Return a copy moved by the 4x4 affine ``matrix`` (normals by its inverse transpose)."""
        m = np.asarray(matrix, dtype=np.float64)
        p = self.positions.astype(np.float64) @ m[:3, :3].T + m[:3, 3]
        nt = np.linalg.inv(m[:3, :3]).T
        n = self.normals.astype(np.float64) @ nt.T
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
        return dataclasses.replace(self, positions=p, normals=n)

    def digest(self) -> str:
        h = hashlib.sha256(self.name.encode())
        for a in (self.positions, self.normals, self.uvs, self.faces, self.material_ids):
            h.update(a.tobytes())
        return h.hexdigest()


@dataclass(frozen=True)
class SpotLight:
    """Mitsuba ``spot``: peak intensity (W/sr), half-angles in degrees.

    Falloff ``f = 1`` for ``theta <= beam_width``, ``(cutoff - theta) /
    (cutoff - beam_width)`` between, ``0`` beyond; arriving radiance is
    ``intensity * f / d^2``.
    """

    position: tuple[float, float, float]
    target: tuple[float, float, float]
    cutoff_angle: float
    beam_width: float
    intensity: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    type: str = field(default="spot", init=False)

    @property
    def direction(self) -> np.ndarray:
        d = np.subtract(self.target, self.position, dtype=np.float64)
        return d / np.linalg.norm(d)


@dataclass(frozen=True)
class DirectionalLight:
    """Mitsuba ``directional``: ``direction`` is where the light travels; irradiance in W/m^2."""

    direction: tuple[float, float, float]
    irradiance: tuple[float, float, float]
    type: str = field(default="directional", init=False)

    @property
    def unit_direction(self) -> np.ndarray:
        d = np.asarray(self.direction, dtype=np.float64)
        return d / np.linalg.norm(d)


Light = SpotLight | DirectionalLight


@dataclass(frozen=True)
class Camera:
    """Pinhole camera; ``fov`` is the horizontal field of view in degrees."""

    position: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float]
    fov: float
    width: int
    height: int

    def with_size(self, width: int, height: int) -> "Camera":
        return dataclasses.replace(self, width=int(width), height=int(height))

    @property
    def aspect(self) -> float:
        return self.width / self.height

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Right, up and forward unit vectors (right-handed, image x = right)."""
        f = np.subtract(self.target, self.position, dtype=np.float64)
        f /= np.linalg.norm(f)
        r = np.cross(f, np.asarray(self.up, dtype=np.float64))
        r /= np.linalg.norm(r)
        u = np.cross(r, f)
        return r, u, f

    def view_matrix(self) -> np.ndarray:
        """World -> camera (OpenGL convention: camera looks down -Z)."""
        r, u, f = self.basis()
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = r, u, -f
        m[:3, 3] = -m[:3, :3] @ np.asarray(self.position, dtype=np.float64)
        return m

    def projection_matrix(self, near: float, far: float) -> np.ndarray:
        """OpenGL perspective projection with horizontal fov ``self.fov``."""
        tx = np.tan(np.radians(self.fov) / 2.0)
        ty = tx / self.aspect
        m = np.zeros((4, 4))
        m[0, 0] = 1.0 / tx
        m[1, 1] = 1.0 / ty
        m[2, 2] = -(far + near) / (far - near)
        m[2, 3] = -2.0 * far * near / (far - near)
        m[3, 2] = -1.0
        return m

    def primary_rays(self) -> tuple[np.ndarray, np.ndarray]:
        """Unit ray directions (H, W, 3) through pixel centres, and the origin."""
        r, u, f = self.basis()
        tx = np.tan(np.radians(self.fov) / 2.0)
        ty = tx / self.aspect
        xs = ((np.arange(self.width) + 0.5) / self.width * 2.0 - 1.0) * tx
        ys = (1.0 - (np.arange(self.height) + 0.5) / self.height * 2.0) * ty
        d = f[None, None, :] + xs[None, :, None] * r[None, None, :] + ys[:, None, None] * u[None, None, :]
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        return d, np.asarray(self.position, dtype=np.float64)


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything a renderer needs: geometry, materials, one light, one camera."""

    name: str
    meshes: tuple[Mesh, ...]
    materials: tuple[Material, ...]
    light: Light
    camera: Camera
    exposure: float = 1.0
    source: Path | None = None
    description: str = ""
    animation: object | None = None  # scenes.animation.Animation, when the file has one
    leak: object | None = None  # scenes.leak.LeakSpec, when the file has a [leak] table

    @property
    def triangle_count(self) -> int:
        return sum(m.triangle_count for m in self.meshes)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.min([m.positions.min(axis=0) for m in self.meshes], axis=0).astype(np.float64)
        hi = np.max([m.positions.max(axis=0) for m in self.meshes], axis=0).astype(np.float64)
        return lo, hi

    @property
    def frame_count(self) -> int:
        """Number of animation frames (1 for a still scene)."""
        return self.animation.frames if self.animation is not None else 1

    def at_frame(self, t: float) -> "Scene":
        """The scene at animation frame ``t`` (a still scene only has frame 0)."""
        if self.animation is None:
            if t != 0:
                raise ValueError(f"scene '{self.name}' is not animated; only frame 0 exists")
            return self
        return self.animation.scene_at(self, t)

    def with_camera(self, camera: Camera) -> "Scene":
        return dataclasses.replace(self, camera=camera)

    def with_light(self, light: Light) -> "Scene":
        return dataclasses.replace(self, light=light)

    def content_dict(self, *, include_camera: bool = True) -> dict:
        """Everything that changes a rendered image, as JSON-able data (arrays by digest)."""
        d = {
            "meshes": [m.digest() for m in self.meshes],
            "materials": [m.digest_dict() for m in self.materials],
            "light": dataclasses.asdict(self.light),
        }
        if include_camera:
            d["camera"] = dataclasses.asdict(self.camera)
        return d

    def content_hash(self, *, include_camera: bool = True) -> str:
        blob = json.dumps(self.content_dict(include_camera=include_camera), sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()
