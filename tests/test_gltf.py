"""glTF 2.0 scenes: what is read (transforms, normals, materials, light, camera), bad input, GL-vs-Mitsuba parity."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from gltf_factory import write_room
from harness.cli import main
from scenes import load_scene
from scenes.errors import SceneError, SceneWarning
from scenes.gltf import load_gltf, map_metallic_roughness
from scenes.model import DirectionalLight, SpotLight

SIZE = (160, 120)


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    return write_room(tmp_path_factory.mktemp("gltf") / "room.glb")


def _load(path, **kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        s = load_scene(str(path), size=kw.get("size", SIZE))
    return s, [w for w in caught if issubclass(w.category, SceneWarning)]


def test_whole_scene_geometry_and_transforms(room):
    s, _ = _load(room)
    assert s.triangle_count == 2 + 2 + 12 + 2
    lo, hi = s.bounds()
    np.testing.assert_allclose(lo, [-2, 0, -2], atol=1e-6)
    np.testing.assert_allclose(hi, [2, 2.5, 2], atol=1e-6)
    m = s.meshes[0]
    cube = np.flatnonzero(m.material_ids == [x.name for x in s.materials].index("metal"))
    p = m.positions[m.faces[cube].ravel()].astype(np.float64)
    # parent translate (0.6, 0, -0.6) then child translate (0, 0.45, 0), rotate 30 deg about Y, scale 0.45
    np.testing.assert_allclose(p.mean(axis=0), [0.6, 0.45, -0.6], atol=1e-6)
    np.testing.assert_allclose(p[:, 1].min(), 0.0, atol=1e-6)
    # a corner of the cube: R_y(30) (0.45, 0.45, 0.45) + centre
    c, sn = math.cos(math.radians(30)), math.sin(math.radians(30))
    corner = np.array([0.45 * c + 0.45 * sn, 0.45, -0.45 * sn + 0.45 * c]) + [0.6, 0.45, -0.6]
    assert np.min(np.linalg.norm(p - corner, axis=1)) < 1e-5


def test_flat_normals_when_absent_and_smooth_when_given(room):
    s, _ = _load(room)
    m = s.meshes[0]
    names = [x.name for x in s.materials]
    cube = m.faces[m.material_ids == names.index("metal")]
    n = m.normals[cube].astype(np.float64)  # (12, 3 corners, 3)
    # flat: the three corners of each triangle share the face normal, which points out of the cube
    np.testing.assert_allclose(n[:, 0], n[:, 1], atol=1e-6)
    np.testing.assert_allclose(n[:, 0], n[:, 2], atol=1e-6)
    p = m.positions[cube].astype(np.float64)
    centre = p.reshape(-1, 3).mean(axis=0)
    assert np.all(np.sum((p.mean(axis=1) - centre) * n[:, 0], axis=1) > 0)
    wall = m.faces[m.material_ids == names.index("wall")]
    np.testing.assert_allclose(m.normals[wall].reshape(-1, 3), np.tile([0, 0, 1], (6, 1)), atol=1e-6)


def test_materials_factor_times_texture_mask_and_glossy(room):
    s, caught = _load(room)
    mats = {m.name: m for m in s.materials}
    floor = mats["floor"]
    # the checker's light squares are sRGB (230, 220, 200) times baseColorFactor (0.9, 0.8, 0.7)
    from scenes.textures import srgb_to_linear

    exp = srgb_to_linear(np.array([230, 220, 200]) / 255.0) * np.array([0.9, 0.8, 0.7])
    np.testing.assert_allclose(floor.albedo_texture.data[0, 0], exp, rtol=1e-5)
    leaf = mats["leaf"]
    assert leaf.alpha_mask is not None and leaf.alpha_cutoff == 0.5
    assert set(np.unique(leaf.alpha_mask.data)) == {0.0, 1.0}
    assert mats["metal"].glossy_weight == pytest.approx(0.8) and mats["metal"].glossy_alpha == pytest.approx(0.25)
    assert mats["wall"].glossy_weight == 0.0
    assert len(caught) == 1 and "metallic-roughness" in str(caught[0].message)


def test_metallic_roughness_mapping():
    assert map_metallic_roughness(0.0, 0.3) == (0.0, 0.15)
    assert map_metallic_roughness(1.0, 0.5) == (1.0, 0.25)
    assert map_metallic_roughness(1.0, 0.0)[1] == 1e-3
    assert map_metallic_roughness(0.02, 1.0)[0] == 0.0


def test_spot_light_and_camera_conventions(room):
    s, _ = _load(room)
    L = s.light
    assert isinstance(L, SpotLight)
    assert L.cutoff_angle == pytest.approx(45.0) and L.beam_width == pytest.approx(30.0)
    np.testing.assert_allclose(L.intensity, [6.0, 5.7, 5.4])
    d = np.array([0.0, 0.0, -0.6]) - np.array([0.3, 2.3, 1.2])
    np.testing.assert_allclose(L.direction, d / np.linalg.norm(d), atol=1e-9)
    cam = s.camera
    # yfov 50 deg at the image's 4:3 aspect -> horizontal fov
    assert cam.fov == pytest.approx(math.degrees(2 * math.atan(math.tan(math.radians(25)) * 4 / 3)))
    f = np.subtract(cam.target, cam.position)
    d = np.array([0.0, 0.7, -0.5]) - np.array([0.0, 1.4, 3.6])
    np.testing.assert_allclose(f / np.linalg.norm(f), d / np.linalg.norm(d), atol=1e-9)
    # default size from aspectRatio
    s2, _ = _load(room, size=None)
    assert (s2.camera.width, s2.camera.height) == (640, 480)


def test_directional_light_irradiance(tmp_path):
    s, _ = _load(write_room(tmp_path / "sun.glb", light="directional"))
    assert isinstance(s.light, DirectionalLight)
    np.testing.assert_allclose(s.light.irradiance, [2.0, 2.0, 2.0])
    d = np.array([0.3, -1.0, -0.5])
    np.testing.assert_allclose(s.light.unit_direction, d / np.linalg.norm(d), atol=1e-9)


def test_external_buffer_gltf_and_toml_shape(tmp_path):
    g = write_room(tmp_path / "room.gltf", external_buffer=True)
    toml = tmp_path / "wrap.toml"
    toml.write_text(
        '[camera]\nposition = [0, 1.5, 4]\ntarget = [0, 0.7, 0]\nfov = 60\nresolution = [64, 48]\n'
        '[light]\ntype = "directional"\ndirection = [0, -1, -0.3]\nirradiance = [1, 1, 1]\n'
        '[materials.red]\nalbedo = [0.8, 0.1, 0.1]\n'
        '[[shapes]]\ntype = "gltf"\nfile = "room.gltf"\nto_world = [{translate = [0, 1, 0]}]\n'
        '[[shapes]]\nname = "red-room"\ntype = "gltf"\nfile = "room.gltf"\nmaterial = "red"\n')
    s, _ = _load(toml)
    a, b = s.meshes
    np.testing.assert_allclose(a.positions.min(axis=0), [-2, 1, -2], atol=1e-6)
    assert {s.materials[i].name for i in np.unique(b.material_ids)} == {"red"}
    assert len(s.materials) == 1 + 4


@pytest.mark.parametrize("kw, obj, words", [
    ({"mesh": False}, "meshes", "no mesh"),
    ({"required_extension": "KHR_draco_mesh_compression"}, "extensionsRequired", "KHR_draco_mesh_compression"),
    ({"mode": 1}, "meshes[0].primitives[0]", "LINES"),
    ({"external_buffer": True, "drop_buffer_file": True}, "buffers[0]", "not found"),
    ({"bad_texture": True}, "images[0]", "does not decode"),
    ({"camera": False}, "cameras", "camera"),
    ({"light": "point"}, "extensions.KHR_lights_punctual", "light"),
])
def test_bad_gltf_names_file_object_and_fix(tmp_path, capsys, kw, obj, words):
    p = write_room(tmp_path / ("bad.gltf" if kw.get("external_buffer") else "bad.glb"), **kw)
    with pytest.raises(SceneError) as ei:
        load_scene(str(p))
    msg = str(ei.value)
    assert str(p) in msg and f"'{obj}'" in msg and words in msg and "(fix: " in msg
    assert main(["inspect", str(p)]) == 2
    assert f"'{obj}'" in capsys.readouterr().err


def test_gltf_under_obj_type_is_named(tmp_path, room):
    toml = tmp_path / "s.toml"
    toml.write_text(f'[camera]\nposition = [0, 1, 4]\ntarget = [0, 0, 0]\nfov = 60\n'
                    f'[light]\ntype = "directional"\ndirection = [0, -1, 0]\nirradiance = [1, 1, 1]\n'
                    f'[[shapes]]\ntype = "obj"\nfile = "{room}"\n')
    with pytest.raises(SceneError, match=r"shapes\[0\]\.type.*use type = \"gltf\""):
        load_scene(toml)


def test_zero_normal_is_replaced_with_a_warning(tmp_path):
    s, caught = _load(write_room(tmp_path / "z.glb", zero_normal=True))
    assert np.all(np.abs(np.linalg.norm(s.meshes[0].normals, axis=1) - 1) < 1e-5)
    assert any("zero or invalid NORMAL" in str(w.message) for w in caught)


def test_gl_direct_matches_mitsuba_on_gltf_scene(room, tmp_path):
    from harness.parity import run_parity

    s, _ = _load(room)
    res, _ = run_parity(s, spp=32, cache_dir=tmp_path)
    # the bar for user scenes: SSIM >= 0.95 and the mean within 3 %
    assert res.ssim >= 0.95 and res.ssim_masked >= 0.98
    np.testing.assert_allclose(res.mean_gl, res.mean_ref, rtol=0.03)
    assert res.relmse_masked < 0.01
    assert max(res.mean_ref) > 0.01  # the scene is lit: not a black-vs-black comparison


def test_inspect_prints_counts_bounds_materials_and_writes_preview(room, tmp_path, capsys):
    png = tmp_path / "p.png"
    assert main(["inspect", str(room), "--size", "64x48", "--preview", str(png)]) == 0
    out = capsys.readouterr().out
    assert "triangles  18 in 1 mesh(es)" in out
    assert "min (-2, 0, -2)  max (2, 2.5, 2)" in out
    assert "glossy weight 0.8 alpha 0.25" in out and "alpha mask" in out
    assert "spot at (0.3, 2.3, 1.2)" in out and "64x48" in out
    assert "warnings   1" in out and "metallic-roughness" in out
    from PIL import Image

    im = np.asarray(Image.open(png))
    assert im.shape[:2] == (48, 64) and im.max() > 50  # lit, not black


def test_blend_is_approximated_as_a_mask_and_opaque_has_none(tmp_path):
    s, caught = _load(write_room(tmp_path / "b.glb", blend=True))
    leaf = {m.name: m for m in s.materials}["leaf"]
    assert leaf.alpha_mask is not None and leaf.alpha_cutoff == 0.5
    assert any("alphaMode BLEND" in str(w.message) for w in caught)
    s, _ = _load(write_room(tmp_path / "o.glb", mask=False))
    assert {m.name: m for m in s.materials}["leaf"].alpha_mask is None


def test_interleaved_strided_accessors_and_data_uri_buffers(tmp_path):
    import base64

    import pygltflib as G

    # one quad, POSITION and NORMAL interleaved in one bufferView (byteStride 24), ushort indices
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    n = np.tile(np.array([0, 0, 1], np.float32), (4, 1))
    inter = np.concatenate([p, n], axis=1).tobytes()
    idx = np.array([0, 1, 2, 2, 3, 0], np.uint16).tobytes()
    blob = inter + idx
    g = G.GLTF2(asset=G.Asset(version="2.0"), scene=0, scenes=[G.Scene(nodes=[0])],
                nodes=[G.Node(mesh=0, matrix=[2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 5, 0, 0, 1])],
                meshes=[G.Mesh(primitives=[G.Primitive(attributes=G.Attributes(POSITION=0, NORMAL=1), indices=2)])],
                bufferViews=[G.BufferView(buffer=0, byteOffset=0, byteLength=len(inter), byteStride=24),
                             G.BufferView(buffer=0, byteOffset=len(inter), byteLength=len(idx))],
                accessors=[G.Accessor(bufferView=0, byteOffset=0, componentType=G.FLOAT, count=4, type="VEC3"),
                           G.Accessor(bufferView=0, byteOffset=12, componentType=G.FLOAT, count=4, type="VEC3"),
                           G.Accessor(bufferView=1, componentType=G.UNSIGNED_SHORT, count=6, type="SCALAR")],
                buffers=[G.Buffer(byteLength=len(blob),
                                  uri="data:application/octet-stream;base64," + base64.b64encode(blob).decode())])
    path = tmp_path / "quad.gltf"
    g.save_json(str(path))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        c = load_gltf(path, name="q")
    m = c.mesh
    # column-major matrix: scale 2, then translate x by 5
    np.testing.assert_allclose(m.positions[m.faces.ravel()].max(axis=0), [7, 2, 0])
    np.testing.assert_allclose(m.normals, np.tile([0, 0, 1], (4, 1)), atol=1e-6)
    assert m.triangle_count == 2 and c.camera is None and c.light is None
    # no material: the spec's default (white, metallic 1, roughness 1), said in the warning
    assert c.materials[0].albedo == (1.0, 1.0, 1.0) and c.materials[0].glossy_weight == 1.0
    assert any("glTF default" in str(w.message) for w in caught)


def test_camera_flag_gives_a_camera_less_file_a_view(tmp_path, capsys):
    p = write_room(tmp_path / "nocam.glb", camera=False)
    assert main(["inspect", str(p)]) == 2
    assert "--camera POS:TARGET:FOV" in capsys.readouterr().err
    assert main(["inspect", str(p), "--camera", "0,1.5,6:0,1,0:60", "--size", "64x36"]) == 0
    out = capsys.readouterr().out
    assert "camera     at (0, 1.5, 6) looking at (0, 1, 0), up (0, 1, 0), horizontal fov 60 deg, 64x36" in out
    with pytest.raises(SystemExit) as ei:  # checked like a [camera] table, by the flag's parser (exit 2)
        main(["inspect", str(p), "--camera", "0,1.5,6:0,1.5,6:60"])
    assert ei.value.code == 2
    assert "--camera: '0,1.5,6:0,1.5,6:60': key 'camera.target'" in capsys.readouterr().err
    # every rule of a [camera] table, reported for the flag before any scene loads
    with pytest.raises(SystemExit) as ei:
        main(["inspect", "cornell", "--camera", "0,3,0:0,0,0:60"])
    assert ei.value.code == 2
    err = capsys.readouterr().err
    assert "key 'camera.up': up vector is parallel" in err and "cornell.toml" not in err
    s = load_scene("cornell", camera={"fov": 20.0})
    assert s.camera.fov == 20.0 and s.camera.position == (0.0, 0.0, 3.9)


def test_file_kind_is_read_from_its_content_not_its_suffix(tmp_path, room):
    """A binary glTF saved as ``.gltf`` (and a JSON one as ``.glb``) loads: the GLB magic decides, not
    the suffix (a .glb named .gltf failed with a UnicodeDecodeError)."""
    import shutil

    ref, _ = _load(room)
    as_gltf = tmp_path / "binary.gltf"
    shutil.copy(room, as_gltf)
    s, _ = _load(as_gltf)
    assert s.triangle_count == ref.triangle_count > 0
    (tmp_path / "j").mkdir()
    json_room = write_room(tmp_path / "j" / "room.gltf", external_buffer=True)
    as_glb = json_room.with_name("json.glb")
    shutil.copy(json_room, as_glb)
    s2, _ = _load(as_glb)
    assert s2.triangle_count == ref.triangle_count
