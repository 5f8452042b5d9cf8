"""Small glTF 2.0 scenes written with pygltflib from numpy arrays, for the tests (no committed binaries).

:func:`write_room` writes a lit room: a textured floor (baseColorFactor x baseColorTexture, smooth
normals given), a back wall without normals (flat per the spec), a cube placed by a two-level node
hierarchy (translate -> rotate + scale) with a metallic-roughness material, an alpha-MASK card, a
KHR_lights_punctual spot (or directional) light and a perspective camera.  Keyword switches break one
thing each, for the bad-input tests.
"""
from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

__all__ = ["write_room", "look_quaternion"]


def look_quaternion(direction) -> list[float]:
    """Quaternion (x, y, z, w) turning the local -Z axis (glTF lights and cameras look down it) to ``direction``."""
    d = np.asarray(direction, dtype=np.float64)
    d /= np.linalg.norm(d)
    a = np.array([0.0, 0.0, -1.0])
    c = float(np.dot(a, d))
    if c < -0.999999:
        return [0.0, 1.0, 0.0, 0.0]
    axis = np.cross(a, d)
    q = np.array([axis[0], axis[1], axis[2], 1.0 + c])
    return [float(x) for x in q / np.linalg.norm(q)]


def _png(rgba: np.ndarray) -> bytes:
    from PIL import Image

    b = io.BytesIO()
    mode = "RGBA" if rgba.shape[2] == 4 else "RGB"
    Image.fromarray(rgba.astype(np.uint8), mode).save(b, format="PNG")
    return b.getvalue()


def _checker(n=8, px=8, a=(200, 60, 40), b=(230, 220, 200), alpha=False) -> np.ndarray:
    yy, xx = np.mgrid[0:n * px, 0:n * px] // px
    on = ((xx + yy) % 2).astype(bool)
    img = np.where(on[..., None], np.array(a, np.uint8), np.array(b, np.uint8))
    if alpha:
        al = np.where(on, 255, 0).astype(np.uint8)[..., None]
        img = np.concatenate([img, al], axis=2)
    return img


def _quad(size, y=0.0):
    s = size / 2
    p = np.array([[-s, y, s], [s, y, s], [s, y, -s], [-s, y, -s]], np.float32)
    n = np.tile(np.array([0, 1, 0], np.float32), (4, 1))
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)
    f = np.array([0, 1, 2, 2, 3, 0], np.uint32)
    return p, n, uv, f


def write_room(path, *, light: str = "spot", camera: bool = True, mesh: bool = True,
               required_extension: str | None = None, mode: int | None = None, external_buffer: bool = False,
               drop_buffer_file: bool = False, bad_texture: bool = False, mask: bool = True,
               metallic: float = 0.8, roughness: float = 0.5, zero_normal: bool = False,
               blend: bool = False) -> Path:
    """Write the test room to ``path`` (``.glb``, or ``.gltf`` + ``.bin`` with ``external_buffer``)."""
    import pygltflib as G

    path = Path(path)
    blob = bytearray()
    views, accessors = [], []

    def add_view(data: bytes, target=None) -> int:
        while len(blob) % 4:
            blob.append(0)
        views.append(G.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(data), target=target))
        blob.extend(data)
        return len(views) - 1

    def add_acc(a: np.ndarray, kind: str, indices=False) -> int:
        a = np.ascontiguousarray(a)
        ctype = G.UNSIGNED_INT if indices else G.FLOAT
        v = add_view(a.tobytes(), G.ELEMENT_ARRAY_BUFFER if indices else G.ARRAY_BUFFER)
        acc = G.Accessor(bufferView=v, componentType=ctype, count=len(a) if not indices else a.size, type=kind)
        if kind == "VEC3" and not indices:
            acc.min, acc.max = a.min(axis=0).tolist(), a.max(axis=0).tolist()
        accessors.append(acc)
        return len(accessors) - 1

    def prim(p, n, uv, f, mat):
        at = G.Attributes(POSITION=add_acc(p, "VEC3"))
        if n is not None:
            at.NORMAL = add_acc(n, "VEC3")
        if uv is not None:
            at.TEXCOORD_0 = add_acc(uv, "VEC2")
        return G.Primitive(attributes=at, indices=add_acc(f, "SCALAR", indices=True), material=mat,
                           mode=4 if mode is None else mode)

    tex_bytes = b"this is not an image" if bad_texture else _png(_checker())
    images = [G.Image(bufferView=add_view(tex_bytes), mimeType="image/png"),
              G.Image(bufferView=add_view(_png(_checker(4, 8, (40, 160, 60), (40, 160, 60), alpha=True))),
                      mimeType="image/png")]
    textures = [G.Texture(source=0), G.Texture(source=1)]
    pbr = G.PbrMetallicRoughness
    materials = [
        G.Material(name="floor", pbrMetallicRoughness=pbr(baseColorFactor=[0.9, 0.8, 0.7, 1.0],
                                                          baseColorTexture=G.TextureInfo(index=0),
                                                          metallicFactor=0.0, roughnessFactor=1.0)),
        G.Material(name="wall", pbrMetallicRoughness=pbr(baseColorFactor=[0.7, 0.7, 0.75, 1.0],
                                                         metallicFactor=0.0, roughnessFactor=0.9)),
        G.Material(name="metal", pbrMetallicRoughness=pbr(baseColorFactor=[0.6, 0.6, 0.6, 1.0],
                                                          metallicFactor=metallic, roughnessFactor=roughness)),
        G.Material(name="leaf", alphaMode="BLEND" if blend else "MASK" if mask else "OPAQUE",
                   alphaCutoff=None if blend else 0.5,
                   pbrMetallicRoughness=pbr(baseColorFactor=[1.0, 1.0, 1.0, 1.0],
                                            baseColorTexture=G.TextureInfo(index=1),
                                            metallicFactor=0.0, roughnessFactor=1.0)),
    ]
    meshes, nodes, root = [], [], []
    if mesh:
        fp, fn, fuv, ff = _quad(4.0)
        if zero_normal:
            fn = fn.copy()
            fn[2] = 0.0
        meshes.append(G.Mesh(name="floor", primitives=[prim(fp, fn, fuv, ff, 0)]))
        wp = np.array([[-2, 0, -2], [2, 0, -2], [2, 2.5, -2], [-2, 2.5, -2]], np.float32)
        wf = np.array([0, 1, 2, 2, 3, 0], np.uint32)
        meshes.append(G.Mesh(name="wall", primitives=[prim(wp, None, None, wf, 1)]))
        from scenes.geometry import cube

        cp, _cn, cuv, cf = cube()
        meshes.append(G.Mesh(name="cube", primitives=[prim(cp.astype(np.float32), None, cuv.astype(np.float32),
                                                           cf.reshape(-1).astype(np.uint32), 2)]))
        lp = np.array([[-0.5, 0, 0], [0.5, 0, 0], [0.5, 1, 0], [-0.5, 1, 0]], np.float32)
        luv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], np.float32)
        meshes.append(G.Mesh(name="leaf", primitives=[prim(lp, np.tile([0, 0, 1], (4, 1)).astype(np.float32),
                                                           luv, wf, 3)]))
        nodes += [G.Node(name="floor", mesh=0), G.Node(name="wall", mesh=1),
                  G.Node(name="cube-parent", translation=[0.6, 0.0, -0.6], children=[3]),
                  G.Node(name="cube", mesh=2, translation=[0.0, 0.45, 0.0],
                         rotation=[0.0, math.sin(math.radians(15)), 0.0, math.cos(math.radians(15))],
                         scale=[0.45, 0.45, 0.45]),
                  G.Node(name="leaf", mesh=3, translation=[-0.8, 0.0, 0.2])]
        root += [0, 1, 2, 4]
    ext = {}
    if light:
        lpos = np.array([0.3, 2.3, 1.2])
        if light == "spot":
            L = {"type": "spot", "color": [1.0, 0.95, 0.9], "intensity": 6.0,
                 "spot": {"innerConeAngle": math.radians(30), "outerConeAngle": math.radians(45)}}
            d = np.array([0.0, 0.0, -0.6]) - lpos
        elif light == "directional":
            L = {"type": "directional", "color": [1.0, 1.0, 1.0], "intensity": 2.0}
            d = np.array([0.3, -1.0, -0.5])
        else:
            L = {"type": light, "color": [1.0, 1.0, 1.0], "intensity": 5.0}
            d = np.array([0.0, -1.0, 0.0])
        ext["KHR_lights_punctual"] = {"lights": [L]}
        nodes.append(G.Node(name="light", translation=lpos.tolist(), rotation=look_quaternion(d),
                            extensions={"KHR_lights_punctual": {"light": 0}}))
        root.append(len(nodes) - 1)
    cameras = []
    if camera:
        cameras.append(G.Camera(type="perspective", perspective=G.Perspective(yfov=math.radians(50), aspectRatio=4 / 3,
                                                                              znear=0.05)))
        cpos = np.array([0.0, 1.4, 3.6])
        nodes.append(G.Node(name="camera", camera=0, translation=cpos.tolist(),
                            rotation=look_quaternion(np.array([0.0, 0.7, -0.5]) - cpos)))
        root.append(len(nodes) - 1)
    used = ["KHR_lights_punctual"] if light else []
    req = []
    if required_extension:
        used.append(required_extension)
        req.append(required_extension)
    g = G.GLTF2(asset=G.Asset(version="2.0", generator="lrsm tests"), scene=0, scenes=[G.Scene(nodes=root)],
                nodes=nodes, meshes=meshes, materials=materials, textures=textures, images=images,
                accessors=accessors, bufferViews=views, cameras=cameras, extensions=ext,
                extensionsUsed=used, extensionsRequired=req,
                buffers=[G.Buffer(byteLength=len(blob))])
    if external_buffer:
        bin_path = path.with_suffix(".bin")
        g.buffers[0].uri = bin_path.name
        if not drop_buffer_file:
            bin_path.write_bytes(bytes(blob))
        g.save_json(str(path))
    else:
        g.set_binary_blob(bytes(blob))
        g.save_binary(str(path))
    return path
