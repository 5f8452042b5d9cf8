"""Environment probe run at the end of set-up: GL context and Mitsuba variant, each in a subprocess."""
from __future__ import annotations

import subprocess
import sys

__all__ = ["probe_gl", "main"]

_GL_PROBE = (
    "import moderngl;"
    "c=moderngl.create_standalone_context(backend='egl', require=450);"
    "print(c.info['GL_RENDERER'])"
)


def probe_gl(timeout: float = 60.0) -> tuple[bool, str]:
    """Try a headless EGL GL 4.5 context in a subprocess; return (ok, renderer string or error)."""
    r = subprocess.run([sys.executable, "-c", _GL_PROBE], capture_output=True, text=True, timeout=timeout)
    if r.returncode == 0:
        return True, r.stdout.strip()
    return False, (r.stderr.strip().splitlines() or ["unknown error"])[-1]


def main() -> int:
    ok, msg = probe_gl()
    print(f"setup: OpenGL (EGL): {'OK, ' + msg if ok else 'NOT AVAILABLE: ' + msg + ' (install libegl-mesa0 libgl1-mesa-dri)'}")
    try:
        from renderers.mitsuba.variant import choose_variant
    except ImportError:
        return 0 if ok else 1
    variant, note = choose_variant()
    print(f"setup: Mitsuba variant: {variant}" + (f" ({note})" if note else ""))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
