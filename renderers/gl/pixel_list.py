"""A pixel list built on the GPU, consumed by an indirect compute dispatch (``glsl/pixel_list.glsl``).

A pass appends pixels from its shader (``pixelListAppend``); a compute pass then runs one invocation per
listed pixel with ``ComputeShader.run_indirect`` on the same buffer, whose first three words are the
dispatch's group counts.  No read-back sits between the two passes, so on a GPU the list costs no
synchronisation; :meth:`PixelList.count` reads the count back for statistics and tests only.
"""
from __future__ import annotations

import numpy as np

__all__ = ["PixelList", "PIXEL_LIST_BINDING", "PIXEL_LIST_GROUP"]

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
