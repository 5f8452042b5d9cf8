"""Leak study (issue 15): leaked light, blocked fraction and lit-region light on the leak scenes,
for LRSM configurations and its peers, next to Mitsuba; relMSE on Cornell / cornell-glossy / Sponza;
interleaved frame-time ratios.  A benchmark, not a test: it prints tables.

Usage::

    .venv/bin/python bench/leak_study.py [--size 160x90] [--spp 256] [--configs default lod_bias=-1 ...]
        [--peers rsm vct vct:lod_bias=-1.0] [--quality cornell cornell-glossy sponza] [--timing-rounds 3]
        [--leak-scenes leak-thin leak-thick leak-window]   # add leak-door: the held-out scene

``--peers`` entries are ``technique[:knob=value,...]`` (bench/lrsm_cost.py's syntax).  The default leak
scenes are the three the default run judges; ``leak-door`` (scenes/data/leak-door.toml) is held out of them
to check a choice made on those three (docs/LEAK_SCENES.md).
``--configs`` entries are ``name`` = a preset of :data:`PRESETS` (the LRSM's built-in presets included),
``name,k=v[,k=v]`` (that preset with knobs changed) or ``k=v[,k=v]`` LRSM knobs.
Leaked light = technique's mean indirect luminance in the zero region / its own in the lit region;
blocked = 1 - (with occluder) / (without occluder) on the zero region; lit/ref = lit-region light
relative to Mitsuba's.  Brackets: 95 % bootstrap intervals over 8-px tiles (seed 0).
Frame-time ratios: each configuration and the default rendered round-robin in one process
(``--timing-rounds`` rounds on Cornell), median of per-round ratios, so the other engineers'
load on the machine cancels out.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from lrsm_cost import parse_config as parse_entry  # noqa: E402  (bench/ is this script's folder: one knob parser)
from renderers.presets import BUILTIN_PRESETS  # noqa: E402

LEAK_SCENES = ("leak-thin", "leak-thick", "leak-window")
QUALITY_SCENES = ("cornell", "cornell-glossy", "sponza")

#: Named LRSM configurations (knob dicts); anything else on the command line is parsed as k=v,k=v.
PRESETS: dict[str, dict] = {
    "default": {},
    # issue 15's best-quality sweep point (2x the gather's samples)
    "issue15-best": {"cones": 16, "aperture": 15.0, "backface_occlusion": True},
    # the built-in presets of renderers/presets.py: occlusion (the best leak configuration that meets the
    # quality bound, README "Occlusion beyond the paper"), cones16, paper
    **{name: dict(knobs) for name, knobs in BUILTIN_PRESETS["lrsm"].items()},
}


def parse_config(text: str) -> tuple[str, dict]:
    """``name`` (a preset of :data:`PRESETS`), ``name,k=v,...`` (the preset with knobs changed) or
    ``k=v,...`` -> (label, LRSM knobs); values as bench/lrsm_cost.py's ``parse_config`` reads them (TOML)."""
    name, _, rest = text.partition(",")
    base = dict(PRESETS[name]) if name in PRESETS else {}
    _, _, knobs = parse_entry("lrsm:" + (rest if name in PRESETS else text))
    return text, {**base, **knobs}


def relmse(ref: np.ndarray, test: np.ndarray) -> float:
    """The harness's validated relMSE (harness/metrics: scale-free, eps relative to the reference's mean;
    this script used an absolute eps of 0.01 before 2026-12-22, so its older relMSE ratios differ a little)."""
    from harness.metrics import relmse as harness_relmse

    return float(harness_relmse(ref, test).value)


def leak_figures(scene, ref_with, ref_without, f_with, f_without, *, seed: int = 0) -> dict:
    """Leaked light, blocked fraction, lit/ref of one technique on one leak scene (with intervals)."""
    from harness.metrics import blocked_fraction, leaked_light
    from scenes.leak import region_masks

    zero, lit = region_masks(scene)
    tw, to = f_with.images["indirect"], f_without.images["indirect"]
    y = lambda a: a @ np.array([0.2126, 0.7152, 0.0722])  # noqa: E731
    lk = leaked_light(tw, zero, lit, seed=seed)
    bl = blocked_fraction(tw, to, zero, seed=seed)
    lit_ratio = float(y(tw)[lit].mean() / y(ref_with.images["indirect"])[lit].mean())
    return {"leak": lk, "blocked": bl, "lit_ratio": lit_ratio}


def _iv(r) -> str:
    return f"{r.value:7.4f} [{r.low:.4f}, {r.high:.4f}]"


def main(argv=None) -> int:
    from harness.references import get_reference
    from renderers.registry import create_renderer
    from scenes import load_scene
    from scenes.errors import AssetNotFoundError
    from scenes.leak import without_occluder

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", default="160x90")
    p.add_argument("--spp", type=int, default=256)
    p.add_argument("--configs", nargs="+", default=["default"])
    p.add_argument("--peers", nargs="*", default=["rsm", "vct"],
                   help="peer techniques, each technique[:knob=value,...] (bench/lrsm_cost.py's syntax), "
                        "e.g. vct:lod_bias=-0.5")
    p.add_argument("--leak-scenes", nargs="*", default=list(LEAK_SCENES))
    p.add_argument("--quality", nargs="*", default=list(QUALITY_SCENES))
    p.add_argument("--timing-rounds", type=int, default=0)
    p.add_argument("--vct-phases", type=int, default=1,
                   help="also render the VCT peer at grid placements 1..n-1 (knob grid_phase) and print the mean "
                        "and range of its figures over the n placements (default 1: placement 0 only)")
    a = p.parse_args(argv)
    if a.vct_phases < 1:
        p.error("--vct-phases must be >= 1")
    size = tuple(int(v) for v in a.size.lower().split("x"))
    configs = [parse_config(c) for c in a.configs]
    peers = [(tech, label, knobs) for label, tech, knobs in map(parse_entry, a.peers)]

    print(f"# leak scenes at {size[0]}x{size[1]}, Mitsuba {a.spp} spp; leaked light / blocked fraction "
          f"[95 % tile-bootstrap interval]; lit/ref = lit-region light vs Mitsuba's")
    print(f"{'scene':<12} {'technique':<34} {'leaked light':>26} {'blocked fraction':>26} {'lit/ref':>8}")
    rows = []
    renderers = {}
    try:
        for name in a.leak_scenes:
            s = load_scene(name, size=size)
            s0 = without_occluder(s)
            rw, _, _ = get_reference(s, spp=a.spp)
            ro, _, _ = get_reference(s0, spp=a.spp)
            mit = leak_figures(s, rw, ro, rw, ro)
            print(f"{name:<12} {'mitsuba':<34} {_iv(mit['leak']):>26} {_iv(mit['blocked']):>26} {1.0:8.3f}")
            techs = peers + [("lrsm", f"lrsm {label}", cfg) for label, cfg in configs]
            for rname, label, cfg in techs:
                r = renderers.get(rname) or renderers.setdefault(rname, create_renderer(rname).__enter__())
                fw, fo = r.render(s, config=cfg), r.render(s0, config=cfg)
                m = leak_figures(s, rw, ro, fw, fo)
                rows.append((name, label, m))
                print(f"{name:<12} {label:<34} {_iv(m['leak']):>26} {_iv(m['blocked']):>26} {m['lit_ratio']:8.3f}",
                      flush=True)
                if rname == "vct" and a.vct_phases > 1:
                    ms = [m] + [leak_figures(s, rw, ro, r.render(s, config={**cfg, "grid_phase": i}),
                                             r.render(s0, config={**cfg, "grid_phase": i}))
                                for i in range(1, a.vct_phases)]
                    cols = [np.array([x["leak"].value for x in ms]), np.array([x["blocked"].value for x in ms]),
                            np.array([x["lit_ratio"] for x in ms])]
                    txt = [f"{c.mean():.4f} [{c.min():.4f}, {c.max():.4f}]" for c in cols]
                    print(f"{name:<12} {label + f' over {len(ms)} grid placements':<34} {txt[0]:>26} {txt[1]:>26} "
                          f"{txt[2]:>8}  (mean [min, max])", flush=True)
        if a.quality:
            print(f"\n# indirect relMSE vs Mitsuba ({a.spp} spp) at {size[0]}x{size[1]}, and ratio to the LRSM default")
            print(f"{'scene':<16} {'configuration':<34} {'relMSE':>9} {'x default':>9}")
            r = renderers.get("lrsm") or renderers.setdefault("lrsm", create_renderer("lrsm").__enter__())
            for name in a.quality:
                try:
                    s = load_scene(name, size=size)
                except AssetNotFoundError as exc:
                    print(f"{name:<16} skipped ({str(exc).splitlines()[0]})")
                    continue
                ref, _, _ = get_reference(s, spp=a.spp)
                base = None
                for label, cfg in [("default", {})] + [c for c in configs if c[0] != "default"]:
                    e = relmse(ref.images["indirect"], r.render(s, config=cfg).images["indirect"])
                    base = e if base is None else base
                    print(f"{name:<16} {label:<34} {e:9.5f} {e / base:9.3f}", flush=True)
        if a.timing_rounds > 0:
            print(f"\n# frame-time ratio to the default, cornell {size[0]}x{size[1]}, {a.timing_rounds} "
                  "interleaved rounds (median of per-round ratios; llvmpipe, shared machine)")
            s = load_scene("cornell", size=size)
            alls = [("default", {})] + [c for c in configs if c[0] != "default"]
            # one renderer per configuration: a shared one reallocates its arrays whenever the layer count
            # or RSM size changes between consecutive frames, which the round-robin does every frame
            timed = {label: renderers.setdefault(f"timing:{label}", create_renderer("lrsm").__enter__())
                     for label, _ in alls}
            for label, cfg in alls:
                timed[label].render(s, config=cfg)  # warm-up (shader variants, allocation)
            times = {label: [] for label, _ in alls}
            for _ in range(a.timing_rounds):
                for label, cfg in alls:
                    t0 = time.perf_counter()
                    timed[label].render(s, config=cfg)
                    times[label].append(time.perf_counter() - t0)
            base = np.asarray(times["default"])
            for label, _ in alls:
                ratio = np.median(np.asarray(times[label]) / base)
                print(f"{label:<34} {np.median(times[label]) * 1000:8.0f} ms  x{ratio:.2f}")
    finally:
        for r in renderers.values():
            r.__exit__(None, None, None)
    return 0


if __name__ == "__main__":
    sys.exit(main())
