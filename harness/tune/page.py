"""The tuning page: ``tuning.svg`` (error against cost of every candidate, each technique's Pareto
front, the chosen preset starred) and ``tuning.html`` (the chosen presets and the held-out
evaluation of default / tuned / paper presets).  Written atomically inside the run folder."""
from __future__ import annotations

import html
import io
import math

import numpy as np

from harness.atomic import write_bytes, write_text


__all__ = ["write_tuning_page", "plot_svg"]

_COLOURS = {"lrsm": "#1f77b4", "vct": "#d62728", "rsm": "#2ca02c", "direct": "#7f7f7f"}
#: Columns of the evaluation table (those present in the results).
EVAL_COLUMNS = ("indirect.relmse", "indirect.relmse_scaled", "indirect.relmse_scale", "total.relmse",
                "total.ssim", "time.total_ms")


def plot_svg(result, objective: str) -> bytes:
    """Scatter of (cost, score) per candidate with each technique's Pareto front, as SVG bytes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=100)
    for r in sorted({c["renderer"] for c in result.candidates}):
        cs = [c for c in result.candidates if c["renderer"] == r]
        cost = np.array([c["cost_ms"] for c in cs])
        err = np.array([c["score"] for c in cs])
        col = _COLOURS.get(r, None)
        ax.scatter(cost, err, s=18, alpha=0.6, color=col, label=f"{r} ({len(cs)} evaluations)")
        from harness.report.plots import pareto_front  # the report's front: one definition of it

        ok = np.flatnonzero(np.isfinite(cost) & np.isfinite(err))
        front = ok[pareto_front([(cost[i], err[i]) for i in ok])] if len(ok) else ok
        if len(front):
            ax.step(cost[front], err[front], where="post", color=col, linewidth=1.2)
        ch = result.chosen.get(r)
        if ch and math.isfinite(ch["score"]):
            ax.scatter([ch["cost_ms"]], [ch["score"]], marker="*", s=160, color=col, edgecolor="black", zorder=5)
    ax.set_xlabel("frame time, ms (llvmpipe, one frame per job; load of other processes included)")
    ax.set_ylabel(f"mean {objective} over the tuning scenes")
    scores = np.array([c["score"] for c in result.candidates], dtype=float)
    if np.any(np.isfinite(scores) & (scores > 0)):  # a log axis needs a positive score (all NaN: nothing scored)
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Candidates, Pareto fronts (lines) and chosen presets (stars)", fontsize=10)
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="svg")
    plt.close(fig)
    return buf.getvalue()


def _fmt(v) -> str:
    if isinstance(v, float):
        return "n/a" if not math.isfinite(v) else format(v, ".4g")
    return html.escape(str(v))


def write_tuning_page(result, cfg) -> None:
    """Write ``tuning.svg`` and ``tuning.html`` into ``result.run_dir``."""
    write_bytes(result.run_dir / "tuning.svg", plot_svg(result, cfg.objective))
    e = html.escape
    tuned_on = set(cfg.sources("tune"))
    shared = [n for n, src in zip(cfg.eval_scenes, cfg.sources("eval")) if src in tuned_on or n in cfg.tune_scenes]
    held = ("held-out evaluation" if not shared else
            f"evaluation (not held out: {', '.join(shared)} {'is' if len(shared) == 1 else 'are'} also tuned on)")
    parts = [f"<!doctype html><meta charset='utf-8'><title>lrsm tune: {e(cfg.name)}</title>",
             "<style>body{font-family:sans-serif;max-width:1100px;margin:1em auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:2px 6px;font-size:13px}.warn{color:#a40}</style>",
             f"<h1>Equal-budget tuning: {e(cfg.name)}</h1>"]
    for w in result.warnings:  # failures first
        parts.append(f"<p class='warn'>warning: {e(w)}</p>")
    parts.append(f"<p>{cfg.per_technique} evaluations per technique ({e(cfg.method)}, seed {cfg.seed}; the first is "
                 f"the default configuration), objective: mean <code>{e(cfg.objective)}</code> over the tuning scenes "
                 f"{e(', '.join(cfg.tune_scenes))}; {e(held)} on {e(', '.join(cfg.eval_scenes))}; "
                 f"{cfg.size[0]}x{cfg.size[1]}, reference {int(cfg.reference.get('spp', 64))} spp.</p>")
    parts.append("<img src='tuning.svg' alt='error against cost per technique'>")
    parts.append("<h2>Chosen presets (<code>tuned-presets.toml</code>)</h2><table><tr><th>technique</th>"
                 "<th>evaluations</th><th>default score</th><th>tuned score</th><th>tuned ms</th><th>knobs</th></tr>")
    for r, ch in result.chosen.items():
        default = next((c for c in result.candidates if c["renderer"] == r and c["preset"] == "t000"), None)
        knobs = ", ".join(f"{k} = {_fmt(v)}" for k, v in ch["knobs"].items()) or "(the defaults)"
        parts.append(f"<tr><td>{e(r)}</td><td>{result.evaluations_per_technique.get(r, 0)}</td>"
                     f"<td>{_fmt(default['score']) if default else 'n/a'}</td><td>{_fmt(ch['score'])}</td>"
                     f"<td>{_fmt(ch['cost_ms'])}</td><td>{knobs}</td></tr>")
    parts.append(f"</table><h2>{e(held[0].upper() + held[1:])}</h2>")
    rows = result.evaluation
    cols = [c for c in EVAL_COLUMNS if any(c in r for r in rows)]
    parts.append("<table><tr><th>scene</th><th>technique</th><th>preset</th>"
                 + "".join(f"<th>{e(c)}</th>" for c in cols) + "</tr>")
    for r in sorted(rows, key=lambda r: (str(r.get("scene")), str(r.get("renderer")), str(r.get("preset")))):
        parts.append(f"<tr><td>{e(str(r.get('scene')))}</td><td>{e(str(r.get('renderer')))}</td>"
                     f"<td>{e(str(r.get('preset')))}</td>" + "".join(f"<td>{_fmt(r.get(c))}</td>" for c in cols) + "</tr>")
    parts.append("</table><p>A technique whose tuned preset equals its default shows only the default row "
                 "(identical configurations are rendered once). <code>indirect.relmse_scaled</code>: the error "
                 "left after the best single global factor <code>indirect.relmse_scale</code> "
                 "(harness/metrics/scale_fit.py).</p>")
    write_text(result.page_path, "\n".join(parts) + "\n")
