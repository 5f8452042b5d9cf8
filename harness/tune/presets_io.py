"""Write presets files (``[renderer.preset]`` tables of scalar knobs), the format
:func:`renderers.presets.load_presets_file` reads."""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

from harness.atomic import write_text

__all__ = ["format_presets", "write_presets"]


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"knob value {v} is not finite")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string is a JSON string for these characters
    raise TypeError(f"knob value {v!r} of type {type(v).__name__} cannot be written to a presets file")


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _key(k: str) -> str:
    """``k`` as a TOML key: bare where TOML allows it, else quoted (a renderer named
    ``package.module:Class`` is one key, not a dotted path)."""
    return k if _BARE_KEY.fullmatch(k) else json.dumps(k)


def format_presets(presets: dict[str, dict[str, dict]], *, header: str = "") -> str:
    """``{renderer: {preset: knobs}}`` as TOML text (``header`` lines become comments)."""
    lines = [f"# {h}" if h else "#" for h in header.splitlines()]
    for renderer, named in presets.items():
        for name, knobs in named.items():
            lines += ["", f"[{_key(renderer)}.{_key(name)}]"]
            lines += [f"{_key(k)} = {_value(v)}" for k, v in knobs.items()]
    return "\n".join(lines).lstrip("\n") + "\n"


def write_presets(path: Path, presets: dict[str, dict[str, dict]], *, header: str = "") -> Path:
    """Write :func:`format_presets` atomically to ``path``."""
    write_text(Path(path), format_presets(presets, header=header))
    return Path(path)
