"""What ``lrsm bench`` measures: the cases of a benchmark suite.

A :class:`BenchCase` is one technique on one scene at one size with one set of
knobs.  The default suite (sized to finish in under 10 minutes on the
project's 2-core llvmpipe machine, see ``docs/BENCHMARKS.md``) is:

* **resolution** -- direct, rsm, vct, lrsm (default knobs) on Cornell at every size;
* **scene** -- the same four on Sponza (262k triangles) at the first
  :data:`SPONZA_SIZE_COUNT` sizes, when its asset is found;
* **sweeps** -- at the smallest size on Cornell: LRSM cones, layers and RSM size,
  VCT voxel resolution (:data:`SWEEPS`; the knob names are checked against each
  renderer's ``Config``);
* **triangles** -- direct, vct and lrsm on Cornell subdivided 1-to-4
  :data:`SUBDIVISION_LEVELS` times (same image, 34 * 4**k triangles);
* **mitsuba** -- the reference's seconds per spp (:data:`MITSUBA_CASES`);
* **equal quality** -- the reference's error-vs-spp curve on Cornell at the
  smallest size, on which every technique's error is placed.

Cases that several groups share (e.g. LRSM with default knobs at the smallest
size is in *resolution*, *sweeps* and *triangles*) are measured once.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

from scenes.errors import ConfigError

__all__ = [
    "BenchCase", "MitsubaCase", "check_technique", "EqualQualityCase", "Suite", "build_suite",
    "TECHNIQUES", "DEFAULT_SIZES", "QUICK_SIZES", "SWEEPS", "QUICK_SWEEPS", "SUBDIVISION_LEVELS",
    "QUICK_SUBDIVISION_LEVELS", "TRIANGLE_TECHNIQUES", "SPONZA_SIZE_COUNT", "MITSUBA_CASES",
    "QUICK_MITSUBA_CASES", "SPONZA_MITSUBA_CASE", "EQ_MAX_SPP", "EQ_REFERENCE_SPP", "QUICK_EQ_MAX_SPP", "QUICK_EQ_REFERENCE_SPP",
    "BASE_SCENE", "LARGE_SCENE",
]

#: Techniques benchmarked, in table order (the baseline first).
TECHNIQUES = ("direct", "rsm", "vct", "lrsm")
#: Default resolutions: 16:9 as the paper's 1280x720, halved down to what llvmpipe renders in seconds.
DEFAULT_SIZES = ((160, 90), (320, 180), (640, 360))
#: ``--quick`` resolutions (two, so a pixel-count exponent can still be fitted).
QUICK_SIZES = ((64, 36), (128, 72))
#: Scene of the resolution series, the sweeps, the subdivision series and the equal-quality curve.
BASE_SCENE = "cornell"
#: The large scene (skipped with a note when its asset is missing).
LARGE_SCENE = "sponza"
#: Sponza is measured at this many of the smallest sizes (a Sponza frame is ~3-8 s at 160x90 here).
SPONZA_SIZE_COUNT = 1
#: Knob sweeps at the smallest size on the base scene: technique -> knob -> values (the default is included).
SWEEPS: Mapping[str, Mapping[str, tuple]] = {
    "lrsm": {"cones": (5, 9, 16), "layers": (1, 3, 5, 8), "rsm_size": (256, 512, 1024)},
    "vct": {"resolution": (32, 64, 128)},
}
#: ``--quick`` sweeps (two values each: enough for an exponent).
QUICK_SWEEPS: Mapping[str, Mapping[str, tuple]] = {
    "lrsm": {"cones": (5, 16), "layers": (1, 5)},
    "vct": {"resolution": (32, 64)},
}
#: 1-to-4 splits of the base scene for the triangle series (34 -> 2176 -> 139264 triangles).
SUBDIVISION_LEVELS = (3, 5)
QUICK_SUBDIVISION_LEVELS = (3,)
#: Techniques of the triangle series (the baseline, the voxelizing one, the paper's).
TRIANGLE_TECHNIQUES = ("direct", "vct", "lrsm")
#: Mitsuba seconds-per-spp cases: (scene, (w, h), spp).
MITSUBA_CASES = ((BASE_SCENE, (160, 90), 64),)
QUICK_MITSUBA_CASES = ((BASE_SCENE, (64, 36), 16),)
#: Added to the default Mitsuba cases when Sponza is benchmarked (~0.2 s/spp there at 160x90 with LLVM).
SPONZA_MITSUBA_CASE = (LARGE_SCENE, (160, 90), 8)
#: Equal-quality curve cap (spp) and reference spp (>= 4 x the cap, harness.equal_quality's rule).
EQ_MAX_SPP = 128
EQ_REFERENCE_SPP = 1024
QUICK_EQ_MAX_SPP = 16
QUICK_EQ_REFERENCE_SPP = 64


@dataclass(frozen=True)
class BenchCase:
    """One technique, scene, size and knob set.

    Attributes
    ----------
    technique : str
        Registry name (``direct``, ``rsm``, ``vct``, ``lrsm`` or a user's ``package.module:Class``).
    scene : str
        Shipped scene name or path.
    size : (int, int)
        Width, height in pixels.
    knobs : tuple of (str, value)
        Knobs that differ from the technique's defaults, sorted by name.
    subdivide : int
        1-to-4 triangle splits applied to the scene (0 = as loaded).
    groups : tuple of str
        Suite groups this case belongs to (``resolution``, ``scene``, ``sweep:<knob>``, ``triangles``).
    """

    technique: str
    scene: str
    size: tuple
    knobs: tuple = ()
    subdivide: int = 0
    groups: tuple = field(default=(), compare=False)

    @property
    def key(self) -> tuple:
        return (self.technique, self.scene, tuple(self.size), tuple(self.knobs), int(self.subdivide))

    @property
    def pixels(self) -> int:
        return int(self.size[0]) * int(self.size[1])

    @property
    def size_text(self) -> str:
        return f"{self.size[0]}x{self.size[1]}"

    @property
    def scene_label(self) -> str:
        return f"{self.scene}+sub{self.subdivide}" if self.subdivide else self.scene

    @property
    def knob_text(self) -> str:
        return " ".join(f"{k}={v}" for k, v in self.knobs) or "default"

    @property
    def label(self) -> str:
        return f"{self.technique} {self.scene_label} {self.size_text} {self.knob_text}"

    def knob_dict(self) -> dict:
        return dict(self.knobs)


@dataclass(frozen=True)
class MitsubaCase:
    """A reference render timed for seconds per spp: ``scene`` at ``size`` with ``spp`` samples."""

    scene: str
    size: tuple
    spp: int


@dataclass(frozen=True)
class EqualQualityCase:
    """An error-vs-spp curve (cap ``max_spp``) against a ``reference_spp`` reference, on ``scene`` at ``size``."""

    scene: str
    size: tuple
    max_spp: int
    reference_spp: int


@dataclass(frozen=True)
class Suite:
    """Everything one benchmark run measures."""

    cases: tuple
    mitsuba: tuple = ()
    equal_quality: tuple = ()
    notes: tuple = ()


def _check_knobs(technique: str, knobs: Iterable[str]) -> None:
    from renderers.registry import renderer_class

    known = renderer_class(technique).Config.knobs()
    for k in knobs:
        if k not in known:
            raise ConfigError("harness/perf/suite.py", f"SWEEPS.{technique}.{k}",
                              f"renderer '{technique}' has no knob '{k}'",
                              f"use one of {', '.join(sorted(known))}")


def check_technique(technique: str) -> None:
    """Refuse a technique ``lrsm bench`` cannot time: one the registry does not know (a built-in name, a
    ``package.module:Class`` name or an ``lrsm.renderers`` entry point, docs/TECHNIQUES.md), or the
    Mitsuba reference (its seconds per spp are the Mitsuba cases).

    Raises
    ------
    ConfigError
        Naming ``--techniques``, the technique and the fix.
    """
    if technique in TECHNIQUES:
        return
    if technique == "mitsuba":
        raise ConfigError("--techniques", technique, "the Mitsuba reference is timed in seconds per spp, not as "
                          "a real-time technique", "drop it from --techniques; time it with --mitsuba SCENE:WxH:SPP")
    from renderers.registry import renderer_class

    renderer_class(technique, source="--techniques", key=technique)


def _add(cases: dict, case: BenchCase) -> None:
    old = cases.get(case.key)
    if old is None:
        cases[case.key] = case
    else:
        groups = old.groups + tuple(g for g in case.groups if g not in old.groups)
        cases[case.key] = BenchCase(old.technique, old.scene, old.size, old.knobs, old.subdivide, groups)


def build_suite(*, sizes: Sequence[tuple] | None = None, quick: bool = False,
                techniques: Sequence[str] = TECHNIQUES, scenes: Sequence[str] = (BASE_SCENE, LARGE_SCENE),
                large_scene_available: bool = True, sweeps: bool = True, triangles: bool = True,
                mitsuba: bool = True, equal_quality: bool = True,
                mitsuba_cases: Sequence[tuple] | None = None, eq_scene: str | None = None,
                eq_size: tuple | None = None, eq_max_spp: int | None = None, eq_reference_spp: int | None = None,
                large_sizes: Sequence[tuple] | None = None) -> Suite:
    """The cases of a run (see the module docstring).

    Parameters
    ----------
    sizes : sequence of (w, h), keyword-only, optional
        Resolutions (default :data:`DEFAULT_SIZES`, or :data:`QUICK_SIZES` with ``quick``).
    quick : bool, keyword-only
        Small sizes, two-value sweeps, one subdivision level, a tiny reference.
    techniques : sequence of str, keyword-only
        Some of :data:`TECHNIQUES` and any other technique the registry knows (your own,
        ``package.module:Class`` or an entry point; :func:`check_technique`), timed after the built-in ones.
    scenes : sequence of str, keyword-only
        Scenes of the resolution series; the first is the base scene of the sweeps, triangle series
        and equal-quality curve (and must be :data:`BASE_SCENE` for those); :data:`LARGE_SCENE` is
        measured at the first :data:`SPONZA_SIZE_COUNT` sizes.
    large_scene_available : bool, keyword-only
        False drops :data:`LARGE_SCENE` with a note (its asset is missing).
    sweeps, triangles, mitsuba, equal_quality : bool, keyword-only
        Include those groups.
    mitsuba_cases : sequence of (scene, (w, h), spp), keyword-only, optional
        Overrides :data:`MITSUBA_CASES`.
    eq_scene : str, keyword-only, optional
        Scene of the equal-quality curve (default :data:`BASE_SCENE`; must be among ``scenes``).
    eq_size : (w, h), keyword-only, optional
        Size of the curve (default the smallest size); the technique frames at this scene and size
        with default knobs are placed on it, so it must be one of the measured sizes of that scene.
    eq_max_spp, eq_reference_spp : int, keyword-only, optional
        Override :data:`EQ_MAX_SPP` / :data:`EQ_REFERENCE_SPP`.
    large_sizes : sequence of (w, h), keyword-only, optional
        Sizes of :data:`LARGE_SCENE` (default the first :data:`SPONZA_SIZE_COUNT` of ``sizes``).

    Returns
    -------
    Suite
        Cases ordered by scene (so a scene is uploaded once per technique), then technique.

    Raises
    ------
    ConfigError
        An unknown technique, an empty size list, or a sweep knob the renderer does not have.
    """
    for t in techniques:
        check_technique(t)
    sizes = tuple(tuple(int(v) for v in s) for s in (sizes or (QUICK_SIZES if quick else DEFAULT_SIZES)))
    if not sizes:
        raise ConfigError("--sizes", None, "no sizes given", "e.g. --sizes 160x90,320x180")
    sizes = tuple(sorted(set(sizes), key=lambda s: (s[0] * s[1], s)))
    notes = []
    scenes = list(scenes)
    if LARGE_SCENE in scenes and not large_scene_available:
        scenes.remove(LARGE_SCENE)
        notes.append(f"{LARGE_SCENE} skipped: its asset was not found")
    cases: dict = {}
    smallest = sizes[0]
    for scene in scenes:
        scene_sizes = sizes
        if scene == LARGE_SCENE:
            scene_sizes = (tuple(tuple(int(v) for v in s) for s in large_sizes) if large_sizes
                           else sizes[:SPONZA_SIZE_COUNT])
        group = "resolution" if scene == BASE_SCENE else "scene"
        for t in techniques:
            for s in scene_sizes:
                _add(cases, BenchCase(t, scene, s, groups=(group,)))
    base_ok = BASE_SCENE in scenes
    if sweeps and base_ok:
        table = QUICK_SWEEPS if quick else SWEEPS
        for t, knobs in table.items():
            if t not in techniques:
                continue
            _check_knobs(t, knobs)
            for k, values in knobs.items():
                for v in values:
                    _add(cases, BenchCase(t, BASE_SCENE, smallest, _knob_tuple(t, {k: v}), groups=(f"sweep:{k}",)))
    if triangles and base_ok:
        levels = QUICK_SUBDIVISION_LEVELS if quick else SUBDIVISION_LEVELS
        for t in TRIANGLE_TECHNIQUES:
            if t not in techniques:
                continue
            for lv in (0,) + tuple(levels):
                _add(cases, BenchCase(t, BASE_SCENE, smallest, subdivide=lv, groups=("triangles",)))
    scene_order = {name: i for i, name in enumerate(scenes)}
    tech_order = {t: i for i, t in enumerate(TECHNIQUES + tuple(t for t in techniques if t not in TECHNIQUES))}
    ordered = sorted(cases.values(), key=lambda c: (scene_order.get(c.scene, len(scene_order)), c.subdivide,
                                                    tech_order[c.technique], c.pixels, c.knobs))
    m_cases: tuple = ()
    if mitsuba:
        spec = mitsuba_cases if mitsuba_cases is not None else (QUICK_MITSUBA_CASES if quick else MITSUBA_CASES)
        m_cases = tuple(MitsubaCase(s, tuple(sz), int(spp)) for s, sz, spp in spec if s in scenes)
    eq: tuple = ()
    eq_scene = eq_scene or BASE_SCENE
    if equal_quality and eq_scene in scenes:
        cap = eq_max_spp or (QUICK_EQ_MAX_SPP if quick else EQ_MAX_SPP)
        ref_spp = eq_reference_spp or (QUICK_EQ_REFERENCE_SPP if quick else EQ_REFERENCE_SPP)
        size = tuple(int(v) for v in eq_size) if eq_size else smallest
        measured = {c.size for c in cases.values() if c.scene == eq_scene and not c.knobs and not c.subdivide}
        if size not in measured:
            raise ConfigError("--eq-size", f"{size[0]}x{size[1]}", f"the equal-quality size is not a measured size "
                              f"of '{eq_scene}'", "use one of " + ", ".join(f"{w}x{h}" for w, h in sorted(measured)))
        eq = (EqualQualityCase(eq_scene, size, int(cap), int(ref_spp)),)
    return Suite(cases=tuple(ordered), mitsuba=m_cases, equal_quality=eq, notes=tuple(notes))


def _knob_tuple(technique: str, knobs: Mapping) -> tuple:
    """Knobs minus those equal to the technique's default, as a sorted tuple (so the default case is shared)."""
    from renderers.registry import renderer_class

    defaults = renderer_class(technique).Config()
    return tuple(sorted((k, v) for k, v in knobs.items() if getattr(defaults, k) != v))
