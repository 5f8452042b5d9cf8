"""Named knob presets: ``default`` (the renderer's own defaults), built-in presets such as the
LRSM's paper-literal ``paper``, and tuned presets read from a TOML file written by ``lrsm tune``.

A presets file holds one table per renderer and preset::

    [vct.tuned]
    start_offset = 2.4
    cones = 16

A preset is a partial knob dict; the renderer's ``Config`` validates it when a run config names it.
"""
from __future__ import annotations

import tomllib
from pathlib import Path

from scenes.errors import ConfigError

__all__ = ["BUILTIN_PRESETS", "DEFAULT_PRESET", "builtin_presets", "load_presets_file", "resolve_preset"]

#: The preset every renderer has: no knob changed.
DEFAULT_PRESET = "default"

#: Built-in presets per renderer name.  ``lrsm.paper`` is the paper's choices taken literally where
#: our defaults differ (renderers/lrsm/README.md): the linear distance weight W = 1 - d / d_max,
#: G as printed (eq. 4, a difference of densities), light-space coverage as the texel opacity,
#: only the layer containing the sample's depth, and the gather at full resolution (our default since
#: issue 19 gathers at half resolution and upsamples).  ``lrsm.occlusion`` is issue 15's best leak
#: configuration that keeps Cornell, cornell-glossy and Sponza no worse than the defaults (renderers/lrsm/
#: README.md): entry/exit intervals of the first occluder (``solid``) looked up 2 levels finer than the
#: footprint and clipped to 8 depth slabs (the RSM keeps its 5 layers: the same leaks as 8 layers, 0.9x
#: their frame), 16 cones at 15 degrees; ~3.2x the default's texel fetches per pixel.
#: ``lrsm.cones16`` (issue 19): issue 15's best-quality sweep point (16 cones at 15 degrees, facing-away
#: texels occlude) made affordable by interleaved cone sampling (2 x 2 tiles, tile filter, blur 3).  Its
#: total relMSE is 0.23-0.98x the default's on every shipped scene at 160x120 and 320x180, at 0.8-1.0x
#: the default's frame time at 320x180, but at 96x96 Cornell's total SSIM is 0.885 (default 0.910):
#: interleaving needs more pixels than the smallest sizes have, so it is a preset, not the default
#: (renderers/lrsm/README.md).
CONES16 = {"cones": 16, "aperture": 15.0, "backface_occlusion": True, "interleave": 2, "blur": 3}

BUILTIN_PRESETS: dict[str, dict[str, dict]] = {
    "lrsm": {"paper": {"falloff": "linear", "g_form": "paper", "coverage": "light", "overlap_layers": False,
                       "gather_scale": 1},
             "occlusion": {"cones": 16, "aperture": 15.0, "solid": True, "solid_level_bias": -2.0, "solid_slabs": 8},
             "cones16": dict(CONES16)},
    "rsm": {"paper": {}},  # Dachsbacher & Stamminger 2005 are the defaults (disc pattern, xi1^2 weights)
}


def builtin_presets(renderer: str) -> dict[str, dict]:
    """``{name: knobs}`` of ``renderer``'s built-in presets, ``default`` included."""
    return {DEFAULT_PRESET: {}, **{k: dict(v) for k, v in BUILTIN_PRESETS.get(renderer, {}).items()}}


def load_presets_file(path: Path | str) -> dict[str, dict[str, dict]]:
    """Read a presets TOML (``[renderer.preset]`` tables of knobs) -> ``{renderer: {preset: knobs}}``.

    Raises
    ------
    ConfigError
        Naming the file (and the table) when it is missing, not TOML, or not tables of knobs.
    """
    p = Path(path)
    if not p.is_file():
        raise ConfigError(str(p), None, "presets file not found",
                          "give the path of a presets .toml (e.g. written by 'lrsm tune')")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(p), None, f"not a valid TOML file: {exc}") from exc
    from renderers.registry import RENDERERS, renderer_class
    from scenes.errors import suggest

    out: dict[str, dict[str, dict]] = {}
    for renderer, presets in data.items():
        if not isinstance(presets, dict):
            raise ConfigError(str(p), renderer, "expected a table of presets ([renderer.preset])")
        # the renderer and every knob are checked here, so a typo names this file and its table (it was
        # blamed on the run config or on --set, and a mistyped renderer table was silently ignored); a
        # renderer that is not installed here and resembles no known name is kept unchecked (a file shared
        # with someone who has that technique)
        try:
            cls = renderer_class(renderer)
        except ConfigError as exc:
            hint = suggest(renderer, tuple(RENDERERS))
            if hint:
                raise ConfigError(str(p), renderer, f"unknown renderer '{renderer}'{hint}", exc.fix) from None
            cls = None
        for name, knobs in presets.items():
            if not isinstance(knobs, dict) or any(isinstance(v, dict) for v in knobs.values()):
                raise ConfigError(str(p), f"{renderer}.{name}", "expected a table of knob = value pairs")
            if getattr(cls, "Config", None) is not None:
                cls.Config.from_mapping(dict(knobs), source=f"{p}: [{renderer}.{name}]", strict=True)
            out.setdefault(renderer, {})[name] = dict(knobs)
    return out


#: Where tuned presets come from, as the error of an unknown preset says it for a run config.
RUN_CONFIG_FILES_HINT = "tuned presets come from a file named by the run config's top-level 'presets' key"


def resolve_preset(renderer: str, name: str, files: dict[str, dict[str, dict]] | None = None, *,
                   source: str = "config", key: str = "preset", files_hint: str = RUN_CONFIG_FILES_HINT) -> dict:
    """The knobs of preset ``name`` of ``renderer``: from the presets files first, then built-in.

    Raises
    ------
    ConfigError
        Naming ``source`` and ``key`` when no such preset exists, listing those that do and, in
        ``files_hint``, how the caller names a presets file.
    """
    known = {**builtin_presets(renderer), **((files or {}).get(renderer, {}))}
    if name not in known:
        from scenes.errors import suggest

        raise ConfigError(source, key, f"renderer '{renderer}' has no preset '{name}'{suggest(name, known)}",
                          f"known presets: {', '.join(sorted(known))} ({files_hint})")
    return dict(known[name])
