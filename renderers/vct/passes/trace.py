"""Pass 'vct.trace': N diffuse cones (+ one specular cone on glossy pixels) per G-buffer pixel."""
from __future__ import annotations

import math

import moderngl

from renderers.gl.cones import ConeSet
from renderers.gl.counters import FetchClass, counted
from renderers.gl.passes.fullscreen import fullscreen_program
from renderers.gl.lights import set_uniforms
from renderers.gl.variants import ProgramVariants
from renderers.gl.passes.targets import TargetSet

from .grid import GLSL_DIR, GridStorage, VoxelGrid

__all__ = ["TracePass", "GRID_BORDERS", "ANISO_BLENDS", "TRACE_CLASSES", "bind_trace_inputs", "cone_tan_half"]

#: What a cone meets at the grid's faces (index = ``u_grid_border`` of ``glsl/trace.frag``):
#: ``stop`` it ends when its axis leaves the grid (Crassin et al.'s volume); ``empty`` it ends when its
#: footprint has left, the outside read as empty space; ``clamp`` as ``empty`` but the border voxels
#: are replicated outward (a closed exterior: walls on the grid's faces act as thick walls); ``exit``
#: as ``stop``, but the step that would leave the grid is shortened to end just inside it.
GRID_BORDERS = ("stop", "empty", "clamp", "exit")

#: How a ray direction combines the three directional textures it faces (index = ``u_aniso_blend`` of
#: ``glsl/trace.frag``): ``dir2`` opacities weighted by dir_i^2 (Crassin et al. 2011);
#: ``projected`` optical depths weighted by |dir_i| (a surface layer keeps its opacity at every angle);
#: ``spread`` as ``dir2`` renormalised, weighted by the second moments of the cone's own directions.
ANISO_BLENDS = ("dir2", "projected", "spread")

#: Lookups the counted trace reports: voxel texels (RGBA16F 3-D textures, quadrilinear over the mips:
#: 16 texels a lookup); an anisotropic sample is 3 lookups (one per axis), an isotropic one 1.
TRACE_CLASSES = (FetchClass("voxels", 3, 8, 16),)


class TracePass:
    """Full-screen cone tracing into an RGBA32F indirect target at the G-buffer size."""

    def __init__(self, gl, *, objects):
        self.gl = gl
        self.objs = objects
        # one program per knob set (renderers/gl/variants.py): the knobs' branches are folded away,
        # exactly as for the LRSM gather, so their costs compare like for like
        self.variants = ProgramVariants(objects, lambda objs, consts, defines: fullscreen_program(
            gl, objs, GLSL_DIR / "trace.frag", defines=defines, constants=consts), name="vct.trace")
        self.program = self.vao = None
        self._transmittance = None
        # cone_images: the same programs compiled with ONLY_CONE (one diffuse cone, u_only_cone)
        self.only_cone_variants = ProgramVariants(objects, lambda objs, consts, defines: fullscreen_program(
            gl, objs, GLSL_DIR / "trace.frag", defines={**(defines or {}), "ONLY_CONE": 1}, constants=consts),
            name="vct.trace")
        self.targets = TargetSet(objects, [(4, "f4")], depth=False)

    def run(self, gbuffer, camera, grid: VoxelGrid, storage: GridStorage, cones: ConeSet, *,
            step: float, start_offset: float, normal_offset: float, max_distance: float, specular: bool,
            anisotropic: bool, half_angle: float | None = None, normalised_blend: bool = False,
            grid_border: str = "stop", aniso_blend: str = "dir2", optical_depth: bool = False, counters=None,
            transmittance: bool = False, lod_bias: float = 0.0, only_cone: int | None = None):
        """Trace; returns the RGBA32F texture (GL orientation).  Offsets in voxels, distance in world
        units; ``half_angle`` (radians) replaces the cone set's own half-angle when given;
        ``normalised_blend`` drops axes without any surface from the directional dir^2 blend;
        ``grid_border`` is one of :data:`GRID_BORDERS` (what a cone meets at the grid's faces);
        ``aniso_blend`` one of :data:`ANISO_BLENDS`; ``optical_depth``: the textures hold (tau L, tau);
        ``lod_bias``: mip levels added to each sample's log2(diameter / voxel) (0 = Crassin et al.);
        ``counters`` (WorkCounters) runs the counted variant and collects pass ``vct.trace``;
        ``transmittance`` runs the ``CONE_TRANSMITTANCE`` diagnostic instead of the lighting: rgb =
        the cosine-weighted share of the diffuse cone set that ends unblocked (total, of it the cones
        that left the grid, those wider than the grid); ``only_cone`` k traces diffuse cone k alone (its
        weighted share, no specular cone; a program compiled with ``ONLY_CONE``)."""
        tan_half = cone_tan_half(cones, half_angle)
        consts = self.constants(step=step, start_offset=start_offset, normal_offset=normal_offset, specular=specular,
                                anisotropic=anisotropic, normalised_blend=normalised_blend, grid_border=grid_border,
                                aniso_blend=aniso_blend, optical_depth=optical_depth, lod_bias=lod_bias)
        if transmittance:
            if self._transmittance is None:
                self._transmittance = fullscreen_program(self.gl, self.objs, GLSL_DIR / "trace.frag",
                                                         defines={"CONE_TRANSMITTANCE": 1})
            self.program, self.vao = self._transmittance
            set_uniforms(self.program, consts)  # the diagnostic program is not folded
        elif only_cone is not None:
            self.program, self.vao = self.only_cone_variants.get(consts)
            set_uniforms(self.program, {"u_only_cone": int(only_cone)})
        else:
            self.program, self.vao = self.variants.get(consts, counters=counters)
        ctx = self.gl.ctx
        fbo = self.targets.ensure(gbuffer.width, gbuffer.height)
        fbo.use()
        ctx.enable_only(moderngl.NOTHING)
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        bind_trace_inputs(self.program, gbuffer, camera, grid, storage, cones, tan_half=tan_half,
                          max_distance=max_distance)
        with counted(counters, "vct.trace", TRACE_CLASSES):
            self.vao.render(moderngl.TRIANGLES, vertices=3)
        return self.targets.textures[0]

    @staticmethod
    def constants(*, step: float, start_offset: float, normal_offset: float, specular: bool, anisotropic: bool,
                  normalised_blend: bool = False, grid_border: str = "stop", aniso_blend: str = "dir2",
                  optical_depth: bool = False, lod_bias: float = 0.0) -> dict:
        """The trace's knob uniforms and their values, compiled as constants (one program per set)."""
        if grid_border not in GRID_BORDERS:
            raise ValueError(f"grid_border {grid_border!r} is not one of {GRID_BORDERS}")
        if aniso_blend not in ANISO_BLENDS:
            raise ValueError(f"aniso_blend {aniso_blend!r} is not one of {ANISO_BLENDS}")
        return {"u_aniso": int(bool(anisotropic)), "u_aniso_norm": int(bool(normalised_blend)),
                "u_aniso_blend": ANISO_BLENDS.index(aniso_blend), "u_opacity_interp": int(bool(optical_depth)),
                "u_step": float(step), "u_start_offset": float(start_offset),
                "u_normal_offset": float(normal_offset), "u_specular": int(bool(specular)),
                "u_grid_border": GRID_BORDERS.index(grid_border), "u_lod_bias": float(lod_bias)}


def cone_tan_half(cones: ConeSet, half_angle: float | None) -> float:
    """tan of the diffuse cones' half-angle: ``half_angle`` (radians, knob ``aperture``) or the cone set's own."""
    return math.tan(half_angle) if half_angle is not None else cones.tan_half_angle


def bind_trace_inputs(p, gbuffer, camera, grid: VoxelGrid, storage: GridStorage, cones: ConeSet, *,
                      tan_half: float, max_distance: float) -> None:
    """Bind the G-buffer and the voxel textures and set the per-frame uniforms of
    ``glsl/vct_trace_pixel.glsl`` on program ``p`` (the full-screen trace or the re-trace)."""
    unit = gbuffer.use(p, first_unit=0)
    storage.texture.use(location=unit)
    for k, t in enumerate(storage.aniso):
        t.use(location=unit + 1 + k)
    set_uniforms(p, {f"u_aniso{k}": unit + 1 + k for k in range(6)})
    storage.axes.use(location=unit + 7)
    set_uniforms(p, {"u_aniso_axes": unit + 7})
    p["u_cones"].write(cones.uniform_array().tobytes())
    set_uniforms(p, {**grid.uniforms(), "u_voxels": unit, "u_cone_count": cones.n,
                     "u_cone_tan_half": float(tan_half), "u_max_distance": float(max_distance),
                     "u_max_lod": float(grid.levels - 1),
                     "u_camera_position": tuple(float(c) for c in camera.position)})
