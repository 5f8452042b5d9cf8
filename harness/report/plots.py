"""The report's plots: matplotlib (Agg backend) SVG files written atomically inside the run folder.

* quality versus frame time, one colour per technique, the Pareto front of each technique's sweep
  marked (configurations no other configuration of that technique beats in both time and error);
* error versus each swept knob (one figure per technique and knob, one line per scene);
* Mitsuba error versus samples per pixel (``spp_curve.json``) with each technique's error as a
  horizontal line: where the line meets the curve is the equal-quality sample count.

SVG text is drawn as paths (matplotlib's default ``svg.fonttype='path'``), so the files need no font
and no network.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from harness.atomic import atomic_path

from .model import is_number

__all__ = [
    "PlotView",
    "pareto_front",
    "plot_quality_vs_time",
    "plot_knob_sweeps",
    "plot_spp_curve",
    "ERROR_METRIC",
    "TIME_COLUMN",
    "FIGSIZE",
    "LOG_LABEL_SUBS",
]

#: The error every plot shows (linear relative MSE of the total image; the equal-quality curve's metric).
ERROR_METRIC = "total.relmse"
#: Frame time column (milliseconds).
TIME_COLUMN = "time.total_ms"
#: Figure size in inches (at 100 dpi: 640x400 px), small enough for two side by side.
FIGSIZE = (6.4, 4.0)


@dataclass(frozen=True)
class PlotView:
    """A written plot: title, image path relative to the run folder, caption."""

    title: str
    src: str
    caption: str


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> None:
    plt = _plt()
    with atomic_path(path, ".svg") as tmp:
        fig.savefig(tmp, format="svg", bbox_inches="tight")
    plt.close(fig)


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats in both coordinates (both minimised).

    Parameters
    ----------
    points : list of (time, error)
        Finite numbers; lower is better in both.

    Returns
    -------
    list of int
        Indices on the front, in increasing time order (ties: the lower error first).
    """
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def _txt(s) -> str:
    """A label as literal text: matplotlib would parse ``$...$`` in a scene or knob name as mathtext."""
    return str(s).replace("$", r"\$")


#: Log-axis labels at 1, 2 and 5 times each power of ten, printed as plain numbers ("0.02", "500"):
#: readable over ranges of less than a decade, where matplotlib's default labels overlap or vanish.
LOG_LABEL_SUBS = (1.0, 2.0, 5.0)


def _log_labels(axis) -> None:
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis.set_major_locator(LogLocator(base=10.0, subs=LOG_LABEL_SUBS))
    axis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def _no_minor_labels(ax) -> None:
    """Both (base-10 log) axes of ``ax`` labelled with :data:`LOG_LABEL_SUBS`."""
    _log_labels(ax.xaxis)
    _log_labels(ax.yaxis)


def _colors(names):
    plt = _plt()
    cmap = plt.get_cmap("tab10")
    return {n: cmap(i % 10) for i, n in enumerate(names)}


def plot_quality_vs_time(rows: list[dict], path: Path, *, run_dir: Path, scene: str = "") -> PlotView | None:
    """Error vs frame time for the jobs of one scene, coloured by technique, Pareto fronts as lines.

    Parameters
    ----------
    rows : list of dict
        The scene's result rows (errors and times of different scenes are not comparable).
    scene : str, keyword-only
        Scene name for the title.

    Returns None when no row has both :data:`TIME_COLUMN` and :data:`ERROR_METRIC`.
    """
    pts = [r for r in rows if is_number(r.get(TIME_COLUMN)) and is_number(r.get(ERROR_METRIC))
           and r[TIME_COLUMN] > 0 and r[ERROR_METRIC] > 0]
    if not pts:
        return None
    plt = _plt()
    techs = sorted({str(r.get("renderer")) for r in pts})
    col = _colors(techs)
    fig, ax = plt.subplots(figsize=FIGSIZE)
    for t in techs:
        tr = [r for r in pts if str(r.get("renderer")) == t]
        xy = [(float(r[TIME_COLUMN]), float(r[ERROR_METRIC])) for r in tr]
        ax.scatter([p[0] for p in xy], [p[1] for p in xy], s=18, color=col[t], alpha=0.6, label=_txt(t))
        front = pareto_front(xy)
        ax.plot([xy[i][0] for i in front], [xy[i][1] for i in front], "-", color=col[t], lw=1.2)
        ax.scatter([xy[i][0] for i in front], [xy[i][1] for i in front], s=46, facecolors="none",
                   edgecolors=col[t], linewidths=1.4)
    ax.set_xscale("log")
    ax.set_yscale("log")
    _no_minor_labels(ax)
    ax.set_xlabel("frame time (ms, log)")
    ax.set_ylabel(f"{ERROR_METRIC} (log, lower is better)")
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=8, title="technique (ringed + line: Pareto front)", title_fontsize=8)
    if scene:
        ax.set_title(_txt(scene))
    _save(fig, path)
    return PlotView(f"Quality versus frame time: {scene}" if scene else "Quality versus frame time",
                    Path(path).relative_to(run_dir).as_posix(),
                    f"{ERROR_METRIC} against {TIME_COLUMN} for every job of the scene. Ringed points joined by a "
                    "line are each technique's Pareto front: no other configuration of it is both faster "
                    "and more accurate.")


def _swept_knobs(rows: list[dict]) -> list[str]:
    keys = sorted({k for r in rows for k in r if k.startswith("cfg.")})
    return [k for k in keys if len({repr(r.get(k)) for r in rows if r.get(k) is not None}) > 1]


def _sort_key(v):
    return (0, float(v), "") if is_number(v) else (1, 0.0, str(v))


def plot_knob_sweeps(rows: list[dict], out_dir: Path, *, run_dir: Path) -> list[PlotView]:
    """One figure per (technique, knob with more than one value): error against the knob, a line per scene."""
    plt = _plt()
    out: list[PlotView] = []
    techs = sorted({str(r.get("renderer")) for r in rows})
    for t in techs:
        tr = [r for r in rows if str(r.get("renderer")) == t and is_number(r.get(ERROR_METRIC))]
        for knob in _swept_knobs(tr):
            values = sorted({r.get(knob) for r in tr if r.get(knob) is not None}, key=_sort_key)
            numeric = all(is_number(v) for v in values)
            fig, ax = plt.subplots(figsize=FIGSIZE)
            scenes = sorted({str(r.get("scene")) for r in tr})
            col = _colors(scenes)
            for s in scenes:
                sr = [r for r in tr if str(r.get("scene")) == s and r.get(knob) is not None]
                # other knobs may vary too: plot the best error at each value of this knob
                best = {}
                for r in sr:
                    v = r[knob]
                    best[v] = min(best.get(v, math.inf), float(r[ERROR_METRIC]))
                xs = sorted(best, key=_sort_key)
                xpos = xs if numeric else [values.index(v) for v in xs]
                ax.plot(xpos, [best[v] for v in xs], "o-", color=col[s], label=_txt(s), ms=4)
            if not numeric:
                ax.set_xticks(range(len(values)))
                ax.set_xticklabels([_txt(v) for v in values], rotation=20)
            name = knob[len("cfg."):]
            ax.set_xlabel(_txt(f"{t} knob '{name}'"))
            ax.set_ylabel(f"{ERROR_METRIC} (best over other knobs)")
            ax.set_yscale("log")
            _log_labels(ax.yaxis)
            ax.grid(True, alpha=0.25)
            ax.legend(fontsize=8, title="scene", title_fontsize=8)
            fname = "".join(c if c.isalnum() or c in "._-" else "_" for c in f"knob-{t}-{name}") + ".svg"
            p = Path(out_dir) / fname
            _save(fig, p)
            out.append(PlotView(f"{t}: error versus {name}", p.relative_to(run_dir).as_posix(),
                                f"{ERROR_METRIC} of {t} as '{name}' varies; where other knobs vary too, the best "
                                "error at each value is shown."))
    return out


def plot_spp_curve(scene: str, curve: dict, rows: list[dict], path: Path, *, run_dir: Path) -> PlotView | None:
    """Mitsuba error vs spp for ``scene`` with each technique's best error as a horizontal line.

    Parameters
    ----------
    scene : str
        Scene name (title).
    curve : dict
        ``{"spp": [...], "error": [...], "metric": ...}`` as written to ``spp_curve.json``.
    rows : list of dict
        The scene's result rows.
    """
    pairs = [(float(s), float(e)) for s, e in zip(curve.get("spp", []), curve.get("error", []))
             if is_number(s) and is_number(e) and s > 0 and e > 0]
    if len(pairs) < 2:
        return None
    plt = _plt()
    metric = str(curve.get("metric") or ERROR_METRIC)
    fig, ax = plt.subplots(figsize=FIGSIZE)
    ax.plot([p[0] for p in pairs], [p[1] for p in pairs], "o-", color="black", label="Mitsuba (reference renderer)")
    techs = sorted({str(r.get("renderer")) for r in rows if is_number(r.get(metric))})
    col = _colors(techs)
    for t in techs:
        best = min((r for r in rows if str(r.get("renderer")) == t and is_number(r.get(metric))),
                   key=lambda r: r[metric])
        eq = best.get("eq.spp")
        lab = _txt(f"{t} (best): eq. {eq:.3g} spp" if is_number(eq) else
                   f"{t} (best): eq. {best.get('eq.note') or 'n/a'} spp")
        ax.axhline(float(best[metric]), color=col[t], ls="--", lw=1.2, label=lab)
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    _log_labels(ax.yaxis)
    ax.set_xlabel("Mitsuba samples per pixel (log2)")
    ax.set_ylabel(f"{metric} (log)")
    ax.set_title(_txt(scene))
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7)
    _save(fig, path)
    return PlotView(f"Equal-quality cost: {scene}", Path(path).relative_to(run_dir).as_posix(),
                    f"Mitsuba's {metric} against its samples per pixel; dashed lines: each technique's best error. "
                    "Where a line crosses the curve is the sample count of equal quality.")
