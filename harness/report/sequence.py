"""The report's sequence page: animations side by side with the reference, per-frame error and flicker plots.

For a run with sequence scenes (``temporal.csv`` in the run folder, see :mod:`harness.temporal`)
this writes, inside the run folder::

    report/sequences.html                       one section per sequence
    report/sequences/<seq>-<renderer>-<cfg>.png animated PNG: [technique | reference], total on top,
                                                indirect below (one exposure for every frame)
    report/sequences/<seq>-plots.png            per-frame error, flicker and change correlation

The indirect row uses ONE exposure for all frames and both columns (the reference's
:data:`~harness.report.templating.INDIRECT_PERCENTILE` over the whole sequence mapped to
:data:`~harness.report.templating.INDIRECT_DISPLAY_LEVEL`), so brightness changes between
frames are real changes, not re-exposure.  The total row is the run's own previews
(scene exposure).  Plots are matplotlib (Agg) PNG files.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from harness.atomic import atomic_path, write_text

__all__ = [
    "SequenceGroup",
    "SequenceView",
    "load_sequences",
    "write_animation",
    "plot_sequence",
    "write_sequence_page",
    "SEQUENCE_PAGE",
    "SEQUENCE_DIR",
    "FRAME_MS",
    "GAP_PX",
    "PLOT_METRICS",
]

#: The page, relative to the run folder.
SEQUENCE_PAGE = "report/sequences.html"
#: Folder of the animations and plots, relative to the run folder.
SEQUENCE_DIR = "report/sequences"
#: Display time of one animation frame (ms): 4 frames a second, slow enough to compare a frame by eye.
FRAME_MS = 250
#: Blank pixels between the panels of an animation frame.
GAP_PX = 4
#: Panels of the per-frame plot: (temporal.csv column, axis label), in order.
PLOT_METRICS = (
    ("indirect.relmse", "indirect relMSE (per frame)"),
    ("flicker", "flicker: rms(dT - dR) / mean(R)"),
    ("change_corr", "corr(dT, dR)"),
)
#: Summary columns shown in the page's table, in this order when present.
SUMMARY_COLUMNS = (
    "frames", "flicker_mean", "flicker_max", "flicker_floor_mean", "change_error_mean", "change_corr_mean",
    "change_corr_min", "change_corr_ceiling_mean",
    "indirect.relmse_mean", "time.total_ms_first", "time.total_ms_last", "time.total_ms_max_over_median",
    "time.total_ms_trend",
    "stats.gl_objects_growth", "stats.gpu_bytes_growth",
)


@dataclass(frozen=True)
class SequenceGroup:
    """One (sequence, renderer, configuration) of the run: its frames' rows and summary, its animation."""

    sequence: str
    renderer: str
    config: str
    frames: list[dict]
    summary: dict
    animation: str | None = None  # path relative to the run folder
    note: str = ""

    @property
    def label(self) -> str:
        return f"{self.renderer} [{self.config}]"


@dataclass
class SequenceView:
    """One sequence: its groups, the plot (path relative to the run folder) and notes."""

    name: str
    groups: list[SequenceGroup]
    plot: str | None = None
    notes: list[str] = field(default_factory=list)


def _records(path: Path) -> list[dict]:
    import pandas as pd

    if not path.is_file():
        return []
    df = pd.read_csv(path)
    return [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()}
            for r in df.to_dict("records")]


def load_sequences(run_dir: Path | str) -> list[SequenceView]:
    """The sequences of a run folder from ``temporal.csv`` / ``temporal_summary.csv`` (empty when absent)."""
    from harness.temporal import TEMPORAL_CSV, TEMPORAL_SUMMARY_CSV

    run_dir = Path(run_dir)
    frames = _records(run_dir / TEMPORAL_CSV)
    summary = {(s["sequence"], s["renderer"], s["config"]): s for s in _records(run_dir / TEMPORAL_SUMMARY_CSV)}
    groups: dict[tuple, list[dict]] = {}
    for r in frames:
        groups.setdefault((r["sequence"], r["renderer"], str(r["config"])), []).append(r)
    views: dict[str, SequenceView] = {}
    for (seq, renderer, cfg), rows in groups.items():
        rows.sort(key=lambda r: int(r["frame"]))
        g = SequenceGroup(sequence=seq, renderer=renderer, config=cfg, frames=rows,
                          summary=summary.get((seq, renderer, cfg), {}))
        views.setdefault(seq, SequenceView(name=seq, groups=[])).groups.append(g)
    return list(views.values())


def _read_png(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"))


def _tile(rows: list[list[np.ndarray]]) -> np.ndarray:
    """Grid of equally sized uint8 RGB panels with :data:`GAP_PX` white gaps."""
    h, w = rows[0][0].shape[:2]
    nr, nc = len(rows), max(len(r) for r in rows)
    out = np.full((nr * h + (nr - 1) * GAP_PX, nc * w + (nc - 1) * GAP_PX, 3), 255, np.uint8)
    for i, r in enumerate(rows):
        for j, p in enumerate(r):
            y, x = i * (h + GAP_PX), j * (w + GAP_PX)
            out[y:y + h, x:x + w] = p
    return out


def write_animation(tech_total, ref_total, tech_indirect, ref_indirect, path: Path, *,
                    indirect_exposure: float, frame_ms: int = FRAME_MS) -> Path:
    """Write an animated PNG: per frame ``[[tech total | ref total], [tech indirect | ref indirect]]``.

    Parameters
    ----------
    tech_total, ref_total : list of uint8 arrays (H, W, 3)
        Tone-mapped totals, one per frame.
    tech_indirect, ref_indirect : list of float arrays (H, W, 3)
        Linear indirect images, one per frame.
    path : Path
        Output ``.png`` (written atomically).
    indirect_exposure : float, keyword-only
        One exposure (multiplier, > 0) for every indirect panel.
    frame_ms : int, keyword-only
        Display time per frame, milliseconds (> 0).
    """
    from PIL import Image

    from harness.tonemap import to_uint8, tonemap

    if not (len(tech_total) == len(ref_total) == len(tech_indirect) == len(ref_indirect) >= 1):
        raise ValueError("write_animation needs the same number (>= 1) of frames in every list")
    if not (indirect_exposure > 0 and frame_ms > 0):
        raise ValueError(f"indirect_exposure ({indirect_exposure}) and frame_ms ({frame_ms}) must be > 0")
    ims = []
    for tt, rt, ti, ri in zip(tech_total, ref_total, tech_indirect, ref_indirect):
        ind = [to_uint8(tonemap(x, indirect_exposure)) for x in (ti, ri)]
        ims.append(Image.fromarray(_tile([[tt, rt], ind])))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path, ".png") as tmp:
        ims[0].save(tmp, format="PNG", save_all=True, append_images=ims[1:], duration=int(frame_ms), loop=0)
    return path


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def plot_sequence(view: SequenceView, path: Path) -> Path | None:
    """Per-frame :data:`PLOT_METRICS` of every group of ``view`` (one line each) as a PNG; None when empty."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(PLOT_METRICS), figsize=(4.2 * len(PLOT_METRICS), 3.4))
    drawn = False
    for ax, (col, label) in zip(axes, PLOT_METRICS):
        for g in view.groups:
            pts = [(int(r["frame"]), float(r[col])) for r in g.frames
                   if isinstance(r.get(col), (int, float)) and math.isfinite(float(r[col]))]
            if pts:
                drawn = True
                ax.plot(*zip(*pts), marker="o", label=g.label)
        ax.set_xlabel("frame")
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
    if not drawn:
        plt.close(fig)
        return None
    axes[0].legend(fontsize=7)
    fig.suptitle(view.name, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path, ".png") as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)
    return path


def _group_animation(run_dir: Path, g: SequenceGroup, exposure_cache: dict) -> tuple[str | None, str]:
    from harness.imageio import ImageReadError, read_exr

    from .model import job_folder_name
    from .templating import INDIRECT_DISPLAY_LEVEL, INDIRECT_PERCENTILE

    tt, rt, ti, ri = [], [], [], []
    try:
        for r in g.frames:
            job = run_dir / "jobs" / str(r["job_id"])
            ref = run_dir / "references" / str(r["scene_key"])
            tt.append(_read_png(job / "total.png"))
            rt.append(_read_png(ref / "total.png"))
            ti.append(read_exr(job / "indirect.exr"))
            ri.append(read_exr(ref / "indirect.exr"))
    except (ImageReadError, OSError, ValueError) as exc:
        return None, f"animation skipped: {exc}"
    if g.sequence not in exposure_cache:  # the same exposure for every technique of the sequence
        level = float(np.percentile(np.stack([x.max(axis=2) for x in ri]), INDIRECT_PERCENTILE))
        exposure_cache[g.sequence] = INDIRECT_DISPLAY_LEVEL / level if level > 0 else 1.0
    name = job_folder_name(f"{g.sequence}-{g.renderer}-{g.config}") + ".png"
    p = write_animation(tt, rt, ti, ri, run_dir / SEQUENCE_DIR / name, indirect_exposure=exposure_cache[g.sequence])
    return p.relative_to(run_dir).as_posix(), ""


def _fmt(v) -> str:
    if isinstance(v, bool) or v is None:
        return "" if v is None else str(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.4g}"
    return str(v)


def write_sequence_page(run_dir: Path | str, *, run_name: str = "") -> Path | None:
    """Write ``report/sequences.html`` with its animations and plots; None when the run has no sequence.

    Parameters
    ----------
    run_dir : path
        A run folder written by ``lrsm run`` with ``temporal.csv`` (a run with sequence scenes).
    run_name : str, keyword-only
        Shown in the page header.
    """
    from .templating import environment as _env

    run_dir = Path(run_dir)
    views = load_sequences(run_dir)
    if not views:
        return None
    exposure_cache: dict = {}
    sections = []
    for v in views:
        groups = []
        for g in v.groups:
            try:
                anim, note = _group_animation(run_dir, g, exposure_cache)
            except (ValueError, OSError) as exc:
                anim, note = None, f"animation failed: {exc}"
            groups.append({"label": g.label, "animation": anim and f"../{anim}", "note": note,
                           "cells": [_fmt(g.summary.get(c)) for c in SUMMARY_COLUMNS],
                           "frames": [int(r["frame"]) for r in g.frames]})
        try:
            plot = plot_sequence(v, run_dir / SEQUENCE_DIR / f"{v.name}-plots.png")
        except (ValueError, TypeError, RuntimeError) as exc:
            plot, v.notes = None, [*v.notes, f"plot failed: {type(exc).__name__}: {exc}"]
        sections.append({"name": v.name, "groups": groups, "notes": v.notes,
                         "plot": plot and f"../{plot.relative_to(run_dir).as_posix()}"})
    page = run_dir / SEQUENCE_PAGE
    write_text(page, _env().get_template("sequence.html").render(
        run_name=run_name or run_dir.name, sections=sections, columns=SUMMARY_COLUMNS))
    return page
