"""Run a benchmark :class:`~harness.perf.suite.Suite`: one GL context, timed cases, table rows.

Every GL technique is created once per scene through
:func:`renderers.registry.create_renderer` on ONE :class:`GLContext` and
closed when the run moves to the next scene (so Sponza's textures are held by
one technique at a time).  Each case renders ``warmup`` discarded frames, then
timed frames (:func:`harness.perf.measure.measure_renderer`).  The Mitsuba
reference is timed per spp; the equal-quality curve places each technique's
error (``total.relmse`` of :func:`harness.comparison.compare_frames`, i.e.
:func:`harness.metrics.relmse` of the linear total images) on the
reference's error-vs-spp curve (:mod:`harness.equal_quality`).

Library code: no printing; progress goes through the ``progress`` callback.
"""
from __future__ import annotations

import math
import os
import platform
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from .measure import TOTAL, WALL, Measurement, measure_renderer, summarize
from .suite import BenchCase, EqualQualityCase, MitsubaCase, Suite

__all__ = ["BenchResult", "RunOptions", "run_suite", "case_row", "TECHNIQUE_BYTES_KEYS", "SHARED_PASSES",
           "WORK_COLUMNS", "work_columns"]

#: ``Frame.stats`` key holding the bytes of each technique's own indirect-light resources.
TECHNIQUE_BYTES_KEYS = {"lrsm": "lrsm_gpu_bytes", "vct": "voxel_bytes", "rsm": "rsm_bytes"}
#: Passes of the GL core every technique runs (renderers/gl/base.py), in frame order.
SHARED_PASSES = ("upload", "gbuffer", "shadow", "gbuffer_gather", "direct", "readback")
#: Seed of the equal-quality curve's first image (independent of the reference's seed 0).
EQ_CURVE_SEED = 1000


@dataclass(frozen=True)
class RunOptions:
    """How each case is timed.

    Attributes
    ----------
    warmup : int
        Discarded frames per case (shader compilation, allocation at a new size/config).
    repeats : int
        Most timed frames per case.
    min_repeats : int
        Fewest timed frames per case.
    case_budget_s : float or None
        Seconds after which a case stops at ``min_repeats`` timed frames.
    mitsuba_variant : str
        Mitsuba variant (``auto``, ``llvm_ad_rgb``, ``cuda_ad_rgb``, ``scalar_rgb``).
    mitsuba_repeats : int
        Timed renders per Mitsuba case.
    reference_cache : str or None
        Reference cache folder for the equal-quality reference (None = the default cache).
    counters : bool
        After a GL case's timed frames, render it once more with ``counters=true`` (untimed) and add
        the work columns (:func:`work_columns`) to its row.
    """

    warmup: int = 1
    repeats: int = 5
    min_repeats: int = 3
    case_budget_s: float | None = 6.0
    mitsuba_variant: str = "auto"
    mitsuba_repeats: int = 3
    reference_cache: str | None = None
    counters: bool = True


#: Row columns filled from a counted frame's ``Frame.stats`` (``renderers/gl/counters.py``).
WORK_COLUMNS = {"fetches_per_px": "work.fetches_per_px", "texels_per_px": "work.texels_per_px",
                "samples_per_px": "work.samples_per_px",
                "bytes_per_px": "work.bytes_per_px", "triangles_per_frame": "work.triangles",
                "primitives_per_frame": "work.primitives"}


def work_columns(stats: dict) -> dict:
    """The work columns of a row from a counted frame's stats (NaN where the frame has no counters):
    ``fetches_per_px, texels_per_px, samples_per_px, bytes_per_px, triangles_per_frame, primitives_per_frame`` and
    ``work.<pass>.fetches_per_px`` / ``work.<pass>.samples_per_px`` per counted pass."""
    out = {col: float(stats[k]) if k in stats else math.nan for col, k in WORK_COLUMNS.items()}
    out.update({k: float(v) for k, v in stats.items()
                if k.startswith("work.") and k.count(".") >= 2 and isinstance(v, (int, float))})
    return out


@dataclass
class BenchResult:
    """Everything a run measured.

    Attributes
    ----------
    rows : list of dict
        One row per technique case (see :func:`case_row`).
    cases : list of BenchCase
        The case of each row (same order).
    measurements : dict
        Case key -> :class:`~harness.perf.measure.Measurement` (frames dropped).
    mitsuba : list of dict
        One row per Mitsuba case: seconds per spp of the total (one-bounce) image.
    equal_quality : list of dict
        One row per technique on each curve: error, equal-quality spp, seconds, speed-up.
    curves : list of dict
        The error-vs-spp curves (``SppCurve.to_dict()`` plus scene and size).
    derived : list of Derived
        Filled by :func:`harness.perf.derived.derive_all` (ratios, exponents).
    environment : dict
        GL renderer, Mitsuba variant, CPU, Python, start/end time, wall seconds.
    notes : list of str
        Skipped groups and other caveats.
    """

    rows: list = field(default_factory=list)
    cases: list = field(default_factory=list)
    measurements: dict = field(default_factory=dict)
    mitsuba: list = field(default_factory=list)
    equal_quality: list = field(default_factory=list)
    curves: list = field(default_factory=list)
    derived: list = field(default_factory=list)
    environment: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)


def case_row(case: BenchCase, m: Measurement, *, triangles: int) -> dict:
    """The table row of one case: identity, total/wall median + IQR + MAD, per-pass medians and IQRs, memory.

    Columns: ``technique, scene, size, width, height, pixels, triangles, knobs, groups, repeats,
    total_ms, total_q1_ms, total_q3_ms, total_iqr_ms, total_mad_ms, total_min_ms, wall_ms, wall_iqr_ms,
    warmup_ms, gpu_mb, technique_mb, pass.<name>_ms, pass.<name>_iqr_ms`` (milliseconds; MB = 1e6 bytes).
    """
    t, w = m.passes[TOTAL], m.passes[WALL]
    st = m.stats
    tech_key = TECHNIQUE_BYTES_KEYS.get(case.technique)
    tech_bytes = st.get(tech_key) if tech_key else 0
    row = {
        "technique": case.technique, "scene": case.scene_label, "size": case.size_text,
        "width": case.size[0], "height": case.size[1], "pixels": case.pixels, "triangles": int(triangles),
        "knobs": case.knob_text, "groups": " ".join(case.groups), "repeats": t.n,
        "total_ms": t.median, "total_q1_ms": t.q1, "total_q3_ms": t.q3, "total_iqr_ms": t.iqr, "total_mad_ms": t.mad,
        "total_min_ms": t.min,
        "wall_ms": w.median, "wall_iqr_ms": w.iqr,
        "warmup_ms": sum(m.warmup_ms),
        "gpu_mb": st.get("gpu_bytes", math.nan) / 1e6 if "gpu_bytes" in st else math.nan,
        "technique_mb": (tech_bytes / 1e6) if tech_bytes is not None else math.nan,
    }
    for name, s in m.passes.items():
        if name in (TOTAL, WALL):
            continue
        row[f"pass.{name}_ms"] = s.median
        row[f"pass.{name}_iqr_ms"] = s.iqr
    return row


class _Scenes:
    """Scenes loaded once per (name, subdivision) and resized by camera only (Sponza loads in ~7-14 s)."""

    def __init__(self):
        self._base: dict = {}

    def get(self, name: str, size: tuple, subdivide: int = 0):
        from scenes import load_scene

        from .geometry import subdivide_scene

        key = (name, int(subdivide))
        if key not in self._base:
            base = self._base.get((name, 0))
            if base is None:
                base = load_scene(name)
                self._base[(name, 0)] = base
            if subdivide:
                self._base[key] = subdivide_scene(base, subdivide)
        sc = self._base[key]
        return sc.with_camera(sc.camera.with_size(int(size[0]), int(size[1])))

    def drop(self, name: str) -> None:
        for k in [k for k in self._base if k[0] == name]:
            del self._base[k]


def _environment(gl) -> dict:
    from harness.provenance import cpu_description

    env = {"gl_renderer": gl.renderer_string, "gl_vendor": getattr(gl, "vendor_string", ""),
           "gl_software": bool(gl.is_software), "python": platform.python_version(),
           "machine": platform.machine(), "processor": platform.processor() or platform.machine(),
           "cpu": cpu_description(),  # llvmpipe's cost ratios move with the CPU model (docs/BENCHMARKS.md)
           "cpu_count": os.cpu_count(), "platform": platform.platform()}
    try:
        env["load_average_start"] = list(os.getloadavg())
    except OSError:
        pass
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
        if rev.returncode == 0:
            env["git_commit"] = rev.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return env


def run_suite(suite: Suite, *, options: RunOptions = RunOptions(), gl_context=None,
              progress: Callable[[str], None] | None = None,
              clock: Callable[[], float] = time.perf_counter) -> BenchResult:
    """Measure every case of ``suite``.

    Parameters
    ----------
    suite : Suite
    options : RunOptions, keyword-only
    gl_context : GLContext, keyword-only, optional
        The one context of the run (default: a new one, released at the end).
    progress : callable, keyword-only, optional
        ``progress(message)`` before and after each case.
    clock : callable, keyword-only
        Seconds counter.

    Returns
    -------
    BenchResult
        Rows, measurements, Mitsuba rows, equal-quality rows (``derived`` still empty).
    """
    from renderers.gl.context import GLContext
    from renderers.registry import create_renderer

    say = progress or (lambda _msg: None)
    own_gl = gl_context is None
    gl = gl_context or GLContext()
    res = BenchResult(notes=list(suite.notes))
    res.environment = _environment(gl)
    t_start = clock()
    res.environment["started"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    scenes = _Scenes()
    renderers: dict = {}
    current_scene = None
    eq_frames: dict = {}  # (scene, size) -> {technique: (frame, total_ms)} for default-knob cases
    eq_keys = {(e.scene, tuple(e.size)) for e in suite.equal_quality}
    try:
        for i, case in enumerate(suite.cases, 1):
            if case.scene != current_scene:
                for r in renderers.values():
                    r.close()
                renderers.clear()
                if current_scene is not None and current_scene != case.scene:
                    scenes.drop(current_scene)
                current_scene = case.scene
            scene = scenes.get(case.scene, case.size, case.subdivide)
            r = renderers.get(case.technique)
            if r is None:
                r = renderers[case.technique] = create_renderer(case.technique, gl_context=gl)
            cfg = r.make_config(case.knob_dict(), source=f"bench case {case.label}")
            keep = (not case.knobs and not case.subdivide and (case.scene, tuple(case.size)) in eq_keys)
            say(f"[{i}/{len(suite.cases)}] {case.label} ...")
            t0 = clock()
            m = measure_renderer(lambda: r.render(scene, config=cfg), warmup=options.warmup,
                                 repeats=options.repeats, min_repeats=options.min_repeats,
                                 budget_s=options.case_budget_s, keep_frame=keep, clock=clock)
            if keep:
                eq_frames.setdefault((case.scene, tuple(case.size)), {})[case.technique] = (m.frame, m.total.median)
                m.frame = None
            res.measurements[case.key] = m
            row = case_row(case, m, triangles=scene.triangle_count)
            if options.counters and "counters" in getattr(r.Config, "__dataclass_fields__", {}):
                import warnings

                from renderers.gl.counters import CountersUnavailableWarning

                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", CountersUnavailableWarning)
                    counted = r.render(scene, config={**case.knob_dict(), "counters": True})
                row.update(work_columns(counted.stats))
                if counted.aux.get("counters_error"):
                    res.notes.append(f"{case.label}: {counted.aux['counters_error']}")
            res.rows.append(row)
            res.cases.append(case)
            say(f"[{i}/{len(suite.cases)}] {case.label}: {m.total.median:.1f} ms (IQR {m.total.iqr:.1f}, "
                f"n={m.repeats}) in {clock() - t0:.1f} s")
        for r in renderers.values():
            r.close()
        renderers.clear()
        if current_scene is not None:
            scenes.drop(current_scene)
        for mc in suite.mitsuba:
            say(f"mitsuba {mc.scene} {mc.size[0]}x{mc.size[1]} {mc.spp} spp ...")
            res.mitsuba.append(_time_mitsuba(mc, scenes, options))
            say(f"mitsuba {mc.scene}: {res.mitsuba[-1]['ms_per_spp']:.2f} ms/spp")
        for ec in suite.equal_quality:
            say(f"equal quality {ec.scene} {ec.size[0]}x{ec.size[1]} (curve to {ec.max_spp} spp) ...")
            rows, curve = _equal_quality(ec, scenes, options, eq_frames.get((ec.scene, tuple(ec.size)), {}))
            res.equal_quality.extend(rows)
            res.curves.append(curve)
    finally:
        for r in renderers.values():
            r.close()
        if own_gl:
            gl.release()
    res.environment["finished"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    res.environment["wall_s"] = clock() - t_start
    try:
        res.environment["load_average_end"] = list(os.getloadavg())
    except OSError:
        pass
    return res


def _time_mitsuba(mc: MitsubaCase, scenes: _Scenes, options: RunOptions) -> dict:
    """Seconds per spp of the reference's total (one-bounce) image, after a discarded warm-up render.

    The warm-up uses the case's own spp, so scene building and every kernel the timed renders
    run (Dr.Jit compiles per launch shape) are done before the clock starts.
    """
    from harness.equal_quality import render_seconds
    from renderers.registry import create_renderer

    scene = scenes.get(mc.scene, mc.size)
    with create_renderer("mitsuba") as r:
        cfg = {"spp": mc.spp, "seed": 0, "variant": options.mitsuba_variant}
        t0 = time.perf_counter()
        r.render(scene, config=cfg)
        warm_s = time.perf_counter() - t0
        secs, walls, device = [], [], ""
        for k in range(max(1, options.mitsuba_repeats)):
            t0 = time.perf_counter()
            fr = r.render(scene, config={"spp": mc.spp, "seed": 1 + k, "variant": options.mitsuba_variant})
            walls.append(time.perf_counter() - t0)
            secs.append(render_seconds(fr))
            device = fr.device
    s, w = summarize(secs), summarize(walls)
    return {"scene": mc.scene, "size": f"{mc.size[0]}x{mc.size[1]}", "pixels": mc.size[0] * mc.size[1],
            "triangles": scene.triangle_count, "spp": mc.spp, "variant": device, "repeats": s.n,
            "total_image_s": s.median, "total_image_iqr_s": s.iqr, "ms_per_spp": s.median / mc.spp * 1e3,
            "wall_s": w.median, "warmup_s": warm_s,
            "msamples_per_s": mc.size[0] * mc.size[1] * mc.spp / s.median / 1e6 if s.median > 0 else math.nan}


def _equal_quality(ec: EqualQualityCase, scenes: _Scenes, options: RunOptions, frames: dict) -> tuple[list, dict]:
    from harness.equal_quality import equal_quality, measure_spp_curve
    from harness.metrics import relmse
    from harness.references import get_reference

    scene = scenes.get(ec.scene, ec.size)
    ref, prov, hit = get_reference(scene, spp=ec.reference_spp, seed=0, variant=options.mitsuba_variant,
                                   cache_dir=options.reference_cache)
    curve = measure_spp_curve(scene, ref, max_spp=ec.max_spp, seed=EQ_CURVE_SEED, variant=options.mitsuba_variant)
    rows = []
    for tech, (frame, total_ms) in frames.items():
        # the metric of compare_frames' ``total.relmse`` and of the curve, called directly (the full
        # comparison would also need FLIP and colour-science, which the GPU machines lack)
        err = float(relmse(ref.images["total"], frame.images["total"]).value)
        eq = equal_quality(curve, err, total_ms / 1e3)
        rows.append({"scene": ec.scene, "size": f"{ec.size[0]}x{ec.size[1]}", "technique": tech,
                     "relmse": err, "frame_s": total_ms / 1e3, **eq.columns(),
                     "reference_spp": ec.reference_spp, "reference_cached": bool(hit), "curve_cap": ec.max_spp,
                     "variant": curve.device})
    cd = curve.to_dict()
    cd.update({"scene": ec.scene, "size": f"{ec.size[0]}x{ec.size[1]}", "reference_spp": ec.reference_spp})
    return rows, cd
