"""Tuning configs (TOML) -> a validated :class:`TuneConfig`.  Example: ``harness/configs/tune-small.toml``.

Keys: ``name``, ``size = [w, h]``, ``budget`` (evaluations in all, split equally over the
techniques: each gets ``budget // techniques``, the first of which is its default configuration),
``method`` (``sobol`` | ``random``), ``seed``, ``objective`` (a result column of :data:`OBJECTIVES`, mean over
the tuning scenes, lower is better; default ``indirect.relmse``), ``tune_scenes`` and ``eval_scenes`` (shipped
names or paths to scene ``.toml`` / ``.gltf`` / ``.glb`` files, relative to the tuning config; a scene counts as the same
on both lists when it resolves to the same file), ``[reference]`` (``spp``, ``seed``, ``cache_dir``), ``[knobs.<renderer>]`` (fixed knobs
applied to every evaluation, e.g. a small ``rsm_size``) and ``[techniques.<renderer>]`` (the knob
space, see :func:`harness.tune.space.build_space`).
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from scenes.errors import ConfigError, suggest

from .space import METHODS, KnobSpace, build_space

__all__ = ["TuneConfig", "load_tune_config", "parse_tune_config"]

_TOP = {"name", "description", "size", "budget", "method", "seed", "objective", "tune_scenes", "eval_scenes",
        "reference", "techniques", "knobs"}
_REFERENCE = {"spp", "seed", "cache_dir"}

#: Result columns the tuner may minimise: per component the error metrics whose lower value is better
#: (harness/comparison.py), the leak scenes' leaked light, and the frame time.
LOWER_IS_BETTER = ("relmse", "relmse_scaled", "mare", "flip", "de2000_mean", "de2000_p95")
OBJECTIVES = tuple(f"{c}.{m}" for c in ("total", "indirect") for m in LOWER_IS_BETTER) + (
    "leak.leaked_light", "time.total_ms")
#: Columns whose higher value is better: refused, since the tuner keeps the lowest mean.
HIGHER_IS_BETTER = tuple(f"{c}.{m}" for c in ("total", "indirect") for m in ("psnr", "ssim")) + (
    "leak.blocked_fraction",)


@dataclass(frozen=True)
class TuneConfig:
    """A validated tuning config (see the module docstring)."""

    file: str
    name: str
    size: tuple[int, int]
    budget: int
    method: str
    seed: int
    objective: str
    tune_scenes: tuple[str, ...]  # scene names, as in the results' ``scene`` column
    eval_scenes: tuple[str, ...]
    spaces: tuple[KnobSpace, ...]
    fixed: dict = field(default_factory=dict)
    reference: dict = field(default_factory=dict)
    description: str = ""
    warnings: tuple[str, ...] = ()
    tune_sources: tuple[str, ...] = ()  # what the batch runs load: a shipped name or an absolute file path
    eval_sources: tuple[str, ...] = ()

    def sources(self, which: str) -> tuple[str, ...]:
        """The scenes to load for ``"tune"`` or ``"eval"`` (parallel to ``tune_scenes`` / ``eval_scenes``)."""
        return self.tune_sources if which == "tune" else self.eval_sources

    @property
    def per_technique(self) -> int:
        """Evaluations each technique gets (the same for all)."""
        return self.budget // len(self.spaces)


def load_tune_config(path: Path | str) -> TuneConfig:
    """Read and validate a tuning config file (errors name the file and the key)."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(str(p), None, "tuning config file not found", "give the path of a tuning .toml "
                          "(e.g. harness/configs/tune-small.toml)")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(p), None, f"not a valid TOML file: {exc}") from exc
    return parse_tune_config(data, source=str(p), base_dir=p.resolve().parent)


def _scenes(data, key, source, base_dir) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(names, sources) of a scene list: a shipped name stands for itself; a path (relative to the
    tuning config) must be a scene .toml, whose ``name`` (else its file stem) is the results' scene."""
    from scenes.loader import GLTF_SUFFIXES, looks_like_scene_path, missing_scene_file, shipped_scenes

    shipped = shipped_scenes()
    v = data.get(key)
    if not isinstance(v, list) or not v or not all(isinstance(s, str) for s in v):
        raise ConfigError(source, key, f"expected a non-empty list of scene names, got {v!r}",
                          f'e.g. {key} = ["cornell"]')
    names, sources = [], []
    for s in v:
        if s in shipped:
            names.append(s)
            sources.append(s)
            continue
        cand = Path(s)
        if not cand.is_absolute() and base_dir is not None:
            cand = Path(base_dir) / cand
        if not cand.is_file() and looks_like_scene_path(s):
            msg, fix = missing_scene_file(s, cand.resolve(), "the tuning config's folder")
            raise ConfigError(source, key, msg, fix)
        if not cand.is_file():
            raise ConfigError(source, key, f"unknown scene '{s}'{suggest(s, shipped)}",
                              f"use one of {', '.join(shipped)} or a path to a scene .toml or "
                              ".gltf/.glb file (relative to the tuning config)")
        try:
            if cand.suffix.lower() in GLTF_SUFFIXES:  # a glTF file is a whole scene named after its file
                scene_name = cand.stem
            else:
                scene_name = tomllib.loads(cand.read_text(encoding="utf-8")).get("name", cand.stem)
        except (tomllib.TOMLDecodeError, UnicodeDecodeError, OSError) as exc:
            raise ConfigError(source, key, f"scene '{s}' ({cand}) is not a readable scene TOML file: {exc}",
                              "fix the scene file (lrsm inspect FILE shows what is wrong)") from exc
        names.append(str(scene_name) if isinstance(scene_name, str) and scene_name.strip() else cand.stem)
        sources.append(str(cand.resolve()))
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ConfigError(source, key, f"scene name(s) {', '.join(dup)} listed twice (the results tell scenes "
                          "apart by name)", "list each scene once; give your own scene files distinct names")
    return tuple(names), tuple(sources)


def parse_tune_config(data: dict, *, source: str = "<tune config>", base_dir: Path | str | None = None) -> TuneConfig:
    """Validate a parsed tuning config mapping (see :func:`load_tune_config`); scene paths are
    relative to ``base_dir`` (the config file's folder)."""
    for k in data:
        if k not in _TOP:
            raise ConfigError(source, k, f"unknown key '{k}'{suggest(k, _TOP)}", f"allowed keys: {', '.join(sorted(_TOP))}")
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(source, "name", f"expected a non-empty string, got {name!r}")
    size = data.get("size", [96, 72])
    if not (isinstance(size, list) and len(size) == 2 and all(isinstance(v, int) and 16 <= v <= 8192 for v in size)):
        raise ConfigError(source, "size", f"expected [width, height] of integers in 16..8192, got {size!r}")
    techniques = data.get("techniques")
    if not isinstance(techniques, dict) or not techniques:
        raise ConfigError(source, "techniques", "no technique to tune",
                          "add e.g. [techniques.vct] with the knobs to search")
    spaces = tuple(build_space(r, spec, source=source, key=f"techniques.{r}") for r, spec in techniques.items())
    budget = data.get("budget")
    if isinstance(budget, bool) or not isinstance(budget, int):
        raise ConfigError(source, "budget", f"expected an integer number of evaluations, got {budget!r}")
    if budget < len(spaces):
        raise ConfigError(source, "budget", f"budget {budget} is below the number of techniques ({len(spaces)}): "
                          "every technique needs at least one evaluation",
                          f"set budget to at least {len(spaces)} (a multiple of {len(spaces)} wastes none)")
    method = data.get("method", "sobol")
    if method not in METHODS:
        raise ConfigError(source, "method", f"unknown method {method!r}", f"use one of {', '.join(METHODS)}")
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(source, "seed", f"expected a non-negative integer, got {seed!r}")
    objective = data.get("objective", "indirect.relmse")
    if not isinstance(objective, str):
        raise ConfigError(source, "objective", f"expected a result column such as 'indirect.relmse', got {objective!r}")
    if objective in HIGHER_IS_BETTER:
        raise ConfigError(source, "objective", f"'{objective}' is better when higher, and the tuner keeps the "
                          "candidate with the lowest mean", f"minimise an error instead: one of {', '.join(OBJECTIVES)}")
    if objective not in OBJECTIVES:
        raise ConfigError(source, "objective", f"unknown objective {objective!r}{suggest(objective, OBJECTIVES)}",
                          f"use one of {', '.join(OBJECTIVES)}")
    (tune_scenes, tune_sources), (eval_scenes, eval_sources) = (_scenes(data, "tune_scenes", source, base_dir),
                                                                _scenes(data, "eval_scenes", source, base_dir))
    warnings = []
    shared = sorted({n for n, src in zip(eval_scenes, eval_sources) if src in tune_sources}
                    | (set(tune_scenes) & set(eval_scenes)))
    if shared:
        warnings.append(f"{source}: scenes {', '.join(shared)} are used for both tuning and evaluation: "
                        "their evaluation is not held out and flatters the tuned presets")
    ref = data.get("reference", {})
    if not isinstance(ref, dict):
        raise ConfigError(source, "reference", "expected a table")
    for k in ref:
        if k not in _REFERENCE:
            raise ConfigError(source, f"reference.{k}", f"unknown key '{k}'{suggest(k, _REFERENCE)}")
    fixed = data.get("knobs", {})
    if not isinstance(fixed, dict) or not all(isinstance(v, dict) for v in fixed.values()):
        raise ConfigError(source, "knobs", "expected [knobs.<renderer>] tables of fixed knob values")
    for r, knobs in fixed.items():
        if r not in techniques:
            raise ConfigError(source, f"knobs.{r}", f"'{r}' is not one of the tuned techniques", "add it to [techniques]")
        from renderers.registry import renderer_class

        renderer_class(r).Config.from_mapping(knobs, source=f"{source}: knobs.{r}", strict=True)
        both = sorted(set(knobs) & set(techniques[r]))
        if both:
            raise ConfigError(source, f"knobs.{r}", f"knobs {both} are both fixed and tuned", "remove one of the two")
    return TuneConfig(file=source, name=name, size=tuple(size), budget=budget, method=method, seed=seed,
                      objective=objective, tune_scenes=tune_scenes, eval_scenes=eval_scenes, spaces=spaces,
                      fixed={r: dict(v) for r, v in fixed.items()}, reference=dict(ref),
                      description=str(data.get("description", "")), warnings=tuple(warnings),
                      tune_sources=tune_sources, eval_sources=eval_sources)
