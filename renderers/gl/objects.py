"""Ownership of GL objects: everything a renderer creates goes through one :class:`GLObjects`.

This makes "no GL objects leak" checkable (``live_count``) and ``close()``
trivially complete (``release_all``).
"""
from __future__ import annotations

__all__ = ["GLObjects"]


class GLObjects:
    """Creates and tracks moderngl objects for one owner (a renderer or a pass).

    Parameters
    ----------
    ctx : moderngl.Context
        Context to create objects in.

    Notes
    -----
    Each ``make_*`` method forwards to the moderngl constructor of the same
    name and remembers the object; :meth:`release` releases one,
    :meth:`release_all` all of them.
    """

    def __init__(self, ctx):
        self.ctx = ctx
        self._live: dict[int, object] = {}

    def track(self, obj):
        """Take ownership of an already created moderngl object and return it."""
        self._live[id(obj)] = obj
        return obj

    def texture(self, *args, **kwargs):
        return self.track(self.ctx.texture(*args, **kwargs))

    def depth_texture(self, *args, **kwargs):
        return self.track(self.ctx.depth_texture(*args, **kwargs))

    def texture_array(self, *args, **kwargs):
        return self.track(self.ctx.texture_array(*args, **kwargs))

    def texture3d(self, *args, **kwargs):
        return self.track(self.ctx.texture3d(*args, **kwargs))

    def buffer(self, *args, **kwargs):
        return self.track(self.ctx.buffer(*args, **kwargs))

    def framebuffer(self, *args, **kwargs):
        return self.track(self.ctx.framebuffer(*args, **kwargs))

    def vertex_array(self, *args, **kwargs):
        return self.track(self.ctx.vertex_array(*args, **kwargs))

    def sampler(self, *args, **kwargs):
        return self.track(self.ctx.sampler(*args, **kwargs))

    def release(self, obj) -> None:
        """Release one tracked object (no-op for ``None`` or untracked objects)."""
        if obj is not None and self._live.pop(id(obj), None) is not None:
            obj.release()

    def release_all(self) -> None:
        """Release every tracked object (newest first).  Idempotent."""
        for obj in reversed(list(self._live.values())):
            obj.release()
        self._live.clear()

    def live_count(self) -> int:
        """Number of GL objects currently owned."""
        return len(self._live)

    def gpu_bytes(self) -> int:
        """Approximate bytes held by owned textures and buffers."""
        total = 0
        for o in self._live.values():
            if hasattr(o, "size") and isinstance(getattr(o, "size"), int):  # Buffer
                total += o.size
            elif hasattr(o, "components") and hasattr(o, "width"):
                depth = getattr(o, "layers", None) or getattr(o, "depth", None) or 1
                if isinstance(depth, tuple):
                    depth = 1
                bpc = _DTYPE_BYTES.get(getattr(o, "dtype", "f1"), 4)
                comps = 1 if getattr(o, "depth", None) is True else o.components
                total += int(o.width * o.height * depth * comps * bpc * (4 / 3 if _has_mips(o) else 1))
        return total


_DTYPE_BYTES = {"f1": 1, "u1": 1, "i1": 1, "f2": 2, "u2": 2, "i2": 2, "f4": 4, "u4": 4, "i4": 4}


def _has_mips(tex) -> bool:
    try:
        import moderngl

        return tex.filter[0] in (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR_MIPMAP_NEAREST,
                                 moderngl.NEAREST_MIPMAP_LINEAR, moderngl.NEAREST_MIPMAP_NEAREST)
    except Exception:
        return False
