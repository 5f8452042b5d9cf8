"""Benchmark plots (matplotlib, Agg backend, PNG), written atomically into the run folder.

``scaling_pixels.png``   frame time vs pixel count, log-log, per technique and scene (error bars: IQR)
``passes.png``           per-pass median milliseconds of each technique, stacked, per scene at its largest size
``sweeps.png``           frame time and the technique's own passes vs each swept knob
``triangles.png``        frame time vs triangle count (subdivided base scene), log-log
``equal_quality.png``    the Mitsuba error-vs-spp curve with each technique's error
"""
from __future__ import annotations

import math
from pathlib import Path

from harness.atomic import atomic_path

__all__ = ["write_plots", "TECHNIQUE_COLORS", "DPI"]

#: One colour per technique (matplotlib's tab10 entries), so every plot uses the same legend.
TECHNIQUE_COLORS = {"direct": "tab:gray", "rsm": "tab:orange", "vct": "tab:blue", "lrsm": "tab:red",
                    "mitsuba": "tab:green"}
#: PNG resolution (dots per inch): readable in the HTML/Markdown docs at ~800 px wide.
DPI = 110


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=DPI, format="png", bbox_inches="tight")
    _plt().close(fig)
    return path


def _passes(row: dict) -> dict:
    return {k[5:-3]: v for k, v in row.items() if k.startswith("pass.") and k.endswith("_ms")
            and not k.endswith("_iqr_ms")}


def _plot_scaling(cases, rows, path: Path):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    series: dict = {}
    for c, r in zip(cases, rows):
        if not c.knobs and not c.subdivide:
            series.setdefault((c.technique, c.scene), []).append(r)
    if not any(len(v) >= 2 for v in series.values()):
        plt.close(fig)
        return None
    styles = ["-o", "--s", ":^", "-.d"]
    scenes = sorted({s for _, s in series})
    for (t, sc), rs in sorted(series.items()):
        rs = sorted(rs, key=lambda r: r["pixels"])
        x = [r["pixels"] for r in rs]
        y = [r["total_ms"] for r in rs]
        lo = [r["total_ms"] - r["total_q1_ms"] for r in rs]
        hi = [r["total_q3_ms"] - r["total_ms"] for r in rs]
        ax.errorbar(x, y, yerr=[lo, hi], fmt=styles[scenes.index(sc) % len(styles)], capsize=3,
                    color=TECHNIQUE_COLORS.get(t), label=f"{t} ({sc})")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("pixels")
    ax.set_ylabel("frame time, median (ms)")
    ax.set_title("Frame time vs resolution (error bars: IQR)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def _plot_passes(cases, rows, path: Path):
    plt = _plt()
    largest: dict = {}
    for c, r in zip(cases, rows):
        if c.knobs or c.subdivide:
            continue
        k = (c.scene, c.technique)
        if k not in largest or r["pixels"] > largest[k]["pixels"]:
            largest[k] = r
    if not largest:
        return None
    scenes = sorted({s for s, _ in largest})
    fig, axes = plt.subplots(len(scenes), 1, figsize=(7.5, 1.0 + 1.4 * len(scenes) + 0.3), squeeze=False)
    cmap = plt.get_cmap("tab20")
    names: list[str] = []
    for (_s, _t), r in largest.items():
        for n in _passes(r):
            if n not in names:
                names.append(n)
    color = {n: cmap(i % 20) for i, n in enumerate(names)}
    for ax, sc in zip(axes[:, 0], scenes):
        techs = ([t for t in TECHNIQUE_COLORS if (sc, t) in largest]
                 + sorted(t for s_, t in largest if s_ == sc and t not in TECHNIQUE_COLORS))  # a user's own technique
        for yi, t in enumerate(techs):
            r = largest[(sc, t)]
            left = 0.0
            for n, v in _passes(r).items():
                ax.barh(yi, v, left=left, color=color[n], edgecolor="white", linewidth=0.5,
                        label=n if n not in ax.get_legend_handles_labels()[1] else None)
                left += v
        ax.set_yticks(range(len(techs)))
        ax.set_yticklabels(techs)
        size = largest[(sc, techs[0])]["size"] if techs else ""
        ax.set_title(f"{sc} {size}: median ms per pass", fontsize=10)
        ax.set_xlabel("ms")
    handles, labels = [], []
    for ax in axes[:, 0]:
        h, lab = ax.get_legend_handles_labels()
        for hh, ll in zip(h, lab):
            if ll not in labels:
                handles.append(hh)
                labels.append(ll)
    fig.legend(handles, labels, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def _plot_sweeps(cases, rows, path: Path):
    from .derived import SWEEP_SIZE_OF, _default_value, indirect_ms

    plt = _plt()
    sweeps: dict = {}
    for c, r in zip(cases, rows):
        for g in c.groups:
            if g.startswith("sweep:"):
                sweeps.setdefault((c.technique, g[6:]), []).append((c, r))
    if not sweeps:
        return None
    n = len(sweeps)
    cols = min(3, n)
    nrows = math.ceil(n / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.0 * cols, 3.2 * nrows), squeeze=False)
    for ax, ((t, knob), items) in zip(axes.flat, sorted(sweeps.items())):
        pts = sorted((c.knob_dict().get(knob, _default_value(t, knob)), r) for c, r in items)
        x = [p[0] for p in pts]
        ax.plot(x, [p[1]["total_ms"] for p in pts], "-o", color=TECHNIQUE_COLORS.get(t), label="frame")
        ax.plot(x, [indirect_ms(p[1], t) for p in pts], "--s", color=TECHNIQUE_COLORS.get(t), alpha=0.6,
                label=f"{t}.* passes")
        fit_label = SWEEP_SIZE_OF.get(knob, (knob,))[0]
        ax.set_xlabel(knob if fit_label == knob else f"{knob} (exponent fitted vs {fit_label})")
        ax.set_ylabel("ms (median)")
        sc = items[0][0]
        ax.set_title(f"{t} {knob} ({sc.scene} {sc.size_text})", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.tight_layout()
    return _save(fig, path)


def _plot_triangles(cases, rows, path: Path):
    plt = _plt()
    series: dict = {}
    for c, r in zip(cases, rows):
        if "triangles" in c.groups:
            series.setdefault(c.technique, []).append(r)
    if not any(len(v) >= 2 for v in series.values()):
        return None
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for t, rs in series.items():
        rs = sorted(rs, key=lambda r: r["triangles"])
        ax.plot([r["triangles"] for r in rs], [r["total_ms"] for r in rs], "-o", color=TECHNIQUE_COLORS.get(t), label=t)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("triangles (subdivided Cornell box, same image)")
    ax.set_ylabel("frame time, median (ms)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def _plot_equal_quality(curves, eq_rows, path: Path):
    if not curves:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    for cv in curves:
        ax.plot(cv["spp"], cv["error"], "-o", color=TECHNIQUE_COLORS["mitsuba"],
                label=f"mitsuba {cv['scene']} {cv['size']}")
        for e in eq_rows:
            if e["scene"] == cv["scene"] and e["size"] == cv["size"]:
                ax.axhline(e["relmse"], color=TECHNIQUE_COLORS.get(e["technique"]), ls="--", lw=1,
                           label=f"{e['technique']} (frame {e['frame_s']:.2f} s)")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("Mitsuba spp")
    ax.set_ylabel("total relMSE vs reference")
    ax.set_title("Equal quality: reference error vs spp", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, path)


def write_plots(result, out_dir: Path) -> dict:
    """Write every plot that has data; returns name -> path (plots without data are skipped)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    jobs = {
        "scaling_pixels.png": lambda p: _plot_scaling(result.cases, result.rows, p),
        "passes.png": lambda p: _plot_passes(result.cases, result.rows, p),
        "sweeps.png": lambda p: _plot_sweeps(result.cases, result.rows, p),
        "triangles.png": lambda p: _plot_triangles(result.cases, result.rows, p),
        "equal_quality.png": lambda p: _plot_equal_quality(result.curves, result.equal_quality, p),
    }
    out = {}
    for name, fn in jobs.items():
        p = fn(out_dir / name)
        if p is not None:
            out[name] = p
    return out
