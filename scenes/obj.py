"""Wavefront OBJ + MTL loading into :class:`~scenes.model.Mesh` and materials.

A small numpy reader rather than a general mesh library: it keeps OBJ's
vertex order and per-face ``usemtl`` groups exactly, handles ``v/vt/vn`` index
triples (negative indices included) and flips OBJ's bottom-up ``v`` to the
project's top-row-first convention.  What it does with the rest:

* polygons: convex ones are fan-triangulated, concave ones ear-clipped in their
  plane (a self-intersecting polygon is an error naming the line);
* normals: ``vn`` when given; missing ones are smoothed over the faces that
  share a position (angle-weighted, so independent of how polygons are
  split), except under ``s off`` / ``s 0``, where each face gets its own flat
  normal (smoothing is on until the first ``s``, and every group number is
  one group); a zero or non-finite ``vn`` is recomputed the same way, with a
  warning;
* MTL: ``Kd`` (1 or 3 numbers in [0, 1]) times ``map_Kd`` (sRGB) is the albedo;
  ``map_d`` is an opacity mask (its alpha channel, or its grey value when it has
  none) cut at 0.5.  ``Ke``, ``Ks``/``Ns``, ``d``/``Tr`` below full opacity,
  bump/normal/displacement maps and other maps are not rendered: one
  :class:`~scenes.errors.SceneWarning` per MTL file names each key and its first
  line;
* texture paths are relative to the MTL file (then the OBJ file), may use ``\\``
  and are matched case-insensitively; errors name the MTL file and line.
"""
from __future__ import annotations

import math
import os
import warnings
from pathlib import Path

import numpy as np

from .assets import check_asset_inside, search_path
from .errors import AssetNotFoundError, SceneError, SceneWarning
from .model import Material, Mesh, Texture
from .textures import load_mask, load_rgba

__all__ = ["load_obj", "parse_mtl", "find_file", "triangulate_polygon", "DEFAULT_ALBEDO"]

#: Albedo of faces whose material has no ``Kd`` (and no ``map_Kd``), and of faces with no material.
DEFAULT_ALBEDO = (0.5, 0.5, 0.5)

#: MTL keys read silently although they change nothing here (ambient, illumination model, index of refraction).
_SILENT = {"Ka", "illum", "Ni", "map_Ka", "Tf"}
#: MTL keys not rendered: key -> what the warning says.
_DROPPED = {
    "Ke": "Ke (emission)", "map_Ke": "map_Ke (emission)",
    "Ks": "Ks/Ns (specular: set glossy on the shape in the scene TOML)", "Ns": None, "map_Ks": "map_Ks",
    "map_Ns": "map_Ns",
    "bump": "bump map", "map_bump": "bump map", "map_Bump": "bump map", "norm": "normal map", "map_norm": "normal map",
    "disp": "displacement map", "decal": "decal map", "refl": "reflection map",
    "Pr": "PBR extension (Pr/Pm/Ps/Pc)", "Pm": "PBR extension (Pr/Pm/Ps/Pc)", "map_Pr": "PBR extension (Pr/Pm/Ps/Pc)",
    "map_Pm": "PBR extension (Pr/Pm/Ps/Pc)", "Ps": "PBR extension (Pr/Pm/Ps/Pc)", "Pc": "PBR extension (Pr/Pm/Ps/Pc)",
    "aniso": "PBR extension (Pr/Pm/Ps/Pc)", "anisor": "PBR extension (Pr/Pm/Ps/Pc)",
}
#: Texture-map options and how many arguments each takes (``-o``/``-s``/``-t``: 1 to 3 numbers).
_MAP_OPTIONS = {"-blendu": 1, "-blendv": 1, "-cc": 1, "-clamp": 1, "-imfchan": 1, "-texres": 1, "-bm": 1,
                "-boost": 1, "-mm": 2, "-o": 3, "-s": 3, "-t": 3, "-type": 1}


class _Notes:
    """Unsupported keys of one file -> first line; reported as one warning."""

    def __init__(self, path: Path):
        self.path = path
        self.first: dict[str, int] = {}

    def add(self, what: str, line: int) -> None:
        self.first.setdefault(what, line)

    def warn(self, intro: str) -> None:
        if self.first:
            items = "; ".join(f"{w} (line {n})" for w, n in self.first.items())
            warnings.warn(SceneWarning(f"{self.path}: {intro}: {items}"), stacklevel=3)


def find_file(rel: str, bases: list[Path]) -> tuple[Path | None, list[Path]]:
    """``rel`` (``\\`` or ``/`` separated) under the first of ``bases`` holding it, matching names case-insensitively.

    Returns the path (or None) and every place looked in.
    """
    parts = [p for p in rel.replace("\\", "/").split("/") if p not in ("", ".")]
    tried = []
    if Path(rel.replace("\\", "/")).is_absolute():
        p = Path(rel.replace("\\", "/"))
        return (p if p.is_file() else None), [p]
    for base in bases:
        cand = base.joinpath(*parts)
        tried.append(cand)
        if cand.is_file():
            return cand, tried
        cur = base
        for i, part in enumerate(parts):
            if part == "..":
                cur = cur.parent
                continue
            try:
                names = {n.lower(): n for n in os.listdir(cur)}
            except OSError:
                cur = None
                break
            hit = names.get(part.lower())
            if hit is None:
                cur = None
                break
            cur = cur / hit
        if cur is not None and cur.is_file():
            return cur, tried
    return None, tried


def _is_number(t: str) -> bool:
    try:
        float(t)
        return True
    except ValueError:
        return False


def _map_file(rest: str) -> str:
    """The file name of a texture-map statement, after its options (``-bm 0.5``, ``-s 1 1 1``...)."""
    toks = rest.split()
    i = 0
    while i < len(toks) - 1 and toks[i] in _MAP_OPTIONS:
        opt = toks[i]
        i += 1
        if opt in ("-o", "-s", "-t"):
            k = 0
            while k < 3 and i < len(toks) - 1 and _is_number(toks[i]):
                i, k = i + 1, k + 1
        else:
            i += _MAP_OPTIONS[opt]
    return " ".join(toks[i:])


def _numbers(path: Path, lineno: int, key: str, rest: str, *, lo=None, hi=None, counts=(1,)) -> list[float]:
    where = f"line {lineno}: {key}"
    toks = rest.split()
    if toks and toks[0] in ("spectral", "xyz"):
        raise SceneError(path, where, f"'{key} {toks[0]}' colours are not supported", f"write {key} r g b")
    try:
        vals = [float(t) for t in toks]
    except ValueError:
        raise SceneError(path, where, f"expected numbers, got '{rest}'",
                         f"write {key} r g b with numbers in [0, 1]" if 3 in counts else f"write {key} <number>") from None
    if len(vals) not in counts:
        raise SceneError(path, where, f"expected {' or '.join(map(str, counts))} numbers, got {len(vals)} ('{rest}')",
                         f"write {key} r g b" if 3 in counts else f"write {key} <number>")
    for v in vals:
        if not math.isfinite(v):
            raise SceneError(path, where, f"expected finite numbers, got '{rest}'", "replace nan/inf by a number")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise SceneError(path, where, f"value {v:g} must be in [{lo}, {hi}]",
                             "use reflectances in [0, 1] (values above 1 are not energy conserving)")
    return vals


def parse_mtl(path: Path, notes: _Notes | None = None) -> dict[str, dict]:
    """MTL file -> material name -> ``{"Kd": [r, g, b], "map_Kd": (file, line), "map_d": (file, line)}``.

    Values are checked like scene-TOML values; errors name the file, the line and the key.
    """
    notes = notes if notes is not None else _Notes(path)
    mats: dict[str, dict] = {}
    cur = None
    for lineno, raw in enumerate(path.read_text(errors="replace").splitlines(), 1):
        parts = raw.strip().split(None, 1)
        if not parts or parts[0].startswith("#"):
            continue
        key, rest = parts[0], (parts[1].strip() if len(parts) > 1 else "")
        if key == "newmtl":
            cur = mats.setdefault(rest, {"name": rest, "line": lineno})
            continue
        if cur is None:
            continue
        if key == "Kd":
            v = _numbers(path, lineno, key, rest, lo=0.0, hi=1.0, counts=(1, 3))
            cur["Kd"] = v * 3 if len(v) == 1 else v
        elif key in ("map_Kd", "map_d"):
            f = _map_file(rest)
            if not f:
                raise SceneError(path, f"line {lineno}: {key}", "no file name given", f"write {key} <image file>")
            cur[key] = (f, lineno)
        elif key == "d":
            (d,) = _numbers(path, lineno, key, rest, lo=0.0, hi=1.0)
            if d < 1.0:
                notes.add("d/Tr (constant transparency; use map_d for cut-outs)", lineno)
        elif key == "Tr":
            (t,) = _numbers(path, lineno, key, rest, lo=0.0, hi=1.0)
            if t > 0.0:
                notes.add("d/Tr (constant transparency; use map_d for cut-outs)", lineno)
        elif key in ("Ke", "Ks"):
            try:
                nonzero = any(float(x) != 0 for x in rest.split())
            except ValueError:
                nonzero = True
            if nonzero:
                notes.add(_DROPPED[key], lineno)
        elif key == "Ns":
            pass  # reported with Ks when a specular colour is set
        elif key in _DROPPED:
            notes.add(_DROPPED[key], lineno)
        elif key not in _SILENT:
            notes.add(f"unknown key {key}", lineno)
    return mats


def triangulate_polygon(P: np.ndarray) -> list[tuple[int, int, int]] | None:
    """Triangles (local corner indices) of a simple polygon ``P`` (n, 3): fan when convex, else ear clipping.

    Returns None when the polygon is not simple (no ear found), e.g. self-intersecting.
    """
    n = len(P)
    normal = np.zeros(3)
    for i in range(n):  # Newell's method
        a, b = P[i], P[(i + 1) % n]
        normal += [(a[1] - b[1]) * (a[2] + b[2]), (a[2] - b[2]) * (a[0] + b[0]), (a[0] - b[0]) * (a[1] + b[1])]
    if not np.all(np.isfinite(normal)):
        return [(0, k, k + 1) for k in range(1, n - 1)]  # NaN input: let the mesh checks report it
    if np.linalg.norm(normal) == 0:
        spread = np.linalg.norm(np.cross(P[1:] - P[0], P[2:].mean(axis=0) - P[0] if n > 2 else P[1] - P[0]))
        if spread > 0:  # zero net area but not collinear: lobes of opposite orientation (a bow-tie)
            return None
        return [(0, k, k + 1) for k in range(1, n - 1)]  # collinear: let the mesh checks report it
    ax = int(np.argmax(np.abs(normal)))
    uv = np.delete(P, ax, axis=1)
    if normal[ax] < 0:
        uv = uv[:, ::-1]  # make the projected polygon counter-clockwise

    def cross(o, a, b):
        return (uv[a, 0] - uv[o, 0]) * (uv[b, 1] - uv[o, 1]) - (uv[a, 1] - uv[o, 1]) * (uv[b, 0] - uv[o, 0])

    for i in range(n):  # a simple polygon: no two non-adjacent edges cross
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            a, b, c, d = i, (i + 1) % n, j, (j + 1) % n
            if (cross(a, b, c) * cross(a, b, d) < 0) and (cross(c, d, a) * cross(c, d, b) < 0):
                return None

    if all(cross(i, (i + 1) % n, (i + 2) % n) >= 0 for i in range(n)):
        return [(0, k, k + 1) for k in range(1, n - 1)]
    idx = list(range(n))
    tris = []
    guard = 0
    while len(idx) > 3 and guard < n * n:
        guard += 1
        m = len(idx)
        for j in range(m):
            a, b, c = idx[j - 1], idx[j], idx[(j + 1) % m]
            if cross(a, b, c) <= 0:
                continue
            inside = False
            for q in idx:
                if q in (a, b, c):
                    continue
                if cross(a, b, q) >= 0 and cross(b, c, q) >= 0 and cross(c, a, q) >= 0:
                    inside = True
                    break
            if not inside:
                tris.append((a, b, c))
                idx.pop(j)
                break
        else:
            return None
    if len(idx) == 3:
        if cross(*idx) <= 0:
            return None
        tris.append(tuple(idx))
    return tris


def _corner(path: Path, lineno: int, c: str, counts: tuple[int, int, int]) -> tuple[int, int, int]:
    a = c.split("/")
    try:
        raw = [int(a[0]), int(a[1]) if len(a) > 1 and a[1] else 0, int(a[2]) if len(a) > 2 and a[2] else 0]
    except ValueError:
        raise SceneError(path, f"line {lineno}: f", f"malformed face corner '{c}'", "write corners as v, v/vt, v//vn or v/vt/vn") from None
    out = []
    for k, (i, n, what) in enumerate(zip(raw, counts, ("vertex", "texcoord", "normal"))):
        if i == 0 and k > 0:
            out.append(-1)
            continue
        j = i - 1 if i > 0 else n + i  # negative = relative to the entries defined so far
        if not 0 <= j < n:
            raise SceneError(path, f"line {lineno}: f", f"{what} index {i} in '{c}' is out of range ({n} "
                             f"{what}{'es' if what == 'vertex' else 's'} defined before this line)", "fix the OBJ")
        out.append(j)
    return out[0], out[1], out[2]


def load_obj(path: Path, *, name: str, kd_times_map_kd: bool = True) -> tuple[Mesh, list[Material]]:
    """Load an OBJ (and the MTL files it names) as one mesh with per-triangle material ids.

    ``kd_times_map_kd=False`` uses ``map_Kd`` alone where a material has one (for files whose ``Kd`` is an
    exporter's placeholder, e.g. Crytek Sponza's 0.588 on every material); the MTL spec multiplies.
    """
    path = Path(path)
    text = path.read_text(errors="replace")
    v, vt, vn = [], [], []
    faces: list[tuple[str, int, int, bool, tuple]] = []  # rest, material, line, smooth, counts
    mat_names: list[str] = []
    mat_lookup: dict[str, int] = {}
    mtllibs: list[tuple[str, int]] = []
    current, smooth = -1, True
    for lineno, line in enumerate(text.splitlines(), 1):
        if not line or line[0] == "#":
            continue
        tag, _, rest = line.strip().partition(" ")
        if tag == "v":
            v.append(rest)
        elif tag == "vt":
            vt.append(rest)
        elif tag == "vn":
            vn.append(rest)
        elif tag == "f":
            faces.append((rest, current, lineno, smooth, (len(v), len(vt), len(vn))))
        elif tag == "usemtl":
            nm = rest.strip()
            if nm not in mat_lookup:
                mat_lookup[nm] = len(mat_names)
                mat_names.append(nm)
            current = mat_lookup[nm]
        elif tag == "mtllib":
            mtllibs.append((rest.strip(), lineno))
        elif tag == "s":
            smooth = rest.strip().lower() not in ("off", "0")

    def arr(lines, width, key):
        if not lines:
            return np.zeros((0, width))
        try:
            return np.array([s.split()[:width] for s in lines], dtype=np.float64)
        except ValueError as exc:
            raise SceneError(path, key, f"malformed vertex data: {exc}", "fix the OBJ") from exc

    P, T, N = arr(v, 3, "v"), arr(vt, 2, "vt"), arr(vn, 3, "vn")
    counts_all = (len(P), len(T), len(N))
    corners, tri_mat, tri_line, tri_smooth = _triangulate(path, faces, P, counts_all)
    idx = corners  # (3T, 3) 0-based, -1 = absent
    ntri = len(idx) // 3
    fpos = P[idx[:, 0]].reshape(-1, 3, 3)
    fn = np.cross(fpos[:, 1] - fpos[:, 0], fpos[:, 2] - fpos[:, 0])  # area-weighted face normals
    # zero / invalid vn: treat the corner as having none (recomputed below)
    notes = _Notes(path)
    if len(N):
        ln = np.linalg.norm(N, axis=1)
        bad_n = ~(np.isfinite(ln) & (ln > 1e-12))
        used_bad = (idx[:, 2] >= 0) & bad_n[np.maximum(idx[:, 2], 0)]
        if used_bad.any():
            first = int(tri_line[int(np.flatnonzero(used_bad)[0]) // 3])
            notes.add(f"{int(bad_n.sum())} zero or non-finite vn (recomputed from the faces)", first)
            idx[used_bad, 2] = -1
    # flat normals under `s off`: a distinct normal id per triangle
    flat = (~np.repeat(tri_smooth, 3)) & (idx[:, 2] < 0)
    idx[flat, 2] = -2 - np.repeat(np.arange(ntri), 3)[flat]
    uniq, inverse = np.unique(idx, axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    positions = P[uniq[:, 0]]
    uvs = np.zeros((len(uniq), 2))
    has_t = uniq[:, 1] >= 0
    uvs[has_t] = T[uniq[has_t, 1]]
    uvs[:, 1] = 1.0 - uvs[:, 1]
    faces_arr = inverse.reshape(-1, 3).astype(np.uint32)
    normals = np.zeros((len(uniq), 3))
    has_n = uniq[:, 2] >= 0
    normals[has_n] = N[uniq[has_n, 2]]
    is_flat = uniq[:, 2] <= -2
    normals[is_flat] = fn[-2 - uniq[is_flat, 2]]
    smooth_missing = uniq[:, 2] == -1
    if smooth_missing.any():  # smooth: face normals around each position, weighted by the corner angle
        acc = np.zeros((len(P), 3))
        unit = fn / np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
        for k in range(3):
            e1 = fpos[:, (k + 1) % 3] - fpos[:, k]
            e2 = fpos[:, (k + 2) % 3] - fpos[:, k]
            cosang = np.sum(e1 * e2, axis=1) / np.maximum(np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1),
                                                          1e-300)
            np.add.at(acc, idx[k::3, 0], unit * np.arccos(np.clip(cosang, -1.0, 1.0))[:, None])
        normals[smooth_missing] = acc[uniq[smooth_missing, 0]]
    ln = np.linalg.norm(normals, axis=1, keepdims=True)
    ok = np.isfinite(ln[:, 0]) & (ln[:, 0] > 0)
    normals = np.where(ok[:, None], normals / np.where(ok[:, None], ln, 1.0), 0.0)
    if not ok.all():
        # only vertices of zero-area faces get here; they are reported by the mesh checks when nothing else is left
        normals[~ok] = [0.0, 1.0, 0.0]

    materials = _materials(path, mtllibs, mat_names, notes, kd_times_map_kd)
    mat_ids = np.asarray(tri_mat, dtype=np.int32)
    if np.any(mat_ids < 0):
        if mat_names:
            notes.add("faces before the first usemtl (grey 0.5)", int(np.asarray(tri_line)[mat_ids < 0][0]))
        mat_ids[mat_ids < 0] = len(materials)
        materials.append(Material(name="default", albedo=DEFAULT_ALBEDO))
    notes.warn("OBJ/MTL features not rendered")
    mesh = Mesh(name=name, positions=positions, normals=normals, uvs=uvs, faces=faces_arr, material_ids=mat_ids)
    return mesh, materials


def _triangulate(path: Path, faces, P: np.ndarray, counts_all):
    """Corner index triples (3T, 3) 0-based (-1 = absent) and per-triangle material, line and smooth flag."""
    lines = [f[0] for f in faces]
    fast = None
    try:
        flat = np.array(" ".join(lines).replace("/", " ").split(), dtype=np.int64)
        if flat.size == 9 * len(lines) and all(len(ln.split()) == 3 and ln.count("/") == 6 and "//" not in ln
                                               for ln in lines):
            fast = flat.reshape(-1, 3)
    except ValueError:
        pass
    if fast is not None and len(fast) and fast.min() > 0:
        idx = fast - 1
        for col, n, what in ((0, counts_all[0], "vertex"), (1, counts_all[1], "texcoord"),
                             (2, counts_all[2], "normal")):
            limit = np.repeat(np.array([f[4][col] for f in faces]), 3)
            bad = np.flatnonzero(idx[:, col] >= limit)
            if bad.size:
                f = faces[bad[0] // 3]
                raise SceneError(path, f"line {f[2]}: f", f"{what} index {int(fast[bad[0], col])} in '{f[0]}' is "
                                 f"out of range ({f[4][col]} defined before this line)", "fix the OBJ")
        return (idx, [f[1] for f in faces], np.array([f[2] for f in faces]),
                np.array([f[3] for f in faces], dtype=bool))
    tri, tri_mat, tri_line, tri_smooth = [], [], [], []
    for rest, m, lineno, smooth, counts in faces:
        cs = [_corner(path, lineno, c, counts) for c in rest.split()]
        if len(cs) < 3:
            raise SceneError(path, f"line {lineno}: f", f"face with fewer than 3 vertices: '{rest}'", "fix the OBJ")
        if len(cs) == 3:
            local = [(0, 1, 2)]
        else:
            local = triangulate_polygon(P[[c[0] for c in cs]])
            if local is None:
                raise SceneError(path, f"line {lineno}: f", f"polygon of {len(cs)} vertices is not simple "
                                 "(self-intersecting or folded), so it cannot be triangulated",
                                 "triangulate it in the modelling tool")
        for a, b, c in local:
            tri += [cs[a], cs[b], cs[c]]
            tri_mat.append(m)
            tri_line.append(lineno)
            tri_smooth.append(smooth)
    return (np.asarray(tri, dtype=np.int64).reshape(-1, 3), tri_mat, np.asarray(tri_line),
            np.asarray(tri_smooth, dtype=bool))


def _materials(path: Path, mtllibs, mat_names: list[str], notes: _Notes, kd_times_map_kd: bool) -> list[Material]:
    mtl: dict[str, dict] = {}
    mtl_file: dict[str, Path] = {}
    for lib, lineno in mtllibs:
        candidates = [lib] + (lib.split() if " " in lib else [])
        lp, tried = None, []
        for cand in candidates:
            lp, t = find_file(cand, [path.parent])
            tried += t
            if lp is not None:
                break
        if lp is None:
            raise AssetNotFoundError(path, f"line {lineno}: mtllib", lib, tried,
                                     fix="mtllib paths are relative to the OBJ file; fix the name on that line "
                                     "or put the MTL file there (names match case-insensitively)")
        check_asset_inside(lp, [path.parent] + search_path(None), file=path, key=f"line {lineno}: mtllib")
        mnotes = _Notes(lp)
        parsed = parse_mtl(lp, mnotes)
        mnotes.warn("MTL keys not rendered")
        for k, spec in parsed.items():
            mtl[k] = spec
            mtl_file[k] = lp
    if not mtllibs:
        notes.add("no mtllib: every face is grey 0.5 (set albedo or material on the shape in the scene TOML)", 1)
    materials: list[Material] = []
    for nm in mat_names or ["default"]:
        spec = mtl.get(nm)
        if spec is None:
            if mtllibs:
                notes.add(f"usemtl '{nm}' not defined in any mtllib (grey 0.5)", 1)
            materials.append(Material(name=nm, albedo=DEFAULT_ALBEDO))
            continue
        mp = mtl_file[nm]
        albedo_tex = mask = None
        kd = spec.get("Kd")
        if "map_Kd" in spec:
            rgb = load_rgba(_texture(mp, path, nm, "map_Kd", *spec["map_Kd"]))[0]
            rel = spec["map_Kd"][0]
            if kd is not None and kd_times_map_kd and any(c != 1.0 for c in kd):
                rgb = rgb * np.asarray(kd, dtype=np.float32)
            albedo_tex = Texture(name=Path(rel.replace("\\", "/")).name, data=rgb, source=rel)
        if "map_d" in spec:
            a, how = load_mask(_texture(mp, path, nm, "map_d", *spec["map_d"]))
            rel = spec["map_d"][0]
            mask = Texture(name=f"{Path(rel.replace(chr(92), '/')).name}:{how}", data=a, source=rel)
        materials.append(Material(name=nm, albedo=tuple(kd) if kd is not None else DEFAULT_ALBEDO,
                                  albedo_texture=albedo_tex, alpha_mask=mask))
    return materials


def _texture(mtl_path: Path, obj_path: Path, mat: str, key: str, rel: str, lineno: int) -> Path:
    bases = [mtl_path.parent] + ([obj_path.parent] if obj_path.parent != mtl_path.parent else [])
    p, tried = find_file(rel, bases)
    if p is None:
        raise AssetNotFoundError(mtl_path, f"line {lineno}: {key} of material '{mat}'", rel, tried,
                                 fix="texture paths are relative to the MTL file (then the OBJ); fix the path on "
                                 "that line or put the image there (names match case-insensitively, \\ or / both "
                                 "work)")
    return check_asset_inside(p, bases + search_path(None), file=mtl_path,
                              key=f"line {lineno}: {key} of material '{mat}'")
