"""Errors raised by the GL renderer core (all :class:`~scenes.errors.LrsmError`)."""
from __future__ import annotations

from scenes.errors import LrsmError

__all__ = ["GLUnavailableError", "ShaderCompileError", "GLResourceError"]

#: Debian packages that provide headless EGL + Mesa's llvmpipe for moderngl.
MESA_EGL_PACKAGES = ("libegl1", "libegl-mesa0", "libgl1-mesa-dri")


class GLUnavailableError(LrsmError):
    """No OpenGL 4.5 core context could be created (EGL or Mesa missing)."""

    def __init__(self, reason: str):
        self.reason = reason
        super().__init__(
            f"cannot create a headless OpenGL 4.5 context through EGL ({reason}); "
            f"install the EGL loader and Mesa drivers: apt-get install -y {' '.join(MESA_EGL_PACKAGES)}"
        )


class ShaderCompileError(LrsmError):
    """A GLSL stage failed to compile or link; names the .glsl file and line.

    Attributes
    ----------
    file : str
        Path of the ``.glsl`` file the first error is in (after ``#include`` resolution).
    line : int or None
        1-based line number in ``file``.
    log : str
        The driver's whole log with source numbers replaced by file names.
    """

    def __init__(self, file: str, line: int | None, message: str, log: str = ""):
        self.file = file
        self.line = line
        self.log = log
        where = f"{file}:{line}" if line is not None else file
        text = f"{where}: {message}"
        if log and log.strip() != message.strip():
            text += "\n" + log.strip()
        super().__init__(text)


class GLResourceError(LrsmError, ValueError):
    """A requested size is not possible on this GL implementation (checked before any GL call)."""
