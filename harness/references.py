"""On-disk cache of Mitsuba references, verified on every load.

A reference costs seconds (Cornell) to many minutes (Sponza), so it is
rendered once per distinct input and kept.  The cache key is the sha256 of
everything that changes the image: the scene content hash (mesh and texture
bytes, materials, light, camera and resolution), spp, seed, the resolved
Mitsuba variant and integrator, the Mitsuba and Dr.Jit versions, and the pass
layout of :mod:`renderers.mitsuba.renderer`.

Layout: ``<root>/<key>/`` holds ``direct.exr``, ``indirect.exr``,
``total.exr``, the halves ``half0.<component>.exr`` / ``half1.<component>.exr``
and ``provenance.json`` (scene name, content hash, spp, seed, variant,
versions, date, seconds, and the sha256 of every EXR).  An entry is built in a
temporary folder beside it and renamed into place, so a reader never sees a
half-written entry.  On load the sidecar and every file hash are checked; a
corrupt or truncated entry is removed and rendered again, never used.

The root is ``cache_dir`` when given, else ``$LRSM_CACHE/references``, else
``~/.cache/lrsm/references``.  No pickle: images are EXR, metadata JSON.
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import json
import os
import platform
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np

from renderers.frame import COMPONENTS, Frame
from scenes.errors import DiskError, LrsmError
from scenes.model import Camera, Scene

from .atomic import file_in_the_way, make_temp_dir, write_json
from .imageio import ImageReadError, read_exr, write_exr, write_preview

__all__ = [
    "CACHE_ENV",
    "CACHE_FORMAT",
    "ReferenceCacheError",
    "default_cache_dir",
    "reference_key",
    "get_reference",
    "load_entry",
    "write_reference_dir",
]

#: Environment variable naming the lrsm cache root (references live in ``$LRSM_CACHE/references``).
CACHE_ENV = "LRSM_CACHE"
#: Version of the entry layout and of the rendering recipe; bump it when either changes.
CACHE_FORMAT = 1
_PROVENANCE = "provenance.json"
_HALF_NAMES = tuple(f"half{h}.{c}" for h in (0, 1) for c in COMPONENTS)
_IMAGE_NAMES = COMPONENTS + _HALF_NAMES

_shared_renderer = None


class ReferenceCacheError(LrsmError):
    """The reference cache folder cannot be used (not writable, not a folder...)."""


def default_cache_dir() -> Path:
    """``$LRSM_CACHE/references`` if the variable is set, else ``~/.cache/lrsm/references``."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env).expanduser() / "references"
    return Path.home() / ".cache" / "lrsm" / "references"


def _versions() -> dict:
    import drjit
    import mitsuba

    return {"mitsuba": mitsuba.__version__, "drjit": drjit.__version__, "numpy": np.__version__,
            "python": platform.python_version()}


def reference_key(scene: Scene, *, spp: int, seed: int, variant: str) -> tuple[str, dict]:
    """The cache key of a reference and the JSON-able inputs it hashes.

    Parameters
    ----------
    scene : scenes.model.Scene
        Scene *with* the camera the reference is seen from (its resolution included).
    spp, seed : int, keyword-only
        Total samples per pixel and base seed.
    variant : str, keyword-only
        The resolved Mitsuba variant (not ``'auto'``).
    """
    from renderers.mitsuba.renderer import MAX_SAMPLES_PER_PASS, integrator_kind

    v = _versions()
    inputs = {
        "format": CACHE_FORMAT,
        "scene": scene.content_hash(include_camera=True),
        "camera": dataclasses.asdict(scene.camera),  # as in Scene.content_dict
        "light": dataclasses.asdict(scene.light),
        "spp": int(spp),
        "seed": int(seed),
        "variant": variant,
        "integrator": integrator_kind(scene),
        "mitsuba": v["mitsuba"],
        "drjit": v["drjit"],
        "max_samples_per_pass": MAX_SAMPLES_PER_PASS,
    }
    key = hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()
    return key, inputs


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def load_entry(entry: Path, *, key: str | None = None, shape: tuple[int, int] | None = None
               ) -> tuple[Frame, dict]:
    """Read and verify one cache entry.

    Parameters
    ----------
    entry : Path
        The entry folder.
    key : str, keyword-only, optional
        Expected cache key (checked against the sidecar).
    shape : (height, width), keyword-only, optional
        Expected image size.

    Raises
    ------
    ReferenceCacheError
        The sidecar is missing, unreadable or names another key, a file is
        missing or its sha256 differs, or an image has the wrong shape.
    """
    side = entry / _PROVENANCE
    try:
        prov = json.loads(side.read_text())
        files = prov["files"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ReferenceCacheError(f"{side}: unreadable provenance sidecar ({exc})") from exc
    if key is not None and prov.get("key") != key:
        raise ReferenceCacheError(f"{side}: entry is for key {prov.get('key')!r}, expected {key!r}")
    if not isinstance(files, dict) or set(files) != {f"{n}.exr" for n in _IMAGE_NAMES}:
        raise ReferenceCacheError(f"{side}: 'files' does not list exactly the expected EXRs")
    imgs = {}
    for name in _IMAGE_NAMES:
        p = entry / f"{name}.exr"
        if not p.is_file():
            raise ReferenceCacheError(f"{p}: missing from the cache entry")
        if _sha256(p) != files[p.name]:
            raise ReferenceCacheError(f"{p}: sha256 differs from {side} (truncated or modified)")
        try:
            imgs[name] = read_exr(p)
        except ImageReadError as exc:
            raise ReferenceCacheError(str(exc)) from exc
        if shape is not None and imgs[name].shape[:2] != tuple(shape):
            raise ReferenceCacheError(f"{p}: size {imgs[name].shape[:2]} differs from the expected {tuple(shape)}")
    frame = Frame(
        images={c: imgs[c] for c in COMPONENTS},
        timings_ms=dict(prov.get("timings_ms", {})),
        config=dict(prov.get("config", {})),
        renderer="mitsuba",
        device=prov.get("variant", ""),
        aux={"halves": {c: (imgs[f"half0.{c}"], imgs[f"half1.{c}"]) for c in COMPONENTS},
             "spp_halves": tuple(prov.get("spp_halves", ()))},
        stats=dict(prov.get("stats", {})),
    )
    return frame, prov


def _write_entry(root: Path, key: str, inputs: dict, scene: Scene, frame: Frame) -> dict:
    """Write ``frame`` as entry ``root/key`` (temp folder + rename); return its provenance."""
    root.mkdir(parents=True, exist_ok=True)
    tmp = make_temp_dir(root, prefix=f".{key[:16]}.")  # mode 0o777 less the umask, not mkdtemp's 0700
    try:
        images = dict(frame.images)
        for h in (0, 1):
            for c in COMPONENTS:
                images[f"half{h}.{c}"] = frame.aux["halves"][c][h]
        files = {}
        for name in _IMAGE_NAMES:
            p = tmp / f"{name}.exr"
            write_exr(p, images[name])
            files[p.name] = _sha256(p)
        prov = {
            "key": key,
            "format": CACHE_FORMAT,
            "scene": scene.name,
            "scene_source": str(scene.source) if scene.source else None,
            "content_hash": inputs["scene"],
            "resolution": [scene.camera.width, scene.camera.height],
            "camera": inputs["camera"],
            "light": inputs["light"],
            "spp": inputs["spp"],
            "seed": inputs["seed"],
            "variant": inputs["variant"],
            "integrator": inputs["integrator"],
            "spp_halves": list(frame.aux.get("spp_halves", ())),
            "versions": _versions(),
            "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "seconds": float(frame.stats.get("seconds", frame.total_ms / 1e3)),
            "timings_ms": frame.timings_ms,
            "config": frame.config,
            "stats": frame.stats,
            "files": files,
        }
        write_json(tmp / _PROVENANCE, prov)
        final = root / key
        try:
            os.rename(tmp, final)
        except OSError:
            if not (final / _PROVENANCE).is_file():  # not a concurrent writer's finished entry
                raise
            shutil.rmtree(tmp, ignore_errors=True)  # another process finished the same entry first
        return prov
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _check_leak_scene(scene: Scene, frame: Frame) -> None:
    """A leak scene's declared zero region must be dark in its reference (raises LeakSceneError)."""
    if getattr(scene, "leak", None) is not None:
        from scenes.leak import check_reference

        check_reference(scene, frame.images["indirect"])


def get_reference(scene: Scene, *, spp: int, seed: int = 0, variant: str = "auto", camera: Camera | None = None,
                  cache_dir: Path | str | None = None, use_cache: bool = True,
                  progress: Callable[[float], None] | None = None, renderer=None,
                  check_leak: bool = True) -> tuple[Frame, dict, bool]:
    """The Mitsuba reference of ``scene``, from the cache when a verified entry exists.

    Parameters
    ----------
    scene : scenes.model.Scene
        The scene; its camera (and resolution) is the view unless ``camera`` is given.
    spp : int, keyword-only
        Samples per pixel in all (>= 2; split into two halves).
    seed : int, keyword-only
        Base seed (>= 0).
    variant : str, keyword-only
        ``'auto'`` or a Mitsuba variant (see :func:`renderers.mitsuba.variant.choose_variant`).
    camera : Camera, keyword-only, optional
        View to render instead of ``scene.camera``.
    cache_dir : path, keyword-only, optional
        Cache root; default :func:`default_cache_dir`.
    use_cache : bool, keyword-only
        ``False`` renders without reading or writing the cache.
    progress : callable, keyword-only, optional
        Called with the fraction done while rendering (not called on a hit).
    renderer : MitsubaRenderer, keyword-only, optional
        Renderer to reuse (its built-scene cache); default a shared instance.
    check_leak : bool, keyword-only
        Check a leak scene's declared zero region against the reference's indirect light (raises
        :class:`scenes.leak.LeakSceneError`, before caching); ``False`` for callers that do not use the
        indirect light (``lrsm parity`` compares direct light only). A cache hit is checked again by
        every caller that asks.

    Returns
    -------
    (frame, provenance, hit) : (Frame, dict, bool)
        ``hit`` is True when the frame came from the cache without rendering.
    """
    from renderers.mitsuba.renderer import MitsubaConfig, MitsubaRenderer
    from renderers.mitsuba.variant import choose_variant

    global _shared_renderer
    if camera is not None:
        scene = scene.with_camera(camera)
    cfg = MitsubaConfig.from_mapping({"spp": spp, "seed": seed, "variant": variant}, source="reference")
    resolved, _note = choose_variant(cfg.variant)
    key, inputs = reference_key(scene, spp=cfg.spp, seed=cfg.seed, variant=resolved)
    root = Path(cache_dir).expanduser() if cache_dir is not None else default_cache_dir()
    blocker = file_in_the_way(root)  # $LRSM_CACHE naming a file: found before rendering
    if blocker is not None:
        via = f" (${CACHE_ENV}={os.environ[CACHE_ENV]})" if os.environ.get(CACHE_ENV) and cache_dir is None else ""
        raise ReferenceCacheError(f"{root}{via}: the reference cache path is not a folder ({blocker} is a file) "
                                  f"(fix: pass another cache folder or set {CACHE_ENV} to a folder)")
    entry = root / key
    if use_cache and entry.exists():
        try:
            frame, prov = load_entry(entry, key=key, shape=(scene.camera.height, scene.camera.width))
            if check_leak:
                _check_leak_scene(scene, frame)
            return frame, prov, True
        except ReferenceCacheError:
            shutil.rmtree(entry, ignore_errors=True)  # corrupt: never used, rendered again below
    if renderer is None:
        if _shared_renderer is None:
            _shared_renderer = MitsubaRenderer()
        renderer = _shared_renderer
    frame = renderer.render(scene, scene.camera, cfg.replace(variant=resolved), progress=progress)
    if check_leak:
        _check_leak_scene(scene, frame)  # before caching: a wrong leak scene leaves no entry behind
    if not use_cache:
        prov = {"key": key, "scene": scene.name, "content_hash": inputs["scene"], "spp": cfg.spp, "seed": cfg.seed,
                "variant": resolved, "integrator": inputs["integrator"], "versions": _versions(),
                "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
                "seconds": float(frame.stats["seconds"]), "resolution": [scene.camera.width, scene.camera.height],
                "spp_halves": list(frame.aux["spp_halves"]), "stats": frame.stats, "cached": False}
        return frame, prov, False
    try:
        prov = _write_entry(root, key, inputs, scene, frame)
    except DiskError:
        raise  # full / read-only / forbidden: names the file, exit status 3
    except OSError as exc:
        from harness.atomic import disk_error

        err = disk_error(exc, root / key)
        if err is not None:
            raise err from exc
        raise ReferenceCacheError(f"{root}: cannot write the reference cache ({exc}) "
                                  f"(fix: make it writable, or pass another folder / set {CACHE_ENV})") from exc
    return frame, prov, False


def write_reference_dir(out_dir: Path | str, frame: Frame, provenance: dict, *, exposure: float = 1.0,
                        previews: bool = True) -> dict[str, Path]:
    """Export a reference: ``<component>.exr``, ``<component>.png`` previews, the halves
    ``half0.<component>.exr`` / ``half1.<component>.exr`` (when the frame has them) and ``provenance.json``.

    Parameters
    ----------
    out_dir : path
        Folder to write into (created).
    frame : Frame
        A reference frame (direct, indirect, total).
    provenance : dict
        Its provenance; the sha256 of the EXRs written here is added as ``exported_files``.
    exposure : float, keyword-only
        Exposure (multiplier, > 0) for the PNG previews (:func:`harness.tonemap.tonemap`).
    previews : bool, keyword-only
        Write the PNG previews.

    Returns
    -------
    dict
        File label -> path of everything written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    hashes = {}
    for c in COMPONENTS:
        p = out / f"{c}.exr"
        write_exr(p, frame.images[c])
        written[f"{c}.exr"] = p
        hashes[p.name] = _sha256(p)
        if previews:
            q = out / f"{c}.png"
            write_preview(q, frame.images[c], exposure)
            written[f"{c}.png"] = q
    for c, pair in ((frame.aux or {}).get("halves") or {}).items():
        for h, img in enumerate(pair):  # the halves give `lrsm compare` its noise floors
            p = out / f"half{h}.{c}.exr"
            write_exr(p, img)
            written[p.name] = p
            hashes[p.name] = _sha256(p)
    prov = dict(provenance)
    if (frame.aux or {}).get("spp_halves") is not None:
        prov.setdefault("spp_halves", [float(x) for x in frame.aux["spp_halves"]])
    prov["exported_files"] = hashes
    prov["preview_exposure"] = exposure
    p = out / _PROVENANCE
    write_json(p, prov)
    written[_PROVENANCE] = p
    return written
