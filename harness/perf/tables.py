"""Benchmark output: CSV tables, a JSON record, and text / Markdown tables for printing and docs.

Files written by :func:`write_outputs` into the run folder (atomically):

``bench.csv``          one row per technique case (:func:`harness.perf.runner.case_row` columns)
``derived.csv``        ratios, exponents, dominant passes, speed-ups (:class:`~harness.perf.derived.Derived`)
``mitsuba.csv``        reference seconds per spp
``equal_quality.csv``  each technique's error and equal-quality spp / seconds / speed-up
``bench.json``         all of the above plus the raw per-frame samples, the curves and the environment
``summary.md``         the tables as Markdown (what ``docs/BENCHMARKS.md`` quotes)
"""
from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

from harness.atomic import write_json, write_text

from .measure import TOTAL, WALL

__all__ = ["write_outputs", "format_table", "main_table", "derived_table", "mitsuba_table", "eq_table",
           "summary_markdown", "csv_text", "MAIN_COLUMNS"]

#: Columns of the printed main table: (row key, header, format).
MAIN_COLUMNS = (
    ("technique", "technique", "{}"), ("scene", "scene", "{}"), ("size", "size", "{}"),
    ("triangles", "tris", "{:d}"), ("knobs", "knobs", "{}"), ("repeats", "n", "{:d}"),
    ("total_ms", "frame ms", "{:.1f}"), ("total_iqr_ms", "IQR", "{:.1f}"), ("total_min_ms", "min", "{:.1f}"),
    ("wall_ms", "wall ms", "{:.1f}"),
    ("top_pass", "slowest pass", "{}"), ("gpu_mb", "GPU MB", "{:.1f}"), ("technique_mb", "tech MB", "{:.1f}"),
    ("fetches_per_px", "fetch/px", "{:.1f}"), ("texels_per_px", "texels/px", "{:.0f}"),
    ("samples_per_px", "samples/px", "{:.1f}"),
    ("bytes_per_px", "B/px", "{:.0f}"), ("triangles_per_frame", "tris/frame", "{:.0f}"),
)


def _fmt(v, f: str) -> str:
    if v is None:
        return ""
    if isinstance(v, float) and not math.isfinite(v):
        return "n/a"
    try:
        return f.format(v)
    except (ValueError, TypeError):
        return str(v)


def format_table(rows: Sequence[dict], columns: Sequence[tuple], *, markdown: bool = False) -> str:
    """Rows as an aligned text table (or a Markdown table) with ``columns = [(key, header, fmt)]``."""
    head = [h for _, h, _ in columns]
    body = [[_fmt(r.get(k), f) for k, _, f in columns] for r in rows]
    if markdown:
        lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
        lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
        return "\n".join(lines)
    widths = [max(len(h), *(len(row[i]) for row in body)) if body else len(h) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, widths)), "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.ljust(w) for c, w in zip(row, widths)) for row in body]
    return "\n".join(lines)


def _with_top_pass(rows: Sequence[dict]) -> list[dict]:
    from .derived import dominant_pass

    out = []
    for r in rows:
        name, share = dominant_pass(r)
        out.append({**r, "top_pass": f"{name} {share * 100:.0f}%" if name and math.isfinite(share) else ""})
    return out


def main_table(rows: Sequence[dict], *, markdown: bool = False) -> str:
    """The per-case table (median frame time, IQR, wall time, slowest pass, memory)."""
    return format_table(_with_top_pass(rows), MAIN_COLUMNS, markdown=markdown)


def derived_table(derived: Sequence, *, markdown: bool = False) -> str:
    rows = [d.to_dict() for d in derived]
    cols = (("name", "figure", "{}"), ("scope", "scope", "{}"), ("value", "value", "{:.3g}"),
            ("unit", "unit", "{}"), ("detail", "detail", "{}"))
    return format_table(rows, cols, markdown=markdown)


def mitsuba_table(rows: Sequence[dict], *, markdown: bool = False) -> str:
    cols = (("scene", "scene", "{}"), ("size", "size", "{}"), ("variant", "variant", "{}"), ("spp", "spp", "{:d}"),
            ("repeats", "n", "{:d}"), ("total_image_s", "total image s", "{:.3f}"),
            ("total_image_iqr_s", "IQR s", "{:.3f}"), ("ms_per_spp", "ms/spp", "{:.2f}"),
            ("msamples_per_s", "Msamples/s", "{:.2f}"), ("warmup_s", "warm-up s", "{:.1f}"))
    return format_table(rows, cols, markdown=markdown)


def eq_table(rows: Sequence[dict], *, markdown: bool = False) -> str:
    cols = (("technique", "technique", "{}"), ("scene", "scene", "{}"), ("size", "size", "{}"),
            ("relmse", "total relMSE", "{:.4g}"), ("frame_s", "frame s", "{:.3f}"), ("eq.spp", "eq. spp", "{:.2f}"),
            ("eq.seconds", "eq. Mitsuba s", "{:.3f}"), ("eq.speedup", "speed-up", "{:.3g}"),
            ("eq.note", "note", "{}"), ("eq.speedup_bound", "bound", "{:.3g}"))
    return format_table(rows, cols, markdown=markdown)


def csv_text(rows: Sequence[dict]) -> str:
    """Rows as CSV; columns are the union of the rows' keys in first-seen order."""
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: r.get(k, "") for k in cols})
    return buf.getvalue()


def summary_markdown(result, *, title: str = "Benchmark run") -> str:
    """The run's tables as Markdown (environment, main table, Mitsuba, equal quality, derived)."""
    env = result.environment
    lines = [f"## {title}", "",
             f"- device: `{env.get('gl_renderer', '?')}` ({'software rasterizer' if env.get('gl_software') else 'GPU'}), "
             f"{env.get('cpu', str(env.get('cpu_count', '?')) + ' CPU cores')}, {env.get('platform', '')}",
             f"- started {env.get('started', '?')}, finished {env.get('finished', '?')}, "
             f"wall {env.get('wall_s', math.nan):.0f} s; git {env.get('git_commit', '?')}",
             f"- load average at start / end: {env.get('load_average_start', '?')} / {env.get('load_average_end', '?')}",
             "- frame ms = median over the timed frames of the summed GPU-synchronised passes; IQR = q3 - q1; "
             "wall = median of the whole render() call", ""]
    for n in result.notes:
        lines.append(f"- note: {n}")
    lines += ["", "### Frame times", "", main_table(result.rows, markdown=True), ""]
    if result.mitsuba:
        lines += ["### Mitsuba reference cost", "", mitsuba_table(result.mitsuba, markdown=True), ""]
    if result.equal_quality:
        lines += ["### Equal quality (Mitsuba error-vs-spp curve)", "", eq_table(result.equal_quality, markdown=True), ""]
    if result.derived:
        lines += ["### Derived figures (all from this run)", "", derived_table(result.derived, markdown=True), ""]
    return "\n".join(lines) + "\n"


def write_outputs(result, out_dir: Path) -> dict:
    """Write the CSV/JSON/Markdown files of ``result`` into ``out_dir``; returns name -> path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {}

    def put(name: str, text: str) -> None:
        p = out_dir / name
        write_text(p, text)
        paths[name] = p

    put("bench.csv", csv_text(result.rows))
    put("derived.csv", csv_text([d.to_dict() for d in result.derived]))
    if result.mitsuba:
        put("mitsuba.csv", csv_text(result.mitsuba))
    if result.equal_quality:
        put("equal_quality.csv", csv_text(result.equal_quality))
    put("summary.md", summary_markdown(result))
    samples = []
    for case in result.cases:
        m = result.measurements[case.key]
        samples.append({"case": case.label, "technique": case.technique, "scene": case.scene_label,
                        "size": case.size_text, "knobs": case.knob_dict(), "groups": list(case.groups),
                        "warmup_ms": m.warmup_ms, "samples_ms": m.samples,
                        "summary": {k: s.to_dict() for k, s in m.passes.items()},
                        "total_key": TOTAL, "wall_key": WALL, "stats": m.stats, "device": m.device})
    record = {"environment": result.environment, "notes": result.notes, "rows": result.rows, "cases": samples,
              "mitsuba": result.mitsuba, "equal_quality": result.equal_quality, "curves": result.curves,
              "derived": [d.to_dict() for d in result.derived]}
    p = out_dir / "bench.json"
    write_json(p, _json_safe(record))
    paths["bench.json"] = p
    return paths


def _json_safe(o):
    """NaN/inf -> None (strict JSON), recursively."""
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {str(k): _json_safe(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_json_safe(v) for v in o]
    try:
        import numpy as np

        if isinstance(o, np.generic):
            return _json_safe(o.item())
    except ImportError:  # pragma: no cover
        pass
    return o
