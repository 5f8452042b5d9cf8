"""``RSMRenderer``: the shared GL frame + a plain RSM gather (no visibility) as the indirect term."""
from __future__ import annotations

from typing import ClassVar

import numpy as np

from renderers.gl.base import FrameInputs, GLRenderer
from renderers.gl.lights import light_view

from .config import RSMConfig
from .passes import RSMGatherPass, RSMMapPass
from .pattern import sample_pattern

__all__ = ["RSMRenderer"]


class RSMRenderer(GLRenderer):
    """Dachsbacher & Stamminger (2005) reflective shadow maps.

    Passes (``Frame.timings_ms``): ``rsm.map`` (flux / normal / position from the light) and
    ``rsm.gather`` (S VPLs per pixel around the pixel's projection into the map).
    The RSM holds the *diffuse* reflected flux only; glossy lobes receive and send no RSM light.

    Parameters
    ----------
    gl_context : GLContext
    """

    name: ClassVar[str] = "rsm"
    Config: ClassVar[type] = RSMConfig

    def __init__(self, gl_context):
        super().__init__(gl_context)
        self.map_pass = RSMMapPass(gl_context, objects=self.objects)
        self.gather_pass = RSMGatherPass(gl_context, objects=self.objects)
        self._last_stats: dict = {}

    def _indirect(self, inputs: FrameInputs):
        cfg: RSMConfig = inputs.config
        scene = inputs.scene
        lv = light_view(scene, size=cfg.rsm_size)
        with inputs.timer("rsm.map"):
            maps = self.map_pass.run(inputs.resources, scene, lv)
        pattern = sample_pattern(samples=cfg.samples, radius=cfg.radius, rsm_size=cfg.rsm_size,
                                 seed=cfg.seed, weighting=cfg.weighting)
        lo, hi = scene.bounds()
        min_dist = cfg.min_distance * float(np.linalg.norm(hi - lo))
        with inputs.timer("rsm.gather"):
            out = self.gather_pass.run(inputs.gbuffer, maps, pattern, min_dist2=min_dist * min_dist)
        self._last_stats = {"rsm_bytes": 3 * 16 * cfg.rsm_size ** 2 + 4 * cfg.rsm_size ** 2,
                            "rsm_density_texels": pattern.density}
        return out

    def _stats(self, inputs: FrameInputs) -> dict:
        return dict(self._last_stats)
