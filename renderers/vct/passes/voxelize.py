"""Pass 'vct.voxelize': rasterise every triangle along its dominant axis, accumulate per-voxel area."""
from __future__ import annotations

from renderers.gl.lights import set_uniforms
from renderers.gl.shaders import load_program
from renderers.gl.variants import ProgramVariants

from .grid import GLSL_DIR, GridStorage, VoxelGrid

__all__ = ["VoxelizePass"]


class VoxelizePass:
    """Clears the SSBO and voxelizes the scene into its area accumulators (alpha masks respected)."""

    def __init__(self, gl, *, objects):
        self.gl = gl
        self.objs = objects
        # one program per knob set (renderers/gl/variants.py), as every per-pixel pass
        self.variants = ProgramVariants(objects, lambda objs, consts, defines: (objs.track(load_program(
            gl.ctx, vertex=GLSL_DIR / "voxelize.vert", geometry=GLSL_DIR / "voxelize.geom",
            fragment=GLSL_DIR / "voxelize.frag", defines=defines, constants=consts)),))
        self._fbo = None
        self._raster = 0

    def run(self, resources, grid: VoxelGrid, storage: GridStorage, *, supersample: int,
            conservative: bool = True) -> None:
        """Clear ``storage.ssbo`` and rasterise every batch of ``resources`` into it.

        Parameters
        ----------
        resources : SceneResources
        grid : VoxelGrid
        storage : GridStorage
            Already sized for ``grid.resolution``.
        supersample : int, keyword-only
            Raster pixels per voxel along each axis (1..4).
        conservative : bool, keyword-only
            Conservative rasterisation (``glsl/voxelize.geom``): every voxel a triangle touches is
            marked occupied, not only those holding a fragment centre.
        """
        import moderngl

        ctx = self.gl.ctx
        raster = grid.resolution * supersample
        if raster != self._raster:
            self.objs.release(self._fbo)
            self._fbo = self.objs.track(ctx.empty_framebuffer((raster, raster)))
            self._raster = raster
        storage.ssbo.clear()
        self._fbo.use()
        self._fbo.viewport = (0, 0, raster, raster)
        ctx.enable_only(moderngl.NOTHING)
        storage.ssbo.bind_to_storage_buffer(0)
        (p,) = self.variants.get({"u_conservative": int(bool(conservative))})
        set_uniforms(p, {**grid.uniforms(), "u_raster_res": raster})
        resources.draw(p)
        ctx.memory_barrier()
