"""Camera G-buffer pass: world position, shading + geometric normal, albedo, glossy parameters, depth."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..lights import mat_bytes
from ..objects import GLObjects
from ..shaders import load_program
from .targets import TargetSet

__all__ = ["GBuffer", "GBufferPass", "camera_clip_planes"]

_HERE = Path(__file__).resolve().parent
#: Camera near plane as a fraction of the far plane (far = farthest scene-bounds corner).
NEAR_FRACTION = 1e-4
#: Relative margin added to the far plane so the farthest geometry is not clipped.
FAR_MARGIN = 1e-2


def camera_clip_planes(camera, bounds) -> tuple[float, float]:
    """Near/far planes enclosing the scene bounds seen from ``camera`` (world units)."""
    lo, hi = bounds
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    far = float(np.linalg.norm(corners - np.asarray(camera.position), axis=1).max()) * (1.0 + FAR_MARGIN)
    far = max(far, 1e-6)
    return NEAR_FRACTION * far, far


@dataclass
class GBuffer:
    """G-buffer textures of one camera view (GL orientation: texel row 0 = bottom of the image).

    Attributes
    ----------
    position : moderngl.Texture
        RGBA32F world position, ``w`` = 1 where a surface is visible, 0 for background.
    normal : moderngl.Texture
        RGBA32F unit shading normal, ``w`` = material id.
    albedo : moderngl.Texture
        RGBA32F linear albedo, ``w`` = glossy weight.
    geometry : moderngl.Texture
        RGBA32F unit geometric normal, ``w`` = glossy alpha (GGX).
    depth : moderngl.Texture
        Depth texture (window depth in [0, 1]).
    width, height : int
        Size in pixels.
    view, proj : ndarray (4, 4)
        Camera matrices used (OpenGL conventions).
    near, far : float
        Clip planes, world units.
    """

    position: object
    normal: object
    albedo: object
    geometry: object
    depth: object
    width: int
    height: int
    view: np.ndarray
    proj: np.ndarray
    near: float
    far: float

    @property
    def textures(self) -> dict:
        return {"position": self.position, "normal": self.normal, "albedo": self.albedo, "geometry": self.geometry}

    def read(self, name: str) -> np.ndarray:
        """Read attachment ``name`` as float32 (H, W, 4), row 0 = TOP."""
        t = self.textures[name]
        w, h = t.size
        a = np.frombuffer(t.read(), dtype=np.float32).reshape(h, w, 4)
        return np.ascontiguousarray(a[::-1])

    def use(self, program, *, first_unit: int, prefix: str = "u_g_") -> int:
        """Bind the four attachments to units ``first_unit..+3`` as ``{prefix}position`` etc.;
        returns the next free unit."""
        unit = first_unit
        for name, tex in self.textures.items():
            key = prefix + name
            if key in program:
                tex.use(location=unit)
                program[key].value = unit
            unit += 1
        return unit


class GBufferPass:
    """Rasterises the scene from the camera into a :class:`GBuffer` (alpha-tested, no culling)."""

    def __init__(self, gl, objects: GLObjects):
        self.gl = gl
        self.objs = objects
        self.program = objects.track(load_program(gl.ctx, vertex=_HERE / "gbuffer.vert", fragment=_HERE / "gbuffer.frag"))
        self.targets = TargetSet(objects, [(4, "f4")] * 4, depth=True)

    def run(self, resources, camera, *, width: int, height: int, targets: TargetSet | None = None) -> GBuffer:
        """Render the G-buffer of ``camera`` at ``width x height`` (pixels).

        ``targets`` lets a caller keep a second G-buffer (other size) alive alongside this one.
        """
        import moderngl

        ctx = self.gl.ctx
        ts = targets or self.targets
        fbo = ts.ensure(width, height)
        near, far = camera_clip_planes(camera, resources.bounds)
        view = camera.view_matrix()
        proj = camera.projection_matrix(near, far)
        fbo.use()
        ctx.enable_only(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        self.program["u_view_proj"].write(mat_bytes(proj @ view))
        resources.draw(self.program)
        t = ts.textures
        return GBuffer(t[0], t[1], t[2], t[3], ts.depth_texture, width, height, view, proj, near, far)

    def new_targets(self) -> TargetSet:
        """A separate target set (e.g. for a second G-buffer at another resolution)."""
        return TargetSet(self.objs, [(4, "f4")] * 4, depth=True)
