"""``lrsm bench``: statistics, exponent fitting, suite construction, subdivision, and a tiny real run.

No timing assertions: the measured numbers depend on the machine's load.  Timing logic is
checked with a fake clock and fake frames; the real run checks structure (every pass summarised,
finite positive medians, files written), never speed.
"""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from harness.perf.derived import derive_all, dominant_pass, fit_exponent, indirect_ms, ratio
from harness.perf.geometry import subdivide_mesh, subdivide_scene
from harness.perf.measure import TOTAL, WALL, measure_renderer, summarize
from harness.perf.suite import BenchCase, build_suite
from scenes.errors import ConfigError


# -- statistics ---------------------------------------------------------------------------------------
def test_summarize_order_statistics_and_robust_spread():
    s = summarize([4.0, 1.0, 100.0, 3.0, 2.0])
    assert s.n == 5 and s.median == 3.0
    assert (s.q1, s.q3, s.iqr) == (2.0, 4.0, 2.0)  # the 100 ms outlier moves neither
    assert s.mad == 1.0  # |x - 3| = 1, 2, 97, 0, 1 -> median 1
    assert (s.min, s.max) == (1.0, 100.0)
    assert s.relative_spread == pytest.approx(2.0 / 3.0)


def test_summarize_two_values_interpolates_quartiles():
    s = summarize([10.0, 20.0])
    assert s.median == 15.0 and s.q1 == 12.5 and s.q3 == 17.5 and s.iqr == 5.0 and s.mad == 5.0


@pytest.mark.parametrize("bad", [[], [1.0, float("nan")], [float("inf")]])
def test_summarize_rejects_empty_and_non_finite(bad):
    with pytest.raises(ValueError):
        summarize(bad)


# -- exponent fitting ---------------------------------------------------------------------------------
def test_fit_exponent_exact_power_law():
    x = [100.0, 400.0, 1600.0, 6400.0]
    e = fit_exponent(x, [3.0 * v ** 1.5 for v in x])
    assert e.exponent == pytest.approx(1.5, abs=1e-12)
    assert math.exp(e.intercept) == pytest.approx(3.0, rel=1e-9)
    assert e.r2 == pytest.approx(1.0) and e.n == 4
    assert e.predict(900.0) == pytest.approx(3.0 * 900.0 ** 1.5, rel=1e-9)


def test_fit_exponent_noisy_data_recovers_slope_and_reports_imperfect_fit():
    rng = np.random.default_rng(7)
    x = np.geomspace(1e3, 1e6, 12)
    t = 0.02 * x ** 0.8 * np.exp(rng.normal(0.0, 0.1, x.size))
    e = fit_exponent(x, t)
    assert abs(e.exponent - 0.8) < 0.05
    assert 0.95 < e.r2 < 1.0


def test_fit_exponent_fixed_cost_flattens_the_slope():
    # t = fixed + per-pixel: the exponent of the total is below 1 and rises towards 1 with size
    small = fit_exponent([1e3, 4e3], [1000.0 + 0.1 * v for v in (1e3, 4e3)])
    large = fit_exponent([1e6, 4e6], [1000.0 + 0.1 * v for v in (1e6, 4e6)])
    assert small.exponent < 0.3 < 0.9 < large.exponent < 1.0


def test_fit_exponent_matches_numpy_polyfit():
    x = [5.0, 9.0, 16.0]
    t = [800.0, 1050.0, 1300.0]
    slope, icpt = np.polyfit(np.log(x), np.log(t), 1)
    e = fit_exponent(x, t)
    assert e.exponent == pytest.approx(slope, rel=1e-10) and e.intercept == pytest.approx(icpt, rel=1e-10)


@pytest.mark.parametrize("x,t", [([1.0], [2.0]), ([3.0, 3.0], [1.0, 2.0]), ([1.0, 2.0], [0.0, 1.0]),
                                 ([-1.0, 2.0], [1.0, 1.0]), ([1.0, 2.0], [1.0]), ([1.0, 2.0], [1.0, float("nan")])])
def test_fit_exponent_rejects_degenerate_input(x, t):
    with pytest.raises(ValueError):
        fit_exponent(x, t)


def test_ratio_is_nan_for_missing_or_non_positive_denominator():
    assert ratio(6.0, 3.0) == 2.0
    for a, b in [(1.0, 0.0), (1.0, -2.0), (float("nan"), 1.0), (None, 1.0), (1.0, float("inf"))]:
        assert math.isnan(ratio(a, b))


# -- measuring with a fake renderer and a fake clock -----------------------------------------------
class _FakeFrame:
    def __init__(self, timings, stats=None):
        self.timings_ms = timings
        self.stats = stats or {"gpu_bytes": 123}
        self.device = "fake"


class _Script:
    """render() returns the next scripted frame and advances a fake clock by its wall time."""

    def __init__(self, frames, wall_s):
        self.frames, self.wall_s, self.now, self.calls = list(frames), list(wall_s), 0.0, 0

    def clock(self):
        return self.now

    def render(self):
        f = self.frames[self.calls]
        self.now += self.wall_s[self.calls]
        self.calls += 1
        return f


def test_measure_discards_warmup_and_summarises_each_pass():
    frames = [_FakeFrame({"a": 999.0, "b": 999.0})] + [_FakeFrame({"a": a, "b": 1.0}) for a in (10.0, 30.0, 20.0)]
    s = _Script(frames, [5.0, 0.011, 0.031, 0.021])
    m = measure_renderer(s.render, warmup=1, repeats=3, min_repeats=3, clock=s.clock)
    assert s.calls == 4 and m.repeats == 3
    assert m.warmup_ms == [pytest.approx(5000.0)]
    assert m.passes["a"].median == 20.0 and m.passes["b"].median == 1.0
    assert m.samples[TOTAL] == [11.0, 31.0, 21.0]
    assert m.passes[TOTAL].median == 21.0 and m.passes[TOTAL].iqr == pytest.approx(10.0)
    assert m.passes[WALL].median == pytest.approx(21.0)
    assert list(m.passes)[:2] == ["a", "b"] and m.stats == {"gpu_bytes": 123} and m.frame is None


def test_measure_budget_stops_at_min_repeats():
    frames = [_FakeFrame({"a": 1.0})] * 10
    s = _Script(frames, [2.0] * 10)  # every frame takes 2 s; budget 3 s
    m = measure_renderer(s.render, warmup=1, repeats=8, min_repeats=2, budget_s=3.0, clock=s.clock)
    assert m.repeats == 2 and s.calls == 3
    s2 = _Script(frames, [0.1] * 10)
    m2 = measure_renderer(s2.render, warmup=1, repeats=8, min_repeats=2, budget_s=3.0, clock=s2.clock,
                          keep_frame=True)
    assert m2.repeats == 8 and s2.calls == 9 and m2.frame is frames[0]


def test_measure_pass_missing_in_some_frames_counts_zero():
    frames = [_FakeFrame({"a": 1.0}), _FakeFrame({"a": 1.0, "late": 4.0}), _FakeFrame({"a": 1.0})]
    s = _Script(frames, [0.1] * 3)
    m = measure_renderer(s.render, warmup=0, repeats=3, min_repeats=3, clock=s.clock)
    assert m.samples["late"] == [0.0, 4.0, 0.0] and m.passes["late"].median == 0.0


@pytest.mark.parametrize("kw", [{"warmup": -1}, {"repeats": 0}, {"min_repeats": 0}])
def test_measure_rejects_bad_counts(kw):
    with pytest.raises(ValueError):
        measure_renderer(lambda: None, **kw)


# -- subdivided scenes -------------------------------------------------------------------------------
def _area(mesh) -> float:
    p = mesh.positions.astype(np.float64)[mesh.faces.astype(np.int64)]
    return float(0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum())


def test_subdivision_keeps_surface_and_multiplies_triangles():
    from scenes import load_scene

    sc = load_scene("cornell", size=(32, 18))
    sub = subdivide_scene(sc, 2)
    assert sub.triangle_count == 16 * sc.triangle_count
    assert sub.name == "cornell+sub2"
    for a, b in zip(sc.meshes, sub.meshes):
        assert _area(b) == pytest.approx(_area(a), rel=1e-5)
        np.testing.assert_allclose(b.positions.min(0), a.positions.min(0), atol=1e-6)
        np.testing.assert_allclose(b.positions.max(0), a.positions.max(0), atol=1e-6)
        assert sorted(set(b.material_ids.tolist())) == sorted(set(a.material_ids.tolist()))
        # winding kept: child face normals point the parent's way
        pa = a.positions[a.faces]
        na = np.cross(pa[:, 1] - pa[:, 0], pa[:, 2] - pa[:, 0])
        pb = b.positions[b.faces]
        nb = np.cross(pb[:, 1] - pb[:, 0], pb[:, 2] - pb[:, 0])
        parent = np.repeat(na, 16, axis=0)
        assert np.all(np.einsum("ij,ij->i", parent, nb) > 0)
    assert subdivide_scene(sc, 0) is sc
    with pytest.raises(ValueError):
        subdivide_mesh(sc.meshes[0], 99)


# -- suite --------------------------------------------------------------------------------------------
def test_default_suite_shares_cases_between_groups_and_checks_knobs():
    s = build_suite()
    keys = [c.key for c in s.cases]
    assert len(keys) == len(set(keys))
    base = [c for c in s.cases if c.technique == "lrsm" and not c.knobs and not c.subdivide
            and c.scene == "cornell" and c.size == (160, 90)]
    assert len(base) == 1
    assert {"resolution", "sweep:cones", "sweep:layers", "sweep:rsm_size", "triangles"} <= set(base[0].groups)
    cones = sorted(dict(c.knobs).get("cones", 9) for c in s.cases if "sweep:cones" in c.groups)
    assert cones == [5, 9, 16]
    from harness.perf.suite import SUBDIVISION_LEVELS

    assert {c.subdivide for c in s.cases if c.technique == "vct" and "triangles" in c.groups} == {0, *SUBDIVISION_LEVELS}
    sponza = [c for c in s.cases if c.scene == "sponza"]
    assert {c.technique for c in sponza} == {"direct", "rsm", "vct", "lrsm"}
    # scene order: every cornell case before every sponza case (one upload per technique per scene)
    scenes = [c.scene for c in s.cases]
    assert scenes.index("sponza") > max(i for i, x in enumerate(scenes) if x == "cornell")
    assert s.equal_quality[0].reference_spp >= 4 * s.equal_quality[0].max_spp


def test_suite_without_large_scene_notes_it():
    s = build_suite(quick=True, large_scene_available=False)
    assert all(c.scene == "cornell" for c in s.cases)
    assert any("sponza" in n for n in s.notes)


def test_suite_rejects_unknown_technique_and_sweep_knob(monkeypatch):
    with pytest.raises(ConfigError, match="--techniques.*unknown renderer 'voxels'") as exc:
        build_suite(techniques=["lrsm", "voxels"])
    assert exc.value.key == "voxels" and exc.value.fix
    with pytest.raises(ConfigError, match="Mitsuba reference.*--mitsuba"):
        build_suite(techniques=["lrsm", "mitsuba"])
    import harness.perf.suite as suite_mod

    monkeypatch.setattr(suite_mod, "SWEEPS", {"lrsm": {"cone_count": (5, 9)}})
    with pytest.raises(ConfigError, match="cone_count"):
        build_suite()


# -- derived figures from synthetic rows ---------------------------------------------------------------
def _row(case, total, passes):
    r = {"technique": case.technique, "scene": case.scene_label, "size": case.size_text, "pixels": case.pixels,
         "triangles": 34 * 4 ** case.subdivide, "total_ms": total}
    r.update({f"pass.{k}_ms": v for k, v in passes.items()})
    return r


def test_derive_all_ratios_and_exponents():
    cases, rows = [], []
    for w, h in ((160, 90), (320, 180), (640, 360)):
        px = w * h
        g = 1e-3 * px ** 0.9  # lrsm gather follows pixels^0.9
        for t, total, passes in (("lrsm", 2 * (100 + g), {"shadow": 100.0, "lrsm.gather": 100 + 2 * g - 100}),
                                 ("vct", 100 + g, {"shadow": 50.0, "vct.trace": 50 + g}),
                                 ("direct", 10.0, {"shadow": 10.0})):
            c = BenchCase(t, "cornell", (w, h), groups=("resolution",))
            cases.append(c)
            rows.append(_row(c, total, passes))
    for n, ms in ((5, 500.0), (16, 500.0 * (16 / 5) ** 0.6)):
        c = BenchCase("lrsm", "cornell", (160, 90), (("cones", n),), groups=("sweep:cones",))
        cases.append(c)
        rows.append(_row(c, ms, {"lrsm.gather": ms}))
    d = derive_all(cases, rows)
    by = {(x.name, x.scope): x for x in d}
    assert by[("lrsm/vct frame time", "cornell 320x180")].value == pytest.approx(2.0)
    assert by[("lrsm - direct frame time", "cornell 160x90")].value == pytest.approx(rows[0]["total_ms"] - 10.0)
    vct_pass = [x for x in d if x.name == "exponent vs pixels" and x.scope.startswith("vct.* passes")]
    assert len(vct_pass) == 1
    direct = [x for x in d if x.name == "exponent vs pixels" and x.scope.startswith("direct total")]
    assert direct[0].value == pytest.approx(0.0, abs=1e-12)
    cones = [x for x in d if x.name == "exponent vs cones" and "total" in x.scope]
    assert len(cones) == 1 and cones[0].value == pytest.approx(0.6, abs=1e-9)  # 9 is missing: two points
    dom = [x for x in d if x.name == "dominant pass share" and x.scope.startswith("lrsm")]
    assert dom and "lrsm.gather" in dom[0].detail


def test_indirect_ms_and_dominant_pass():
    r = {"pass.shadow_ms": 10.0, "pass.lrsm.gather_ms": 30.0, "pass.lrsm.gather_iqr_ms": 99.0,
         "pass.lrsm.blur_ms": 10.0}
    assert indirect_ms(r, "lrsm") == 40.0
    assert math.isnan(indirect_ms(r, "vct"))
    assert dominant_pass(r) == ("lrsm.gather", pytest.approx(0.6))


# -- a tiny real run (GL + Mitsuba); checks structure, never speed -------------------------------------
def test_tiny_run_writes_tables_and_plots(tmp_path, reference_cache):
    from harness.perf.plots import write_plots
    from harness.perf.runner import RunOptions, run_suite
    from harness.perf.suite import EqualQualityCase, MitsubaCase, Suite
    from harness.perf.tables import main_table, write_outputs

    cases = (BenchCase("direct", "cornell", (32, 18), groups=("resolution", "triangles")),
             BenchCase("direct", "cornell", (48, 27), groups=("resolution",)),
             BenchCase("lrsm", "cornell", (32, 18), (("layers", 2),), groups=("sweep:layers",)),
             BenchCase("lrsm", "cornell", (32, 18), groups=("resolution", "sweep:layers")),
             BenchCase("direct", "cornell", (32, 18), subdivide=1, groups=("triangles",)))
    suite = Suite(cases=cases, mitsuba=(MitsubaCase("cornell", (32, 18), 4),),
                  equal_quality=(EqualQualityCase("cornell", (32, 18), 4, 16),))
    opts = RunOptions(warmup=1, repeats=2, min_repeats=2, case_budget_s=None, mitsuba_repeats=1,
                      reference_cache=str(reference_cache))
    msgs = []
    res = run_suite(suite, options=opts, progress=msgs.append)
    res.derived = derive_all(res.cases, res.rows, mitsuba=res.mitsuba, equal_quality=res.equal_quality)
    assert len(res.rows) == len(cases) and len(msgs) >= 2 * len(cases)
    lr = res.rows[3]
    assert lr["technique"] == "lrsm" and lr["repeats"] == 2
    for k in ("pass.lrsm.gather_ms", "pass.lrsm.layers_ms", "pass.shadow_ms", "pass.gbuffer_ms"):
        assert lr[k] > 0
    assert lr["total_ms"] > lr["pass.lrsm.gather_ms"]
    assert lr["gpu_mb"] > lr["technique_mb"] > 0
    assert res.rows[4]["triangles"] == 4 * res.rows[0]["triangles"]
    for r in res.rows:
        assert math.isfinite(r["total_ms"]) and r["total_ms"] > 0 and r["total_q3_ms"] >= r["total_q1_ms"]
        assert r["wall_ms"] >= r["total_ms"] * 0.5  # the summed passes happen inside the render() call
    m = res.mitsuba[0]
    assert m["spp"] == 4 and m["ms_per_spp"] > 0 and m["variant"]
    eq = {e["technique"]: e for e in res.equal_quality}
    assert set(eq) == {"direct", "lrsm"}
    assert eq["lrsm"]["relmse"] < eq["direct"]["relmse"]  # indirect light helps (direct lacks one bounce)
    names = {d.name for d in res.derived}
    assert {"lrsm/direct frame time", "exponent vs pixels", "exponent vs layers", "mitsuba ms per spp",
            "equal-quality speed-up over mitsuba"} <= names
    paths = write_outputs(res, tmp_path / "out")
    plots = write_plots(res, tmp_path / "out")
    with open(paths["bench.csv"], newline="") as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == len(cases) and float(table[3]["total_ms"]) == pytest.approx(lr["total_ms"])
    rec = json.loads(paths["bench.json"].read_text())
    assert len(rec["cases"][3]["samples_ms"]["total"]) == 2
    assert rec["environment"]["gl_renderer"]
    assert rec["environment"]["cpu"].endswith("logical cores)")  # the CPU model: llvmpipe's ratios depend on it
    assert {"scaling_pixels.png", "passes.png", "sweeps.png", "triangles.png", "equal_quality.png"} <= set(plots)
    for p in plots.values():
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "lrsm" in main_table(res.rows) and "summary.md" in paths


def test_cli_parses_sizes_and_rejects_bad_ones():
    from harness.cli import build_parser
    from harness.commands.bench import parse_sizes

    assert parse_sizes("160x90, 320x180") == [(160, 90), (320, 180)]
    with pytest.raises(ConfigError, match="--sizes"):
        parse_sizes("160x90,big")
    parser, handlers = build_parser()
    args = parser.parse_args(["bench", "--quick", "--repeats", "2", "--sizes", "64x36"])
    assert "bench" in handlers and args.quick and args.repeats == 2


def test_suite_large_scene_sizes_and_eq_size_must_be_measured():
    s = build_suite(sizes=[(320, 180), (1280, 720)], large_sizes=[(1280, 720)], sweeps=False, triangles=False,
                    eq_scene="sponza", eq_size=(1280, 720))
    assert {c.size for c in s.cases if c.scene == "sponza"} == {(1280, 720)}
    assert s.equal_quality[0].scene == "sponza" and s.equal_quality[0].size == (1280, 720)
    with pytest.raises(ConfigError, match="--eq-size"):
        build_suite(sizes=[(160, 90)], eq_size=(640, 360))


def test_equal_quality_error_is_compare_frames_total_relmse():
    from harness.comparison import compare_frames
    from harness.metrics import relmse
    from renderers.frame import Frame

    rng = np.random.default_rng(3)
    ref_img = rng.uniform(0.0, 2.0, (12, 16, 3)).astype(np.float32)
    tst_img = np.clip(ref_img + rng.normal(0.0, 0.1, ref_img.shape), 0.0, None).astype(np.float32)
    z = np.zeros_like(ref_img)
    ref = Frame(images={"direct": z, "indirect": ref_img, "total": ref_img})
    tst = Frame(images={"direct": z, "indirect": tst_img, "total": tst_img})
    full = compare_frames(ref, tst, exposure=1.0, flip=False, components=("total",), noise_floor=False)
    assert relmse(ref_img, tst_img).value == pytest.approx(full.metrics["total.relmse"], rel=1e-12)


def test_tables_csv_union_of_columns_and_markdown_escaping():
    from harness.perf.tables import csv_text, format_table

    rows = [{"a": 1, "b": 2.5}, {"a": 3, "c": "x|y"}]
    parsed = list(csv.DictReader(csv_text(rows).splitlines()))
    assert [list(r) for r in parsed] == [["a", "b", "c"]] * 2
    assert parsed[1] == {"a": "3", "b": "", "c": "x|y"}
    cols = (("a", "A", "{:d}"), ("b", "B", "{:.1f}"), ("c", "C", "{}"))
    md = format_table(rows + [{"a": 4, "b": float("nan")}], cols, markdown=True).splitlines()
    assert md[0] == "| A | B | C |" and md[3] == "| 3 |  | x\\|y |" and md[4] == "| 4 | n/a |  |"
    text = format_table(rows, cols).splitlines()
    assert text[0].split() == ["A", "B", "C"] and text[2].split() == ["1", "2.5"]


def test_interleaved_ratios_cancel_a_load_swing():
    """A machine slowdown that hits rounds 3-5 changes the frame times 3x but not the interleaved ratio;
    timed one technique after the other, the same slowdown makes the ratio wrong."""
    from harness.perf.interleaved import cost_ratios, interleaved_frames, sequential_frames
    from renderers.frame import Frame

    clock = {"n": 0}
    img = np.zeros((2, 2, 3), np.float32)

    def tech(cost):
        def render():
            clock["n"] += 1
            load = 3.0 if clock["n"] > 8 else 1.0          # another process starts after 8 frames
            return Frame(images={"total": img}, timings_ms={"p": cost * load})
        return render

    fr = interleaved_frames({"a": tech(100.0), "b": tech(250.0)}, warmup=1, rounds=6)
    assert max(fr["a"]) / min(fr["a"]) == pytest.approx(3.0)
    r = cost_ratios(fr, "a")
    assert r["b"].median == pytest.approx(2.5) and r["b"].iqr == pytest.approx(0.0)
    clock["n"] = 0
    seq = cost_ratios(sequential_frames({"a": tech(100.0), "b": tech(250.0)}, warmup=1, rounds=6), "a")
    assert seq["b"].median > 5.0                       # b ran under the load, a did not
    with pytest.raises(ValueError, match="baseline"):
        cost_ratios(fr, "c")
