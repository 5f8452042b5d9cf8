"""Full-resolution re-trace of the pixels a half-resolution trace's upsample cannot reconstruct.

Knob ``edge_retrace`` (renderers/vct/config.py), the same rule as LRSM's ``edge_regather`` so that both
techniques' half-resolution passes get the same remedy: with ``trace_scale`` n > 1 the GL core's upsample
(renderers/gl/passes/upsample.py) lists every surface pixel whose low-res samples hardly lie on its surface
(total bilateral weight below the knob), and this pass runs the trace's own per-pixel code
(``glsl/vct_trace_pixel.glsl``) on the full-resolution G-buffer for exactly those pixels, overwriting the
upsampled value.  A compute pass over the list (``glsl/vct_retrace.comp``), dispatched indirectly from the
list's own header, with no read-back in between.
"""
from __future__ import annotations

from renderers.gl.objects import GLObjects
from renderers.gl.pixel_list import ListedPixelPass

from .grid import GLSL_DIR
from .trace import TRACE_CLASSES, bind_trace_inputs

__all__ = ["RetracePass"]


class RetracePass:
    """The pixel list the upsample fills and the compute program that re-traces it (renderers/gl/pixel_list.py)."""

    def __init__(self, gl, objects: GLObjects):
        self.listed = ListedPixelPass(gl, objects, GLSL_DIR / "vct_retrace.comp", name="vct.retrace",
                                      classes=TRACE_CLASSES)
        self.pixel_list = self.listed.pixel_list

    def run(self, target, gbuffer, camera, grid, storage, cones, *, constants: dict, tan_half: float,
            max_distance: float, counters=None):
        """Overwrite the listed pixels of ``target`` (the full-res RGBA32F upsample output, ``gbuffer``'s size)
        with their full-resolution trace; returns ``target``.  ``constants`` are the trace's
        (:meth:`TracePass.constants`); ``counters`` collects pass ``vct.retrace`` (one invocation per listed
        pixel)."""
        return self.listed.run(target, constants, lambda program: bind_trace_inputs(
            program, gbuffer, camera, grid, storage, cones, tan_half=tan_half, max_distance=max_distance),
            counters=counters)
