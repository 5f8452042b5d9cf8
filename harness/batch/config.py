"""Run configuration files (TOML) -> a fully validated :class:`RunConfig`.

The schema is documented, with examples, in ``harness/configs/default.toml``.
Everything is checked here, before any scene is loaded or anything rendered:
unknown keys (with a close-match suggestion), wrong types, unknown scenes
and renderers, renderers that are registered but cannot be imported yet,
knobs each renderer does not have, values out of a knob's range, and empty
sweeps.  Every error is a :class:`~scenes.errors.ConfigError` naming the
file and the dotted key.
"""
from __future__ import annotations

import itertools
import json
import os
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path

from scenes.errors import ConfigError, suggest
from scenes.loader import MAX_SIZE  # largest image side accepted (pixels): one cap for every entry point

__all__ = [
    "RunConfig",
    "SceneSpec",
    "RendererSpec",
    "ReferenceSpec",
    "EqualQualitySpec",
    "ComparisonSpec",
    "TimingSpec",
    "load_run_config",
    "parse_run_config",
    "resolve_frames",
    "DEFAULT_CONFIG",
]

#: The evaluation ``lrsm run`` performs when given no file.
DEFAULT_CONFIG = Path(__file__).resolve().parent.parent / "configs" / "default.toml"

_TOP = {"name", "description", "size", "reference", "equal_quality", "comparison", "timing", "scenes",
        "renderers", "presets"}
_TIMING = {"warmup", "repeats", "counters", "interleaved", "cost_batches"}
#: Most batches of the interleaved cost rounds (``timing.cost_batches``).
MAX_COST_BATCHES = 10
#: Most warm-up renders per job accepted (more only wastes time).
MAX_WARMUP = 10
#: Most timed frames per job (``timing.repeats``).
MAX_TIMING_REPEATS = 100
_REFERENCE = {"spp", "seed", "variant", "cache_dir"}
_EQ = {"enabled", "max_spp", "seed"}
_COMPARISON = {"flip", "maps"}
_SCENE = {"name", "size", "optional", "spp", "max_spp", "frames", "stride", "camera"}
#: Keys of a ``[scenes.camera]`` table (as the scene file's ``[camera]`` and the CLI's ``--camera``).
_SCENE_CAMERA = {"position", "target", "fov", "up"}
_RENDERER = {"knobs", "sweep", "include_base", "preset"}
#: Sweep axis that is not a knob: a list of preset names (renderers/presets.py).
PRESET_AXIS = "preset"
#: Largest number of jobs one renderer's sweep may expand to (a grid typo can explode combinatorially).
MAX_CONFIGS_PER_RENDERER = 1000


@dataclass(frozen=True)
class SceneSpec:
    """One scene of the run.

    Attributes
    ----------
    name : str
        As written in the config (shipped name or path).
    source : str
        Shipped scene name or absolute path of the scene file.
    size : (int, int)
        Render resolution (width, height) in pixels.
    optional : bool
        Skip the scene with a warning (instead of failing) when an asset it needs is missing.
    spp : int
        Reference samples per pixel for this scene (``[[scenes]] spp``, else ``reference.spp``).
    max_spp : int
        Equal-quality curve cap for this scene (``[[scenes]] max_spp``, else ``equal_quality.max_spp``).
    frames : tuple of int, optional
        Animation frames to run (``[[scenes]] frames = [0, 3, 7]``); None: every frame of an
        animated scene (thinned by ``stride``), the one frame of a still scene.  Checked against the
        scene's frame count by :func:`resolve_frames` once the scene is loaded.
    stride : int
        Every ``stride``-th frame when ``frames`` is not given (``[[scenes]] stride``, >= 1).
    camera : dict, optional
        ``[scenes.camera]``: ``position``, ``target``, ``fov`` (degrees, horizontal), ``up`` replacing
        the scene's camera (as ``--camera`` does; a glTF file without a camera needs one).  The same
        scene may be listed once per camera.
    index : int
        Position in ``[[scenes]]`` (for error messages naming ``scenes[i]``).
    """

    name: str
    source: str
    size: tuple[int, int]
    optional: bool = False
    spp: int = 256
    max_spp: int = 64
    frames: tuple[int, ...] | None = None
    stride: int = 1
    camera: dict | None = None
    index: int = 0


@dataclass(frozen=True)
class RendererSpec:
    """A technique and the knob configurations to run it with.

    Attributes
    ----------
    name : str
        Registry name (``direct``, ``lrsm``, ``rsm``, ``vct``, ``mitsuba``).
    base : dict
        The knobs given under ``knobs`` (validated); the rest take the renderer's defaults.
    configs : tuple of dict
        Every configuration to run: complete, validated knob dicts (``Config.to_dict()``),
        base first (when ``include_base``) then the sweep grid points, duplicates removed.
    labels : tuple of str
        The preset each configuration came from (``configs[i]`` <- ``labels[i]``): the renderer's
        ``preset`` (``default`` when none) for the base, the ``preset`` sweep axis' value for sweep
        points that have one, else ``""``.
    aliases : tuple of tuple of str
        Per configuration, the other presets that resolved to exactly its knobs and so run as this one job
        (e.g. ``("tuned",)`` on the default's when the tuned preset equals the defaults).
    """

    name: str
    base: dict
    configs: tuple[dict, ...]
    labels: tuple[str, ...] = ()
    aliases: tuple[tuple[str, ...], ...] = ()


@dataclass(frozen=True)
class ReferenceSpec:
    """The Mitsuba one-bounce reference: samples per pixel, seed, variant, cache folder (None: the shared cache, :func:`harness.references.default_cache_dir`)."""

    spp: int = 256
    seed: int = 1
    variant: str = "auto"
    cache_dir: str | None = None


@dataclass(frozen=True)
class EqualQualitySpec:
    """Equal-quality cost curve: Mitsuba at 1, 2, 4, ... ``max_spp`` spp, seeds ``seed + k``."""

    enabled: bool = True
    max_spp: int = 64
    seed: int = 1000


@dataclass(frozen=True)
class ComparisonSpec:
    """What :func:`harness.comparison.compare_frames` computes: FLIP (slow) and artifact maps."""

    flip: bool = True
    maps: bool = True


@dataclass(frozen=True)
class TimingSpec:
    """Frame timing: ``warmup`` discarded renders of the same job, then ``repeats`` timed ones.

    The first render of a renderer (or of new knob values) compiles shaders and
    allocates textures; on llvmpipe that is several times a steady frame.  One timed
    frame is one sample of a noisy clock (the same job measured 1500 and 2050-4156 ms
    on a loaded 2-core machine), so each job records the median and interquartile range
    of ``repeats`` frames (``time.<pass>_ms``, ``time.<pass>_iqr_ms``).  Not part of a
    job's id (it does not change images).  ``counters``: after the timed frames, render
    the job once more with the counted shaders (GL renderers; ``renderers/gl/counters.py``)
    and add its ``work.*`` figures to the job's stats (untimed: the timed frames are uncounted).
    ``interleaved``: per scene, also render the default configuration of every GL technique once per
    round for ``repeats`` rounds in one process (:mod:`harness.batch.cost`), giving the load-proof
    ``cost.vs_vct`` / ``cost.vs_direct`` ratios the claims judge.  ``cost_batches``: those rounds are run
    that many times per scene at different points of the run (the first before the scene's jobs, the
    others after them) and pooled: the rounds of one batch lie seconds apart, and three runs of the same
    code on the shared 2-core machine put a scene's median up to 16 % apart with disjoint ranges.
    """

    warmup: int = 1
    repeats: int = 5
    counters: bool = True
    interleaved: bool = True
    cost_batches: int = 2


@dataclass(frozen=True)
class RunConfig:
    """A validated run configuration (see ``harness/configs/default.toml`` for the schema)."""

    file: str
    name: str
    description: str
    scenes: tuple[SceneSpec, ...]
    renderers: tuple[RendererSpec, ...]
    reference: ReferenceSpec = field(default_factory=ReferenceSpec)
    equal_quality: EqualQualitySpec = field(default_factory=EqualQualitySpec)
    comparison: ComparisonSpec = field(default_factory=ComparisonSpec)
    timing: TimingSpec = field(default_factory=TimingSpec)

    def reference_for(self, scene: SceneSpec) -> ReferenceSpec:
        """The reference settings of ``scene`` (its own spp, the run's seed, variant and cache)."""
        return ReferenceSpec(spp=scene.spp, seed=self.reference.seed, variant=self.reference.variant,
                             cache_dir=self.reference.cache_dir)

    def to_dict(self) -> dict:
        """JSON-able form (written to ``run.json``)."""
        d = asdict(self)
        for s in d["scenes"]:
            s["size"] = list(s["size"])
        for r in d["renderers"]:
            r["configs"] = list(r["configs"])
        return d


# -- typed readers ---------------------------------------------------------------------------------

class _Reader:
    def __init__(self, source: str):
        self.source = source

    def err(self, key, message, fix=None) -> ConfigError:
        return ConfigError(self.source, key, message, fix)

    def table(self, value, key) -> dict:
        if not isinstance(value, dict):
            raise self.err(key, f"expected a table, got {type(value).__name__} {value!r}")
        return value

    def keys(self, table: dict, allowed: set[str], prefix: str) -> None:
        for k in table:
            if k not in allowed:
                raise self.err(_join(prefix, k), f"unknown key '{k}'{suggest(k, allowed)}",
                               f"allowed keys here: {', '.join(sorted(allowed))}")

    def integer(self, value, key, *, lo=None, hi=None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.err(key, f"expected an integer, got {type(value).__name__} {value!r}")
        if lo is not None and value < lo:
            raise self.err(key, f"value {value} is below the minimum {lo}")
        if hi is not None and value > hi:
            raise self.err(key, f"value {value} is above the maximum {hi}")
        return value

    def boolean(self, value, key) -> bool:
        if not isinstance(value, bool):
            raise self.err(key, f"expected true or false, got {type(value).__name__} {value!r}")
        return value

    def string(self, value, key) -> str:
        if not isinstance(value, str) or not value.strip():
            raise self.err(key, f"expected a non-empty string, got {type(value).__name__} {value!r}")
        return value

    def size(self, value, key) -> tuple[int, int]:
        if not (isinstance(value, list) and len(value) == 2):
            raise self.err(key, f"expected [width, height], got {value!r}", "e.g. size = [160, 120]")
        w = self.integer(value[0], f"{key}[0]", lo=1, hi=MAX_SIZE)
        h = self.integer(value[1], f"{key}[1]", lo=1, hi=MAX_SIZE)
        return w, h


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


# -- parsing ---------------------------------------------------------------------------------------

def load_run_config(path: Path | str | None = None, *, name: str | None = None,
                    size: tuple[int, int] | None = None, spp: int | None = None) -> RunConfig:
    """Read and validate a run config file.

    Parameters
    ----------
    path : Path, optional
        The TOML file; default :data:`DEFAULT_CONFIG`.
    name : str, keyword-only, optional
        Overrides the run name (``--name``).
    size : (int, int), keyword-only, optional
        Overrides every scene's resolution (``--size``), pixels.
    spp : int, keyword-only, optional
        Overrides the reference samples per pixel (``--spp``).

    Raises
    ------
    ConfigError
        Naming the file and the key, for any problem.
    """
    p = Path(path) if path is not None else DEFAULT_CONFIG
    if p.is_dir():
        raise ConfigError(str(p), None, "is a folder, not a run config file", "give the path of a .toml run config")
    if not p.is_file():
        raise ConfigError(str(p), None, "run config file not found", "give the path of a .toml run config")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(p), None, f"not valid TOML: {exc}") from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(str(p), None, f"not UTF-8 text: {exc}") from exc
    return parse_run_config(data, source=str(p), base_dir=p.resolve().parent,
                            name=name, size=size, spp=spp)


def parse_run_config(data: dict, *, source: str = "<run config>", base_dir: Path | None = None,
                     name: str | None = None, size: tuple[int, int] | None = None,
                     spp: int | None = None) -> RunConfig:
    """Validate an already-parsed run config mapping (see :func:`load_run_config`)."""
    r = _Reader(source)
    r.table(data, "")
    r.keys(data, _TOP, "")
    run_name = r.string(name if name is not None else data.get("name", Path(source).stem), "name")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise r.err("description", "expected a string")
    default_size = r.size(data["size"], "size") if "size" in data else None
    if size is not None:
        size = r.size(list(size), "--size")

    reference = _reference(r, data.get("reference", {}), spp)
    eq = _equal_quality(r, data.get("equal_quality", {}))
    comparison = _comparison(r, data.get("comparison", {}))
    tt = r.table(data.get("timing", {}), "timing")
    r.keys(tt, _TIMING, "timing")
    timing = TimingSpec(warmup=r.integer(tt.get("warmup", TimingSpec.warmup), "timing.warmup", lo=0, hi=MAX_WARMUP),
                        repeats=r.integer(tt.get("repeats", TimingSpec.repeats), "timing.repeats", lo=1,
                                          hi=MAX_TIMING_REPEATS),
                        counters=r.boolean(tt.get("counters", TimingSpec.counters), "timing.counters"),
                        interleaved=r.boolean(tt.get("interleaved", TimingSpec.interleaved), "timing.interleaved"),
                        cost_batches=r.integer(tt.get("cost_batches", TimingSpec.cost_batches), "timing.cost_batches",
                                               lo=1, hi=MAX_COST_BATCHES))
    scenes = _scenes(r, data.get("scenes"), default_size, size, base_dir, reference=reference, eq=eq,
                     spp_override=spp)
    presets = _presets_files(r, data.get("presets"), base_dir)
    renderers = _renderers(r, data.get("renderers"), presets)
    return RunConfig(file=source, name=run_name, description=description, scenes=scenes,
                     renderers=renderers, reference=reference, equal_quality=eq, comparison=comparison,
                     timing=timing)


def _reference(r: _Reader, t, spp_override) -> ReferenceSpec:
    t = r.table(t, "reference")
    r.keys(t, _REFERENCE, "reference")
    d = ReferenceSpec()
    spp = r.integer(spp_override if spp_override is not None else t.get("spp", d.spp),
                    "--spp" if spp_override is not None else "reference.spp", lo=2)
    seed = r.integer(t.get("seed", d.seed), "reference.seed", lo=0)
    variant = r.string(t.get("variant", d.variant), "reference.variant")
    cache_dir = t.get("cache_dir")
    if cache_dir is not None:
        cache_dir = r.string(cache_dir, "reference.cache_dir")
    # the reference renderer's own Config is the authority on valid spp / seed / variant values
    cls = _renderer_class(r, "mitsuba", "reference")
    knobs = cls.Config.knobs()
    values = {k: v for k, v in (("spp", spp), ("seed", seed), ("variant", variant)) if k in knobs}
    _validate_knobs(r, cls, values, "reference")
    return ReferenceSpec(spp=spp, seed=seed, variant=variant, cache_dir=cache_dir)


def _equal_quality(r: _Reader, t) -> EqualQualitySpec:
    t = r.table(t, "equal_quality")
    r.keys(t, _EQ, "equal_quality")
    d = EqualQualitySpec()
    enabled = r.boolean(t.get("enabled", d.enabled), "equal_quality.enabled")
    max_spp = _power_of_two(r, t.get("max_spp", d.max_spp), "equal_quality.max_spp")
    seed = r.integer(t.get("seed", d.seed), "equal_quality.seed", lo=0)
    return EqualQualitySpec(enabled=enabled, max_spp=max_spp, seed=seed)


def _power_of_two(r: _Reader, value, key: str) -> int:
    v = r.integer(value, key, lo=2)
    if v & (v - 1):
        raise r.err(key, f"expected a power of two (the curve doubles spp), got {v}")
    return v


def _comparison(r: _Reader, t) -> ComparisonSpec:
    t = r.table(t, "comparison")
    r.keys(t, _COMPARISON, "comparison")
    d = ComparisonSpec()
    return ComparisonSpec(flip=r.boolean(t.get("flip", d.flip), "comparison.flip"),
                          maps=r.boolean(t.get("maps", d.maps), "comparison.maps"))


def _fit_cap(r: _Reader, spp: int, cap: int, *, key: str, lower: bool) -> int:
    """Check the curve cap against the reference spp; with ``lower`` (``--spp`` given) lower it instead."""
    from harness.equal_quality import MIN_REFERENCE_TO_CAP_RATIO as ratio

    if cap * ratio <= spp:
        return cap
    best = 1 << max(0, (spp // ratio).bit_length() - 1)  # largest power of two <= spp / ratio
    if lower:
        if best < 2:
            raise r.err("--spp", f"{spp} spp is too few for the equal-quality curve (needs >= {2 * ratio})",
                        f"use --spp {2 * ratio} or more, or set equal_quality.enabled = false")
        return best
    raise r.err(key, f"cap {cap} spp is too close to the reference's {spp} spp "
                f"(the reference must have at least {ratio}x the cap's samples)",
                f"lower max_spp to {max(2, best)} or raise the reference spp")


def _scenes(r: _Reader, items, default_size, size_override, base_dir, *, reference: ReferenceSpec,
            eq: EqualQualitySpec, spp_override: int | None) -> tuple[SceneSpec, ...]:
    from scenes.loader import looks_like_scene_path, missing_scene_file, shipped_scenes

    mitsuba = _renderer_class(r, "mitsuba", "reference")

    if items is None:
        raise r.err("scenes", "missing: the run needs at least one scene",
                    'add e.g. [[scenes]] name = "cornell"')
    if not isinstance(items, list) or not items:
        raise r.err("scenes", f"expected a non-empty array of tables ([[scenes]]), got {items!r}")
    out, seen = [], set()
    for i, t in enumerate(items):
        key = f"scenes[{i}]"
        t = r.table(t, key)
        r.keys(t, _SCENE, key)
        nm = r.string(t.get("name"), f"{key}.name")
        if nm in shipped_scenes():
            src = nm
        else:
            cand = Path(nm)
            if not cand.is_absolute() and base_dir is not None:
                cand = base_dir / cand  # relative paths are relative to the run config file
            if not cand.is_file() and looks_like_scene_path(nm):  # a path: say the file is missing, and where
                base = f"the run config's folder {base_dir}" if base_dir is not None else "the current folder"
                raise r.err(f"{key}.name", *missing_scene_file(nm, Path(os.path.abspath(cand)), base))
            if not cand.is_file():
                raise r.err(f"{key}.name", f"unknown scene '{nm}'{suggest(nm, shipped_scenes())}",
                            f"use one of {', '.join(shipped_scenes())} or a path to a scene .toml "
                            "(relative to the run config)")
            src = str(cand.resolve())
        camera = _scene_camera(r, t["camera"], f"{key}.camera") if "camera" in t else None
        ident = (src, json.dumps(camera, sort_keys=True))
        if ident in seen:
            raise r.err(f"{key}.name", f"scene '{nm}' is listed twice" + (" with the same camera" if camera else ""),
                        "list a scene once per camera (give each entry its own [scenes.camera])")
        seen.add(ident)
        if size_override is not None:
            sz = size_override
        elif "size" in t:
            sz = r.size(t["size"], f"{key}.size")
        elif default_size is not None:
            sz = default_size
        else:
            raise r.err(f"{key}.size", "no resolution given", "set size = [w, h] at the top or per scene")
        from harness.comparison import MIN_IMAGE_PX

        if min(sz) < MIN_IMAGE_PX:  # every job would render, then fail at the comparison
            where = "--size" if size_override is not None else (f"{key}.size" if "size" in t else "size")
            raise r.err(where, f"{sz[0]}x{sz[1]} is smaller than the {MIN_IMAGE_PX}x{MIN_IMAGE_PX} pixels the "
                        "comparison metrics need", f"give at least {MIN_IMAGE_PX}x{MIN_IMAGE_PX}")
        optional = r.boolean(t.get("optional", False), f"{key}.optional")
        if spp_override is not None:
            spp = spp_override
        elif "spp" in t:
            spp = r.integer(t["spp"], f"{key}.spp", lo=2)
            _validate_knobs(r, mitsuba, {"spp": spp}, f"{key}.spp")
        else:
            spp = reference.spp
        cap = eq.max_spp
        if "max_spp" in t:
            cap = _power_of_two(r, t["max_spp"], f"{key}.max_spp")
        if eq.enabled:
            cap_key = f"{key}.max_spp" if "max_spp" in t else "equal_quality.max_spp"
            cap = _fit_cap(r, spp, cap, key=cap_key, lower=spp_override is not None)
        frames = None
        if "frames" in t:
            fv = t["frames"]
            if not isinstance(fv, list) or not fv:
                raise r.err(f"{key}.frames", f"expected a non-empty array of frame indices, got {fv!r}",
                            "e.g. frames = [0, 3, 7], or leave it out for every frame")
            frames = tuple(r.integer(v, f"{key}.frames[{k}]", lo=0) for k, v in enumerate(fv))
            if len(set(frames)) != len(frames):
                raise r.err(f"{key}.frames", f"frame indices listed twice in {list(frames)}")
            if frames != tuple(sorted(frames)):
                raise r.err(f"{key}.frames", f"frame indices must increase, got {list(frames)}",
                            f"write frames = {sorted(frames)}")
        stride = r.integer(t.get("stride", 1), f"{key}.stride", lo=1)
        if frames is not None and "stride" in t:
            raise r.err(f"{key}.stride", "give either frames or stride, not both")
        out.append(SceneSpec(name=nm, source=src, size=sz, optional=optional, spp=spp, max_spp=cap,
                             frames=frames, stride=stride, camera=camera, index=i))
    return tuple(out)


def resolve_frames(config: RunConfig, spec: SceneSpec, frame_count: int, *, animated: bool) -> tuple[int, ...] | None:
    """The animation frames to run for ``spec``, or None for a still scene (one job per renderer config).

    Parameters
    ----------
    config : RunConfig
        For the error message's file name.
    spec : SceneSpec
        The scene entry (its ``frames`` / ``stride``).
    frame_count : int
        ``Scene.frame_count`` of the loaded scene (>= 1).
    animated : bool, keyword-only
        Whether the scene has an ``[animation]`` table.

    Raises
    ------
    ConfigError
        Naming ``scenes[i].frames`` / ``.stride`` when frames are asked of a still scene or lie
        outside ``0 .. frame_count - 1``.
    """
    key = f"scenes[{spec.index}]"
    if not animated:
        if spec.frames is not None or spec.stride != 1:
            raise ConfigError(config.file, f"{key}.frames" if spec.frames is not None else f"{key}.stride",
                              f"scene '{spec.name}' is not animated (no [animation] table)",
                              "remove frames/stride, or name a sequence (e.g. cornell-spot-sweep)")
        return None
    if spec.frames is None:
        return tuple(range(0, frame_count, spec.stride))
    bad = [f for f in spec.frames if f >= frame_count]
    if bad:
        raise ConfigError(config.file, f"{key}.frames",
                          f"frames {bad} are outside scene '{spec.name}''s animation (frames 0..{frame_count - 1})",
                          f"use indices below {frame_count}")
    return tuple(spec.frames)


def _renderer_class(r: _Reader, name: str, key: str):
    from renderers.registry import RENDERERS, renderer_class

    if name not in RENDERERS:  # an installed entry point or package.module:Class
        return renderer_class(name, source=r.source, key=key)
    try:
        return renderer_class(name)
    except (ImportError, AttributeError) as exc:
        raise r.err(key, f"renderer '{name}' is registered but cannot be imported yet ({exc})",
                    f"remove '{name}' from the run config until it is installed") from exc


def _validate_knobs(r: _Reader, cls, values: dict, key: str) -> dict:
    """Validate ``values`` with the renderer's Config; return the complete knob dict."""
    try:
        full = cls.Config.from_mapping(dict(values), source=f"{r.source}: {key}", strict=True).to_dict()
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise r.err(key, f"invalid knob values {values!r}: {exc}") from exc
    from harness.confine import WRITE_PATH_KNOBS, check_relative

    for k in WRITE_PATH_KNOBS:  # folders a renderer writes: relative to the job's folder, never outside it
        if isinstance(full.get(k), str) and full[k]:
            check_relative(full[k], source=r.source, key=f"{key}.{k}" if not key.endswith(k) else key,
                           base_label="the job's folder (jobs/<id>/)")
    return full


def _scene_camera(r: _Reader, value, key: str) -> dict:
    """A ``[scenes.camera]`` table, checked by the rules of a scene file's ``[camera]``
    (:func:`scenes.loader.check_view`), errors naming this run config and ``key``."""
    from scenes.loader import check_view

    t = r.table(value, key)
    r.keys(t, _SCENE_CAMERA, key)
    return check_view(t, source=r.source, key=key)


def _presets_files(r: _Reader, value, base_dir) -> dict:
    """Merge the presets files named by the top-level ``presets`` key (paths relative to the config)."""
    from renderers.presets import load_presets_file

    if value is None:
        return {}
    paths = [value] if isinstance(value, str) else value
    if not isinstance(paths, list) or not paths:
        raise r.err("presets", f"expected a path or a list of paths, got {value!r}",
                    'e.g. presets = "tuned-presets.toml"')
    merged: dict = {}
    for i, pv in enumerate(paths):
        key = "presets" if isinstance(value, str) else f"presets[{i}]"
        p = Path(r.string(pv, key))
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        if not p.is_file():
            raise r.err(key, f"presets file '{pv}' not found (looked at {p})",
                        "run 'lrsm tune' to write one, or fix the path (relative to the run config)")
        for renderer, presets in load_presets_file(p).items():
            merged.setdefault(renderer, {}).update(presets)
    return merged


def _renderers(r: _Reader, t, presets: dict | None = None) -> tuple[RendererSpec, ...]:
    from renderers.presets import DEFAULT_PRESET, resolve_preset

    if t is None:
        raise r.err("renderers", "missing: the run needs at least one renderer",
                    "add e.g. [renderers.lrsm]")
    t = r.table(t, "renderers")
    if not t:
        raise r.err("renderers", "no renderer given", "add e.g. [renderers.lrsm]")
    out = []
    for name, spec in t.items():
        key = f"renderers.{name}"
        cls = _renderer_class(r, name, key)
        spec = r.table(spec, key)
        r.keys(spec, _RENDERER, key)
        base = r.table(spec.get("knobs", {}), f"{key}.knobs")
        if isinstance(spec.get("preset"), list):
            raise r.err(f"{key}.preset", f"expected one preset name, got the list {spec['preset']!r}",
                        f"to run several presets, sweep them: [[{key}.sweep]] preset = {json.dumps(spec['preset'])}")
        base_preset = r.string(spec.get("preset", DEFAULT_PRESET), f"{key}.preset")

        def preset_knobs(pname: str, where: str) -> dict:
            knobs = resolve_preset(name, pname, presets, source=r.source, key=where)
            _validate_knobs(r, cls, knobs, where)
            return knobs

        base_knobs = preset_knobs(base_preset, f"{key}.preset")
        _validate_knobs(r, cls, {**base_knobs, **base}, f"{key}.knobs")
        include_base = r.boolean(spec.get("include_base", True), f"{key}.include_base")
        sweeps = spec.get("sweep", [])
        if isinstance(sweeps, dict):
            sweeps = [sweeps]
        if not isinstance(sweeps, list):
            raise r.err(f"{key}.sweep", f"expected a table or an array of tables, got {sweeps!r}")
        configs: list[dict] = []
        labels: list[str] = []
        aliases: list[list[str]] = []
        seen: dict[str, int] = {}

        def add(values: dict, where: str, label: str = ""):
            values = dict(values)
            pname = values.pop(PRESET_AXIS, None)
            if pname is not None:  # preset < the renderer's knobs < the sweep point's knobs
                values = {**preset_knobs(r.string(pname, f"{where}.{PRESET_AXIS}"), f"{where}.{PRESET_AXIS}"),
                          **values}
                label = pname
            full = _validate_knobs(r, cls, values, where)
            ident = json.dumps(full, sort_keys=True)
            if ident not in seen:
                seen[ident] = len(configs)
                configs.append(full)
                labels.append(label)
                aliases.append([])
            elif label:  # another preset with the same knobs: one job, which stands for both
                k = seen[ident]
                if label != labels[k] and label not in aliases[k]:
                    aliases[k].append(label)

        if include_base:
            add({**base_knobs, **base}, f"{key}.knobs", base_preset)
        for i, sw in enumerate(sweeps):
            where = f"{key}.sweep" + (f"[{i}]" if len(sweeps) > 1 else "")
            sw = r.table(sw, where)
            if not sw:
                raise r.err(where, "empty sweep: no knob to vary", "give e.g. layers = [1, 3, 5] or remove the sweep")
            known = cls.Config.knobs()
            axes = []
            for k, vals in sw.items():
                if k not in known and k != PRESET_AXIS:
                    raise r.err(f"{where}.{k}", f"unknown knob '{k}' for renderer '{name}'{suggest(k, known)}",
                                f"known knobs: {', '.join(sorted(known))}")
                if not isinstance(vals, list):
                    vals = [vals]
                if not vals:
                    raise r.err(f"{where}.{k}", "empty sweep: the list of values is empty",
                                "give at least one value or remove the knob")
                axes.append((k, vals))
            n = 1
            for _, vals in axes:
                n *= len(vals)
            if n > MAX_CONFIGS_PER_RENDERER:
                raise r.err(where, f"the grid has {n} points (more than {MAX_CONFIGS_PER_RENDERER})",
                            "split it into several [[sweep]] tables (their union is run)")
            for combo in itertools.product(*(vals for _, vals in axes)):
                point = dict(zip((k for k, _ in axes), combo))
                if PRESET_AXIS in point:  # the preset lies under the renderer's knobs, not over them
                    add({PRESET_AXIS: point.pop(PRESET_AXIS), **base, **point}, where)
                else:
                    add({**base_knobs, **base, **point}, where)
        if not configs:
            raise r.err(key, "no configuration to run: include_base = false and no sweep",
                        "add a [[renderers.%s.sweep]] or set include_base = true" % name)
        out.append(RendererSpec(name=name, base=dict(base), configs=tuple(configs), labels=tuple(labels),
                                aliases=tuple(tuple(a) for a in aliases)))
    return tuple(out)
