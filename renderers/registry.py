"""Name -> renderer class, imported lazily so GL and Mitsuba load only when used."""
from __future__ import annotations

import importlib

from scenes.errors import ConfigError, suggest

__all__ = ["RENDERERS", "renderer_class", "create_renderer", "is_gl"]

#: registry name -> "module:Class"
RENDERERS: dict[str, str] = {
    "direct": "renderers.gl.direct:DirectRenderer",
    "lrsm": "renderers.lrsm.renderer:LRSMRenderer",
    "rsm": "renderers.rsm.renderer:RSMRenderer",
    "vct": "renderers.vct.renderer:VCTRenderer",
    "mitsuba": "renderers.mitsuba.renderer:MitsubaRenderer",
}


def _check(name: str) -> str:
    if name not in RENDERERS:
        raise ConfigError("renderer", None, f"unknown renderer '{name}'{suggest(name, RENDERERS)}",
                          f"use one of {', '.join(RENDERERS)}")
    return RENDERERS[name]


def renderer_class(name: str):
    mod, cls = _check(name).split(":")
    return getattr(importlib.import_module(mod), cls)


def is_gl(name: str) -> bool:
    return _check(name).startswith("renderers.gl") or name in ("lrsm", "rsm", "vct")


def create_renderer(name: str, *, gl_context=None, **kwargs):
    """Create a renderer; GL techniques need ``gl_context`` (a :class:`renderers.gl.context.GLContext`)."""
    cls = renderer_class(name)
    if is_gl(name):
        if gl_context is None:
            from renderers.gl.context import GLContext

            gl_context = GLContext.shared()
        return cls(gl_context, **kwargs)
    return cls(**kwargs)
