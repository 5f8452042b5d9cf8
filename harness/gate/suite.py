"""The gate's suite file (``gate/suite.toml``): a batch run config plus a ``[gate]`` table.

Everything outside ``[gate]`` is an ordinary ``lrsm run`` configuration
(validated by :func:`harness.batch.config.parse_run_config`: scenes, size,
reference spp/seed, renderers and their knobs), so the gate runs the same
jobs through the same machinery as a batch.  The ``[gate]`` table adds::

    [gate]
    baselines = "baselines.toml"   # reviewed baseline file, relative to the suite file
    references = "references"      # committed references folder, relative to the suite file
    cost_base = "direct"           # frame costs are gated as ratios to this renderer's, same scene, same run
    cost_clock = "cpu"             # "cpu": process CPU time of a frame (llvmpipe CI); "frame": pass timings (GPU)
    timing_repeats = 5             # timed rounds (round-robin over a scene's jobs) after one warm-up; the
                                   # median of the per-round ratios is the cost
    confirm_repeats = 10           # rounds of a re-timing, once, of a scene whose cost is outside its tolerance
                                   # (0 = never re-time); those rounds are judged
    machine_factor = true          # judge each cost ratio after dividing out the suite-wide median shift from
                                   # its baseline (another machine weighs passes differently); the shift itself
    machine_tolerance = 0.15       # is gated as job "suite/machine", metric cost.machine_factor, 1 +- this
    scene_factor = true            # also divide out each scene's own common shift beyond M (the median over
    scene_tolerance = 0.25         # the scene's gated ratios / M: its cost unit's frame moved), gated as job
                                   # "<scene>/scene", metric cost.scene_factor, 1 +- this (needs machine_factor)
    sample_spp = 64                # fresh low-spp Mitsuba sample z-tested against each committed reference (0 = off)
    sample_seed = 1007             # its seed (must differ from [reference] seed)
    noise_z = 4.0                  # tolerance = noise_z * sqrt(2) * sigma for metrics marked from_noise
    noise_draws = 16               # bootstrap draws of the reference per job (harness.gate.noise), --update only
    metrics_probe = true           # gate <scene>/probe: the metrics of the reference's half 0 vs the reference

    [gate.metrics]                 # renderer -> gated metric names ("default" for the others)
    default = ["total.ssim", "total.relmse", "cost.vs_direct"]
    direct = ["direct.relmse"]

    [gate.tolerances]              # metric -> tolerance written into the baselines by --update
    "total.ssim" = { better = "higher", abs = 0.01 }
    "direct.relmse" = { better = "lower", from_noise = true, abs = 1e-4 }   # abs: used only where sigma = 0

A gate suite runs each renderer at exactly one configuration (no sweeps), so a
job is named ``<scene>/<renderer>``.  ``--set RENDERER.KNOB=VALUE`` overrides
a knob (e.g. the deliberately broken ``lrsm.occlusion=false``); the job keeps
its name and is judged against the unchanged baseline.
"""
from __future__ import annotations

import copy
import fnmatch
import tomllib
from dataclasses import dataclass
from pathlib import Path

from renderers.config import parse_value
from scenes.errors import ConfigError, suggest

from .verdict import Tolerance

__all__ = ["GateSuite", "load_suite", "parse_suite", "job_name", "COST_PREFIX", "DEFAULT_METRICS_KEY",
           "MACHINE_JOB", "MACHINE_METRIC", "MACHINE_FACTOR_MIN_JOBS", "SCENE_JOB", "SCENE_METRIC",
           "SCENE_FACTOR_MIN_JOBS", "scene_job"]

#: Gated metrics with this prefix are computed by the gate (frame-time ratios), not by compare_frames.
COST_PREFIX = "cost."
#: Key of ``[gate.metrics]`` used for renderers without their own list.
DEFAULT_METRICS_KEY = "default"
_GATE_KEYS = {"baselines", "references", "cost_base", "cost_clock", "timing_repeats", "confirm_repeats", "metrics",
              "tolerances", "machine_factor", "machine_tolerance", "scene_factor", "scene_tolerance",
              "sample_spp", "sample_seed", "noise_z", "noise_draws", "metrics_probe"}
#: Clocks a cost ratio can be measured with (see harness.gate.run._cost_ms).
COST_CLOCKS = ("cpu", "frame")
#: Fewest gated cost ratios from which a machine factor is estimated (their median); with fewer (e.g. an
#: ``--only`` run of one scene) a single regressed job could move the median, and the raw ratios are judged.
MACHINE_FACTOR_MIN_JOBS = 5
#: Job name and metric of the machine-factor check in the gate table.
MACHINE_JOB = "suite/machine"
MACHINE_METRIC = "cost.machine_factor"
#: Fewest gated cost ratios of one scene from which its scene factor is estimated (their median: with 3, one
#: regressed technique cannot move it); a scene with fewer is judged with the machine factor alone.
SCENE_FACTOR_MIN_JOBS = 3
#: Renderer part of a scene-factor check's job name (``<scene>/scene``) and its metric.
SCENE_JOB = "scene"
SCENE_METRIC = "cost.scene_factor"


def scene_job(scene: str) -> str:
    """``"<scene>/scene"``: the job of a scene's cost-factor check in the gate table."""
    return f"{scene}/{SCENE_JOB}"
#: Upper bound of ``timing_repeats`` (more would only slow CI down).
MAX_TIMING_REPEATS = 20


def job_name(scene: str, renderer: str) -> str:
    """``"<scene>/<renderer>"``: the key of a job in the gate table and the baseline file."""
    return f"{scene}/{renderer}"


@dataclass(frozen=True)
class GateSuite:
    """A validated gate suite.

    Attributes
    ----------
    file : Path
        The suite file.
    run : harness.batch.config.RunConfig
        The batch configuration (scenes, sizes, reference, renderers + knobs).
    baselines, references : Path
        Absolute paths of the baseline file and the committed references folder.
    cost_base : str
        Renderer whose frame time is the cost unit (``cost.vs_<cost_base>``).
    cost_clock : {"cpu", "frame"}
        What a frame's cost is measured with (process CPU time, or the renderer's pass timings).
    timing_repeats : int
        Timed rounds per scene (after one untimed warm-up); the median of the per-round ratios is the cost.
    confirm_repeats : int
        Rounds of the one re-timing of a scene whose cost ratio lies outside its tolerance (0 = never);
        the re-timed rounds are judged.
    machine_factor : bool
        Divide every cost ratio by the machine factor M, the median over the run's gated cost ratios
        (at least :data:`MACHINE_FACTOR_MIN_JOBS`) of measured / baseline, before judging it; M itself is
        checked against 1 with ``machine_tolerance`` (job :data:`MACHINE_JOB`).  A machine on which the
        cost base is relatively cheaper moves every ratio alike; a regression of one technique moves its own.
    machine_tolerance : float
        Relative tolerance of M around 1 (0.15: a common shift of more than 15 % fails).
    scene_factor : bool
        Also divide each cost ratio by its scene's factor S, the median over the scene's gated cost ratios
        (at least :data:`SCENE_FACTOR_MIN_JOBS`) of measured / baseline, divided by M: what moved the
        scene's cost unit (its direct-only frame) on this machine or in this process.  S is checked
        against 1 with ``scene_tolerance`` (job ``<scene>/scene``, :func:`scene_job`).  Needs
        ``machine_factor``.
    scene_tolerance : float
        Relative tolerance of each S around 1.
    metrics : dict
        Renderer name -> tuple of gated metric names.
    tolerances : dict
        Metric name -> :class:`Tolerance` (used when ``--update`` writes the baselines).
    only : tuple of str
        Job-name glob patterns this run is restricted to (``--only``); empty = all.
    sample_spp, sample_seed : int
        The fresh reference sample z-tested every run (:func:`harness.gate.references.check_sample`);
        ``sample_spp = 0`` turns it off.
    noise_z : float
        Tolerance multiplier for the metrics in ``noise_metrics`` (:mod:`harness.gate.noise`).
    noise_draws : int
        Bootstrap draws per job when ``--update`` measures the metrics' reference noise.
    noise_metrics : frozenset of str
        Metrics whose tolerance ``--update`` derives from their measured reference noise.
    metrics_probe : bool
        Gate the job ``<scene>/probe``: the gated metrics of the reference's half 0 against the whole
        reference (a fixed pair), so a changed metric definition fails (:func:`harness.gate.run.probe_metrics`).
    """

    file: Path
    run: object
    baselines: Path
    references: Path
    cost_base: str
    cost_clock: str
    timing_repeats: int
    metrics: dict
    tolerances: dict
    only: tuple = ()
    sample_spp: int = 64
    sample_seed: int = 1007
    noise_z: float = 4.0
    noise_draws: int = 16
    noise_metrics: frozenset = frozenset()
    metrics_probe: bool = True
    confirm_repeats: int = 0
    machine_factor: bool = False
    machine_tolerance: float = 0.15
    scene_factor: bool = False
    scene_tolerance: float = 0.25

    @property
    def cost_metric(self) -> str:
        return f"{COST_PREFIX}vs_{self.cost_base}"

    def renderer_names(self) -> list[str]:
        return [r.name for r in self.run.renderers]

    def gated_metrics(self, renderer: str) -> tuple[str, ...]:
        m = self.metrics.get(renderer, self.metrics.get(DEFAULT_METRICS_KEY, ()))
        if renderer == self.cost_base:
            m = tuple(x for x in m if x != self.cost_metric)  # a ratio to itself is always 1
        return tuple(m)

    def selected(self, job: str) -> bool:
        """Whether ``--only`` keeps ``job`` (always true without ``--only``)."""
        return not self.only or any(fnmatch.fnmatchcase(job, pat) for pat in self.only)


def _apply_sets(data: dict, sets: dict[str, str], source: str) -> None:
    renderers = data.get("renderers")
    if not isinstance(renderers, dict):
        return
    for key, text in sets.items():
        if "." not in key:
            raise ConfigError("--set", key, "expected RENDERER.KNOB=VALUE", "e.g. --set lrsm.occlusion=false")
        rname, knob_name = key.split(".", 1)
        if rname not in renderers:
            raise ConfigError("--set", key, f"renderer '{rname}' is not in the suite {source}"
                              f"{suggest(rname, renderers)}", f"suite renderers: {', '.join(renderers)}")
        spec = renderers[rname]
        if not isinstance(spec, dict):
            raise ConfigError(source, f"renderers.{rname}", "expected a table")
        from renderers.registry import renderer_class

        cls = renderer_class(rname, source=source, key=f"renderers.{rname}")
        value = parse_value(text)
        # checked here, so a typo names --set and not the suite's knobs table
        cls.Config.from_mapping({knob_name: value}, source=f"--set {key}={text}")
        spec.setdefault("knobs", {})[knob_name] = value


def load_suite(path: Path | str, *, sets: dict[str, str] | None = None, only: list[str] | None = None,
               timing_repeats: int | None = None) -> GateSuite:
    """Read and validate a suite file.

    Parameters
    ----------
    path : Path
        The suite TOML.
    sets : dict, keyword-only
        ``{"lrsm.occlusion": "false"}`` knob overrides (``--set``), validated by the renderer's Config.
    only : list of str, keyword-only
        Job-name globs (``--only 'cornell/*'``).
    timing_repeats : int, keyword-only, optional
        Overrides ``gate.timing_repeats`` (``--timing-repeats``).

    Raises
    ------
    ConfigError
        Naming the file and key, for any problem.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(str(p), None, "suite file not found", "e.g. lrsm gate gate/suite.toml")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(p), None, f"not valid TOML: {exc}") from exc
    return parse_suite(data, source=str(p), base_dir=p.resolve().parent, sets=sets, only=only,
                       timing_repeats=timing_repeats)


def parse_suite(data: dict, *, source: str, base_dir: Path, sets: dict[str, str] | None = None,
                only: list[str] | None = None, timing_repeats: int | None = None) -> GateSuite:
    """Validate an already-parsed suite mapping (see :func:`load_suite`)."""
    from harness.batch.config import parse_run_config

    data = copy.deepcopy(data)
    gate = data.pop("gate", None)
    if not isinstance(gate, dict):
        raise ConfigError(source, "gate", "missing [gate] table", "add [gate] with baselines, references, ...")
    for k in gate:
        if k not in _GATE_KEYS:
            raise ConfigError(source, f"gate.{k}", f"unknown key '{k}'{suggest(k, _GATE_KEYS)}",
                              f"allowed: {', '.join(sorted(_GATE_KEYS))}")
    _apply_sets(data, sets or {}, source)
    run = parse_run_config(data, source=source, base_dir=base_dir)
    for r in run.renderers:
        if len(r.configs) != 1:
            raise ConfigError(source, f"renderers.{r.name}", "a gate suite runs one configuration per renderer",
                              "remove the sweep (use `lrsm run` for sweeps)")
    names = [r.name for r in run.renderers]

    def path_key(key: str, default: str) -> Path:
        v = gate.get(key, default)
        if not isinstance(v, str) or not v:
            raise ConfigError(source, f"gate.{key}", f"expected a path string, got {v!r}")
        q = Path(v)
        return (q if q.is_absolute() else base_dir / q).resolve()

    cost_base = gate.get("cost_base", "direct")
    if cost_base not in names:
        raise ConfigError(source, "gate.cost_base", f"renderer '{cost_base}' is not in the suite",
                          f"add [renderers.{cost_base}] or choose one of {', '.join(names)}")
    clock = gate.get("cost_clock", "cpu")
    if clock not in COST_CLOCKS:
        raise ConfigError(source, "gate.cost_clock", f"expected one of {', '.join(COST_CLOCKS)}, got {clock!r}")
    reps = gate.get("timing_repeats", 3) if timing_repeats is None else timing_repeats
    if isinstance(reps, bool) or not isinstance(reps, int) or not 1 <= reps <= MAX_TIMING_REPEATS:
        raise ConfigError(source, "gate.timing_repeats" if timing_repeats is None else "--timing-repeats",
                          f"expected an integer 1..{MAX_TIMING_REPEATS}, got {reps!r}")

    metrics_t = gate.get("metrics", {})
    if not isinstance(metrics_t, dict) or not metrics_t:
        raise ConfigError(source, "gate.metrics", "expected a table renderer -> [metric names]",
                          'e.g. default = ["total.ssim", "total.relmse"]')
    metrics = {}
    for rname, lst in metrics_t.items():
        if rname != DEFAULT_METRICS_KEY and rname not in names:
            raise ConfigError(source, f"gate.metrics.{rname}", f"renderer '{rname}' is not in the suite"
                              f"{suggest(rname, names)}", f"use '{DEFAULT_METRICS_KEY}' or one of {', '.join(names)}")
        if not isinstance(lst, list) or not lst or not all(isinstance(m, str) and m for m in lst):
            raise ConfigError(source, f"gate.metrics.{rname}", f"expected a non-empty list of metric names, got {lst!r}")
        metrics[rname] = tuple(lst)
    for rname in names:
        if rname not in metrics and DEFAULT_METRICS_KEY not in metrics:
            raise ConfigError(source, "gate.metrics", f"no metric list for renderer '{rname}'",
                              f"add {rname} = [...] or default = [...]")

    tol_t = gate.get("tolerances", {})
    if not isinstance(tol_t, dict):
        raise ConfigError(source, "gate.tolerances", "expected a table metric -> {better, abs, rel}")
    tolerances, noise_metrics = {}, set()
    for m, v in tol_t.items():
        key = f'gate.tolerances."{m}"'
        if isinstance(v, dict) and "from_noise" in v:
            v = dict(v)
            flag = v.pop("from_noise")
            if not isinstance(flag, bool):
                raise ConfigError(source, f"{key}.from_noise", f"expected true or false, got {flag!r}")
            if flag:
                noise_metrics.add(m)
        tolerances[m] = Tolerance.from_mapping(v, source=source, key=key)

    def int_key(key: str, default: int, lo: int, hi: int) -> int:
        v = gate.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise ConfigError(source, f"gate.{key}", f"expected an integer {lo}..{hi}, got {v!r}")
        return v

    sample_spp = int_key("sample_spp", 64, 0, 1 << 16)
    if sample_spp == 1:
        raise ConfigError(source, "gate.sample_spp", "the sample needs two halves: use 0 (off) or >= 2")
    sample_seed = int_key("sample_seed", 1007, 0, 2**31 - 1)
    if sample_spp and sample_seed == run.reference.seed:
        raise ConfigError(source, "gate.sample_seed", f"equals the reference seed {sample_seed}: the sample "
                          "would repeat the committed noise", "choose another seed")
    noise_draws = int_key("noise_draws", 16, 2, 256)
    confirm = int_key("confirm_repeats", 0, 0, MAX_TIMING_REPEATS)
    if confirm == 1:
        raise ConfigError(source, "gate.confirm_repeats", "one round has no median to trust",
                          "use 0 (never re-time) or >= 2, e.g. twice timing_repeats")
    machine = gate.get("machine_factor", False)
    if not isinstance(machine, bool):
        raise ConfigError(source, "gate.machine_factor", f"expected true or false, got {machine!r}")
    mtol = gate.get("machine_tolerance", 0.15)
    if isinstance(mtol, bool) or not isinstance(mtol, (int, float)) or not 0 < mtol < 1:
        raise ConfigError(source, "gate.machine_tolerance", f"expected a fraction between 0 and 1, got {mtol!r}",
                          "e.g. 0.15: a suite-wide cost shift of more than 15 % fails")
    scene_f = gate.get("scene_factor", False)
    if not isinstance(scene_f, bool):
        raise ConfigError(source, "gate.scene_factor", f"expected true or false, got {scene_f!r}")
    if scene_f and not machine:
        raise ConfigError(source, "gate.scene_factor", "a scene factor is estimated relative to the machine factor",
                          "set machine_factor = true as well, or scene_factor = false")
    stol = gate.get("scene_tolerance", 0.25)
    if isinstance(stol, bool) or not isinstance(stol, (int, float)) or not 0 < stol < 1:
        raise ConfigError(source, "gate.scene_tolerance", f"expected a fraction between 0 and 1, got {stol!r}",
                          "e.g. 0.25: a scene whose cost unit moved by more than 25 % beyond the machine fails")
    probe = gate.get("metrics_probe", True)
    if not isinstance(probe, bool):
        raise ConfigError(source, "gate.metrics_probe", f"expected true or false, got {probe!r}")
    noise_z = gate.get("noise_z", 4.0)
    if isinstance(noise_z, bool) or not isinstance(noise_z, (int, float)) or not noise_z > 0:
        raise ConfigError(source, "gate.noise_z", f"expected a number > 0, got {noise_z!r}")
    cost_metric = f"{COST_PREFIX}vs_{cost_base}"
    for rname, lst in metrics.items():
        for m in lst:
            if m not in tolerances:
                raise ConfigError(source, f"gate.metrics.{rname}", f"metric '{m}' has no tolerance",
                                  f'add "{m}" = {{ better = "lower", rel = 0.1 }} to [gate.tolerances]')
            if m.startswith(COST_PREFIX) and m != cost_metric:
                raise ConfigError(source, f"gate.metrics.{rname}", f"unknown cost metric '{m}'",
                                  f"the cost metric of this suite is '{cost_metric}' (gate.cost_base)")
    only_t = tuple(only or ())
    return GateSuite(file=Path(source).resolve(), run=run, baselines=path_key("baselines", "baselines.toml"),
                     references=path_key("references", "references"), cost_base=cost_base, cost_clock=clock,
                     timing_repeats=reps,
                     metrics=metrics, tolerances=tolerances, only=only_t, sample_spp=sample_spp,
                     sample_seed=sample_seed, noise_z=float(noise_z), noise_draws=noise_draws,
                     noise_metrics=frozenset(noise_metrics), metrics_probe=probe,
                     confirm_repeats=confirm, machine_factor=machine, machine_tolerance=float(mtol),
                     scene_factor=scene_f, scene_tolerance=float(stol))
