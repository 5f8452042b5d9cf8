"""Benchmark scene variants: the same surfaces with more triangles (midpoint subdivision).

Splitting every triangle into four at its edge midpoints changes neither the
surfaces, nor the materials, nor the light, so the image stays the same and a
renderer's time versus the triangle count isolates the per-triangle cost
(Cornell 34 triangles -> 34 * 4**k), unlike Cornell versus Sponza, which also
differ in depth complexity, textures and alpha testing.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from scenes.model import Mesh, Scene

__all__ = ["subdivide_mesh", "subdivide_scene", "MAX_SUBDIVISION_LEVELS"]

#: Most 1-to-4 splits (4**7 = 16384 times the triangles: 557k for the 34-triangle Cornell box).
MAX_SUBDIVISION_LEVELS = 7


def _split_once(p, n, uv, faces, mids):
    """One 1-to-4 split; vertices are not shared between triangles (each face gets 6)."""
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]

    def mid(attr, i, j, unit=False):
        m = 0.5 * (attr[i] + attr[j])
        if unit:
            m /= np.maximum(np.linalg.norm(m, axis=1, keepdims=True), 1e-30)
        return m

    pa, pb, pc = p[a], p[b], p[c]
    pab, pbc, pca = mid(p, a, b), mid(p, b, c), mid(p, c, a)
    na, nb, nc = n[a], n[b], n[c]
    nab, nbc, nca = mid(n, a, b, True), mid(n, b, c, True), mid(n, c, a, True)
    ta, tb, tc = uv[a], uv[b], uv[c]
    tab, tbc, tca = mid(uv, a, b), mid(uv, b, c), mid(uv, c, a)
    f = faces.shape[0]
    # per face the 6 vertices [a, b, c, ab, bc, ca]; children keep the parent's winding
    P = np.stack([pa, pb, pc, pab, pbc, pca], axis=1).reshape(-1, 3)
    N = np.stack([na, nb, nc, nab, nbc, nca], axis=1).reshape(-1, 3)
    T = np.stack([ta, tb, tc, tab, tbc, tca], axis=1).reshape(-1, 2)
    base = (np.arange(f, dtype=np.int64) * 6)[:, None]
    child = np.array([[0, 3, 5], [3, 1, 4], [5, 4, 2], [3, 4, 5]], dtype=np.int64)
    F = (base[:, None, :] + child[None, :, :]).reshape(-1, 3)
    M = np.repeat(mids, 4)
    return P, N, T, F, M


def subdivide_mesh(mesh: Mesh, levels: int) -> Mesh:
    """``mesh`` with every triangle split into ``4 ** levels`` (same surface, same materials).

    Parameters
    ----------
    mesh : Mesh
    levels : int
        Number of 1-to-4 splits, 0 .. :data:`MAX_SUBDIVISION_LEVELS` (0 returns ``mesh``).

    Raises
    ------
    ValueError
        ``levels`` out of range.
    """
    if not 0 <= int(levels) <= MAX_SUBDIVISION_LEVELS:
        raise ValueError(f"subdivision levels must be 0..{MAX_SUBDIVISION_LEVELS}, got {levels}")
    if levels == 0:
        return mesh
    p = mesh.positions.astype(np.float64)
    n = mesh.normals.astype(np.float64)
    uv = mesh.uvs.astype(np.float64)
    faces = mesh.faces.astype(np.int64)
    mids = mesh.material_ids
    for _ in range(int(levels)):
        p, n, uv, faces, mids = _split_once(p, n, uv, faces, mids)
    return dataclasses.replace(mesh, positions=p, normals=n, uvs=uv, faces=faces, material_ids=mids)


def subdivide_scene(scene: Scene, levels: int) -> Scene:
    """``scene`` with every mesh subdivided ``levels`` times (name gets ``+sub<levels>``)."""
    if levels == 0:
        return scene
    meshes = tuple(subdivide_mesh(m, levels) for m in scene.meshes)
    return dataclasses.replace(scene, meshes=meshes, name=f"{scene.name}+sub{int(levels)}")
