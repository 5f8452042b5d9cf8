"""Per-pixel VPL gather from the RSM (no visibility), written to an RGBA32F indirect target."""
from __future__ import annotations

from renderers.gl.counters import FetchClass, counted
from renderers.gl.passes.fullscreen import fullscreen_program
from renderers.gl.lights import mat_bytes, set_uniforms
from renderers.gl.passes.targets import TargetSet
from renderers.gl.variants import ProgramVariants

from ..pattern import SamplePattern
from .rsm_map import GLSL_DIR, RSMMaps

__all__ = ["RSMGatherPass", "GATHER_CLASSES"]

#: Lookups the counted gather reports: RSM texels (three RGBA32F maps, texelFetch), pattern entries
#: (one vec4 of the SSBO a sample) and the interpolated image (RGBA32F, one lookup a pixel when used).
GATHER_CLASSES = (FetchClass("rsm", 3, 16, 1), FetchClass("pattern", 4, 16, 1), FetchClass("interpolated", 5, 16, 1))


class RSMGatherPass:
    """Owns the gather program, the sample-pattern SSBO and the indirect target.

    Parameters
    ----------
    gl : GLContext
    objects : GLObjects
    """

    def __init__(self, gl, *, objects):
        self.gl = gl
        self.objs = objects
        # one program per knob set (renderers/gl/variants.py), as the LRSM gather and the VCT trace
        self.variants = ProgramVariants(objects, lambda objs, consts, defines: fullscreen_program(
            gl, objs, GLSL_DIR / "rsm_gather.frag", defines=defines, constants=consts), name="rsm.gather")
        self.program = self.vao = None
        self._pattern_key = None
        self._ssbo = None
        self.targets = TargetSet(objects, [(4, "f4")], depth=False)

    def _upload_pattern(self, pattern: SamplePattern):
        data = pattern.packed()
        key = (data.shape, data.tobytes())
        if self._pattern_key != key:
            self.objs.release(self._ssbo)
            self._ssbo = self.objs.buffer(data.tobytes())
            self._pattern_key = key

    def run(self, gbuffer, maps: RSMMaps, pattern: SamplePattern, *, min_dist2: float, targets=None,
            interpolated=None, whole_map: bool = False, counters=None, pass_name: str = "rsm.gather"):
        """Gather indirect radiance for every G-buffer pixel.

        Parameters
        ----------
        gbuffer : renderers.gl.passes.gbuffer.GBuffer
        maps : RSMMaps
        pattern : SamplePattern
        min_dist2 : float, keyword-only
            Squared clamp distance of the 1/d^2 term, world units^2.
        targets : TargetSet, keyword-only, optional
            Render into these instead of the pass's own (e.g. a low-resolution gather).
        interpolated : moderngl.Texture, keyword-only, optional
            Output of :class:`RSMInterpolatePass`: its alpha-1 pixels are copied, not gathered.
        whole_map : bool, keyword-only
            ``pattern`` holds absolute map coordinates (:func:`renderers.rsm.pattern.whole_map_pattern`).
        counters : WorkCounters, keyword-only, optional
            Run the counted variant and collect its counts as pass ``pass_name``.

        Returns
        -------
        moderngl.Texture
            RGBA32F indirect radiance at the G-buffer size (GL orientation).
        """
        import moderngl

        ctx = self.gl.ctx
        consts = {"u_use_interpolated": int(interpolated is not None), "u_whole_map": int(bool(whole_map))}
        self.program, self.vao = self.variants.get(consts, counters=counters)
        self._upload_pattern(pattern)
        ts = targets or self.targets
        fbo = ts.ensure(gbuffer.width, gbuffer.height)
        fbo.use()
        ctx.enable_only(moderngl.NOTHING)
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        p = self.program
        unit = gbuffer.use(p, first_unit=0)
        units = {"u_rsm_flux": maps.flux, "u_rsm_normal": maps.normal, "u_rsm_position": maps.position}
        if interpolated is not None:
            units["u_interpolated"] = interpolated
        for i, (name, t) in enumerate(units.items(), start=unit):
            t.use(location=i)
            if name in p:
                p[name].value = i
        self._ssbo.bind_to_storage_buffer(0)
        if "u_rsm_view_proj" in p:  # folded whole-map sampling does not project
            p["u_rsm_view_proj"].write(mat_bytes(maps.light_view.view_proj))
        set_uniforms(p, {"u_sample_count": len(pattern.weights), "u_density": float(pattern.density),
                         "u_min_dist2": float(min_dist2)})
        with counted(counters, pass_name, GATHER_CLASSES):
            self.vao.render(moderngl.TRIANGLES, vertices=3)
        return ts.textures[0]
