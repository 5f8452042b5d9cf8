"""Temporal stability of a technique over an animation: flicker beyond what the true lighting change explains.

For two frames ``a -> b`` of a sequence, with ``T`` the technique's indirect image
and ``R`` the reference's, the frame-to-frame changes are ``dT = T_b - T_a`` and
``dR = R_b - R_a`` (linear radiance, all pixels and channels).  Per frame pair:

``flicker``
    ``rms(dT - dR) / mean(R)``: the part of the technique's change the reference
    does not have, relative to the reference's mean indirect level over both frames
    (dimensionless, >= 0; 0 when the technique changes exactly as the reference).
    Defined for a static scene too (``dR = 0``), where all change is flicker.
``change_error``
    ``||dT - dR|| / ||dR||`` (L2 over pixels and channels): error of the change relative
    to the true change (>= 0; NaN when the reference does not change).
``change_corr``
    Pearson correlation of ``dT`` and ``dR`` over pixels and channels, in [-1, 1]:
    1 when the technique's change has the reference's pattern (whatever its scale),
    ~0 when unrelated; NaN when either image pair does not change.
``tech_change`` / ``ref_change``
    ``rms(dT) / mean(R)`` and ``rms(dR) / mean(R)``.

A finite-spp reference has noise of its own, so even a perfect technique measures a
``flicker`` around the reference's noise between frames (the same seed is used for
every frame, which keeps that noise correlated where the image does not change).
That floor is estimated as in :mod:`harness.metrics.noise_floor`: the reference's
first half-spp render ``A`` (``R - A = (B - A) / 2`` has the variance of ``R`` itself)
plays the perfect technique, ``flicker_floor = flicker(A_a -> A_b vs R_a -> R_b)`` and
``change_corr_ceiling`` its ``change_corr`` (what a noise-free technique would reach).
The run writes ``A``'s indirect as ``references/<frame key>/half0.indirect.exr``.

:func:`write_temporal_tables` builds, from a finished ``lrsm run`` folder, ``temporal.csv``
(one row per sequence frame and technique configuration: the pair metrics with the
previous listed frame, the frame's error metrics, per-pass times and GL resource
counts) and ``temporal_summary.csv`` (one row per sequence, renderer and configuration:
means, worst values, and the growth of time and GL resources over the sequence).
"""
from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np

from harness.atomic import atomic_path

__all__ = [
    "pair_metrics",
    "temporal_series",
    "summarize_series",
    "time_trend",
    "temporal_rows",
    "write_temporal_tables",
    "TEMPORAL_CSV",
    "TEMPORAL_SUMMARY_CSV",
    "REFERENCE_HALF_EXR",
    "PAIR_METRICS",
]

#: File names in the run folder.
TEMPORAL_CSV = "temporal.csv"
TEMPORAL_SUMMARY_CSV = "temporal_summary.csv"
#: The reference's first half-spp indirect image, next to its full one in ``references/<frame key>/``.
REFERENCE_HALF_EXR = "half0.indirect.exr"
#: Keys :func:`pair_metrics` returns.
PAIR_METRICS = ("flicker", "change_error", "change_corr", "tech_change", "ref_change")
#: Result-table columns copied per frame into temporal.csv (besides ``time.*`` and the ``stats.*`` below).
FRAME_COLUMNS = ("indirect.relmse", "total.relmse", "indirect.psnr", "total.psnr", "total.ssim")
#: GL resource counters (from ``Frame.stats``, see renderers/gl/base.py) whose growth over a sequence is reported.
RESOURCE_STATS = ("stats.gl_objects", "stats.gpu_bytes", "stats.scene_gpu_bytes")


def _as_image(a, name: str) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim not in (2, 3):
        raise ValueError(f"{name}: expected an HxW or HxWxC image, got shape {a.shape}")
    return a


def pair_metrics(tech_a, tech_b, ref_a, ref_b) -> dict[str, float]:
    """Frame-to-frame metrics of one frame pair (see the module docstring).

    Parameters
    ----------
    tech_a, tech_b : array (H, W[, C])
        The technique's (indirect) image at the earlier and the later frame, linear radiance.
    ref_a, ref_b : array (H, W[, C])
        The reference's images at the same frames, same shape.

    Returns
    -------
    dict
        ``flicker``, ``change_error``, ``change_corr``, ``tech_change``, ``ref_change`` (floats; NaN where
        undefined, see the module docstring).

    Raises
    ------
    ValueError
        When the shapes differ or an image is not 2-D/3-D.
    """
    ims = [_as_image(x, n) for x, n in ((tech_a, "tech_a"), (tech_b, "tech_b"), (ref_a, "ref_a"), (ref_b, "ref_b"))]
    if len({x.shape for x in ims}) != 1:
        raise ValueError(f"frame pair images differ in shape: {[x.shape for x in ims]}")
    ta, tb, ra, rb = ims
    dT, dR = (tb - ta).ravel(), (rb - ra).ravel()
    level = float(np.mean(np.abs(np.concatenate([ra.ravel(), rb.ravel()]))))
    diff = dT - dR
    nan = math.nan

    def rel_rms(x):
        return float(np.sqrt(np.mean(x * x)) / level) if level > 0 else nan

    norm_r = float(np.linalg.norm(dR))
    a, b = dT - dT.mean(), dR - dR.mean()
    den = float(np.sqrt(np.dot(a, a) * np.dot(b, b)))
    return {
        "flicker": rel_rms(diff),
        "change_error": float(np.linalg.norm(diff) / norm_r) if norm_r > 0 else nan,
        "change_corr": float(np.clip(np.dot(a, b) / den, -1.0, 1.0)) if den > 0 else nan,
        "tech_change": rel_rms(dT),
        "ref_change": rel_rms(dR),
    }


def temporal_series(tech_frames, ref_frames, frames=None) -> list[dict]:
    """Pair metrics along a sequence: one dict per consecutive pair of the listed frames.

    Parameters
    ----------
    tech_frames, ref_frames : sequence of arrays (H, W[, C])
        The technique's and the reference's images, in frame order, same length (>= 1).
    frames : sequence of int, optional
        Their frame indices (default 0, 1, ...).

    Returns
    -------
    list of dict
        ``{"frame": b, "prev_frame": a, **pair_metrics(...)}`` for each consecutive pair (empty for one frame).
    """
    if len(tech_frames) != len(ref_frames):
        raise ValueError(f"{len(tech_frames)} technique frames but {len(ref_frames)} reference frames")
    frames = list(range(len(tech_frames))) if frames is None else [int(f) for f in frames]
    if len(frames) != len(tech_frames):
        raise ValueError(f"{len(frames)} frame indices for {len(tech_frames)} frames")
    out = []
    for i in range(1, len(frames)):
        m = pair_metrics(tech_frames[i - 1], tech_frames[i], ref_frames[i - 1], ref_frames[i])
        out.append({"frame": frames[i], "prev_frame": frames[i - 1], **m})
    return out


def _finite(values) -> list[float]:
    return [float(v) for v in values if isinstance(v, (int, float)) and math.isfinite(float(v))]


def summarize_series(series: list[dict]) -> dict[str, float]:
    """Means and worst values of a :func:`temporal_series` (NaN when no pair has a finite value).

    Returns ``flicker_mean``, ``flicker_max``, ``change_error_mean``, ``change_error_max``,
    ``change_corr_mean``, ``change_corr_min`` and ``pairs`` (number of frame pairs).
    """
    def agg(key, fn):
        v = _finite(s.get(key) for s in series)
        return float(fn(v)) if v else math.nan

    return {"pairs": len(series),
            "flicker_mean": agg("flicker", np.mean), "flicker_max": agg("flicker", max),
            "change_error_mean": agg("change_error", np.mean), "change_error_max": agg("change_error", max),
            "change_corr_mean": agg("change_corr", np.mean), "change_corr_min": agg("change_corr", min)}


def time_trend(frames, times) -> float:
    """Least-squares slope of a per-frame time over the frame index, relative to its median (fraction per frame).

    0 when the cost does not grow over the sequence; e.g. 0.01 = +1 % of the median per frame.
    NaN with fewer than two finite points or a zero median.
    """
    pts = [(float(f), float(t)) for f, t in zip(frames, times)
           if isinstance(f, (int, float)) and isinstance(t, (int, float)) and math.isfinite(float(t))]
    if len(pts) < 2 or len({f for f, _ in pts}) < 2:
        return math.nan
    x, y = np.array(pts).T
    med = float(np.median(y))
    return float(np.polyfit(x, y, 1)[0] / med) if med > 0 else math.nan


def _config_id(row: dict) -> str:
    knobs = {k: row[k] for k in sorted(row) if k.startswith("cfg.")}
    blob = json.dumps(knobs, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()[:8]


def _clean(v):
    if isinstance(v, float) and math.isnan(v):
        return None
    if hasattr(v, "item"):  # numpy / pandas scalars
        return v.item()
    return v


def temporal_rows(store, table) -> tuple[list[dict], list[dict]]:
    """Per-frame and per-group rows of a run's sequence jobs (see :func:`write_temporal_tables`).

    Parameters
    ----------
    store : harness.batch.store.RunStore
        The run folder (job images ``jobs/<id>/indirect.exr``, references ``references/<key>/indirect.exr``).
    table : pandas.DataFrame
        The run's results table; rows without a ``frame`` (still scenes) are ignored.

    Returns
    -------
    (frames, summary) : (list of dict, list of dict)
    """
    from harness.imageio import read_exr

    if "frame" not in table.columns:
        return [], []
    rows = [{k: _clean(v) for k, v in r.items()} for r in table.to_dict("records")]
    rows = [r for r in rows if r.get("frame") is not None and r.get("sequence")]
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["sequence"], r["renderer"], _config_id(r)), []).append(r)
    frames_out, summary = [], []
    for (seq, renderer, cfg), grp in groups.items():
        grp.sort(key=lambda r: int(r["frame"]))
        tech = [read_exr(store.job_dir(r["job_id"]) / "indirect.exr") for r in grp]
        ref = [read_exr(store.reference_dir(r["scene_key"]) / "indirect.exr") for r in grp]
        series = temporal_series(tech, ref, [int(r["frame"]) for r in grp])
        halves = [store.reference_dir(r["scene_key"]) / REFERENCE_HALF_EXR for r in grp]
        if all(p.is_file() for p in halves):  # the reference's own noise between frames: the floor
            floor = temporal_series([read_exr(p) for p in halves], ref, [int(r["frame"]) for r in grp])
            for s, f in zip(series, floor):
                s["flicker_floor"], s["change_corr_ceiling"] = f["flicker"], f["change_corr"]
        by_frame = {s["frame"]: s for s in series}
        for r in grp:
            out = {"sequence": seq, "renderer": renderer, "config": cfg, "frame": int(r["frame"]),
                   "job_id": r["job_id"], "scene_key": r["scene_key"]}
            pm = by_frame.get(int(r["frame"]), {})
            out["prev_frame"] = pm.get("prev_frame")
            for k in (*PAIR_METRICS, "flicker_floor", "change_corr_ceiling"):
                out[k] = pm.get(k, math.nan)
            for k in FRAME_COLUMNS:
                if k in r:
                    out[k] = r[k]
            for k, v in r.items():
                if (k.startswith("time.") or k in RESOURCE_STATS) and v is not None:
                    out[k] = v
            frames_out.append(out)
        s = {"sequence": seq, "renderer": renderer, "config": cfg, "frames": len(grp),
             **{f"cfg.{k[4:]}": v for k, v in grp[0].items() if k.startswith("cfg.")},
             **summarize_series(series)}
        for k in ("flicker_floor", "change_corr_ceiling"):
            v = _finite(x.get(k) for x in series)
            s[f"{k}_mean"] = float(np.mean(v)) if v else math.nan
        for k in FRAME_COLUMNS:
            v = _finite(r.get(k) for r in grp)
            if v:
                s[f"{k}_mean"] = float(np.mean(v))
        t = _finite(r.get("time.total_ms") for r in grp)
        if t:
            s["time.total_ms_first"], s["time.total_ms_last"] = t[0], t[-1]
            s["time.total_ms_max_over_median"] = float(max(t) / np.median(t))
        for k in sorted({k for r in grp for k in r if k.startswith("time.")}):
            s[f"{k}_trend"] = time_trend([r.get("frame") for r in grp], [r.get(k) for r in grp])
        for k in RESOURCE_STATS:
            v = [r.get(k) for r in grp]
            if all(isinstance(x, (int, float)) for x in v):
                s[f"{k}_growth"] = v[-1] - v[0]  # after the last frame minus after the first: 0 = no leak
        summary.append(s)
    return frames_out, summary


def _write_csv(path: Path, rows: list[dict]) -> None:
    import pandas as pd

    cols: list[str] = []
    for r in rows:
        cols.extend(k for k in r if k not in cols)
    with atomic_path(path, ".csv") as tmp:
        pd.DataFrame(rows, columns=cols).to_csv(tmp, index=False, float_format=lambda v: repr(float(v)))


def write_temporal_tables(store, table) -> Path:
    """Write ``temporal.csv`` and ``temporal_summary.csv`` into the run folder (atomically).

    ``temporal.csv`` has one row per sequence frame and (renderer, configuration):
    ``sequence, renderer, config`` (an 8-hex-digit id of the ``cfg.*`` knobs), ``frame, job_id,
    scene_key`` (the frame's reference folder), ``prev_frame``, the :data:`PAIR_METRICS` of the pair ``prev_frame -> frame`` (NaN on the first
    listed frame), ``flicker_floor`` and ``change_corr_ceiling`` (NaN when the reference halves are
    missing), the :data:`FRAME_COLUMNS` error metrics, every ``time.*`` column (ms) and the
    :data:`RESOURCE_STATS` counters.  ``temporal_summary.csv`` has one row per (sequence, renderer,
    configuration): ``frames``, the knobs, :func:`summarize_series`, ``flicker_floor_mean``,
    ``change_corr_ceiling_mean``, mean errors, first/last frame time
    and ``time.total_ms_max_over_median``, ``<time column>_trend`` (:func:`time_trend`) per pass, and ``<stat>_growth`` (last minus first frame; 0 = no leak).

    Returns
    -------
    Path
        The ``temporal.csv`` path.
    """
    frames, summary = temporal_rows(store, table)
    path = store.root / TEMPORAL_CSV
    _write_csv(path, frames)
    _write_csv(store.root / TEMPORAL_SUMMARY_CSV, summary)
    return path
