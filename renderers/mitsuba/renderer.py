"""The Mitsuba 3 one-bounce reference: ``direct``, ``indirect`` and ``total`` with a noise estimate.

``direct`` is the path tracer at ``max_depth=2`` and ``total`` at
``max_depth=3`` (direct + exactly one bounce), rendered with the *same*
sampler seeds: the first path vertex consumes the same random numbers in both,
so the direct part of the noise cancels and ``indirect = total - direct`` is
exactly the one-bounce estimator (never negative).

The spp are split into two independent halves (``ceil(spp/2)`` and
``floor(spp/2)`` samples, different seeds).  The frame's images are their
spp-weighted mean; ``frame.aux['halves'][component] = (a, b)`` keeps both, so
callers can measure the noise floor (the difference of two half-spp
estimates).  Each half is rendered in passes of at most
:data:`MAX_SAMPLES_PER_PASS` samples (bounded memory, progress reports), each
pass with its own seed from :func:`pass_seed`.

Integrator: Mitsuba's ``path``; for scenes with alpha-masked materials
``volpath`` instead.  Reason (measured with Mitsuba 3.9.1, see
``tests/test_mitsuba_reference.py::test_alpha_mask_holes_pass_light``):
``path`` counts a crossing of a transparent ``mask`` texel as a bounce (so at
``max_depth=2`` surfaces seen through leaves are black) and its shadow rays
stop at masked surfaces even where they are transparent; ``volpath`` does
neither and, on scenes without masks, gives the same ``direct`` image bit for
bit and the same ``indirect`` within noise (~1.5x slower).
"""
from __future__ import annotations

import math
import time
import weakref
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from scenes.model import Camera, Scene

from ..base import Renderer
from ..config import KnobConfig, knob
from ..frame import Frame
from . import scene_builder
from .variant import VARIANTS, activate, choose_variant

__all__ = [
    "MitsubaConfig",
    "MitsubaRenderer",
    "MAX_SAMPLES_PER_PASS",
    "MAX_CACHED_SCENES",
    "DIRECT_DEPTH",
    "TOTAL_DEPTH",
    "pass_seed",
    "split_spp",
    "integrator_kind",
]

#: Samples (pixels x spp) per ``mi.render`` call.  2^24 is 64 spp at 512x512: ~3-5 s a pass with
#: the LLVM variant on this project's 2-core machines (PLATFORM.md), fine-grained enough for progress.
MAX_SAMPLES_PER_PASS = 2**24
#: Built Mitsuba scenes kept per renderer instance (Sponza's takes ~1 GB with its textures).
MAX_CACHED_SCENES = 2
#: ``path`` max_depth for direct light only.
DIRECT_DEPTH = 2
#: ``path`` max_depth for direct light plus exactly one indirect bounce.
TOTAL_DEPTH = 3


@dataclass(frozen=True)
class MitsubaConfig(KnobConfig):
    """Knobs of the Mitsuba reference."""

    spp: int = knob(256, lo=2, hi=1 << 20, doc="samples per pixel in all (split into two halves), >= 2")
    seed: int = knob(0, lo=0, hi=2**31 - 1, doc="base seed; the pass seeds are derived from it (pass_seed)")
    variant: str = knob("auto", choices=("auto",) + VARIANTS,
                        doc="Mitsuba variant; auto = cuda_ad_rgb, else llvm_ad_rgb, else scalar_rgb")


def pass_seed(seed: int, half: int, pass_index: int) -> int:
    """The Mitsuba sampler seed (uint32) of one pass of one half, derived from the base ``seed``.

    Uses :class:`numpy.random.SeedSequence` so nearby base seeds give unrelated pass seeds.
    """
    return int(np.random.SeedSequence([int(seed), int(half), int(pass_index)]).generate_state(1, np.uint32)[0])


def split_spp(spp: int, pixels: int, *, max_samples: int = MAX_SAMPLES_PER_PASS) -> list[int]:
    """Split ``spp`` samples per pixel into passes of at most ``max_samples`` samples (as equal as possible)."""
    if spp <= 0:
        return []
    per_pass = max(1, max_samples // max(1, pixels))
    n = math.ceil(spp / per_pass)
    return [spp // n + (1 if i < spp % n else 0) for i in range(n)]


def integrator_kind(scene: Scene) -> str:
    """``'volpath'`` when a material has an alpha mask (see the module docstring), else ``'path'``."""
    return "volpath" if any(m.alpha_mask is not None for m in scene.materials) else "path"


# Scene objects are immutable (frozen dataclasses, read-only arrays), so a content hash can be kept per
# object; hashing Sponza's meshes and textures takes ~0.5-1 s, more than a low-spp render.
_content_hashes: "weakref.WeakKeyDictionary[Scene, str]" = weakref.WeakKeyDictionary()


def _content_hash(scene: Scene) -> str:
    """``scene.content_hash(include_camera=False)``, computed once per scene object."""
    h = _content_hashes.get(scene)
    if h is None:
        h = _content_hashes[scene] = scene.content_hash(include_camera=False)
    return h


class MitsubaRenderer(Renderer):
    """One-bounce Mitsuba 3 reference (registry name ``mitsuba``).

    Built Mitsuba scenes are reused across renders of the same scene content
    (geometry, materials, light; the camera may change), keyed by
    ``scene.content_hash(include_camera=False)`` and the variant.
    """

    name = "mitsuba"
    Config = MitsubaConfig

    def __init__(self):
        self._scenes: OrderedDict[tuple[str, str], object] = OrderedDict()
        self._integrators: dict[tuple[str, str, int], object] = {}
        self._progress: Callable[[float], None] | None = None

    def render(self, scene: Scene, camera: Camera | None = None, config=None, *,
               progress: Callable[[float], None] | None = None) -> Frame:
        """Render the reference.

        Parameters
        ----------
        scene, camera, config
            As :meth:`renderers.base.Renderer.render`; ``config`` is a
            :class:`MitsubaConfig` or a mapping of its knobs.
        progress : callable, keyword-only, optional
            Called with the fraction done (0..1] after every pass.
        """
        self._progress = progress
        try:
            return super().render(scene, camera, config)
        finally:
            self._progress = None

    # -- internals -------------------------------------------------------------------------------

    def _mi_scene(self, mi, variant: str, scene: Scene):
        key = (variant, _content_hash(scene))
        if key in self._scenes:
            self._scenes.move_to_end(key)
            return self._scenes[key], 0.0
        t0 = time.perf_counter()
        d = {"type": "scene", "emitter": scene_builder.build_emitter(mi, scene.light)}
        d.update(scene_builder.build_meshes(mi, scene))
        mscene = mi.load_dict(d)
        self._scenes[key] = mscene
        while len(self._scenes) > MAX_CACHED_SCENES:
            self._scenes.popitem(last=False)
        return mscene, (time.perf_counter() - t0) * 1e3

    def _integrator(self, mi, variant: str, kind: str, depth: int):
        key = (variant, kind, depth)
        if key not in self._integrators:
            self._integrators[key] = scene_builder.build_integrator(mi, max_depth=depth, kind=kind)
        return self._integrators[key]

    def _render(self, scene: Scene, camera: Camera, config: MitsubaConfig) -> Frame:
        import drjit as dr

        t_start = time.perf_counter()
        variant, note = choose_variant(config.variant)
        mi = activate(variant)
        mscene, build_ms = self._mi_scene(mi, variant, scene)
        kind = integrator_kind(scene)
        sensor = scene_builder.build_sensor(mi, scene, camera)
        integ = {c: self._integrator(mi, variant, kind, d) for c, d in (("direct", DIRECT_DEPTH), ("total", TOTAL_DEPTH))}

        spp_halves = ((config.spp + 1) // 2, config.spp // 2)
        pixels = camera.width * camera.height
        plans = [split_spp(s, pixels) for s in spp_halves]
        n_steps = sum(len(p) for p in plans) * 2
        done = 0
        timings = {"build_scene": build_ms}
        seeds: list[list[int]] = []
        halves: dict[str, list[np.ndarray]] = {"direct": [], "total": []}
        for h, plan in enumerate(plans):
            acc = {c: np.zeros((camera.height, camera.width, 3), np.float64) for c in halves}
            hseeds = []
            for j, n in enumerate(plan):
                s = pass_seed(config.seed, h, j)
                hseeds.append(s)
                for comp in ("direct", "total"):
                    t0 = time.perf_counter()
                    img = np.array(mi.render(mscene, sensor=sensor, integrator=integ[comp], spp=n, seed=s),
                                   dtype=np.float64)
                    key = f"half{h}.{comp}"
                    timings[key] = timings.get(key, 0.0) + (time.perf_counter() - t0) * 1e3
                    acc[comp] += img * n
                    done += 1
                    if self._progress is not None:
                        self._progress(done / n_steps)
            seeds.append(hseeds)
            for comp in halves:
                halves[comp].append((acc[comp] / spp_halves[h]).astype(np.float32))
        halves["indirect"] = [t - d for t, d in zip(halves["total"], halves["direct"])]
        w = np.asarray(spp_halves, np.float64) / config.spp
        images = {c: (w[0] * halves[c][0].astype(np.float64) + w[1] * halves[c][1]).astype(np.float32)
                  for c in ("direct", "indirect", "total")}
        seconds = time.perf_counter() - t_start
        used = config.to_dict()
        used["variant"] = variant
        return Frame(
            images=images,
            timings_ms=timings,
            config=used,
            renderer=self.name,
            device=variant,
            aux={"halves": {c: tuple(halves[c]) for c in ("direct", "indirect", "total")},
                 "spp_halves": spp_halves},
            stats={
                "mitsuba_version": mi.__version__,
                "drjit_version": dr.__version__,
                "variant": variant,
                "variant_requested": config.variant,
                "variant_note": note,
                "integrator": kind,
                "spp": config.spp,
                "spp_halves": list(spp_halves),
                "pass_spp": plans,
                "pass_seeds": seeds,
                "seed": config.seed,
                "seconds": seconds,
            },
        )

    def close(self) -> None:
        self._scenes.clear()
        self._integrators.clear()
