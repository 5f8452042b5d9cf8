"""The HTML report (harness.report) on a small synthetic run folder in ``lrsm run``'s layout.

``make_run(path)`` builds the folder (tiny EXR/PNG images, maps with
descriptions and legends, a results table, spp curves, run.json) and is also
used by ``tests/test_report_browser.py``.
"""
from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote

import numpy as np
import pandas as pd
import pytest

from harness.atomic import write_json
from harness.imageio import write_exr, write_png, write_preview

W, H = 48, 32
#: A scene name that would run as script if the report did not escape it.
XSS_NAME = "<script>alert(1)</script>"
XSS_CFG = "<img src=x onerror=alert(2)>"


def _image(rng, level):
    y, x = np.mgrid[0:H, 0:W].astype(np.float32)
    base = level * (0.3 + 0.7 * (x / W))[..., None] * np.array([1.0, 0.8, 0.6], np.float32)
    return (base + rng.normal(0, 0.01 * level, (H, W, 3))).clip(0).astype(np.float32)


def _write_components(folder: Path, rng, scale=1.0):
    folder.mkdir(parents=True, exist_ok=True)
    direct = _image(rng, 0.6 * scale)
    indirect = _image(rng, 0.05 * scale)
    for name, img in (("direct", direct), ("indirect", indirect), ("total", direct + indirect)):
        write_exr(folder / f"{name}.exr", img)
        write_preview(folder / f"{name}.png", img, 1.0)


MAPS = {
    "total.signed_error": ("red: technique brighter than the reference, blue: darker, white: equal",
                           {"cmap": "RdBu_r", "vmin": -0.1, "vmax": 0.1, "label": "radiance difference"}),
    "total.ssim": ("yellow: structure matches the reference (SSIM 1); dark: differs",
                   {"cmap": "viridis", "vmin": 0.0, "vmax": 1.0, "label": "SSIM"}),
    "indirect.leak": ("bright: indirect light where the reference is dark (leak)",
                      {"cmap": "magma", "vmin": 0.0, "vmax": 1.0, "label": "leaked fraction"}),
    # a record without a legend (lrsm run before it stored them): the report falls back by map kind
    "total.stripes": ("bright: where the periodic part of the error lives", None),
}


def _jobs():
    """(scene, renderer, cfg dict, metrics dict) of the synthetic run."""
    out = []
    for scene in ("cornell", "occluder", XSS_NAME):
        out.append((scene, "direct", {}, dict(psnr=18.0, ssim=0.70, relmse=0.30, leak=0.0, stripe=0.01, ms=40.0)))
        out.append((scene, "rsm", {"samples": 64}, dict(psnr=24.0, ssim=0.84, relmse=0.09, leak=0.40, stripe=0.02,
                                                           ms=90.0)))
        out.append((scene, "vct", {"cones": 9}, dict(psnr=27.0, ssim=0.90, relmse=0.050, leak=0.12, stripe=0.02,
                                                        ms=400.0)))
        for cones in (5, 9):
            for blur in (False, True):
                rel = (0.060 if cones == 5 else 0.045) * (1.0 if blur else 1.15)
                out.append((scene, "lrsm", {"cones": cones, "blur": blur, "label": XSS_CFG if scene == "cornell" else "x"},
                            dict(psnr=26.0 + cones * 0.1 + blur, ssim=0.89 + 0.001 * cones, relmse=rel, leak=0.10,
                                 stripe=0.05 if blur else 0.20, ms=120.0 + 20 * cones + 15 * blur)))
    return out


def make_run(root: Path, *, with_tables: bool = True) -> Path:
    """Write a synthetic run folder under ``root`` and return it.

    Job 0 of scene 'occluder' has no maps folder; the last job's folder is deleted
    (its row stays in the table), to exercise the report's notes.
    """
    run = Path(root) / "synthetic"
    rng = np.random.default_rng(7)
    write_json(run / "run.json", {
        "name": "synthetic",
        "config": {"name": "synthetic", "scenes": [{"name": "cornell", "size": [W, H]}]},
        "provenance": {"date": "2026-12-14T20:00:00Z", "git_commit": "0123abcd", "gl_renderer":
                       "llvmpipe (LLVM 15.0.6, 256 bits)", "mitsuba_variant": "llvm_ad_rgb",
                       "cpu": "test CPU", "packages": {"numpy": np.__version__}},
    })
    rows = []
    scene_keys = {}
    for scene in ("cornell", "occluder", XSS_NAME):
        key = re.sub(r"[^A-Za-z0-9._-]+", "_", scene).strip("_") or "scene"
        scene_keys[scene] = key
        ref = run / "references" / key
        _write_components(ref, rng)
        write_json(ref / "provenance.json", {"spp": 256, "seed": 1})
        write_json(ref / "spp_curve.json", {"spp": [1, 2, 4, 8, 16], "error": [0.8, 0.4, 0.2, 0.1, 0.05],
                                            "seconds": [0.1, 0.2, 0.4, 0.8, 1.6], "seeds": [1, 2, 3, 4, 5],
                                            "metric": "total.relmse"})
    for i, (scene, renderer, cfg, m) in enumerate(_jobs()):
        job_id = f"{scene_keys[scene]}-{renderer}-{i:04d}"
        row = {"job_id": job_id, "scene": scene, "scene_key": scene_keys[scene], "renderer": renderer}
        row.update({f"cfg.{k}": v for k, v in cfg.items()})
        for comp, f in (("total", 1.0), ("indirect", 1.6)):
            row[f"{comp}.psnr"] = m["psnr"] / f
            row[f"{comp}.ssim"] = m["ssim"] / f
            row[f"{comp}.relmse"] = m["relmse"] * f
            row[f"noise.{comp}.psnr"] = 45.0
            row[f"noise.{comp}.relmse"] = 0.002
        row["indirect.leak_fraction"] = m["leak"]
        row["total.stripe_score"] = m["stripe"]
        row["total.flip"] = None  # FLIP disabled: the column exists, empty
        row["time.shadow_ms"] = 0.2 * m["ms"]
        row["time.indirect_ms"] = 0.7 * m["ms"]
        row["time.composite_ms"] = 0.1 * m["ms"]
        row["time.total_ms"] = m["ms"]
        row["gl_renderer"] = "llvmpipe (LLVM 15.0.6, 256 bits)"
        if m["relmse"] >= 0.05:
            row["eq.spp"] = 16.0 * 0.05 / m["relmse"]
            row["eq.speedup"] = row["eq.spp"] * 100.0 / m["ms"]
            row["eq.note"], row["eq.speedup_bound"] = "", float("nan")
        else:  # better than the curve's 16-spp cap: no number, a one-sided bound
            row["eq.spp"], row["eq.speedup"] = float("nan"), float("nan")
            row["eq.note"], row["eq.speedup_bound"] = ">16", 1600.0 / m["ms"]
        rows.append(row)
        folder = run / "jobs" / job_id
        _write_components(folder, rng, scale=1.0 + m["relmse"])
        maps = {}
        if not (scene == "occluder" and renderer == "direct"):
            for name, (desc, legend) in MAPS.items():
                vals = rng.random((H, W))
                write_png(folder / "maps" / f"{name}.png", (np.stack([vals] * 3, -1) * 255).astype(np.uint8))
                maps[name] = {"path": f"maps/{name}.png", "description": desc,
                              "summary": {"mean": float(vals.mean()), "vmax": 0.375}}
                if legend:
                    maps[name]["legend"] = legend
        write_json(folder / "job.json", {"row": row, "maps": maps, "config": cfg})
    import shutil

    shutil.rmtree(run / "jobs" / rows[-1]["job_id"])
    if with_tables:
        df = pd.DataFrame(rows)
        df.to_parquet(run / "results.parquet")
        df.to_csv(run / "results.csv", index=False)
    return run


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.srcs, self.hrefs, self.scripts = [], [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "src" in a:
            self.srcs.append((tag, a["src"]))
        if tag == "a" and "href" in a:
            self.hrefs.append(a["href"])
        if tag == "script":
            self.scripts.append(a)


def _parse(path: Path) -> _Collect:
    c = _Collect()
    c.feed(path.read_text(encoding="utf-8"))
    return c


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    from harness.report import write_report

    run = make_run(tmp_path_factory.mktemp("report"))
    index = write_report(run)
    return run, index


def test_index_and_job_pages_exist(report):
    run, index = report
    assert index == run / "index.html" and index.is_file()
    pages = sorted((run / "report" / "jobs").glob("*.html"))
    assert len(pages) == len(_jobs())
    hrefs = _parse(index).hrefs
    job_links = {h for h in hrefs if h.startswith("report/jobs/")}
    assert len(job_links) == len(_jobs())
    for h in job_links:
        assert (run / unquote(h)).is_file(), h


def test_every_image_is_a_local_file(report):
    run, index = report
    pages = [index, *sorted((run / "report" / "jobs").glob("*.html"))]
    n = 0
    for page in pages:
        c = _parse(page)
        assert not c.scripts or all("src" not in s for s in c.scripts), "no external scripts"
        for tag, src in c.srcs:
            assert not re.match(r"^[a-z]+:", src), f"{page.name}: non-relative {tag} src {src}"
            target = (page.parent / unquote(src)).resolve()
            assert target.is_file(), f"{page.name}: {src} missing"
            assert run.resolve() in target.parents
            n += 1
        text = page.read_text(encoding="utf-8")
        assert "http://" not in text and "https://" not in text, page.name
    assert n > 100


def test_names_are_escaped(report):
    run, index = report
    text = index.read_text(encoding="utf-8")
    assert XSS_NAME not in text
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    page = next(p for p in (run / "report" / "jobs").glob("cornell-lrsm-*.html"))
    ptext = page.read_text(encoding="utf-8")
    assert XSS_CFG not in ptext and "&lt;img src=x onerror=alert(2)&gt;" in ptext
    # exactly the one inlined script block on each page
    assert text.count("<script>") == 1 and ptext.count("<script>") == 1


def test_overview_worst_first_with_colour_and_noise_floor(report):
    run, index = report
    text = index.read_text(encoding="utf-8")
    body = text[text.index('id="overview-table"'):]
    body = body[body.index("<tbody>"):body.index("</tbody>")]
    rows = re.findall(r'<tr data-job="([^"]+)"', body)
    assert len(rows) == len(_jobs())
    assert "-direct-" in rows[0]  # direct-only has the largest relMSE (0.30)
    # noise floor shown beside the metric
    assert "floor 45" in body and "floor 0.002" in body
    # the worst relMSE cell is red (hue 0), the best green (hue 120)
    assert re.search(r'data-sort="0\.3" style="background: hsl\(0,', body)
    best = min(r["relmse"] for *_, r in _jobs())
    assert re.search(rf'data-sort="{best!r}" style="background: hsl\(120,', body)
    assert 'aria-sort="descending"' in text
    assert 'data-key="total.flip"' not in text  # an all-empty column is left out
    # beyond the spp curve: the note and the one-sided speed-up bound instead of a number
    lrsm9 = re.search(r'<tr data-job="cornell-lrsm-0006">.*?</tr>', body, re.S).group(0)
    assert '<td data-sort="">&gt;16</td>' in lrsm9
    assert f'<td data-sort="">≥ {1600.0 / 315.0:.4g}</td>' in lrsm9  # 1600 / frame ms


def test_best_configuration_table(report):
    run, index = report
    text = index.read_text(encoding="utf-8")
    body = text[text.index('<table class="best">'):]
    body = body[:body.index("</table>")]
    rows = re.findall(r"<tr><td>(.*?)</td><td><a [^>]*>(.*?)</a></td><td class=\"cfg\">(.*?) <span", body)
    assert len(rows) == 3 * 4  # scenes x techniques
    lrsm = [r for r in rows if r[0] == "cornell" and r[1] == "lrsm"]
    assert lrsm and "blur=yes, cones=9" in lrsm[0][2]  # lowest relMSE: 0.045 (cones 9, blur on)
    assert "best of 4" in body


def test_claims_verdicts(report):
    run, index = report
    from harness.report.claims import NOT_MEASURED, SUPPORTED, evaluate_claims
    from harness.report.model import load_run

    model = load_run(run)
    claims = evaluate_claims(model.rows, run_info=model.run_info)
    verdicts = [c.verdict for c in claims]
    # fps: llvmpipe -> not measurable; VCT similarity: LRSM 0.045*1.0 vs VCT 0.05 and SSIM within 0.02 -> supported;
    # RSM claim: judged on leak scenes only (issue 15), none in this run -> not measured;
    # stripes 0.20 vs 0.05 -> supported; glossy scene not run.
    # no interleaved cost in this fixture's rows -> the cost claim is not measured
    assert verdicts == [NOT_MEASURED, SUPPORTED, NOT_MEASURED, NOT_MEASURED, SUPPORTED, NOT_MEASURED]
    assert "no leak scene" in claims[2].measured
    assert "llvmpipe" in claims[0].measured
    assert "0.045" in claims[1].measured and "0.05" in claims[1].measured
    text = index.read_text(encoding="utf-8")
    assert "69.2 fps" in text and "v-supported" in text


def test_claims_not_supported_and_not_measurable():
    from harness.report.claims import NOT_MEASURABLE, NOT_SUPPORTED, evaluate_claims

    base = dict(scene="sponza", gl_renderer="llvmpipe (LLVM 15.0.6, 256 bits)", width=1280, height=720)
    rows = [
        dict(base, renderer="lrsm", **{"total.ssim": 0.80, "total.relmse": 0.20, "time.total_ms": 5000.0,
                                         "cfg.blur": 0, "total.stripe_score": 0.10}),
        dict(base, renderer="lrsm", **{"total.ssim": 0.80, "total.relmse": 0.21, "time.total_ms": 5100.0,
                                         "cfg.blur": 2, "total.stripe_score": 0.095}),
        dict(base, renderer="vct", **{"total.ssim": 0.90, "total.relmse": 0.05, "time.total_ms": 9000.0}),
        dict(scene="leak-thin", renderer="lrsm", **{"leak.leaked_light": 0.3, "leak.leaked_light.lo": 0.27,
                                                     "leak.leaked_light.hi": 0.35, "indirect.relmse": 0.2,
                                                     "total.relmse": 0.2}),
        dict(scene="leak-thin", renderer="rsm", **{"leak.leaked_light": 0.2, "leak.leaked_light.lo": 0.15,
                                                    "leak.leaked_light.hi": 0.25, "indirect.relmse": 0.3,
                                                    "total.relmse": 0.3}),
    ]
    fps, vct, rsm, cost, stripes, glossy = evaluate_claims(rows)
    # no stripes at all (score 0 with and without blur): on Sponza the claim fails, elsewhere it is open
    flat = [dict(r, **{"total.stripe_score": 0.0}) for r in rows]
    assert evaluate_claims(flat)[4].verdict == NOT_SUPPORTED and "no stripes" in evaluate_claims(flat)[4].measured
    flat_cornell = [dict(r, scene="cornell") for r in flat]
    assert evaluate_claims(flat_cornell)[4].verdict == "not measured in this run"
    assert fps.verdict == NOT_MEASURABLE and "software rasterizer" in fps.measured and "0.20 fps" in fps.measured
    assert vct.verdict == NOT_SUPPORTED and vct.measured.endswith("→ worse")
    assert rsm.verdict == NOT_SUPPORTED  # leaks more than RSM even though relMSE is better
    assert "leak-thin: leaked light 0.3 [0.27, 0.35] (LRSM) vs 0.2 [0.15, 0.25] (RSM)" in rsm.measured
    assert stripes.verdict == NOT_SUPPORTED  # 0.10 vs 0.095: blur barely changes the score
    # on the paper's GPU and resolution the fps claim becomes decidable
    gpu = [dict(r, gl_renderer="NVIDIA GeForce GTX 980 Ti/PCIe/SSE2", **{"time.total_ms": 12.0})
           for r in rows[:1]]
    assert evaluate_claims(gpu)[0].verdict == "supported"
    gpu[0]["time.total_ms"] = 20.0
    assert evaluate_claims(gpu)[0].verdict == NOT_SUPPORTED


def test_pareto_front():
    from harness.report.plots import pareto_front

    pts = [(10, 0.5), (20, 0.3), (15, 0.6), (30, 0.3), (40, 0.1), (5, 0.9), (40, 0.05)]
    assert pareto_front(pts) == [5, 0, 1, 6]


def test_plots_written(report):
    run, index = report
    plots = sorted(p.name for p in (run / "report" / "plots").glob("*.svg"))
    assert {"quality-vs-time-cornell.svg", "quality-vs-time-occluder.svg"} <= set(plots)  # one per scene
    assert sum(p.startswith("quality-vs-time-") for p in plots) == 3
    assert {"knob-lrsm-blur.svg", "knob-lrsm-cones.svg"} <= set(plots)
    assert sum(p.startswith("spp-") for p in plots) == 3
    for p in plots:
        svg = (run / "report" / "plots" / p).read_text()
        assert svg.lstrip().startswith("<?xml") and "<svg" in svg and "http://www.w3.org" in svg
        assert "xlink:href=\"http" not in svg


def test_missing_pieces_are_noted(report):
    run, index = report
    jobs = run / "report" / "jobs"
    nomaps = next(jobs.glob("occluder-direct-*.html")).read_text(encoding="utf-8")
    assert "no artifact maps were written for this job" in nomaps
    last = sorted(jobs.glob("*.html"))  # the deleted job folder's page still exists, with a note
    gone = [p for p in last if "the job folder is missing" in p.read_text(encoding="utf-8")]
    assert len(gone) == 1
    assert "job(s) have missing pieces" in index.read_text(encoding="utf-8")


def test_job_page_content(report):
    run, index = report
    page = next((run / "report" / "jobs").glob("cornell-lrsm-*.html"))
    text = page.read_text(encoding="utf-8")
    for needle in ("reference (Mitsuba)", "class=\"flip\"", "wipe-range", "total.signed_error",
                   "red: technique brighter", "linear-gradient(to right, rgb(", "radiance difference",
                   "Own exposure", "indirect-ref.png", "indirect-tech.png", "class=\"tbar\"", "cones"):
        assert needle in text, needle
    # the job's own metrics with their noise floors at the top
    assert re.search(r'<div class="k">total.relmse</div><div class="v">[0-9.]+</div><div class="floor">floor 0.002</div>',
                     text)
    # maps in display order (total first, signed error first), the legend-less one with a fallback bar
    names = re.findall(r'<figcaption><b>([a-z_.]+)</b>', text)
    assert names == ["total.signed_error", "total.ssim", "total.stripes", "indirect.leak"]
    assert '<span class="hi">0.375</span> <span class="unit">stripe amplitude' in text
    assert "no colour legend recorded" not in text
    widths = [float(w) for w in re.findall(r'class="tbar" style="width: ([0-9.]+)%"', text)]
    assert sorted(widths) == pytest.approx([100 * 0.1 / 0.7, 100 * 0.2 / 0.7, 100.0], abs=0.1)


def test_indirect_uses_its_own_exposure(report):
    from PIL import Image

    from harness.report.pages import INDIRECT_DISPLAY_LEVEL, INDIRECT_PERCENTILE
    from harness.tonemap import to_uint8, tonemap

    run, index = report
    img_dir = next(p for p in (run / "report" / "img").iterdir() if p.name.startswith("cornell-lrsm-"))
    ref = np.asarray(Image.open(img_dir / "indirect-ref.png")).astype(np.float64)
    level = np.percentile(ref.max(axis=2), INDIRECT_PERCENTILE)
    expected = to_uint8(tonemap(np.array([[[INDIRECT_DISPLAY_LEVEL] * 3]], np.float32)))[0, 0, 0]
    assert abs(level - expected) <= 2
    # the run's own preview at the scene exposure is far darker
    dark = np.asarray(Image.open(run / "references" / "cornell" / "indirect.png")).astype(np.float64)
    assert np.percentile(dark.max(axis=2), INDIRECT_PERCENTILE) < 0.5 * level


def test_table_rebuilt_from_job_records(tmp_path):
    from harness.report import write_report

    run = make_run(tmp_path, with_tables=False)
    index = write_report(run)
    text = index.read_text(encoding="utf-8")
    assert "the table was rebuilt from" in text
    assert len(re.findall(r'<tr data-job="', text)) == len(_jobs()) - 1  # the deleted job has no record


def test_empty_and_missing_run(tmp_path):
    from harness.report import ReportError, write_report

    with pytest.raises(ReportError, match="run folder not found"):
        write_report(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    text = write_report(tmp_path / "empty").read_text(encoding="utf-8")
    assert "the run has no finished jobs" in text and "run.json is missing" in text


def test_cli_report(report, capsys):
    from harness.cli import main

    run, index = report
    assert main(["report", str(run)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert main(["report", str(run / "missing")]) == 2


def test_plot_labels_are_literal_text(tmp_path):
    from harness.report.plots import plot_knob_sweeps, plot_spp_curve

    bad = r"room $\nosuchcommand{$ 1"  # would be a mathtext error if parsed
    rows = [{"scene": bad, "renderer": "lrsm", "total.relmse": 0.1 * k, "cfg.mode": f"${k}", "eq.spp": 2.0}
            for k in (1, 2)]
    curve = {"spp": [1, 2, 4], "error": [0.4, 0.2, 0.1], "metric": "total.relmse"}
    p = plot_spp_curve(bad, curve, rows, tmp_path / "spp.svg", run_dir=tmp_path)
    assert p is not None and (tmp_path / "spp.svg").stat().st_size > 1000
    assert [v.title for v in plot_knob_sweeps(rows, tmp_path, run_dir=tmp_path)] == ["lrsm: error versus mode"]


def test_a_failing_plot_is_a_note(tmp_path, monkeypatch):
    import harness.report.pages as pages
    from harness.report import write_report

    def boom(*a, **kw):
        raise ValueError("cannot draw this")

    monkeypatch.setattr(pages, "plot_knob_sweeps", boom)
    run = make_run(tmp_path)
    text = write_report(run).read_text(encoding="utf-8")
    assert "knob sweep plot failed: ValueError: cannot draw this" in text
    assert "quality-vs-time-cornell.svg" in text  # the other plots are still there


def test_rewriting_removes_stale_report_files(report):
    from harness.report import write_report

    run, index = report  # rewriting the same run gives the same report: the shared fixture stays valid
    stale_plot = run / "report" / "plots" / "quality-vs-time.svg"
    stale_page = run / "report" / "jobs" / "gone-job.html"
    stale_plot.write_text("<svg/>")
    stale_page.write_text("<html></html>")
    foreign = run / "report" / "jobs" / "not-written-by-the-report.html"  # not in the manifest: kept
    foreign.write_text("<html>mine</html>")
    manifest = run / "report" / "manifest.json"
    listed = json.loads(manifest.read_text())["files"]
    assert "report/plots/quality-vs-time.svg" not in listed
    manifest.write_text(json.dumps({"files": listed + ["report/plots/quality-vs-time.svg",
                                                       "report/jobs/gone-job.html"]}))
    write_report(run)
    assert not stale_plot.exists() and not stale_page.exists()
    assert foreign.read_text() == "<html>mine</html>"
    foreign.unlink()
    assert sorted(json.loads(manifest.read_text())["files"]) == sorted(listed)
    assert (run / "report" / "plots" / "quality-vs-time-cornell.svg").is_file()
    assert len(list((run / "report" / "jobs").glob("*.html"))) == len(_jobs())


def test_rsm_claim_on_leak_scenes_needs_separated_intervals():
    from harness.report.claims import NOT_DISTINGUISHABLE, NOT_SUPPORTED, SUPPORTED, evaluate_claims

    def rows(lrsm_hi, blocked_lo):
        out = []
        for scene in ("leak-thin", "leak-window"):
            out.append(dict(scene=scene, renderer="lrsm", **{
                "total.relmse": 0.1, "leak.leaked_light": 0.02, "leak.leaked_light.lo": 0.01,
                "leak.leaked_light.hi": lrsm_hi, "leak.ref_leaked_light": 0.0, "leak.blocked_fraction": 0.9,
                "leak.blocked_fraction.lo": blocked_lo, "leak.blocked_fraction.hi": 0.95,
                "leak.ref_blocked_fraction": 1.0}))
            out.append(dict(scene=scene, renderer="rsm", **{
                "total.relmse": 0.2, "leak.leaked_light": 0.5, "leak.leaked_light.lo": 0.4,
                "leak.leaked_light.hi": 0.6, "leak.blocked_fraction": 0.0, "leak.blocked_fraction.lo": -0.01,
                "leak.blocked_fraction.hi": 0.01}))
        return out

    good = evaluate_claims(rows(0.03, 0.8))[2]
    assert good.verdict == SUPPORTED and good.measured.count("→ better") == 2 and "Mitsuba 0" in good.measured
    assert evaluate_claims(rows(0.45, 0.8))[2].verdict == NOT_DISTINGUISHABLE  # leak intervals overlap
    assert evaluate_claims(rows(0.03, 0.0))[2].verdict == NOT_DISTINGUISHABLE  # blocked intervals overlap
    half = [r for r in rows(0.03, 0.8) if not (r["scene"] == "leak-window" and r["renderer"] == "rsm")]
    assert evaluate_claims(half)[2].verdict == NOT_SUPPORTED  # a leak scene without RSM is not a pass


def test_claims_compare_with_intervals_and_say_not_distinguishable():
    from harness.report.claims import NOT_DISTINGUISHABLE, NOT_SUPPORTED, SUPPORTED, compare_intervals, evaluate_claims

    a = {"m": 0.10, "m.lo": 0.08, "m.hi": 0.12}
    b = {"m": 0.13, "m.lo": 0.11, "m.hi": 0.15}
    c = {"m": 0.30, "m.lo": 0.25, "m.hi": 0.35}
    assert compare_intervals(a, b, "m", higher_is_better=False) == NOT_DISTINGUISHABLE   # they overlap
    assert compare_intervals(a, c, "m", higher_is_better=False) == "better"
    assert compare_intervals(c, a, "m", higher_is_better=False) == "worse"
    assert compare_intervals(c, a, "m", higher_is_better=True) == "better"
    # an allowance moves the threshold: a within 1.25x of b's relMSE is "better than the threshold"
    assert compare_intervals({"m": 0.1}, {"m": 0.09}, "m", higher_is_better=False, ratio=1.25) == "better"
    assert compare_intervals({"m": 0.1}, {"m": 0.09}, "m", higher_is_better=False) == "worse"   # point values
    assert compare_intervals({"m": 0.1}, {}, "m", higher_is_better=False) is None

    def rows(lrsm_iv, vct_iv):
        base = {"scene": "cornell", "total.ssim": 0.9, "total.ssim.lo": 0.89, "total.ssim.hi": 0.91}
        return [{**base, "renderer": "lrsm", "total.relmse": sum(lrsm_iv) / 2, "total.relmse.lo": lrsm_iv[0],
                 "total.relmse.hi": lrsm_iv[1]},
                {**base, "renderer": "vct", "total.relmse": sum(vct_iv) / 2, "total.relmse.lo": vct_iv[0],
                 "total.relmse.hi": vct_iv[1]}]

    verdict = {c.claim: c for c in evaluate_claims(rows((0.10, 0.12), (0.10, 0.12)))}
    vct = next(c for k, c in verdict.items() if "voxel cone" in k)
    assert vct.verdict == SUPPORTED and "[0.1, 0.12]" in vct.measured
    # LRSM's relMSE interval straddles 1.25x VCT's: neither similar nor worse
    vct = next(c for c in evaluate_claims(rows((0.12, 0.20), (0.10, 0.12))) if "voxel cone" in c.claim)
    assert vct.verdict == NOT_DISTINGUISHABLE and "not distinguishable" in vct.measured
    vct = next(c for c in evaluate_claims(rows((0.30, 0.40), (0.10, 0.12))) if "voxel cone" in c.claim)
    assert vct.verdict == NOT_SUPPORTED


def test_intervals_are_shown_with_their_metric_not_as_columns():
    from harness.report.pages import interval_text, overview_columns

    cols = ["total.ssim", "total.ssim.lo", "total.ssim.hi", "indirect.leak_fraction", "total.custom"]
    rows = [{"total.ssim": 0.9, "total.ssim.lo": 0.88, "total.ssim.hi": 0.93, "indirect.leak_fraction": 0.1,
             "total.custom": 1.0}]
    shown = overview_columns(cols, rows)
    assert "total.ssim" in shown and "total.custom" in shown
    assert not any(c.endswith((".lo", ".hi")) for c in shown)
    assert interval_text(rows[0], "total.ssim") == "[0.88, 0.93]"
    assert interval_text(rows[0], "indirect.leak_fraction") == ""


def test_rsm_claim_judges_default_configurations_not_a_black_preset():
    """On a leak scene a nearly black image (the paper preset) has the lowest indirect relMSE and a 0/0
    leaked-light ratio: the claim judges each technique's default configuration, and a technique whose
    lit-region light is far below Mitsuba's is not judged on leaked light at all."""
    from harness.report.claims import LEAK_MIN_LIT_RATIO, NOT_SUPPORTED, SUPPORTED, evaluate_claims

    def row(renderer, preset, leaked, lo, hi, relmse, lit=1.0):
        return dict(scene="leak-thick", renderer=renderer, preset=preset, **{
            "leak.leaked_light": leaked, "leak.leaked_light.lo": lo, "leak.leaked_light.hi": hi,
            "leak.lit_ratio": lit, "leak.ref_leaked_light": 0.0, "indirect.relmse": relmse, "total.relmse": relmse})

    rows = [row("lrsm", "default", 0.30, 0.27, 0.33, 1.5), row("lrsm", "paper", 5e4, 3e4, 1e5, 0.2, lit=6e-6),
            row("rsm", "default", 0.85, 0.66, 1.2, 2.4)]
    rsm = evaluate_claims(rows)[2]
    assert rsm.verdict == SUPPORTED and "leaked light 0.3 [0.27, 0.33] (LRSM)" in rsm.measured
    dark = [dict(r, **{"leak.lit_ratio": LEAK_MIN_LIT_RATIO / 2}) if r["preset"] == "default" and r["renderer"] == "lrsm"
            else r for r in rows]
    verdict = evaluate_claims(dark)[2]
    assert verdict.verdict == NOT_SUPPORTED and "no leak to measure" in verdict.measured


def test_preset_tables_show_each_named_preset_as_its_diff_from_the_defaults():
    from harness.report.pages import preset_tables

    info = {"config": {"renderers": [
        {"name": "lrsm", "labels": ["default", "paper", "", "tuned"],
         "configs": [{"cones": 9, "falloff": "w"}, {"cones": 9, "falloff": "linear"}, {"cones": 5, "falloff": "w"},
                     {"cones": 9, "falloff": "w"}]},
        {"name": "direct", "labels": ["default"], "configs": [{"shadow": "hard"}]}]}}
    tables = preset_tables(info)
    assert tables == [{"renderer": "lrsm", "rows": [("paper", "falloff = linear"), ("tuned", "same as the defaults")]}]
    assert preset_tables({}) == []


def test_cost_claim_judges_the_interleaved_ratio_with_its_quartiles():
    from harness.report.claims import NOT_DISTINGUISHABLE, NOT_MEASURED, NOT_SUPPORTED, SUPPORTED, evaluate_claims

    def rows(lo, med, hi, scene="cornell", n=10):
        return [dict(scene=scene, renderer="lrsm", preset="default", gl_renderer="NVIDIA GeForce", **{
                    "cost.vs_vct": med, "cost.vs_vct.lo": lo, "cost.vs_vct.hi": hi, "cost.rounds": n,
                    "stats.work.fetches_per_px": 999.0, "stats.work.direct.fetches_per_px": 50.0,
                    "stats.work.lrsm.gather.fetches_per_px": 140.0, "stats.work.lrsm.blur.fetches_per_px": 3.0,
                    "stats.work.lrsm.gather.texels_per_px": 1120.0, "stats.work.lrsm.blur.texels_per_px": 3.0,
                    "stats.work.vct.trace.fetches_per_px": float("nan")}),  # a table column of another technique
                dict(scene=scene, renderer="vct", preset="default", **{
                    "stats.work.vct.trace.fetches_per_px": 206.0, "stats.work.vct.trace.texels_per_px": 3296.0,
                    "stats.work.direct.fetches_per_px": 50.0})]

    cost = evaluate_claims(rows(0.6, 0.7, 0.8))[3]
    assert cost.verdict == SUPPORTED
    # the frame total (999) and the shared direct pass are not the technique's work: 140 + 3 vs 206
    assert "0.70x [0.60, 0.80]" in cost.measured and "texel lookups/px 143 vs 206" in cost.measured
    assert "texel fetches/px 1123 vs 3296" in cost.measured
    assert evaluate_claims(rows(1.1, 1.2, 1.3))[3].verdict == NOT_SUPPORTED
    assert evaluate_claims(rows(0.9, 0.99, 1.05))[3].verdict == NOT_DISTINGUISHABLE
    # a sign test: one round (min = max = median) or five cannot tell; six all on one side can
    one = evaluate_claims(rows(0.9957, 0.9957, 0.9957, n=1))[3]
    assert one.verdict == NOT_DISTINGUISHABLE and "too few rounds" in one.measured
    assert evaluate_claims(rows(1.1, 1.2, 1.3, n=5))[3].verdict == NOT_DISTINGUISHABLE
    assert evaluate_claims(rows(1.1, 1.2, 1.3, n=6))[3].verdict == NOT_SUPPORTED
    both = rows(0.6, 0.7, 0.8) + rows(1.1, 1.2, 1.3, scene="sponza")
    assert evaluate_claims(both)[3].verdict == NOT_SUPPORTED  # every scene counts
    plain = [{k: v for k, v in r.items() if not k.startswith("cost.")} for r in rows(0.6, 0.7, 0.8)]
    assert evaluate_claims(plain)[3].verdict == NOT_MEASURED
    soft = [dict(r, gl_renderer="llvmpipe (LLVM 15)") for r in rows(0.6, 0.7, 0.8)]
    assert "software rasterizer" in evaluate_claims(soft)[3].measured
    # on a software rasterizer the CPU decides the ratio: the claim names it (run.json provenance)
    info = {"provenance": {"cpu": "AMD EPYC 7B13 (2 logical cores)"}}
    assert "running on AMD EPYC 7B13 (2 logical cores)" in evaluate_claims(soft, run_info=info)[3].measured
    assert "an unrecorded CPU" in evaluate_claims(soft)[3].measured
    assert "running on" not in evaluate_claims(rows(0.6, 0.7, 0.8), run_info=info)[3].measured  # a GPU: no CPU
