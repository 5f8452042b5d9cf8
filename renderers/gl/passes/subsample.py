"""Nearest subsampling of the camera G-buffer for an indirect pass at ``1 / scale`` resolution.

Every low-res pixel copies one full-res G-buffer texel (no averaging), so its position, normals and
material are those of a real surface point; ``subsample.frag``.  Shared by LRSM (``gather_scale``) and
VCT (``trace_scale``): a technique's costly per-pixel pass runs on the low-res G-buffer, then
:class:`~renderers.gl.passes.upsample.UpsamplePass` brings its result back to camera resolution.
"""
from __future__ import annotations

import dataclasses

from pathlib import Path

from ..lights import set_uniforms
from ..objects import GLObjects
from .fullscreen import fullscreen_program
from .gbuffer import GBuffer
from .targets import TargetSet

_HERE = Path(__file__).resolve().parent

__all__ = ["SubsamplePass", "low_size", "sample_offset", "SCALES"]

#: Resolution divisors an indirect pass may run at (LRSM ``gather_scale``, VCT ``trace_scale``): one set, so
#: the two techniques can always be compared at one gather resolution.
SCALES = (1, 2, 4)


def low_size(width: int, height: int, scale: int) -> tuple[int, int]:
    """Size (pixels) of the low-res gather: ``ceil(size / scale)`` so every full-res pixel has samples."""
    return -(-int(width) // scale), -(-int(height) // scale)


def sample_offset(scale: int) -> int:
    """Full-res pixel offset of a low-res sample in its ``scale x scale`` block (``scale // 2``: the
    pixel next to the block's centre; 0 for scale 1)."""
    return int(scale) // 2


class SubsamplePass:
    """Copies every ``scale``-th G-buffer texel into four RGBA32F targets; returns a :class:`GBuffer`."""

    def __init__(self, gl, objects: GLObjects):
        self.gl = gl
        self.program, self.vao = fullscreen_program(gl, objects, _HERE / "subsample.frag")
        self.targets = TargetSet(objects, [(4, "f4")] * 4, depth=False)

    def run(self, gbuffer: GBuffer, *, scale: int) -> GBuffer:
        """The G-buffer at ``low_size(gbuffer.width, gbuffer.height, scale)`` (``gbuffer`` itself for scale 1).

        The result has no depth texture (``depth=None``); matrices and clip planes are the source's.
        """
        import moderngl

        if scale <= 1:
            return gbuffer
        w, h = low_size(gbuffer.width, gbuffer.height, scale)
        fbo = self.targets.ensure(w, h)
        p = self.program
        gbuffer.use(p, first_unit=0)
        set_uniforms(p, {"u_scale": int(scale), "u_offset": sample_offset(scale)})
        fbo.use()
        self.gl.ctx.enable_only(moderngl.NOTHING)
        self.vao.render(moderngl.TRIANGLES, vertices=3)
        t = self.targets.textures
        return dataclasses.replace(gbuffer, position=t[0], normal=t[1], albedo=t[2], geometry=t[3], depth=None,
                                   width=w, height=h)
