"""LRSM knobs: ``LRSMConfig`` extends the GL core's :class:`~renderers.gl.base.GLConfig`.

Defaults follow the paper where it is specific (``layers = 5``, ``cones = 9``
including the normal, blur against stripes) and are documented choices where
it is not (see ``renderers/lrsm/README.md``).  Every knob is settable from the
CLI: ``lrsm render --renderer lrsm --set cones=16 --set layers=3``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from renderers.config import knob
from renderers.gl.axes import AXES_CHOICES
from renderers.gl.base import GLConfig
from renderers.gl.cones import ARRANGEMENTS, CONE_COUNTS
from renderers.gl.passes.subsample import SCALES

from .layers import SPLIT_MODES

#: Values of the ``mip_filter`` knob.
MIP_FILTERS = ("trilinear", "dither")

__all__ = ["LRSMConfig", "MAX_LAYERS"]

#: Largest layer count (size of ``u_layer_bounds`` in glsl/lrsm_layers.glsl is MAX_LAYERS + 1).
MAX_LAYERS = 16


@dataclass(frozen=True)
class LRSMConfig(GLConfig):
    """Layered reflective shadow maps + cone-traced final gather (Zhang et al.).

    Distances ``start`` and ``d_max`` are fractions of the scene's bounding-box diagonal so one
    setting works for Cornell (diagonal 3.5) and Sponza (diagonal ~40).
    """

    #: where the cone samples fall (KnobConfig.PLACEMENT_KNOBS)
    PLACEMENT_KNOBS: ClassVar[tuple[str, ...]] = ("march_phase",)

    rsm_size: int = knob(512, lo=16, hi=4096, doc="layered RSM resolution, texels per side (power of two "
                                                   "keeps mip levels exact box averages)")
    skip_empty_layers: bool = knob(True, doc="cost: the attribute draw records which array layers hold a surface; the "
                                             "mip chains of the others are not rebuilt and the gather skips their "
                                             "lookups (passes/mipmaps.py; the same images bit for bit); false = "
                                             "glGenerateMipmap on every layer, every lookup made")
    rsm_widen: float = knob(0.0, lo=0.0, hi=80.0,
                            doc="spot lights: widen the RSM frustum beyond the cutoff by this many degrees "
                                "(half-angle, capped at 85) so occluders outside the lit cone still carry depth "
                                "moments; 0 = the core's shadow-map frustum")
    layers: int = knob(5, lo=1, hi=MAX_LAYERS, doc="number of depth layers K (paper: 5 for the Cornell box)")
    split: str = knob("quantile", choices=SPLIT_MODES,
                      doc="layer boundaries: quantiles of the light-depth histogram with no bin above 1/K of it, 'quantile_raw' without that cap, 1-D k-means on it, or even")
    histogram_bins: int = knob(256, lo=8, hi=4096, doc="bins of the light-depth histogram the split is derived from")
    lit_test: str = knob("layers", choices=("layers", "shadow_map"),
                         doc="which RSM texels carry flux: those with no surface in a nearer layer (exact at RSM "
                             "resolution), or those the core's shadow map sees lit (its directional map is fitted "
                             "to the camera's view: outside it everything counts as lit)")
    cones: int = knob(9, choices=CONE_COUNTS, doc="diffuse cones per pixel, including the one along the normal")
    arrangement: str = knob("rings", choices=ARRANGEMENTS, doc="cone layout on the hemisphere (renderers/gl/cones.py)")
    aperture: float = knob(0.0, lo=0.0, hi=60.0,
                           doc="diffuse cone half-angle in degrees; 0 = automatic acos(1 - 1/N) (cones tile the "
                               "hemisphere: 27.3 deg for N = 9)")
    step: float = knob(1.0, lo=0.05, hi=4.0,
                       doc="march step as a multiple of the current footprint diameter (1 = the paper's d += 2U; "
                           "other values get the opacity correction 1 - (1 - alpha)^step)")
    max_steps: int = knob(24, lo=1, hi=256, doc="most samples per cone")
    start: float = knob(0.004, lo=1e-5, hi=0.5, doc="first sample distance and apex offset along the normal, "
                                                    "fraction of the scene diagonal (avoids self-hits)")
    d_max: float = knob(1.0, lo=0.01, hi=4.0, doc="longest cone, fraction of the scene diagonal")
    falloff: str = knob("none", choices=("none", "linear"),
                        doc="distance weight W(d): 'none' (W = 1, physically consistent) or 'linear' "
                            "(W = 1 - d / d_max, the paper's)")
    g_form: str = knob("cdf", choices=("cdf", "paper"),
                       doc="depth share G: difference of normal CDFs (default) or of densities (eq. 4 as printed)")
    coverage: str = knob("projected", choices=("projected", "light"),
                         doc="opacity of an RSM texel seen by a cone: its surfaces' area projected along the cone "
                             "(default) or its light-space coverage (the paper's share)")
    max_area: float = knob(8.0, lo=1.0, hi=1000.0,
                           doc="cap of the area factor 1/|cos| of surfaces grazing the light rays (coverage='projected')")
    occlusion: bool = knob(True, doc="false: G := 1 (no depth test of RSM texels; shows occlusion matters)")
    backface_occlusion: bool = knob(False, doc="let texels facing away from the receiver occlude too (they then "
                                               "also block at grazing angles near the receiver's own plane)")
    facing_axes: str = knob("scene", choices=AXES_CHOICES,
                            doc="axes of the facing textures' split of each surface's projected area: 'scene' "
                                "(the scene's own box frame, renderers/gl/axes.py: a tilted box is split as exactly "
                                "as an axis-aligned one; the world frame wherever that is as good, e.g. every shipped "
                                "scene) or 'world' (as VCT's anisotropic voxels; over-bright on tilted walls: "
                                "Cornell turned 35 deg about a tilted axis 1.32x Mitsuba's mean, 'scene' 1.04x)")
    overlap_layers: bool = knob(True, doc="read every layer the sample's depth range overlaps (false: only "
                                          "the layer containing the sample's depth, as in the paper)")
    min_sigma: float = knob(1e-3, lo=0.0, hi=0.1, doc="smallest depth std-dev in a texel, fraction of the scene "
                                                      "diagonal (a flat texel has sigma = 0)")
    # --- issue 15: occlusion beyond the paper (renderers/lrsm/README.md, "Occlusion beyond the paper") ---
    mip_filter: str = knob("trilinear", choices=MIP_FILTERS,
                           doc="how a cone sample reads the RSM mip chain: trilinear (two levels blended, 8 texels) or "
                               "dither (one level, floor or ceil of the sample's level with probability its fraction, "
                               "4 texels: trilinear in expectation, noise left to the blur; issue 19 cost knob)")
    march_jitter: bool = knob(False, doc="per pixel and cone, shift every sample along the cone by a random fraction of "
                                         "one step (d_0 = start q^u): the sample phase no longer decides whether a thin "
                                         "surface is met (aliasing becomes noise for the blur); renderers/lrsm/README.md")
    march_phase: float = knob(0.0, lo=0.0, hi=0.999,
                              doc="where the samples fall along every cone, as a fraction of one step (d_0 = start q^p, "
                                  "q = 1 + 2 step tan(aperture)); 0 = the paper's d_0 = start. A placement knob: a sweep "
                                  "over it measures how much a result owes to where the samples happen to fall")
    cone_spread: bool = knob(False, doc="weight the facing textures by the second moments of the cone's own directions "
                                         "(both sides of each axis) instead of its axis's |dir_i|: a wide cone beside a "
                                         "wall parallel to its axis sees the wall (the axis-only weight gives it none); "
                                         "more facing lookups")
    lod_bias: float = knob(0.0, lo=-4.0, hi=2.0,
                           doc="added to the mip level of every RSM lookup: -1 = level from the footprint radius "
                               "instead of its diameter (bilinear+trilinear support nearer the sample's sphere)")
    lit_side: bool = knob(False, doc="a lit RSM texel sends light only to the part of a cone sample on its lit side "
                                     "(shallower along the light ray), weighted by how much its facing axis lies along "
                                     "the ray: a sample that passed beside a one-sided floor and on under it no longer "
                                     "sees the floor's top (issue 15)")
    solid: bool = knob(False, doc="block cone samples inside the light's first occluder: per RSM texel the depth "
                                  "interval between its light-facing (entry) and far (exit) surfaces, so walls "
                                  "whose sides are parallel to the light rays occlude (passes/solid.py)")
    solid_filter: str = knob("directional", choices=("directional", "max", "mean"),
                             doc="solid pyramid occupancy: per light-space axis the share of rows holding matter "
                                 "(a thin wall across a cone stays opaque at coarse levels, one along it fades), "
                                 "the max of the children (never fades) or their mean (the RSM's box filter)")
    solid_lookup: str = knob("footprint", choices=("footprint", "texel"),
                             doc="solid lookup support: the 2x2 texels the sample's footprint overlaps, weighted by "
                                 "the overlap (about the sample's sphere), or the one texel containing its centre "
                                 "(one to four footprints wide)")
    solid_extra: bool = knob(True, doc="a solid adds only the opacity the layered surfaces at the same sample do "
                                       "not already give (the solid stands in for sides the layers miss)")
    solid_level_bias: float = knob(0.0, lo=-4.0, hi=4.0, doc="added to the sample's mip level for the solid lookup")
    solid_intervals: int = knob(2, choices=(1, 2),
                                doc="solid intervals kept per light ray: the first object along it, or also the second "
                                    "(a wall behind a window's frame, a floor under a table); 1 saves the solid pass's "
                                    "one scene draw (the layered-RSM draws fill the first interval)")
    solid_slabs: int = knob(0, lo=0, hi=MAX_LAYERS,
                            doc="depth slabs the solid intervals are clipped to before their pyramid merges texels "
                                "(split like the layers, from the same histogram): more keep a coarse texel's "
                                "interval from spanning air between objects; 0 = the RSM's layers")
    solid_max_thickness: float = knob(0.5, lo=0.0, hi=4.0,
                                      doc="longest entry-exit interval kept, fraction of the scene diagonal "
                                          "(open meshes have no far side: longer intervals are not trusted)")
    solid_self: str = knob("plane", choices=("plane", "texel", "off"),
                           doc="no receiver occluding itself: 'plane' = a cone sample whose sphere reaches behind "
                               "the receiver's tangent plane ignores solids (it may be inside the receiver), "
                               "'texel' = a solid texel that also holds the cone's apex does not block, 'off'")
    glossy: bool = knob(True, doc="trace one reflection cone for glossy materials")
    glossy_senders: bool = knob(True, doc="glossy surfaces in the RSM also send their GGX lobe towards each receiver "
                                          "(false: only their diffuse lobe, as a plain RSM)")
    gather_scale: int = knob(2, choices=SCALES,
                             doc="run the cone gather on every n-th pixel's G-buffer sample (1/n resolution, ~n^2 "
                                 "fewer gather pixels) and upsample with a depth- and normal-aware (joint bilateral) "
                                 "filter; 1 = full resolution (the paper's); default 2: at 320x180 total relMSE vs "
                                 "Mitsuba 0.97x-1.02x of scale 1 on cornell, cornell-glossy, occluder, sponza; the gather "
                                 "costs ~1/4 (bench/lrsm_cost.py, llvmpipe; VCT's trace_scale follows the same rule)")
    edge_regather: float = knob(0.02, lo=0.0, hi=1.01,
                                doc="with gather_scale > 1: re-gather at full resolution (a compute pass over a pixel "
                                    "list) every surface pixel whose upsample weight -- the total bilateral weight of "
                                    "its 2x2 low-res samples, in [0, 1] -- is below this: silhouettes, contact edges "
                                    "and thin objects, where no low-res sample lies on the pixel's surface; 0 = off, "
                                    "> 1 = every pixel (the full-resolution gather); default 0.02: at 320x180 total "
                                    "relMSE vs Mitsuba <= 1.016x of the full-resolution gather on all seven scenes "
                                    "(leak-thick 1.030x -> 1.012x) for +3 % (Cornell) / +17 % (Sponza) texel fetches")
    axis_cutoff: float = knob(0.15, lo=0.0, hi=0.5,
                              doc="cost: skip the facing-texture lookup of an axis whose cone-direction component "
                                  "|dir_axis| <= this (its weight in the projected area); 0 = only exact zeros (lossless); "
                                  "default 0.15: at 320x180 texel fetches/px Cornell 713 -> 649, Sponza 796 -> 702 (VCT "
                                  "735, 727), total relMSE vs Mitsuba 1.000x on both, 1.010x on cornell-glossy "
                                  "(bench/lrsm_cost.py); frame time unchanged within noise on llvmpipe")
    g_skip: float = knob(1e-3, lo=-1.0, hi=0.1,
                         doc="cost: a layer whose depth share G at a cone sample is below this reads no facing or "
                             "glossy texels (it would add at most G of its light and opacity); 0 = only G == 0 "
                             "(the same image bit for bit), < 0 = never skip; default 1e-3: Cornell -3 %, Sponza -12 % texel fetches at 96x54, "
                             "indirect changed by ~1e-5 relative (g_form 'cdf' only)")
    interleave: int = knob(1, choices=(1, 2, 3),
                           doc="cost: interleaved cone sampling; each pixel of a k x k tile traces the normal cone "
                               "and a rotated 1/k^2 of the others (weights x k^2), the blur averages the tile "
                               "(needs blur >= k); 1 = every cone at every pixel")
    interleave_filter: bool = knob(True, doc="with interleave = k > 1: a bilateral k x k tile filter at the gather "
                                   "resolution, before the upsample and the blur, that weighs every interleave phase "
                                   "alike (interleaved sampling's geometry-aware tile average); false = the blur alone")
    blur: int = knob(2, lo=0, hi=32, doc="blur radius in pixels of the indirect image (0 disables); use 3 with "
                                         "interleave = 2 (measured: the wider blur averages the phases' noise)")
    blur_mode: str = knob("bilateral", choices=("gaussian", "bilateral"),
                          doc="plain separable Gaussian or depth- and normal-aware (bilateral) blur")
    debug_dir: str = knob("", doc="folder for the debug views (per-layer maps, layer assignment, per-cone "
                                  "contributions) as PNGs; empty = none")
