"""Knobs of voxel cone tracing (Crassin et al. 2011) on a dense mip-mapped 3D texture."""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from renderers.config import knob
from renderers.gl.axes import AXES_CHOICES
from renderers.gl.base import GLConfig
from renderers.gl.cones import ARRANGEMENTS, CONE_COUNTS
from renderers.gl.passes.subsample import SCALES

from .passes.inject import OPACITY_INTERPS, OPACITY_MODELS
from .passes.mipmap import MIPMAP_MODES
from .passes.trace import ANISO_BLENDS, GRID_BORDERS

__all__ = ["VCTConfig", "RESOLUTIONS"]

#: Voxel-grid resolutions offered (powers of two so every mip level halves exactly).
RESOLUTIONS = (32, 64, 128, 256)


@dataclass(frozen=True)
class VCTConfig(GLConfig):
    """Configuration of :class:`renderers.vct.renderer.VCTRenderer` (plus the shared :class:`GLConfig` knobs).

    Attributes
    ----------
    resolution : int
        Voxels along each axis of the cubic grid fitted around the scene bounds.
    cones : int
        Diffuse cones per pixel (the same sets as the LRSM: :mod:`renderers.gl.cones`).
    arrangement : str
        Cone arrangement, ``'rings'`` or ``'fibonacci'``.
    voxel_supersample : int
        Voxelization raster resolution per voxel along each axis (1 = one fragment per voxel
        face; 2 catches most thin / sliver triangles a non-conservative raster would drop).
    rsm_size : int
        Width of the light-view map (flux, normal, position) that injects light into the voxels.
    step : float
        Cone-march step as a fraction of the current cone diameter.
    start_offset : float
        Distance in voxels along the cone before the first sample (limits self-illumination).
    normal_offset : float
        Cone origins are moved this many voxels along the surface normal.
    mipmap : str
        ``'anisotropic'`` (Crassin et al.'s six directional pre-filtered textures) or ``'isotropic'``
        (one box-filtered mip chain).
    specular : bool
        Trace one specular cone for glossy materials (aperture from the GGX alpha).
    max_distance : float
        Cone length limit as a fraction of the scene's bounding-box diagonal.
    opacity_model : str
        Level-0 opacity: ``'occupancy'`` (Crassin et al. 2011: an occupied voxel is opaque, alpha 1,
        for every ray direction that meets a surface facing it; one-sided like Mitsuba's BSDFs, so a
        ray meeting only back faces or parallel surfaces passes, as ``tests/test_vct.py`` checks; closed
        objects block from every side through their front faces), ``'projected_area'`` (alpha_D =
        min(1, projected area / face), transparent from the back) or ``'solid'`` (opaque black where no
        surface faces the ray).
    conservative : bool
        Conservative voxelization (geometry-shader edge expansion + bounding-box clip): every voxel a
        triangle touches is occupied.
    grid_border : str
        What a cone meets at the grid's faces: ``'exit'`` (default: the step that would leave the
        grid is shortened to end just inside it, so the volume is sampled up to its border),
        ``'stop'`` (it ends when its axis leaves the grid, skipping the last stretch), ``'empty'`` (it
        ends when its footprint has left; outside is empty) or ``'clamp'`` (border voxels replicated
        outward: a closed exterior).
    aperture : float
        Diffuse cone half-angle in degrees; 0 = the cone set's own ``acos(1 - 1/n)``.
    lod_bias : float
        Mip levels added to each cone sample's ``log2(diameter / voxel)`` (0 = Crassin et al. 2011).
        A trilinear lookup at that level spreads over +-1 texel, i.e. one diameter past the sample's
        sphere on every side (a cone beside a wall reads what lies behind it); -1 makes the support
        the sphere's.  Opacity per step is counted in texels of the level read.
    opacity_interp : str
        What the voxel textures hold, pre-filter and interpolate: ``'optical_depth'`` (default:
        tau = -ln(1 - a) per texel crossing, capped at -ln(0.01) for an opaque texel, radiance stored
        as tau L; optical depth is what adds up along a ray and averages over a mixture, so a
        one-texel opaque wall spread over two texels by trilinear filtering still stops a cone that
        crosses it) or ``'opacity'`` (Crassin et al. 2011: a itself; the spread wall lets up to
        e^-2 ~ 14 % of a cone through).
    aniso_blend : str
        How a ray combines the directional textures it faces: ``'dir2'`` (default, Crassin et al.
        2011: opacities weighted by dir_i^2, renormalised over the axes that hold surfaces with the
        occupancy models; a wall crossed at angle theta to its normal is ~cos^2(theta) opaque per
        texel) or ``'projected'`` (optical depths weighted by |dir_i|: a surface layer keeps its
        opacity at every crossing angle; with ``opacity_interp='optical_depth'`` it over-blocks
        openings and over-brightens lit regions, measured in renderers/vct/README.md).
    grid_phase : int
        Where the voxel grid lies, to a fraction of a voxel: 0 (default) centres it on the scene
        bounds, which puts the walls of a box scene on voxel faces; i > 0 shifts it by the i-th point
        of Roberts' R3 sequence in [-0.5, 0.5)^3 voxels.  A VCT image depends on this arbitrary
        choice (Cornell's floor colour bleeding 0.45-0.60x Mitsuba's over 8 placements):
        ``bench/peer_models.py --grid-phases n`` and a run-config sweep over it measure by how much.
    """

    #: where the voxel grid lies (KnobConfig.PLACEMENT_KNOBS)
    PLACEMENT_KNOBS: ClassVar[tuple[str, ...]] = ("grid_phase",)

    resolution: int = knob(64, choices=RESOLUTIONS, doc="voxels per axis")
    grid_axes: str = knob("scene", choices=AXES_CHOICES,
                          doc="axes of the voxel grid and its six directions: 'scene' (the scene's own box frame, "
                              "renderers/gl/axes.py, the same frame as LRSM's facing textures: the world frame "
                              "wherever that is as good, e.g. every shipped scene) or 'world' (Crassin et al.'s "
                              "world-aligned grid; a tilted box loses energy: Cornell turned 35 deg about a tilted "
                              "axis 0.75x Mitsuba's mean, 0.86x untouched)")
    cones: int = knob(9, choices=CONE_COUNTS, doc="diffuse cones per pixel")
    arrangement: str = knob("rings", choices=ARRANGEMENTS, doc="diffuse cone arrangement")
    voxel_supersample: int = knob(2, lo=1, hi=4, doc="voxelization fragments per voxel along each axis")
    rsm_size: int = knob(512, lo=16, hi=4096, doc="light-injection map width in texels")
    step: float = knob(0.5, lo=0.05, hi=2.0, doc="march step, fraction of the cone diameter")
    start_offset: float = knob(3.0, lo=0.0, hi=8.0, doc="first sample distance, voxels")
    normal_offset: float = knob(3.0, lo=0.0, hi=8.0, doc="cone origin offset along the normal, voxels")
    mipmap: str = knob("anisotropic", choices=MIPMAP_MODES, doc="voxel pre-filter: anisotropic (6 directions) or isotropic")
    specular: bool = knob(True, doc="trace a specular cone on glossy materials")
    max_distance: float = knob(1.0, lo=0.01, hi=2.0, doc="cone length limit, fraction of the scene diagonal")
    opacity_model: str = knob("occupancy", choices=OPACITY_MODELS,
                              doc="level-0 opacity: occupancy (alpha 1, Crassin 2011) or projected_area")
    conservative: bool = knob(True, doc="conservative voxelization (every touched voxel occupied)")
    grid_border: str = knob("exit", choices=GRID_BORDERS,
                            doc="grid faces: exit (last step shortened to end inside), stop (axis leaves), empty (footprint leaves), clamp (border replicated)")
    aperture: float = knob(0.0, lo=0.0, hi=60.0, doc="diffuse cone half-angle, degrees (0 = acos(1 - 1/n))")
    lod_bias: float = knob(0.0, lo=-3.0, hi=2.0,
                           doc="added to every cone sample's mip level log2(diameter / voxel) (0 = Crassin et al.); "
                               "-1 = the level whose trilinear support is the sample's sphere (at 0 it reaches one "
                               "diameter past it on every side); the step's opacity counts the texels it crosses at the "
                               "level read, so a wall's opacity does not depend on it")
    opacity_interp: str = knob("optical_depth", choices=OPACITY_INTERPS,
                               doc="what the voxel textures filter and interpolate: optical_depth -ln(1-a) or opacity a (Crassin 2011)")
    aniso_blend: str = knob("dir2", choices=ANISO_BLENDS,
                            doc="directional textures per ray: dir2 (dir_i^2 on opacities, Crassin 2011), projected (|dir_i| on "
                                "optical depths) or spread (dir2 with the second moments of the cone's directions "
                                "instead of its axis's, both signs of each axis by the cone's share on each side)")
    grid_phase: int = knob(0, lo=0, hi=4096,
                           doc="sub-voxel placement of the grid: 0 = centred on the scene bounds, i > 0 = the i-th "
                               "point of the R3 sequence in [-0.5, 0.5)^3 voxels (renderers/vct/passes/grid.py); "
                               "a sweep over 0..n-1 measures how much a result owes to where the voxels fall")
    edge_retrace: float = knob(0.02, lo=0.0, hi=1.01,
                               doc="with trace_scale > 1: re-trace at full resolution (a compute pass over a pixel list) "
                                   "every surface pixel whose upsample weight -- the total bilateral weight of its 2x2 "
                                   "low-res samples, in [0, 1] -- is below this, as LRSM's edge_regather; 0 = off, > 1 = "
                                   "every pixel (the full-resolution trace); default 0.02, LRSM's: at 320x180 total "
                                   "relMSE vs Mitsuba <= 1.018x of the full-resolution trace on all eight shipped scenes "
                                   "(leak-thick 1.045x -> 1.018x) for +1-17 % texel fetches (Sponza lists 4 % of its pixels)")
    trace_scale: int = knob(2, choices=SCALES,
                            doc="trace the cones on every n-th pixel's G-buffer sample (1/n resolution) and upsample "
                                "with the GL core's joint bilateral filter; 1 = full resolution (Crassin 2011). "
                                "Default 2, the same rule and resolution as LRSM's gather_scale (a fair cost "
                                "comparison gathers both at one resolution): total relMSE vs Mitsuba 0.988-1.007x "
                                "of scale 1 at 320x180 on seven shipped scenes, 1.045x on leak-thick (1.018x with "
                                "edge_retrace, its default), trace ~4x cheaper")
