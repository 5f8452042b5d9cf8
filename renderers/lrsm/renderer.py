"""``LRSMRenderer``: the GL core frame + layered reflective shadow maps with a cone-traced gather.

Per frame (nothing is precomputed per scene or light position, so a moved light is always right):

``lrsm.layers``   light-depth histogram of all fragments -> layer split (layers.py) -> layered RSM
                  (flux, normal, depth moments per layer; passes/layered_rsm.py)
``lrsm.mipmaps``  box-filtered mip chains of the three texture arrays
``lrsm.gather``   N diffuse cones (+ a glossy cone) per pixel (passes/gather.py); with gather_scale n > 1
                  on every n-th pixel's G-buffer sample (renderers/gl/passes/subsample.py)
``lrsm.upsample`` (gather_scale > 1 only) joint bilateral upsample to full resolution (renderers/gl/passes/upsample.py)
``lrsm.regather`` (edge_regather > 0 only) full-res gather of the pixels the upsample lists (passes/regather.py)
``lrsm.blur``     optional separable Gaussian / bilateral blur (passes/blur.py)
``compose``       total = direct (the core's) + indirect
"""
from __future__ import annotations

import dataclasses
import time
from typing import ClassVar

import numpy as np

from renderers.gl.base import ConeImages, FrameInputs, GLRenderer
from renderers.gl.lights import light_view
from renderers.gl.passes import SubsamplePass, UpsamplePass
from renderers.gl.passes.targets import read_rgb
from scenes.model import SpotLight

from .config import LRSMConfig
from .layers import compute_split
from .passes import BlurPass, GatherPass, GatherSettings, HistogramPass, InterleavePass, LayeredRSMPass, RegatherPass

__all__ = ["LRSMRenderer", "MAX_RSM_HALF_ANGLE_DEG"]

#: Widest RSM half-angle for a spot light (deg): tan(85 deg) = 11.4 already spreads a 512^2 map thin.
MAX_RSM_HALF_ANGLE_DEG = 85.0


def _rsm_light_scene(scene, widen_deg: float):
    """The scene whose light camera the RSM uses: the spot's cutoff widened by ``widen_deg`` (frustum only;
    the light's emission is set from the real light)."""
    if widen_deg <= 0 or not isinstance(scene.light, SpotLight):
        return scene
    cutoff = min(scene.light.cutoff_angle + widen_deg, MAX_RSM_HALF_ANGLE_DEG)
    return scene.with_light(dataclasses.replace(scene.light, cutoff_angle=max(cutoff, scene.light.cutoff_angle)))


class LRSMRenderer(ConeImages, GLRenderer):
    """Zhang et al., "Non-Voxel-based Interactive Indirect Lighting Using Layered Reflective Shadow Maps".

    Parameters
    ----------
    gl_context : GLContext

    Attributes
    ----------
    debug_dir : str or None
        When set (or when the config's ``debug_dir`` knob is), every render writes the debug views
        (per-layer flux / normal / depth, camera layer assignment, per-cone contributions) there.
    last_rsm : LayeredRSM or None
        The layered RSM of the latest frame (for tests and studies).
    """

    name: ClassVar[str] = "lrsm"
    Config: ClassVar[type] = LRSMConfig

    def __init__(self, gl_context):
        super().__init__(gl_context)
        self.histogram_pass = HistogramPass(gl_context, self.objects)
        self.rsm_pass = LayeredRSMPass(gl_context, self.objects)
        self.gather_pass = GatherPass(gl_context, self.objects)
        self.solid_pass = None  # built on first use of the `solid` knob (issue 15)
        self.blur_pass = BlurPass(gl_context, self.objects)
        self.tile_pass = None  # interleave's tile filter at the gather resolution, built on first use
        self.subsample_pass = SubsamplePass(gl_context, self.objects)
        self.upsample_pass = UpsamplePass(gl_context, self.objects)
        self.regather_pass = RegatherPass(gl_context, self.objects)
        self.interleave_pass = InterleavePass(gl_context, self.objects)
        self.debug_dir: str | None = None
        self.last_rsm = None
        self._last_stats: dict = {}
        from renderers.gl.axes import SceneAxesCache

        self._axes = SceneAxesCache()

    def _indirect(self, inputs: FrameInputs):
        cfg: LRSMConfig = inputs.config
        scene, timer = inputs.scene, inputs.timer
        lo, hi = scene.bounds()
        diagonal = float(np.linalg.norm(hi - lo))
        lv = light_view(_rsm_light_scene(scene, cfg.rsm_widen), size=cfg.rsm_size)
        with timer("lrsm.layers"):
            counts, edges = self.histogram_pass.run(inputs.resources, lv, bins=cfg.histogram_bins)
            split = compute_split(cfg.split, counts, edges, cfg.layers)
            frame = self._axes.get(scene) if cfg.facing_axes == "scene" else np.eye(3)
            solid_slots = None
            if cfg.solid:  # issue 15: the RSM's two draws also fill the solid intervals' first rows
                if self.solid_pass is None:
                    from .passes.solid import SolidPass

                    self.solid_pass = SolidPass(self.gl, self.objects)
                solid_split = (split if cfg.solid_slabs in (0, cfg.layers)
                               else compute_split(cfg.split, counts, edges, cfg.solid_slabs))
                solid_slots = self.solid_pass.begin(lv.size, solid_split.count)
            rsm = self.rsm_pass.run(inputs.resources, scene, lv, split, lit_test=cfg.lit_test,
                                     max_area=cfg.max_area, shadow_inputs=inputs, facing_frame=frame,
                                     solid_slots=solid_slots)
        settings = dataclasses.replace(GatherSettings.from_config(cfg, diagonal),
                                       facing_frame=tuple(float(v) for v in frame.reshape(-1)))
        if not any(m.is_glossy for m in scene.materials):
            # no glossy sender can exist: skip the glossy texel fetch (same image, less work)
            settings = dataclasses.replace(settings, glossy_senders=False)
        with timer("lrsm.mipmaps"):
            # the glossy array is read only by glossy senders: without any, its mip chain is not built
            self.rsm_pass.build_mipmaps(rsm, glossy=settings.glossy_senders)
        solid = None
        if cfg.solid:  # issue 15: entry/exit intervals of the light's first occluder
            with timer("lrsm.solid"):
                solid = self.solid_pass.run(inputs.resources, scene, lv, solid_split, max_thickness=cfg.solid_max_thickness * diagonal,
                                            filter=cfg.solid_filter, intervals=cfg.solid_intervals)
        cam_pos = inputs.camera.position
        scale = int(cfg.gather_scale)
        with timer("lrsm.gather"):
            g_low = self.subsample_pass.run(inputs.gbuffer, scale=scale)
            k = int(cfg.interleave)
            g_in = self.interleave_pass.deinterleave(g_low, k, counters=inputs.counters)
            out = self.gather_pass.run(g_in, rsm, settings, light=scene.light, camera_position=cam_pos,
                                       solid=solid, counters=inputs.counters)
            out = self.interleave_pass.reinterleave(out, k, g_low.width, g_low.height, counters=inputs.counters)
            if k > 1 and cfg.interleave_filter:
                if self.tile_pass is None:  # its own targets: the blur's are at the full resolution
                    self.tile_pass = BlurPass(self.gl, self.objects)
                out = self.tile_pass.run(out, g_low, radius=0, mode=cfg.blur_mode, camera_position=cam_pos,
                                         counters=inputs.counters, tile=k, pass_name="lrsm.tile")
        if scale > 1:
            regather = float(cfg.edge_regather) > 0.0
            with timer("lrsm.upsample"):
                out = self.upsample_pass.run(out, g_low, inputs.gbuffer, scale=scale, camera=inputs.camera,
                                             pixel_list=self.regather_pass.pixel_list if regather else None,
                                             list_threshold=float(cfg.edge_regather))
            if regather:
                with timer("lrsm.regather"):
                    out = self.regather_pass.run(out, inputs.gbuffer, rsm, settings, light=scene.light,
                                                 camera_position=cam_pos, solid=solid, counters=inputs.counters)
        with timer("lrsm.blur"):
            out = self.blur_pass.run(out, inputs.gbuffer, radius=cfg.blur, mode=cfg.blur_mode, camera_position=cam_pos,
                                     counters=inputs.counters)
        self.last_rsm = rsm
        self._last_stats = {"lrsm_gpu_bytes": rsm.gpu_bytes, "lrsm_layer_bounds": [float(b) for b in split.boundaries],
                            "lrsm_half_angle_deg": float(np.degrees(settings.half_angle)),
                            "lrsm_facing_frame": [round(float(v), 6) for v in settings.facing_frame]}
        debug_dir = cfg.debug_dir or self.debug_dir
        indirect = read_rgb(out)
        # after the frame's read-back: the re-runs reuse the gather's target
        if self._capture_cones:  # cone_images(): each cone's share, re-gathered on the full-resolution G-buffer
            every = dataclasses.replace(settings, interleave=1)  # every pixel traces every cone
            self.last_cone_images = [
                read_rgb(self.gather_pass.run(inputs.gbuffer, rsm, every, light=scene.light, camera_position=cam_pos,
                                              only_cone=c, solid=solid))
                for c in range(settings.cones)]
        if debug_dir:
            from .debug import write_debug_views

            write_debug_views(debug_dir, self, inputs, rsm, settings, indirect)
        return indirect

    def _stats(self, inputs: FrameInputs) -> dict:
        return dict(self._last_stats)

    def _render(self, scene, camera, cfg):
        frame = super()._render(scene, camera, cfg)
        # the core adds direct + indirect; LRSM times its own composition under 'compose'
        t0 = time.perf_counter()
        frame.images["total"] = frame.images["direct"] + frame.images["indirect"]
        frame.timings_ms["compose"] = (time.perf_counter() - t0) * 1e3
        return frame
