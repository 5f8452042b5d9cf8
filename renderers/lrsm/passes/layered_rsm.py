"""Layered RSM generation (the paper's pass 1) and its mip-maps.

One draw per sub-pass fills all ``K`` layers (``glsl/lrsm_rsm.frag``):

1. *depth*: every fragment belongs to exactly one layer (the slab containing its linear light depth)
   and keeps the nearest depth per (layer, texel) with ``atomicMin`` in an SSBO;
2. *attributes*: the fragment that won its slot ``imageStore``s its directional flux/area (6 texels:
   the surface seen along +-x, +-y, +-z) and its depth moments into two ``sampler2DArray`` textures.

This replaces a layered depth buffer (moderngl cannot make depth texture arrays) and a geometry
shader: the scene is rasterised twice whatever ``K`` is.  Then ``build_mipmaps`` box-filters each
layer; every quantity is premultiplied by coverage, so a mip texel holds area averages and its
coverage (the fraction of the footprint some surface of that layer covers).  See glsl/lrsm_rsm.frag
for the exact channels.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from renderers.gl.lights import LightView, set_light_uniforms, set_uniforms
from renderers.gl.objects import GLObjects
from renderers.gl.shaders import load_program
from renderers.gl.variants import ProgramVariants

from ..config import MAX_LAYERS
from ..layers import LayerSplit
from .common import glsl, set_rsm_light_uniforms
from .solid import SLOTS_BINDING

__all__ = ["LayeredRSM", "LayeredRSMPass", "LIT_TESTS", "SHADOW_UNIT", "PRESENT_BINDING", "PRESENT_GLOSSY",
           "PRESENT_MOMENTS"]

#: ``lit_test`` knob values in the order of ``u_lit_test`` in lrsm_rsm.frag.
LIT_TESTS = ("shadow_map", "layers")
#: Texture unit of the core's shadow map during the attribute pass (0 and 1 are the material textures).
SHADOW_UNIT = 2
#: Bytes per RSM texel and layer: 6 directional RGBA16F texels + one RGBA32F moments texel + one
#: RGBA16F glossy-sender texel.
_TEXEL_BYTES = 6 * 8 + 16 + 8
#: Array layers of the directional texture per RSM layer (+x, -x, +y, -y, +z, -z).
DIRECTIONS = 6
#: Bits of ``layer_present`` (glsl/lrsm_rsm.frag): 1 << (2 i + s) the directional layer 6 l + 2 i + s,
#: PRESENT_GLOSSY its glossy layer, PRESENT_MOMENTS any surface (its moments).
PRESENT_GLOSSY = 1 << 6
PRESENT_MOMENTS = 1 << 7
#: SSBO binding of ``layer_present`` (glsl/lrsm_rsm.frag, glsl/lrsm_cone.glsl).
PRESENT_BINDING = 4


@dataclass
class LayeredRSM:
    """The layered RSM of one frame.

    Attributes
    ----------
    directional : moderngl.TextureArray
        ``size x size x 6 layers`` RGBA16F, mip-mapped: layer ``6 l + 2 i + s`` holds the area of layer
        ``l``'s surfaces facing ``(-1)^s`` along axis ``i`` (alpha) and that area times their radiance (rgb).
    moments : moderngl.TextureArray
        ``size x size x layers`` RGBA32F, mip-mapped: depth inside the layer, its square, coverage,
        GGX alpha of glossy senders.
    glossy : moderngl.TextureArray
        ``size x size x layers`` RGBA16F, mip-mapped: glossy weight x incident term x lit, glossy coverage.
    split : LayerSplit
        Depth boundaries of the layers.
    light : LightView
        The light camera at RSM resolution (same matrices as the core's shadow map).
    size : int
        Texels per side.
    present : moderngl.Buffer
        ``layer_present`` (glsl/lrsm_rsm.frag): per RSM layer a uint whose ``PRESENT_*`` bits name the arrays
        its attribute draw wrote a possibly non-zero texel to; a clear bit is an exact zero array layer at
        every level, whose lookups the gather skips (knob ``skip_empty_layers``).
    """

    directional: object
    moments: object
    glossy: object
    split: LayerSplit
    light: LightView
    size: int
    present: object = None

    def present_bits(self) -> list[int]:
        """The ``PRESENT_*`` bits of every RSM layer, read back (tests, debugging; the gather reads the buffer)."""
        return [int(v) for v in np.frombuffer(self.present.read(), dtype=np.uint32)[:self.layers]]

    @property
    def layers(self) -> int:
        return self.split.count

    @property
    def max_lod(self) -> int:
        return int(math.floor(math.log2(self.size)))

    @property
    def gpu_bytes(self) -> int:
        """Bytes of the three arrays including their mip chains."""
        texels = sum((max(self.size >> i, 1)) ** 2 for i in range(self.max_lod + 1)) * self.layers
        return int(texels * _TEXEL_BYTES)

    def read_layer(self, layer: int) -> dict:
        """Level 0 of one layer as float32 arrays (row 0 = TOP): ``flux`` (size, size, 3) the exitant
        radiance, ``normal`` (size, size, 3) the area-weighted mean normal, ``depth`` (size, size) the
        linear light depth (NaN where empty) and ``coverage`` (size, size)."""
        s, k = self.size, self.layers
        d = np.frombuffer(self.directional.read(), dtype=np.float16).reshape(DIRECTIONS * k, s, s, 4)
        d = d[DIRECTIONS * layer: DIRECTIONS * (layer + 1), ::-1].astype(np.float32)
        m = np.frombuffer(self.moments.read(), dtype=np.float32).reshape(k, s, s, 4)[layer, ::-1]
        area = d[..., 3].sum(axis=0)
        flux = d[..., :3].sum(axis=0) / np.maximum(area, 1e-20)[..., None]
        normal = np.stack([d[2 * i, ..., 3] - d[2 * i + 1, ..., 3] for i in range(3)], axis=-1)
        cov = m[..., 2]
        depth = np.where(cov > 0, m[..., 0] / np.maximum(cov, 1e-20) + self.split.boundaries[layer], np.nan)
        return {"flux": flux, "normal": normal, "depth": depth, "coverage": cov}


class LayeredRSMPass:
    """Owns the RSM program, the depth-slot SSBO and the texture arrays (reallocated on size change)."""

    def __init__(self, gl, objects: GLObjects):
        self.gl = gl
        self.objs = objects
        # one program per (sub-pass, lit test) (renderers/gl/variants.py): the depth sub-pass compiles to
        # its atomicMin alone instead of running the attribute code under a lane mask
        self.variants = ProgramVariants(objects, lambda objs, consts, defines: (objs.track(load_program(
            gl.ctx, vertex=glsl("lrsm_scene.vert"), fragment=glsl("lrsm_rsm.frag"), defines=defines,
            constants=consts)),))
        self._key = None
        self.directional = self.moments = self.glossy = None
        self.slots = self.empty_slots = None
        self.clear_fbos = ()
        self.raster_fbo = None
        self.present = None

    def _ensure(self, size: int, layers: int) -> None:
        import moderngl

        if self._key == (size, layers):
            return
        for o in (*self.clear_fbos, self.raster_fbo, self.directional, self.moments, self.glossy, self.slots,
                  self.empty_slots, self.present):
            self.objs.release(o)
        ctx = self.gl.ctx
        self.directional = self.objs.texture_array((size, size, DIRECTIONS * layers), 4, dtype="f2")
        self.moments = self.objs.texture_array((size, size, layers), 4, dtype="f4")
        self.glossy = self.objs.texture_array((size, size, layers), 4, dtype="f2")
        for t in (self.directional, self.moments, self.glossy):
            t.repeat_x = t.repeat_y = False
            t.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
            t.build_mipmaps()
        # every slot EMPTY (0xFFFFFFFF), copied on the GPU from a buffer holding that each frame: moderngl's
        # Buffer.clear(chunk=...) writes the 4-byte chunk one at a time (11 ms for Cornell's 5 MB on llvmpipe,
        # the copy 0.3 ms)
        self.empty_slots = self.objs.buffer(b"\xff" * (4 * size * size * layers))
        self.slots = self.objs.buffer(reserve=self.empty_slots.size)
        # one layered framebuffer per array: with both in one, Mesa clears only as many layers as the
        # array with the fewest has (the moments' K of the directional array's 6K)
        self.clear_fbos = tuple(self.objs.framebuffer([t]) for t in (self.directional, self.moments, self.glossy))
        self.raster_fbo = self.objs.track(ctx.empty_framebuffer((size, size)))
        self.present = self.objs.buffer(reserve=4 * MAX_LAYERS)
        self._key = (size, layers)

    def run(self, resources, scene, lv: LightView, split: LayerSplit, *, lit_test: str, max_area: float,
            shadow_inputs, facing_frame=None, solid_slots=None) -> LayeredRSM:
        """Render the layers of ``scene`` (level 0 only; call :meth:`build_mipmaps` next).

        Parameters
        ----------
        resources : SceneResources
        scene : Scene
        lv : LightView
            Light camera at RSM resolution (``lv.size`` texels).
        split : LayerSplit
        lit_test : {'shadow_map', 'layers'}, keyword-only
        max_area : float, keyword-only
            Cap of the area factor ``1 / |cos|`` stored with the normals (>= 1).
        shadow_inputs : FrameInputs, keyword-only
            Frame inputs whose core shadow map is bound for ``lit_test='shadow_map'``.
        facing_frame : (3, 3) array, keyword-only, optional
            World -> facing-texture axes (rows: the axes in world coordinates; knob ``facing_axes``);
            default the world axes.
        solid_slots : moderngl.Buffer, keyword-only, optional
            The solid pass's slots (``SolidPass.begin``, knob ``solid``): the depth and attribute draws also
            fill their first two rows (``glsl/lrsm_solid_slots.glsl``), saving the solid pass two draws.
        """
        ctx = self.gl.ctx
        size, layers = int(lv.size), split.count
        self._ensure(size, layers)
        for fbo in self.clear_fbos:
            fbo.clear(0.0, 0.0, 0.0, 0.0)
        ctx.copy_buffer(self.slots, self.empty_slots)
        self.slots.bind_to_storage_buffer(0)
        self.present.write(bytes(4 * MAX_LAYERS))
        self.present.bind_to_storage_buffer(PRESENT_BINDING)
        if solid_slots is not None:
            solid_slots.bind_to_storage_buffer(SLOTS_BINDING)
        self.directional.bind_to_image(0, read=False, write=True)
        self.moments.bind_to_image(1, read=False, write=True)
        self.glossy.bind_to_image(2, read=False, write=True)
        self.raster_fbo.use()
        ctx.enable_only(0)
        for pass_index in (0, 1):
            (p,) = self.variants.get({"u_pass": pass_index, "u_lit_test": LIT_TESTS.index(lit_test),
                                      "u_solid_slots": solid_slots is not None})
            if lit_test == "shadow_map" and pass_index == 1:
                shadow_inputs.shadow_uniforms(p, unit=SHADOW_UNIT)
            set_rsm_light_uniforms(p, lv)
            set_light_uniforms(p, scene.light)
            frame = np.eye(3) if facing_frame is None else np.asarray(facing_frame, dtype=np.float64)
            set_uniforms(p, {"u_rsm_size": size, "u_layer_count": layers, "u_max_area": float(max_area),
                             "u_facing_frame": frame.astype(np.float32).T})  # column-major for GL
            if "u_layer_bounds" in p:
                p["u_layer_bounds"].write(split.uniform_array(MAX_LAYERS).tobytes())
            resources.draw(p, view="light")
            ctx.memory_barrier()
        return LayeredRSM(self.directional, self.moments, self.glossy, split, lv, size, self.present)

    @staticmethod
    def build_mipmaps(rsm: LayeredRSM, *, glossy: bool = True) -> None:
        """Box-filter every layer of the arrays down to 1x1; ``glossy=False`` leaves the glossy array's
        levels above 0 stale (a gather without glossy senders never reads it: 7 of Cornell's 62 ms)."""
        for t in (rsm.directional, rsm.moments) + ((rsm.glossy,) if glossy else ()):
            t.build_mipmaps()
