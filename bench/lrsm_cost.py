"""Cost of LRSM against VCT: interleaved frame-time ratios, work counters and relMSE against Mitsuba.

For each scene (default cornell, cornell-glossy, occluder, sponza at 320x180), on ONE GLContext:
every configuration of :data:`CONFIGS` renders one warm-up frame, then ``--rounds`` rounds in which
each configuration renders one frame (round-robin, order rotated every round, so machine load hits
all of them alike); the cost is the median over rounds of frame_ms(config) / frame_ms(VCT) of the
SAME round (frame ms = sum of ``Frame.timings_ms``).  One more frame per configuration runs the counted
shaders (``counters=true``, renderers/gl/counters.py): texture lookups, cone samples and bytes per
pixel of the whole frame and of the technique's own passes; texel fetches = lookups x the texels a
filtered lookup reads (16 for VCT's quadrilinear 3-D lookups, 8 for LRSM's trilinear 2-D ones, 1 for texelFetch).  Quality: relMSE of the total and the
indirect image against the Mitsuba reference (``harness.references.get_reference``, 256 spp, seed 0,
cached), and its ratio to the first LRSM configuration's.  One table per scene, printed as it finishes.  Prints a Markdown table.

    .venv/bin/python bench/lrsm_cost.py [--rounds 3] [--size 320x180] [--scenes cornell sponza]
                                        [--configs lrsm lrsm:interleave=2 ...]
"""
from __future__ import annotations

import argparse
import statistics
import time
import warnings

from renderers.gl.counters import technique_work
from renderers.presets import BUILTIN_PRESETS

__all__ = ["main", "CONFIGS", "SCENES", "parse_config"]

#: (label, technique, knobs) measured; the first entry (VCT) is the cost unit, the first LRSM entry the
#: quality unit (LRSM as before issue #19: axis_cutoff 0 and g_skip -1 give its image bit for bit).
CONFIGS = (
    ("vct", "vct", {}),
    ("vct trace_scale=1 (full-res trace)", "vct", {"trace_scale": 1}),
    ("vct edge_retrace=0 (no full-res re-trace of the upsample's edge pixels)", "vct", {"edge_retrace": 0.0}),
    ("vct lod_bias=-1 (trilinear support = the sample's sphere)", "vct", {"lod_bias": -1.0}),
    ("vct aniso_blend=spread (the cone's direction moments, 6 lookups a sample)", "vct", {"aniso_blend": "spread"}),
    ("lrsm before #19 (gather_scale=1)", "lrsm",
     {"gather_scale": 1, "axis_cutoff": 0.0, "interleave": 1, "blur": 2, "g_skip": -1.0}),
    ("lrsm default", "lrsm", {}),
    ("lrsm edge_regather=0 (no full-res re-gather of the upsample's edge pixels)", "lrsm", {"edge_regather": 0.0}),
    ("lrsm skip_empty_layers=false (every facing lookup made, empty array layers too)", "lrsm",
     {"skip_empty_layers": False}),
    ("lrsm cone_spread (the cone's direction moments on the facing textures)", "lrsm", {"cone_spread": True}),
    ("lrsm g_skip=-1 (reads every overlapped layer)", "lrsm", {"g_skip": -1.0}),
    ("lrsm axis_cutoff=0 (every axis the cone moves along is read)", "lrsm", {"axis_cutoff": 0.0}),
    ("lrsm gather_scale=1 interleave=2 blur=3", "lrsm", {"gather_scale": 1, "interleave": 2, "blur": 3}),
    ("lrsm interleave=2 (half-res gather, tile filter)", "lrsm", {"interleave": 2}),
    ("lrsm best (16 cones, 15 deg, backface, gather_scale=1)", "lrsm",
     {"cones": 16, "aperture": 15.0, "backface_occlusion": True, "gather_scale": 1}),
    ("lrsm best gather_scale=2", "lrsm", {"cones": 16, "aperture": 15.0, "backface_occlusion": True}),
    ("lrsm cones16 preset (16 cones, 15 deg, backface, interleave=2, blur=3)", "lrsm",
     dict(BUILTIN_PRESETS["lrsm"]["cones16"])),
    ("lrsm mip_filter=dither (one mip level per lookup)", "lrsm", {"mip_filter": "dither"}),
    ("lrsm cones16 preset + mip_filter=dither", "lrsm", {**BUILTIN_PRESETS["lrsm"]["cones16"], "mip_filter": "dither"}),
    ("lrsm occlusion preset (solid, 16 cones, 8 solid slabs)", "lrsm", dict(BUILTIN_PRESETS["lrsm"]["occlusion"])),
    ("rsm", "rsm", {}),
    ("direct", "direct", {}),
)
#: Scenes measured by default (Sponza is skipped with a note when its asset is missing).
SCENES = ("cornell", "cornell-glossy", "occluder", "sponza")
REFERENCE_SPP = 256
REFERENCE_SEED = 0


def parse_config(text: str) -> tuple[str, str, dict]:
    """``technique[:knob=value,knob=value]`` -> (label, technique, knobs); values parsed as TOML scalars, a
    bare word (``facing_axes=scene``) as a string, a knob without a value as true.  Also bench/orientation.py's."""
    import tomllib

    tech, _, rest = text.partition(":")
    knobs = {}
    for item in filter(None, rest.split(",")):
        k, _, v = item.partition("=")
        v = v.strip()
        try:
            knobs[k.strip()] = tomllib.loads(f"v = {v}")["v"] if v else True
        except tomllib.TOMLDecodeError:
            knobs[k.strip()] = v
    label = tech + (" " + " ".join(f"{k}={v}" for k, v in knobs.items()) if knobs else "")
    return label, tech, knobs


def measure_scene(gl, name: str, size: tuple[int, int], configs, rounds: int, say=lambda m: None, *,
                  spp: int = REFERENCE_SPP, variant: str = "auto") -> list[dict]:
    from harness.metrics import relmse
    from harness.references import get_reference
    from renderers.gl.counters import CountersUnavailableWarning
    from renderers.registry import create_renderer
    from scenes import load_scene

    scene = load_scene(name, size=size)
    say(f"{name}: reference ...")
    ref = get_reference(scene, spp=spp, seed=REFERENCE_SEED, variant=variant)[0]
    # one renderer per configuration: configurations of one technique that differ in a size (layers,
    # rsm_size, resolution) would otherwise reallocate its textures on every switch, and the interleaved
    # rounds switch every frame (the default LRSM's layers pass took 216 ms on Cornell next to an 8-layer
    # configuration, 55 ms alone)
    renderers = {label: create_renderer(tech, gl_context=gl) for label, tech, _ in configs}
    frames, times = {}, {label: [] for label, _, _ in configs}
    passes = {label: {} for label, _, _ in configs}
    try:
        for label, tech, knobs in configs:  # warm-up: shader compilation, allocations
            renderers[label].render(scene, config=knobs)
        for rnd in range(rounds):
            order = list(configs[rnd % len(configs):]) + list(configs[:rnd % len(configs)])
            for label, tech, knobs in order:
                f = renderers[label].render(scene, config=knobs)
                times[label].append(f.total_ms)
                for key, ms in f.timings_ms.items():
                    passes[label].setdefault(key, []).append(ms)
                frames[label] = f
            say(f"{name}: round {rnd + 1}/{rounds}")
        counted = {}
        for label, tech, knobs in configs:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", CountersUnavailableWarning)
                counted[label] = renderers[label].render(scene, config={**knobs, "counters": True}).stats
    finally:
        for r in renderers.values():
            r.close()
    unit = configs[0][0]
    base_rel = None
    rows = []
    for label, tech, knobs in configs:
        f = frames[label]
        ratios = [t / u for t, u in zip(times[label], times[unit])]
        work = technique_work(counted[label])
        tf, ts, tt = work if work else (0.0, 0.0, 0.0)
        rel_t = relmse(ref.images["total"], f.images["total"]).value
        rel_i = relmse(ref.images["indirect"], f.images["indirect"]).value
        if tech == "lrsm" and base_rel is None:
            base_rel = (rel_t, rel_i)
        rows.append({"scene": f"{name} {size[0]}x{size[1]}", "config": label, "frame_ms": statistics.median(times[label]),
                     "ratio": statistics.median(ratios), "ratio_lo": min(ratios), "ratio_hi": max(ratios),
                     "passes": {k: statistics.median(v) for k, v in passes[label].items()},
                     "fetches": counted[label].get("work.fetches_per_px", float("nan")),
                     "tech_fetches": tf, "tech_texels": tt, "samples": ts,
                     "kb": counted[label].get("work.bytes_per_px", float("nan")) / 1e3,
                     "tris": counted[label].get("work.triangles", float("nan")),
                     "rel_total": rel_t, "rel_indirect": rel_i})
    for r in rows:
        r["rel_vs_default"] = r["rel_total"] / base_rel[0] if base_rel else float("nan")
        r["reli_vs_default"] = r["rel_indirect"] / base_rel[1] if base_rel else float("nan")
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds (median), >= 1")
    parser.add_argument("--size", default="320x180", help="WxH")
    parser.add_argument("--scenes", nargs="+", default=list(SCENES))
    parser.add_argument("--spp", type=int, default=REFERENCE_SPP, help="Mitsuba reference spp (cached)")
    parser.add_argument("--mitsuba-variant", default="auto", help="auto, llvm_ad_rgb, cuda_ad_rgb, scalar_rgb")
    parser.add_argument("--configs", nargs="+", default=None,
                        help="technique[:knob=value,...] entries; the first must be the cost unit (e.g. vct); "
                             "default: CONFIGS")
    args = parser.parse_args(argv)
    w, h = (int(x) for x in args.size.lower().split("x"))
    configs = tuple(parse_config(c) for c in args.configs) if args.configs else CONFIGS

    from renderers.gl.context import GLContext
    from scenes.errors import AssetNotFoundError

    gl = GLContext()
    t0 = time.perf_counter()
    _header(gl, configs, args.rounds, args.spp)
    for name in args.scenes:
        try:
            rows = measure_scene(gl, name, (w, h), configs, max(1, args.rounds),
                                 say=lambda m: print(f"  [{time.perf_counter() - t0:.0f} s] {m}", flush=True),
                                 spp=args.spp, variant=args.mitsuba_variant)
        except AssetNotFoundError as exc:
            print(f"skipping {name}: {exc}")
            continue
        _table(rows)
    gl.release()
    return 0


def _header(gl, configs, rounds, spp) -> None:
    from harness.provenance import cpu_description

    print(f"Cost vs {configs[0][0]} ({gl.renderer_string} on {cpu_description()}): median over {rounds} interleaved rounds of the "
          f"per-round frame-time ratio; work counters of one counted frame (per output pixel, whole frame; "
          f"'tech' = the technique's own passes); relMSE vs Mitsuba {spp} spp seed {REFERENCE_SEED}")


def _table(rows) -> None:
    print()
    print("| scene | config | frame ms | cost / VCT [min, max] | lookups/px | tech lookups/px | tech texel fetches/px "
          "| cone samples/px | KB/px | tris/frame | total relMSE | indirect relMSE | total relMSE / before "
          "| indirect relMSE / before |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['scene']} | {r['config']} | {r['frame_ms']:.0f} | {r['ratio']:.2f}x [{r['ratio_lo']:.2f}, {r['ratio_hi']:.2f}] | {r['fetches']:.0f} "
              f"| {r['tech_fetches']:.0f} | {r['tech_texels']:.0f} | {r['samples']:.1f} | {r['kb']:.1f} | {r['tris']:.0f} | {r['rel_total']:.4f} "
              f"| {r['rel_indirect']:.4f} | {r['rel_vs_default']:.3f} | {r['reli_vs_default']:.3f} |", flush=True)
    print()
    print("Per pass, median ms over the rounds (the technique's own passes and the shared G-buffer/shadow/direct):")
    print()
    for r in rows:
        parts = ", ".join(f"{k} {v:.0f}" for k, v in r["passes"].items() if v >= 0.5)
        print(f"- {r['scene']} {r['config']}: {parts}", flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
