"""glTF 2.0 (``.gltf`` and ``.glb``) -> :class:`~scenes.model.Mesh`, materials, light and camera.

Parsing is pygltflib's (a maintained reader of the Khronos schema); this module
only turns its objects into the project's arrays, so the GL renderers and the
Mitsuba reference draw the very same data.  What is read and how:

* every mesh instance of the default scene (``scene``, else ``scenes[0]``, else
  every root node), placed by its node's world matrix (``matrix`` or
  ``T * R * S``, parents first); instances with a mirroring transform get their
  triangle winding reversed so normals stay on the front side;
* ``TRIANGLES`` primitives only (``mode`` 4); ``POSITION``, ``NORMAL`` (flat
  normals, one per triangle, when absent -- as the glTF spec requires),
  ``TEXCOORD_0`` (glTF's ``uv`` already has ``v = 0`` at the top row, the
  project's convention, so it is passed unchanged);
* materials: ``baseColorFactor`` x ``baseColorTexture`` (sRGB-decoded like every
  albedo texture) -> albedo; ``alphaMode: MASK`` with ``alphaCutoff`` -> alpha
  mask (base-colour alpha x factor alpha; ``BLEND`` is approximated the same
  way at 0.5); metallic-roughness -> our glossy lobe
  (see :func:`map_metallic_roughness`); everything else is dropped with one
  :class:`~scenes.errors.SceneWarning` per file naming what;
* ``KHR_lights_punctual``: the first spot or directional light placed in the
  scene; intensity is taken as radiant intensity (W/sr) for spots and
  irradiance (W/m^2) for directional lights, times ``color``, with no
  photometric conversion; spot ``cutoff_angle = outerConeAngle`` and
  ``beam_width = innerConeAngle`` (degrees);
* the first perspective camera placed in the scene: position and orientation
  from its node (looking down local -Z, +Y up), horizontal fov from ``yfov``
  and the aspect (``aspectRatio``, or the requested image size).

Every error names the file, the glTF object (``meshes[3].primitives[0]``) and
the fix.
"""
from __future__ import annotations

import base64
import math
import urllib.parse
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import SceneError, SceneWarning
from .model import Camera, DirectionalLight, Material, Mesh, SpotLight, Texture
from .textures import decode_rgba_bytes, load_rgba

__all__ = [
    "GltfContent",
    "load_gltf",
    "map_metallic_roughness",
    "SUPPORTED_EXTENSIONS",
    "DEFAULT_WIDTH",
    "DIELECTRIC_METALLIC_MAX",
]

#: Extensions this reader honours (anything else listed in ``extensionsRequired`` is an error).
SUPPORTED_EXTENSIONS = frozenset({"KHR_lights_punctual", "KHR_materials_emissive_strength"})
#: Image width used when a glTF camera is the scene camera and no size is requested (height from the aspect).
DEFAULT_WIDTH = 640
#: Below this ``metallic`` a material is treated as a dielectric: Lambert only (its 4 % specular is dropped).
DIELECTRIC_METALLIC_MAX = 0.05

_COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_MODES = {0: "POINTS", 1: "LINES", 2: "LINE_LOOP", 3: "LINE_STRIP", 4: "TRIANGLES", 5: "TRIANGLE_STRIP",
          6: "TRIANGLE_FAN"}


@dataclass
class GltfContent:
    """What a glTF file holds, in the project's model types.

    ``camera`` and ``light`` are None when the file has none; ``notes`` are the
    dropped features already reported as one warning.
    """

    mesh: Mesh
    materials: list[Material]
    light: SpotLight | DirectionalLight | None = None
    camera: Camera | None = None
    notes: list[str] = field(default_factory=list)


def map_metallic_roughness(metallic: float, roughness: float) -> tuple[float, float]:
    """glTF metallic-roughness -> (glossy_weight, glossy_alpha) of :class:`~scenes.model.Material`.

    Our BSDF is ``(1 - w) * albedo / pi + w * GGX(alpha)`` with a white (F = 1)
    conductor lobe.  The mapping: ``w = metallic`` (the metal fraction of the
    glTF mix), ``alpha = roughness**2`` (glTF's GGX alpha), clamped to
    ``[1e-3, 1]``; ``metallic < DIELECTRIC_METALLIC_MAX`` gives ``w = 0``
    (plain Lambert).  Dropped: the dielectric 4 % specular layer, the metal's
    base-colour tint of the specular lobe (ours is white), and the diffuse
    darkening of the metal part by base colour (ours keeps ``(1 - w)`` of it).
    """
    m = float(min(max(metallic, 0.0), 1.0))
    r = float(min(max(roughness, 0.0), 1.0))
    if m < DIELECTRIC_METALLIC_MAX:
        return 0.0, 0.15
    return m, float(min(max(r * r, 1e-3), 1.0))


class _Reader:
    def __init__(self, path: Path):
        self.path = path
        self.notes: dict[str, int] = {}
        try:
            from pygltflib import GLTF2
        except ImportError as exc:  # pragma: no cover - a declared dependency
            raise SceneError(path, None, "reading glTF needs pygltflib", "pip install pygltflib") from exc
        if not path.is_file():
            raise SceneError(path, None, "glTF file does not exist", "check the path")
        try:
            with open(path, "rb") as f:
                binary = f.read(4) == b"glTF"  # the GLB magic: judged by content, not by the file's suffix
            self.g = GLTF2().load_binary(str(path)) if binary else GLTF2().load_json(str(path))
        except Exception as exc:  # pygltflib raises whatever json/struct raise
            raise SceneError(path, None, f"not a readable glTF 2.0 file ({type(exc).__name__}: {exc})",
                             "re-export it as glTF 2.0 (.gltf + .bin or .glb)") from exc
        if self.g is None:
            raise SceneError(path, None, "not a readable glTF 2.0 file", "re-export it as glTF 2.0")
        self._buffers: dict[int, bytes] = {}

    def err(self, obj: str | None, msg: str, fix: str | None = None) -> SceneError:
        return SceneError(self.path, obj, msg, fix)

    def note(self, text: str) -> None:
        self.notes[text] = self.notes.get(text, 0) + 1

    # -- raw data ---------------------------------------------------------------------------------
    def _uri_bytes(self, uri: str, obj: str) -> bytes:
        if uri.startswith("data:"):
            try:
                return base64.b64decode(uri.split(",", 1)[1])
            except Exception as exc:
                raise self.err(obj, f"undecodable data URI ({exc})", "re-export the file") from exc
        p = self.path.parent / urllib.parse.unquote(uri)
        if not p.is_file():
            raise self.err(obj, f"external file '{uri}' not found (looked for {p})",
                           f"put '{uri}' next to {self.path.name}, or export a single .glb")
        return p.read_bytes()

    def buffer(self, i: int) -> bytes:
        if i not in self._buffers:
            b = self.g.buffers[i]
            obj = f"buffers[{i}]"
            if b.uri is None:
                blob = self.g.binary_blob()
                if blob is None:
                    raise self.err(obj, "buffer has no uri and the file has no binary chunk", "re-export the file")
                data = bytes(blob)
            else:
                data = self._uri_bytes(b.uri, obj)
            if len(data) < (b.byteLength or 0):
                raise self.err(obj, f"buffer holds {len(data)} bytes, byteLength says {b.byteLength}",
                               "re-export the file (the .bin does not match the .gltf)")
            self._buffers[i] = data
        return self._buffers[i]

    def view_bytes(self, i: int) -> tuple[bytes, int, int | None]:
        v = self.g.bufferViews[i]
        data = self.buffer(v.buffer)
        off = v.byteOffset or 0
        return data[off:off + v.byteLength], 0, v.byteStride

    def accessor(self, i: int, obj: str) -> np.ndarray:
        if i is None or i < 0 or i >= len(self.g.accessors):
            raise self.err(obj, f"accessor index {i} out of range", "re-export the file")
        a = self.g.accessors[i]
        aobj = f"accessors[{i}]"
        dt = _COMPONENTS.get(a.componentType)
        width = _WIDTH.get(a.type)
        if dt is None or width is None:
            raise self.err(aobj, f"unsupported accessor {a.type}/{a.componentType}", "re-export the file")
        if getattr(a, "sparse", None) is not None:
            raise self.err(aobj, "sparse accessors are not supported", "re-export without sparse accessors")
        if a.bufferView is None:
            out = np.zeros((a.count, width), dtype=dt)
        else:
            raw, _, stride = self.view_bytes(a.bufferView)
            item = np.dtype(dt).itemsize * width
            stride = stride or item
            off = a.byteOffset or 0
            need = off + stride * (a.count - 1) + item if a.count else 0
            if need > len(raw):
                raise self.err(aobj, f"accessor reads {need} bytes, its bufferView holds {len(raw)}",
                               "re-export the file")
            if stride == item:
                out = np.frombuffer(raw, dtype=dt, count=a.count * width, offset=off).reshape(a.count, width)
            else:
                buf = np.frombuffer(raw, dtype=np.uint8)[off:]
                rows = np.lib.stride_tricks.as_strided(buf, shape=(a.count, item), strides=(stride, 1))
                out = np.ascontiguousarray(rows).view(dt).reshape(a.count, width)
        if a.normalized and np.issubdtype(dt, np.integer):
            info = np.iinfo(dt)
            return np.maximum(out.astype(np.float64) / info.max, -1.0)
        return out.astype(np.float64) if dt == np.float32 else out

    # -- images -----------------------------------------------------------------------------------
    def image_rgba(self, tex_index: int, obj: str) -> tuple[np.ndarray, np.ndarray | None, str]:
        """Linear RGB, alpha (or None) and a name of ``textures[tex_index]``'s image."""
        if tex_index >= len(self.g.textures):
            raise self.err(obj, f"texture index {tex_index} out of range", "re-export the file")
        t = self.g.textures[tex_index]
        if t.sampler is not None and t.sampler < len(self.g.samplers or []):
            smp = self.g.samplers[t.sampler]
            if any(w not in (None, 10497) for w in (smp.wrapS, smp.wrapT)):
                self.note("sampler wrap modes CLAMP_TO_EDGE/MIRRORED_REPEAT (rendered as REPEAT)")
        src = t.source
        if src is None or src >= len(self.g.images):
            raise self.err(f"textures[{tex_index}]", "texture has no image source (an extension-only image?)",
                           "re-export the texture as PNG or JPEG")
        im = self.g.images[src]
        iobj = f"images[{src}]"
        name = im.name or (Path(urllib.parse.unquote(im.uri)).name if im.uri and not im.uri.startswith("data:")
                           else f"{self.path.name}:{iobj}")
        if im.uri is not None and not im.uri.startswith("data:"):
            p = self.path.parent / urllib.parse.unquote(im.uri)
            if not p.is_file():
                raise self.err(iobj, f"external image '{im.uri}' not found (looked for {p})",
                               f"put the image next to {self.path.name}, or export a single .glb")
            try:
                rgb, a = load_rgba(p)
            except SceneError as exc:
                raise self.err(iobj, f"image '{im.uri}' does not decode ({exc})",
                               "re-export the texture as PNG or JPEG") from exc
            return rgb, a, name
        if im.uri is not None:
            data = self._uri_bytes(im.uri, iobj)
        elif im.bufferView is not None:
            data, _, _ = self.view_bytes(im.bufferView)
        else:
            raise self.err(iobj, "image has neither uri nor bufferView", "re-export the file")
        try:
            rgb, a = decode_rgba_bytes(data)
        except ValueError as exc:
            raise self.err(iobj, f"image does not decode ({exc})", "re-export the texture as PNG or JPEG") from exc
        return rgb, a, name


def _quat_matrix(q) -> np.ndarray:
    x, y, z, w = (float(c) for c in q)
    n = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _local_matrix(node) -> np.ndarray:
    if node.matrix is not None:
        return np.asarray(node.matrix, dtype=np.float64).reshape(4, 4).T  # glTF stores column-major
    m = np.eye(4)
    s = np.asarray(node.scale if node.scale is not None else [1, 1, 1], dtype=np.float64)
    r = _quat_matrix(node.rotation if node.rotation is not None else [0, 0, 0, 1])
    m[:3, :3] = r * s[None, :]
    m[:3, 3] = node.translation if node.translation is not None else [0, 0, 0]
    return m


def _walk(g) -> list[tuple[int, np.ndarray]]:
    """(node index, world matrix) of every node of the default scene, parents first."""
    if g.scenes:
        sc = g.scenes[g.scene if g.scene is not None and g.scene < len(g.scenes) else 0]
        roots = list(sc.nodes or [])
    else:
        children = {c for n in g.nodes for c in (n.children or [])}
        roots = [i for i in range(len(g.nodes)) if i not in children]
    out, stack, seen = [], [(i, np.eye(4)) for i in reversed(roots)], set()
    while stack:
        i, parent = stack.pop()
        if i in seen or i >= len(g.nodes):
            continue
        seen.add(i)
        w = parent @ _local_matrix(g.nodes[i])
        out.append((i, w))
        stack += [(c, w) for c in reversed(g.nodes[i].children or [])]
    return out


def _material(rd: _Reader, mi: int | None, cache: dict) -> int:
    """Index into ``cache['list']`` of glTF material ``mi`` (None = the spec's default material)."""
    if mi in cache:
        return cache[mi]
    g = rd.g
    if mi is None:
        rd.note("primitives without a material get the glTF default (white, metallic 1, roughness 1)")
        pbr, name, obj, mat = None, "gltf-default", "materials[default]", None
    else:
        if mi >= len(g.materials):
            raise rd.err(f"materials[{mi}]", "material index out of range", "re-export the file")
        mat = g.materials[mi]
        pbr, obj = mat.pbrMetallicRoughness, f"materials[{mi}]"
        name = mat.name or f"material{mi}"
    factor = list(pbr.baseColorFactor) if pbr is not None and pbr.baseColorFactor is not None else [1, 1, 1, 1]
    metallic = pbr.metallicFactor if pbr is not None and pbr.metallicFactor is not None else 1.0
    rough = pbr.roughnessFactor if pbr is not None and pbr.roughnessFactor is not None else 1.0
    for c in factor:
        if not (isinstance(c, (int, float)) and math.isfinite(c) and 0 <= c <= 1):
            raise rd.err(f"{obj}.pbrMetallicRoughness.baseColorFactor", f"must be 4 numbers in [0, 1], got {factor}",
                         "fix the material")
    albedo = tuple(float(c) for c in factor[:3])
    tex = mask = None
    alpha_img = None
    if pbr is not None and pbr.baseColorTexture is not None:
        ti = pbr.baseColorTexture
        if (ti.texCoord or 0) != 0:
            rd.note("baseColorTexture on TEXCOORD_1+ (read as TEXCOORD_0)")
        if ti.extensions and "KHR_texture_transform" in ti.extensions:
            rd.note("KHR_texture_transform (ignored)")
        rgb, alpha_img, tname = rd.image_rgba(ti.index, f"{obj}.pbrMetallicRoughness.baseColorTexture")
        tex = Texture(name=tname, data=rgb * np.asarray(albedo, dtype=np.float32), source=str(rd.path))
    mode = (mat.alphaMode if mat is not None and mat.alphaMode else "OPAQUE").upper()
    cutoff = float(mat.alphaCutoff) if mat is not None and mat.alphaCutoff is not None else 0.5
    if mode == "BLEND" and (alpha_img is not None or factor[3] < 1):
        rd.note("alphaMode BLEND (approximated as MASK at alphaCutoff 0.5: cut-outs kept, partial transparency lost)")
        mode, cutoff = "MASK", 0.5
    if mode == "MASK":
        a = alpha_img if alpha_img is not None else np.ones((1, 1), dtype=np.float32)
        mask = Texture(name=(tex.name if tex else name) + ":alpha", data=a * float(factor[3]), source=str(rd.path))
    if pbr is not None and pbr.metallicRoughnessTexture is not None:
        rd.note("metallicRoughnessTexture (the factors are used)")
    if mat is not None:
        if mat.normalTexture is not None:
            rd.note("normalTexture")
        if mat.occlusionTexture is not None:
            rd.note("occlusionTexture")
        if mat.emissiveTexture is not None or any((mat.emissiveFactor or [0, 0, 0])):
            rd.note("emission (emissiveFactor/emissiveTexture)")
        for ext in (mat.extensions or {}):
            rd.note(f"material extension {ext}")
        if mat.doubleSided:
            rd.note("doubleSided (surfaces are lit on their front side only)")
    gw, ga = map_metallic_roughness(metallic, rough)
    if gw == 0.0 and metallic > 0:
        rd.note(f"metallic < {DIELECTRIC_METALLIC_MAX} (treated as 0)")
    if gw > 0:
        rd.note("metallic-roughness mapped to glossy weight = metallic, alpha = roughness^2 "
                "(white specular; metal tint dropped)")
    m = Material(name=name, albedo=albedo, albedo_texture=tex, glossy_weight=gw, glossy_alpha=ga,
                 alpha_mask=mask, alpha_cutoff=cutoff)
    cache[mi] = len(cache["list"])
    cache["list"].append(m)
    return cache[mi]


def _primitive(rd: _Reader, mesh_i: int, prim_i: int, prim, world: np.ndarray):
    obj = f"meshes[{mesh_i}].primitives[{prim_i}]"
    mode = 4 if prim.mode is None else int(prim.mode)
    if mode != 4:
        raise rd.err(obj, f"primitive mode {_MODES.get(mode, mode)} is not supported (TRIANGLES only)",
                     "triangulate the mesh in the exporter (e.g. Blender: Triangulate faces)")
    at = prim.attributes
    if at.POSITION is None:
        raise rd.err(obj, "primitive has no POSITION attribute", "re-export the mesh")
    if prim.targets:
        rd.note("morph targets (base shape used)")
    if at.JOINTS_0 is not None:
        rd.note("skins (bind pose used)")
    P = rd.accessor(at.POSITION, obj + ".attributes.POSITION")[:, :3].astype(np.float64)
    n = len(P)
    if prim.indices is not None:
        F = rd.accessor(prim.indices, obj + ".indices").reshape(-1).astype(np.int64)
    else:
        F = np.arange(n, dtype=np.int64)
    if F.size % 3 or F.size == 0:
        raise rd.err(obj, f"{F.size} indices is not a positive multiple of 3", "re-export the mesh")
    if F.min() < 0 or F.max() >= n:
        raise rd.err(obj + ".indices", f"index {int(F.max())} out of range ({n} vertices)", "re-export the mesh")
    F = F.reshape(-1, 3)
    UV = (rd.accessor(at.TEXCOORD_0, obj + ".attributes.TEXCOORD_0")[:, :2].astype(np.float64)
          if at.TEXCOORD_0 is not None else np.zeros((n, 2)))
    Pw = P @ world[:3, :3].T + world[:3, 3]
    flip = np.linalg.det(world[:3, :3]) < 0
    if flip:
        F = F[:, ::-1]
    fn = np.cross(Pw[F[:, 1]] - Pw[F[:, 0]], Pw[F[:, 2]] - Pw[F[:, 0]])
    fl = np.linalg.norm(fn, axis=1, keepdims=True)
    fn = fn / np.maximum(fl, 1e-30)
    if at.NORMAL is not None:
        N = rd.accessor(at.NORMAL, obj + ".attributes.NORMAL")[:, :3].astype(np.float64)
        N = N @ np.linalg.inv(world[:3, :3])  # inverse transpose, applied to row vectors
        ln = np.linalg.norm(N, axis=1)
        bad = ~(np.isfinite(ln) & (ln > 1e-12))
        N = N / np.where(bad, 1.0, ln)[:, None]
        if bad.any():
            rd.note(f"{int(bad.sum())} zero or invalid NORMAL value(s) (replaced by the face normal)")
            acc = np.zeros_like(N)
            for k in range(3):
                np.add.at(acc, F[:, k], fn)
            la = np.linalg.norm(acc, axis=1, keepdims=True)
            N[bad] = (acc / np.maximum(la, 1e-30))[bad]
        return Pw, N, UV, F
    # flat normals: one vertex per triangle corner
    idx = F.reshape(-1)
    return Pw[idx], np.repeat(fn, 3, axis=0), UV[idx], np.arange(idx.size, dtype=np.int64).reshape(-1, 3)


def _camera(rd: _Reader, ci: int, world: np.ndarray, size) -> Camera:
    cam = rd.g.cameras[ci]
    obj = f"cameras[{ci}]"
    if cam.type != "perspective" or cam.perspective is None:
        raise rd.err(obj, f"camera type '{cam.type}' is not supported", "add a perspective camera")
    yfov = cam.perspective.yfov
    if yfov is None or not (0 < yfov < math.pi):
        raise rd.err(obj + ".perspective.yfov", f"yfov must be in (0, pi) radians, got {yfov}", "fix the camera")
    aspect = cam.perspective.aspectRatio
    if size is not None:
        w, h = int(size[0]), int(size[1])
    else:
        a = float(aspect) if aspect and aspect > 0 else 16.0 / 9.0
        w, h = DEFAULT_WIDTH, max(1, int(round(DEFAULT_WIDTH / a)))
    a = w / h  # the image's aspect; yfov is kept, so the horizontal fov follows the image
    fov = math.degrees(2.0 * math.atan(math.tan(yfov / 2.0) * a))
    if not fov < 179.0:
        raise rd.err(obj + ".perspective.yfov", f"horizontal fov {fov:.1f} deg at aspect {a:.3f} is too wide",
                     "use a smaller yfov or a narrower image")
    r = world[:3, :3]
    fwd = -r[:, 2] / np.linalg.norm(r[:, 2])
    up = r[:, 1] / np.linalg.norm(r[:, 1])
    pos = world[:3, 3]
    return Camera(position=tuple(float(c) for c in pos), target=tuple(float(c) for c in pos + fwd),
                  up=tuple(float(c) for c in up), fov=fov, width=w, height=h)


def _light(rd: _Reader, li: int, world: np.ndarray):
    lights = (rd.g.extensions or {}).get("KHR_lights_punctual", {}).get("lights", [])
    obj = f"extensions.KHR_lights_punctual.lights[{li}]"
    if li >= len(lights):
        raise rd.err(obj, "light index out of range", "re-export the file")
    L = lights[li]
    kind = L.get("type")
    color = np.asarray(L.get("color", [1.0, 1.0, 1.0]), dtype=np.float64)
    inten = float(L.get("intensity", 1.0))
    val = color * inten
    if not (np.all(np.isfinite(val)) and np.all(val >= 0) and val.max() > 0):
        raise rd.err(obj, f"color x intensity must be >= 0 and positive somewhere, got {val.tolist()}",
                     "fix the light")
    r = world[:3, :3]
    d = -r[:, 2] / np.linalg.norm(r[:, 2])
    pos = world[:3, 3]
    if kind == "directional":
        return DirectionalLight(direction=tuple(float(c) for c in d), irradiance=tuple(float(c) for c in val))
    if kind == "spot":
        spot = L.get("spot", {}) or {}
        outer = float(spot.get("outerConeAngle", math.pi / 4))
        inner = float(spot.get("innerConeAngle", 0.0))
        if not (0 <= inner < outer <= math.pi / 2):
            raise rd.err(obj + ".spot", f"need 0 <= innerConeAngle < outerConeAngle <= pi/2, got {inner}, {outer}",
                         "fix the cone angles")
        if L.get("range") is not None:
            rd.note("light range (ignored: inverse-square falloff without cut-off)")
        return SpotLight(position=tuple(float(c) for c in pos), target=tuple(float(c) for c in pos + d),
                         cutoff_angle=math.degrees(outer), beam_width=math.degrees(inner),
                         intensity=tuple(float(c) for c in val))
    return None


def load_gltf(path: Path | str, *, name: str, size: tuple[int, int] | None = None) -> GltfContent:
    """Read a ``.gltf``/``.glb`` file: one mesh (all instances, world space), its materials, light, camera.

    Parameters
    ----------
    path : Path
    name : str
        Name of the returned mesh.
    size : (width, height), optional
        Image size for the glTF camera (default :data:`DEFAULT_WIDTH` wide at its ``aspectRatio``).

    Raises
    ------
    SceneError
        Naming the file, the glTF object and the fix.
    """
    path = Path(path)
    rd = _Reader(path)
    g = rd.g
    for ext in g.extensionsRequired or []:
        if ext not in SUPPORTED_EXTENSIONS:
            raise rd.err("extensionsRequired", f"required extension '{ext}' is not supported",
                         f"re-export without {ext} (supported: {', '.join(sorted(SUPPORTED_EXTENSIONS))})")
    if not g.meshes:
        raise rd.err("meshes", "the file has no mesh", "export the geometry too (not only cameras/lights)")
    mats: dict = {"list": []}
    Ps, Ns, UVs, Fs, Ms = [], [], [], [], []
    base = 0
    camera = light = None
    cam_count = light_count = 0
    for ni, world in _walk(g):
        node = g.nodes[ni]
        if node.mesh is not None:
            if node.mesh >= len(g.meshes):
                raise rd.err(f"nodes[{ni}].mesh", f"mesh index {node.mesh} out of range", "re-export the file")
            for pi, prim in enumerate(g.meshes[node.mesh].primitives):
                p, n, uv, f = _primitive(rd, node.mesh, pi, prim, world)
                mid = _material(rd, prim.material, mats)
                Ps.append(p), Ns.append(n), UVs.append(uv), Fs.append(f + base), Ms.append(np.full(len(f), mid))
                base += len(p)
        if node.camera is not None and node.camera < len(g.cameras or []):
            cam_count += 1
            if camera is None and (g.cameras[node.camera].type == "perspective"):
                camera = _camera(rd, node.camera, world, size)
        li = (node.extensions or {}).get("KHR_lights_punctual", {}).get("light")
        if li is not None:
            lt = _light(rd, int(li), world)
            if lt is None:
                rd.note("point lights (only spot and directional lights are supported)")
            else:
                light_count += 1
                if light is None:
                    light = lt
    if not Fs:
        raise rd.err("scenes", "no node of the default scene places a mesh",
                     "add the mesh to the scene in the exporter")
    if cam_count > 1:
        rd.note(f"{cam_count} cameras (the first perspective one is used)")
    if light_count > 1:
        rd.note(f"{light_count} lights (the first is used)")
    if g.animations:
        rd.note("animations")
    mesh = Mesh(name=name, positions=np.concatenate(Ps), normals=np.concatenate(Ns), uvs=np.concatenate(UVs),
                faces=np.concatenate(Fs), material_ids=np.concatenate(Ms))
    notes = [f"{k} x{v}" if v > 1 else k for k, v in rd.notes.items()]
    if notes:
        warnings.warn(SceneWarning(f"{path}: glTF features not rendered or approximated: " + "; ".join(notes)),
                      stacklevel=2)
    return GltfContent(mesh=mesh, materials=mats["list"], light=light, camera=camera, notes=notes)
