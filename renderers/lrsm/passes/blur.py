"""Separable (Gaussian or bilateral) blur of the indirect image: a guide pass (normal + camera distance per
pixel, ``glsl/lrsm_blur_guide.frag``) and two full-screen axis passes that read it, one texel per tap."""
from __future__ import annotations

from renderers.gl.counters import FetchClass, counted
from renderers.gl.passes.fullscreen import fullscreen_program
from renderers.gl.lights import set_uniforms
from renderers.gl.objects import GLObjects
from renderers.gl.passes.targets import TargetSet

from .common import glsl

__all__ = ["BlurPass", "BLUR_MODES", "BILATERAL_DEPTH_SIGMA", "BILATERAL_NORMAL_POWER", "BLUR_CLASSES"]

#: Lookups the counted blur reports besides the G-buffer (the guide pass reads position and normal): the
#: indirect image and the guide (both RGBA32F, texelFetch).
BLUR_CLASSES = (FetchClass("indirect", 3, 16, 1), FetchClass("guide", 4, 16, 1))

#: ``blur_mode`` knob values in the order of ``u_mode`` in lrsm_blur.frag.
BLUR_MODES = ("gaussian", "bilateral")
#: Bilateral depth tolerance, relative to the centre pixel's camera distance (2 %: neighbours on one
#: surface differ by far less at blur radii of a few pixels; across silhouettes by far more).
BILATERAL_DEPTH_SIGMA = 0.02
#: Exponent of the bilateral normal weight max(n . n_i, 0)^p (8: a 30 deg crease weighs 0.3).
BILATERAL_NORMAL_POWER = 8.0


class BlurPass:
    """The guide, then a horizontal and a vertical pass into two ping-pong RGBA32F targets."""

    def __init__(self, gl, objects: GLObjects):
        self.gl = gl
        self.program, self.vao = fullscreen_program(gl, objects, glsl("lrsm_blur.frag"))
        self.guide_program, self.guide_vao = fullscreen_program(gl, objects, glsl("lrsm_blur_guide.frag"))
        self._plain = (self.program, self.vao, self.guide_program, self.guide_vao)
        self.targets = [TargetSet(objects, [(4, "f4")], depth=False) for _ in range(2)]
        self.guide = TargetSet(objects, [(4, "f4")], depth=False)

    def run(self, source, gbuffer, *, radius: int, mode: str, camera_position, counters=None, tile: int = 0,
            pass_name: str = "lrsm.blur"):
        """Blur ``source`` (W, H) texture; returns the blurred texture (``source`` itself when radius = 0).

        ``tile`` k > 1: interleaved sampling's tile filter instead of the Gaussian (radius k // 2, every phase
        of a k x k tile weighted alike; ``radius`` is ignored).  ``counters`` (WorkCounters): run the counted
        variant, both axes collected as pass ``pass_name``."""
        import moderngl

        if tile > 1:
            radius = tile // 2
        if radius <= 0:
            return source
        if counters is None:
            self.program, self.vao, self.guide_program, self.guide_vao = self._plain
        else:
            self.program, self.vao = counters.program(
                pass_name, lambda objs: fullscreen_program(self.gl, objs, glsl("lrsm_blur.frag"),
                                                           defines={"COUNTERS": 1}))
            self.guide_program, self.guide_vao = counters.program(
                pass_name + "_guide", lambda objs: fullscreen_program(self.gl, objs, glsl("lrsm_blur_guide.frag"),
                                                                      defines={"COUNTERS": 1}))
        ctx = self.gl.ctx
        with counted(counters, pass_name, BLUR_CLASSES):
            gp = self.guide_program
            gbuffer.use(gp, first_unit=1)
            set_uniforms(gp, {"u_camera_position": tuple(float(c) for c in camera_position)})
            self.guide.ensure(gbuffer.width, gbuffer.height).use()
            ctx.enable_only(0)
            self.guide_vao.render(moderngl.TRIANGLES, vertices=3)
            p = self.program
            set_uniforms(p, {"u_radius": int(radius), "u_mode": BLUR_MODES.index(mode), "u_tile": int(tile),
                             "u_depth_sigma": BILATERAL_DEPTH_SIGMA, "u_normal_power": BILATERAL_NORMAL_POWER})
            self.guide.textures[0].use(location=1)
            p["u_guide"].value = 1
            src = source
            for i, direction in enumerate(((1, 0), (0, 1))):
                fbo = self.targets[i].ensure(gbuffer.width, gbuffer.height)
                src.use(location=0)
                p["u_source"].value = 0
                p["u_direction"].value = direction
                fbo.use()
                ctx.enable_only(0)
                self.vao.render(moderngl.TRIANGLES, vertices=3)
                src = self.targets[i].textures[0]
        return src
