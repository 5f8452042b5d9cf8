"""GL renderer core (moderngl, headless EGL): context, shader loader, scene upload, passes, base class.

See ``renderers/gl/README.md`` for the API the LRSM/RSM/VCT renderers build on.
"""
from .base import FrameInputs, GLConfig, GLRenderer
from .context import GLContext
from .errors import GLResourceError, GLUnavailableError, ShaderCompileError
from .shaders import load_compute, load_program, register_include_dir
from .timing import PassTimer

__all__ = ["GLContext", "GLRenderer", "GLConfig", "FrameInputs", "PassTimer", "load_program", "load_compute",
           "register_include_dir", "GLUnavailableError", "ShaderCompileError", "GLResourceError"]
