"""``VCTRenderer``: the shared GL frame + voxel cone tracing (Crassin et al. 2011) as the indirect term."""
from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from renderers.gl.base import ConeImages, FrameInputs, GLRenderer
from renderers.gl.cones import cone_set
from renderers.gl.lights import light_view
from renderers.gl.passes import SubsamplePass, UpsamplePass
from renderers.gl.passes.targets import read_rgb
from renderers.rsm.passes import RSMMapPass

from .config import VCTConfig
from .passes import InjectPass, MipmapPass, RetracePass, TracePass, VoxelizePass, grid_phase_offset, voxel_grid
from .passes.grid import VOXEL_UINTS, GridStorage
from .passes.inject import TAU_OPAQUE
from .passes.trace import cone_tan_half

#: float16 spacing of the stored optical depth near TAU_OPAQUE (values within it are the cap).
TAU_OPAQUE_F16_STEP = 2.0 ** -8 * 4

__all__ = ["VCTRenderer"]


class VCTRenderer(ConeImages, GLRenderer):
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
        self.subsample_pass = SubsamplePass(gl_context, self.objects)
        self.upsample_pass = UpsamplePass(gl_context, self.objects)
        self.retrace_pass = RetracePass(gl_context, self.objects)
        self.grid = None
        from renderers.gl.axes import SceneAxesCache

        self._axes = SceneAxesCache()
        self._last_stats: dict = {}
        self._transmittance = False
        self._opacity_interp = "opacity"

    def _indirect(self, inputs: FrameInputs):
        cfg: VCTConfig = inputs.config
        scene = inputs.scene
        phase = grid_phase_offset(cfg.grid_phase)
        frame = self._axes.get(scene) if cfg.grid_axes == "scene" else None
        grid = voxel_grid(scene, cfg.resolution, phase, frame=frame)
        self.grid = grid
        self.storage.ensure(cfg.resolution)
        with inputs.timer("vct.voxelize"):
            self.voxelize_pass.run(inputs.resources, grid, self.storage, supersample=cfg.voxel_supersample,
                                   conservative=cfg.conservative)
        with inputs.timer("vct.inject"):
            maps = self.map_pass.run(inputs.resources, scene, light_view(scene, size=cfg.rsm_size))
            self.inject_pass.run(maps, scene, grid, self.storage, opacity_model=cfg.opacity_model,
                                 opacity_interp=cfg.opacity_interp)
        optical_depth = cfg.opacity_interp == "optical_depth"
        self._opacity_interp = cfg.opacity_interp
        with inputs.timer("vct.mipmap"):
            self.mipmap_pass.run(self.storage, mode=cfg.mipmap, optical_depth=optical_depth)
        lo, hi = scene.bounds()
        scale = 1 if self._transmittance else int(cfg.trace_scale)  # the diagnostic is per full-res pixel
        cones = cone_set(cfg.cones, cfg.arrangement)
        half_angle = math.radians(cfg.aperture) if cfg.aperture > 0 else None
        max_distance = cfg.max_distance * float(np.linalg.norm(hi - lo))
        knobs = dict(step=cfg.step, start_offset=cfg.start_offset, normal_offset=cfg.normal_offset,
                     specular=cfg.specular, anisotropic=(cfg.mipmap == "anisotropic"),
                     normalised_blend=(cfg.opacity_model != "projected_area"), grid_border=cfg.grid_border,
                     aniso_blend=cfg.aniso_blend, optical_depth=optical_depth, lod_bias=cfg.lod_bias)
        with inputs.timer("vct.trace"):
            g_low = self.subsample_pass.run(inputs.gbuffer, scale=scale)
            out = self.trace_pass.run(g_low, inputs.camera, grid, self.storage, cones, half_angle=half_angle,
                                      max_distance=max_distance, counters=inputs.counters,
                                      transmittance=self._transmittance, **knobs)
        if scale > 1:
            retrace = float(cfg.edge_retrace) > 0.0
            with inputs.timer("vct.upsample"):
                out = self.upsample_pass.run(out, g_low, inputs.gbuffer, scale=scale, camera=inputs.camera,
                                             pixel_list=self.retrace_pass.pixel_list if retrace else None,
                                             list_threshold=float(cfg.edge_retrace))
            if retrace:
                with inputs.timer("vct.retrace"):
                    out = self.retrace_pass.run(out, inputs.gbuffer, inputs.camera, grid, self.storage, cones,
                                                constants=TracePass.constants(**knobs),
                                                tan_half=cone_tan_half(cones, half_angle),
                                                max_distance=max_distance, counters=inputs.counters)
        if self._capture_cones:  # cone_images(): each diffuse cone's share, traced on the full-resolution G-buffer
            out = read_rgb(out)  # read first: the re-runs reuse the trace's target
            self.last_cone_images = [
                read_rgb(self.trace_pass.run(inputs.gbuffer, inputs.camera, grid, self.storage, cones,
                                             half_angle=half_angle, max_distance=max_distance, only_cone=c, **knobs))
                for c in range(cones.n)]
        self._last_stats = {"voxel_bytes": self.storage.gpu_bytes(), "voxel_resolution": cfg.resolution,
                            "voxel_size": grid.voxel_size, "voxel_grid_phase": list(phase),
                            "voxel_grid_frame": [round(float(v), 6) for v in grid.frame]}
        return out

    def cone_transmittance(self, scene, config=None) -> tuple[np.ndarray, np.ndarray]:
        """Diagnostic: per pixel, the cosine-weighted share of the diffuse cone set that ends
        unblocked, ``sum_k w_k (1 - a_k)`` (``glsl/trace.frag`` ``CONE_TRANSMITTANCE``).

        Returns ``(share, covered)``: float32 (H, W, 3) -- total, of it the cones that left the grid,
        those wider than the grid -- and the (H, W) bool mask of pixels that hold a surface, both in
        the frame's orientation (row 0 at the top).  In a closed box the truth is 0 everywhere.
        """
        self._transmittance = True
        try:
            frame = self.render(scene, config=config, capture_buffers=True)
        finally:
            self._transmittance = False
        b = frame.aux["buffers"]
        s = b["supersample"]
        covered = b["position"][s // 2::s, s // 2::s][..., 3] > 0
        return frame.images["indirect"], covered

    def _stats(self, inputs: FrameInputs) -> dict:
        return dict(self._last_stats)

    def read_voxels(self) -> np.ndarray:
        """Level 0 of the isotropic voxel texture as float32 (z, y, x, 4): premultiplied radiance, opacity."""
        return self.read_level0(self.storage.texture)

    def read_level0(self, texture) -> np.ndarray:
        """Level 0 of one of ``self.storage``'s 3D textures as float32 (z, y, x, 4), premultiplied
        ``(a L, a)`` whatever the last frame's ``opacity_interp`` stored: ``(tau L, tau)`` is turned
        back with ``a = 1 - exp(-tau)``, the cap :data:`TAU_OPAQUE` standing for ``a = 1``."""
        r = self.storage.resolution
        data = np.frombuffer(texture.read(), dtype=np.float16).reshape(r, r, r, 4).astype(np.float32)
        if self._opacity_interp != "optical_depth":
            return data
        tau = data[..., 3]
        a = np.where(tau >= TAU_OPAQUE - TAU_OPAQUE_F16_STEP, 1.0, -np.expm1(-tau)).astype(np.float32)
        scale = np.divide(a, tau, out=np.zeros_like(a), where=tau > 0)
        return np.concatenate([data[..., :3] * scale[..., None], a[..., None]], axis=-1)

    def read_accumulators(self) -> np.ndarray:
        """The accumulation SSBO as uint32 (z, y, x, VOXEL_UINTS), layout of glsl/voxel_grid.glsl (fixed point)."""
        r = self.storage.resolution
        return np.frombuffer(self.storage.ssbo.read(), dtype=np.uint32).reshape(r, r, r, VOXEL_UINTS)
