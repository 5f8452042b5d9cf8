"""Render the reflective shadow map: flux, normal and world position of every texel seen by the light.

Also used by :mod:`renderers.vct` to inject the light-lit flux into its voxel grid.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from renderers.gl.lights import LightView, mat_bytes, set_light_uniforms, set_uniforms
from renderers.gl.shaders import load_program

__all__ = ["RSMMapPass", "RSMMaps", "GLSL_DIR"]

#: GLSL of the RSM package.
GLSL_DIR = Path(__file__).resolve().parent.parent / "glsl"


@dataclass
class RSMMaps:
    """The three RSM render targets (float32 RGBA, ``size`` x ``size``) and the light camera that made them.

    ``flux.rgb`` [W] per texel, ``normal.xyz`` unit, ``position.xyz`` world; ``w = 1`` on geometry.
    """

    flux: object
    normal: object
    position: object
    light_view: LightView

    @property
    def size(self) -> int:
        return self.light_view.size


class RSMMapPass:
    """Owns the RSM program and targets; :meth:`run` re-renders the map for one frame.

    Parameters
    ----------
    gl : GLContext
    objects : GLObjects
        Owner of the pass's GL objects (the renderer's).
    """

    def __init__(self, gl, *, objects):
        self.gl = gl
        self.objs = objects
        self.program = objects.track(load_program(gl.ctx, vertex=GLSL_DIR / "rsm_map.vert",
                                                  fragment=GLSL_DIR / "rsm_map.frag"))
        self._size = 0
        self._targets = None

    def _ensure(self, size: int):
        import moderngl

        if self._size == size:
            return
        if self._targets is not None:
            for o in self._targets:
                self.objs.release(o)
        flux = self.objs.texture((size, size), 4, dtype="f4")
        normal = self.objs.texture((size, size), 4, dtype="f4")
        pos = self.objs.texture((size, size), 4, dtype="f4")
        for t in (flux, normal, pos):
            t.filter = (moderngl.NEAREST, moderngl.NEAREST)
            t.repeat_x = t.repeat_y = False
        depth = self.objs.depth_texture((size, size))
        fbo = self.objs.framebuffer(color_attachments=[flux, normal, pos], depth_attachment=depth)
        self._targets = (flux, normal, pos, depth, fbo)
        self._size = size

    def run(self, resources, scene, light_view: LightView) -> RSMMaps:
        """Render the map of ``scene`` (uploaded in ``resources``) from ``light_view``."""
        import moderngl

        ctx = self.gl.ctx
        self._ensure(light_view.size)
        flux, normal, pos, _depth, fbo = self._targets
        fbo.use()
        fbo.viewport = (0, 0, light_view.size, light_view.size)
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        p = self.program
        set_light_uniforms(p, scene.light)
        set_uniforms(p, {"u_rsm_texel_scale": float(light_view.texel_scale), "u_rsm_ortho": int(light_view.ortho)})
        p["u_rsm_view_proj"].write(mat_bytes(light_view.view_proj))
        if "u_rsm_view" in p:
            p["u_rsm_view"].write(mat_bytes(light_view.view))
        resources.draw(p, view="light")
        ctx.disable(moderngl.DEPTH_TEST)
        return RSMMaps(flux, normal, pos, light_view)

    def release(self) -> None:
        """Release the program's vertex arrays (the objects themselves belong to ``objects``)."""
