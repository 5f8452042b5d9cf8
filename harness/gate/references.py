"""The gate's committed Mitsuba references: load, staleness check, rebuild.

CI must not re-render Mitsuba on every run, so the gate compares against small
references committed under ``gate/references/<scene>/``::

    provenance.json               scene content hash (at the suite's size), size, spp, seed,
                                  variant, package versions, render stats
    direct.half0.exr  direct.half1.exr   the two independent half-spp estimates of each
    total.half0.exr   total.half1.exr    component Mitsuba produced (linear float32 RGB)
    total.png                     tone-mapped preview, for reviewers

The reference images are rebuilt from the halves exactly as
:class:`renderers.mitsuba.renderer.MitsubaRenderer` builds them (spp-weighted
mean; ``indirect = total - direct`` per half), so nothing is stored twice and
the halves remain available for the noise estimate of
:mod:`harness.gate.statistics`.

Staleness: a committed reference is only valid for the scene content, size
and sampling it was rendered with, and for the reference code that rendered it.
:func:`load_committed` compares the provenance with the current scene's
:meth:`~scenes.model.Scene.content_hash` (at the suite's resolution), the suite's
spp/seed and, given the variant, the reference fingerprint
(:mod:`harness.gate.fingerprint`: Mitsuba renderer source, depths, integrator,
Mitsuba/Dr.Jit versions, variant), and raises :class:`StaleReferenceError` when
anything changed.  Drift the fingerprint cannot see is caught by
:func:`check_sample`: a cheap fresh render z-tested against the committed one
(:func:`harness.gate.statistics.consistency_test`), raising
:class:`ReferenceDriftError`.  Both exit 1 (the gate failed), with the scene,
what differs and the regeneration command.
"""
from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path

import numpy as np

from harness.atomic import write_json
from harness.batch.store import safe_name
from harness.imageio import ImageReadError, read_exr, write_exr, write_preview
from renderers.frame import Frame
from scenes.errors import LrsmError

from .fingerprint import FINGERPRINT_KEY, fingerprint_diff, reference_fingerprint
from .statistics import consistency_test

__all__ = [
    "StaleReferenceError",
    "ReferenceDriftError",
    "MissingReferenceError",
    "SampleCheck",
    "check_sample",
    "STALE_MESSAGE",
    "PROVENANCE_FILE",
    "STORED_COMPONENTS",
    "reference_dir",
    "reference_identity",
    "load_committed",
    "frame_from_halves",
    "render_reference",
    "write_committed",
]

#: The exact text the gate fails with when a scene changed since its reference was committed.
STALE_MESSAGE = "reference is stale, run `lrsm gate --rebuild-references`"
PROVENANCE_FILE = "provenance.json"
#: Components stored as halves; ``indirect`` is derived (total - direct).
STORED_COMPONENTS = ("direct", "total")
#: Bump when the folder layout changes (an old folder then reads as stale).
LAYOUT_VERSION = 1


class StaleReferenceError(LrsmError):
    """A committed reference no longer matches its scene, the suite's size/spp/seed or the reference code.

    Exit status 1: the gate ran and found the committed data wrong (not a usage error).
    """

    exit_code = 1


class ReferenceDriftError(StaleReferenceError):
    """A fresh low-spp Mitsuba render disagrees with the committed reference beyond its noise."""


class MissingReferenceError(LrsmError):
    """A scene of the suite has no committed reference, or its files are unreadable."""


def reference_dir(root: Path, scene_name: str) -> Path:
    """``<root>/<safe scene name>``."""
    return Path(root) / safe_name(scene_name, fallback="scene")


def reference_identity(scene, *, spp: int, seed: int) -> dict:
    """What a committed reference must match to be valid for ``scene`` (loaded at the suite's size)."""
    return {
        "layout": LAYOUT_VERSION,
        "scene_hash": scene.content_hash(),
        "size": [int(scene.camera.width), int(scene.camera.height)],
        "spp": int(spp),
        "seed": int(seed),
    }


def _command_text(command: str | None) -> str:
    return f"; regenerate with `{command}`, review and commit gate/references" if command else ""


def _half_name(comp: str, h: int) -> str:
    return f"{comp}.half{h}.exr"


def frame_from_halves(halves: dict[str, tuple[np.ndarray, np.ndarray]], spp_halves: tuple[int, int], *,
                      variant: str = "") -> Frame:
    """A reference :class:`Frame` from the direct and total halves (as the Mitsuba renderer combines them)."""
    h = {c: tuple(np.asarray(x, np.float32) for x in halves[c]) for c in STORED_COMPONENTS}
    h["indirect"] = tuple(t - d for t, d in zip(h["total"], h["direct"]))
    spp = sum(spp_halves)
    w = np.asarray(spp_halves, np.float64) / spp
    images = {c: (w[0] * h[c][0].astype(np.float64) + w[1] * h[c][1]).astype(np.float32)
              for c in ("direct", "indirect", "total")}
    return Frame(images=images, renderer="mitsuba", device=variant,
                 aux={"halves": h, "spp_halves": tuple(spp_halves)})


def load_committed(root: Path, scene, *, spp: int, seed: int, variant: str | None = None,
                   command: str | None = None) -> tuple[Frame, dict]:
    """The committed reference of ``scene`` and its provenance, after checking it is not stale.

    Parameters
    ----------
    root : Path
        The committed references folder (the suite's ``references``).
    scene : scenes.model.Scene
        Loaded at the suite's resolution.
    spp, seed : int, keyword-only
        The suite's reference sampling.
    variant : str, keyword-only, optional
        The concrete Mitsuba variant a reference would be rendered with now; given, the committed
        fingerprint (:mod:`harness.gate.fingerprint`) must match the current one.
    command : str, keyword-only, optional
        The exact regeneration command for this suite, appended to the message.

    Raises
    ------
    MissingReferenceError
        No reference folder, provenance or image for the scene.
    StaleReferenceError
        The scene content hash, size, spp or seed (or, given ``variant``, the fingerprint) differ
        from the committed provenance.
    """
    folder = reference_dir(root, scene.name)
    prov_path = folder / PROVENANCE_FILE
    if not prov_path.is_file():
        raise MissingReferenceError(
            f"{prov_path}: no committed reference for scene '{scene.name}'; "
            "render it with `lrsm gate SUITE.toml --rebuild-references` and commit the folder")
    try:
        prov = json.loads(prov_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise MissingReferenceError(f"{prov_path}: unreadable provenance ({exc}); "
                                    "rebuild with `lrsm gate SUITE.toml --rebuild-references`") from exc
    want = reference_identity(scene, spp=spp, seed=seed)
    changed = [k for k in want if prov.get(k) != want[k]]
    details = [f"{k}: committed {prov.get(k)!r}, now {want[k]!r}" for k in changed]
    if variant is not None:
        details += fingerprint_diff(prov.get(FINGERPRINT_KEY), reference_fingerprint(scene, variant=variant))
    if details:
        raise StaleReferenceError(f"{STALE_MESSAGE} (scene '{scene.name}', {folder}: {'; '.join(details)})"
                                  + _command_text(command))
    halves = {}
    try:
        for c in STORED_COMPONENTS:
            halves[c] = tuple(read_exr(folder / _half_name(c, h)) for h in (0, 1))
    except ImageReadError as exc:
        raise MissingReferenceError(f"{exc}; rebuild with `lrsm gate SUITE.toml --rebuild-references`") from exc
    w, hgt = want["size"]
    for c, pair in halves.items():
        for a in pair:
            if a.shape != (hgt, w, 3):
                raise StaleReferenceError(f"{STALE_MESSAGE} (scene '{scene.name}': {c} image is "
                                          f"{a.shape[1]}x{a.shape[0]}, suite size is {w}x{hgt})")
    frame = frame_from_halves(halves, tuple(prov["spp_halves"]), variant=str(prov.get("variant", "")))
    return frame, prov


def render_reference(scene, *, spp: int, seed: int, variant: str = "auto", renderer=None) -> Frame:
    """Render a fresh Mitsuba reference of ``scene`` (at its camera's size).

    ``renderer`` reuses an existing :class:`~renderers.mitsuba.renderer.MitsubaRenderer`.
    """
    from renderers.registry import create_renderer

    own = renderer is None
    r = renderer or create_renderer("mitsuba")
    try:
        return r.render(scene, config={"spp": int(spp), "seed": int(seed), "variant": variant})
    finally:
        if own:
            r.close()


def write_committed(root: Path, scene, frame: Frame, *, spp: int, seed: int) -> dict:
    """Write ``frame`` (a fresh reference of ``scene``) as the committed reference; return its provenance."""
    from harness import provenance

    folder = reference_dir(root, scene.name)
    folder.mkdir(parents=True, exist_ok=True)
    halves = frame.aux["halves"]
    for c in STORED_COMPONENTS:
        for h in (0, 1):
            write_exr(folder / _half_name(c, h), halves[c][h])
    write_preview(folder / "total.png", frame.images["total"], scene.exposure)
    stats = {k: v for k, v in (frame.stats or {}).items() if isinstance(v, (int, float, str, bool))}
    prov = {
        **reference_identity(scene, spp=spp, seed=seed),
        FINGERPRINT_KEY: reference_fingerprint(scene, variant=frame.device),
        "scene": scene.name,
        "spp_halves": [int(s) for s in frame.aux["spp_halves"]],
        "variant": frame.device,
        "versions": provenance.package_versions(),
        "render_stats": stats,
        "created": _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0).isoformat(),
        "files": sorted(_half_name(c, h) for c in STORED_COMPONENTS for h in (0, 1)),
    }
    write_json(folder / PROVENANCE_FILE, prov)
    return prov


#: Components z-tested by :func:`check_sample` (``indirect`` is derived from the other two).
SAMPLE_COMPONENTS = ("direct", "indirect", "total")


class SampleCheck(dict):
    """Component -> :class:`~harness.gate.statistics.ConsistencyResult` of one scene's fresh sample."""

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.values())

    def describe(self) -> str:
        return "; ".join(f"{c}: {r.summary()}" + (f" FAILS ({', '.join(r.reasons)})" if not r.passed else "")
                         for c, r in self.items())


def check_sample(scene, committed: Frame, *, spp: int, seed: int, variant: str, renderer=None,
                 folder: Path | None = None, command: str | None = None) -> SampleCheck:
    """Render a cheap fresh reference of ``scene`` and z-test it against the committed one.

    Catches reference drift the fingerprint misses (a changed Mitsuba default, a depth set
    elsewhere): every component of :data:`SAMPLE_COMPONENTS` must pass
    :func:`~harness.gate.statistics.consistency_test` (per-pixel z from both images' halves;
    bounds calibrated there).  Deterministic for a given ``seed``, so the verdict repeats.

    Parameters
    ----------
    scene : scenes.model.Scene
        At the suite's size.
    committed : Frame
        From :func:`load_committed` (with ``aux['halves']``).
    spp, seed : int, keyword-only
        The sample's spp (e.g. 64) and seed (must differ from the committed reference's seed).
    variant : str, keyword-only
    renderer : MitsubaRenderer, keyword-only, optional
        Reused across scenes.

    Raises
    ------
    ReferenceDriftError
        Naming the scene, the failing components with their statistics and the regeneration command.
    """
    fresh = render_reference(scene, spp=spp, seed=seed, variant=variant, renderer=renderer)
    res = SampleCheck()
    for c in SAMPLE_COMPONENTS:
        res[c] = consistency_test(fresh.images[c], fresh.aux["halves"][c],
                                  committed.images[c], committed.aux["halves"][c])
    if not res.passed:
        where = f", {folder}" if folder is not None else ""
        raise ReferenceDriftError(
            f"{STALE_MESSAGE} (scene '{scene.name}'{where}: reference sample: the committed reference disagrees "
            f"with a fresh {spp}-spp Mitsuba render (seed {seed}) beyond its noise: {res.describe()})"
            + _command_text(command))
    return res
