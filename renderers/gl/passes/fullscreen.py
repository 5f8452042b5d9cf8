"""The full-screen pass setup every screen-space pass shares: program + empty vertex array."""
from __future__ import annotations

from pathlib import Path

from ..shaders import SHARED_GLSL_DIR, load_program

__all__ = ["fullscreen_program"]


def fullscreen_program(gl, objects, fragment: Path, *, defines: dict | None = None, constants: dict | None = None):
    """Compile ``fullscreen.vert`` + ``fragment`` and its attribute-less vertex array, both owned by ``objects``.

    Render with ``vao.render(moderngl.TRIANGLES, vertices=3)`` (one full-screen triangle).
    ``defines`` are passed to the preprocessor (e.g. ``{"COUNTERS": 1}`` for the counted variant),
    ``constants`` are fragment uniforms compiled as constants (renderers/gl/variants.py).
    Returns ``(program, vao)``.
    """
    program = objects.track(load_program(gl.ctx, vertex=SHARED_GLSL_DIR / "fullscreen.vert", fragment=fragment,
                                         defines=defines, constants=constants))
    return program, objects.vertex_array(program, [])
