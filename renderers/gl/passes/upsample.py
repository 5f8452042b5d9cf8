"""Joint bilateral upsample of a low-res indirect image to camera resolution (LRSM ``gather_scale``, VCT ``trace_scale`` > 1).

``upsample.frag``: each full-res pixel blends its 2x2 low-res samples with bilinear x
position x normal weights against the full-res G-buffer, falling back to the best-matching single
sample where none lies on its surface.
"""
from __future__ import annotations

import math

from pathlib import Path

from ..lights import set_uniforms
from ..objects import GLObjects
from .fullscreen import fullscreen_program
from .subsample import sample_offset
from .targets import TargetSet

_HERE = Path(__file__).resolve().parent

__all__ = ["UpsamplePass", "UPSAMPLE_POSITION_SIGMA", "UPSAMPLE_NORMAL_POWER", "UPSAMPLE_MIN_WEIGHT"]

#: Position tolerance in low-res pixel footprints (world size of one low-res pixel at the pixel's
#: distance).  Neighbouring samples on one surface are ~1 footprint apart (more on surfaces seen at a
#: grazing angle: 2 covers 60 deg of tilt); across a depth discontinuity they are many footprints apart.
UPSAMPLE_POSITION_SIGMA = 2.0
#: Exponent of the normal weight max(n_p . n_q, 0)^p (8, as the bilateral blur: a 30 deg crease weighs 0.3).
UPSAMPLE_NORMAL_POWER = 8.0
#: Total weight below which a pixel takes its best single sample instead of the blend (1e-3: the
#: blend of samples each weighing < 0.1 % would be noise-dominated extrapolation from other surfaces).
UPSAMPLE_MIN_WEIGHT = 1e-3


class UpsamplePass:
    """Full-screen pass into an RGBA32F target at the full G-buffer's size."""

    #: first texture unit of the two G-buffers (unit 0 holds the low-res indirect)
    GBUFFER_UNIT = 1

    def __init__(self, gl, objects: GLObjects):
        self.gl = gl
        self.objects = objects
        self.program, self.vao = fullscreen_program(gl, objects, _HERE / "upsample.frag")
        self._listing = None  # (program, vao) compiled with PIXEL_LIST, on first use
        self.targets = TargetSet(objects, [(4, "f4")], depth=False)

    def run(self, source, low_gbuffer, gbuffer, *, scale: int, camera, pixel_list=None, list_threshold: float = 0.0):
        """Upsample ``source`` (low-res indirect texture, the size of ``low_gbuffer``) to ``gbuffer``'s size.

        Parameters
        ----------
        source : moderngl.Texture
            RGBA32F low-res indirect (GL orientation).
        low_gbuffer, gbuffer : GBuffer
            The subsampled G-buffer the gather ran on and the full-res one.
        scale : int
            The gather scale (2 or 4); returns ``source`` unchanged for 1.
        camera : Camera
            Its position and horizontal field of view set the footprint (world units per pixel).
        pixel_list : PixelList, optional
            Reset and filled with the surface pixels whose total bilateral weight (in [0, 1]: the bilinear
            weights sum to 1, the surface weights are at most 1) is below ``list_threshold``.
        list_threshold : float
            See ``pixel_list``; with ``pixel_list`` None it is ignored.
        """
        import moderngl

        if scale <= 1:
            return source
        p, vao = self.program, self.vao
        if pixel_list is not None:
            if self._listing is None:
                self._listing = fullscreen_program(self.gl, self.objects, _HERE / "upsample.frag",
                                                   defines={"PIXEL_LIST": 1})
            p, vao = self._listing
            pixel_list.reset(gbuffer.width * gbuffer.height)
            pixel_list.bind()
            p["u_list_threshold"].value = float(list_threshold)
        unit = low_gbuffer.use(p, first_unit=self.GBUFFER_UNIT, prefix="u_lo_")
        gbuffer.use(p, first_unit=unit)
        source.use(location=0)
        p["u_source"].value = 0
        pixel_angle = 2.0 * math.tan(math.radians(camera.fov) / 2.0) / gbuffer.width
        set_uniforms(p, {"u_scale": int(scale), "u_offset": sample_offset(scale), "u_pixel_angle": pixel_angle,
                         "u_position_sigma": UPSAMPLE_POSITION_SIGMA, "u_normal_power": UPSAMPLE_NORMAL_POWER,
                         "u_min_weight": UPSAMPLE_MIN_WEIGHT,
                         "u_camera_position": tuple(float(c) for c in camera.position)})
        fbo = self.targets.ensure(gbuffer.width, gbuffer.height)
        fbo.use()
        self.gl.ctx.enable_only(moderngl.NOTHING)
        vao.render(moderngl.TRIANGLES, vertices=3)
        return self.targets.textures[0]
