"""Name -> renderer class, imported lazily so GL and Mitsuba load only when used.

A renderer is named in one of three ways (``--renderer``, ``[renderers.NAME]`` in run configs):

* a built-in name: ``direct``, ``lrsm``, ``rsm``, ``vct``, ``mitsuba`` (:data:`RENDERERS`);
* the name of an entry point in the group :data:`ENTRY_POINT_GROUP` (``lrsm.renderers``) of an
  installed package, e.g. ``[project.entry-points."lrsm.renderers"] mytech = "mypkg.tech:MyTech"``;
* ``package.module:Class`` of any importable module (quote it as a TOML key:
  ``[renderers."mypkg.tech:MyTech"]``).

The class must subclass :class:`renderers.base.Renderer`; see docs/TECHNIQUES.md for the contract.
"""
from __future__ import annotations

import importlib
import re

from scenes.errors import ConfigError, suggest

__all__ = ["RENDERERS", "ENTRY_POINT_GROUP", "renderer_class", "create_renderer", "is_gl", "resolve",
           "available"]

#: registry name -> "module:Class"
RENDERERS: dict[str, str] = {
    "direct": "renderers.gl.direct:DirectRenderer",
    "lrsm": "renderers.lrsm.renderer:LRSMRenderer",
    "rsm": "renderers.rsm.renderer:RSMRenderer",
    "vct": "renderers.vct.renderer:VCTRenderer",
    "mitsuba": "renderers.mitsuba.renderer:MitsubaRenderer",
}

#: Entry-point group through which installed packages register techniques.
ENTRY_POINT_GROUP = "lrsm.renderers"

_SPEC = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")


def _entry_points() -> dict[str, str]:
    from importlib.metadata import entry_points

    return {ep.name: ep.value for ep in entry_points(group=ENTRY_POINT_GROUP)}


def available() -> dict[str, str]:
    """Every renderer name known now: built-ins, then installed entry points (name -> ``module:Class``)."""
    out = dict(RENDERERS)
    for k, v in _entry_points().items():
        out.setdefault(k, v)
    return out


def resolve(name: str) -> str:
    """``module:Class`` of a renderer name (built-in, entry point, or a ``module:Class`` spec itself)."""
    if name in RENDERERS:
        return RENDERERS[name]
    if ":" in name:
        if not _SPEC.match(name):
            raise ConfigError("renderer", None, f"'{name}' is not a valid 'package.module:Class' name",
                              "e.g. --renderer mypkg.technique:MyTechnique")
        return name
    eps = _entry_points()
    if name in eps:
        return eps[name]
    known = {**RENDERERS, **eps}
    raise ConfigError("renderer", None, f"unknown renderer '{name}'{suggest(name, known)}",
                      f"use one of {', '.join(known)}, an installed '{ENTRY_POINT_GROUP}' entry point, or "
                      "package.module:Class")


def renderer_class(name: str, *, source: str | None = None, key: str | None = None):
    """The renderer class of ``name``; ConfigError when it is unknown, cannot be imported or is no Renderer.

    ``source`` / ``key``: where the name was given (e.g. a config file and its key, or a command-line flag),
    named by the error instead of the registry's own ``renderer``.
    """
    if source is not None:
        try:
            return renderer_class(name)
        except ConfigError as exc:
            raise ConfigError(source, key, exc.message, exc.fix) from None
    spec = resolve(name)
    mod, cls = spec.split(":")
    if name in RENDERERS:
        return getattr(importlib.import_module(mod), cls)
    try:
        obj = getattr(importlib.import_module(mod), cls)
    except ImportError as exc:
        raise ConfigError("renderer", name, f"cannot import module '{mod}' ({type(exc).__name__}: {exc})",
                          "install the package (pip install -e .) or add its folder to PYTHONPATH") from exc
    except AttributeError:
        raise ConfigError("renderer", name, f"module '{mod}' has no class '{cls}'",
                          "check the name after the colon") from None
    from .base import Renderer

    if not (isinstance(obj, type) and issubclass(obj, Renderer)):
        raise ConfigError("renderer", name, f"'{spec}' is not a subclass of renderers.base.Renderer",
                          "derive the technique from renderers.base.Renderer or renderers.gl.base.GLRenderer "
                          "(docs/TECHNIQUES.md)")
    return obj


def is_gl(name: str) -> bool:
    """Whether the renderer draws with OpenGL (its constructor takes the shared GL context)."""
    if name in RENDERERS:
        return RENDERERS[name].startswith("renderers.gl") or name in ("lrsm", "rsm", "vct")
    cls = renderer_class(name)
    return any(c.__name__ == "GLRenderer" and c.__module__ == "renderers.gl.base" for c in cls.__mro__)


def create_renderer(name: str, *, gl_context=None, **kwargs):
    """Create a renderer; GL techniques need ``gl_context`` (a :class:`renderers.gl.context.GLContext`)."""
    cls = renderer_class(name)
    if is_gl(name):
        if gl_context is None:
            from renderers.gl.context import GLContext

            gl_context = GLContext.shared()
        return cls(gl_context, **kwargs)
    return cls(**kwargs)
