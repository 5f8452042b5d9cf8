"""Paths and helpers shared by the LRSM passes."""
from __future__ import annotations

from pathlib import Path

from renderers.gl.shaders import register_include_dir

__all__ = ["GLSL_DIR", "glsl"]

#: The LRSM shader folder (registered as an #include directory).
GLSL_DIR = Path(__file__).resolve().parent.parent / "glsl"
register_include_dir(GLSL_DIR)


def glsl(name: str) -> Path:
    """Path of an LRSM shader file."""
    return GLSL_DIR / name
