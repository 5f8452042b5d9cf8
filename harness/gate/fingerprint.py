"""Fingerprint of everything that shapes a committed Mitsuba reference (besides the scene itself).

A committed reference (``gate/references/<scene>/provenance.json``) is valid for
its scene content, size and sampling (:func:`harness.gate.references.reference_identity`)
*and* for the reference code that rendered it.  :func:`reference_fingerprint`
collects the second part:

``code``
    SHA-256 over the source of every ``renderers/mitsuba/*.py`` (file name and bytes, sorted by
    name): the integrator setup, depths, sampler, film, filter, the scene translation and the
    half/pass split all live there, so any edit of the reference renderer changes it.
``constants``
    The values of the settings that decide what the reference estimates: ``direct_depth`` and
    ``total_depth`` (``path`` max_depth), the integrator kind for this scene (``path`` or
    ``volpath``), ``max_samples_per_pass``.  Redundant with ``code`` on purpose: the message of a
    stale reference then names the setting that changed, not only "the code".
``mitsuba``, ``drjit``
    Installed package versions.
``variant``
    The Mitsuba variant the reference was (or would now be) rendered with.

:func:`fingerprint_diff` lists the differing fields in words.  A fingerprint
cannot see every cause of drift (a changed default inside Mitsuba, a monkeypatch,
a dependency of the scene builder outside ``renderers/mitsuba/``), so the gate
also re-renders a cheap sample and z-tests it against the committed reference
(:func:`harness.gate.references.check_sample`).
"""
from __future__ import annotations

import hashlib
import importlib.metadata
from pathlib import Path

__all__ = ["FINGERPRINT_KEY", "code_hash", "reference_constants", "reference_fingerprint", "fingerprint_diff"]

#: Key of the fingerprint in ``provenance.json``.
FINGERPRINT_KEY = "fingerprint"


def _mitsuba_dir() -> Path:
    import renderers.mitsuba

    return Path(renderers.mitsuba.__file__).resolve().parent


def code_hash(folder: Path | None = None) -> str:
    """SHA-256 (hex) over the name and bytes of every ``*.py`` in ``folder`` (default ``renderers/mitsuba``)."""
    folder = Path(folder) if folder is not None else _mitsuba_dir()
    h = hashlib.sha256()
    for p in sorted(folder.glob("*.py")):
        h.update(p.name.encode("utf-8") + b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def reference_constants(scene) -> dict:
    """The reference renderer's settings that decide what it estimates for ``scene``."""
    from renderers.mitsuba import renderer as mr

    return {
        "direct_depth": int(mr.DIRECT_DEPTH),
        "total_depth": int(mr.TOTAL_DEPTH),
        "integrator": mr.integrator_kind(scene),
        "max_samples_per_pass": int(mr.MAX_SAMPLES_PER_PASS),
    }


def _version(name: str) -> str:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def reference_fingerprint(scene, *, variant: str) -> dict:
    """The fingerprint (see the module docstring) of a reference of ``scene`` rendered with ``variant``.

    Parameters
    ----------
    scene : scenes.model.Scene
    variant : str
        The concrete Mitsuba variant (e.g. ``llvm_ad_rgb``), not ``auto``.
    """
    return {
        "code": code_hash(),
        "constants": reference_constants(scene),
        "mitsuba": _version("mitsuba"),
        "drjit": _version("drjit"),
        "variant": str(variant),
    }


def fingerprint_diff(committed: dict | None, current: dict) -> list[str]:
    """Human-readable differences ``committed -> current`` (empty when they agree).

    A committed provenance without a fingerprint (written before fingerprints existed) differs in
    every field.
    """
    committed = committed if isinstance(committed, dict) else {}
    out = []
    for key in sorted(current):
        now, was = current[key], committed.get(key)
        if key == "constants" and isinstance(was, dict):
            for c in sorted(set(now) | set(was)):
                if was.get(c) != now.get(c):
                    out.append(f"reference constant {c}: committed {was.get(c)!r}, now {now.get(c)!r}")
        elif key == "code" and was != now:
            out.append(f"reference renderer code (renderers/mitsuba/*.py): committed "
                       f"{str(was)[:12] if was else 'unrecorded'}, now {now[:12]}")
        elif was != now:
            out.append(f"{key}: committed {was!r}, now {now!r}")
    return out
