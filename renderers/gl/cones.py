"""Diffuse cone sets shared by the cone-based gathers (VCT, LRSM): directions, cosine weights, aperture.

A cone set covers the hemisphere around a surface normal with ``n`` cones.
Directions are given in the *tangent frame* (``z`` = surface normal) and are
turned into world space on the GPU by ``coneDirection`` in
``renderers/gl/glsl/cones.glsl`` (the same tangent frame for every technique,
so VCT and LRSM can be compared cone for cone).

Arrangements
------------
``'rings'``
    One cone along the normal plus rings of equal azimuthal spacing.  The
    ring polar angles split the hemisphere into bands of equal cosine measure
    (the cosine measure of the cap ``theta < t`` is ``sin^2 t``): ``n = 5``
    and ``n = 9`` use one ring of 4 / 8 cones, ``n = 16`` two rings of 5 and
    10 (the outer ring rotated half a step).
    ``n = 6`` is one ring of 5.
``'fibonacci'``
    A cosine-distributed spherical Fibonacci set: cone ``k`` is at
    ``sin^2 theta = (k + 0.5) / n`` and azimuth ``k * golden_angle``.
``'vxgi'``
    The diffuse set of the public voxel cone tracers (compix/VoxelConeTracingGI,
    Friduric/voxel-cone-tracing and the demos derived from them): one cone along
    the normal and ``n - 1`` at 60 deg from it, equally spaced in azimuth, each
    of half-angle 30 deg (aperture ``tan = 0.577``), with the published weights
    ``pi/4`` and ``3 pi/20`` (divided by ``pi``: 0.25 and 0.15 for ``n = 6``):
    the normal cone stands for the cap ``theta < 30 deg`` (``sin^2 30 deg = 1/4``)
    and the others share the rest equally.  These are not the cones' Voronoi
    cells (0.277 / 0.144 for ``n = 6``).

Weights
-------
``weights[k]`` (``'vxgi'``: see above) is the cosine-weighted solid angle of cone ``k``'s Voronoi cell
on the hemisphere divided by ``pi``, i.e. the fraction of irradiance the cone
stands for, so ``sum(weights) == 1`` and, for a gathered incoming radiance
``L_k`` per cone, ``E = pi * sum_k weights[k] * L_k`` and diffuse outgoing
radiance is ``albedo * sum_k weights[k] * L_k``.  The cells are computed
numerically on a fixed dense grid (deterministic, cached per set).

Aperture
--------
Every cone of a ``rings`` or ``fibonacci`` set has the half-angle ``acos(1 - 1/n)``: then
``n`` cones of solid angle ``2 pi (1 - cos a)`` add up to the hemisphere's ``2 pi`` sr
(``n = 5``: 36.9 deg, ``n = 6``: 33.6 deg, ``n = 9``: 27.3 deg, ``n = 16``: 20.4 deg); a ``vxgi``
set keeps its published 30 deg.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["CONE_COUNTS", "ARRANGEMENTS", "ConeSet", "cone_set", "tangent_frame", "MAX_CONES", "VXGI_POLAR",
           "VXGI_HALF_ANGLE"]

#: Cone counts offered by every cone-based technique.
CONE_COUNTS = (5, 6, 9, 16)
#: Cone arrangements offered by every cone-based technique.
ARRANGEMENTS = ("rings", "fibonacci", "vxgi")
#: Polar angle and half-angle of the ``vxgi`` set's side cones (the public implementations' 60 deg and 30 deg).
VXGI_POLAR = math.radians(60.0)
VXGI_HALF_ANGLE = math.radians(30.0)
#: Size of the uniform array in cones.glsl (must match ``MAX_CONES`` there).
MAX_CONES = 16
#: Resolution (polar x azimuth) of the grid the Voronoi cell weights are integrated on.
_WEIGHT_GRID = (256, 1024)
#: Golden angle in radians (Fibonacci azimuth step).
_GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))


@dataclass(frozen=True)
class ConeSet:
    """A hemisphere cone set in the tangent frame.

    Attributes
    ----------
    n : int
        Number of cones (one of :data:`CONE_COUNTS`).
    arrangement : str
        One of :data:`ARRANGEMENTS`.
    directions : ndarray, float32 (n, 3)
        Unit directions, ``z`` = surface normal, ``z > 0``.
    weights : ndarray, float32 (n,)
        Cosine weight of each cone (fraction of irradiance), sums to 1.
    half_angle : float
        Cone half-angle in radians: ``acos(1 - 1/n)``, or :data:`VXGI_HALF_ANGLE` for ``'vxgi'``.
    """

    n: int
    arrangement: str
    directions: np.ndarray
    weights: np.ndarray
    half_angle: float

    @property
    def tan_half_angle(self) -> float:
        """``tan(half_angle)``: cone diameter per unit distance is twice this."""
        return math.tan(self.half_angle)

    def uniform_array(self) -> np.ndarray:
        """float32 (MAX_CONES, 4): ``xyz`` direction, ``w`` weight, zero-padded (for ``u_cones``)."""
        a = np.zeros((MAX_CONES, 4), np.float32)
        a[: self.n, :3] = self.directions
        a[: self.n, 3] = self.weights
        return a


def _sph(theta, phi) -> np.ndarray:
    st = np.sin(theta)
    return np.stack([st * np.cos(phi), st * np.sin(phi), np.cos(theta)], axis=-1)


def _ring_directions(n: int) -> np.ndarray:
    rings = {5: (4,), 6: (5,), 9: (8,), 16: (5, 10)}[n]
    dirs = [np.array([0.0, 0.0, 1.0])]
    bound = 1.0 / n  # sin^2 of the centre cell's boundary (equal cosine measure per cone)
    for i, m in enumerate(rings):
        upper = bound + m / n
        theta = math.asin(math.sqrt(0.5 * (bound + upper)))
        offset = 0.5 * i  # rotate successive rings by half an azimuth step
        for k in range(m):
            dirs.append(_sph(theta, 2.0 * math.pi * (k + offset) / m))
        bound = upper
    return np.asarray(dirs)


def _fibonacci_directions(n: int) -> np.ndarray:
    k = np.arange(n, dtype=np.float64)
    theta = np.arcsin(np.sqrt((k + 0.5) / n))
    return _sph(theta, k * _GOLDEN_ANGLE)


def _vxgi_directions(n: int) -> np.ndarray:
    side = [_sph(VXGI_POLAR, 2.0 * math.pi * k / (n - 1)) for k in range(n - 1)]
    return np.asarray([np.array([0.0, 0.0, 1.0])] + side)


def _cell_weights(dirs: np.ndarray) -> np.ndarray:
    nt, nphi = _WEIGHT_GRID
    theta = (np.arange(nt) + 0.5) / nt * (math.pi / 2)
    phi = (np.arange(nphi) + 0.5) / nphi * (2 * math.pi)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    w = (np.cos(t) * np.sin(t)).ravel()  # cos(theta) * dOmega / (dtheta dphi)
    v = _sph(t, p).reshape(-1, 3)
    owner = np.argmax(v @ dirs.T, axis=1)
    cell = np.bincount(owner, weights=w, minlength=len(dirs))
    return cell / cell.sum()


@functools.lru_cache(maxsize=None)
def _cached(n: int, arrangement: str) -> ConeSet:
    dirs = {"rings": _ring_directions, "fibonacci": _fibonacci_directions, "vxgi": _vxgi_directions}[arrangement](n)
    dirs = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
    if arrangement == "vxgi":
        # the published weights: the normal cone stands for the cap up to the bisector of the normal and the
        # ring (theta < 30 deg, cosine measure sin^2 = 1/4), the ring shares the rest; the published aperture
        cap = math.sin(0.5 * VXGI_POLAR) ** 2
        weights = np.array([cap] + [(1.0 - cap) / (n - 1)] * (n - 1))
        half = VXGI_HALF_ANGLE
    else:
        weights = _cell_weights(dirs)
        half = math.acos(1.0 - 1.0 / n)
    d32, w32 = dirs.astype(np.float32), weights.astype(np.float32)
    d32.setflags(write=False)
    w32.setflags(write=False)
    return ConeSet(n, arrangement, d32, w32, half)


def cone_set(n: int, arrangement: str = "rings") -> ConeSet:
    """The cone set of ``n`` cones (one of :data:`CONE_COUNTS`) in ``arrangement`` (:data:`ARRANGEMENTS`).

    Raises
    ------
    ValueError
        For an unsupported ``n`` or arrangement (configs validate these first, as knobs).
    """
    if n not in CONE_COUNTS:
        raise ValueError(f"cone count must be one of {CONE_COUNTS}, got {n}")
    if arrangement not in ARRANGEMENTS:
        raise ValueError(f"cone arrangement must be one of {ARRANGEMENTS}, got {arrangement!r}")
    return _cached(int(n), str(arrangement))


def tangent_frame(normal) -> np.ndarray:
    """(3, 3) matrix whose columns are tangent, bitangent, normal: the exact twin of ``tangentFrame`` in cones.glsl.

    ``world = tangent_frame(n) @ local``.
    """
    n = np.asarray(normal, dtype=np.float64)
    n = n / np.linalg.norm(n)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t = np.cross(helper, n)
    t /= np.linalg.norm(t)
    b = np.cross(n, t)
    return np.stack([t, b, n], axis=1)
