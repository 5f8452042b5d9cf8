"""The paper's screen-space interpolation of a low-resolution gather (Sec. 4 of Dachsbacher &
Stamminger 2005): full-resolution pixels blend similar low-resolution results, the rest are marked
for a full-resolution gather."""
from __future__ import annotations

import moderngl

from renderers.gl.passes.fullscreen import fullscreen_program
from renderers.gl.lights import set_uniforms
from renderers.gl.passes.targets import TargetSet

from .rsm_map import GLSL_DIR

__all__ = ["RSMInterpolatePass"]


class RSMInterpolatePass:
    """Writes RGBA32F: rgb interpolated indirect, alpha 1 where interpolated, 0 where to gather."""

    def __init__(self, gl, *, objects):
        self.gl = gl
        self.program, self.vao = fullscreen_program(gl, objects, GLSL_DIR / "rsm_interpolate.frag")
        self.targets = TargetSet(objects, [(4, "f4")], depth=False)

    def run(self, gbuffer, low_gbuffer, low_indirect, *, cos_tolerance: float, max_dist: float):
        """Interpolate ``low_indirect`` (at ``low_gbuffer``'s size) to ``gbuffer``'s size.

        Parameters
        ----------
        gbuffer, low_gbuffer : GBuffer
            Full- and low-resolution G-buffers of the same camera.
        low_indirect : moderngl.Texture
            The gather at low resolution.
        cos_tolerance : float, keyword-only
            Smallest cosine between a pixel's and a sample's normal, in [-1, 1].
        max_dist : float, keyword-only
            Largest world distance between a pixel's and a sample's position.
        """
        ctx = self.gl.ctx
        fbo = self.targets.ensure(gbuffer.width, gbuffer.height)
        fbo.use()
        ctx.enable_only(moderngl.NOTHING)
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        p = self.program
        unit = gbuffer.use(p, first_unit=0)
        unit = low_gbuffer.use(p, first_unit=unit, prefix="u_low_")
        low_indirect.use(location=unit)
        set_uniforms(p, {"u_low_indirect": unit, "u_cos_tolerance": float(cos_tolerance),
                         "u_max_dist": float(max_dist)})
        self.vao.render(moderngl.TRIANGLES, vertices=3)
        return self.targets.textures[0]
