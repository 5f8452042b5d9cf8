"""Interleaved cone sampling (``interleave`` knob): G-buffer into k x k sub-images and the gather back.

With ``interleave = k > 1`` each pixel of a k x k tile traces the normal cone and a rotated 1/k^2 of
the other cones (``glsl/lrsm_interleave.glsl``); the blur then averages the tile.  So that neighbouring
fragments trace the same cones (SIMD groups / warps stay coherent), the gather runs on a permuted
G-buffer in which sub-image ``(px, py)`` holds phase ``(px, py)`` of every tile
(``glsl/lrsm_deinterleave.frag``), and its result is permuted back (``glsl/lrsm_reinterleave.frag``).
"""
from __future__ import annotations

import dataclasses

from renderers.gl.counters import FetchClass, counted
from renderers.gl.lights import set_uniforms
from renderers.gl.objects import GLObjects
from renderers.gl.passes.fullscreen import fullscreen_program
from renderers.gl.passes.gbuffer import GBuffer
from renderers.gl.passes.targets import TargetSet

from .common import glsl

__all__ = ["InterleavePass", "block_size", "REINTERLEAVE_CLASSES"]

#: The re-interleave reads one RGBA32F gather texel per pixel.
REINTERLEAVE_CLASSES = (FetchClass("gather", 3, 16, 1),)


def block_size(width: int, height: int, k: int) -> tuple[int, int]:
    """Sub-image size ``ceil(size / k)``; the permuted image is ``k`` times that (>= the source)."""
    return -(-int(width) // k), -(-int(height) // k)


class InterleavePass:
    """``deinterleave(gbuffer, k) -> GBuffer`` (permuted) and ``reinterleave(texture, k, w, h) -> texture``."""

    def __init__(self, gl, objects: GLObjects):
        self.gl = gl
        self._de = fullscreen_program(gl, objects, glsl("lrsm_deinterleave.frag"))
        self._re = fullscreen_program(gl, objects, glsl("lrsm_reinterleave.frag"))
        self.gtargets = TargetSet(objects, [(4, "f4")] * 4, depth=False)
        self.targets = TargetSet(objects, [(4, "f4")], depth=False)

    def _prog(self, which: str, counters):
        if counters is None:
            return self._de if which == "de" else self._re
        name = "lrsm_deinterleave.frag" if which == "de" else "lrsm_reinterleave.frag"
        return counters.program(f"lrsm.{which}interleave",
                                lambda objs: fullscreen_program(self.gl, objs, glsl(name), defines={"COUNTERS": 1}))

    def deinterleave(self, gbuffer: GBuffer, k: int, *, counters=None) -> GBuffer:
        """The G-buffer permuted into k x k sub-images (``gbuffer`` itself for k = 1); no depth texture."""
        import moderngl

        if k <= 1:
            return gbuffer
        bw, bh = block_size(gbuffer.width, gbuffer.height, k)
        fbo = self.gtargets.ensure(bw * k, bh * k)
        p, vao = self._prog("de", counters)
        gbuffer.use(p, first_unit=0)
        set_uniforms(p, {"u_k": int(k), "u_block": (bw, bh)})
        fbo.use()
        self.gl.ctx.enable_only(moderngl.NOTHING)
        with counted(counters, "lrsm.deinterleave"):
            vao.render(moderngl.TRIANGLES, vertices=3)
        t = self.gtargets.textures
        return dataclasses.replace(gbuffer, position=t[0], normal=t[1], albedo=t[2], geometry=t[3], depth=None,
                                   width=bw * k, height=bh * k)

    def reinterleave(self, source, k: int, width: int, height: int, *, counters=None):
        """The gather result ``source`` (permuted layout) back in image order at ``width x height``."""
        import moderngl

        if k <= 1:
            return source
        bw, bh = block_size(width, height, k)
        fbo = self.targets.ensure(width, height)
        p, vao = self._prog("re", counters)
        source.use(location=0)
        set_uniforms(p, {"u_source": 0, "u_k": int(k), "u_block": (bw, bh)})
        fbo.use()
        self.gl.ctx.enable_only(moderngl.NOTHING)
        with counted(counters, "lrsm.reinterleave", REINTERLEAVE_CLASSES):
            vao.render(moderngl.TRIANGLES, vertices=3)
        return self.targets.textures[0]
