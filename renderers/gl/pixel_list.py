"""A pixel list built on the GPU, consumed by an indirect compute dispatch (``glsl/pixel_list.glsl``).

A pass appends pixels from its shader (``pixelListAppend``); a compute pass then runs one invocation per
listed pixel with ``ComputeShader.run_indirect`` on the same buffer, whose first three words are the
dispatch's group counts.  No read-back sits between the two passes, so on a GPU the list costs no
synchronisation; :meth:`PixelList.count` reads the count back for statistics and tests only.
"""
from __future__ import annotations

import numpy as np

__all__ = ["PixelList", "ListedPixelPass", "PIXEL_LIST_BINDING", "PIXEL_LIST_GROUP"]

#: SSBO binding point of the list (``glsl/pixel_list.glsl``).
PIXEL_LIST_BINDING = 5
#: Invocations per work group of a consumer (``local_size_x``), one group counted per this many appends.
PIXEL_LIST_GROUP = 64
_HEADER_WORDS = 4  # groups x, y, z, count


class PixelList:
    """An SSBO holding up to ``capacity`` pixels (4 bytes each, plus a 16-byte header).

    Parameters
    ----------
    objects : renderers.gl.objects.GLObjects
        Owner of the buffer (released with it).
    """

    def __init__(self, objects):
        self.objects = objects
        self.buffer = None
        self.capacity = 0

    def reset(self, capacity: int) -> None:
        """Empty the list and make room for ``capacity`` pixels (the buffer grows, never shrinks)."""
        capacity = max(1, int(capacity))
        if self.buffer is None or capacity > self.capacity:
            if self.buffer is not None:
                self.objects.release(self.buffer)
            self.buffer = self.objects.buffer(reserve=4 * (_HEADER_WORDS + capacity))
            self.capacity = capacity
        self.buffer.write(np.array([0, 1, 1, 0], dtype=np.uint32).tobytes())

    def bind(self) -> None:
        """Bind the buffer to ``PIXEL_LIST_BINDING`` (for the appending pass and the consumer)."""
        self.buffer.bind_to_storage_buffer(PIXEL_LIST_BINDING)

    def count(self) -> int:
        """Pixels appended since the last :meth:`reset` (a read-back: statistics and tests)."""
        return int(np.frombuffer(self.buffer.read(size=16), dtype=np.uint32)[3])

    def pixels(self) -> np.ndarray:
        """The listed pixels as an ``(n, 2)`` int array of GL ``(x, y)`` (a read-back: tests)."""
        n = min(self.count(), self.capacity)
        raw = np.frombuffer(self.buffer.read(size=4 * n, offset=16), dtype=np.uint32)
        return np.stack([raw & 0xFFFF, raw >> 16], axis=1).astype(np.int64)


class ListedPixelPass:
    """A compute pass that runs once per listed pixel and overwrites it in a target image: the shared half
    of LRSM's edge re-gather and VCT's edge re-trace (one list, one program per folded-constant set).

    Parameters
    ----------
    gl : GLContext
    objects : renderers.gl.objects.GLObjects
        Owner of the list's buffer and the programs.
    shader : path
        The compute shader (``local_size_x = PIXEL_LIST_GROUP``, the list at ``PIXEL_LIST_BINDING``, the
        target as ``image2D`` at image unit 0).
    name : str
        The pass's name in the work counters and ``Frame.timings_ms``.
    classes : tuple of FetchClass
        The lookup classes its counted variant reports (renderers/gl/counters.py).
    """

    def __init__(self, gl, objects, shader, *, name: str, classes=()):
        from .shaders import load_compute
        from .variants import ProgramVariants

        self.gl = gl
        self.name = name
        self.classes = tuple(classes)
        self.pixel_list = PixelList(objects)
        self.variants = ProgramVariants(objects, lambda objs, consts, defines: (objs.track(load_compute(
            gl.ctx, shader, defines=defines, constants=consts)),), name=name)

    def run(self, target, constants: dict, bind, *, counters=None, classes=None):
        """Overwrite the listed pixels of ``target`` (an RGBA32F texture the list's size); returns ``target``.
        ``bind(program)`` binds the pass's own inputs; ``classes`` replaces the constructor's lookup classes."""
        from .counters import counted

        (program,) = self.variants.get(constants, counters=counters)
        bind(program)
        self.pixel_list.bind()
        target.bind_to_image(0, read=False, write=True)
        ctx = self.gl.ctx
        ctx.memory_barrier()  # the upsample's appends and image writes are visible to the dispatch
        with counted(counters, self.name, self.classes if classes is None else classes):
            program.run_indirect(self.pixel_list.buffer)
        ctx.memory_barrier()  # later passes sample the overwritten pixels
        return target
