"""Final gather (the paper's pass 2): N diffuse cones + one glossy cone per pixel through the layered RSM.

The shader (``glsl/lrsm_gather.frag`` + ``glsl/lrsm_cone.glsl``) writes one-bounce indirect radiance
in Mitsuba's units (W m^-2 sr^-1); see ``renderers/lrsm/README.md`` for the derivation.
"""
from __future__ import annotations

import numpy as np

import math
from contextlib import contextmanager
from dataclasses import dataclass

from renderers.gl.cones import cone_set
from renderers.gl.counters import FetchClass, counted
from renderers.gl.passes.fullscreen import fullscreen_program
from renderers.gl.objects import GLObjects
from renderers.gl.passes.targets import TargetSet
from renderers.gl.lights import set_light_uniforms, set_uniforms
from renderers.gl.variants import ProgramVariants

from ..config import MAX_LAYERS
from .common import glsl, set_rsm_light_uniforms
from .layered_rsm import PRESENT_BINDING, LayeredRSM

__all__ = ["GatherPass", "GatherSettings", "bind_gather_inputs", "rsm_filters", "RSM_UNIT", "GLOSSY_SPREAD", "GLOSSY_MIN_HALF_DEG", "GLOSSY_MAX_HALF_DEG",
           "ALPHA_DONE", "GATHER_CLASSES", "GATHER_CLASSES_DITHER"]

#: Lookups the counted gather reports (glsl/lrsm_cone.glsl): the moments array (RGBA32F), the facing
#: ("directional") array and the glossy array (RGBA16F), all trilinear over their mip chains, and the
#: solid pyramid (RGBA32F, one texel a texelFetch; knob ``solid``).
GATHER_CLASSES = (FetchClass("moments", 3, 16, 8), FetchClass("directional", 4, 8, 8), FetchClass("glossy", 5, 8, 8),
                  FetchClass("solid", 6, 16, 1))
#: The same with ``mip_filter = "dither"``: one mip level per lookup, bilinear, 4 texels.
GATHER_CLASSES_DITHER = (FetchClass("moments", 3, 16, 4), FetchClass("directional", 4, 8, 4),
                         FetchClass("glossy", 5, 8, 4), FetchClass("solid", 6, 16, 1))

#: Glossy cone half-angle per unit GGX alpha (radians).  The GGX NDF falls to half its peak at
#: tan(theta_h) = alpha * sqrt(sqrt(2) - 1) = 0.644 alpha; reflection doubles the angle, so the
#: reflected lobe's half-width at half-maximum is ~2 * 0.644 alpha = 1.29 alpha (alpha 0.15 -> 11 deg).
GLOSSY_SPREAD = 2.0 * math.sqrt(math.sqrt(2.0) - 1.0)
#: Narrowest glossy cone (deg): below ~1 deg the footprint is under one RSM texel everywhere.
GLOSSY_MIN_HALF_DEG = 1.0
#: Widest glossy cone (deg): beyond this the diffuse cones describe the lobe as well.
GLOSSY_MAX_HALF_DEG = 45.0
#: Mirror of ALPHA_DONE in glsl/lrsm_cone.glsl (opacity at which a cone stops).
ALPHA_DONE = 0.995

_FALLOFF = ("none", "linear")
_G_FORMS = ("cdf", "paper")
_COVERAGE = ("light", "projected")


@dataclass(frozen=True)
class GatherSettings:
    """Gather parameters in world units (derived from an LRSMConfig and the scene size)."""

    cones: int
    arrangement: str
    half_angle: float      # radians
    start: float           # world units
    d_max: float           # world units
    step: float
    max_steps: int
    falloff: str
    g_form: str
    occlusion: bool
    backface_occlusion: bool
    overlap_layers: bool
    min_sigma: float       # world units
    glossy: bool
    coverage: str
    glossy_senders: bool
    lod_bias: float = 0.0             # issue 15 (occlusion beyond the paper)
    solid: bool = False
    solid_level_bias: float = 0.0
    solid_self: str = "plane"
    solid_lookup: str = "footprint"
    solid_extra: bool = True
    lit_side: bool = False
    axis_cutoff: float = 0.0
    interleave: int = 1
    g_skip: float = 0.0
    mip_filter: str = "trilinear"
    march_jitter: bool = False
    march_phase: float = 0.0
    cone_spread: bool = False
    skip_empty_layers: bool = True
    #: world -> facing-texture axes, 3x3 row-major (rows: the axes in world coordinates); identity = world axes
    facing_frame: tuple = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)

    @classmethod
    def from_config(cls, cfg, diagonal: float) -> "GatherSettings":
        cs = cone_set(cfg.cones, cfg.arrangement)
        half = math.radians(cfg.aperture) if cfg.aperture > 0 else cs.half_angle
        return cls(cfg.cones, cfg.arrangement, half, cfg.start * diagonal, cfg.d_max * diagonal, cfg.step,
                   cfg.max_steps, cfg.falloff, cfg.g_form, cfg.occlusion, cfg.backface_occlusion,
                   cfg.overlap_layers, cfg.min_sigma * diagonal, cfg.glossy, cfg.coverage,
                   cfg.glossy_senders, cfg.lod_bias, cfg.solid, cfg.solid_level_bias, cfg.solid_self,
                   cfg.solid_lookup, cfg.solid_extra, cfg.lit_side, float(cfg.axis_cutoff), int(cfg.interleave),
                   float(cfg.g_skip), str(cfg.mip_filter), bool(cfg.march_jitter),
                   float(cfg.march_phase), bool(cfg.cone_spread), bool(cfg.skip_empty_layers))


#: first texture unit of the RSM arrays (the G-buffer uses 0..3)
RSM_UNIT = 4


@contextmanager
def rsm_filters(rsm: LayeredRSM, dither: bool):
    """With ``dither`` (knob ``mip_filter = "dither"``) the layer arrays are filtered NEAREST between mip
    levels for the block (the shader passes whole levels, so each lookup reads exactly one); else nothing."""
    import moderngl

    arrays = (rsm.directional, rsm.moments, rsm.glossy)
    if dither:
        for t in arrays:
            t.filter = (moderngl.LINEAR_MIPMAP_NEAREST, moderngl.LINEAR)
    try:
        yield
    finally:
        if dither:
            for t in arrays:
                t.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)


def bind_gather_inputs(p, gbuffer, rsm: LayeredRSM, settings: GatherSettings, *, light, camera_position,
                       only_cone: int = -1, solid=None) -> None:
    """Bind the G-buffer, the layer arrays (and ``solid``'s pyramid when given) and set every uniform of
    ``glsl/lrsm_gather_pixel.glsl`` on program ``p`` (the full-screen gather or the re-gather)."""
    gbuffer.use(p, first_unit=0)
    for i, (name, tex) in enumerate((("u_rsm_directional", rsm.directional), ("u_rsm_moments", rsm.moments),
                                     ("u_rsm_glossy", rsm.glossy))):
        if name in p:
            tex.use(location=RSM_UNIT + i)
            p[name].value = RSM_UNIT + i
    use_solid = solid is not None
    if "u_solid_map" in p:
        # always its own unit: left at 0, this sampler2DArray would share the G-buffer's sampler2D unit
        # and GL refuses the draw (two sampler types on one unit) even with u_solid false
        if use_solid:
            solid.texture.use(location=RSM_UNIT + 3)
        p["u_solid_map"].value = RSM_UNIT + 3
    set_uniforms(p, {"u_solid_max_level": int(solid.levels - 1) if use_solid else 0})
    cs = cone_set(settings.cones, settings.arrangement)
    lv = rsm.light
    set_light_uniforms(p, light)
    set_rsm_light_uniforms(p, lv)
    if "u_cones" in p:
        p["u_cones"].write(cs.uniform_array().tobytes())
    if "u_layer_bounds" in p:
        p["u_layer_bounds"].write(rsm.split.uniform_array(MAX_LAYERS).tobytes())
    if settings.skip_empty_layers:  # the array layers the attribute draw wrote to (glsl/lrsm_rsm.frag)
        rsm.present.bind_to_storage_buffer(PRESENT_BINDING)
    if use_solid and "u_solid_bounds" in p:
        p["u_solid_bounds"].write(solid.split.uniform_array(MAX_LAYERS).tobytes())
    set_uniforms(p, {
        "u_solid_count": solid.split.count if use_solid else 1,
        "u_cone_count": cs.n, "u_cone_tan_half": math.tan(settings.half_angle),
        "u_rsm_max_lod": float(rsm.max_lod), "u_layer_count": rsm.layers,
        "u_start": settings.start, "u_normal_offset": settings.start, "u_d_max": settings.d_max,
        "u_min_sigma": settings.min_sigma, "u_only_cone": int(only_cone),
        "u_interleave_block": (max(1, gbuffer.width // max(1, settings.interleave)),
                               max(1, gbuffer.height // max(1, settings.interleave))),
        "u_glossy_spread": GLOSSY_SPREAD, "u_glossy_min_half": math.radians(GLOSSY_MIN_HALF_DEG),
        "u_glossy_max_half": math.radians(GLOSSY_MAX_HALF_DEG),
        "u_camera_position": tuple(float(c) for c in camera_position),
        # column-major for GL: the transpose of the row-major frame
        "u_facing_frame": np.asarray(settings.facing_frame, dtype=np.float32).reshape(3, 3).T,
    })


class GatherPass:
    """Full-screen gather into an RGBA32F target at camera resolution."""

    RSM_UNIT = RSM_UNIT

    def __init__(self, gl, objects: GLObjects):
        self.gl = gl
        self.objs = objects
        # one program per knob set (renderers/gl/variants.py): the knobs' branches are folded away
        self.variants = ProgramVariants(objects, lambda objs, consts, defines: fullscreen_program(
            gl, objs, glsl("lrsm_gather.frag"), defines=defines, constants=consts), name="lrsm.gather")
        self.program = self.vao = None
        self.targets = TargetSet(objects, [(4, "f4")], depth=False)

    @staticmethod
    def constants(settings: GatherSettings, *, use_solid: bool) -> dict:
        """The gather's knob uniforms and their values: compiled as constants (one program per set).
        (``u_only_cone``, the debug view's cone, stays a uniform: folded, the compiler would keep one
        element of the cone array and the array's upload would no longer fit.)"""
        return {
            "u_march_jitter": bool(settings.march_jitter), "u_march_phase": float(settings.march_phase),
            "u_cone_spread": bool(settings.cone_spread), "u_skip_empty_layers": bool(settings.skip_empty_layers),
            "u_mip_dither": settings.mip_filter == "dither", "u_lod_bias": float(settings.lod_bias),
            "u_lit_side": bool(settings.lit_side), "u_solid": bool(use_solid),
            "u_solid_level_bias": float(settings.solid_level_bias),
            "u_solid_self": ("off", "texel", "plane").index(settings.solid_self),
            "u_solid_lookup": ("footprint", "texel").index(settings.solid_lookup),
            "u_solid_extra": bool(settings.solid_extra),
            "u_falloff": _FALLOFF.index(settings.falloff), "u_g_form": _G_FORMS.index(settings.g_form),
            "u_occlusion": bool(settings.occlusion), "u_backface_occlusion": bool(settings.backface_occlusion),
            "u_overlap_layers": bool(settings.overlap_layers), "u_coverage": _COVERAGE.index(settings.coverage),
            "u_glossy_senders": bool(settings.glossy_senders), "u_glossy": bool(settings.glossy),
            "u_axis_cutoff": float(settings.axis_cutoff),
            "u_g_skip": float(settings.g_skip), "u_interleave": int(settings.interleave),
            "u_step": float(settings.step), "u_max_steps": int(settings.max_steps),
        }

    def run(self, gbuffer, rsm: LayeredRSM, settings: GatherSettings, *, light, camera_position, only_cone: int = -1,
            solid=None, counters=None):
        """Gather into a (W, H) RGBA32F texture (GL orientation); ``only_cone`` >= 0 keeps one cone (debug).

        ``light`` is the scene's light (glossy senders evaluate their lobe towards the receiver).
        ``counters`` (WorkCounters) runs the counted variant and collects pass ``lrsm.gather``."""
        import moderngl

        use_solid = bool(settings.solid and solid is not None)
        consts = self.constants(settings, use_solid=use_solid)
        self.program, self.vao = self.variants.get(consts, counters=counters)
        fbo = self.targets.ensure(gbuffer.width, gbuffer.height)
        bind_gather_inputs(self.program, gbuffer, rsm, settings, light=light, camera_position=camera_position,
                           only_cone=only_cone, solid=solid if use_solid else None)
        fbo.use()
        self.gl.ctx.enable_only(0)
        dither = settings.mip_filter == "dither"
        with rsm_filters(rsm, dither), \
                counted(counters, "lrsm.gather", GATHER_CLASSES_DITHER if dither else GATHER_CLASSES):
            self.vao.render(moderngl.TRIANGLES, vertices=3)
        return self.targets.textures[0]
