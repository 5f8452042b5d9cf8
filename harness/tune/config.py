"""Tuning configs (TOML) -> a validated :class:`TuneConfig`.  Example: ``harness/configs/tune-small.toml``.

Keys: ``name``, ``size = [w, h]``, ``budget`` (evaluations in all, split equally over the
techniques: each gets ``budget // techniques``, the first of which is its default configuration),
``method`` (``sobol`` | ``random``), ``seed``, ``objective`` (a result column, mean over the tuning
scenes, lower is better; default ``indirect.relmse``), ``tune_scenes`` and ``eval_scenes`` (shipped
names), ``[reference]`` (``spp``, ``seed``, ``cache_dir``), ``[knobs.<renderer>]`` (fixed knobs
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
    tune_scenes: tuple[str, ...]
    eval_scenes: tuple[str, ...]
    spaces: tuple[KnobSpace, ...]
    fixed: dict = field(default_factory=dict)
    reference: dict = field(default_factory=dict)
    description: str = ""
    warnings: tuple[str, ...] = ()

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
    return parse_tune_config(data, source=str(p))


def _scenes(data, key, source) -> tuple[str, ...]:
    from scenes.loader import shipped_scenes

    v = data.get(key)
    if not isinstance(v, list) or not v or not all(isinstance(s, str) for s in v):
        raise ConfigError(source, key, f"expected a non-empty list of scene names, got {v!r}",
                          f'e.g. {key} = ["cornell"]')
    for s in v:
        if s not in shipped_scenes():
            raise ConfigError(source, key, f"unknown scene '{s}'{suggest(s, shipped_scenes())}",
                              f"use one of {', '.join(shipped_scenes())}")
    return tuple(v)


def parse_tune_config(data: dict, *, source: str = "<tune config>") -> TuneConfig:
    """Validate a parsed tuning config mapping (see :func:`load_tune_config`)."""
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
    if not isinstance(objective, str) or "." not in objective:
        raise ConfigError(source, "objective", f"expected a result column such as 'indirect.relmse', got {objective!r}")
    tune_scenes, eval_scenes = _scenes(data, "tune_scenes", source), _scenes(data, "eval_scenes", source)
    warnings = []
    shared = sorted(set(tune_scenes) & set(eval_scenes))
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

        renderer_class(r).Config.from_mapping(knobs, source=f"{source}: knobs.{r}")
        both = sorted(set(knobs) & set(techniques[r]))
        if both:
            raise ConfigError(source, f"knobs.{r}", f"knobs {both} are both fixed and tuned", "remove one of the two")
    return TuneConfig(file=source, name=name, size=tuple(size), budget=budget, method=method, seed=seed,
                      objective=objective, tune_scenes=tune_scenes, eval_scenes=eval_scenes, spaces=spaces,
                      fixed={r: dict(v) for r, v in fixed.items()}, reference=dict(ref),
                      description=str(data.get("description", "")), warnings=tuple(warnings))
