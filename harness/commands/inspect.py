"""``lrsm inspect SCENE``: what a scene holds (triangles, bounds, materials, light, camera, warnings).

``--preview PNG`` also writes a quick direct-light render (GL ``direct``, no
supersampling) so a camera or light can be checked before any reference is rendered.
"""
from __future__ import annotations

import sys
from pathlib import Path

from .common import add_camera_arg, add_size_arg

__all__ = ["add_parser", "run", "describe"]


def add_parser(sub):
    p = sub.add_parser(
        "inspect", help="show a scene's triangles, bounds, materials, light, camera and warnings",
        description="Load a scene (shipped name, scene .toml, or a .gltf/.glb file) and print its triangle count, "
        "bounding box, materials (albedo, texture, alpha mask, glossy lobe), light, camera and every warning the "
        "loaders raised. Exit status 2 when the scene does not load.")
    p.add_argument("scene", metavar="SCENE", help="shipped scene name, scene .toml, or .gltf/.glb file")
    add_size_arg(p)
    add_camera_arg(p)
    p.add_argument("--preview", type=Path, default=None, metavar="PNG",
                   help="also write a quick direct-light render (GL 'direct', supersample 1) to this PNG")
    return p


def _v(v) -> str:
    return "(" + ", ".join(f"{float(c):.4g}" for c in v) + ")"


def describe(scene, warnings_seen: list[str]) -> list[str]:
    """Lines of text describing ``scene`` (the ``lrsm inspect`` output)."""
    import numpy as np

    from scenes.model import SpotLight

    lo, hi = scene.bounds()
    out = [f"scene      {scene.name}" + (f"  [{scene.source}]" if scene.source else ""),
           f"triangles  {scene.triangle_count:,} in {len(scene.meshes)} mesh(es): "
           + ", ".join(f"{m.name} ({m.triangle_count:,})" for m in scene.meshes),
           f"bounds     min {_v(lo)}  max {_v(hi)}  size {_v(hi - lo)}  centre {_v((lo + hi) / 2)}"]
    counts = np.zeros(len(scene.materials), dtype=np.int64)
    for m in scene.meshes:
        counts += np.bincount(m.material_ids, minlength=len(scene.materials))[:len(scene.materials)]
    out.append(f"materials  {len(scene.materials)}")
    for i, m in enumerate(scene.materials):
        parts = [f"albedo {_v(m.albedo)}" if m.albedo_texture is None else
                 f"albedo texture {m.albedo_texture.name} {m.albedo_texture.shape[1]}x{m.albedo_texture.shape[0]}"]
        if m.alpha_mask is not None:
            parts.append(f"alpha mask {m.alpha_mask.name} (cutoff {m.alpha_cutoff:g})")
        if m.glossy_weight > 0:
            parts.append(f"glossy weight {m.glossy_weight:g} alpha {m.glossy_alpha:g}")
        out.append(f"  [{i}] {m.name:24s} {counts[i]:>9,} tris  " + "; ".join(parts))
    L = scene.light
    if isinstance(L, SpotLight):
        out.append(f"light      spot at {_v(L.position)} aimed at {_v(L.target)}, intensity {_v(L.intensity)} W/sr, "
                   f"cutoff {L.cutoff_angle:g} deg, beam {L.beam_width:g} deg")
    else:
        out.append(f"light      directional, travelling {_v(L.unit_direction)}, irradiance {_v(L.irradiance)} W/m^2")
    c = scene.camera
    out.append(f"camera     at {_v(c.position)} looking at {_v(c.target)}, up {_v(c.up)}, "
               f"horizontal fov {c.fov:.4g} deg, {c.width}x{c.height}")
    out.append(f"exposure   {scene.exposure:g}")
    warnings_seen = list(warnings_seen)
    if scene.leak is not None:
        out.append(_leak_line(scene, warnings_seen))
    out.append(f"warnings   {len(warnings_seen)}" + ("" if warnings_seen else " (none)"))
    out += [f"  - {w}" for w in warnings_seen]
    return out


def _leak_line(scene, warnings_seen: list[str]) -> str:
    """The ``[leak]`` table: occluder shapes and the pixels each region covers at the camera's size (a
    region that covers none is added to ``warnings_seen``: ``lrsm run`` would refuse the scene)."""
    from scenes.leak import LeakSceneError, region_masks

    lk, c = scene.leak, scene.camera
    text = (f"leak       occluder {', '.join(lk.occluder)}; {len(lk.zero)} zero / {len(lk.lit)} lit box(es), "
            f"zero tolerance {lk.zero_tolerance:.3g} of the lit light")
    try:
        zero, lit = region_masks(scene)
    except LeakSceneError as exc:
        warnings_seen.append(str(exc))
        return text + f"; regions not usable at {c.width}x{c.height} (see warnings)"
    return text + f"; zero region {int(zero.sum()):,} px, lit region {int(lit.sum()):,} px at {c.width}x{c.height}"


def run(args) -> int:
    import warnings

    from scenes import load_scene
    from scenes.errors import SceneWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene = load_scene(args.scene, size=args.size, camera=args.camera)
    seen: list[str] = []
    for w in caught:
        text = str(w.message)
        if text not in seen and issubclass(w.category, (SceneWarning, UserWarning)):
            seen.append(text)
    for line in describe(scene, seen):
        print(line)
    if args.preview is not None:
        from harness.imageio import write_preview
        from renderers.registry import create_renderer

        r = create_renderer("direct")
        try:
            frame = r.render(scene, config={"supersample": 1})
        finally:
            r.close()
        write_preview(args.preview, frame.images["direct"], scene.exposure)
        print(f"preview    {args.preview} (GL direct light, {frame.total_ms:.0f} ms)", file=sys.stderr)
    return 0
