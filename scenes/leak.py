"""Leak scenes: a region whose true one-bounce light is zero because of indirect visibility alone.

A scene file may carry a ``[leak]`` table (see ``scenes/data/leak-*.toml``)::

    [leak]
    occluder = ["wall"]          # shapes removed in the "without occluder" variant
    zero_tolerance = 0.02        # reference zero-region light / lit-region light must stay below this

    [[leak.zero]]                # pixels whose first visible surface lies in this world box ...
    min = [0.95, 0.05, -0.9]
    max = [1.05, 0.75, 0.9]
    shape = "receiver"           # ... and belongs to this shape (optional)

    [[leak.lit]]                 # the region the zero region is compared with (true light > 0)
    min = [-3.05, 0.05, -0.9]
    max = [-2.95, 0.75, 0.9]
    shape = "lit-receiver"

The zero region is declared *zero* in the reference's **indirect** image: the
occluder shadows none of it directly (removing the occluder changes only
indirect light there), and every lit surface it could see is behind the
occluder.  :func:`check_reference` enforces that on a rendered reference and
raises :class:`LeakSceneError` naming the scene and the measured light when
the declaration is wrong (a bad scene must not silently score techniques).

Region masks come from :func:`region_masks`: the camera's primary rays (pixel
centres, row 0 at the top, as every renderer writes its Frame) are cast
against the scene's triangles in numpy; a pixel belongs to a region when its
nearest hit lies inside one of the region's boxes (and on the named shape).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .errors import SceneError, suggest

__all__ = ["LeakBox", "LeakSpec", "LeakSceneError", "parse_leak", "without_occluder", "first_hits", "region_masks",
           "check_reference", "DEFAULT_ZERO_TOLERANCE"]

_LEAK = {"occluder", "zero", "lit", "zero_tolerance"}
_BOX = {"min", "max", "shape"}

#: Default bound on the reference's mean indirect luminance in the zero region relative to its
#: lit region: 2 % is above the Monte Carlo noise of a 64-spp reference in a truly dark region
#: (no path reaches it, so the noise there is exactly 0) and far below any real light path.
DEFAULT_ZERO_TOLERANCE = 0.02


class LeakSceneError(SceneError):
    """A leak scene's declared zero region is lit in the reference, or a region is empty."""


@dataclass(frozen=True)
class LeakBox:
    """Axis-aligned world box (``lo`` <= p <= ``hi``), optionally restricted to one shape."""

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    shape: str | None = None


@dataclass(frozen=True)
class LeakSpec:
    """The ``[leak]`` table of a scene file."""

    occluder: tuple[str, ...]
    zero: tuple[LeakBox, ...]
    lit: tuple[LeakBox, ...]
    zero_tolerance: float = DEFAULT_ZERO_TOLERANCE


def _boxes(r, t, key: str, shape_names: set[str]) -> tuple[LeakBox, ...]:
    if not isinstance(t, list) or not t:
        raise r.err(key, "expected a non-empty array of [[%s]] tables with min and max" % key)
    out = []
    for i, b in enumerate(t):
        k = f"{key}[{i}]"
        r.check_keys(b, _BOX, k)
        lo = r.vec3(r.require(b, "min", k), k + ".min")
        hi = r.vec3(r.require(b, "max", k), k + ".max")
        if any(a >= c for a, c in zip(lo, hi)):
            raise r.err(k, f"box min {lo} is not below max {hi} on every axis", "give min < max per axis")
        shape = b.get("shape")
        if shape is not None:
            shape = r.string(shape, k + ".shape")
            if shape not in shape_names:
                raise r.err(k + ".shape", f"unknown shape '{shape}'{suggest(shape, shape_names)}",
                            f"use one of {', '.join(sorted(shape_names))}")
        out.append(LeakBox(lo=lo, hi=hi, shape=shape))
    return tuple(out)


def parse_leak(r, t: dict, scene):
    """Validate a ``[leak]`` table (``r`` is the loader's reader) and attach it to ``scene``."""
    r.check_keys(t, _LEAK, "leak")
    names = {m.name for m in scene.meshes}
    occ = r.require(t, "occluder", "leak")
    if not isinstance(occ, list) or not occ or not all(isinstance(s, str) for s in occ):
        raise r.err("leak.occluder", f"expected a non-empty list of shape names, got {occ!r}")
    for s in occ:
        if s not in names:
            raise r.err("leak.occluder", f"unknown shape '{s}'{suggest(s, names)}",
                        f"use one of {', '.join(sorted(names))}")
    zero = _boxes(r, r.require(t, "zero", "leak"), "leak.zero", names)
    lit = _boxes(r, r.require(t, "lit", "leak"), "leak.lit", names)
    tol = r.number(t.get("zero_tolerance", DEFAULT_ZERO_TOLERANCE), "leak.zero_tolerance", lo=0, hi=1,
                   lo_open=True)
    spec = LeakSpec(occluder=tuple(occ), zero=zero, lit=lit, zero_tolerance=tol)
    return dataclasses.replace(scene, leak=spec)


def without_occluder(scene):
    """The paired scene with the ``[leak]`` occluder shapes removed (name ``<name>-without-occluder``).

    It carries no ``[leak]`` table (its "zero" region is lit); its regions are the leak scene's, same view.
    """
    if scene.leak is None:
        raise ValueError(f"scene '{scene.name}' has no [leak] table")
    keep = tuple(m for m in scene.meshes if m.name not in scene.leak.occluder)
    return dataclasses.replace(scene, name=f"{scene.name}-without-occluder", meshes=keep,
                               leak=None)


def _first_hit(scene, dirs: np.ndarray, origin: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nearest hit distance (inf for a miss) and mesh index (-1) per ray (Moller-Trumbore, numpy)."""
    d = dirs.reshape(-1, 3)
    best = np.full(len(d), np.inf)
    which = np.full(len(d), -1, dtype=np.int64)
    for mi, mesh in enumerate(scene.meshes):
        p = mesh.positions.astype(np.float64)
        f = mesh.faces
        for tri in range(0, len(f), 256):  # chunks keep the (rays, tris) arrays small
            ff = f[tri:tri + 256]
            v0, e1, e2 = p[ff[:, 0]], p[ff[:, 1]] - p[ff[:, 0]], p[ff[:, 2]] - p[ff[:, 0]]
            pv = np.cross(d[:, None, :], e2[None])
            det = np.einsum("tk,rtk->rt", e1, pv)
            ok = np.abs(det) > 1e-12
            inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
            tv = origin[None, None, :] - v0[None]
            u = np.einsum("rtk,rtk->rt", tv, pv) * inv
            qv = np.cross(tv, e1[None])
            v = np.einsum("rk,rtk->rt", d, qv) * inv
            t = np.einsum("tk,rtk->rt", e2, qv) * inv
            hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-6)
            t = np.where(hit, t, np.inf)
            tmin = t.min(axis=1)
            closer = tmin < best
            best = np.where(closer, tmin, best)
            which = np.where(closer, mi, which)
    return best, which


def _mask(boxes, pts: np.ndarray, which: np.ndarray, names: list[str]) -> np.ndarray:
    m = np.zeros(len(pts), dtype=bool)
    for b in boxes:
        inside = np.all((pts >= np.asarray(b.lo)) & (pts <= np.asarray(b.hi)), axis=1)
        if b.shape is not None:
            inside &= which == names.index(b.shape)
        m |= inside
    return m


def first_hits(scene, camera=None) -> tuple[np.ndarray, np.ndarray]:
    """World point (H, W, 3; NaN for a miss) and mesh index (H, W; -1 for a miss) of every pixel.

    The pixel convention is the renderers' (``Camera.primary_rays``: pixel centres, row 0 at the
    top, column 0 on the left); :func:`region_masks` selects regions from these points.
    """
    cam = camera if camera is not None else scene.camera
    dirs, origin = cam.primary_rays()
    t, which = _first_hit(scene, dirs, origin)
    pts = origin[None, :] + dirs.reshape(-1, 3) * np.where(np.isfinite(t), t, np.nan)[:, None]
    return pts.reshape(cam.height, cam.width, 3), which.reshape(cam.height, cam.width)


def region_masks(scene, camera=None) -> tuple[np.ndarray, np.ndarray]:
    """Boolean (H, W) masks of the zero and lit regions as seen by ``camera`` (default the scene's).

    Raises
    ------
    LeakSceneError
        When a region covers no pixel at this view (the boxes miss what the camera sees).
    """
    if scene.leak is None:
        raise ValueError(f"scene '{scene.name}' has no [leak] table")
    cam = camera if camera is not None else scene.camera
    pts, which = first_hits(scene, cam)
    pts, which = pts.reshape(-1, 3), which.reshape(-1)
    names = [m.name for m in scene.meshes]
    hitm = which >= 0
    pts = np.where(hitm[:, None], pts, 0.0)  # misses (NaN) never fall in a box: hitm drops them below
    masks = []
    for key, boxes in (("zero", scene.leak.zero), ("lit", scene.leak.lit)):
        m = _mask(boxes, pts, which, names) & hitm
        if not m.any():
            raise LeakSceneError(scene.source or scene.name, f"leak.{key}",
                                 f"the {key} region covers no pixel at {cam.width}x{cam.height}",
                                 "move its boxes onto surfaces the camera sees")
        masks.append(m.reshape(cam.height, cam.width))
    return masks[0], masks[1]


def _lum(img: np.ndarray) -> np.ndarray:
    a = np.asarray(img, dtype=np.float64)
    return 0.2126 * a[..., 0] + 0.7152 * a[..., 1] + 0.0722 * a[..., 2]


def check_reference(scene, indirect: np.ndarray) -> dict:
    """Check a reference's indirect image against the scene's declared zero region.

    Parameters
    ----------
    scene : Scene
        A scene with a ``[leak]`` table; its camera is the reference's view.
    indirect : numpy.ndarray
        The reference's linear indirect radiance (H, W, 3).

    Returns
    -------
    dict
        ``zero_mean``, ``lit_mean`` (mean indirect luminance, radiance units) and ``ratio`` = zero / lit.

    Raises
    ------
    LeakSceneError
        When ``ratio`` exceeds the scene's ``leak.zero_tolerance`` (the declared zero region is lit:
        the scene is wrong), or the lit region is dark.
    """
    zero, lit = region_masks(scene)
    y = _lum(indirect)
    if y.shape != zero.shape:
        raise ValueError(f"indirect image {y.shape} does not match the scene's view {zero.shape}")
    zm, lm = float(y[zero].mean()), float(y[lit].mean())
    where = scene.source or scene.name
    if not lm > 0:
        raise LeakSceneError(where, "leak.lit", f"scene '{scene.name}': the reference has no indirect light in "
                             f"the declared lit region (mean {lm:.3g})", "move the lit boxes onto a lit surface")
    ratio = zm / lm
    if ratio > scene.leak.zero_tolerance:
        raise LeakSceneError(where, "leak.zero",
                             f"scene '{scene.name}': the declared zero region is not dark in the Mitsuba reference: "
                             f"mean indirect luminance {zm:.4g} = {ratio:.2%} of the lit region's {lm:.4g} "
                             f"(tolerance {scene.leak.zero_tolerance:.2%})",
                             "move the zero boxes where no lit surface is visible, or make the occluder block it")
    return {"zero_mean": zm, "lit_mean": lm, "ratio": ratio}
