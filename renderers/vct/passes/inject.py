"""Pass 'vct.inject': add each light-map texel's reflected flux to its voxel (in total and per ray
direction), then resolve the SSBO into level 0 of the isotropic and the six directional 3D textures
as premultiplied (radiance, opacity)."""
from __future__ import annotations

import math

from renderers.gl.lights import set_uniforms
from renderers.gl.shaders import load_compute
from renderers.gl.variants import ProgramVariants

from .grid import GLSL_DIR, GridStorage, VoxelGrid

__all__ = ["InjectPass", "FLUX_HEADROOM_TEXELS", "flux_scale", "OPACITY_MODELS", "OPACITY_INTERPS", "TAU_OPAQUE"]

#: Level-0 opacity models (index = ``u_opacity_model`` of ``glsl/resolve.comp``): ``'projected_area'``
#: a_D = min(1, projected area / voxel face); ``'occupancy'`` a = 1 for an occupied voxel (Crassin et al. 2011).
OPACITY_MODELS = ("projected_area", "occupancy", "solid")

#: What the voxel textures hold, filter (mips) and interpolate (index = ``u_opacity_interp`` of the
#: shaders, ``glsl/voxel_grid.glsl``): ``'opacity'`` premultiplied (a L, a) as Crassin et al. 2011;
#: ``'optical_depth'`` (tau L, tau) with tau = -ln(1 - a) per texel crossing, capped at
#: ``TAU_OPAQUE`` = -ln(0.01) for an opaque texel.
OPACITY_INTERPS = ("opacity", "optical_depth")

#: Optical depth stored for an opaque texel, -ln(0.01) (must match ``TAU_OPAQUE`` in glsl/voxel_grid.glsl).
TAU_OPAQUE = 4.60517

#: The fixed-point flux scale is chosen so that this many map texels of the largest possible
#: texel flux (albedo 1, peak intensity, largest texel) fit in one 32-bit voxel accumulator.
FLUX_HEADROOM_TEXELS = 16384


def flux_scale(scene, light_view) -> float:
    """Fixed-point units per W: ``2^32 / (FLUX_HEADROOM_TEXELS * max texel flux)``."""
    light = scene.light
    peak = max(light.intensity) if light.type == "spot" else max(light.irradiance)
    max_texel_flux = max(peak * light_view.texel_scale ** 2, 1e-30)
    return float(2.0 ** 32 / (FLUX_HEADROOM_TEXELS * max_texel_flux))


class InjectPass:
    """Owns the inject and resolve compute programs."""

    def __init__(self, gl, *, objects):
        self.gl = gl
        self.inject = objects.track(load_compute(gl.ctx, GLSL_DIR / "inject.comp"))
        # one resolve program per opacity model / interpolation (renderers/gl/variants.py)
        self.resolve_variants = ProgramVariants(objects, lambda objs, consts, defines: (objs.track(load_compute(
            gl.ctx, GLSL_DIR / "resolve.comp", defines=defines, constants=consts)),))

    def run(self, maps, scene, grid: VoxelGrid, storage: GridStorage, *, opacity_model: str = "occupancy",
            opacity_interp: str = "opacity") -> None:
        """Inject ``maps`` (an :class:`renderers.rsm.passes.RSMMaps`) into the voxelized ``storage``
        and write level 0 of its textures (isotropic + six directions); ``opacity_model`` is one of
        :data:`OPACITY_MODELS`, ``opacity_interp`` (what the textures hold) one of :data:`OPACITY_INTERPS`."""
        if opacity_model not in OPACITY_MODELS:
            raise ValueError(f"opacity_model {opacity_model!r} is not one of {OPACITY_MODELS}")
        if opacity_interp not in OPACITY_INTERPS:
            raise ValueError(f"opacity_interp {opacity_interp!r} is not one of {OPACITY_INTERPS}")
        ctx = self.gl.ctx
        scale = flux_scale(scene, maps.light_view)
        storage.ssbo.bind_to_storage_buffer(0)
        p = self.inject
        maps.flux.use(location=0)
        maps.position.use(location=1)
        maps.normal.use(location=2)
        set_uniforms(p, {**grid.uniforms(), "u_rsm_flux": 0, "u_rsm_position": 1, "u_rsm_normal": 2,
                         "u_flux_scale": scale})
        n = math.ceil(maps.size / 8)
        p.run(n, n, 1)
        ctx.memory_barrier()
        (r,) = self.resolve_variants.get({"u_opacity_model": OPACITY_MODELS.index(opacity_model),
                                          "u_opacity_interp": OPACITY_INTERPS.index(opacity_interp)})
        storage.texture.bind_to_image(0, read=False, write=True, level=0)
        for k, t in enumerate(storage.aniso):
            t.bind_to_image(1 + k, read=False, write=True, level=0)
        storage.axes.bind_to_image(7, read=False, write=True, level=0)
        set_uniforms(r, {**grid.uniforms(), "u_flux_scale": scale})
        g = math.ceil(grid.resolution / 4)
        r.run(g, g, g)
        ctx.memory_barrier()
