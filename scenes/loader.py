"""TOML scene files -> :class:`~scenes.model.Scene`.

Every user mistake raises :class:`~scenes.errors.SceneError` naming the file,
the key and the fix; see ``scenes/data/*.toml`` for the format.
"""
from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from pathlib import Path

import numpy as np

from . import geometry
from .assets import resolve_asset
from .errors import ConfigError, SceneError, suggest
from .model import Camera, DirectionalLight, Material, Mesh, Scene, SpotLight, Texture
from .obj import load_obj
from .textures import load_rgba

__all__ = ["load_scene", "load_scene_dict", "shipped_scenes", "scene_path", "DATA_DIR", "MAX_SIZE",
           "looks_like_scene_path", "missing_scene_file"]

DATA_DIR = Path(__file__).resolve().parent / "data"
#: Largest image side (pixels) any entry point accepts (render, reference, run, gate, bench): one
#: cap for all, checked where every scene's resolution is set.  8192² float32 RGB is 0.8 GB a buffer.
MAX_SIZE = 8192

_TOP = {"name", "description", "exposure", "camera", "light", "materials", "shapes", "animation", "extends", "leak"}
_CAMERA = {"position", "target", "up", "fov", "resolution"}
_SPOT = {"type", "position", "target", "cutoff_angle", "beam_width", "intensity"}
_DIRECTIONAL = {"type", "direction", "irradiance"}
_MATERIAL = {"albedo", "albedo_texture", "glossy", "alpha_mask", "alpha_cutoff"}
_GLOSSY = {"weight", "alpha"}
_SHAPE = {"name", "type", "material", "file", "to_world", "albedo", "glossy", "kd_times_map_kd"}
_SHAPE_TYPES = ("rectangle", "cube", "obj", "gltf")
#: File suffixes read as a whole scene (geometry, materials, light and camera from one file).
GLTF_SUFFIXES = (".gltf", ".glb")
#: A table in a file that ``extends`` another replaces the base's table instead of merging when it holds this key.
REPLACE_KEY = "replace"


def shipped_scenes() -> dict[str, Path]:
    """Names and files of the scenes that ship with the project."""
    return {p.stem: p for p in sorted(DATA_DIR.rglob("*.toml"))}


def looks_like_scene_path(name: str | Path) -> bool:
    """True when ``name`` is written as a file path (it holds a ``/`` or ends in ``.toml``/``.gltf``/``.glb``)
    rather than as the name of a shipped scene."""
    s = str(name)
    return "/" in s or os.sep in s or Path(s).suffix.lower() in (".toml",) + GLTF_SUFFIXES


def missing_scene_file(name: str | Path, resolved: Path, relative_to: str) -> tuple[str, str]:
    """(message, fix) for a scene path ``name`` that names no file: shows the resolved path; a relative
    path is taken from ``relative_to`` (e.g. "the current folder", "the run config's folder")."""
    p = Path(name)
    if resolved.is_dir():
        return (f"scene '{name}' is a folder ({resolved}), not a scene file",
                "name the scene's .toml (or .gltf/.glb) file inside it")
    msg = f"scene file '{name}' not found (looked for {resolved})"
    if not p.is_absolute():
        msg += f"; a relative path is taken from {relative_to}"
    return msg, f"check the path, or use a shipped scene: {', '.join(shipped_scenes())}"


def scene_path(name_or_path: str | Path) -> Path:
    """A shipped scene name (``cornell``) or a path to a ``.toml`` file."""
    s = str(name_or_path)
    shipped = shipped_scenes()
    if s in shipped:
        return shipped[s]
    p = Path(s)
    if looks_like_scene_path(s) or p.exists() or p.is_symlink():
        if p.is_dir():
            raise SceneError(p, None, "is a folder, not a scene file", "name the scene's .toml file inside it")
        if p.is_symlink() and not p.exists():
            try:
                p.resolve(strict=True)
            except RuntimeError:  # Python 3.11: "Symlink loop"
                raise SceneError(p, None, "is a symbolic link loop", "point the link at a scene .toml file") from None
            except OSError as exc:
                if exc.errno == 40:  # ELOOP
                    raise SceneError(p, None, "is a symbolic link loop",
                                     "point the link at a scene .toml file") from None
            raise SceneError(p, None, f"is a dangling symbolic link (to {os.readlink(p)})",
                             "point the link at an existing scene .toml file")
        if not p.is_file():
            msg, fix = missing_scene_file(s, Path(os.path.abspath(p)), f"the current folder {Path.cwd()}")
            raise SceneError(p, None, msg, fix)
        if p.suffix.lower() == ".xml":
            raise SceneError(p, None, "Mitsuba XML scenes are not read",
                             "export the scene as glTF 2.0 (.glb) or OBJ and pass the .glb, or a scene TOML "
                             "(docs/SCENES.md)")
        if p.suffix.lower() == ".obj":
            raise SceneError(p, None, "an OBJ holds no camera or light, so it is not a whole scene",
                             "write a scene TOML with [camera], [light] and a shape {type = \"obj\", file = ...} "
                             "(docs/SCENES.md, 'Evaluate your own scene')")
        return p
    raise SceneError(s, None, f"unknown scene '{s}'{suggest(s, shipped)}",
                     f"use one of {', '.join(shipped)} or a path to a .toml file")


class _Reader:
    """Typed access to a TOML table with precise error messages."""

    def __init__(self, file: Path | str):
        self.file = file

    def err(self, key, msg, fix=None):
        return SceneError(self.file, key, msg, fix)

    def check_keys(self, table: dict, allowed: set[str], prefix: str):
        if not isinstance(table, dict):
            raise self.err(prefix, f"expected a table, got {type(table).__name__}")
        for k in table:
            if k not in allowed:
                raise self.err(f"{prefix}.{k}" if prefix else k, f"unknown key '{k}'{suggest(k, allowed)}",
                               f"allowed keys: {', '.join(sorted(allowed))}")

    def require(self, table: dict, key: str, prefix: str):
        if key not in table:
            raise self.err(f"{prefix}.{key}" if prefix else key, "missing required key")
        return table[key]

    def number(self, value, key, *, lo=None, hi=None, lo_open=False, hi_open=False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.err(key, f"expected a number, got {type(value).__name__} {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise self.err(key, f"expected a finite number, got {v}")
        if lo is not None and (v < lo or (lo_open and v == lo)):
            raise self.err(key, f"value {v} must be {'>' if lo_open else '>='} {lo}")
        if hi is not None and (v > hi or (hi_open and v == hi)):
            raise self.err(key, f"value {v} must be {'<' if hi_open else '<='} {hi}")
        return v

    def vec3(self, value, key, *, nonzero=False, lo=None) -> tuple[float, float, float]:
        if not isinstance(value, list) or len(value) != 3:
            raise self.err(key, f"expected a list of 3 numbers, got {value!r}")
        v = tuple(self.number(c, key, lo=lo) for c in value)
        if nonzero and all(c == 0 for c in v):
            raise self.err(key, "zero-length vector", "give a non-zero direction")
        return v

    def string(self, value, key) -> str:
        if not isinstance(value, str) or not value:
            raise self.err(key, f"expected a non-empty string, got {value!r}")
        return value


class _ConfigReader(_Reader):
    """A reader whose errors are :class:`ConfigError` (the table is in a run config, not a scene file)."""

    def err(self, key, msg, fix=None):
        return ConfigError(str(self.file), key, msg, fix)


def _view(r: _Reader, t: dict, prefix: str):
    """(position, target, up, fov) of a camera table, every rule of a scene file's ``[camera]``; error keys
    start with ``prefix``."""
    pos = r.vec3(r.require(t, "position", prefix), f"{prefix}.position")
    tgt = r.vec3(r.require(t, "target", prefix), f"{prefix}.target")
    up = r.vec3(t.get("up", [0, 1, 0]), f"{prefix}.up", nonzero=True)
    if np.allclose(pos, tgt):
        raise r.err(f"{prefix}.target", "camera target equals its position", "move the target away from the camera")
    fwd = np.subtract(tgt, pos)
    if np.linalg.norm(np.cross(fwd, up)) < 1e-9 * np.linalg.norm(fwd) * np.linalg.norm(up):
        raise r.err(f"{prefix}.up", "up vector is parallel to the viewing direction", "choose another up vector")
    fov = r.number(r.require(t, "fov", prefix), f"{prefix}.fov", lo=0, hi=180, lo_open=True, hi_open=True)
    return pos, tgt, up, fov


def check_view(table: dict, *, source: str | Path, key: str) -> dict:
    """Validate a camera that replaces a scene's (a run config's ``[scenes.camera]``, ``--camera``) by the
    rules of a scene file's ``[camera]``: 3-vectors ``position`` / ``target`` / optional ``up`` (not
    parallel to the view), ``fov`` in (0, 180) degrees.  Returns ``{"position", "target", "fov"[, "up"]}``
    as floats; raises :class:`ConfigError` naming ``source`` (the config, not the scene) and ``key``."""
    r = _ConfigReader(source)
    pos, tgt, up, fov = _view(r, table, key)
    out = {"position": [float(c) for c in pos], "target": [float(c) for c in tgt], "fov": float(fov)}
    if "up" in table:
        out["up"] = [float(c) for c in up]
    return out


def _camera(r: _Reader, t: dict, size: tuple[int, int] | None) -> Camera:
    r.check_keys(t, _CAMERA, "camera")
    pos, tgt, up, fov = _view(r, t, "camera")
    res = t.get("resolution", [256, 256])
    if not (isinstance(res, list) and len(res) == 2 and all(isinstance(x, int) and not isinstance(x, bool) for x in res)):
        raise r.err("camera.resolution", f"expected [width, height] integers, got {res!r}")
    w, h = size if size is not None else res
    where = "camera.resolution" if size is None else "camera.resolution (from --size / the run's size)"
    if w <= 0 or h <= 0:
        raise r.err(where, f"resolution {w}x{h} must be positive")
    if w > MAX_SIZE or h > MAX_SIZE:
        raise r.err(where, f"resolution {w}x{h} is above the largest accepted side {MAX_SIZE} pixels",
                    f"give at most {MAX_SIZE}x{MAX_SIZE}")
    return Camera(position=pos, target=tgt, up=up, fov=fov, width=int(w), height=int(h))


def _light(r: _Reader, t: dict):
    if not isinstance(t, dict):
        raise r.err("light", "expected a table")
    kinds = ("spot", "directional")
    if "type" not in t:  # a typo of 'type' is an unknown key, as in every other table; else a missing key
        r.check_keys(t, _SPOT | _DIRECTIONAL, "light")
        raise r.err("light.type", "missing required key",
                    f"add type = \"spot\" or type = \"directional\" (allowed values: {', '.join(kinds)})")
    kind = t["type"]
    if kind == "spot":
        r.check_keys(t, _SPOT, "light")
        pos = r.vec3(r.require(t, "position", "light"), "light.position")
        tgt = r.vec3(r.require(t, "target", "light"), "light.target")
        if np.allclose(pos, tgt):
            raise r.err("light.target", "light target equals its position", "aim the spot light at a point")
        cutoff = r.number(t.get("cutoff_angle", 20.0), "light.cutoff_angle", lo=0, hi=90, lo_open=True)
        beam = r.number(t.get("beam_width", 0.75 * cutoff), "light.beam_width", lo=0, hi=cutoff)
        inten = r.vec3(r.require(t, "intensity", "light"), "light.intensity", lo=0)
        if max(inten) <= 0:
            raise r.err("light.intensity", "intensity must be positive", "give W/sr > 0 in at least one channel")
        return SpotLight(position=pos, target=tgt, cutoff_angle=cutoff, beam_width=beam, intensity=inten)
    if kind == "directional":
        r.check_keys(t, _DIRECTIONAL, "light")
        d = r.vec3(r.require(t, "direction", "light"), "light.direction", nonzero=True)
        d = tuple(float(c) for c in np.asarray(d) / np.linalg.norm(d))
        irr = r.vec3(r.require(t, "irradiance", "light"), "light.irradiance", lo=0)
        if max(irr) <= 0:
            raise r.err("light.irradiance", "irradiance must be positive", "give W/m^2 > 0 in at least one channel")
        return DirectionalLight(direction=d, irradiance=irr)
    raise r.err("light.type", f"unknown light type {kind!r}{suggest(str(kind), kinds)}",
                "use 'spot' or 'directional'")


def _overrides(r: _Reader, s: dict, key: str, kind: str, file_mats: list[Material], materials: list[Material],
               mat_index: dict[str, int]) -> tuple[list[Material], int | None]:
    """A file shape's ``material`` (one TOML material for every triangle) or ``albedo``/``glossy`` overrides."""
    if "material" in s:
        if "albedo" in s or "glossy" in s:
            raise r.err(key + ".material", "'material' replaces every material of the file; it cannot be combined "
                        "with 'albedo' or 'glossy'", "keep either material = ... or albedo/glossy")
        mname = r.string(s["material"], key + ".material")
        if mname not in mat_index:
            raise r.err(key + ".material", f"unknown material '{mname}'{suggest(mname, mat_index)}",
                        f"define [materials.{mname}] or use one of {', '.join(mat_index) or '(none defined)'}")
        return file_mats, mat_index[mname]
    out = list(file_mats)
    if "albedo" in s:
        albedo = r.vec3(s["albedo"], key + ".albedo", lo=0)
        if max(albedo) > 1:
            raise r.err(key + ".albedo", f"albedo {albedo} exceeds 1 (not energy conserving)", "use reflectances in [0, 1]")
        # a constant albedo replaces the file's colours and colour textures; alpha masks stay
        out = [dataclasses.replace(m, albedo=albedo, albedo_texture=None) for m in out]
    if "glossy" in s:
        g = s["glossy"]
        r.check_keys(g, _GLOSSY, key + ".glossy")
        gw = r.number(r.require(g, "weight", key + ".glossy"), key + ".glossy.weight", lo=0, hi=1)
        ga = r.number(r.require(g, "alpha", key + ".glossy"), key + ".glossy.alpha", lo=0, hi=1, lo_open=True)
        out = [dataclasses.replace(m, glossy_weight=gw, glossy_alpha=ga) for m in out]
    return out, None


def _texture(r: _Reader, rel, key: str, file: Path | None, *, alpha: bool) -> Texture:
    path = resolve_asset(r.string(rel, key), scene_file=file, key=key)
    rgb, a = load_rgba(path)
    if alpha:
        if a is None:
            raise r.err(key, f"texture {path} has no alpha channel", "use an RGBA PNG for alpha masks")
        return Texture(name=path.name + ":alpha", data=a, source=str(path))
    return Texture(name=path.name, data=rgb, source=str(path))


def _material(r: _Reader, name: str, t: dict, file: Path | None) -> Material:
    p = f"materials.{name}"
    r.check_keys(t, _MATERIAL, p)
    albedo = r.vec3(t.get("albedo", [0.5, 0.5, 0.5]), f"{p}.albedo", lo=0)
    if max(albedo) > 1:
        raise r.err(f"{p}.albedo", f"albedo {albedo} exceeds 1 (not energy conserving)", "use reflectances in [0, 1]")
    tex = _texture(r, t["albedo_texture"], f"{p}.albedo_texture", file, alpha=False) if "albedo_texture" in t else None
    mask = _texture(r, t["alpha_mask"], f"{p}.alpha_mask", file, alpha=True) if "alpha_mask" in t else None
    gw, ga = 0.0, 0.15
    if "glossy" in t:
        g = t["glossy"]
        r.check_keys(g, _GLOSSY, f"{p}.glossy")
        gw = r.number(r.require(g, "weight", f"{p}.glossy"), f"{p}.glossy.weight", lo=0, hi=1)
        ga = r.number(r.require(g, "alpha", f"{p}.glossy"), f"{p}.glossy.alpha", lo=0, hi=1, lo_open=True)
    cut = r.number(t.get("alpha_cutoff", 0.5), f"{p}.alpha_cutoff", lo=0, hi=1)
    return Material(name=name, albedo=albedo, albedo_texture=tex, glossy_weight=gw, glossy_alpha=ga,
                    alpha_mask=mask, alpha_cutoff=cut)


def _transform(r: _Reader, steps, key: str) -> np.ndarray:
    if not isinstance(steps, list):
        raise r.err(key, "expected a list of steps like [{translate = [x, y, z]}, {rotate = [ax, ay, az, deg]}]")
    mats = []
    for i, st in enumerate(steps):
        k = f"{key}[{i}]"
        if not isinstance(st, dict) or len(st) != 1:
            raise r.err(k, f"each step is a table with one of translate/rotate/scale, got {st!r}")
        (op, val), = st.items()
        if op == "translate":
            mats.append(geometry.translate(r.vec3(val, k + ".translate")))
        elif op == "rotate":
            if not isinstance(val, list) or len(val) != 4:
                raise r.err(k + ".rotate", f"expected [axis_x, axis_y, axis_z, degrees], got {val!r}")
            ax = r.vec3(val[:3], k + ".rotate", nonzero=True)
            mats.append(geometry.rotate(ax, r.number(val[3], k + ".rotate")))
        elif op == "scale":
            s = [val] * 3 if isinstance(val, (int, float)) and not isinstance(val, bool) else val
            sv = r.vec3(s, k + ".scale")
            if any(c == 0 for c in sv):
                raise r.err(k + ".scale", "zero scale makes the shape degenerate", "use a non-zero scale")
            mats.append(geometry.scale(sv))
        else:
            raise r.err(k, f"unknown transform step '{op}'{suggest(op, ['translate', 'rotate', 'scale'])}")
    return geometry.compose(mats)


def _check_mesh(r: _Reader, mesh: Mesh, key: str):
    for attr in ("positions", "normals", "uvs"):
        a = getattr(mesh, attr)
        if not np.all(np.isfinite(a)):
            raise r.err(key, f"shape '{mesh.name}' has NaN/Inf in its {attr}", "fix the geometry")
    if mesh.faces.size == 0:
        raise r.err(key, f"shape '{mesh.name}' has no triangles")
    p = mesh.positions.astype(np.float64)
    f = mesh.faces
    area = np.linalg.norm(np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]]), axis=1)
    if not np.any(area > 0):
        raise r.err(key, f"shape '{mesh.name}' is degenerate (every triangle has zero area)", "fix its transform")


def load_scene_dict(data: dict, *, file: Path | str | None = None, size: tuple[int, int] | None = None) -> Scene:
    """Build a :class:`Scene` from parsed TOML ``data``; ``file`` is used for messages and asset lookup."""
    fpath = Path(file) if file is not None else None
    r = _Reader(file if file is not None else "<scene>")
    r.check_keys(data, _TOP, "")
    name = r.string(data.get("name", fpath.stem if fpath else "scene"), "name")
    exposure = r.number(data.get("exposure", 1.0), "exposure", lo=0, lo_open=True)
    camera = _camera(r, r.require(data, "camera", ""), size)
    light = _light(r, r.require(data, "light", ""))
    mats_t = data.get("materials", {})
    if not isinstance(mats_t, dict):
        raise r.err("materials", "expected a table of materials")
    materials: list[Material] = [_material(r, n, t, fpath) for n, t in mats_t.items()]
    mat_index = {m.name: i for i, m in enumerate(materials)}
    shapes = r.require(data, "shapes", "")
    if not isinstance(shapes, list) or not shapes:
        raise r.err("shapes", "expected a non-empty array of [[shapes]] tables")
    meshes: list[Mesh] = []
    names: set[str] = set()
    for i, s in enumerate(shapes):
        key = f"shapes[{i}]"
        r.check_keys(s, _SHAPE, key)
        sname = r.string(s.get("name", f"shape{i}"), key + ".name")
        if sname in names:
            raise r.err(key + ".name", f"duplicate shape name '{sname}'", "give every shape a unique name")
        names.add(sname)
        kind = r.require(s, "type", key)
        m = _transform(r, s.get("to_world", []), key + ".to_world")
        if kind in ("rectangle", "cube"):
            for k in ("albedo", "glossy"):
                if k in s:
                    raise r.err(f"{key}.{k}", f"'{k}' overrides the materials of an obj/gltf file",
                                "give a rectangle or cube a material = \"...\" and set albedo/glossy there")
            mname = r.string(r.require(s, "material", key), key + ".material")
            if mname not in mat_index:
                raise r.err(key + ".material", f"unknown material '{mname}'{suggest(mname, mat_index)}",
                            f"define [materials.{mname}] or use one of {', '.join(mat_index)}")
            p, n, uv, f = geometry.rectangle() if kind == "rectangle" else geometry.cube()
            mesh = Mesh(name=sname, positions=p, normals=n, uvs=uv, faces=f,
                        material_ids=np.full(len(f), mat_index[mname])).transformed(m)
        elif kind in ("obj", "gltf"):
            rel = r.string(r.require(s, "file", key), key + ".file")
            suffix = Path(rel.replace("\\", "/")).suffix.lower()
            want = "gltf" if suffix in GLTF_SUFFIXES else "obj" if suffix == ".obj" else None
            if want is not None and want != kind:
                raise r.err(key + ".type", f"'{rel}' is a {suffix} file but the shape says type = '{kind}'",
                            f"use type = \"{want}\"")
            obj = resolve_asset(rel, scene_file=fpath, key=key + ".file")
            if kind == "obj":
                kdm = s.get("kd_times_map_kd", True)
                if not isinstance(kdm, bool):
                    raise r.err(key + ".kd_times_map_kd", f"expected true or false, got {kdm!r}",
                                "true: albedo = Kd x map_Kd (the MTL rule); false: map_Kd alone")
                mesh, obj_mats = load_obj(obj, name=sname, kd_times_map_kd=kdm)
            else:
                if "kd_times_map_kd" in s:
                    raise r.err(key + ".kd_times_map_kd", "only obj shapes have an MTL Kd",
                                "remove the key (glTF's baseColorFactor always multiplies its texture)")
                from .gltf import load_gltf

                content = load_gltf(obj, name=sname)
                mesh, obj_mats = content.mesh, content.materials
            obj_mats, single = _overrides(r, s, key, kind, obj_mats, materials, mat_index)
            if single is not None:
                ids = np.full(mesh.triangle_count, single, dtype=np.int32)
            else:
                ids = mesh.material_ids + len(materials)
                materials += obj_mats
            mesh = dataclasses.replace(mesh, material_ids=ids)
            if s.get("to_world"):
                mesh = mesh.transformed(m)
        else:
            raise r.err(key + ".type", f"unknown shape type {kind!r}{suggest(str(kind), _SHAPE_TYPES)}",
                        f"use one of {', '.join(_SHAPE_TYPES)}")
        _check_mesh(r, mesh, key)
        meshes.append(mesh)
    scene = Scene(name=name, meshes=tuple(meshes), materials=tuple(materials), light=light, camera=camera,
                  exposure=exposure, source=fpath, description=str(data.get("description", "")))
    if "animation" in data:
        from .animation import parse_animation  # issue: dynamic scenes

        scene = parse_animation(r, data["animation"], scene)
    if "leak" in data:
        from .leak import parse_leak  # issue 15: leak scenes

        scene = parse_leak(r, data["leak"], scene)
    return scene


def _merge(base: dict, over: dict, *, file=None, prefix: str = "") -> dict:
    """Tables merge recursively; any other value (arrays included) replaces the base's.

    A table holding ``replace = true`` replaces the base's table of that name whole (the marker is
    dropped), e.g. a spot ``[light]`` over a sun scene's ``[light]``.
    """
    out = dict(base)
    for k, v in over.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict) and REPLACE_KEY in v:
            flag = v[REPLACE_KEY]
            if not isinstance(flag, bool):
                raise SceneError(file, f"{key}.{REPLACE_KEY}", f"expected true or false, got {flag!r}",
                                 f"write {REPLACE_KEY} = true to replace the base's [{key}] table")
            v = {kk: vv for kk, vv in v.items() if kk != REPLACE_KEY}
            if flag:
                out[k] = _strip_replace(v)
                continue
        out[k] = _merge(out[k], v, file=file, prefix=key) if isinstance(v, dict) and isinstance(out.get(k), dict) \
            else _strip_replace(v)
    return out


def _strip_replace(v):
    """``replace`` markers only mean something against a base; drop them from tables that have none."""
    if isinstance(v, dict):
        return {k: _strip_replace(x) for k, x in v.items() if not (k == REPLACE_KEY and isinstance(x, bool))}
    return v


def _read_toml(path: Path, chain: tuple = ()) -> dict:
    if path.resolve() in chain:
        raise SceneError(path, "extends", "scene files extend each other in a cycle", "remove the cycle")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(path, None, f"invalid TOML: {exc}", "fix the syntax at the position given") from exc
    except UnicodeDecodeError as exc:
        raise SceneError(path, None, f"not UTF-8 text ({exc.reason} at byte {exc.start})",
                         "save the file as UTF-8") from exc
    except OSError as exc:
        raise SceneError(path, None, f"cannot read the scene file ({exc.strerror})", "check the path") from exc
    if "extends" in data:
        ext = data.pop("extends")
        if not isinstance(ext, str) or not ext:
            raise SceneError(path, "extends", f"expected a scene file name, got {ext!r}")
        near = path.parent / ext  # relative to the child file, never to the working directory
        if near.is_file():
            base_path = near
        elif ext in shipped_scenes():
            base_path = shipped_scenes()[ext]
        else:
            raise SceneError(path, "extends", f"base scene '{ext}' not found (looked for {near.resolve()} and "
                             f"the shipped scenes){suggest(ext, shipped_scenes())}",
                             "give a path relative to this file or a shipped scene name "
                             f"({', '.join(shipped_scenes())})")
        data = _merge(_read_toml(base_path, chain + (path.resolve(),)), data, file=path)
    return data


def load_scene(name_or_path: str | Path, *, size: tuple[int, int] | None = None,
               camera: dict | None = None) -> Scene:
    """Load a shipped scene by name or a scene file by path.

    A file may start with ``extends = "cornell.toml"``: its tables are merged
    over that file's (arrays such as ``shapes`` replace the base's).

    Parameters
    ----------
    name_or_path : str or Path
        ``cornell``, ``cornell-glossy``, ``sponza``, ``occluder`` or a ``.toml`` path.
    size : (width, height), optional
        Overrides ``camera.resolution``.
    camera : dict, optional
        ``[camera]`` keys (``position``, ``target``, ``fov``, ``up``...) replacing the scene's, checked like
        the table (the CLI's ``--camera``); a glTF file then needs no camera of its own.
    """
    path = scene_path(name_or_path)
    if path.suffix.lower() in GLTF_SUFFIXES:
        return load_gltf_scene(path, size=size, camera=camera)
    data = _read_toml(path)
    if camera:
        data["camera"] = {**(data.get("camera") or {}), **camera}
    return load_scene_dict(data, file=path, size=size)


def load_gltf_scene(path: Path | str, *, size: tuple[int, int] | None = None, camera: dict | None = None) -> Scene:
    """A ``.gltf``/``.glb`` file as a whole scene: its meshes, materials, first light and first camera.

    See :mod:`scenes.gltf` for what is read; a file without a perspective camera or without a spot or
    directional ``KHR_lights_punctual`` light is an error whose fix is a scene TOML that adds them.
    """
    from .gltf import load_gltf

    path = Path(path)
    content = load_gltf(path, name=path.stem, size=size)
    if camera:
        from .gltf import DEFAULT_WIDTH

        table = {"resolution": [DEFAULT_WIDTH, DEFAULT_WIDTH * 9 // 16], **camera}
        content.camera = _camera(_Reader("--camera"), table, size)
    wrap = (f"or write a scene TOML with that table and a shape {{type = \"gltf\", file = \"{path.name}\"}} "
            "(docs/SCENES.md, 'Evaluate your own scene'); `lrsm inspect` prints the bounds to place it")
    if content.camera is None:
        raise SceneError(path, "cameras", "the file places no perspective camera in its scene, so there is no view "
                         "to render", "pass --camera POS:TARGET:FOV (e.g. --camera 0,1.5,6:0,1,0:60), add a "
                         "perspective camera in the exporter, " + wrap.replace("that table", "a [camera] table"))
    if content.light is None:
        raise SceneError(path, "extensions.KHR_lights_punctual", "the file places no spot or directional light "
                         "(KHR_lights_punctual) in its scene", "add a spot or sun light in the exporter, "
                         + wrap.replace("that table", "a [light] table"))
    r = _Reader(path)
    _check_mesh(r, content.mesh, "meshes")
    return Scene(name=path.stem, meshes=(content.mesh,), materials=tuple(content.materials), light=content.light,
                 camera=content.camera, exposure=1.0, source=path, description=f"glTF scene {path.name}")
