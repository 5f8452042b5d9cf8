"""Figures derived from one benchmark run: ratios of frame times and scaling exponents.

Every ratio compares two cases of the *same* run (same machine, same load,
same build), never numbers from different runs.  A scaling exponent ``b`` is
the slope of the least-squares line ``log t = a + b log x`` through the
measured medians (natural logs; ``b = 1`` is linear cost in ``x``, ``b = 0``
independence).  With two points it is exact; with more it also reports the
coefficient of determination ``r2`` of the log-log fit.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["Exponent", "Derived", "fit_exponent", "ratio", "derive_all", "indirect_ms", "dominant_pass",
           "MIN_FIT_POINTS", "SWEEP_SIZE_OF"]

#: Fewest distinct x values a scaling exponent is fitted through (a line needs two).
MIN_FIT_POINTS = 2
#: What a swept knob's value measures, for its exponent: knob -> (x label, value -> x).
#: RSM size is texels per side (cost ~ texels = size^2), voxel resolution per axis (voxels = res^3).
SWEEP_SIZE_OF = {
    "cones": ("cones", lambda v: float(v)),
    "layers": ("layers", lambda v: float(v)),
    "rsm_size": ("RSM texels", lambda v: float(v) ** 2),
    "resolution": ("voxels", lambda v: float(v) ** 3),
}


@dataclass(frozen=True)
class Exponent:
    """Result of a log-log least-squares fit ``t = exp(intercept) * x ** exponent``.

    Attributes
    ----------
    exponent : float
        Slope ``b`` of ``log t`` versus ``log x`` (dimensionless).
    intercept : float
        ``a`` (natural log of t at x = 1).
    r2 : float
        Coefficient of determination of the log-log fit in [0, 1] (1.0 for two points; NaN when
        every ``log t`` is equal, where any slope-0 line fits).
    n : int
        Points used.
    """

    exponent: float
    intercept: float
    r2: float
    n: int

    def predict(self, x: float) -> float:
        """Fitted ``t`` at ``x`` (> 0)."""
        return math.exp(self.intercept) * float(x) ** self.exponent


def fit_exponent(x: Sequence[float], t: Sequence[float]) -> Exponent:
    """Scaling exponent of ``t`` versus ``x`` by least squares on ``log t = a + b log x``.

    Parameters
    ----------
    x : sequence of float
        Sizes (pixel count, cone count, triangle count ...), all > 0.
    t : sequence of float
        Times (any unit), all > 0, same length as ``x``.

    Returns
    -------
    Exponent

    Raises
    ------
    ValueError
        Lengths differ, a value is not positive and finite, or fewer than :data:`MIN_FIT_POINTS`
        distinct ``x`` values are given.
    """
    xa = np.asarray(list(x), dtype=np.float64)
    ta = np.asarray(list(t), dtype=np.float64)
    if xa.shape != ta.shape or xa.ndim != 1:
        raise ValueError(f"fit_exponent needs two 1-D sequences of equal length, got {xa.shape} and {ta.shape}")
    if not (np.all(np.isfinite(xa)) and np.all(np.isfinite(ta)) and np.all(xa > 0) and np.all(ta > 0)):
        raise ValueError(f"fit_exponent needs positive finite values, got x={xa.tolist()} t={ta.tolist()}")
    if np.unique(xa).size < MIN_FIT_POINTS:
        raise ValueError(f"fit_exponent needs at least {MIN_FIT_POINTS} distinct x values, got {xa.tolist()}")
    lx, lt = np.log(xa), np.log(ta)
    A = np.stack([np.ones_like(lx), lx], axis=1)
    (a, b), *_ = np.linalg.lstsq(A, lt, rcond=None)
    resid = lt - (a + b * lx)
    ss_tot = float(np.sum((lt - lt.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else math.nan
    if math.isnan(r2):
        return Exponent(exponent=float(b), intercept=float(a), r2=r2, n=int(xa.size))
    return Exponent(exponent=float(b), intercept=float(a), r2=min(1.0, max(0.0, r2)), n=int(xa.size))


def ratio(numerator: float, denominator: float) -> float:
    """``numerator / denominator``; NaN when either is missing, non-finite, or the denominator <= 0."""
    try:
        a, b = float(numerator), float(denominator)
    except (TypeError, ValueError):
        return math.nan
    if not (math.isfinite(a) and math.isfinite(b)) or b <= 0:
        return math.nan
    return a / b


@dataclass(frozen=True)
class Derived:
    """One derived figure of a run.

    Attributes
    ----------
    name : str
        What it is, e.g. ``"lrsm/vct frame time"`` or ``"exponent vs pixels"``.
    scope : str
        Where it applies, e.g. ``"cornell 320x180"`` or ``"lrsm total, cornell 160x90..640x360"``.
    value : float
        The ratio (dimensionless), exponent, or milliseconds (see ``unit``).
    unit : str
        ``"x"`` for ratios, ``"exp"`` for exponents, ``"ms"`` for time differences, ``"spp"``...
    detail : str
        The inputs in words (medians used, fit r2, notes such as ">64").
    """

    name: str
    scope: str
    value: float
    unit: str
    detail: str = ""

    def to_dict(self) -> dict:
        return asdict(self)


# ---------------------------------------------------------------------------------------------------
# figures of one run


def indirect_ms(row: dict, technique: str) -> float:
    """Sum of the median milliseconds of ``technique``'s own passes (``pass.<technique>.*``) in ``row``."""
    prefix = f"pass.{technique}."
    vals = [v for k, v in row.items() if k.startswith(prefix) and k.endswith("_ms") and not k.endswith("_iqr_ms")]
    return float(sum(vals)) if vals else math.nan


def dominant_pass(row: dict) -> tuple[str, float]:
    """``(pass name, share of the frame's summed pass time)`` of the slowest pass of ``row``."""
    passes = {k[5:-3]: v for k, v in row.items()
              if k.startswith("pass.") and k.endswith("_ms") and not k.endswith("_iqr_ms")}
    if not passes:
        return "", math.nan
    name = max(passes, key=passes.get)
    total = sum(passes.values())
    return name, (passes[name] / total if total > 0 else math.nan)


def _default_value(technique: str, knob: str):
    from renderers.registry import renderer_class

    return getattr(renderer_class(technique).Config(), knob)


def _fmt_ms(v: float) -> str:
    return f"{v:.1f} ms" if math.isfinite(v) else "n/a"


def _exp(name: str, scope: str, xs, ts, xlabel: str) -> Derived | None:
    pts = [(x, t) for x, t in zip(xs, ts) if math.isfinite(x) and math.isfinite(t) and x > 0 and t > 0]
    if len({x for x, _ in pts}) < MIN_FIT_POINTS:
        return None
    e = fit_exponent([x for x, _ in pts], [t for _, t in pts])
    pts_txt = ", ".join(f"{x:g}:{t:.1f}" for x, t in sorted(pts))
    return Derived(name, scope, e.exponent, "exp", f"log-log fit over {e.n} points ({xlabel}:ms {pts_txt}); r2={e.r2:.3f}")


def derive_all(cases: Sequence, rows: Sequence[dict], *, mitsuba: Sequence[dict] = (),
               equal_quality: Sequence[dict] = ()) -> list[Derived]:
    """Every derived figure of a run: ratios, overheads, scaling exponents, dominant passes, speed-ups.

    Parameters
    ----------
    cases : sequence of BenchCase
        The case of each row.
    rows : sequence of dict
        Rows of :func:`harness.perf.runner.case_row` (``total_ms`` is the median summed-pass time).
    mitsuba : sequence of dict, keyword-only
        Mitsuba timing rows (``ms_per_spp``).
    equal_quality : sequence of dict, keyword-only
        Equal-quality rows (``eq.speedup``, ``eq.note``, ``eq.speedup_bound``).

    Returns
    -------
    list of Derived
        In this order: LRSM/VCT, LRSM/RSM and LRSM over direct per scene and size; exponents versus
        pixels, swept knobs and triangles; the dominant pass per technique; Mitsuba ms/spp; speed-ups.
    """
    out: list[Derived] = []
    pairs = list(zip(cases, rows))
    default = {(c.technique, c.scene_label, c.size_text): r for c, r in pairs if not c.knobs}
    keys = sorted({(sc, sz, r["pixels"]) for (_t, sc, sz), r in default.items()}, key=lambda k: (k[0], k[2]))
    # -- ratios at each scene and size -----------------------------------------------------------
    for sc, sz, _px in keys:
        lr = default.get(("lrsm", sc, sz))
        if lr is None:
            continue
        scope = f"{sc} {sz}"
        for other in ("vct", "rsm"):
            o = default.get((other, sc, sz))
            if o is None:
                continue
            out.append(Derived(f"lrsm/{other} frame time", scope, ratio(lr["total_ms"], o["total_ms"]), "x",
                               f"{_fmt_ms(lr['total_ms'])} / {_fmt_ms(o['total_ms'])}"))
            li, oi = indirect_ms(lr, "lrsm"), indirect_ms(o, other)
            out.append(Derived(f"lrsm/{other} indirect passes", scope, ratio(li, oi), "x",
                               f"lrsm.* {_fmt_ms(li)} / {other}.* {_fmt_ms(oi)}"))
        d = default.get(("direct", sc, sz))
        if d is not None:
            out.append(Derived("lrsm - direct frame time", scope, lr["total_ms"] - d["total_ms"], "ms",
                               f"{_fmt_ms(lr['total_ms'])} - {_fmt_ms(d['total_ms'])}"))
            out.append(Derived("lrsm/direct frame time", scope, ratio(lr["total_ms"], d["total_ms"]), "x",
                               f"{_fmt_ms(lr['total_ms'])} / {_fmt_ms(d['total_ms'])}"))
    # -- exponent vs pixel count (default knobs, per technique and scene) --------------------------
    for t in _techniques(cases):
        for sc in sorted({c.scene_label for c in cases if c.technique == t and not c.knobs}):
            sel = sorted((r for (tt, s, _), r in default.items() if tt == t and s == sc), key=lambda r: r["pixels"])
            sizes = f"{sel[0]['size']}..{sel[-1]['size']}" if sel else ""
            d = _exp("exponent vs pixels", f"{t} total, {sc} {sizes}", [r["pixels"] for r in sel],
                     [r["total_ms"] for r in sel], "pixels")
            if d:
                out.append(d)
            if t != "direct":
                d = _exp("exponent vs pixels", f"{t}.* passes, {sc} {sizes}", [r["pixels"] for r in sel],
                         [indirect_ms(r, t) for r in sel], "pixels")
                if d:
                    out.append(d)
    # -- exponent vs swept knobs -------------------------------------------------------------------
    sweeps: dict = {}
    for c, r in pairs:
        for g in c.groups:
            if g.startswith("sweep:"):
                sweeps.setdefault((c.technique, g[6:], c.scene_label, c.size_text), []).append((c, r))
    for (t, knob, sc, sz), items in sorted(sweeps.items()):
        label, to_x = SWEEP_SIZE_OF.get(knob, (knob, float))
        xs, tot, ind = [], [], []
        for c, r in items:
            v = c.knob_dict().get(knob, _default_value(t, knob))
            try:
                xs.append(to_x(v))
            except (TypeError, ValueError):
                break
            tot.append(r["total_ms"])
            ind.append(indirect_ms(r, t))
        else:
            for what, ts in ((f"{t} total", tot), (f"{t}.* passes", ind)):
                d = _exp(f"exponent vs {label}", f"{what}, {sc} {sz} ({knob} sweep)", xs, ts, label)
                if d:
                    out.append(d)
    # -- exponent vs triangles: subdivided series, and base scene -> large scene ----------------
    tri: dict = {}
    for c, r in pairs:
        if "triangles" in c.groups:
            tri.setdefault((c.technique, c.scene, c.size_text), []).append(r)
    for (t, sc, sz), rs in sorted(tri.items()):
        rs = sorted(rs, key=lambda r: r["triangles"])
        d = _exp("exponent vs triangles", f"{t} total, {sc} subdivided {sz}", [r["triangles"] for r in rs],
                 [r["total_ms"] for r in rs], "triangles")
        if d:
            out.append(d)
    scenes_plain = sorted({c.scene for c in cases if not c.subdivide})
    for t in _techniques(cases):
        for sz in sorted({c.size_text for c in cases}):
            rs = [default[(t, sc, sz)] for sc in scenes_plain if (t, sc, sz) in default]
            if len({r["triangles"] for r in rs}) >= MIN_FIT_POINTS:
                names = "/".join(r["scene"] for r in sorted(rs, key=lambda r: r["triangles"]))
                d = _exp("exponent vs triangles", f"{t} total, {names} {sz} (different scenes)",
                         [r["triangles"] for r in rs], [r["total_ms"] for r in rs], "triangles")
                if d:
                    out.append(d)
    # -- dominant pass per technique at the largest measured size of each scene ----------------
    for t in _techniques(cases):
        for sc in sorted({c.scene_label for c in cases if c.technique == t and not c.knobs}):
            sel = [r for (tt, s, _), r in default.items() if tt == t and s == sc]
            if not sel:
                continue
            r = max(sel, key=lambda r: r["pixels"])
            name, share = dominant_pass(r)
            out.append(Derived("dominant pass share", f"{t}, {sc} {r['size']}", share, "x",
                               f"{name}: {_fmt_ms(r.get(f'pass.{name}_ms', math.nan))} of {_fmt_ms(r['total_ms'])}"))
    # -- Mitsuba and equal quality -----------------------------------------------------------------
    for m in mitsuba:
        out.append(Derived("mitsuba ms per spp", f"{m['scene']} {m['size']} ({m['variant']})", m["ms_per_spp"], "ms",
                           f"total (one-bounce) image: {m['total_image_s']:.3f} s for {m['spp']} spp, "
                           f"{m['msamples_per_s']:.2f} Msamples/s"))
    for e in equal_quality:
        note = e.get("eq.note") or ""
        sp = e.get("eq.speedup", math.nan)
        if note:
            detail = (f"relMSE {e['relmse']:.4g} outside the curve ({note} spp); bound on the speed-up: "
                      f"{'<=' if note.startswith('<') else '>='} {e.get('eq.speedup_bound', math.nan):.3g}")
        else:
            detail = (f"relMSE {e['relmse']:.4g} = Mitsuba at {e['eq.spp']:.1f} spp ({e['eq.seconds']:.3f} s) "
                      f"vs frame {e['frame_s']:.3f} s")
        out.append(Derived("equal-quality speed-up over mitsuba", f"{e['technique']}, {e['scene']} {e['size']}",
                           sp, "x", detail))
    return out


def _techniques(cases: Sequence) -> list[str]:
    seen: list[str] = []
    for c in cases:
        if c.technique not in seen:
            seen.append(c.technique)
    return seen
