"""One headless OpenGL 4.5 core context (EGL) per process, owned by :class:`GLContext`."""
from __future__ import annotations

import threading

from .errors import GLUnavailableError

__all__ = ["GLContext", "GLUnavailableError"]

#: OpenGL version the GLSL (``#version 450 core``) needs.
REQUIRED_GL_VERSION = 450


class GLContext:
    """Owns a standalone moderngl context created through EGL.

    Parameters
    ----------
    backend : str, keyword-only
        moderngl window backend; ``'egl'`` works headless on Mesa (llvmpipe) and NVIDIA.

    Attributes
    ----------
    ctx : moderngl.Context
        The moderngl context.  Renderers never change its global state
        without setting it back (each pass sets what it needs).
    renderer_string : str
        ``GL_RENDERER``, e.g. ``"llvmpipe (LLVM 15.0.6, 256 bits)"``.
    max_texture_size : int
        ``GL_MAX_TEXTURE_SIZE`` in texels.
    max_anisotropy : float
        Largest texture anisotropy (1.0 when the extension is missing).

    Raises
    ------
    GLUnavailableError
        When moderngl or EGL/Mesa are missing (the message names the Debian packages), or when the
        driver offers no OpenGL 4.5 core context (it says so, and names a ``MESA_*_OVERRIDE`` variable
        that is set, to unset).
    """

    _shared: "GLContext | None" = None
    _lock = threading.Lock()

    def __init__(self, *, backend: str = "egl"):
        try:
            import moderngl
        except ImportError as exc:  # pragma: no cover - dependency of the package
            raise GLUnavailableError(f"python package moderngl is not importable: {exc}") from exc
        try:
            self.ctx = moderngl.create_standalone_context(backend=backend, require=REQUIRED_GL_VERSION)
        except Exception as exc:  # plain Exception for missing libEGL / eglCreateContext, ValueError for < 4.5
            raise GLUnavailableError(str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__) from exc
        info = self.ctx.info
        self.renderer_string = str(info.get("GL_RENDERER", "unknown"))
        self.vendor_string = str(info.get("GL_VENDOR", "unknown"))
        self.max_texture_size = int(info.get("GL_MAX_TEXTURE_SIZE", 0))
        exts = self.ctx.extensions
        self.max_anisotropy = 16.0 if ({"GL_ARB_texture_filter_anisotropic", "GL_EXT_texture_filter_anisotropic"} & exts) else 1.0
        self._released = False

    @property
    def is_software(self) -> bool:
        """True on Mesa's software rasterizers (llvmpipe, softpipe, swrast), where timer queries are broken."""
        s = self.renderer_string.lower()
        return any(k in s for k in ("llvmpipe", "softpipe", "swrast", "software"))

    @classmethod
    def shared(cls) -> "GLContext":
        """The lazily created per-process context (used when no context is passed to a renderer)."""
        with cls._lock:
            if cls._shared is None or cls._shared._released:
                cls._shared = cls()
            return cls._shared

    def release(self) -> None:
        """Release the GL context.  Idempotent."""
        if not self._released:
            self._released = True
            self.ctx.release()
            if GLContext._shared is self:
                GLContext._shared = None

    def __repr__(self) -> str:
        return f"GLContext({self.renderer_string!r})"
