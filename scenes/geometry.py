"""Analytic primitives (Mitsuba's ``rectangle`` and ``cube``) and affine transforms.

The primitives are tessellated exactly as Mitsuba defines them: a rectangle is
``[-1, 1]^2`` in the z = 0 plane with normal +Z; a cube is ``[-1, 1]^3`` with
flat outward normals.  ``to_world`` is a list of steps applied in order, each
``{translate = [x, y, z]}``, ``{rotate = [ax, ay, az, degrees]}`` or
``{scale = s | [sx, sy, sz]}`` -- the same composition as Mitsuba's
``T.translate(...) @ T.rotate(...) @ T.scale(...)`` read right to left.
"""
from __future__ import annotations

import numpy as np

__all__ = ["rectangle", "cube", "translate", "rotate", "scale", "compose"]


def translate(v) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = v
    return m


def scale(s) -> np.ndarray:
    s = np.broadcast_to(np.asarray(s, dtype=np.float64), (3,))
    return np.diag([s[0], s[1], s[2], 1.0])


def rotate(axis, degrees: float) -> np.ndarray:
    """Rotation about ``axis`` by ``degrees`` (right-handed, as Mitsuba's ``Transform4f.rotate``)."""
    a = np.asarray(axis, dtype=np.float64)
    a = a / np.linalg.norm(a)
    t = np.radians(degrees)
    c, s = np.cos(t), np.sin(t)
    x, y, z = a
    r = np.array(
        [
            [c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
            [y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s],
            [z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)],
        ]
    )
    m = np.eye(4)
    m[:3, :3] = r
    return m


def compose(steps: list[np.ndarray]) -> np.ndarray:
    """Apply ``steps`` in order (first step first): returns ``steps[-1] @ ... @ steps[0]``."""
    m = np.eye(4)
    for s in steps:
        m = s @ m
    return m


def rectangle() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mitsuba's rectangle: positions, normals, uvs, faces (2 triangles, normal +Z)."""
    p = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=np.float64)
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], dtype=np.float64)
    f = np.array([[0, 1, 2], [2, 3, 0]], dtype=np.uint32)
    return p, n, uv, f


def cube() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mitsuba's cube [-1, 1]^3: 24 vertices (flat normals), 12 outward-facing triangles."""
    ps, ns, uvs, fs = [], [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            nrm = np.zeros(3)
            nrm[axis] = sign
            u = np.zeros(3)
            u[(axis + 1) % 3] = 1.0
            v = np.cross(nrm, u)
            base = len(ps) * 4
            quad = [nrm - u - v, nrm + u - v, nrm + u + v, nrm - u + v]
            ps.append(quad)
            ns.append([nrm] * 4)
            uvs.append([[0, 1], [1, 1], [1, 0], [0, 0]])
            fs += [[base, base + 1, base + 2], [base + 2, base + 3, base]]
    return (
        np.concatenate(ps),
        np.concatenate(ns),
        np.concatenate(uvs).astype(np.float64),
        np.asarray(fs, dtype=np.uint32),
    )
