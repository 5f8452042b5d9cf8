"""Full-resolution re-gather of the pixels a half-resolution gather's upsample cannot reconstruct.

Knob ``edge_regather`` (renderers/lrsm/config.py).  With ``gather_scale`` n > 1 the upsample
(renderers/gl/passes/upsample.py) lists every surface pixel whose low-res samples hardly lie on its
surface (total bilateral weight below the knob: silhouettes, contact edges, thin objects), and this
pass runs the gather's own per-pixel code (``glsl/lrsm_gather_pixel.glsl``) on the full-resolution
G-buffer for exactly those pixels, overwriting the upsampled value before the blur: the half-resolution
gather's usual remedy for edges.  A compute pass over the list (``glsl/lrsm_regather.comp``), so its
cost is proportional to the listed pixels; it is dispatched indirectly from the list's own header, with
no read-back in between.
"""
from __future__ import annotations

from renderers.gl.objects import GLObjects
from renderers.gl.pixel_list import ListedPixelPass

from .common import glsl
from .gather import GATHER_CLASSES, GATHER_CLASSES_DITHER, GatherPass, GatherSettings, bind_gather_inputs, rsm_filters
from .layered_rsm import LayeredRSM

__all__ = ["RegatherPass"]


class RegatherPass:
    """The pixel list the upsample fills and the compute program that re-gathers it (renderers/gl/pixel_list.py)."""

    def __init__(self, gl, objects: GLObjects):
        self.listed = ListedPixelPass(gl, objects, glsl("lrsm_regather.comp"), name="lrsm.regather")
        self.pixel_list = self.listed.pixel_list

    def run(self, target, gbuffer, rsm: LayeredRSM, settings: GatherSettings, *, light, camera_position,
            solid=None, counters=None):
        """Overwrite the listed pixels of ``target`` (the full-res RGBA32F upsample output, ``gbuffer``'s
        size) with their full-resolution gather; returns ``target``.

        ``settings`` are the gather's; the re-gather traces every cone (``interleave`` 1: a listed pixel
        has no tile neighbours on its surface to share the cones with).  ``counters`` collects pass
        ``lrsm.regather`` (one "fragment" per listed pixel)."""
        use_solid = bool(settings.solid and solid is not None)
        consts = GatherPass.constants(settings, use_solid=use_solid)
        consts["u_interleave"] = 1
        dither = settings.mip_filter == "dither"

        def bind(program):
            bind_gather_inputs(program, gbuffer, rsm, settings, light=light, camera_position=camera_position,
                               solid=solid if use_solid else None)

        with rsm_filters(rsm, dither):
            return self.listed.run(target, consts, bind, counters=counters,
                               classes=GATHER_CLASSES_DITHER if dither else GATHER_CLASSES)
