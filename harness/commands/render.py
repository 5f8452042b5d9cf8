"""``lrsm render``: render one scene with any registered renderer and write its components.

Writes ``<component>.exr`` (linear) and ``<component>.png`` (tone-mapped with the
scene's exposure) for every component of the Frame, and ``frame.json``
(timings, config, renderer, device, stats).
"""
from __future__ import annotations

from pathlib import Path

from .common import add_camera_arg, add_size_arg, parse_sets

__all__ = ["add_parser", "run", "DEBUG_KNOB"]

#: Knob (or renderer attribute) that receives ``--debug DIR``.
DEBUG_KNOB = "debug_dir"


def _builtin_presets_text() -> str:
    """``lrsm: paper, occlusion, cones16; rsm: paper`` from renderers.presets.BUILTIN_PRESETS."""
    from renderers.presets import BUILTIN_PRESETS

    return "; ".join(f"{r}: {', '.join(ps)}" for r, ps in BUILTIN_PRESETS.items() if ps)


def add_parser(sub):
    from renderers.registry import RENDERERS

    p = sub.add_parser("render", help="render a scene with one renderer",
                       description="Render a scene and write <component>.exr/.png and frame.json into --out.")
    p.add_argument("--scene", required=True, help="shipped scene name or path to a scene .toml")
    p.add_argument("--renderer", default="direct",
                   help=f"one of: {', '.join(RENDERERS)}, an installed 'lrsm.renderers' entry point, or "
                   "package.module:Class (docs/TECHNIQUES.md) (default: direct)")
    add_size_arg(p)
    add_camera_arg(p)
    p.add_argument("--out", required=True, type=Path, metavar="DIR", help="output folder (created)")
    p.add_argument("--set", action="append", default=[], metavar="KNOB=VALUE",
                   help="renderer knob, repeatable (e.g. --set supersample=1); unknown knobs are rejected")
    p.add_argument("--preset", default=None, metavar="NAME",
                   help=f"named knob preset, applied before --set: a built-in one ({_builtin_presets_text()}) "
                   "or one from --presets FILE (e.g. 'tuned')")
    p.add_argument("--presets", type=Path, default=None, metavar="FILE",
                   help="presets TOML ([renderer.preset] tables, e.g. the tuned-presets.toml of 'lrsm tune')")
    p.add_argument("--debug", type=Path, metavar="DIR", default=None,
                   help="folder for the renderer's debug views (renderers with a 'debug_dir' knob or attribute); "
                   "relative to --out and inside it, like --set debug_dir=...")
    return p


def _preset_knobs(args) -> dict:
    """The knobs of ``--preset`` (from ``--presets FILE`` first, then the built-in ones); {} without it."""
    from renderers.presets import load_presets_file, resolve_preset
    from scenes.errors import ConfigError

    if args.preset is None:
        if args.presets is not None:
            raise ConfigError("--presets", str(args.presets), "a presets file but no preset named",
                              "add --preset NAME (e.g. --preset tuned)")
        return {}
    files = load_presets_file(args.presets) if args.presets is not None else None
    return dict(resolve_preset(args.renderer, args.preset, files, source="--preset", key=args.preset,
                               files_hint="a tuned preset comes from a file: --presets FILE"))


def run(args) -> int:
    from harness.atomic import make_dir, write_json
    from harness.imageio import write_exr, write_preview
    from renderers.registry import create_renderer, renderer_class
    from scenes import load_scene

    from harness.confine import check_output_root
    from harness.confine import WRITE_PATH_KNOBS, confine

    cls = renderer_class(args.renderer, source="--renderer", key=None)  # unknown -> ConfigError with a suggestion
    check_output_root(args.out)
    knobs = {**_preset_knobs(args), **parse_sets(args.set)}  # --set wins over the preset
    out_abs = args.out.resolve()
    for k in WRITE_PATH_KNOBS:  # folders a renderer writes: inside --out (relative paths are taken from it)
        if knobs.get(k):
            knobs[k] = str(confine(knobs[k], out_abs, source="--set", key=k, base_label=f"--out {args.out}"))
    if args.debug is not None:
        args.debug = confine(args.debug, out_abs, source="--debug", key=None, base_label=f"--out {args.out}")
        fields = cls.Config.knobs() if hasattr(cls.Config, "knobs") else {}
        if DEBUG_KNOB in fields:
            knobs[DEBUG_KNOB] = str(args.debug)
    cfg = cls.Config.from_mapping(knobs, source="--set")  # validated before any scene load or GL call
    scene = load_scene(args.scene, size=args.size, camera=args.camera)
    renderer = create_renderer(args.renderer)
    try:
        if args.debug is not None and DEBUG_KNOB not in cls.Config.knobs():
            if hasattr(renderer, DEBUG_KNOB):
                setattr(renderer, DEBUG_KNOB, Path(args.debug))
            else:
                print(f"lrsm render: note: renderer '{args.renderer}' writes no debug views; --debug ignored")
        frame = renderer.render(scene, config=cfg)
    finally:
        renderer.close()
    out: Path = make_dir(args.out)  # a file in the way or /proc: exit 2; read-only or full: exit 3
    for comp, img in frame.images.items():
        write_exr(out / f"{comp}.exr", img)
        write_preview(out / f"{comp}.png", img, scene.exposure)
    write_json(out / "frame.json", {
        "scene": scene.name, "size": [scene.camera.width, scene.camera.height],
        "renderer": frame.renderer, "device": frame.device, "preset": args.preset, "config": frame.config,
        "timings_ms": frame.timings_ms, "total_ms": frame.total_ms, "stats": frame.stats,
        "components": list(frame.images),
    })
    h, w = frame.shape
    times = ", ".join(f"{k} {v:.1f}" for k, v in frame.timings_ms.items())
    print(f"{scene.name} {w}x{h} {frame.renderer} on {frame.device}: {frame.total_ms:.1f} ms ({times})")
    print(f"wrote {', '.join(f'{c}.exr/.png' for c in frame.images)}, frame.json -> {out}")
    return 0
