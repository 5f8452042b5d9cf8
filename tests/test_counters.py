"""Work counters (renderers/gl/counters.py): validated against counts known by hand on tiny images."""
from __future__ import annotations

import types
import warnings

import numpy as np
import pytest

from renderers.gl.context import GLContext
from renderers.gl.counters import CountersUnavailableWarning, WorkCounters, counter_support, summarize_frame
from renderers.registry import create_renderer
from scenes.loader import load_scene

W, H = 32, 24


@pytest.fixture(scope="module")
def gl():
    return GLContext.shared()


@pytest.fixture(scope="module")
def cornell():
    return load_scene("cornell", size=(W, H))


def _covered(frame) -> int:
    return int((frame.aux["buffers"]["position"][..., 3] > 0).sum())


def test_direct_counts_by_hand(gl, cornell):
    """G-buffer: 4 lookups per fragment; shadow: hard = 1 tap per lit-frustum pixel, PCF radius 1.5 = 9 taps
    (offsets with x^2 + y^2 <= 2.75) on the same pixels; triangles = 2 scene draws; GL's own
    GL_PRIMITIVES_GENERATED = those + the one full-screen triangle of the direct pass."""
    r = create_renderer("direct", gl_context=gl)
    try:
        hard = r.render(cornell, config={"counters": True, "supersample": 1, "shadow": "hard"})
        pcf = r.render(cornell, config={"counters": True, "supersample": 1, "shadow": "pcf", "pcf_radius": 1.5})
    finally:
        r.close()
    h, p = hard.aux["counters"]["passes"]["direct"], pcf.aux["counters"]["passes"]["direct"]
    assert h["fragments"] == W * H
    assert h["lookups"]["gbuffer"] == 4 * W * H
    taps = h["lookups"]["shadow_map"]
    assert 0 < taps <= W * H
    assert p["lookups"]["shadow_map"] == 9 * taps
    assert hard.stats["work.triangles"] == 2 * cornell.triangle_count
    assert hard.stats["work.primitives"] == 2 * cornell.triangle_count + 1
    # bytes estimate: 16 B per G-buffer texel, 4 B per R32F shadow tap
    assert hard.stats["work.bytes_per_px"] == pytest.approx((4 * W * H * 16 + taps * 4) / (W * H))
    # texel fetches: texelFetch / NEAREST reads one texel per lookup
    assert hard.stats["work.texels_per_px"] == pytest.approx((4 * W * H + taps) / (W * H))


def test_lrsm_samples_by_hand_and_images_unchanged(gl, cornell):
    """max_steps = 1: exactly one sample per cone per covered pixel (Cornell has no glossy material);
    one layer: at most one moments lookup per sample and at most 3 facing lookups (one per axis the
    cone moves along) per moments lookup.  The counted image equals the uncounted one."""
    r = create_renderer("lrsm", gl_context=gl)
    try:
        knobs = {"supersample": 1, "max_steps": 1, "layers": 1, "cones": 9, "gather_scale": 1, "interleave": 1}
        f = r.render(cornell, config={**knobs, "counters": True}, capture_buffers=True)
        plain = r.render(cornell, config=knobs)
        full = r.render(cornell, config={"supersample": 1, "counters": True, "gather_scale": 1})
    finally:
        r.close()
    g = f.aux["counters"]["passes"]["lrsm.gather"]
    covered = _covered(f)
    assert g["samples"] == 9 * covered
    assert 0 < g["lookups"]["moments"] <= g["samples"]
    assert 0 < g["lookups"]["directional"] <= 3 * g["lookups"]["moments"]
    assert g["lookups"]["glossy"] == 0
    assert g["lookups"]["gbuffer"] == W * H + 3 * covered
    np.testing.assert_array_equal(f.images["total"], plain.images["total"])
    assert "work.fetches_per_px" not in plain.stats
    # the default marches many samples per cone
    assert full.stats["work.lrsm.gather.samples_per_px"] > 3 * f.stats["work.lrsm.gather.samples_per_px"]


def test_vct_lookups_per_sample(gl, cornell):
    """Lookups per voxel sample, by the structure of glsl/trace.frag's sample_voxels: isotropic 1; anisotropic
    3 (the texture each axis faces) with the plain dir^2 blend (opacity model projected_area); 4 with the
    occupancy models' renormalised blend (the default), which also reads the axis-occupancy texture to
    find the axes holding no surface; 6 with the spread blend, which reads both signs of every axis.  Every lookup counts itself
    (voxelLookup), so a blend that reads more is counted as reading more."""
    r = create_renderer("vct", gl_context=gl)
    base = {"supersample": 1, "counters": True, "resolution": 32}
    try:
        cases = {
            "iso": r.render(cornell, config={**base, "mipmap": "isotropic"}),
            "plain": r.render(cornell, config={**base, "opacity_model": "projected_area"}),
            "default": r.render(cornell, config=base),
            "projected": r.render(cornell, config={**base, "aniso_blend": "projected"}),
            "spread": r.render(cornell, config={**base, "aniso_blend": "spread"}),
        }
    finally:
        r.close()
    per = {"iso": 1, "plain": 3, "default": 4, "projected": 3, "spread": 6}
    for name, f in cases.items():
        c = f.aux["counters"]["passes"]["vct.trace"]
        assert c["samples"] > 0
        assert c["lookups"]["voxels"] == per[name] * c["samples"], name
        # texel fetches: a quadrilinear lookup of the 3-D mip chain reads 16 texels (plus the 1-texel G-buffer reads)
        assert c["texels"] == 16 * c["lookups"]["voxels"] + c["lookups"]["gbuffer"], name


def test_rsm_samples_are_the_pattern(gl, cornell):
    """Every covered pixel in the light's view walks the whole pattern: samples = pattern entries read."""
    r = create_renderer("rsm", gl_context=gl)
    try:
        f = r.render(cornell, config={"supersample": 1, "counters": True, "interpolate": False})
    finally:
        r.close()
    g = f.aux["counters"]["passes"]["rsm.gather"]
    n = int(f.config["samples"])
    assert g["samples"] == g["lookups"]["pattern"]
    assert g["samples"] % n == 0 and g["samples"] > 0


def test_sixty_four_bit_sums(gl):
    """The SSBO holds lo/hi words: a carry in the hi word reads back as 2^32."""
    wc = WorkCounters(gl)
    words = np.zeros(16, dtype=np.uint32)
    words[0], words[1] = 5, 1
    wc.buffer.write(words.tobytes())
    assert int(wc.read_raw()[0]) == 2 ** 32 + 5
    wc.release()


def test_summary_per_pixel():
    passes = {"a": {"fragments": 4, "samples": 8, "bytes": 64, "texels": 100, "lookups": {"gbuffer": 4, "x": 12}}}
    nested, flat = summarize_frame(passes, 4, triangles=10, primitives=11)
    assert flat["work.fetches_per_px"] == 4.0 and flat["work.samples_per_px"] == 2.0
    assert flat["work.texels_per_px"] == 25.0 and flat["work.a.texels_per_px"] == 25.0
    assert flat["work.bytes_per_px"] == 16.0 and flat["work.triangles"] == 10 and flat["work.primitives"] == 11
    assert nested["passes"]["a"]["lookups"]["x"] == 12


def test_support_names_missing_feature():
    old = types.SimpleNamespace(ctx=types.SimpleNamespace(version_code=410, extensions=set(), info={}))
    assert "GL_ARB_shader_storage_buffer_object" in counter_support(old)
    no_frag = types.SimpleNamespace(ctx=types.SimpleNamespace(version_code=450, extensions=set(),
                                                              info={"GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS": 0}))
    assert "GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS" in counter_support(no_frag)


def test_missing_capability_renders_without_counters(gl, cornell, monkeypatch):
    """A context without fragment SSBOs: a warning naming the feature, the same image, no work stats."""
    r = create_renderer("lrsm", gl_context=gl)
    try:
        knobs = {"supersample": 1, "max_steps": 2}
        plain = r.render(cornell, config=knobs)
        monkeypatch.setattr("renderers.gl.base.counter_support", lambda _gl: "GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS = 0")
        with pytest.warns(CountersUnavailableWarning, match="GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS"):
            f = r.render(cornell, config={**knobs, "counters": True})
    finally:
        r.close()
    np.testing.assert_array_equal(f.images["total"], plain.images["total"])
    assert not any(k.startswith("work.fetches") for k in f.stats)
    assert "GL_MAX_FRAGMENT_SHADER_STORAGE_BLOCKS" in f.aux["counters_error"]
    assert f.stats["triangles_rasterized"] > 0


# -- cost knobs of the LRSM gather (renderers/lrsm/config.py: interleave, axis_cutoff) ------------------------

def test_interleave_permutation_round_trip(gl):
    """De-interleave then re-interleave is the identity (odd size: padded sub-images), and the permuted
    image really is permuted: sub-image (0, 0) holds every second pixel of the source."""
    scene = load_scene("cornell", size=(33, 25))
    r = create_renderer("lrsm", gl_context=gl)
    try:
        r.render(scene, config={"supersample": 1, "max_steps": 1})
        g = r.gbuffer_pass.run(r.resources, scene.camera, width=33, height=25)
        src = np.frombuffer(g.position.read(), dtype=np.float32).reshape(25, 33, 4)
        gp = r.interleave_pass.deinterleave(g, 2)
        assert (gp.width, gp.height) == (34, 26)
        perm = np.frombuffer(gp.position.read(), dtype=np.float32).reshape(26, 34, 4)
        np.testing.assert_array_equal(perm[:13, :17], src[0::2, 0::2])
        np.testing.assert_array_equal(perm[:13, 17:33], src[0::2, 1::2])
        back = r.interleave_pass.reinterleave(gp.position, 2, 33, 25)
        np.testing.assert_array_equal(np.frombuffer(back.read(), dtype=np.float32).reshape(25, 33, 4), src)
    finally:
        r.close()


def test_interleave_is_unbiased_and_cheaper(gl, cornell):
    """interleave = 2 traces each side cone in one pixel of four with weight x4: without blur the image
    mean matches the full gather (within 3 %), with the blur the images agree closely, and the counted
    cone samples drop to (1 + 8/4) / 9 of the full gather's (Cornell: no glossy cone)."""
    r = create_renderer("lrsm", gl_context=gl)
    try:
        base = {"supersample": 1, "counters": True, "gather_scale": 1}
        full = r.render(cornell, config={**base, "blur": 0})
        inter = r.render(cornell, config={**base, "blur": 0, "interleave": 2})
        full_b = r.render(cornell, config={**base, "blur": 3})
        inter_b = r.render(cornell, config={**base, "blur": 3, "interleave": 2})
    finally:
        r.close()
    a, b = full.images["indirect"].mean(), inter.images["indirect"].mean()
    assert abs(b / a - 1) < 0.03
    assert not np.array_equal(full.images["indirect"], inter.images["indirect"])
    from harness.metrics import relmse

    assert relmse(full_b.images["indirect"], inter_b.images["indirect"]).value < 0.01
    s_full = full.aux["counters"]["passes"]["lrsm.gather"]["samples"]
    s_int = inter.aux["counters"]["passes"]["lrsm.gather"]["samples"]
    assert s_int / s_full == pytest.approx(3 / 9, rel=0.15)


def test_mip_dither_is_trilinear_in_expectation_at_half_the_texels(gl):
    """mip_filter = dither reads one mip level per lookup (floor or ceil of the sample's level with
    probability its fraction): 4 texels instead of trilinear's 8, counted so; without blur the image mean
    matches trilinear's within 2 % (opacity compositing is not linear, so not exactly); the textures'
    filter is trilinear again after the gather."""
    import moderngl

    scene = load_scene("cornell", size=(64, 48))
    r = create_renderer("lrsm", gl_context=gl)
    try:
        base = {"supersample": 1, "counters": True, "gather_scale": 1, "blur": 0}
        tri = r.render(scene, config=base)
        dit = r.render(scene, config={**base, "mip_filter": "dither"})
        filters = [t.filter for t in (r.rsm_pass.directional, r.rsm_pass.moments, r.rsm_pass.glossy)]
    finally:
        r.close()
    a, b = tri.images["indirect"].mean(), dit.images["indirect"].mean()
    assert abs(b / a - 1) < 0.02
    assert not np.array_equal(tri.images["indirect"], dit.images["indirect"])
    assert filters == [(moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)] * 3
    for frame, per_lookup in ((tri, 8), (dit, 4)):
        g = frame.aux["counters"]["passes"]["lrsm.gather"]
        lk = g["lookups"]
        layer_lookups = lk["moments"] + lk["directional"] + lk["glossy"]
        assert layer_lookups > 0
        assert g["texels"] == lk["gbuffer"] + per_lookup * layer_lookups + lk.get("solid", 0)
    lt = tri.aux["counters"]["passes"]["lrsm.gather"]["lookups"]["moments"]
    ld = dit.aux["counters"]["passes"]["lrsm.gather"]["lookups"]["moments"]
    assert ld == pytest.approx(lt, rel=0.1)  # the same samples read (layer skips see other levels' moments)


def _phase_spread(img):
    """RMS of each pixel's luminance about its 2x2 tile's mean, relative to the image mean (an interleave-2
    phase pattern raises it)."""
    y = img.mean(axis=2)
    h, w = (y.shape[0] // 2) * 2, (y.shape[1] // 2) * 2
    t = y[:h, :w].reshape(h // 2, 2, w // 2, 2)
    return float(np.sqrt(((t - t.mean(axis=(1, 3), keepdims=True)) ** 2).mean()) / y.mean())


def test_interleave_tile_filter_weighs_every_phase_alike(gl):
    """interleave_filter (default): a bilateral 2x2-phase tile filter at the gather resolution. Without any
    blur, the interleave-2 image's 2x2 phase pattern (measured 0.71 of the mean without the filter, 0.17 in
    the full gather) falls to near the full gather's (0.20), and so does its error against the full
    gather (relMSE 0.109 -> 0.005 at 96x96); the mean is kept."""
    from harness.metrics import relmse

    cornell = load_scene("cornell", size=(96, 96))  # the figures above are at this size
    r = create_renderer("lrsm", gl_context=gl)
    try:
        base = {"supersample": 1, "gather_scale": 1, "blur": 0}
        full = r.render(cornell, config=base).images["indirect"]
        on = r.render(cornell, config={**base, "interleave": 2}).images["indirect"]
        off = r.render(cornell, config={**base, "interleave": 2, "interleave_filter": False}).images["indirect"]
    finally:
        r.close()
    s_full, s_on, s_off = _phase_spread(full), _phase_spread(on), _phase_spread(off)
    assert s_off > 2.5 * s_full and s_on < 1.5 * s_full, (s_full, s_on, s_off)
    assert relmse(full, on).value < 0.2 * relmse(full, off).value
    assert abs(on.mean() / full.mean() - 1) < 0.02


def test_axis_cutoff_zero_is_lossless_and_fewer_lookups(gl):
    """axis_cutoff = 0 skips only axes the cone does not move along (weight exactly 0): the image equals
    a cutoff of -1 (never skip; below the knob's range, so set through the gather settings); a positive
    cutoff reads fewer facing texels."""
    import dataclasses

    from renderers.lrsm.passes import gather as gather_mod

    scene = load_scene("cornell-glossy", size=(W, H))
    r = create_renderer("lrsm", gl_context=gl)
    orig = gather_mod.GatherSettings.from_config
    try:
        zero = r.render(scene, config={"supersample": 1, "counters": True, "axis_cutoff": 0.0})
        cut = r.render(scene, config={"supersample": 1, "counters": True, "axis_cutoff": 0.3})
        gather_mod.GatherSettings.from_config = classmethod(
            lambda cls, cfg, diag: dataclasses.replace(orig(cfg, diag), axis_cutoff=-1.0))
        never = r.render(scene, config={"supersample": 1, "counters": True})
    finally:
        gather_mod.GatherSettings.from_config = orig
        r.close()
    np.testing.assert_array_equal(zero.images["indirect"], never.images["indirect"])
    d = lambda f: f.aux["counters"]["passes"]["lrsm.gather"]["lookups"]["directional"]  # noqa: E731
    assert d(cut) < d(zero) <= d(never)


def test_results_and_bench_rows_get_work_columns(gl, cornell):
    """The batch worker's extra counted frame fills ``stats.work.*`` of the job (the timed frame stays
    uncounted) and the bench row columns come from the same stats."""
    from harness.batch.worker import _add_work_counters
    from harness.perf.runner import work_columns

    r = create_renderer("direct", gl_context=gl)
    try:
        frame = r.render(cornell, config={"supersample": 1})
        assert "work.fetches_per_px" not in frame.stats
        job = types.SimpleNamespace(renderer="direct", knobs={"supersample": 1})
        _add_work_counters(r, cornell, job, frame)
    finally:
        r.close()
    assert frame.stats["work.fetches_per_px"] == pytest.approx(frame.aux["counters"]["fetches_per_px"])
    assert frame.stats["work.triangles"] == 2 * cornell.triangle_count
    cols = work_columns(frame.stats)
    assert cols["fetches_per_px"] == frame.stats["work.fetches_per_px"]
    assert cols["triangles_per_frame"] == 2 * cornell.triangle_count
    assert np.isnan(work_columns({})["fetches_per_px"])


def _axis_taps(cov: np.ndarray, radius: int, axis: int) -> int:
    """Hand count of one blur axis pass: every pixel reads its source and guide texel; a covered one then reads
    the guide of each in-bound tap and the source of each covered tap."""
    h, w = cov.shape
    total = 2 * h * w
    for i in range(-radius, radius + 1):
        shifted = np.zeros_like(cov)
        if axis == 1:  # horizontal: q = (x + i, y)
            lo, hi = max(0, -i), min(w, w - i)
            shifted[:, lo:hi] = True
            tap_cov = np.zeros_like(cov)
            tap_cov[:, lo:hi] = cov[:, lo + i:hi + i]
        else:
            lo, hi = max(0, -i), min(h, h - i)
            shifted[lo:hi, :] = True
            tap_cov = np.zeros_like(cov)
            tap_cov[lo:hi, :] = cov[lo + i:hi + i, :]
        total += int((cov & shifted).sum()) + int((cov & tap_cov).sum())
    return total


@pytest.mark.parametrize("radius", [1, 3])
def test_blur_lookups_by_hand(gl, radius):
    """The blur reads the G-buffer once per pixel (guide pass: position, and the normal where covered) and then
    one guide texel (normal + camera distance) per tap for its weights, plus the source of covered taps."""
    scene = load_scene("occluder", size=(W, H))  # has uncovered (background) pixels
    r = create_renderer("lrsm", gl_context=gl)
    try:
        f = r.render(scene, config={"counters": True, "blur": radius, "gather_scale": 1, "supersample": 1,
                                    "rsm_size": 64}, capture_buffers=True)
    finally:
        r.close()
    cov = f.aux["buffers"]["position"][..., 3] > 0
    assert 0 < cov.sum() < cov.size
    b = f.aux["counters"]["passes"]["lrsm.blur"]["lookups"]
    assert b["gbuffer"] == cov.size + int(cov.sum())
    assert b["guide"] + b["indirect"] == _axis_taps(cov, radius, 1) + _axis_taps(cov, radius, 0)


@pytest.mark.parametrize("cone, same", [("glossy", True), (0, False)])
def test_axis_cutoff_skips_axes_of_the_diffuse_cones_only(gl, monkeypatch, cone, same):
    """The glossy cone never skips an axis (a narrow lobe weighs a small axis more: with the cutoff on it,
    cornell-glossy lost 1.0-2.4 % relMSE): its image alone is the same bit for bit at cutoff 0.45 and 0,
    while a diffuse cone's image alone changes (the knob acts there)."""
    from renderers.lrsm.passes import gather as gather_mod

    orig = gather_mod.GatherPass.run

    def one_cone(self, gbuffer, rsm, settings, **kw):
        kw["only_cone"] = settings.cones if cone == "glossy" else cone
        return orig(self, gbuffer, rsm, settings, **kw)

    monkeypatch.setattr(gather_mod.GatherPass, "run", one_cone)
    scene = load_scene("cornell-glossy", size=(W, H))
    r = create_renderer("lrsm", gl_context=gl)
    try:
        # edge_regather 0: the full-resolution re-gather of edge pixels traces every cone (only_cone is the
        # gather pass's debug view), which would mix the other cones into the one-cone image
        imgs = [r.render(scene, config={"supersample": 1, "axis_cutoff": c, "edge_regather": 0.0}).images["indirect"]
                for c in (0.0, 0.45)]
    finally:
        r.close()
    assert imgs[0].max() > 0  # the cone gathers light
    assert np.array_equal(imgs[0], imgs[1]) is same
