"""Paths and helpers shared by the LRSM passes."""
from __future__ import annotations

from pathlib import Path

from renderers.gl.shaders import register_include_dir

__all__ = ["GLSL_DIR", "glsl", "set_rsm_light_uniforms"]

#: The LRSM shader folder (registered as an #include directory).
GLSL_DIR = Path(__file__).resolve().parent.parent / "glsl"
register_include_dir(GLSL_DIR)


def glsl(name: str) -> Path:
    """Path of an LRSM shader file."""
    return GLSL_DIR / name


def set_rsm_light_uniforms(program, lv) -> None:
    """Set the ``u_rsm_*`` uniforms of ``glsl/lrsm_lightspace.glsl`` from a :class:`LightView`."""
    from renderers.gl.lights import mat_bytes, set_uniforms

    for k, m in (("u_rsm_view", lv.view), ("u_rsm_proj", lv.proj)):
        if k in program:
            program[k].write(mat_bytes(m))
    set_uniforms(program, {"u_rsm_ortho": int(lv.ortho), "u_rsm_near": float(lv.near),
                           "u_rsm_texel_scale": float(lv.texel_scale)})
