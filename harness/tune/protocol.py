"""The equal-budget tuning protocol behind ``lrsm tune``.

1. Per technique, ``budget // techniques`` candidate configurations: its default first, then seeded
   Sobol or random points of its knob space (:mod:`harness.tune.space`), each distinct from the
   others and from the default (fewer only where the space holds fewer); written as presets
   ``t000, t001, ...`` to ``<run>/candidates.toml``.
2. A batch run ``<run>/tune/`` (the resumable job store of :mod:`harness.batch`) renders every
   candidate on every tuning scene; a candidate's score is the mean of the objective column over
   the tuning scenes, its cost the mean ``time.total_ms``.
3. The best candidate of each technique becomes its ``tuned`` preset (``<run>/tuned-presets.toml``,
   nameable from run configs with ``presets = ".../tuned-presets.toml"`` and ``preset = "tuned"``).
4. A batch run ``<run>/eval/`` renders ``default``, ``tuned`` (and ``paper`` where the technique has
   one) on the evaluation scenes.
5. ``<run>/tuning.html`` + ``tuning.svg``: error against cost of every candidate with each
   technique's Pareto front, the chosen presets and the held-out evaluation.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .config import TuneConfig
from .presets_io import write_presets

__all__ = ["TuneResult", "run_tuning", "candidate_names", "score_candidates"]


@dataclass
class TuneResult:
    """What :func:`run_tuning` wrote and chose."""

    run_dir: Path
    presets_path: Path
    page_path: Path
    chosen: dict = field(default_factory=dict)      # renderer -> {"preset", "knobs", "score", "cost_ms"}
    candidates: list = field(default_factory=list)  # dicts: renderer, preset, knobs, score, cost_ms
    evaluation: list = field(default_factory=list)  # dicts: scene, renderer, preset, metrics...
    evaluations_per_technique: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)


def candidate_names(n: int) -> list[str]:
    return [f"t{i:03d}" for i in range(n)]


def default_point(space) -> dict:
    """The technique's default configuration on ``space``'s knobs (candidate ``t000``; a tuned knob is
    never also fixed in ``[knobs.<renderer>]``, the config refuses that)."""
    from renderers.registry import renderer_class

    defaults = renderer_class(space.renderer).Config().to_dict()
    return {dim.knob: defaults.get(dim.knob) for dim in space.dims}


def _candidates(cfg: TuneConfig) -> dict[str, dict[str, dict]]:
    """Per technique: ``t000`` = its defaults, then distinct points of its space that differ from them."""
    out = {}
    for k, space in enumerate(cfg.spaces):
        points = [{}] + space.sample(cfg.per_technique - 1, seed=cfg.seed + 7919 * k, method=cfg.method,
                                     exclude=(default_point(space),))
        out[space.renderer] = dict(zip(candidate_names(len(points)), points))
    return out


def _run(data: dict, *, cfg: TuneConfig, run_dir: Path, executor, progress, force, cache_dir):
    from harness.batch import parse_run_config, run_batch

    rc = parse_run_config(data, source=cfg.file, base_dir=run_dir)
    return run_batch(rc, out_dir=run_dir, force=force, executor=executor, cache_dir=cache_dir, progress=progress)


def _run_data(cfg: TuneConfig, name: str, scenes, renderers: dict, presets: Path) -> dict:
    ref = {"spp": int(cfg.reference.get("spp", 64)), "seed": int(cfg.reference.get("seed", 1))}
    return {"name": name, "size": list(cfg.size), "presets": str(presets), "reference": ref,
            "equal_quality": {"enabled": False}, "comparison": {"flip": False, "maps": False},
            "timing": {"interleaved": False},  # the tuning page's cost axis is each candidate's own frame median
            "scenes": [{"name": s} for s in scenes], "renderers": renderers}


def _read_rows(run_dir: Path) -> list[dict]:
    import pandas as pd

    path = run_dir / "results.csv"
    if not path.is_file():
        return []
    df = pd.read_csv(path, keep_default_na=False, na_values=[""])
    return df.to_dict(orient="records")


def score_candidates(rows: list[dict], *, objective: str, scenes, renderer: str) -> list[dict]:
    """Per preset of ``renderer``: mean ``objective`` and mean ``time.total_ms`` over ``scenes``
    (NaN score when a scene's row is missing or not finite)."""
    by: dict[str, dict] = {}
    for r in rows:
        if r.get("renderer") != renderer or not isinstance(r.get("preset"), str) or not r["preset"]:
            continue
        by.setdefault(r["preset"], {})[str(r.get("scene"))] = r
    out = []
    for preset, per_scene in sorted(by.items()):
        vals = [per_scene.get(s, {}).get(objective) for s in scenes]
        cost = [per_scene.get(s, {}).get("time.total_ms") for s in scenes]
        ok = all(isinstance(v, (int, float)) and np.isfinite(v) for v in vals)
        out.append({"renderer": renderer, "preset": preset,
                    "score": float(np.mean(vals)) if ok else float("nan"),
                    "cost_ms": float(np.mean([c for c in cost if isinstance(c, (int, float))] or [np.nan]))})
    return out


def run_tuning(cfg: TuneConfig, *, out_dir: Path | str = "reports", executor=None, progress=None,
               force: bool = False, cache_dir=None) -> TuneResult:
    """Run the protocol of the module docstring; resumable (finished jobs are skipped)."""
    from harness.batch.store import safe_name
    from harness.references import default_cache_dir
    from renderers.presets import builtin_presets

    from .page import write_tuning_page

    run_dir = (Path(out_dir) / safe_name(cfg.name)).resolve()  # absolute: the run configs below name files in it
    run_dir.mkdir(parents=True, exist_ok=True)
    if cache_dir is None:
        cache_dir = cfg.reference.get("cache_dir") or default_cache_dir()
    cands = _candidates(cfg)
    cand_path = write_presets(run_dir / "candidates.toml", cands,
                              header=f"lrsm tune: candidate configurations ({cfg.method}, seed {cfg.seed}); "
                                     "t000 = the defaults")
    renderers = {r: {"knobs": cfg.fixed.get(r, {}), "include_base": False, "sweep": {"preset": list(named)}}
                 for r, named in cands.items()}
    res = _run(_run_data(cfg, "tune", cfg.sources("tune"), renderers, cand_path), cfg=cfg, run_dir=run_dir,
               executor=executor, progress=progress, force=force, cache_dir=cache_dir)
    rows = _read_rows(res.run_dir)
    result = TuneResult(run_dir=run_dir, presets_path=run_dir / "tuned-presets.toml",
                        page_path=run_dir / "tuning.html", warnings=list(cfg.warnings))
    tuned = {}
    for r, named in cands.items():
        scored = score_candidates(rows, objective=cfg.objective, scenes=cfg.tune_scenes, renderer=r)
        for s in scored:
            s["knobs"] = named.get(s["preset"], {})
        result.candidates += scored
        result.evaluations_per_technique[r] = len(scored)
        finite = [s for s in scored if np.isfinite(s["score"])]
        if not finite:
            result.warnings.append(f"{r}: no candidate has a finite '{cfg.objective}' on every tuning scene; "
                                   "its tuned preset is its default")
            best = {"preset": "t000", "knobs": {}, "score": float("nan"), "cost_ms": float("nan")}
        else:
            best = min(finite, key=lambda s: s["score"])
        result.chosen[r] = {k: best[k] for k in ("preset", "knobs", "score", "cost_ms")}
        tuned[r] = {"tuned": dict(best["knobs"])}
    for r, named in cands.items():
        if len(named) < cfg.per_technique:
            result.warnings.append(f"{r}: its knob space holds only {len(named) - 1} configuration(s) besides its "
                                   f"defaults, so it got {len(named)} evaluations, not {cfg.per_technique} (its space "
                                   "was searched exhaustively; widen it to use the whole budget)")
    counts = set(result.evaluations_per_technique.values())
    if len(counts) > 1:
        result.warnings.append(f"distinct evaluations differ between techniques {result.evaluations_per_technique} "
                               "(identical candidates are rendered once)")
    header = (f"lrsm tune {cfg.file}: tuned presets, objective mean {cfg.objective} over "
              f"{', '.join(cfg.tune_scenes)}; {cfg.per_technique} evaluations per technique ({cfg.method}, "
              f"seed {cfg.seed})\nuse from a run config: presets = \"{result.presets_path}\", "
              "[renderers.<name>] preset = \"tuned\"")
    write_presets(result.presets_path, tuned, header=header)
    eval_renderers = {}
    for r in cands:
        names = ["default", "tuned"] + (["paper"] if builtin_presets(r).get("paper") else [])
        eval_renderers[r] = {"knobs": cfg.fixed.get(r, {}), "include_base": False, "sweep": {"preset": names}}
    res_eval = _run(_run_data(cfg, "eval", cfg.sources("eval"), eval_renderers, result.presets_path), cfg=cfg,
                    run_dir=run_dir, executor=executor, progress=progress, force=force, cache_dir=cache_dir)
    result.evaluation = _read_rows(res_eval.run_dir)
    write_tuning_page(result, cfg)
    return result
