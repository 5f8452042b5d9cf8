"""Light-depth histogram of every surface fragment (input of the layer split), rebuilt every frame."""
from __future__ import annotations

import numpy as np

from renderers.gl.lights import LightView, set_uniforms
from renderers.gl.objects import GLObjects
from renderers.gl.shaders import load_program

from .common import glsl, set_rsm_light_uniforms

__all__ = ["HistogramPass", "HISTOGRAM_MAP_SIZE", "depth_range"]

#: Resolution (texels per side) the histogram is rasterised at: it only needs the depth distribution,
#: not detail; 256^2 fragments resolve a 256-bin histogram of Cornell/Sponza to well under 1 %.
HISTOGRAM_MAP_SIZE = 256


def depth_range(lv: LightView) -> tuple[float, float]:
    """Linear light depths the light's frustum covers (world units): spot ``[near, far]``, ortho ``[0, far-near]``."""
    return (0.0, float(lv.far - lv.near)) if lv.ortho else (float(lv.near), float(lv.far))


class HistogramPass:
    """Rasterises the scene from the light with no depth test; each fragment adds 1 to its depth bin."""

    def __init__(self, gl, objects: GLObjects):
        self.gl = gl
        self.objs = objects
        self.program = objects.track(load_program(gl.ctx, vertex=glsl("lrsm_scene.vert"),
                                                  fragment=glsl("lrsm_histogram.frag")))
        self._bins = 0
        self.buffer = None
        self.fbo = None

    def run(self, resources, lv: LightView, *, bins: int, map_size: int = HISTOGRAM_MAP_SIZE):
        """Returns ``(counts (bins,) int64, edges (bins + 1,) float64)`` in linear light depth."""
        ctx = self.gl.ctx
        if self._bins != bins:
            self.objs.release(self.buffer)
            self.buffer = self.objs.buffer(reserve=4 * bins)
            self._bins = bins
        if self.fbo is None:
            self.fbo = self.objs.track(ctx.empty_framebuffer((map_size, map_size)))
        self.buffer.clear()
        self.buffer.bind_to_storage_buffer(0)
        lo, hi = depth_range(lv)
        p = self.program
        set_rsm_light_uniforms(p, lv)
        set_uniforms(p, {"u_bins": int(bins), "u_depth_range": (lo, hi)})
        self.fbo.use()
        ctx.enable_only(0)
        resources.draw(p, view="light")
        ctx.memory_barrier()
        counts = np.frombuffer(self.buffer.read(), dtype=np.uint32).astype(np.int64)
        edges = np.linspace(lo, hi, bins + 1)
        return counts, edges
