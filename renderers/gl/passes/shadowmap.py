"""Light-view shadow map: perspective (spot, fov = 2 x cutoff) or orthographic fitted to the scene
bounds (directional); stores linear light depth in world units (R32F), alpha-tested."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..lights import LightView, light_view, mat_bytes, set_uniforms
from ..objects import GLObjects
from ..shaders import load_program
from .targets import TargetSet

__all__ = ["ShadowMap", "ShadowMapPass", "EMPTY_DEPTH"]

_HERE = Path(__file__).resolve().parent
#: Depth written where no geometry is seen from the light (anything is lit there).
EMPTY_DEPTH = 3.0e38


@dataclass
class ShadowMap:
    """A rendered shadow map and the light camera it was rendered with.

    Attributes
    ----------
    texture : moderngl.Texture
        R32F linear light depth (see ``glsl/shadow.glsl``), NEAREST filtered.
    depth : moderngl.Texture
        The depth attachment used while rendering.
    light : LightView
        Light view/projection matrices, clip planes, texel size.
    """

    texture: object
    depth: object
    light: LightView

    @property
    def view(self) -> np.ndarray:
        return self.light.view

    @property
    def proj(self) -> np.ndarray:
        return self.light.proj

    def set_uniforms(self, program, *, unit: int, depth_bias: float, normal_bias: float, slope_bias: float = 0.0,
                     pcf: bool = False, pcf_radius: float = 1.0) -> None:
        """Bind the map to texture ``unit`` and set the ``u_shadow_*`` uniforms of ``glsl/shadow.glsl``."""
        if "u_shadow_map" in program:
            self.texture.use(location=unit)
            program["u_shadow_map"].value = unit
        for k, m in (("u_light_view", self.light.view), ("u_light_proj", self.light.proj)):
            if k in program:
                program[k].write(mat_bytes(m))
        set_uniforms(program, {
            "u_shadow_ortho": int(self.light.ortho),
            "u_shadow_texel_scale": float(self.light.texel_scale),
            "u_shadow_depth_bias": float(depth_bias),
            "u_shadow_normal_bias": float(normal_bias),
            "u_shadow_slope_bias": float(slope_bias),
            "u_shadow_near": float(self.light.near),
            "u_shadow_pcf": int(bool(pcf)),
            "u_shadow_pcf_radius": float(pcf_radius),
        })


class ShadowMapPass:
    """Renders the scene's depth from its light."""

    def __init__(self, gl, objects: GLObjects):
        self.gl = gl
        self.program = objects.track(load_program(gl.ctx, vertex=_HERE / "shadow.vert", fragment=_HERE / "shadow.frag"))
        self.targets = TargetSet(objects, [(1, "f4")], depth=True)

    def run(self, resources, scene, *, size: int, receivers: np.ndarray | None = None) -> ShadowMap:
        """Render a ``size x size`` map of ``scene``'s light (``receivers``: see :func:`lights.light_view`)."""
        import moderngl

        ctx = self.gl.ctx
        lv = light_view(scene, size=size, receivers=receivers)
        fbo = self.targets.ensure(size, size)
        fbo.use()
        ctx.enable_only(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        fbo.clear(EMPTY_DEPTH, EMPTY_DEPTH, EMPTY_DEPTH, EMPTY_DEPTH, depth=1.0)
        self.program["u_light_view"].write(mat_bytes(lv.view))
        self.program["u_light_proj"].write(mat_bytes(lv.proj))
        set_uniforms(self.program, {"u_shadow_ortho": int(lv.ortho), "u_shadow_near": float(lv.near)})
        resources.draw(self.program, view="light")
        return ShadowMap(self.targets.textures[0], self.targets.depth_texture, lv)
