"""``GLRenderer``: the shared GL frame (upload, shadow map, G-buffer, direct) + an indirect hook.

Subclasses (LRSM, RSM, VCT) extend :class:`GLConfig` by inheritance and
implement :meth:`GLRenderer._indirect`, which receives a :class:`FrameInputs`
and returns the indirect radiance at camera resolution.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from renderers.base import Renderer
from renderers.config import KnobConfig, knob
from renderers.frame import Frame
from scenes.model import Camera, DirectionalLight, Scene

from .counters import WorkCounters, counter_support, summarize_frame, warn_unavailable
from .errors import GLResourceError, TechniqueOutputError
from .objects import GLObjects
from .passes.direct import DirectPass
from .passes.downsample import DownsamplePass
from .passes.gbuffer import GBuffer, GBufferPass
from .passes.shadowmap import ShadowMap, ShadowMapPass
from .passes.targets import TargetSet, read_rgb
from .resources import SceneResources
from .timing import PassTimer

__all__ = ["GLConfig", "GLRenderer", "ConeImages", "FrameInputs", "check_size"]


@dataclass(frozen=True)
class GLConfig(KnobConfig):
    """Knobs shared by every GL renderer (subclass it to add a technique's own knobs).

    ``shadow='hard'`` with ``supersample=2`` is the parity mode against Mitsuba.  The bias defaults
    (depth 0.5, normal 0.25, slope 1.0 texels) were chosen by sweeping ``lrsm parity`` at 640x360 on
    cornell and sponza: less normal offset leaks less light through thin Sponza geometry, the
    slope term removes the acne on grazing Cornell walls that a small constant bias leaves.
    """

    shadow: str = knob("hard", choices=("hard", "pcf"),
                       doc="direct-light shadows: 'hard' (one shadow-map tap; parity mode) or 'pcf' (soft)")
    shadow_map_size: int = knob(2048, lo=64, hi=16384, doc="shadow-map resolution, texels per side")
    shadow_depth_bias: float = knob(0.5, lo=0.0, hi=64.0,
                                    doc="constant depth bias, in shadow-map texels of world size at the receiver")
    shadow_normal_bias: float = knob(0.25, lo=0.0, hi=64.0,
                                     doc="receiver offset along its geometric normal, in shadow-map texels")
    shadow_slope_bias: float = knob(1.0, lo=0.0, hi=64.0,
                                    doc="extra depth bias in texels per unit tan(angle between normal and light)")
    shadow_fit: str = knob("view", choices=("view", "scene"),
                           doc="directional shadow map x/y extent: fitted to the camera's visible points "
                               "('view', finer texels) or to the whole scene ('scene')")
    pcf_radius: float = knob(1.5, lo=0.5, hi=8.0, doc="PCF kernel radius in texels (shadow='pcf')")
    supersample: int = knob(2, lo=1, hi=4,
                            doc="render direct light at S x resolution and box-downsample (silhouettes as "
                                "Mitsuba's box-filtered pixels)")
    timing: str = knob("auto", choices=("auto", "finish", "query"),
                       doc="pass timing: finish+perf_counter (llvmpipe) or GL timer queries (GPU); auto picks")
    counters: bool = knob(False, doc="run the counted shader variants (renderers/gl/counters.py) and report "
                                     "texel lookups, cone samples, bytes and triangles per frame in Frame.stats "
                                     "'work.*' and Frame.aux['counters']; slower: not for timed frames")


def check_size(width: int, height: int, supersample: int, max_texture_size: int, *, what: str = "image") -> None:
    """Reject sizes that are zero, negative or larger than GL allows (before any GL call).

    Raises
    ------
    GLResourceError
        Naming the size, the supersample factor and the limit.
    """
    if not (isinstance(width, (int, np.integer)) and isinstance(height, (int, np.integer))) or width <= 0 or height <= 0:
        raise GLResourceError(f"{what} size {width}x{height} must be positive integers (fix: e.g. --size 320x240)")
    sw, sh = width * supersample, height * supersample
    if max(sw, sh) > max_texture_size:
        raise GLResourceError(
            f"{what} size {width}x{height} x supersample {supersample} = {sw}x{sh} exceeds "
            f"GL_MAX_TEXTURE_SIZE {max_texture_size} (fix: lower --size or --set supersample=1)")


@dataclass
class FrameInputs:
    """Everything a technique's indirect pass gets from the shared frame.

    Attributes
    ----------
    gl : GLContext
        The context (``gl.ctx`` is the moderngl context).
    timer : PassTimer
        Time your passes with ``with inputs.timer("rsm"): ...``; they appear in ``Frame.timings_ms``.
    objects : GLObjects
        The renderer's GL object owner (create your cached textures/buffers through it).
    scene : Scene
    resources : SceneResources
        Uploaded meshes/materials: ``resources.draw(program)`` rasterises the scene with material
        uniforms (``glsl/material.glsl``) set per batch -- e.g. from the light for an RSM.
    camera : Camera
        The camera; ``width x height`` is the output (gather) resolution.
    config : GLConfig
        The validated config (your subclass of GLConfig).
    gbuffer : GBuffer
        G-buffer at camera (gather) resolution: position, normal, albedo, geometry, depth.
    gbuffer_ss : GBuffer
        G-buffer at supersampled resolution (the same object as ``gbuffer`` when supersample = 1).
    shadow : ShadowMap
        Shadow map + ``shadow.light`` (LightView: view, proj, ortho, near, far, texel_scale).
    direct : moderngl.Texture
        Direct radiance, RGBA32F at camera resolution (GL orientation).
    """

    gl: object
    timer: PassTimer
    objects: GLObjects
    scene: Scene
    resources: SceneResources
    camera: Camera
    config: GLConfig
    gbuffer: GBuffer
    gbuffer_ss: GBuffer
    shadow: ShadowMap
    direct: object
    extra: dict = field(default_factory=dict)
    #: WorkCounters when the config asks for counters and the context supports them, else None
    counters: object = None

    @property
    def width(self) -> int:
        return self.camera.width

    @property
    def height(self) -> int:
        return self.camera.height

    def shadow_uniforms(self, program, *, unit: int) -> None:
        """Bind the shadow map with the config's bias knobs (hard shadows) to ``program``."""
        c = self.config
        self.shadow.set_uniforms(program, unit=unit, depth_bias=c.shadow_depth_bias,
                                 normal_bias=c.shadow_normal_bias, slope_bias=c.shadow_slope_bias, pcf=False)


def _visible_points(g: GBuffer) -> np.ndarray:
    p = np.frombuffer(g.position.read(), dtype=np.float32).reshape(-1, 4)
    return p[p[:, 3] > 0, :3]


def _capture(g: GBuffer, direct_ss, ss: int) -> dict:
    bufs = {name: g.read(name) for name in ("position", "normal", "albedo", "geometry")}
    w, h = direct_ss.size
    d = np.frombuffer(direct_ss.read(), dtype=np.float32).reshape(h, w, 4)[::-1]
    bufs["visibility"] = np.ascontiguousarray(d[..., 3])
    dep = np.frombuffer(g.depth.read(), dtype=np.float32).reshape(h, w)[::-1]
    bufs["depth"] = np.ascontiguousarray(dep)
    bufs["supersample"] = int(ss)
    return bufs


class ConeImages:
    """``cone_images`` for a cone-traced ``GLRenderer`` (LRSM, VCT): while it renders, ``_capture_cones`` is
    true and the technique's ``_indirect`` stores each diffuse cone's share in ``last_cone_images``."""

    _capture_cones = False
    last_cone_images = None

    def cone_images(self, scene, camera=None, config=None):
        """Render a frame and return ``(frame, shares)``: per diffuse cone of the cone set an (H, W, 3) float32
        image, row 0 = top, of that cone's share of the indirect light at full resolution (the technique re-run
        with only that cone; no blur, no specular cone).  They sum to the technique's full-resolution diffuse
        indirect light; ``bench/per_cone.py`` sets them against the exact shares of ``renderers.gl.hemicube``."""
        self._capture_cones = True
        try:
            frame = self.render(scene, camera, config)
        finally:
            self._capture_cones = False
        return frame, self.last_cone_images


class GLRenderer(Renderer):
    """Base of the GL techniques.  Subclasses set ``name``, ``Config`` (a GLConfig subclass) and
    implement :meth:`_indirect`.

    Parameters
    ----------
    gl_context : GLContext
        Shared context (``GLContext.shared()`` when created through the registry).
    """

    name: ClassVar[str] = "gl"
    Config: ClassVar[type[KnobConfig]] = GLConfig

    def __init__(self, gl_context):
        self.gl = gl_context
        self.objects = GLObjects(gl_context.ctx)
        self.resources = SceneResources(gl_context, objects=self.objects)
        self.shadow_pass = ShadowMapPass(gl_context, self.objects)
        self.gbuffer_pass = GBufferPass(gl_context, self.objects)
        self.direct_pass = DirectPass(gl_context, self.objects)
        self.downsample_pass = DownsamplePass(gl_context, self.objects)
        self._gather_targets: TargetSet = self.gbuffer_pass.new_targets()
        self._closed = False
        self._work: WorkCounters | None = None
        self._counters_missing: str | None = None

    # -- hook -------------------------------------------------------------------------------------
    def _indirect(self, inputs: FrameInputs):
        """Indirect radiance at camera resolution.

        Returns
        -------
        ndarray (H, W, 3) float32 with row 0 = TOP, or a moderngl float texture of
        ``(W, H)`` in GL orientation (row 0 = bottom; RGB or RGBA, alpha ignored), or None for zero.
        """
        return None

    def _stats(self, inputs: FrameInputs) -> dict:
        """Technique statistics merged into ``Frame.stats`` (override and extend)."""
        return {}

    # -- frame ------------------------------------------------------------------------------------
    def render(self, scene: Scene, camera: Camera | None = None, config=None, *,
               capture_buffers: bool = False) -> Frame:
        """Render (see :meth:`renderers.base.Renderer.render`).

        Parameters
        ----------
        capture_buffers : bool, keyword-only
            Also read back the supersampled G-buffer and direct-light visibility into
            ``frame.aux['buffers']`` (dict of float32 arrays, row 0 = top: ``position``, ``normal``,
            ``albedo``, ``geometry`` (H*S, W*S, 4), ``visibility`` (H*S, W*S), ``depth`` (H*S, W*S)
            and ``supersample`` S).  Used by parity edge masks, oracle tests and debugging.
        """
        self._capture = bool(capture_buffers)
        try:
            return super().render(scene, camera, config)
        finally:
            self._capture = False

    def _render(self, scene: Scene, camera: Camera, cfg: GLConfig) -> Frame:
        if self._closed:
            raise RuntimeError(f"{self.name} renderer is closed")
        ss = int(cfg.supersample)
        check_size(camera.width, camera.height, ss, self.gl.max_texture_size)
        if cfg.shadow_map_size > self.gl.max_texture_size:
            from scenes.errors import ConfigError

            raise ConfigError("config", "shadow_map_size", f"{cfg.shadow_map_size} exceeds GL_MAX_TEXTURE_SIZE "
                              f"{self.gl.max_texture_size}", f"use shadow_map_size <= {self.gl.max_texture_size}")
        timer = PassTimer(self.gl, mode=cfg.timing)
        w, h = camera.width, camera.height
        counters, counters_msg, query = self._begin_counters(bool(getattr(cfg, "counters", False)))
        self.resources.triangles_drawn = 0
        with timer("upload"):
            self.resources.sync(scene)
        if query is not None:
            query.__enter__()
        with timer("gbuffer"):
            g_ss = self.gbuffer_pass.run(self.resources, camera, width=w * ss, height=h * ss)
        with timer("shadow"):
            receivers = None
            if cfg.shadow_fit == "view" and isinstance(scene.light, DirectionalLight):
                receivers = _visible_points(g_ss)
            shadow = self.shadow_pass.run(self.resources, scene, size=cfg.shadow_map_size, receivers=receivers)
        if ss > 1:
            with timer("gbuffer_gather"):
                g = self.gbuffer_pass.run(self.resources, camera, width=w, height=h, targets=self._gather_targets)
        else:
            self._gather_targets.release()
            g = g_ss
        with timer("direct"):
            d_ss = self.direct_pass.run(g_ss, shadow, scene, camera, shadow_mode=cfg.shadow,
                                        depth_bias=cfg.shadow_depth_bias, normal_bias=cfg.shadow_normal_bias,
                                        slope_bias=cfg.shadow_slope_bias, pcf_radius=cfg.pcf_radius,
                                        counters=counters)
            direct_tex = self.downsample_pass.run(d_ss, ss) if ss > 1 else d_ss
        inputs = FrameInputs(self.gl, timer, self.objects, scene, self.resources, camera, cfg, g, g_ss, shadow, direct_tex,
                             counters=counters)
        ind = self._indirect(inputs)
        if query is not None:
            query.__exit__(None, None, None)
        t0 = time.perf_counter()
        direct = read_rgb(direct_tex)
        if ind is None:
            indirect = np.zeros_like(direct)
        elif isinstance(ind, np.ndarray):
            indirect = np.asarray(ind, dtype=np.float32)
            if indirect.shape != direct.shape:
                raise TechniqueOutputError(self.name, indirect.shape, direct.shape)
        else:
            if tuple(ind.size) != (w, h):
                raise TechniqueOutputError(self.name, tuple(ind.size), (w, h), what="texture size")
            indirect = read_rgb(ind)
        timer.add("readback", (time.perf_counter() - t0) * 1e3)
        total = direct + indirect
        aux = {}
        if getattr(self, "_capture", False):
            aux["buffers"] = _capture(g_ss, d_ss, ss)
        stats = {"gpu_bytes": int(self.objects.gpu_bytes()), "scene_gpu_bytes": int(self.resources.gpu_bytes()),
                 "gl_objects": int(self.objects.live_count()), "triangles": int(scene.triangle_count),
                 "supersample": ss}
        stats.update(self._stats(inputs))
        stats["triangles_rasterized"] = int(self.resources.triangles_drawn)
        if counters is not None:
            nested, flat = summarize_frame(counters.passes, w * h, triangles=self.resources.triangles_drawn,
                                           primitives=int(query.primitives) if query is not None else None)
            aux["counters"] = nested
            stats.update(flat)
        elif counters_msg:
            aux["counters_error"] = counters_msg
        return Frame(images={"direct": direct, "indirect": indirect, "total": total},
                     timings_ms=timer.results(), config=cfg.to_dict(), renderer=self.name,
                     device=self.gl.renderer_string, stats=stats, aux=aux)

    def _begin_counters(self, wanted: bool):
        """(WorkCounters or None, message when unavailable, primitives query or None) for this frame."""
        if not wanted:
            return None, None, None
        if self._work is None and self._counters_missing is None:
            self._counters_missing = counter_support(self.gl)
            if self._counters_missing is None:
                self._work = WorkCounters(self.gl)
        if self._work is None:
            return None, warn_unavailable(self.name, self._counters_missing), None
        self._work.reset_frame()
        try:
            query = self.gl.ctx.query(primitives=True)
        except Exception:  # pragma: no cover - GL_PRIMITIVES_GENERATED is core since GL 3.0
            query = None
        return self._work, None, query

    def close(self) -> None:
        """Release every GL object this renderer owns (the context stays).  Idempotent."""
        if not self._closed:
            self._closed = True
            if self._work is not None:
                self._work.release()
                self._work = None
            self.resources.release()
            self.objects.release_all()
