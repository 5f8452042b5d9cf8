"""Ownership of GL objects: everything a renderer creates goes through one :class:`GLObjects`.

This makes "no GL objects leak" checkable (``live_count``) and ``close()``
trivially complete (``release_all``).
"""
from __future__ import annotations

__all__ = ["GLObjects", "nbytes"]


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
        """Approximate bytes held by owned textures and buffers (mip chains included when mipmapped)."""
        return int(sum(nbytes(o) for o in self._live.values()))


#: Bytes per component of moderngl dtypes.
_DTYPE_BYTES = {"f1": 1, "u1": 1, "i1": 1, "f2": 2, "u2": 2, "i2": 2, "f4": 4, "u4": 4, "i4": 4}
#: Storage factor of a full mip chain: 2D / arrays 4/3, 3D 8/7.
_MIP_FACTOR_2D, _MIP_FACTOR_3D = 4.0 / 3.0, 8.0 / 7.0


def nbytes(obj) -> int:
    """Approximate GPU bytes of one moderngl buffer or texture (0 for programs, VAOs, framebuffers)."""
    import moderngl

    if isinstance(obj, moderngl.Buffer):
        return int(obj.size)
    if not isinstance(obj, (moderngl.Texture, moderngl.TextureArray, moderngl.Texture3D)):
        return 0
    n = obj.width * obj.height * obj.components * _DTYPE_BYTES.get(obj.dtype, 4)
    three_d = isinstance(obj, moderngl.Texture3D)
    if isinstance(obj, moderngl.TextureArray):
        n *= obj.layers
    elif three_d:
        n *= obj.depth
    mip_filters = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR_MIPMAP_NEAREST,
                   moderngl.NEAREST_MIPMAP_LINEAR, moderngl.NEAREST_MIPMAP_NEAREST)
    try:
        if obj.filter[0] in mip_filters:
            n *= _MIP_FACTOR_3D if three_d else _MIP_FACTOR_2D
    except Exception:  # depth textures have no filter on some drivers
        pass
    return int(n)
