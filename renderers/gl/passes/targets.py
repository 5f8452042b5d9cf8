"""Size-keyed render-target cache shared by the passes (reallocated only when the size changes)."""
from __future__ import annotations

import numpy as np

from ..objects import GLObjects

__all__ = ["TargetSet", "read_rgb"]


class TargetSet:
    """Colour textures + optional depth texture + framebuffer of one size.

    Parameters
    ----------
    objects : GLObjects
        Owner of the created textures and framebuffer.
    colors : sequence of (components, dtype)
        One entry per colour attachment, e.g. ``[(4, 'f4'), (1, 'f4')]``.
    depth : bool
        Attach a depth texture.
    """

    def __init__(self, objects: GLObjects, colors, *, depth: bool):
        self.objs = objects
        self.spec = tuple(colors)
        self.depth = depth
        self.size: tuple[int, int] | None = None
        self.textures: list = []
        self.depth_texture = None
        self.fbo = None

    def ensure(self, width: int, height: int):
        """Allocate (or keep) targets of ``width x height``; returns the framebuffer."""
        import moderngl

        if self.size == (width, height):
            return self.fbo
        self.release()
        for comps, dtype in self.spec:
            t = self.objs.texture((width, height), comps, dtype=dtype)
            t.filter = (moderngl.NEAREST, moderngl.NEAREST)
            t.repeat_x = t.repeat_y = False
            self.textures.append(t)
        if self.depth:
            self.depth_texture = self.objs.depth_texture((width, height))
        self.fbo = self.objs.framebuffer(self.textures, self.depth_texture)
        self.size = (width, height)
        return self.fbo

    def release(self):
        self.objs.release(self.fbo)
        for t in self.textures:
            self.objs.release(t)
        self.objs.release(self.depth_texture)
        self.textures, self.depth_texture, self.fbo, self.size = [], None, None, None


def read_rgb(texture) -> np.ndarray:
    """Read a float colour texture back as float32 (H, W, 3) with row 0 = TOP (image convention)."""
    w, h = texture.size
    comps = texture.components
    a = np.frombuffer(texture.read(), dtype=np.float32).reshape(h, w, comps)
    if comps == 1:
        a = np.repeat(a, 3, axis=2)
    return np.ascontiguousarray(a[::-1, :, :3])
