"""The seed paper's claims next to what one run measured, with an honest verdict.

Paper: Zhang et al., "Non-Voxel-based Interactive Indirect Lighting Using
Layered Reflective Shadow Maps".  Each claim is evaluated from the run's
result rows only (plain dicts, see :mod:`harness.report.model`); a claim whose
evidence is not in the run is "not measured in this run", one whose evidence
cannot be obtained on this hardware is "not measurable here".

Which job stands for a technique on a scene: the one with the lowest
``total.relmse`` among that (scene, renderer)'s configurations ("best of the
sweep"), for both sides of a comparison, so neither side is handicapped by a
bad knob setting.
"""
from __future__ import annotations

from dataclasses import dataclass

from harness.batch.jobs import PRESET_ALIASES_COLUMN

from .model import is_number
from .pooling import pool_placements

__all__ = [
    "Claim",
    "evaluate_claims",
    "SUPPORTED",
    "NOT_SUPPORTED",
    "NOT_MEASURABLE",
    "NOT_MEASURED",
    "NOT_DISTINGUISHABLE",
    "compare_intervals",
    "PAPER_FPS",
    "PAPER_RESOLUTION",
    "PAPER_GPU",
    "SIMILAR_SSIM_DELTA",
    "SIMILAR_RELMSE_RATIO",
    "STRIPE_REDUCTION_RATIO",
    "STRIPE_PRESENT_SCORE",
    "SOFTWARE_GL_MARKERS",
    "PRESET_WAYS",
]

SUPPORTED = "supported"
NOT_SUPPORTED = "not supported"
NOT_MEASURABLE = "not measurable here"
NOT_MEASURED = "not measured in this run"
NOT_DISTINGUISHABLE = "not distinguishable"

#: The paper's headline speed: 69.2 fps at 1280x720 in Crytek Sponza on an NVIDIA GTX 980 Ti.
PAPER_FPS = 69.2
PAPER_RESOLUTION = (1280, 720)
PAPER_GPU = "GTX 980 Ti"
#: "Similar quality" (project choice, stated in the report): total SSIM within 0.02 of VCT's (SSIM
#: differences of this size are at the level of reference noise in our small renders) ...
SIMILAR_SSIM_DELTA = 0.02
#: ... and total relMSE at most 1.25x VCT's (a quarter more squared error; better is always similar).
SIMILAR_RELMSE_RATIO = 1.25
#: "Blur needed against stripes" holds if the stripe score without blur is at least 1.25x the score
#: with blur (a clear reduction rather than noise between two renders).
STRIPE_REDUCTION_RATIO = 1.25
#: "Stripes appear" needs a mean stripe score above 0.05 without blur (project choice: 5 % of the
#: high-passed error energy in spectral peaks, see harness/maps/stripes.py; 0 = no peak found at all).
STRIPE_PRESENT_SCORE = 0.05
#: Substrings of a GL renderer string that identify a software rasterizer (fps not comparable to a GPU).
SOFTWARE_GL_MARKERS = ("llvmpipe", "softpipe", "swiftshader", "lavapipe", "software")
#: Scene names used as evidence (the shipped scenes, see scenes/data/*.toml).
COMPLEX_SCENE = "sponza"
OCCLUSION_SCENE = "occluder"
#: Below this lit-region light (technique / Mitsuba) a leak scene's leaked-light ratio is 0/0-like: not judged.
LEAK_MIN_LIT_RATIO = 0.1
GLOSSY_SCENE = "cornell-glossy"


@dataclass(frozen=True)
class Claim:
    """One row of the claims table.

    Attributes
    ----------
    claim : str
        What the paper claims.
    measured : str
        What this run measured (numbers with the scene and machine).
    verdict : str
        One of :data:`SUPPORTED`, :data:`NOT_SUPPORTED`, :data:`NOT_MEASURABLE`, :data:`NOT_MEASURED`.
    basis : str
        The rule that turned the measurement into the verdict.
    """

    claim: str
    measured: str
    verdict: str
    basis: str


def _scene_of(row: dict) -> str:
    return str(row.get("scene_key") or row.get("scene") or "")


def _rows(rows, scene: str | None, renderer: str) -> list[dict]:
    return [r for r in rows if r.get("renderer") == renderer
            and (scene is None or _scene_of(r) == scene or r.get("scene") == scene)]


def _best(rows, scene, renderer, metric="total.relmse") -> dict | None:
    cand = [r for r in _rows(rows, scene, renderer) if is_number(r.get(metric))]
    return min(cand, key=lambda r: r[metric]) if cand else None


def _f(v, fmt=".4g") -> str:
    return format(v, fmt) if is_number(v) else "n/a"


def _interval(row: dict, metric: str) -> tuple[float, float] | None:
    """``(lo, hi)`` of ``row[metric]``: its 95 % interval columns, or the point value when it has none."""
    v, lo, hi = row.get(metric), row.get(f"{metric}.lo"), row.get(f"{metric}.hi")
    if is_number(lo) and is_number(hi):
        return float(lo), float(hi)
    return (float(v), float(v)) if is_number(v) else None


def compare_intervals(a: dict, b: dict, metric: str, *, higher_is_better: bool, slack: float = 0.0,
                      ratio: float = 1.0) -> str | None:
    """Is row ``a``'s ``metric`` better than row ``b``'s threshold, using both 95 % intervals?

    The threshold is ``b``'s value moved by the allowance towards "worse": ``b - slack`` when
    higher is better, ``b * ratio`` when lower is better (``slack=0, ratio=1``: plain "better than").

    Returns
    -------
    str or None
        ``"better"`` when ``a``'s whole interval is on the good side of the threshold's interval,
        ``"worse"`` when it is wholly on the bad side, ``"not distinguishable"`` when they overlap
        (straddle), None when either value is missing.  Rows without ``.lo``/``.hi`` columns use
        their point values.
    """
    ia, ib = _interval(a, metric), _interval(b, metric)
    if ia is None or ib is None:
        return None
    if higher_is_better:
        tlo, thi = ib[0] - slack, ib[1] - slack
        if ia[0] >= thi and not (ia == ib and slack == 0):
            return "better"
        if ia[1] < tlo:
            return "worse"
    else:
        tlo, thi = ib[0] * ratio, ib[1] * ratio
        if ia[1] <= tlo and not (ia == ib and ratio == 1):
            return "better"
        if ia[0] > thi:
            return "worse"
    return NOT_DISTINGUISHABLE


def _iv_text(row: dict, metric: str, fmt: str) -> str:
    lo, hi = row.get(f"{metric}.lo"), row.get(f"{metric}.hi")
    return f" [{_f(lo, fmt)}, {_f(hi, fmt)}]" if is_number(lo) and is_number(hi) else ""


def _similar(a: dict, b: dict) -> tuple[bool | str | None, str]:
    """(LRSM row ``a`` similar to VCT row ``b``? True / False / NOT_DISTINGUISHABLE, text)."""
    parts, verdicts = [], []
    for metric, label, fmt, hib in (("total.ssim", "SSIM", ".3f", True), ("total.relmse", "relMSE", ".4g", False)):
        va, vb = a.get(metric), b.get(metric)
        if not (is_number(va) and is_number(vb)):
            continue
        parts.append(f"{label} {_f(va, fmt)}{_iv_text(a, metric, fmt)} vs {_f(vb, fmt)}{_iv_text(b, metric, fmt)}")
        verdicts.append(compare_intervals(a, b, metric, higher_is_better=hib, slack=SIMILAR_SSIM_DELTA if hib else 0.0,
                                          ratio=1.0 if hib else SIMILAR_RELMSE_RATIO))
    if not verdicts:
        return None, ""
    if "worse" in verdicts:
        return False, ", ".join(parts)
    if NOT_DISTINGUISHABLE in verdicts:
        return NOT_DISTINGUISHABLE, ", ".join(parts)
    return True, ", ".join(parts)


def _word(ok) -> str:
    return {True: "similar or better", False: "worse"}.get(ok, "not distinguishable from the threshold")


def _overall(oks: list) -> str:
    if any(o is False for o in oks):
        return NOT_SUPPORTED
    if any(o == NOT_DISTINGUISHABLE for o in oks):
        return NOT_DISTINGUISHABLE
    return SUPPORTED


#: The three ways every comparison is shown (issue 16), when the run labels its jobs with presets
#: (``preset`` sweep axis, renderers/presets.py): the paper-literal preset, the defaults, the tuned.
PRESET_WAYS = ("paper", "default", "tuned")


def _preset_row(rows, scene, renderer, preset) -> dict | None:
    """The job of ``renderer`` on ``scene`` run under ``preset``, else ``None``."""
    cand = [r for r in _rows(rows, scene, renderer) if r.get("preset") == preset]
    return cand[0] if cand else None


def _alias_row(rows, scene, renderer, preset) -> dict | None:
    """The job of ``renderer`` on ``scene`` that also stands for ``preset`` (the preset's knobs equal that
    job's, so the run rendered them once: :data:`~harness.batch.jobs.PRESET_ALIASES_COLUMN`)."""
    for r in _rows(rows, scene, renderer):
        also = r.get(PRESET_ALIASES_COLUMN)
        if isinstance(also, str) and preset in also.split(","):
            return r
    return None


def _way_row(rows, scene, renderer, way) -> tuple[dict | None, str | None]:
    """(job, note) of ``renderer`` under preset ``way``: the job that ran it (no note), else the job that
    stands for it because its knobs are the same (noted), else ``(None, None)``."""
    row = _preset_row(rows, scene, renderer, way)
    if row is not None:
        return row, None
    row = _alias_row(rows, scene, renderer, way)
    if row is not None:
        return row, f"{renderer.upper()}: {way} = its {row.get('preset') or 'sweep point'}"
    return None, None


def _way_value(r: dict, metric: str) -> str:
    """``value [lo, hi]`` of a three-ways cell; a leak metric of a job whose lit region is dark (below
    LEAK_MIN_LIT_RATIO of Mitsuba's) is not a leak figure and says so (the claim itself skips such jobs)."""
    lit = r.get("leak.lit_ratio")
    if metric.startswith("leak.") and is_number(lit) and lit < LEAK_MIN_LIT_RATIO:
        return f"n/a (lit-region light {lit:.2g}x Mitsuba's: no leak to measure)"
    return _iv(r, metric)


#: What the three ways show, per claim: the metrics the claim itself judges, each with its 95 % interval.
QUALITY_WAY_METRICS = ("total.relmse",)
LEAK_WAY_METRICS = ("leak.leaked_light", "leak.blocked_fraction")


def _three_ways(rows, scene, a_name, b_name, metrics=QUALITY_WAY_METRICS) -> str:
    """``"paper / default / tuned: <metric> A [lo, hi] vs B [lo, hi] ..."``, or ``""`` when neither technique
    ran a ``paper`` or ``tuned`` preset on ``scene``.

    ``metrics`` are the ones the claim judges (the quality claims: total relMSE, each with its scale-fitted
    value, the error after the best single global factor; the leak claim: leaked light and blocked
    fraction), each with its interval when the row has one.  A way is shown only when at least one side
    ran that preset.  A side whose preset equals another job's knobs (the run rendered it once) is that
    job, said (e.g. "LRSM: tuned = its default"); a side without the preset (VCT has no ``paper`` one)
    has its default job stand in, said.  A way neither side ran is left out: the default's numbers are
    never printed under another preset's name.
    """
    parts = []
    for way in PRESET_WAYS:
        if way == "default":
            a, b, notes = _preset_row(rows, scene, a_name, way), _preset_row(rows, scene, b_name, way), []
        else:
            (a, note_a), (b, note_b) = _way_row(rows, scene, a_name, way), _way_row(rows, scene, b_name, way)
            if a is None and b is None:
                continue
            notes = [n for n in (note_a, note_b) if n]
            if a is None:
                a = _preset_row(rows, scene, a_name, "default")
                notes.append(f"{a_name.upper()}: its default, no {way} preset run")
            if b is None:
                b = _preset_row(rows, scene, b_name, "default")
                notes.append(f"{b_name.upper()}: its default, no {way} preset run")
        if a is None or b is None:
            continue
        note = f" ({'; '.join(notes)})" if notes else ""
        shown = []
        for m in metrics:
            text = f"{m} {_way_value(a, m)} vs {_way_value(b, m)}"
            if m.endswith("relmse"):
                fit = m.replace("relmse", "relmse_scaled")
                text += f" (scale-fitted {_f(a.get(fit))} vs {_f(b.get(fit))})"
            shown.append(text)
        parts.append(f"{way}: {', '.join(shown)}{note}")
    if not any(not p.startswith("default:") for p in parts):
        return ""
    return f" [{scene}, {a_name.upper()} vs {b_name.upper()} three ways — " + "; ".join(parts) + "]"


def _placements_note(row: dict, label: str) -> str:
    """``"; VCT: mean of 4 grid_phase placements, interval spanning them"`` for a pooled row, else ``""``."""
    n = row.get("placements")
    if not is_number(n) or n <= 1:
        return ""
    return f"; {label}: mean of {int(n)} {row.get('placements.knobs') or 'placement'} placements, interval spanning them"


#: How the quality claims pick the configuration each technique is judged by (:func:`_judged_pair`).
JUDGED_BY = ("each technique's equal-budget tuned preset (`lrsm tune`: the same number of evaluations per "
             "technique) where the run has one for both; otherwise each one's best configuration of the run "
             "on that scene, a choice made on the judged scene that favours the technique run in more "
             "configurations (the counts are given)")


def _tuned_row(rows, scene, renderer) -> dict | None:
    return _preset_row(rows, scene, renderer, "tuned") or _alias_row(rows, scene, renderer, "tuned")


def _judged_pair(rows, scene, a_tech: str = "lrsm", b_tech: str = "vct") -> tuple[dict | None, dict | None, str]:
    """The rows the quality claims compare on ``scene`` and how they were chosen (:data:`JUDGED_BY`).

    Both techniques' ``tuned`` presets when the run has both: an equal tuning budget. Otherwise each
    one's best row: the minimum total relMSE over all its configurations of the run on this very scene
    (in the default run LRSM 10, VCT 2 after pooling placements), which is said in the text.
    """
    a, b = _tuned_row(rows, scene, a_tech), _tuned_row(rows, scene, b_tech)
    if a is not None and b is not None:
        return a, b, "equal-budget tuned presets"
    a, b = _best(rows, scene, a_tech), _best(rows, scene, b_tech)
    na, nb = len(_rows(rows, scene, a_tech)), len(_rows(rows, scene, b_tech))
    return a, b, (f"best of {na} {a_tech.upper()} and {nb} {b_tech.upper()} configurations of this run, "
                  "chosen on this scene")


def _claim_vct(rows) -> Claim:
    claim = "Quality similar to voxel cone tracing (VCT)"
    basis = (f"LRSM vs VCT per scene, judged by {JUDGED_BY}; similar = SSIM within {SIMILAR_SSIM_DELTA} "
             f"and relMSE at most {SIMILAR_RELMSE_RATIO}x VCT's, on every scene, judged with both 95 % "
             f"intervals (overlapping the threshold: not distinguishable)")
    scenes = sorted({_scene_of(r) for r in rows if r.get("renderer") == "lrsm"})
    texts, oks = [], []
    for s in scenes:
        a, b, how = _judged_pair(rows, s)
        if a is None or b is None:
            continue
        ok, text = _similar(a, b)
        if ok is None:
            continue
        texts.append(f"{s}: {text} (LRSM vs VCT, {how}{_placements_note(a, 'LRSM')}{_placements_note(b, 'VCT')}) → {_word(ok)}" + _three_ways(rows, s, "lrsm", "vct"))
        oks.append(ok)
    if not oks:
        return Claim(claim, "no scene has both LRSM and VCT results (add renderers lrsm and vct to the run "
                     "config)", NOT_MEASURED, basis)
    return Claim(claim, "; ".join(texts), _overall(oks), basis)


def _leak_scenes(rows) -> list[str]:
    """Scenes of the run with leak-scene columns (a declared zero region, scenes/leak.py), in row order."""
    out = []
    for r in rows:
        s = _scene_of(r) or r.get("scene")
        if is_number(r.get("leak.leaked_light")) and s not in out:
            out.append(s)
    return out


def _iv(r: dict, key: str) -> str:
    """``"value [lo, hi]"`` of ``r[key]`` (the band only when the row has its interval)."""
    return f"{_f(r.get(key))}{_iv_text(r, key, '.4g')}"


def _claim_rsm(rows) -> Claim:
    """Judged on the leak scenes (issue 15): light only occlusion can remove, with intervals."""
    claim = "Better than plain RSM where occlusion matters (no light leaking through occluders)"
    basis = ("every leak scene of the run (a region whose true indirect light is zero by occlusion alone, "
             "scenes/leak.py), each technique's default configuration (paper and tuned presets shown three "
             "ways): LRSM's leaked light (zero-region / own lit-region light) must be below RSM's and its "
             "blocked fraction (1 - with/without occluder) above RSM's, each with the two 95 % tile-bootstrap "
             "intervals apart (overlapping: not distinguishable); a technique whose lit-region light is below "
             f"{LEAK_MIN_LIT_RATIO:g}x Mitsuba's has no leak to measure")
    scenes = _leak_scenes(rows)
    if not scenes:
        return Claim(claim, "no leak scene in this run (add leak-thin, leak-thick, leak-window with renderers "
                     "lrsm and rsm to the run config)", NOT_MEASURED, basis)
    checks, parts = [], []
    for s in scenes:
        # the default configuration, not the lowest indirect relMSE: on a leak scene a nearly black image
        # (e.g. the paper preset) has the lowest indirect relMSE and would "leak" 0/0
        a = _preset_row(rows, s, "lrsm", "default") or _best(rows, s, "lrsm")
        b = _preset_row(rows, s, "rsm", "default") or _best(rows, s, "rsm")
        if a is None or b is None or not (is_number(a.get("leak.leaked_light"))
                                          and is_number(b.get("leak.leaked_light"))):
            parts.append(f"{s}: LRSM or RSM results missing")
            continue
        dark = [n for n, r in (("LRSM", a), ("RSM", b))
                if is_number(r.get("leak.lit_ratio")) and r["leak.lit_ratio"] < LEAK_MIN_LIT_RATIO]
        if dark:
            parts.append(f"{s}: {' and '.join(dark)} lit-region light below {LEAK_MIN_LIT_RATIO:g}x Mitsuba's "
                         "(no leak to measure)")
            checks.append(False)
            continue
        verdicts = [compare_intervals(a, b, "leak.leaked_light", higher_is_better=False)]
        text = (f"{s}: leaked light {_iv(a, 'leak.leaked_light')} (LRSM) vs {_iv(b, 'leak.leaked_light')} (RSM), "
                f"Mitsuba {_f(a.get('leak.ref_leaked_light'))}{_placements_note(a, 'LRSM')}")
        if is_number(a.get("leak.blocked_fraction")) and is_number(b.get("leak.blocked_fraction")):
            verdicts.append(compare_intervals(a, b, "leak.blocked_fraction", higher_is_better=True))
            text += (f"; blocked fraction {_iv(a, 'leak.blocked_fraction')} vs {_iv(b, 'leak.blocked_fraction')}, "
                     f"Mitsuba {_f(a.get('leak.ref_blocked_fraction'))}")
        ok = False if "worse" in verdicts else (NOT_DISTINGUISHABLE if NOT_DISTINGUISHABLE in verdicts
                                                 else True)
        parts.append(text + {True: " → better", False: " → not better"}.get(ok, " → not distinguishable"))
        checks.append(ok)
    if not checks:
        return Claim(claim, "; ".join(parts), NOT_MEASURED, basis)
    if len(checks) < len(scenes):  # a leak scene without both techniques is not a pass
        checks.append(False)
    three = "".join(_three_ways(rows, s, "lrsm", "rsm", LEAK_WAY_METRICS) for s in scenes)
    return Claim(claim, "; ".join(parts) + three, _overall(checks), basis)


def _blur_knob(rows) -> str | None:
    keys = sorted({k for r in rows if r.get("renderer") == "lrsm" for k in r
                   if k.startswith("cfg.") and "blur" in k.lower()})
    if "cfg.blur" in keys:
        return "cfg.blur"
    return keys[0] if keys else None


def _blur_on(v) -> bool:
    if isinstance(v, str):
        return v.strip().lower() not in ("", "0", "false", "off", "none", "no")
    return bool(v)


def _claim_stripes(rows) -> Claim:
    claim = "Striped artifacts appear in complex scenes; a blur pass is needed to remove them"
    basis = (f"mean total.stripe_score of LRSM without blur vs with blur (scene '{COMPLEX_SCENE}' if run, "
             f"else all scenes); supported if without > {STRIPE_PRESENT_SCORE} (stripes appear) and "
             f">= {STRIPE_REDUCTION_RATIO}x with (blur removes them)")
    knob = _blur_knob(rows)
    if knob is None:
        return Claim(claim, "LRSM has no blur knob in this run's results", NOT_MEASURED, basis)
    lr = _rows(rows, COMPLEX_SCENE, "lrsm") or _rows(rows, None, "lrsm")
    where = COMPLEX_SCENE if _rows(rows, COMPLEX_SCENE, "lrsm") else "all scenes"
    off = [r["total.stripe_score"] for r in lr if not _blur_on(r.get(knob)) and is_number(r.get("total.stripe_score"))]
    on = [r["total.stripe_score"] for r in lr if _blur_on(r.get(knob)) and is_number(r.get("total.stripe_score"))]
    if not off or not on:
        return Claim(claim, f"{where}: stripe scores not available both with and without {knob[4:]} "
                     f"(sweep lrsm's '{knob[4:]}' over 0 and a radius > 0 in the run config)", NOT_MEASURED, basis)
    m_off, m_on = sum(off) / len(off), sum(on) / len(on)
    text = (f"{where}: stripe score {_f(m_off)} without {knob[4:]} ({len(off)} job(s)), "
            f"{_f(m_on)} with ({len(on)} job(s))")
    if m_off <= STRIPE_PRESENT_SCORE:
        if where == COMPLEX_SCENE:
            return Claim(claim, text + " — no stripes without blur", NOT_SUPPORTED, basis)
        return Claim(claim, text + f" — no stripes in these scenes; '{COMPLEX_SCENE}' (the complex scene) "
                     "was not run with a blur sweep", NOT_MEASURED, basis)
    return Claim(claim, text, SUPPORTED if m_off >= STRIPE_REDUCTION_RATIO * m_on else NOT_SUPPORTED, basis)


def _claim_glossy(rows) -> Claim:
    claim = "Supports glossy indirect reflections"
    basis = (f"scene '{GLOSSY_SCENE}': LRSM vs VCT, judged by {JUDGED_BY}, with the same similarity rule as "
             "above (VCT traces a glossy cone)")
    a, b, how = _judged_pair(rows, GLOSSY_SCENE)
    if a is None:
        return Claim(claim, f"scene '{GLOSSY_SCENE}' not run with LRSM (add it, with renderers lrsm and vct, "
                     "to the run config)", NOT_MEASURED, basis)
    if b is None:
        return Claim(claim, f"{GLOSSY_SCENE}: LRSM relMSE {_f(a.get('total.relmse'))}, SSIM "
                     f"{_f(a.get('total.ssim'), '.3f')}; no VCT result to compare with", NOT_MEASURED, basis)
    ok, text = _similar(a, b)
    if ok is None:
        return Claim(claim, "quality columns missing", NOT_MEASURED, basis)
    return Claim(claim, f"{GLOSSY_SCENE}: {text} (LRSM vs VCT, {how}) → {_word(ok)}"
                 + _three_ways(rows, GLOSSY_SCENE, "lrsm", "vct"), _overall([ok]), basis)


def _resolution(row: dict, run_info: dict) -> tuple[int, int] | None:
    for wk, hk in (("width", "height"), ("size.width", "size.height")):
        if is_number(row.get(wk)) and is_number(row.get(hk)):
            return int(row[wk]), int(row[hk])
    size = row.get("size")
    if isinstance(size, str) and "x" in size:
        try:
            w, h = size.lower().split("x")
            return int(w), int(h)
        except ValueError:
            pass
    if isinstance(size, (list, tuple)) and len(size) == 2:
        return int(size[0]), int(size[1])
    cfg = run_info.get("config") if isinstance(run_info.get("config"), dict) else run_info
    scenes = list(run_info.get("scenes") or []) + list(cfg.get("scenes", []) if isinstance(cfg, dict) else [])
    for s in scenes:
        if isinstance(s, dict) and (s.get("key") in (row.get("scene_key"), row.get("scene"))
                                    or s.get("name") in (row.get("scene"), row.get("scene_key"))) and s.get("size"):
            return int(s["size"][0]), int(s["size"][1])
    return None


def _provenance(run_info: dict) -> dict:
    """The run's provenance record (``run.json``'s ``provenance``; older files kept its keys at the top)."""
    return run_info.get("provenance") if isinstance(run_info.get("provenance"), dict) else run_info


def _gl_renderer(row: dict, run_info: dict) -> str:
    if row.get("gl_renderer"):
        return str(row["gl_renderer"])
    prov = _provenance(run_info)
    for k in ("gl_renderer", "gl"):
        v = prov.get(k) if isinstance(prov, dict) else None
        if isinstance(v, str):
            return v
        if isinstance(v, dict) and v.get("renderer"):
            return str(v["renderer"])
    return "unknown GL renderer"


def _claim_fps(rows, run_info) -> Claim:
    claim = (f"{PAPER_FPS} fps at {PAPER_RESOLUTION[0]}x{PAPER_RESOLUTION[1]} in Crytek Sponza "
             f"on an NVIDIA {PAPER_GPU}")
    basis = ("frame time of the fastest LRSM configuration on Sponza; only comparable on the paper's GPU "
             "at its resolution, and never on a software rasterizer")
    lr = [r for r in _rows(rows, COMPLEX_SCENE, "lrsm") if is_number(r.get("time.total_ms"))]
    if not lr:
        any_lr = [r for r in _rows(rows, None, "lrsm") if is_number(r.get("time.total_ms"))]
        if not any_lr:
            return Claim(claim, "no LRSM frame time in this run", NOT_MEASURED, basis)
        r = min(any_lr, key=lambda r: r["time.total_ms"])
        res = _resolution(r, run_info)
        where = f"{_scene_of(r)}, {res[0]}x{res[1]}" if res else _scene_of(r)
        return Claim(claim, f"Sponza not run; fastest LRSM frame elsewhere: {_f(r['time.total_ms'], '.1f')} ms "
                     f"({where} on {_gl_renderer(r, run_info)})", NOT_MEASURED, basis)
    r = min(lr, key=lambda r: r["time.total_ms"])
    ms = float(r["time.total_ms"])
    res = _resolution(r, run_info)
    gl = _gl_renderer(r, run_info)
    res_text = f"{res[0]}x{res[1]}" if res else "unknown size"
    text = f"{ms:.1f} ms/frame ({1000.0 / ms:.2f} fps) at {res_text} on {gl}" if ms > 0 else \
        f"{ms} ms/frame at {res_text} on {gl}"
    software = any(m in gl.lower() for m in SOFTWARE_GL_MARKERS)
    same_gpu = PAPER_GPU.lower().replace(" ", "") in gl.lower().replace(" ", "")
    if software or not same_gpu or res != PAPER_RESOLUTION:
        why = "software rasterizer" if software else ("different GPU" if not same_gpu else "different resolution")
        return Claim(claim, f"{text} — {why}, not comparable", NOT_MEASURABLE, basis)
    fps = 1000.0 / ms if ms > 0 else 0.0
    return Claim(claim, text, SUPPORTED if fps >= PAPER_FPS else NOT_SUPPORTED, basis)


def _work_text(a: dict, b: dict) -> str:
    """``"; texel lookups/px A vs B, texel fetches/px A vs B"`` from the technique passes' work counters
    (the fetches where both rows have them), or ``""`` without counters."""
    import math

    from renderers.gl.counters import technique_work

    wa, wb = technique_work(a, prefix="stats.work."), technique_work(b, prefix="stats.work.")
    if not (wa and wb):
        return ""
    text = f"; texel lookups/px {wa.lookups:.0f} vs {wb.lookups:.0f}"
    if math.isfinite(wa.texels) and math.isfinite(wb.texels):
        text += f", texel fetches/px {wa.texels:.0f} vs {wb.texels:.0f}"
    return text


#: Fewest pooled cost rounds that can call a scene faster or slower: the rule "every per-round ratio on one
#: side of 1" is a sign test, and under a true ratio of 1 all n rounds fall on one side with probability
#: 2^(1 - n) (either side), so n >= 6 keeps a false "faster"/"slower" below 5 % (one round: 100 %, the
#: rule then reads any single frame pair as a verdict).
MIN_COST_ROUNDS = 6


def _claim_cost(rows, info) -> Claim:
    claim = "Faster than voxel cone tracing, because it skips voxelization"
    basis = ("each technique's default configuration; frame time of LRSM / VCT per round of frames interleaved "
             "in one process (harness/batch/cost.py, timing.interleaved), median and range over rounds: "
             "faster if the largest per-round ratio is below 1, slower if the smallest is above 1, else not "
             f"distinguishable (a sign test: with fewer than {MIN_COST_ROUNDS} rounds a scene is not distinguishable, "
             "since all n rounds of two equal techniques fall on one side of 1 with probability 2^(1 - n)); "
             "on every scene. The rounds run in timing.cost_batches batches at different points "
             "of the run (before and after the scene's jobs) and are pooled, since the rounds of one batch lie "
             "seconds apart; separate runs on a shared machine can still move a scene's median (README, Cost), so a "
             "per-scene label close to 1 is a statement about this run. Texel lookups and texel fetches (lookups x the texels each filtered "
             "lookup reads) are the work counters of the techniques' own passes (hardware-independent); frame "
             "times on a software rasterizer say nothing about a GPU")
    texts, oks = [], []
    for s in sorted({_scene_of(r) for r in rows if r.get("renderer") == "lrsm"}):
        a, b = _preset_row(rows, s, "lrsm", "default"), _preset_row(rows, s, "vct", "default")
        if a is None or b is None or not is_number(a.get("cost.vs_vct")):
            continue
        med, lo, hi = (float(a.get(k, "nan")) for k in ("cost.vs_vct", "cost.vs_vct.lo", "cost.vs_vct.hi"))
        n = int(float(a.get("cost.rounds"))) if is_number(a.get("cost.rounds")) else 0
        few = n < MIN_COST_ROUNDS
        ok = NOT_DISTINGUISHABLE if few else True if hi < 1.0 else False if lo > 1.0 else NOT_DISTINGUISHABLE
        nb = int(a.get("cost.batches")) if is_number(a.get("cost.batches")) else 1
        texts.append(f"{s}: {med:.2f}x [{lo:.2f}, {hi:.2f}] of VCT's frame over {n} "
                     f"rounds{f' in {nb} batches' if nb > 1 else ''}{_work_text(a, b)} → "
                     + (f"not distinguishable (too few rounds: a verdict needs {MIN_COST_ROUNDS}; raise "
                        "timing.repeats or timing.cost_batches)" if few else
                        {True: "faster", False: "slower"}.get(ok, "not distinguishable")))
        oks.append(ok)
    if not oks:
        return Claim(claim, "no scene has interleaved LRSM and VCT default frames (run both with "
                     "timing.interleaved = true)", NOT_MEASURED, basis)
    gl = _gl_renderer(next(r for r in rows if r.get("renderer") == "lrsm"), info)
    where = ""
    if any(m in gl.lower() for m in SOFTWARE_GL_MARKERS):
        cpu = _provenance(info).get("cpu")
        cpu = cpu if isinstance(cpu, str) else "an unrecorded CPU"
        # measured: the same code gave Cornell 1.19x on one 2-core machine and 0.72x-0.93x on an AMD EPYC one
        where = (f" (on {gl}, a software rasterizer, running on {cpu}: not a GPU, and the ratio moves with the "
                 "CPU that runs it)")
    return Claim(claim, "; ".join(texts) + where, _overall(oks), basis)


def evaluate_claims(rows: list[dict], *, run_info: dict | None = None) -> list[Claim]:
    """The paper's claims, each with this run's measurement and verdict.

    Parameters
    ----------
    rows : list of dict
        Result rows (``scene``, ``renderer``, metric, ``time.*`` and ``cfg.*`` columns).
    run_info : dict, keyword-only
        The run's ``run.json`` (resolution and GL renderer fallbacks).

    Returns
    -------
    list of Claim
        Speed, similarity to VCT, advantage over RSM, cost against VCT, stripes/blur, glossy support — in
        that order.
    """
    info = run_info or {}
    rows = pool_placements(rows)  # a sweep over a placement knob (VCT grid_phase) is one configuration
    return [_claim_fps(rows, info), _claim_vct(rows), _claim_rsm(rows), _claim_cost(rows, info),
            _claim_stripes(rows), _claim_glossy(rows)]
