"""Solid intervals of the light's first occluder and their min/max pyramid (issue 15, knob ``solid``).

Per RSM texel the nearest light-facing depth (entry), the nearest far-facing depth behind it (exit) and
the nearest light-facing one behind the entry (next; the interval is matter only if exit < next), then
the same behind the first interval (a second one: a wall with a window is two objects along a light
ray), whose entry is the first one's next (``glsl/lrsm_solid_slots.glsl``).  The first two rows are
filled by the layered-RSM pass's own two draws (``begin`` binds the slots, the RSM pass's programs
then compile with ``u_solid_slots``), so ``run`` draws the scene once more (``glsl/lrsm_solid.frag``,
the third row; three extra draws before, four before that).  The compute shader
``glsl/lrsm_solid_reduce.comp`` clips them to each depth slab (the RSM's layers, or ``solid_slabs`` of
their own; level 0 of an RGBA32F array, one array layer per slab: entry, exit, occupancy seen along u and
v; only texels holding matter are stored, the level is reset from an empty-texel buffer) and reduces level by level:
entry = min, exit = max, occupancy per ``solid_filter``: 'directional' (the share of rows holding
matter seen along each light-space axis: a thin wall crossing a cone stays opaque at coarse levels, one
along the cone fades), 'max' (always opaque) or 'mean' (box filter).  The gather (``lrsm_cone.glsl``,
``solidOpacity``) blocks a cone sample whose depth window meets [entry, exit].
"""
from __future__ import annotations

from dataclasses import dataclass

from renderers.gl.objects import GLObjects
from renderers.gl.shaders import load_compute, load_program

from .common import glsl, set_rsm_light_uniforms

__all__ = ["SolidMap", "SolidPass", "SOLID_FILTERS", "INTERVALS", "RSM_ROWS", "SLOTS_BINDING"]

#: Solid intervals kept per light ray (the first two objects along it: a wall with a window is two).
INTERVALS = 2

#: Slot rows 0 .. INTERVALS (one scene draw each): entry 1; exit 1 and next 1; exit 2 and next 2 (entry 2 = next 1).
#: The first RSM_ROWS are filled by the layered-RSM pass's depth and attribute draws; ``run`` draws the others.
RSM_ROWS = 2
#: SSBO binding of the slots (``glsl/lrsm_solid_slots.glsl``).
SLOTS_BINDING = 3

#: ``solid_filter`` knob values.
SOLID_FILTERS = ("directional", "max", "mean")


@dataclass
class SolidMap:
    """The solid-interval pyramid of one frame (all mip levels written)."""

    texture: object          # size^2 x S slabs RGBA32F array: the intervals clipped to each slab
    size: int
    levels: int
    split: object            # LayerSplit of the slabs (the RSM's layers unless knob solid_slabs)


class SolidPass:
    """Owns the solid programs, the slot SSBO and the pyramid texture (reallocated on size change)."""

    def __init__(self, gl, objects: GLObjects):
        self.gl = gl
        self.objs = objects
        self.program = objects.track(load_program(gl.ctx, vertex=glsl("lrsm_scene.vert"),
                                                  fragment=glsl("lrsm_solid.frag")))
        self.reduce = objects.track(load_compute(gl.ctx, glsl("lrsm_solid_reduce.comp")))
        self._size = None
        self._reader = None
        self._begun = None
        self.texture = self.slots = self.empty_slots = self.raster_fbo = self.empty = None

    def _ensure(self, size: int, layers: int) -> None:
        import moderngl
        import numpy as np

        if self._size == (size, layers):
            return
        for o in (self.texture, self.slots, self.empty_slots, self.raster_fbo, self.empty):
            self.objs.release(o)
        self.texture = self.objs.texture_array((size, size, layers), 4, dtype="f4")
        # one layer of empty texels (EMPTY_ENTRY in the reduce shader): level 0 is reset from it each frame
        self.empty = self.objs.buffer(np.tile(np.array([1e30, -1e30, 0.0, 0.0], np.float32), size * size).tobytes())
        self.texture.filter = (moderngl.NEAREST_MIPMAP_NEAREST, moderngl.NEAREST)
        self.texture.build_mipmaps()  # allocates every level; the reduce pass overwrites them
        # copied into the slots each frame on the GPU (Buffer.clear(chunk=...) writes 4 bytes at a time)
        self.empty_slots = self.objs.buffer(b"\xff" * (4 * 3 * INTERVALS * size * size))
        self.slots = self.objs.buffer(reserve=self.empty_slots.size)
        self.raster_fbo = self.objs.track(self.gl.ctx.empty_framebuffer((size, size)))
        self._size = (size, layers)

    def begin(self, size: int, layers: int):
        """Empty the slots for a ``size``-texel light map of ``layers`` layers and bind them, before the
        layered-RSM pass fills rows 0 and 1 (its ``solid_slots``); returns the slot buffer."""
        self._ensure(int(size), int(layers))
        self.gl.ctx.copy_buffer(self.slots, self.empty_slots)
        self.slots.bind_to_storage_buffer(SLOTS_BINDING)
        self._begun = (int(size), int(layers))
        return self.slots

    def run(self, resources, scene, lv, split, *, max_thickness: float, filter: str,
            intervals: int = INTERVALS) -> SolidMap:
        """Draw the last slot row of ``scene`` from the light camera ``lv`` (after :meth:`begin` and the
        layered-RSM pass on the same ``lv`` and ``split``), clip the intervals to the layers of ``split`` and
        build the pyramid.  ``intervals = 1`` keeps the first interval only: no draw (the second's slots stay
        empty, and the reduce skips empty slots)."""
        from ..config import MAX_LAYERS
        from renderers.gl.lights import set_light_uniforms, set_uniforms

        if intervals not in range(1, INTERVALS + 1):
            raise ValueError(f"SolidPass.run: intervals must be 1..{INTERVALS}, got {intervals}")
        ctx = self.gl.ctx
        size = int(lv.size)
        if self._begun != (size, split.count):
            raise RuntimeError("SolidPass.run: call begin(size, layers) and the layered-RSM pass with its "
                               "solid_slots first (they fill the first slot rows)")
        self._begun = None
        p = self.program
        set_rsm_light_uniforms(p, lv)
        set_light_uniforms(p, scene.light)
        set_uniforms(p, {"u_rsm_size": size})
        self.slots.bind_to_storage_buffer(SLOTS_BINDING)
        self.raster_fbo.use()
        ctx.enable_only(0)
        for _ in range(RSM_ROWS, 1 + intervals):  # rows the RSM pass's draws cannot fill (row 2 needs row 1)
            resources.draw(p, view="light")
            ctx.memory_barrier()
        r = self.reduce
        levels = size.bit_length()  # size = 2^(levels - 1)
        set_uniforms(r, {"u_rsm_size": size, "u_max_thickness": float(max_thickness), "u_filter": SOLID_FILTERS.index(filter)})
        if "u_layer_bounds" in r:
            r["u_layer_bounds"].write(split.uniform_array(MAX_LAYERS).tobytes())
        set_uniforms(r, {"u_layer_count": split.count})
        tex = self.texture
        for layer in range(split.count):  # level 0 starts empty: the reduce stores only texels holding matter
            tex.write(self.empty, viewport=(0, 0, layer, size, size, 1))
        for level in range(levels):
            n = max(size >> level, 1)
            if level > 0:
                tex.bind_to_image(0, read=True, write=False, level=level - 1)
            tex.bind_to_image(1, read=False, write=True, level=level)
            set_uniforms(r, {"u_level": level, "u_size": n})
            r.run((n + 7) // 8, (n + 7) // 8, 1 if level == 0 else split.count)  # level 0 loops over the layers
            ctx.memory_barrier()
        return SolidMap(tex, size, levels, split)

    def read_level(self, level: int):
        """Texels of mip ``level`` of the latest pyramid as a (K, n, n, 4) float32 array (tests, debug)."""
        import numpy as np

        from renderers.gl.lights import set_uniforms

        if self._reader is None:
            self._reader = self.objs.track(load_compute(self.gl.ctx, glsl("lrsm_solid_read.comp")))
        size, layers = self._size
        n = max(size >> level, 1)
        buf = self.objs.buffer(reserve=16 * n * n * layers)
        try:
            self.texture.use(location=0)
            set_uniforms(self._reader, {"u_solid_map": 0, "u_level": int(level)})
            buf.bind_to_storage_buffer(0)
            self._reader.run((n + 7) // 8, (n + 7) // 8, layers)
            self.gl.ctx.memory_barrier()
            return np.frombuffer(buf.read(), np.float32).reshape(layers, n, n, 4).copy()
        finally:
            self.objs.release(buf)
