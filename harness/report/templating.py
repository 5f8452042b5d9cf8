"""Shared pieces of the report's pages: the Jinja environment and the indirect display exposure.

Both :mod:`harness.report.pages` and :mod:`harness.report.sequence` import from here, so neither
imports the other (data flows one way: model -> templating -> pages / sequence).
"""
from __future__ import annotations

from pathlib import Path

from harness.tonemap import DISPLAY_PERCENTILE as INDIRECT_PERCENTILE
from harness.tonemap import DISPLAY_TARGET as INDIRECT_DISPLAY_LEVEL

__all__ = ["environment", "url", "INDIRECT_PERCENTILE", "INDIRECT_DISPLAY_LEVEL"]

_HERE = Path(__file__).resolve().parent

#: The indirect component is shown with its own exposure: the reference indirect's 99th percentile
#: (of the per-pixel max channel) is mapped to :data:`harness.tonemap.DISPLAY_TARGET`, so the
#: brightest 1 % may clip; the same constants give each job's recorded ``display_exposure``.


def url(path: str) -> str:
    """A relative file path as a URL path (percent-encoded; ``/`` and ``#`` anchors kept)."""
    from urllib.parse import quote

    return quote(str(path), safe="/#")


def environment():
    """The report's Jinja environment: autoescaping, strict undefined, inline CSS and JS."""
    from jinja2 import Environment, FileSystemLoader, StrictUndefined
    from markupsafe import Markup

    env = Environment(loader=FileSystemLoader(str(_HERE / "templates")), autoescape=True,
                      undefined=StrictUndefined, trim_blocks=True, lstrip_blocks=True)
    env.filters["url"] = url
    env.globals["inline_css"] = Markup((_HERE / "static" / "report.css").read_text(encoding="utf-8"))
    env.globals["inline_js"] = Markup((_HERE / "static" / "report.js").read_text(encoding="utf-8"))
    return env
