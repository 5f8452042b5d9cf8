"""``VCTRenderer``: the shared GL frame + voxel cone tracing (Crassin et al. 2011) as the indirect term."""
from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from renderers.gl.base import FrameInputs, GLRenderer
from renderers.gl.cones import cone_set
from renderers.gl.lights import light_view
from renderers.rsm.passes import RSMMapPass

from .config import VCTConfig
from .passes import InjectPass, MipmapPass, TracePass, VoxelizePass, voxel_grid
from .passes.grid import VOXEL_UINTS, GridStorage

__all__ = ["VCTRenderer"]


class VCTRenderer(GLRenderer):
    """Voxel cone tracing over dense mip-mapped 3D textures (anisotropic by default), rebuilt every frame.

    Passes (``Frame.timings_ms``): ``vct.voxelize`` (dominant-axis raster -> per-voxel area),
    ``vct.inject`` (light map -> per-voxel flux -> premultiplied radiance/opacity, includes rendering
    the light map), ``vct.mipmap`` (anisotropic or isotropic pre-filter) and ``vct.trace`` (cones per pixel).
    ``Frame.stats['gpu_bytes']`` includes the voxel SSBO and the whole 3D mip chain
    (``stats['voxel_bytes']`` alone).

    Parameters
    ----------
    gl_context : GLContext
    """

    name: ClassVar[str] = "vct"
    Config: ClassVar[type] = VCTConfig

    def __init__(self, gl_context):
        super().__init__(gl_context)
        self.storage = GridStorage(self.objects)
        self.voxelize_pass = VoxelizePass(gl_context, objects=self.objects)
        self.map_pass = RSMMapPass(gl_context, objects=self.objects)
        self.inject_pass = InjectPass(gl_context, objects=self.objects)
        self.mipmap_pass = MipmapPass(gl_context, objects=self.objects)
        self.trace_pass = TracePass(gl_context, objects=self.objects)
        self.grid = None
        self._last_stats: dict = {}

    def _indirect(self, inputs: FrameInputs):
        cfg: VCTConfig = inputs.config
        scene = inputs.scene
        grid = voxel_grid(scene, cfg.resolution)
        self.grid = grid
        self.storage.ensure(cfg.resolution)
        with inputs.timer("vct.voxelize"):
            self.voxelize_pass.run(inputs.resources, grid, self.storage, supersample=cfg.voxel_supersample,
                                   conservative=cfg.conservative)
        with inputs.timer("vct.inject"):
            maps = self.map_pass.run(inputs.resources, scene, light_view(scene, size=cfg.rsm_size))
            self.inject_pass.run(maps, scene, grid, self.storage, opacity_model=cfg.opacity_model)
        with inputs.timer("vct.mipmap"):
            self.mipmap_pass.run(self.storage, mode=cfg.mipmap)
        lo, hi = scene.bounds()
        with inputs.timer("vct.trace"):
            out = self.trace_pass.run(inputs.gbuffer, inputs.camera, grid, self.storage,
                                      cone_set(cfg.cones, cfg.arrangement), step=cfg.step,
                                      half_angle=math.radians(cfg.aperture) if cfg.aperture > 0 else None,
                                      start_offset=cfg.start_offset, normal_offset=cfg.normal_offset,
                                      max_distance=cfg.max_distance * float(np.linalg.norm(hi - lo)),
                                      specular=cfg.specular, anisotropic=(cfg.mipmap == "anisotropic"),
                                      normalised_blend=(cfg.opacity_model != "projected_area"),
                                      grid_border=cfg.grid_border, counters=inputs.counters)
        self._last_stats = {"voxel_bytes": self.storage.gpu_bytes(), "voxel_resolution": cfg.resolution,
                            "voxel_size": grid.voxel_size}
        return out

    def _stats(self, inputs: FrameInputs) -> dict:
        return dict(self._last_stats)

    def read_voxels(self) -> np.ndarray:
        """Level 0 of the voxel texture as float32 (z, y, x, 4): premultiplied radiance, opacity."""
        t = self.storage.texture
        r = self.storage.resolution
        data = np.frombuffer(t.read(), dtype=np.float16).reshape(r, r, r, 4)
        return data.astype(np.float32)

    def read_accumulators(self) -> np.ndarray:
        """The accumulation SSBO as uint32 (z, y, x, VOXEL_UINTS), layout of glsl/voxel_grid.glsl (fixed point)."""
        r = self.storage.resolution
        return np.frombuffer(self.storage.ssbo.read(), dtype=np.uint32).reshape(r, r, r, VOXEL_UINTS)
