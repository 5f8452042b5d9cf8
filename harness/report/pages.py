"""Turn a :class:`~harness.report.model.RunModel` into the report's HTML pages and derived images.

Output inside the run folder::

    index.html                 overview table, paper claims, plots, provenance, notes
    report/jobs/<job>.html     one page per job (images, flip control, maps, indirect, timings, config)
    report/plots/*.svg         matplotlib plots (:mod:`harness.report.plots`)
    report/img/<job>/*.png     the indirect component re-exposed on its own (reference and technique)

Pages are rendered with Jinja2, autoescape ON: every string that comes from
a configuration, a scene or a record is escaped (a name ``<script>`` shows as
text).  CSS and JS are inlined from ``static/`` so each page opens from the
file system with no server and no network.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from harness.atomic import write_text
from harness.tonemap import display_exposure

from .claims import evaluate_claims
from .model import JobView, RunModel, is_number, job_folder_name
from .sequence import write_sequence_page
from .templating import INDIRECT_DISPLAY_LEVEL, INDIRECT_PERCENTILE, environment
from .plots import plot_knob_sweeps, plot_quality_vs_time, plot_spp_curve
from .pooling import pool_placements

__all__ = [
    "write_pages",
    "overview_columns",
    "metric_direction",
    "REPORT_DIR",
    "DEFAULT_SORT",
    "INDIRECT_PERCENTILE",
    "INDIRECT_DISPLAY_LEVEL",
    "LEGEND_STOPS",
    "FALLBACK_LEGENDS",
    "PREFERRED_COLUMNS",
    "INTERVAL_SUFFIXES",
    "interval_text",
]

_HERE = Path(__file__).resolve().parent
#: Sub-folder of the run folder that holds everything the report writes besides index.html.
REPORT_DIR = "report"
#: Column the overview is sorted by at first (worst first): the equal-quality metric.
DEFAULT_SORT = "total.relmse"
#: Colour stops sampled from a map's colormap to draw its legend bar (CSS gradient).
LEGEND_STOPS = 11
#: Legend of each kind of artifact map (name suffix) for records that carry no ``legend``: the
#: colormaps and fixed ranges of harness/maps/*.py; ``"vmax"`` means the range end is the map's own
#: ``vmax`` summary number (``"-vmax"``: its negative).  ΔE00's fixed end is harness.maps.DE2000_DISPLAY_MAX.
FALLBACK_LEGENDS = {
    "signed_error": ("RdBu_r", "-vmax", "vmax", "radiance difference (luminance × exposure)"),
    "ssim": ("viridis", 0.0, 1.0, "SSIM"),
    "flip": ("magma", 0.0, 1.0, "FLIP error"),
    "de2000": ("inferno", 0.0, "de2000_max", "CIEDE2000 ΔE00"),
    "leak": ("magma", 0.0, "vmax", "leaked radiance"),
    "stripes": ("magma", 0.0, "vmax", "stripe amplitude (display units)"),
}
#: Metric / timing columns of the overview, in this order when present; any other
#: ``total.*`` / ``indirect.*`` / ``direct.*`` column follows.
PREFERRED_COLUMNS = (
    "total.psnr", "total.ssim", "total.relmse", "total.mare", "total.flip", "total.de2000_mean",
    "total.de2000_p95", "total.stripe_score",
    "indirect.psnr", "indirect.ssim", "indirect.relmse", "indirect.mare", "indirect.flip",
    "indirect.de2000_mean", "indirect.de2000_p95",
    "leak.leaked_light", "leak.blocked_fraction",  # leak scenes (issue 15), in place of indirect.leak_fraction
    "time.total_ms", "stats.work.fetches_per_px", "stats.work.texels_per_px", "stats.work.samples_per_px", "stats.work.bytes_per_px",
    "stats.work.triangles", "eq.spp", "eq.seconds", "eq.speedup",
)
#: Cell colour scale (CSS hsl): hue 120 (green) for the best value of a column down to 0 (red) for the
#: worst, pale enough to keep black text readable; the worst cells are also a little darker.
BEST_HUE, WORST_HUE = 120.0, 0.0
CELL_SATURATION = 65
CELL_LIGHTNESS_BEST, CELL_LIGHTNESS_WORST = 88, 80
#: Numbers outside [SCIENTIFIC_BELOW, SCIENTIFIC_ABOVE) in magnitude are shown in scientific notation.
SCIENTIFIC_BELOW, SCIENTIFIC_ABOVE = 1e-3, 1e5
#: Column name endings where a higher value is better (everything else: lower is better).
_HIGHER_BETTER = (".psnr", ".ssim", "eq.spp", "eq.seconds", "eq.speedup", "leak.blocked_fraction")
_METRIC_PREFIXES = ("total.", "indirect.", "direct.")
#: Columns kept in the table files but not in the overview: the guessed-dark-pixel leak figures,
#: superseded by the leak scenes' leak.* columns (issue 15: confounded by direct shadowing).
_NOT_HEADLINE = ("indirect.leak_fraction", "indirect.leak_mean")
#: Column endings of a metric's 95 % interval (``total.ssim.lo`` / ``total.ssim.hi``); shown with the metric.
INTERVAL_SUFFIXES = (".lo", ".hi")


def interval_text(row: dict, col: str) -> str:
    """``"[lo, hi]"`` of column ``col``'s 95 % interval in ``row``, "" when the row has none."""
    lo, hi = row.get(f"{col}.lo"), row.get(f"{col}.hi")
    if is_number(lo) and is_number(hi):
        return f"[{_fmt(float(lo))}, {_fmt(float(hi))}]"
    return ""


def metric_direction(col: str) -> str:
    """``"high"`` if a higher value of column ``col`` is better, else ``"low"``."""
    return "high" if col.endswith(_HIGHER_BETTER) else "low"


def overview_columns(columns: list[str], rows: list[dict] | None = None) -> list[str]:
    """The numeric columns shown in the overview, in display order.

    With ``rows``, a column no row has a number in (e.g. ``total.flip`` of a run with FLIP
    disabled) is left out.
    """
    present = [c for c in PREFERRED_COLUMNS if c in columns]
    extra = [c for c in columns if c.startswith(_METRIC_PREFIXES) and c not in present and c not in _NOT_HEADLINE
             and not c.endswith(INTERVAL_SUFFIXES)]
    cols = present + extra
    if rows is not None:
        cols = [c for c in cols if any(is_number(r.get(c)) for r in rows)]
    return cols


def _fmt(v) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not math.isfinite(v):
            return "–"
        if v != 0 and (abs(v) >= SCIENTIFIC_ABOVE or abs(v) < SCIENTIFIC_BELOW):
            return f"{v:.3e}"
        if abs(v) >= 1000:  # e.g. 17037.5 ms: whole units (".4g" would switch to 1.704e+04)
            return f"{v:.0f}"
        return f"{v:.4g}"
    return str(v)


def _cell_text(row: dict, col: str) -> str:
    """Display text of ``row[col]``; an out-of-range equal-quality value shows its one-sided bound.

    ``eq.spp`` is NaN with ``eq.note`` ``"<1"`` / ``">CAP"`` outside the measured spp curve, and
    ``eq.speedup`` is then NaN with ``eq.speedup_bound`` (see :mod:`harness.equal_quality`).
    """
    v = row.get(col)
    if is_number(v):
        return _fmt(v)
    note = str(row.get("eq.note") or "")
    if col == "eq.spp" and note:
        return note
    bound = row.get("eq.speedup_bound")
    if col == "eq.speedup" and note and is_number(bound):
        return ("≤ " if note.startswith("<") else "≥ ") + _fmt(float(bound))
    return _fmt(v)


def _badness(values: list, direction: str) -> list:
    """Rank-based badness in [0, 1] (1 = worst) for each value; None stays None."""
    nums = sorted({v for v in values if is_number(v)})
    if len(nums) < 2:
        return [0.0 if is_number(v) else None for v in values]
    pos = {v: i / (len(nums) - 1) for i, v in enumerate(nums)}
    return [None if not is_number(v) else (1.0 - pos[v] if direction == "high" else pos[v]) for v in values]


def _bg(bad: float | None) -> str:
    """Green (best) .. red (worst) background as an ``hsl()`` CSS colour."""
    if bad is None:
        return ""
    hue = BEST_HUE + (WORST_HUE - BEST_HUE) * bad
    light = CELL_LIGHTNESS_BEST + (CELL_LIGHTNESS_WORST - CELL_LIGHTNESS_BEST) * bad
    return f"hsl({hue:.0f}, {CELL_SATURATION}%, {light:.0f}%)"


@dataclass
class Cell:
    """One overview cell: display text, sort key (``repr`` of the number, "" = missing), colour, floor."""

    text: str
    sort: str
    bg: str = ""
    floor: str = ""
    title: str = ""
    cls: str = ""
    interval: str = ""


@dataclass
class OverviewRow:
    """One overview row: the job, the link to its page, its cells and its notes (missing pieces)."""

    job_id: str
    href: str
    cells: list = field(default_factory=list)
    notes: list = field(default_factory=list)


def _varying_knobs(model: RunModel) -> dict:
    """renderer -> list of cfg keys (without ``cfg.``) that take more than one value in this run."""
    out: dict[str, list[str]] = {}
    for job in model.jobs:
        out.setdefault(job.renderer, [])
    for r in out:
        jobs = [j for j in model.jobs if j.renderer == r]
        keys = sorted({k for j in jobs for k in j.config})
        out[r] = [k for k in keys if len({repr(j.config.get(k)) for j in jobs}) > 1]
    return out


def _config_summary(job: JobView, varying: list[str]) -> str:
    if not job.config:
        return "–"
    if not varying:
        return "base"
    return ", ".join(f"{k}={_fmt(job.config.get(k))}" for k in varying)


def _job_href(job: JobView) -> str:
    return f"{REPORT_DIR}/jobs/{job_folder_name(job.job_id or 'job')}.html"


def _overview(model: RunModel) -> tuple[list[dict], list[OverviewRow]]:
    metric_cols = overview_columns(model.columns, model.rows)
    varying = _varying_knobs(model)
    heads = [{"key": "scene", "label": "scene", "type": "text", "dir": ""},
             {"key": "renderer", "label": "technique", "type": "text", "dir": ""},
             {"key": "config", "label": "configuration", "type": "text", "dir": ""}]
    heads += [{"key": c, "label": c, "type": "num", "dir": metric_direction(c)} for c in metric_cols]
    bads = {c: _badness([j.row.get(c) for j in model.jobs], metric_direction(c)) for c in metric_cols}
    rows = []
    for i, job in enumerate(model.jobs):
        cfg = _config_summary(job, varying.get(job.renderer, []))
        orow = OverviewRow(job_id=job.job_id, href=_job_href(job), notes=list(job.notes))
        orow.cells = [Cell(job.scene, job.scene), Cell(job.renderer, job.renderer), Cell(cfg, cfg, cls="cfg")]
        for c in metric_cols:
            v = job.row.get(c)
            floor = job.row.get(f"noise.{c}")
            cell = Cell(_cell_text(job.row, c), repr(float(v)) if is_number(v) else "", bg=_bg(bads[c][i]),
                        interval=interval_text(job.row, c))
            if is_number(floor):
                cell.floor = _fmt(float(floor))
                cell.title = (f"noise floor of {c}: {_fmt(float(floor))}, the score a perfect technique "
                              f"would get against this reference")
            if cell.interval:
                cell.title = (cell.title + "; " if cell.title else "") + f"95 % interval {cell.interval}"
            orow.cells.append(cell)
        rows.append(orow)
    if DEFAULT_SORT in metric_cols:  # worst first
        rows.sort(key=lambda r: -float(r.cells[3 + metric_cols.index(DEFAULT_SORT)].sort or "-inf"))
    return heads, rows


#: Columns of the "best configuration per scene and technique" table (when present).
BEST_COLUMNS = ("total.relmse", "total.ssim", "total.psnr", "indirect.relmse", "time.total_ms", "eq.spp",
                "eq.speedup")


def _best_table(model: RunModel) -> tuple[list[str], list[dict]]:
    """Per (scene, technique): the configuration with the lowest :data:`DEFAULT_SORT`, scenes in run order.

    Jobs that differ only in a placement knob (VCT ``grid_phase``, LRSM ``march_phase``;
    :mod:`harness.report.pooling`) are one configuration scored by its mean over the placements, as
    in the claims: the minimum over placements would pick the luckiest one (in the default run VCT's
    best row on occluder, leak-window and Sponza was a grid placement other than the centred one).
    ``n`` counts configurations after pooling; a pooled row links to its lowest placement's job.
    """
    cols = [c for c in BEST_COLUMNS if any(is_number(r.get(c)) for r in model.rows)]
    by_id = {j.job_id: j for j in model.jobs}
    groups: dict[tuple[str, str], list[tuple[dict, JobView]]] = {}
    for row in pool_placements([dict(j.row, job_id=j.job_id) for j in model.jobs]):
        job = by_id[row["job_id"]]
        groups.setdefault((job.scene, job.renderer), []).append((row, job))
    varying = _varying_knobs(model)
    out = []
    for (scene, tech), members in groups.items():
        scored = [(r, j) for r, j in members if is_number(r.get(DEFAULT_SORT))]
        if not scored:
            continue
        row, job = min(scored, key=lambda m: m[0][DEFAULT_SORT])
        knobs = str(row.get("placements.knobs", "")).split(",") if row.get("placements") else []
        config = _config_summary(job, [k for k in varying.get(tech, []) if k not in knobs])
        if knobs:
            config += f" (mean of {row['placements']} placements of {', '.join(knobs)})"
        out.append({"scene": scene, "renderer": tech, "href": _job_href(job), "n": len(members),
                    "config": config, "cells": [_cell_text(row, c) for c in cols]})
    return cols, out


# -- job pages -----------------------------------------------------------------------------------

def _fallback_legend(name: str, values: dict) -> dict | None:
    spec = FALLBACK_LEGENDS.get(name.rsplit(".", 1)[-1])
    if spec is None:
        return None
    cmap, lo, hi, label = spec

    def end(v):
        if v == "vmax":
            return values.get("vmax", "high")
        if v == "-vmax":
            return -values["vmax"] if is_number(values.get("vmax")) else "low"
        if v == "de2000_max":
            try:
                from harness.maps import DE2000_DISPLAY_MAX
            except ImportError:
                return "high"
            return float(DE2000_DISPLAY_MAX)
        return v

    return {"cmap": cmap, "vmin": end(lo), "vmax": end(hi), "label": label}


def _legend(legend: dict, name: str = "", values: dict | None = None) -> dict | None:
    """A CSS gradient + end labels for a map's legend (None when the colormap is unknown).

    Without a recorded legend, :data:`FALLBACK_LEGENDS` gives it by the map's name suffix.
    """
    if not legend or "cmap" not in legend:
        legend = _fallback_legend(name, values or {})
        if legend is None:
            return None
    import matplotlib

    try:
        cm = matplotlib.colormaps[str(legend["cmap"])]
    except KeyError:
        return None
    start = float(legend.get("cmap_start", 0.0)) if is_number(legend.get("cmap_start", 0.0)) else 0.0
    stops = []
    for k in range(LEGEND_STOPS):
        t = k / (LEGEND_STOPS - 1)
        r, g, b, _ = cm(start + (1.0 - start) * t)
        stops.append(f"rgb({r * 255:.0f},{g * 255:.0f},{b * 255:.0f}) {t * 100:.0f}%")
    return {"gradient": f"linear-gradient(to right, {', '.join(stops)})",
            "vmin": _fmt(legend.get("vmin")), "vmax": _fmt(legend.get("vmax")),
            "label": str(legend.get("label", ""))}


def _indirect_images(model: RunModel, job: JobView, out_dir: Path, cache: dict) -> dict:
    """Re-expose the indirect component (reference and technique share one exposure)."""
    from harness.imageio import ImageReadError, read_exr, write_preview

    ref = model.reference_for(job)
    res = {"ref": None, "tech": None, "exposure": None, "note": ""}
    ref_exr = ref.exrs.get("indirect") if ref else None
    tech_exr = job.exrs.get("indirect")
    if tech_exr is None:
        res["note"] = "no indirect EXR for this job; showing the run's preview at the scene exposure"
        res["tech"] = job.images.get("indirect")
        res["ref"] = ref.images.get("indirect") if ref else None
        return res
    try:
        tech = read_exr(tech_exr)
        key = str(ref_exr) if ref_exr else f"job:{tech_exr}"
        if key not in cache:
            base = read_exr(ref_exr) if ref_exr else tech
            cache[key] = display_exposure(base, percentile=INDIRECT_PERCENTILE, target=INDIRECT_DISPLAY_LEVEL)
        exposure = cache[key]
        folder = out_dir / job_folder_name(job.job_id or "job")
        write_preview(folder / "indirect-tech.png", tech, exposure)
        res["tech"] = (folder / "indirect-tech.png").relative_to(model.run_dir).as_posix()
        if ref_exr:
            write_preview(folder / "indirect-ref.png", read_exr(ref_exr), exposure)
            res["ref"] = (folder / "indirect-ref.png").relative_to(model.run_dir).as_posix()
        else:
            res["note"] = "no reference indirect EXR; exposure taken from the technique's own image"
        res["exposure"] = exposure
    except (ImageReadError, ValueError, OSError) as exc:
        res["note"] = f"indirect images could not be re-exposed ({exc})"
        res["tech"] = job.images.get("indirect")
        res["ref"] = ref.images.get("indirect") if ref else None
    return res


def _timing_bars(job: JobView) -> list[dict]:
    if not job.timings:
        return []
    top = max(job.timings.values()) or 1.0
    total = job.row.get("time.total_ms")
    out = [{"name": k, "ms": _fmt(v), "pct": f"{100.0 * v / top:.1f}", "total": False}
           for k, v in job.timings.items()]
    if is_number(total):
        out.append({"name": "total", "ms": _fmt(float(total)), "pct": "", "total": True})
    return out


#: Work counters shown under the job page's timings (row column -> label); renderers/gl/counters.py.
WORK_ITEMS = (("stats.work.fetches_per_px", "texel lookups per pixel"),
              ("stats.work.texels_per_px", "texel fetches per pixel (lookups x texels a filtered lookup reads)"),
              ("stats.work.samples_per_px", "cone samples per pixel"),
              ("stats.work.bytes_per_px", "texture bytes per pixel (uncached estimate)"),
              ("stats.work.triangles", "triangles rasterized per frame"))


def _work_items(job: JobView) -> list[tuple[str, str]]:
    return [(label, _fmt(job.row[k])) for k, label in WORK_ITEMS if is_number(job.row.get(k))]


def _job_context(model: RunModel, job: JobView, img_dir: Path, cache: dict) -> dict:
    ref = model.reference_for(job)
    prefix = "../../"  # report/jobs/<id>.html -> run folder

    def src(p):
        return prefix + p if p else None

    notes = list(job.notes)
    if ref is None:
        notes.append("no reference images found for this scene")
    else:
        notes.extend(ref.notes)
    direct = job.images.get("direct") or (ref.images.get("direct") if ref else None)
    ind = _indirect_images(model, job, img_dir, cache)
    if ind["note"]:
        notes.append(ind["note"])
    maps = [{"name": m.name, "src": src(m.src), "description": m.description or "no description recorded",
             "summary": m.summary, "legend": _legend(m.legend, m.name, m.values)} for m in job.maps]
    row_items = [(k, _fmt(v)) for k, v in job.row.items() if not k.startswith("cfg.")]
    metrics = [{"key": c, "value": _cell_text(job.row, c), "dir": metric_direction(c),
                "floor": _fmt(job.row.get(f"noise.{c}")) if is_number(job.row.get(f"noise.{c}")) else "",
                "interval": interval_text(job.row, c)}
               for c in overview_columns(model.columns, model.rows)
               if is_number(job.row.get(c)) or _cell_text(job.row, c) != "–"]
    return {
        "job": job,
        "title": f"{job.scene} · {job.renderer}",
        "ref_total": src(ref.images.get("total")) if ref else None,
        "tech_total": src(job.images.get("total")),
        "direct": src(direct),
        "direct_label": "direct only (this job)" if job.images.get("direct") else "direct only (reference)",
        "ind_ref": src(ind["ref"]),
        "ind_tech": src(ind["tech"]),
        "ind_exposure": _fmt(ind["exposure"]) if ind["exposure"] else None,
        "maps": maps,
        "bars": _timing_bars(job),
        "work": _work_items(job),
        "config": [(k, _fmt(v)) for k, v in sorted(job.config.items())],
        "row_items": row_items,
        "metrics": metrics,
        "notes": notes,
        "back": prefix + "index.html",
    }


# -- provenance ----------------------------------------------------------------------------------

def _flatten(d, prefix="") -> list[tuple[str, str]]:
    out = []
    if isinstance(d, dict):
        for k, v in d.items():
            out.extend(_flatten(v, f"{prefix}{k}."))
    elif isinstance(d, list) and d and all(isinstance(x, (dict, list)) for x in d):
        for i, v in enumerate(d):
            out.extend(_flatten(v, f"{prefix}{i}."))
    else:
        out.append((prefix[:-1], _fmt(d) if not isinstance(d, list) else ", ".join(_fmt(x) for x in d)))
    return out


def _provenance(info: dict) -> tuple[list, list]:
    """(provenance items, configuration items) from run.json.

    ``provenance`` (date, commit, versions, GL renderer, variant, CPU) and ``status`` are shown;
    ``config`` and ``scenes`` go to the collapsed configuration table; the ``jobs`` id list and
    ``warnings`` (shown as notes) are left out.  A run.json without these keys is shown whole.
    """
    known = ("provenance", "config", "scenes", "status", "jobs", "warnings")
    if not any(k in info for k in ("provenance", "config")):
        return _flatten(info), []
    prov = _flatten(info.get("provenance") or {})
    prov += _flatten({k: v for k, v in info.items() if k not in known})
    if isinstance(info.get("status"), dict):
        prov += _flatten({"status": {k: v for k, v in info["status"].items() if k != "failed"}})
    cfg = _flatten({"config": info.get("config") or {}, "scenes": info.get("scenes") or []})
    return prov, cfg


def preset_tables(info: dict) -> list[dict]:
    """Per renderer, each named preset's knobs that differ from the renderer's defaults (from run.json).

    Returns ``[{"renderer", "rows": [(label, "knob = value, ...")]}]`` for renderers that ran more
    than the defaults (``paper``, ``tuned`` or sweep labels), so a reader sees what "tuned" means.
    """
    out = []
    for r in ((info.get("config") or {}).get("renderers") or []):
        configs, labels = r.get("configs") or [], r.get("labels") or []
        if len(configs) != len(labels) or len(set(labels)) < 2:
            continue
        base = configs[labels.index("default")] if "default" in labels else {}
        rows, seen = [], set()
        for label, cfg in zip(labels, configs):
            if not label or label == "default" or label in seen:  # "" = a sweep point, not a preset
                continue
            seen.add(label)
            diff = {k: v for k, v in cfg.items() if base.get(k) != v}
            text = ", ".join(f"{k} = {_fmt(v) if isinstance(v, float) else v}" for k, v in sorted(diff.items()))
            rows.append((label, text or "same as the defaults"))
        if rows:
            out.append({"renderer": r.get("name", "?"), "rows": rows})
    return out


# -- writing ---------------------------------------------------------------------------------------

_env = environment


#: Files (job pages, plots) the last report wrote, relative to the run folder: the only files it removes.
MANIFEST = "manifest.json"


def _read_manifest(run_dir: Path) -> list[str]:
    import json

    try:
        data = json.loads((run_dir / REPORT_DIR / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    files = data.get("files") if isinstance(data, dict) else None
    return [f for f in files if isinstance(f, str)] if isinstance(files, list) else []


def _remove_stale(run_dir: Path, keep: set) -> None:
    """Delete the files an earlier report listed in its manifest and this one no longer writes (e.g. the
    page of a job no longer in the run), then list ``keep``; nothing the report did not write is touched."""
    import json

    root = run_dir.resolve()
    rep = (root / REPORT_DIR).resolve()
    keep_rel = sorted({Path(k).resolve().relative_to(root).as_posix() for k in keep})
    for rel in set(_read_manifest(run_dir)) - set(keep_rel):
        f = (root / rel)
        if f.suffix in (".html", ".svg") and rep in f.resolve().parents and not f.is_symlink():
            f.unlink(missing_ok=True)
    write_text(run_dir / REPORT_DIR / MANIFEST, json.dumps({"files": keep_rel}, indent=1) + "\n")


def write_pages(model: RunModel) -> Path:
    """Write ``index.html`` and every job page of ``model``; returns the path of ``index.html``."""
    env = _env()
    run_dir = model.run_dir
    rep = run_dir / REPORT_DIR
    notes = list(model.notes)
    heads, rows = _overview(model)
    best_cols, best_rows = _best_table(model)
    plots, curves = [], []

    def attempt(what, fn, *a, **kw):
        # a plot that matplotlib cannot draw (odd data) is a note, never the end of the report
        try:
            return fn(*a, **kw)
        except (ValueError, TypeError, OverflowError, RuntimeError) as exc:
            notes.append(f"{what} plot failed: {type(exc).__name__}: {exc}")
            return None

    by_scene: dict[str, list[dict]] = {}
    for j in model.jobs:
        by_scene.setdefault(j.scene, []).append(j.row)
    for scene, scene_rows in by_scene.items():
        fname = "quality-vs-time-" + job_folder_name(scene or "scene") + ".svg"
        pv = attempt(f"quality-versus-time ({scene})", plot_quality_vs_time, scene_rows, rep / "plots" / fname,
                     run_dir=run_dir, scene=scene)
        if pv:
            plots.append(pv)
    if not any(p.title.startswith("Quality versus frame time") for p in plots):
        notes.append("quality-versus-time plot skipped: no job has both time.total_ms and total.relmse")
    plots.extend(attempt("knob sweep", plot_knob_sweeps, model.rows, rep / "plots", run_dir=run_dir) or [])
    for key, ref in model.references.items():
        if ref.spp_curve is None:
            continue
        scene_rows = [j.row for j in model.jobs if model.reference_for(j) is ref]
        p = attempt(f"spp curve of {key}", plot_spp_curve, key, ref.spp_curve, scene_rows,
                    rep / "plots" / f"spp-{key}.svg", run_dir=run_dir)
        if p:
            curves.append(p)
    if not curves:
        notes.append("no Mitsuba error-versus-spp curve in this run (equal-quality plots skipped)")
    for key, ref in model.references.items():
        notes.extend(f"reference {key}: {n}" for n in ref.notes if "spp_curve" not in n)
    claims = evaluate_claims(model.rows, run_info=model.run_info)
    prov, cfg = _provenance(model.run_info)
    missing_jobs = sum(1 for j in model.jobs if j.notes)
    if missing_jobs:
        notes.append(f"{missing_jobs} job(s) have missing pieces; see the notes on their pages")
    job_tpl = env.get_template("job.html")
    cache: dict = {}
    for job in model.jobs:
        ctx = _job_context(model, job, rep / "img", cache)
        write_text(run_dir / _job_href(job), job_tpl.render(run_name=model.name, **ctx))
    _remove_stale(run_dir, {run_dir / p.src for p in plots + curves} | {run_dir / _job_href(j) for j in model.jobs})
    seq_page = attempt("sequence page", write_sequence_page, run_dir, run_name=model.name)
    index = run_dir / "index.html"
    write_text(index, env.get_template("index.html").render(
        run_name=model.name, heads=heads, rows=rows, best_cols=best_cols, best_rows=best_rows, plots=plots, curves=curves, claims=claims,
        provenance=prov, config=cfg, presets=preset_tables(model.run_info), notes=notes, n_jobs=len(model.jobs),
        scenes=sorted({j.scene for j in model.jobs}), default_sort=DEFAULT_SORT,
        sequence_page=seq_page.relative_to(run_dir).as_posix() if seq_page else None))
    return index
