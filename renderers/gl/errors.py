"""Errors raised by the GL renderer core (all :class:`~scenes.errors.LrsmError`)."""
from __future__ import annotations

from scenes.errors import LrsmError

__all__ = ["GLUnavailableError", "ShaderCompileError", "GLResourceError", "TechniqueOutputError",
           "mesa_overrides", "MESA_OVERRIDE_VARS"]

#: Debian packages that provide headless EGL + Mesa's llvmpipe for moderngl.
MESA_EGL_PACKAGES = ("libegl1", "libegl-mesa0", "libgl1-mesa-dri")
#: Mesa environment variables that change the OpenGL version, extensions or GLSL version a driver offers.
MESA_OVERRIDE_VARS = ("MESA_GL_VERSION_OVERRIDE", "MESA_GLSL_VERSION_OVERRIDE", "MESA_EXTENSION_OVERRIDE")
#: Failures of context creation once libEGL was loaded and a display initialised: the driver is there
#: but offers no OpenGL 4.5 core context (eglCreateContext 0x3009 EGL_BAD_MATCH, or a lower version).
_NO_45_MARKERS = ("eglcreatecontext failed", "requested opengl version")


def mesa_overrides(environ=None) -> dict[str, str]:
    """The :data:`MESA_OVERRIDE_VARS` set in ``environ`` (default ``os.environ``), name -> value."""
    import os

    env = os.environ if environ is None else environ
    return {k: env[k] for k in MESA_OVERRIDE_VARS if env.get(k)}


class GLUnavailableError(LrsmError):
    """No OpenGL 4.5 core context could be created.

    Two cases get different advice: EGL or Mesa missing (the loader or a display cannot be opened: the
    message names the Debian packages to install), and a driver that is there but offers no 4.5 core
    context (``eglCreateContext`` failed, e.g. 0x3009 EGL_BAD_MATCH, or an older version came back): the
    message says so and names any ``MESA_*_OVERRIDE`` variable that is set, to unset.

    Attributes
    ----------
    reason : str
        The driver's or moderngl's message.
    missing : bool
        True when EGL or the Mesa drivers are missing (install advice), False when the driver offers no 4.5.
    overrides : dict
        The Mesa override variables that were set (name -> value).
    """

    def __init__(self, reason: str, *, overrides: dict[str, str] | None = None):
        self.reason = reason
        self.overrides = dict(mesa_overrides() if overrides is None else overrides)
        self.missing = not any(m in reason.lower() for m in _NO_45_MARKERS)
        if self.missing:
            text = (f"cannot create a headless OpenGL 4.5 context through EGL ({reason}); "
                    f"install the EGL loader and Mesa drivers: apt-get install -y {' '.join(MESA_EGL_PACKAGES)}")
        else:
            text = (f"cannot create a headless OpenGL 4.5 context through EGL ({reason}): the EGL loader and "
                    "the driver are there, but the driver cannot offer an OpenGL 4.5 core context")
            if self.overrides:
                names = ", ".join(f"{k}={v}" for k, v in self.overrides.items())
                text += (f"; the environment sets {names}, which limits what Mesa offers (fix: unset "
                         f"{' '.join(self.overrides)} and rerun)")
            else:
                text += (" (fix: use a driver with OpenGL 4.5 core: Mesa >= 20 (llvmpipe) or a GPU driver; "
                         "check with `eglinfo` or `glxinfo -B`)")
        super().__init__(text)

    def __reduce__(self):  # picklable across pool / Dask workers
        return (_rebuild_unavailable, (self.reason, self.overrides))


def _rebuild_unavailable(reason: str, overrides: dict) -> "GLUnavailableError":
    return GLUnavailableError(reason, overrides=overrides)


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


class TechniqueOutputError(LrsmError, ValueError):
    """A technique's ``_indirect`` returned an image or texture of the wrong shape or size; names the
    renderer, the expected and the received shape."""

    def __init__(self, renderer: str, got, expected, what: str = "shape"):
        self.renderer = renderer
        self.got = got
        self.expected = expected
        super().__init__(f"renderer '{renderer}': _indirect returned an indirect image of {what} {got}, expected "
                         f"{expected} (fix: return an (H, W, 3) float32 array or a texture of the frame's size, "
                         f"e.g. np.zeros((inputs.camera.height, inputs.camera.width, 3), np.float32); "
                         f"docs/TECHNIQUES.md)")
        self.what = what

    def __reduce__(self):  # picklable across pool / Dask workers (`lrsm run` marks the job failed)
        return (type(self), (self.renderer, self.got, self.expected, self.what))
