"""Pass 'vct.mipmap': pre-filter the voxel texture.

``'anisotropic'`` (default): Crassin et al.'s six directional textures, built level by level on the
GPU by ``glsl/mipmap_aniso.comp`` from level 0 written by the inject pass's resolve (front-to-back composite of child pairs along each direction,
averaged over the cross-section).  ``'isotropic'``: the box-filtered mip chain of the level-0 texture
(``glGenerateMipmap``); premultiplied texels average correctly, but thin walls fade at coarse levels.
"""
from __future__ import annotations

import math

from renderers.gl.lights import set_uniforms
from renderers.gl.shaders import load_compute
from renderers.gl.variants import ProgramVariants

from .grid import GLSL_DIR, GridStorage

__all__ = ["MipmapPass", "MIPMAP_MODES"]

#: Pre-filtering modes of the voxel texture.
MIPMAP_MODES = ("anisotropic", "isotropic")


class MipmapPass:
    """Builds the voxel pre-filter of one of :data:`MIPMAP_MODES`."""

    def __init__(self, gl, *, objects):
        self.gl = gl
        # one program per opacity interpolation (renderers/gl/variants.py)
        self.variants = ProgramVariants(objects, lambda objs, consts, defines: (objs.track(load_compute(
            gl.ctx, GLSL_DIR / "mipmap_aniso.comp", defines=defines, constants=consts)),))

    def run(self, storage: GridStorage, *, mode: str, optical_depth: bool = False) -> None:
        """Fill levels 1.. of ``storage``'s textures; ``mode`` is one of :data:`MIPMAP_MODES`;
        ``optical_depth``: the textures hold (tau L, tau) (``opacity_interp='optical_depth'``: the
        anisotropic composite converts to opacity and back; the isotropic box filter averages tau,
        a mixture's optical depth)."""
        if mode == "isotropic":
            storage.texture.build_mipmaps()
            return
        ctx = self.gl.ctx
        (p,) = self.variants.get({"u_opacity_interp": int(bool(optical_depth))})
        for k, t in enumerate(storage.aniso):
            t.use(location=k)
        set_uniforms(p, {f"u_src{k}": k for k in range(6)})
        res = storage.resolution // 2
        level = 1
        while res >= 1:
            for k, t in enumerate(storage.aniso):
                t.bind_to_image(k, read=False, write=True, level=level)
            storage.axes.bind_to_image(6, read=False, write=True, level=level)
            set_uniforms(p, {"u_src_level": level - 1, "u_dst_res": res})
            g = math.ceil(res / 4)
            p.run(g, g, g)
            ctx.memory_barrier()
            res //= 2
            level += 1
