"""Wavefront OBJ + MTL loading into :class:`~scenes.model.Mesh` and materials.

A small numpy reader rather than a general mesh library: it keeps OBJ's
vertex order and per-face ``usemtl`` groups exactly, handles polygons by fan
triangulation and ``v/vt/vn`` index triples (negative indices included), and
flips OBJ's bottom-up ``v`` to the project's top-row-first convention.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import AssetNotFoundError, SceneError
from .model import Material, Mesh, Texture
from .textures import load_rgba

__all__ = ["load_obj"]


def _parse_mtl(path: Path) -> dict[str, dict]:
    mats: dict[str, dict] = {}
    cur = None
    for lineno, raw in enumerate(path.read_text(errors="replace").splitlines(), 1):
        parts = raw.strip().split(None, 1)
        if not parts or parts[0].startswith("#"):
            continue
        key, rest = parts[0], (parts[1].strip() if len(parts) > 1 else "")
        if key == "newmtl":
            cur = mats.setdefault(rest, {"name": rest})
        elif cur is None:
            continue
        elif key == "Kd":
            cur["Kd"] = [float(x) for x in rest.split()[:3]]
        elif key in ("map_Kd", "map_d"):
            cur[key] = rest.split()[-1]
    return mats


def _faces(path: Path, lines: list[str], mats: list[int]) -> tuple[np.ndarray, list[int]]:
    """Corner index triples (3T, 3) as (v, vt, vn), 1-based, 0 = absent; and the material per triangle.

    The common case (every face a triangle with full ``v/vt/vn`` corners) is
    parsed in one numpy call; anything else goes through the general path.
    """
    try:
        flat = np.array(" ".join(lines).replace("/", " ").split(), dtype=np.int64)
        if flat.size == 9 * len(lines) and all(len(ln.split()) == 3 and ln.count("/") == 6 for ln in lines):
            return flat.reshape(-1, 3), list(mats)
    except ValueError:
        pass
    tri, tri_mat = [], []
    for rest, m in zip(lines, mats):
        corners = []
        for c in rest.split():
            a = c.split("/")
            try:
                corners.append((int(a[0]), int(a[1]) if len(a) > 1 and a[1] else 0, int(a[2]) if len(a) > 2 and a[2] else 0))
            except ValueError as exc:
                raise SceneError(path, "f", f"malformed face '{rest}'", "fix the OBJ") from exc
        if len(corners) < 3:
            raise SceneError(path, "f", f"face with fewer than 3 vertices: '{rest}'", "fix the OBJ")
        for k in range(1, len(corners) - 1):
            tri += [corners[0], corners[k], corners[k + 1]]
            tri_mat.append(m)
    return np.asarray(tri, dtype=np.int64).reshape(-1, 3), tri_mat


def load_obj(path: Path, *, name: str) -> tuple[Mesh, list[Material]]:
    """Load an OBJ (and the MTL it names) as one mesh with per-triangle material ids."""
    path = Path(path)
    text = path.read_text(errors="replace")
    v, vt, vn = [], [], []
    face_lines: list[str] = []
    face_mat: list[int] = []
    mat_names: list[str] = []
    mat_lookup: dict[str, int] = {}
    mtllibs: list[str] = []
    current = -1
    for line in text.splitlines():
        if not line or line[0] == "#":
            continue
        tag, _, rest = line.partition(" ")
        if tag == "v":
            v.append(rest)
        elif tag == "vt":
            vt.append(rest)
        elif tag == "vn":
            vn.append(rest)
        elif tag == "f":
            face_lines.append(rest)
            face_mat.append(current)
        elif tag == "usemtl":
            nm = rest.strip()
            if nm not in mat_lookup:
                mat_lookup[nm] = len(mat_names)
                mat_names.append(nm)
            current = mat_lookup[nm]
        elif tag == "mtllib":
            mtllibs.append(rest.strip())
    idx, tri_mat = _faces(path, face_lines, face_mat)

    def arr(lines, width):
        if not lines:
            return np.zeros((0, width))
        try:
            return np.array([s.split()[:width] for s in lines], dtype=np.float64)
        except ValueError as exc:
            raise SceneError(path, "v/vt/vn", f"malformed vertex data: {exc}", "fix the OBJ") from exc

    P, T, N = arr(v, 3), arr(vt, 2), arr(vn, 3)
    for col, count in ((0, len(P)), (1, len(T)), (2, len(N))):
        neg = idx[:, col] < 0
        idx[neg, col] += count + 1
    idx -= 1  # OBJ is 1-based; missing attributes become -1
    if np.any(idx[:, 0] < 0) or np.any(idx[:, 0] >= len(P)):
        raise SceneError(path, "f", "face references a vertex index out of range", "fix the OBJ")
    uniq, inverse = np.unique(idx, axis=0, return_inverse=True)
    positions = P[uniq[:, 0]]
    uvs = np.zeros((len(uniq), 2))
    has_t = uniq[:, 1] >= 0
    uvs[has_t] = T[uniq[has_t, 1]]
    uvs[:, 1] = 1.0 - uvs[:, 1]
    faces = inverse.reshape(-1, 3).astype(np.uint32)
    normals = np.zeros((len(uniq), 3))
    has_n = uniq[:, 2] >= 0
    normals[has_n] = N[uniq[has_n, 2]]
    if not np.all(has_n):  # fill missing normals from face normals
        fn = np.cross(positions[faces[:, 1]] - positions[faces[:, 0]], positions[faces[:, 2]] - positions[faces[:, 0]])
        acc = np.zeros_like(normals)
        for k in range(3):
            np.add.at(acc, faces[:, k], fn)
        normals[~has_n] = acc[~has_n]
    ln = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(ln > 0, normals / np.maximum(ln, 1e-30), [0.0, 1.0, 0.0])

    mtl: dict[str, dict] = {}
    for lib in mtllibs:
        lp = path.parent / lib
        if not lp.is_file():
            raise AssetNotFoundError(path, "mtllib", lib, [lp])
        mtl.update(_parse_mtl(lp))
    materials: list[Material] = []
    tex_cache: dict[str, tuple] = {}

    def tex(rel: str, key: str):
        tp = path.parent / rel
        if not tp.is_file():
            raise AssetNotFoundError(path.with_suffix(".mtl"), key, rel, [tp])
        if rel not in tex_cache:
            tex_cache[rel] = load_rgba(tp)
        return tex_cache[rel]

    for nm in mat_names or ["default"]:
        spec = mtl.get(nm, {})
        kd = tuple(spec.get("Kd", [0.5, 0.5, 0.5]))
        albedo_tex = None
        mask = None
        if "map_Kd" in spec:
            rgb, _ = tex(spec["map_Kd"], f"{nm}.map_Kd")
            albedo_tex = Texture(name=Path(spec["map_Kd"]).name, data=rgb, source=spec["map_Kd"])
        if "map_d" in spec:
            _, alpha = tex(spec["map_d"], f"{nm}.map_d")
            if alpha is not None:
                mask = Texture(name=Path(spec["map_d"]).name + ":alpha", data=alpha, source=spec["map_d"])
        materials.append(Material(name=nm, albedo=kd, albedo_texture=albedo_tex, alpha_mask=mask))
    mat_ids = np.asarray(tri_mat, dtype=np.int32)
    mat_ids[mat_ids < 0] = 0
    mesh = Mesh(name=name, positions=positions, normals=normals, uvs=uvs, faces=faces, material_ids=mat_ids)
    return mesh, materials
