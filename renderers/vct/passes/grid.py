"""The cubic voxel grid fitted around a scene, and its GPU storage.

Storage: a dense ``res^3`` SSBO of ``VOXEL_UINTS`` uints per voxel (area and flux accumulators,
filled with atomics), a dense RGBA16F 3D texture (premultiplied radiance, opacity) with a full mip
chain (the isotropic mode), and six RGBA16F ``res^3`` directional textures with mip chains
(Crassin et al.'s anisotropic voxels: what a ray travelling along +-x, +-y, +-z sees).  Dense textures stand in for
the paper's sparse voxel octree: same filtering and cone lookups, memory proportional to the
grid's volume (``gpu_bytes``) instead of the scene's surface.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["VoxelGrid", "voxel_grid", "grid_phase_offset", "GridStorage", "GLSL_DIR", "VOXEL_UINTS", "AREA_SCALE",
           "GRID_PAD_VOXELS"]

#: GLSL of the VCT package.
GLSL_DIR = Path(__file__).resolve().parent.parent / "glsl"
#: uints per voxel in the accumulation SSBO (must match voxel_grid.glsl).
VOXEL_UINTS = 28
#: Fixed-point scale of the area accumulator (must match voxel_grid.glsl).
AREA_SCALE = 4096.0
#: Empty voxels of margin on each side of the scene bounds, so surfaces on the bounds (box walls)
#: lie inside the grid and not on its border.
GRID_PAD_VOXELS = 1.0


@dataclass(frozen=True)
class VoxelGrid:
    """Cubic grid: ``origin`` (min corner, world), ``voxel_size`` (world), ``resolution`` per axis."""

    origin: tuple[float, float, float]
    voxel_size: float
    resolution: int
    #: world -> grid axes, 3x3 row-major (rows: the grid's axes in world coordinates); ``origin`` is in that
    #: frame.  Identity: the world-aligned grid (Crassin et al.'s); knob ``grid_axes``.
    frame: tuple = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)

    @property
    def extent(self) -> float:
        return self.voxel_size * self.resolution

    @property
    def levels(self) -> int:
        """Mip levels of the 3D texture (down to 1^3)."""
        return int(np.log2(self.resolution)) + 1

    def uniforms(self) -> dict:
        """The ``u_vox_*`` uniforms of ``glsl/voxel_grid.glsl``."""
        return {"u_vox_origin": tuple(float(c) for c in self.origin), "u_vox_size": float(self.voxel_size),
                "u_vox_res": int(self.resolution),
                # column-major for GL: the transpose of the row-major frame
                "u_vox_frame": np.asarray(self.frame, dtype=np.float32).reshape(3, 3).T}

    def to_grid(self, points) -> np.ndarray:
        """World points (..., 3) in the grid's frame (the space ``origin`` lives in)."""
        return np.asarray(points, dtype=np.float64) @ np.asarray(self.frame, dtype=np.float64).reshape(3, 3).T


#: Roberts' R3 low-discrepancy sequence: phi_3 is the real root of x^4 = x + 1.
_PHI3 = 1.2207440846057596
_R3_ALPHA = np.array([1.0 / _PHI3, 1.0 / _PHI3 ** 2, 1.0 / _PHI3 ** 3])


def grid_phase_offset(index: int) -> tuple[float, float, float]:
    """Sub-voxel grid placement number ``index``, in voxels along x, y, z, each in [-0.5, 0.5).

    0 is (0, 0, 0): the grid centred on the scene bounds (a box scene's walls on voxel faces).
    ``index`` >= 1 is the index-th point of Roberts' R3 sequence, ``frac(0.5 + index alpha) - 0.5``,
    so the first n placements cover the unit cell of phases evenly (deterministic, no seed).
    """
    if index < 0:
        raise ValueError(f"grid phase index must be >= 0, got {index}")
    if index == 0:
        return (0.0, 0.0, 0.0)
    p = np.mod(0.5 + index * _R3_ALPHA, 1.0) - 0.5
    return tuple(float(c) for c in p)


def voxel_grid(scene, resolution: int, phase: tuple[float, float, float] = (0.0, 0.0, 0.0),
               frame=None) -> VoxelGrid:
    """The cube around ``scene.bounds()`` with GRID_PAD_VOXELS empty voxels of margin, shifted by
    ``phase`` voxels (each |phase_i| <= 0.5, so the bounds stay at least half a voxel inside).
    ``frame``: a 3x3 rotation (rows: the grid's axes in world coordinates, renderers/gl/axes.py); the
    cube is then fitted around the scene's bounds in that frame.  None or the identity: the world grid."""
    if any(abs(float(c)) > 0.5 for c in phase):
        raise ValueError(f"grid phase must lie in [-0.5, 0.5] voxels per axis, got {tuple(phase)}")
    rot = np.eye(3) if frame is None else np.asarray(frame, dtype=np.float64).reshape(3, 3)
    if np.array_equal(rot, np.eye(3)):
        lo, hi = scene.bounds()
    else:
        pts = np.concatenate([np.asarray(m.positions, np.float64) for m in scene.meshes]) @ rot.T
        lo, hi = pts.min(axis=0), pts.max(axis=0)
    longest = max(float(np.max(hi - lo)), 1e-6)
    size = longest / (resolution - 2.0 * GRID_PAD_VOXELS)
    centre = 0.5 * (lo + hi)
    origin = centre - 0.5 * size * resolution + size * np.asarray(phase, dtype=np.float64)
    return VoxelGrid(tuple(float(c) for c in origin), float(size), int(resolution),
                     tuple(float(v) for v in rot.reshape(-1)))


class GridStorage:
    """The accumulation SSBO and the mip-mapped 3D texture for one resolution (reallocated on change)."""

    def __init__(self, objects):
        self.objs = objects
        self.resolution = 0
        self.ssbo = None
        self.texture = None
        self.aniso: list = []
        #: per voxel and axis, the stored opacity of both signs summed (rgb: x, y, z; written beside the
        #: directional textures, level by level): the trace's "does this axis hold any surface" test in
        #: one lookup instead of the three opposite-sign ones
        self.axes = None

    def ensure(self, resolution: int) -> None:
        """Allocate the SSBO and the eight 3D textures (with mip chains) for ``resolution``^3 voxels."""
        import moderngl

        if resolution == self.resolution:
            return
        self.objs.release(self.ssbo)
        self.objs.release(self.texture)
        for t in self.aniso:
            self.objs.release(t)
        self.objs.release(self.axes)
        self.ssbo = self.objs.buffer(reserve=VOXEL_UINTS * 4 * resolution ** 3)

        def tex3d(res):
            t = self.objs.texture3d((res,) * 3, 4, dtype="f2")
            t.repeat_x = t.repeat_y = t.repeat_z = False
            t.build_mipmaps()  # allocates the whole chain; contents are written by the passes
            t.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
            return t

        self.texture = tex3d(resolution)
        self.aniso = [tex3d(resolution) for _ in range(6)]
        self.axes = tex3d(resolution)
        self.resolution = resolution

    def gpu_bytes(self) -> int:
        """Exact bytes of the SSBO plus the texture's whole mip chain."""
        if not self.resolution:
            return 0
        levels = int(np.log2(self.resolution)) + 1
        iso = sum(8 * (self.resolution >> i) ** 3 for i in range(levels))
        aniso = 7 * iso  # six directional textures + the axis-occupancy one
        return int(self.ssbo.size + iso + aniso)
