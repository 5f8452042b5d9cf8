"""Choosing the Mitsuba 3 variant: CUDA if a GPU works, else LLVM, else scalar.

A JIT variant is only chosen after it has rendered a tiny scene in a *child
process*: with a too-old libLLVM (Debian 12 ships 14/15, Dr.Jit needs >= 16)
the LLVM backend aborts the whole process (``LLVM ERROR: Cannot select ...
fminimum``), which no ``try`` can catch.  The answer is cached for the life of
the process.
"""
from __future__ import annotations

import subprocess
import sys
import warnings

from scenes.errors import LrsmError

__all__ = [
    "VARIANTS",
    "JIT_VARIANTS",
    "PROBE_TIMEOUT_S",
    "MitsubaVariantError",
    "ScalarFallbackWarning",
    "probe_variant",
    "choose_variant",
    "activate",
]

#: Variants this project renders with, in order of preference.
VARIANTS = ("cuda_ad_rgb", "llvm_ad_rgb", "scalar_rgb")
#: Variants that need a working JIT backend (probed in a subprocess).
JIT_VARIANTS = ("cuda_ad_rgb", "llvm_ad_rgb")
#: Seconds a probe may take; the first LLVM compile of the probe scene takes ~1-3 s
#: on this project's 2-core machines, so 120 s only trips on a hung driver.
PROBE_TIMEOUT_S = 120.0

_FIX = {
    "llvm_ad_rgb": "install a libLLVM >= 16 (Debian 12: `apt-get install -y libllvm19`; Dr.Jit then finds "
    "libLLVM.so.19.1 by itself) or point DRJIT_LIBLLVM_PATH at the library file",
    "cuda_ad_rgb": "this needs an NVIDIA GPU with a working CUDA driver (libcuda.so)",
}

# Renders a 4x4 image of a sphere lit by a constant emitter with the path integrator:
# this compiles a real megakernel, which is where an unsupported libLLVM aborts.
_PROBE = """
import sys, mitsuba as mi
mi.set_variant(sys.argv[1])
s = mi.load_dict({'type': 'scene', 'integrator': {'type': 'path', 'max_depth': 3},
    'sphere': {'type': 'sphere'}, 'light': {'type': 'constant'},
    'sensor': {'type': 'perspective', 'to_world': mi.ScalarTransform4f().look_at(
        origin=[0, 0, 4], target=[0, 0, 0], up=[0, 1, 0]),
        'film': {'type': 'hdrfilm', 'width': 4, 'height': 4}}})
img = mi.render(s, spp=2)
import numpy as np
a = np.array(img)
assert a.shape == (4, 4, 3) and np.isfinite(a).all() and a.max() > 0, a
print('ok')
"""

# Why a variant is missing, in words, where the probe's own message is noise on ordinary machines.
_SHORT = {"cuda_ad_rgb": "no working CUDA GPU"}

_cache: dict[str, tuple[str, str]] = {}
_probes: dict[str, tuple[bool, str]] = {}


class MitsubaVariantError(LrsmError):
    """The requested Mitsuba variant cannot run on this machine."""


class ScalarFallbackWarning(UserWarning):
    """Mitsuba falls back to the slow ``scalar_rgb`` variant."""


def probe_variant(variant: str, *, timeout_s: float = PROBE_TIMEOUT_S) -> tuple[bool, str]:
    """Render a tiny scene with ``variant`` in a subprocess.

    Parameters
    ----------
    variant : str
        A Mitsuba variant name, e.g. ``"llvm_ad_rgb"``.
    timeout_s : float, keyword-only
        Seconds before the probe counts as failed.

    Returns
    -------
    (ok, detail) : (bool, str)
        ``detail`` is the last line the child wrote to stderr when it failed.
    """
    key = variant
    if key in _probes:
        return _probes[key]
    try:
        r = subprocess.run([sys.executable, "-c", _PROBE, variant], capture_output=True, text=True,
                           timeout=timeout_s)
        if r.returncode == 0 and r.stdout.strip().endswith("ok"):
            res = (True, "")
        else:
            lines = [ln for ln in (r.stderr or r.stdout).strip().splitlines() if ln.strip()]
            errs = [ln for ln in lines if "error" in ln.lower()]
            res = (False, (errs or lines or [f"exit status {r.returncode}"])[-1].strip()[:300])
    except subprocess.TimeoutExpired:
        res = (False, f"probe did not finish within {timeout_s:.0f} s")
    _probes[key] = res
    return res


def choose_variant(preferred: str = "auto") -> tuple[str, str]:
    """Pick the fastest Mitsuba variant that works here.

    Parameters
    ----------
    preferred : {'auto', 'cuda_ad_rgb', 'llvm_ad_rgb', 'scalar_rgb'}
        ``'auto'`` tries CUDA, then LLVM, then scalar.  A named JIT variant is
        probed and raises :class:`MitsubaVariantError` (with the fix) if it
        does not work.

    Returns
    -------
    (variant, note) : (str, str)
        ``note`` is empty, or says why a faster variant was not used.  Falling
        back to ``scalar_rgb`` also emits a :class:`ScalarFallbackWarning`.
    """
    if preferred in _cache:
        return _cache[preferred]
    if preferred not in ("auto",) + VARIANTS:
        from scenes.errors import ConfigError, suggest

        raise ConfigError("variant", "variant", f"unknown Mitsuba variant '{preferred}'"
                          f"{suggest(preferred, ('auto',) + VARIANTS)}", f"use auto or one of {', '.join(VARIANTS)}")
    if preferred == "scalar_rgb":
        result = ("scalar_rgb", "")
    elif preferred in JIT_VARIANTS:
        ok, detail = probe_variant(preferred)
        if not ok:
            raise MitsubaVariantError(f"Mitsuba variant '{preferred}' does not work here ({detail}); "
                                      f"fix: {_FIX[preferred]}, or use variant=auto")
        result = (preferred, "")
    else:
        notes = []
        result = None
        for v in JIT_VARIANTS:
            ok, detail = probe_variant(v)
            if ok:
                result = (v, "; ".join(notes))
                break
            notes.append(f"{v} unavailable ({_SHORT.get(v, detail)})" if v in _SHORT else f"{v} unavailable: {detail}")
        if result is None:
            note = ("; ".join(notes) + "; using scalar_rgb, which is ~5x slower than llvm_ad_rgb (fix: "
                    + _FIX["llvm_ad_rgb"] + ")")
            warnings.warn(note, ScalarFallbackWarning, stacklevel=2)
            result = ("scalar_rgb", note)
    _cache[preferred] = result
    return result


def activate(variant: str):
    """Make ``variant`` Mitsuba's current variant and return the ``mitsuba`` module."""
    import mitsuba as mi

    if mi.variant() != variant:
        mi.set_variant(variant)
    return mi
