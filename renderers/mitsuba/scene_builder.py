"""``scenes.model.Scene`` -> Mitsuba 3 scene, from the very same numpy arrays the GL renderers draw.

Geometry is never re-tessellated or re-loaded from files: every
(mesh, material) group of the scene becomes one ``mi.Mesh`` whose vertex
positions, normals, uvs and faces are copied from the scene's arrays through
``mi.traverse``.  Materials, lights and the camera map one-to-one onto Mitsuba
plugins (see :mod:`scenes.model` for the conventions both sides share):

* ``Material`` -> ``diffuse`` (constant rgb, or a ``bitmap`` built from the
  already-linear float32 texture with ``raw=True`` so Mitsuba applies no sRGB
  decoding; when ``albedo_texture`` is set it *is* the reflectance and
  ``albedo`` is not used, as in Mitsuba's own OBJ/MTL handling); glossy ->
  ``blendbsdf(weight, diffuse, roughconductor(material='none', ggx, alpha))``;
  alpha mask -> ``mask`` BSDF whose opacity is the alpha texture binarised at
  ``alpha_cutoff`` (opaque where ``alpha >= cutoff``) and looked up with
  ``nearest`` filtering so the cut-off is exact.
* uvs are passed unchanged: ``v = 0`` is the top texture row, which is what
  Mitsuba's ``bitmap`` expects.
* ``SpotLight`` -> ``spot``; ``DirectionalLight`` -> ``directional``.
* ``Camera`` -> ``perspective`` (horizontal fov, ``fov_axis='x'``) with an
  ``hdrfilm`` (rgb, float32, ``box`` filter) and an ``independent`` sampler.
"""
from __future__ import annotations

import numpy as np

from scenes.model import Camera, DirectionalLight, Material, Mesh, Scene, SpotLight

__all__ = [
    "NEAR_CLIP_FRACTION",
    "FAR_CLIP_FACTOR",
    "build_bsdf",
    "build_meshes",
    "build_emitter",
    "build_sensor",
    "build_integrator",
    "build_scene",
]

#: Sensor near clip as a fraction of the scene's bounding-box diagonal: far below
#: any camera-to-surface distance in the shipped scenes (Cornell: 3.5e-4 units).
NEAR_CLIP_FRACTION = 1e-4
#: Sensor far clip as a multiple of (scene diagonal + camera distance to the scene centre).
FAR_CLIP_FACTOR = 4.0


def _bitmap(mi, data: np.ndarray):
    """An ``mi.Bitmap`` holding float32 ``data`` (H, W[, C]) verbatim (linear, row 0 = top)."""
    # a writable copy: nanobind refuses the scene's read-only arrays (and Mitsuba copies anyway)
    a = np.array(data, dtype=np.float32, order="C", copy=True)
    if a.ndim == 2:
        return mi.Bitmap(a[..., None], mi.Bitmap.PixelFormat.Y)
    return mi.Bitmap(a, mi.Bitmap.PixelFormat.RGB)


def build_bsdf(mi, material: Material):
    """The Mitsuba BSDF (an instantiated plugin) of one :class:`~scenes.model.Material`.

    Parameters
    ----------
    mi : module
        ``mitsuba`` with the target variant already set.
    material : scenes.model.Material
        Albedo in [0, 1] (or a linear float32 texture), glossy weight in [0, 1],
        GGX alpha in (0, 1], optional alpha mask with its cut-off in [0, 1].
    """
    if material.albedo_texture is not None:
        refl = {"type": "bitmap", "bitmap": _bitmap(mi, material.albedo_texture.data), "raw": True,
                "filter_type": "bilinear", "wrap_mode": "repeat"}
    else:
        refl = {"type": "rgb", "value": [float(c) for c in material.albedo]}
    bsdf: dict = {"type": "diffuse", "reflectance": refl}
    if material.glossy_weight > 0.0:
        # blendbsdf: weight 0 -> first nested BSDF, 1 -> second; the key names keep that order
        # whether Mitsuba iterates the nested objects by insertion or by name.
        bsdf = {
            "type": "blendbsdf",
            "weight": float(material.glossy_weight),
            "bsdf_0_diffuse": bsdf,
            "bsdf_1_glossy": {"type": "roughconductor", "material": "none", "distribution": "ggx",
                              "alpha": float(material.glossy_alpha)},
        }
    if material.alpha_mask is not None:
        opaque = (np.asarray(material.alpha_mask.data, dtype=np.float32) >= material.alpha_cutoff)
        bsdf = {
            "type": "mask",
            "opacity": {"type": "bitmap", "bitmap": _bitmap(mi, opaque.astype(np.float32)), "raw": True,
                        "filter_type": "nearest", "wrap_mode": "repeat"},
            "nested": bsdf,
        }
    return mi.load_dict(bsdf)


def _mi_mesh(mi, name: str, positions, normals, uvs, faces, bsdf):
    mesh = mi.Mesh(name, len(positions), len(faces), has_vertex_normals=True, has_vertex_texcoords=True)
    params = mi.traverse(mesh)
    # construct each buffer as the type the variant's mesh holds (a JIT array for llvm/cuda,
    # drjit.scalar.ArrayX* for scalar_rgb, where mi.Float is a plain float)
    for key, arr, dtype in (("vertex_positions", positions, np.float32), ("vertex_normals", normals, np.float32),
                            ("vertex_texcoords", uvs, np.float32), ("faces", faces, np.uint32)):
        params[key] = type(params[key])(np.ascontiguousarray(arr, dtype=dtype).ravel())
    params.update()
    mesh.set_bsdf(bsdf)
    return mesh


def _groups(mesh: Mesh):
    """Yield (material id, positions, normals, uvs, faces) per material, vertices compacted."""
    for mid in np.unique(mesh.material_ids):
        sel = mesh.faces[mesh.material_ids == mid]
        used, inverse = np.unique(sel.ravel(), return_inverse=True)
        yield (int(mid), mesh.positions[used], mesh.normals[used], mesh.uvs[used],
               inverse.reshape(-1, 3).astype(np.uint32))


def build_meshes(mi, scene: Scene) -> dict:
    """One ``mi.Mesh`` per (mesh, material) group, keyed ``"mesh<i>_mat<j>"`` (the mesh's id names both)."""
    bsdfs: dict[int, object] = {}
    out = {}
    for i, m in enumerate(scene.meshes):
        for mid, p, n, uv, f in _groups(m):
            if mid not in bsdfs:
                bsdfs[mid] = build_bsdf(mi, scene.materials[mid])
            # Mitsuba reserves '.' in object keys: the key is index-based, the mesh name readable
            key = f"mesh{i}_mat{mid}"
            out[key] = _mi_mesh(mi, f"{m.name}:{scene.materials[mid].name}", p, n, uv, f, bsdfs[mid])
    return out


def _up_for(direction: np.ndarray, preferred) -> list[float]:
    """``preferred`` unless it is (nearly) parallel to ``direction``; then a world axis that is not."""
    d = direction / np.linalg.norm(direction)
    for cand in (np.asarray(preferred, dtype=np.float64), np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])):
        c = cand / np.linalg.norm(cand)
        if abs(float(np.dot(c, d))) < 0.99:
            return [float(x) for x in c]
    raise AssertionError("unreachable: x and y axes cannot both be parallel to one direction")


def build_emitter(mi, light) -> dict:
    """Mitsuba emitter dict of a :class:`SpotLight` (W/sr, half-angles in degrees) or :class:`DirectionalLight`."""
    if isinstance(light, SpotLight):
        up = _up_for(light.direction, light.up)
        return {
            "type": "spot",
            "to_world": mi.ScalarTransform4f().look_at(origin=list(light.position), target=list(light.target), up=up),
            "intensity": {"type": "rgb", "value": [float(c) for c in light.intensity]},
            "cutoff_angle": float(light.cutoff_angle),
            "beam_width": float(light.beam_width),
        }
    if isinstance(light, DirectionalLight):
        return {
            "type": "directional",
            "direction": [float(c) for c in light.unit_direction],
            "irradiance": {"type": "rgb", "value": [float(c) for c in light.irradiance]},
        }
    raise TypeError(f"unsupported light {type(light).__name__}")


def _clips(scene: Scene, camera: Camera) -> tuple[float, float]:
    lo, hi = scene.bounds()
    diag = float(np.linalg.norm(hi - lo))
    dist = float(np.linalg.norm(np.asarray(camera.position) - (lo + hi) / 2))
    return NEAR_CLIP_FRACTION * diag, FAR_CLIP_FACTOR * (diag + dist)


def build_sensor(mi, scene: Scene, camera: Camera, *, spp: int = 16, seed: int = 0):
    """An instantiated ``perspective`` sensor for ``camera`` (image row 0 = top, x = camera right)."""
    near, far = _clips(scene, camera)
    return mi.load_dict({
        "type": "perspective",
        "fov": float(camera.fov),
        "fov_axis": "x",
        "near_clip": near,
        "far_clip": far,
        "to_world": mi.ScalarTransform4f().look_at(origin=list(camera.position), target=list(camera.target),
                                                   up=list(camera.up)),
        "film": {"type": "hdrfilm", "width": int(camera.width), "height": int(camera.height),
                 "pixel_format": "rgb", "component_format": "float32", "rfilter": {"type": "box"}},
        "sampler": {"type": "independent", "sample_count": int(spp), "seed": int(seed)},
    })


def build_integrator(mi, *, max_depth: int, kind: str = "path"):
    """A ``path`` (or ``volpath``, see :mod:`renderers.mitsuba.renderer`) integrator, emitters hidden.

    ``max_depth`` 2 = direct light only, 3 = direct + exactly one bounce (``rr_depth`` stays at
    its default 5, so Russian roulette never acts).
    """
    return mi.load_dict({"type": kind, "max_depth": int(max_depth), "hide_emitters": True})


def build_scene(mi, scene: Scene, *, camera: Camera | None = None):
    """The Mitsuba scene (geometry, materials, light, and a sensor for ``camera`` or the scene's camera)."""
    d = {"type": "scene", "emitter": build_emitter(mi, scene.light)}
    d.update(build_meshes(mi, scene))
    d["sensor"] = build_sensor(mi, scene, camera or scene.camera)
    return mi.load_dict(d)
