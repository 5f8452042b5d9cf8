"""Where a result came from: date, git commit, package versions, GL renderer, Mitsuba variant, CPU.

Every field is best-effort: a value that cannot be determined is ``"unknown"``
(never an exception), because provenance must not stop a run.
"""
from __future__ import annotations

import datetime as _dt
import importlib.metadata
import os
import platform
import subprocess
import sys
from pathlib import Path

__all__ = ["collect", "package_versions", "git_commit", "cpu_description", "gl_renderer_string",
           "PACKAGES", "UNKNOWN"]

#: Packages whose versions are recorded (distribution names).
PACKAGES = ("numpy", "mitsuba", "drjit", "moderngl", "pandas", "pyarrow", "scikit-image", "flip-evaluator",
            "colour-science")
UNKNOWN = "unknown"
_ROOT = Path(__file__).resolve().parent.parent
#: Seconds allowed for ``git`` to answer.
GIT_TIMEOUT_S = 10


def package_versions() -> dict[str, str]:
    """``{"python": "3.11.2", "numpy": "...", ...}``."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = UNKNOWN
    return out


def git_commit(root: Path | None = None) -> str:
    """HEAD commit of the project checkout, with ``+dirty`` when tracked files are modified."""
    root = root or _ROOT
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=GIT_TIMEOUT_S)
        if head.returncode != 0:
            return UNKNOWN
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=GIT_TIMEOUT_S)
        return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return UNKNOWN


def cpu_description(cpuinfo: str | None = None) -> str:
    """CPU model name, its x86 family/model numbers where the kernel gives them, and the logical core count,
    e.g. ``"AMD EPYC (family 25 model 1, 2 logical cores)"``.

    A virtual machine may report only ``"AMD EPYC"``; the family and model numbers then still tell one CPU
    generation from another, which matters because a software rasterizer's cost ratios move with it.
    ``cpuinfo`` is the text of ``/proc/cpuinfo`` (read when None).
    """
    fields = {}
    try:
        text = Path("/proc/cpuinfo").read_text() if cpuinfo is None else cpuinfo
    except OSError:
        text = ""
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key = key.strip().lower()
        if key == "processor" and fields:
            break  # the first processor's entry is enough
        if key in ("model name", "cpu family", "model") and key not in fields:
            fields[key] = value.strip()
    model = fields.get("model name") or platform.processor() or platform.machine() or UNKNOWN
    numbers = (f"family {fields['cpu family']} model {fields['model']}, "
               if fields.get("cpu family") and fields.get("model") else "")
    return f"{model} ({numbers}{os.cpu_count() or '?'} logical cores)"


def gl_renderer_string(gl_context=None) -> str:
    """``GL_RENDERER`` of ``gl_context`` (a :class:`renderers.gl.context.GLContext` or moderngl context)."""
    if gl_context is None:
        return UNKNOWN
    for obj in (gl_context, getattr(gl_context, "ctx", None), getattr(gl_context, "context", None)):
        info = getattr(obj, "info", None)
        if isinstance(info, dict) and "GL_RENDERER" in info:
            return str(info["GL_RENDERER"])
    name = getattr(gl_context, "renderer", None)
    return str(name) if isinstance(name, str) else UNKNOWN


def collect(*, gl_renderer: str = UNKNOWN, mitsuba_variant: str = UNKNOWN) -> dict:
    """The provenance record written to ``run.json`` (and summarised in every result row)."""
    return {
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "git_commit": git_commit(),
        "versions": package_versions(),
        "gl_renderer": gl_renderer,
        "mitsuba_variant": mitsuba_variant,
        "cpu": cpu_description(),
        "platform": platform.platform(),
        "python_executable": sys.executable,
    }
