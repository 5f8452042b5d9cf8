"""Direct-lighting pass: full-screen evaluation of the one light over a G-buffer."""
from __future__ import annotations

from pathlib import Path

from .fullscreen import fullscreen_program
from ..counters import FetchClass, counted
from ..lights import set_light_uniforms
from ..objects import GLObjects
from .targets import TargetSet

__all__ = ["DirectPass", "DIRECT_CLASSES"]

#: Lookups the counted direct pass reports besides the G-buffer: shadow-map taps (R32F, NEAREST).
DIRECT_CLASSES = (FetchClass("shadow_map", 3, 4, 1),)

_HERE = Path(__file__).resolve().parent


class DirectPass:
    """``L_direct = bsdf_eval * incident * visibility`` per G-buffer pixel (RGBA32F output)."""

    def __init__(self, gl, objects: GLObjects):
        self.gl = gl
        self.objs = objects
        self.program, self.vao = fullscreen_program(gl, objects, _HERE / "direct.frag")
        self._plain = (self.program, self.vao)
        self.targets = TargetSet(objects, [(4, "f4")], depth=False)

    def run(self, gbuffer, shadow, scene, camera, *, shadow_mode: str, depth_bias: float, normal_bias: float,
            slope_bias: float, pcf_radius: float, counters=None):
        """Evaluate direct light; returns the RGBA32F texture (GL orientation) at the G-buffer size.

        ``counters`` (a :class:`~renderers.gl.counters.WorkCounters`) runs the counted variant and
        collects its counts as pass ``direct``."""
        import moderngl

        self.program, self.vao = self._plain if counters is None else counters.program(
            "direct", lambda objs: fullscreen_program(self.gl, objs, _HERE / "direct.frag",
                                                 defines={"COUNTERS": 1}))

        ctx = self.gl.ctx
        fbo = self.targets.ensure(gbuffer.width, gbuffer.height)
        fbo.use()
        ctx.enable_only(moderngl.NOTHING)
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        unit = gbuffer.use(self.program, first_unit=0)
        shadow.set_uniforms(self.program, unit=unit, depth_bias=depth_bias, normal_bias=normal_bias,
                            slope_bias=slope_bias, pcf=(shadow_mode == "pcf"), pcf_radius=pcf_radius)
        set_light_uniforms(self.program, scene.light)
        self.program["u_camera_position"].value = tuple(float(c) for c in camera.position)
        with counted(counters, "direct", DIRECT_CLASSES):
            self.vao.render(moderngl.TRIANGLES, vertices=3)
        return self.targets.textures[0]
