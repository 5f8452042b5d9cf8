"""Box downsampling by an integer factor (supersampling resolve, matching Mitsuba's box pixel filter)."""
from __future__ import annotations

from pathlib import Path

from .fullscreen import fullscreen_program
from ..objects import GLObjects
from .targets import TargetSet

__all__ = ["DownsamplePass"]

_HERE = Path(__file__).resolve().parent


class DownsamplePass:
    """Averages ``factor x factor`` blocks of an RGBA float texture."""

    def __init__(self, gl, objects: GLObjects):
        self.gl = gl
        self.objs = objects
        self.program, self.vao = fullscreen_program(gl, objects, _HERE / "downsample.frag")
        self.targets = TargetSet(objects, [(4, "f4")], depth=False)

    def run(self, source, factor: int, *, targets: TargetSet | None = None):
        """Return an RGBA32F texture of ``source.size / factor`` (source size must be divisible)."""
        import moderngl

        w, h = source.size
        if w % factor or h % factor:
            raise ValueError(f"downsample: size {w}x{h} not divisible by {factor}")
        ts = targets or self.targets
        fbo = ts.ensure(w // factor, h // factor)
        fbo.use()
        self.gl.ctx.enable_only(moderngl.NOTHING)
        source.use(location=0)
        self.program["u_source"].value = 0
        self.program["u_factor"].value = int(factor)
        self.vao.render(moderngl.TRIANGLES, vertices=3)
        return ts.textures[0]

    def new_targets(self) -> TargetSet:
        return TargetSet(self.objs, [(4, "f4")], depth=False)
