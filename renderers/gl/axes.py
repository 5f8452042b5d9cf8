"""The axes of a scene's own box frame (a "Manhattan frame"): the rotation that lines its surfaces up best.

LRSM's facing textures (and VCT's anisotropic voxels) split each surface's projected area over three
axes and both signs.  Seen along a cone direction ``d`` a plane of normal ``n`` covers ``|d . n|`` of its
area, but the split gives ``sum_i max(-d_i n_i, 0)``, which is exact only when every component of ``n``
has the sign ``-d`` has along it: for walls on the axes always, for a tilted wall not (it even counts part
of a wall that faces away).  Measured (bench/orientation.py, Cornell turned 20 degrees about (0.6, 0.7,
0.2)): LRSM's mean indirect 0.96x -> 1.24x Mitsuba's.  Splitting along the scene's own axes instead of the
world's makes a box scene's walls axis-aligned again wherever it stands.

:func:`scene_axes` finds that frame from the triangles' area-weighted normals: candidates from pairs of
near-orthogonal dominant normal directions (and from each one alone, completed by the world axis most
orthogonal to it), refined by averaging the normals near each axis, scored by
the mean L1 norm of the rotated normals (1 when every surface lies on an axis, up to sqrt(3)).  The world
frame is kept (the identity, so images are bit for bit unchanged) unless a candidate lowers that score by
more than :data:`KEEP_WORLD_GAIN`.
"""
from __future__ import annotations

import numpy as np

__all__ = ["scene_axes", "axes_score", "SceneAxesCache", "KEEP_WORLD_GAIN", "AXES_CHOICES"]

#: Values of the knobs that choose these axes (LRSM ``facing_axes``, VCT ``grid_axes``).
AXES_CHOICES = ("world", "scene")
#: Smallest drop of the area-weighted mean L1 norm (world frame -> candidate) that replaces the world frame.
KEEP_WORLD_GAIN = 0.01
#: Peaks of the normal histogram tried as axes, and the largest |cos| between two axes of one candidate.
_PEAKS = 8
_ORTHO_COS = 0.2
#: Normals within this angle of an axis refine it (degrees), and refinement rounds.
_REFINE_DEG = 15.0
_REFINE_ROUNDS = 4
#: Largest triangles that build the direction histogram and refine the axes (all of them score).
_HIST_TRIANGLES = 20_000


def _normals_areas(scene) -> tuple[np.ndarray, np.ndarray]:
    ns, ar = [], []
    for m in scene.meshes:
        p = np.asarray(m.positions, np.float64)
        f = np.asarray(m.faces, np.int64)
        if not len(f):
            continue
        c = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])
        a = np.linalg.norm(c, axis=1)
        ok = a > 0
        ns.append(c[ok] / a[ok, None])
        ar.append(0.5 * a[ok])
    if not ns:
        return np.zeros((0, 3)), np.zeros(0)
    return np.concatenate(ns), np.concatenate(ar)


def axes_score(rotation: np.ndarray, normals: np.ndarray, areas: np.ndarray) -> float:
    """Area-weighted mean of ``||R n||_1`` (1: every normal on an axis of ``R``'s frame; up to sqrt(3))."""
    if not len(areas):
        return 1.0
    return float((np.abs(normals @ np.asarray(rotation, np.float64).T).sum(axis=1) * areas).sum() / areas.sum())


def _frame(a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    a = a / np.linalg.norm(a)
    b = b - a * (a @ b)
    nb = np.linalg.norm(b)
    if nb < 1e-6:
        return None
    b = b / nb
    return np.stack([a, b, np.cross(a, b)])


def _refine(r: np.ndarray, normals: np.ndarray, areas: np.ndarray) -> np.ndarray:
    cos_max = np.cos(np.radians(_REFINE_DEG))
    for _ in range(_REFINE_ROUNDS):
        proj = normals @ r.T                      # (N, 3): cosines with each axis
        axes = []
        for i in range(3):
            near = np.abs(proj[:, i]) >= cos_max
            if not near.any():
                axes.append(r[i])
                continue
            w = areas[near] * np.sign(proj[near, i])
            axes.append((normals[near] * w[:, None]).sum(axis=0))
        f = _frame(axes[0], axes[1])
        if f is None:
            break
        r = f
    return r


def scene_axes(scene) -> np.ndarray:
    """The 3x3 rotation whose rows are the scene frame's axes in world coordinates (``R @ n_world`` gives a
    normal in that frame); the identity when the world frame is as good (see the module docstring).

    Parameters
    ----------
    scene : scenes.model.Scene

    Returns
    -------
    numpy.ndarray
        (3, 3) float64, orthonormal, determinant +1.
    """
    normals, areas = _normals_areas(scene)
    eye = np.eye(3)
    if len(areas) < 2:
        return eye
    world = axes_score(eye, normals, areas)
    # dominant directions: the area-weighted normals' sign-agnostic histogram over a Fibonacci sphere
    k = 600  # ~4 degrees apart: a peak only seeds the refinement below
    i = np.arange(k) + 0.5
    phi, z = np.pi * (1 + 5 ** 0.5) * i, 1 - i / k          # upper hemisphere: n and -n are one direction
    dirs = np.stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z], axis=1)
    # the largest triangles carry the directions (Sponza: 262k triangles, 11 s for all; its largest 20k: 0.4 s)
    big = np.argsort(areas)[-_HIST_TRIANGLES:] if len(areas) > _HIST_TRIANGLES else slice(None)
    hn, ha = normals[big], areas[big]
    hist = np.bincount(np.argmax(np.abs(hn @ dirs.T), axis=1), weights=ha, minlength=k)
    peaks: list[np.ndarray] = []
    for j in np.argsort(hist)[::-1]:
        if hist[j] <= 0 or len(peaks) >= _PEAKS:
            break
        if all(abs(dirs[j] @ p) < np.cos(np.radians(10.0)) for p in peaks):
            peaks.append(dirs[j])
    best, best_score = eye, axes_score(eye, hn, ha)
    # pairs of near-orthogonal peaks, and each peak alone completed by the world axis most orthogonal to it
    # (a scene with one dominant direction, e.g. a single tilted floor, has no orthogonal pair)
    pairs = [(peaks[a], peaks[b]) for a in range(len(peaks)) for b in range(a + 1, len(peaks))
             if abs(peaks[a] @ peaks[b]) <= _ORTHO_COS]
    pairs += [(p, eye[int(np.argmin(np.abs(p)))]) for p in peaks]
    for pa, pb in pairs:
        f = _frame(pa, pb)
        if f is None:
            continue
        f = _refine(f, hn, ha)
        s = axes_score(f, hn, ha)  # candidates compete on the largest triangles; the winner on all below
        if s < best_score:
            best, best_score = f, s
    if best is eye or world - axes_score(best, normals, areas) <= KEEP_WORLD_GAIN:
        return eye
    if np.linalg.det(best) < 0:
        best = best * np.array([[1.0], [1.0], [-1.0]])
    return best


class SceneAxesCache:
    """:func:`scene_axes` of the latest scene, kept while its meshes' arrays are the same objects (a Scene
    copy with another camera or light shares them; ``content_hash()`` would cost 0.24 s per frame on
    Sponza, the frame itself 0.28 s once)."""

    def __init__(self):
        self._meshes: tuple = ()
        self._frame = None

    def get(self, scene) -> np.ndarray:
        m = tuple(scene.meshes)
        if self._frame is None or len(m) != len(self._meshes) or any(
                a.positions is not b.positions or a.faces is not b.faces for a, b in zip(m, self._meshes)):
            self._meshes, self._frame = m, scene_axes(scene)
        return self._frame
