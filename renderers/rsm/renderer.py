"""``RSMRenderer``: the shared GL frame + a plain RSM gather (no visibility) as the indirect term."""
from __future__ import annotations

from typing import ClassVar

import numpy as np

from renderers.gl.base import FrameInputs, GLRenderer
from renderers.gl.passes.targets import TargetSet
from renderers.gl.lights import light_view

from .config import RSMConfig
from .passes import RSMGatherPass, RSMInterpolatePass, RSMMapPass
from .pattern import sample_pattern, whole_map_pattern

__all__ = ["RSMRenderer"]


class RSMRenderer(GLRenderer):
    """Dachsbacher & Stamminger (2005) reflective shadow maps.

    Passes (``Frame.timings_ms``): ``rsm.map`` (flux / normal / position from the light) and
    ``rsm.gather`` (S VPLs per pixel around the pixel's projection into the map); with
    ``interpolate``: ``rsm.gather_low`` (low-resolution G-buffer + gather) and ``rsm.interpolate``,
    and ``rsm.gather`` then only gathers the pixels that could not be interpolated.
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
        self.interpolate_pass = RSMInterpolatePass(gl_context, objects=self.objects)
        self._low_gbuffer_targets = self.gbuffer_pass.new_targets()
        self._low_gather_targets = TargetSet(self.objects, [(4, "f4")], depth=False)
        self._last_stats: dict = {}

    def _indirect(self, inputs: FrameInputs):
        cfg: RSMConfig = inputs.config
        scene = inputs.scene
        lv = light_view(scene, size=cfg.rsm_size)
        with inputs.timer("rsm.map"):
            maps = self.map_pass.run(inputs.resources, scene, lv)
        whole = cfg.sampling != "disc"
        if cfg.sampling == "disc":
            pattern = sample_pattern(samples=cfg.samples, radius=cfg.radius, rsm_size=cfg.rsm_size,
                                     seed=cfg.seed, weighting=cfg.weighting)
        else:
            flux = None
            if cfg.sampling == "flux":
                with inputs.timer("rsm.importance"):
                    w, h = maps.flux.size
                    flux = np.frombuffer(maps.flux.read(), dtype=np.float32).reshape(h, w, 4)
            pattern = whole_map_pattern(samples=cfg.samples, rsm_size=cfg.rsm_size, seed=cfg.seed, flux=flux)
        lo, hi = scene.bounds()
        diag = float(np.linalg.norm(hi - lo))
        min_dist2 = (cfg.min_distance * diag) ** 2
        self._last_stats = {"rsm_bytes": 3 * 16 * cfg.rsm_size ** 2 + 4 * cfg.rsm_size ** 2,
                            "rsm_density_texels": pattern.density}
        interpolated = None
        if cfg.interpolate:
            cam = inputs.camera
            low_cam = cam.with_size(max(1, cam.width // cfg.interp_factor), max(1, cam.height // cfg.interp_factor))
            with inputs.timer("rsm.gather_low"):
                low_g = self.gbuffer_pass.run(inputs.resources, low_cam, width=low_cam.width,
                                              height=low_cam.height, targets=self._low_gbuffer_targets)
                low = self.gather_pass.run(low_g, maps, pattern, min_dist2=min_dist2,
                                           targets=self._low_gather_targets, whole_map=whole,
                                           counters=inputs.counters, pass_name="rsm.gather_low")
            with inputs.timer("rsm.interpolate"):
                interpolated = self.interpolate_pass.run(inputs.gbuffer, low_g, low,
                                                         cos_tolerance=cfg.interp_cos_tolerance,
                                                         max_dist=cfg.interp_distance * diag)
        with inputs.timer("rsm.gather"):
            out = self.gather_pass.run(inputs.gbuffer, maps, pattern, min_dist2=min_dist2, interpolated=interpolated,
                                       whole_map=whole, counters=inputs.counters)
        if interpolated is not None:
            w, h = interpolated.size
            alpha = np.frombuffer(interpolated.read(), dtype=np.float32).reshape(h, w, 4)[..., 3]
            self._last_stats["rsm_interpolated_fraction"] = float(alpha.mean())
        return out

    def _stats(self, inputs: FrameInputs) -> dict:
        return dict(self._last_stats)
