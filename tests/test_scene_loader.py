"""Scene loader: every user mistake names the file, the key and the fix; shipped scenes load;
Cornell's geometry is exactly Mitsuba's ``mi.cornell_box()``; Sponza has its documented size."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from scenes import AssetNotFoundError, SceneError, load_scene, load_scene_dict
from scenes.assets import search_path

BASE = {
    "name": "t",
    "camera": {"position": [0, 0, 3], "target": [0, 0, 0], "up": [0, 1, 0], "fov": 40, "resolution": [8, 8]},
    "light": {"type": "spot", "position": [0, 1, 0], "target": [0, -1, 0], "intensity": [1, 1, 1]},
    "materials": {"white": {"albedo": [0.8, 0.8, 0.8]}},
    "shapes": [{"name": "floor", "type": "rectangle", "material": "white"}],
}
SUN = {"type": "directional", "direction": [0, -1, 0], "irradiance": [1, 1, 1]}


def _edit(path: str, value, *, delete: str | None = None) -> dict:
    """BASE with the value at dotted ``path`` (``shapes.0.to_world``) replaced; ``delete`` removes a key there."""
    d = copy.deepcopy(BASE)
    *parents, last = path.split(".")
    node = d
    for p in parents:
        node = node[int(p)] if isinstance(node, list) else node[p]
    if delete is not None:
        node[last] = dict(node[last])
        node[last].pop(delete)
        node[last].update(value)
    else:
        node[int(last) if isinstance(node, list) else last] = value
    return d


def _obj(tmp_path, text: str, name="model.obj"):
    p = tmp_path / name
    p.write_text(text)
    return p


# (case id, scene dict, expected key, substrings of the message, fix expected)
ERRORS = [
    ("unknown-key", _edit("camera", {"postion": [0, 0, 3]}, delete="position"), "camera.postion",
     ["unknown key 'postion'", "did you mean 'position'"], True),
    ("unknown-light-key", _edit("light", {"intensty": [1, 1, 1]}, delete="intensity"), "light.intensty",
     ["did you mean 'intensity'"], True),
    ("unknown-top-key", {**{k: v for k, v in BASE.items() if k != "shapes"}, "shape": BASE["shapes"]}, "shape",
     ["unknown key 'shape'", "did you mean 'shapes'"], True),
    ("wrong-type-number", _edit("camera.fov", "wide"), "camera.fov", ["expected a number", "'wide'"], False),
    ("wrong-type-vector", _edit("light.intensity", 5), "light.intensity", ["expected a list of 3 numbers"], False),
    ("wrong-type-resolution", _edit("camera.resolution", [8.5, 8]), "camera.resolution",
     ["expected [width, height] integers"], False),
    ("wrong-type-shapes", _edit("shapes", {"name": "floor"}), "shapes", ["expected a non-empty array"], False),
    ("nan-transform", _edit("shapes.0.to_world", [{"translate": [math.nan, 0, 0]}]), "shapes[0].to_world[0].translate",
     ["expected a finite number", "nan"], False),
    ("zero-scale", _edit("shapes.0.to_world", [{"scale": [1, 0, 1]}]), "shapes[0].to_world[0].scale",
     ["zero scale makes the shape degenerate"], True),
    ("zero-intensity", _edit("light.intensity", [0, 0, 0]), "light.intensity", ["intensity must be positive"], True),
    ("negative-intensity", _edit("light.intensity", [-1, 1, 1]), "light.intensity", ["must be >= 0"], False),
    ("zero-irradiance", _edit("light", {**SUN, "irradiance": [0, 0, 0]}), "light.irradiance",
     ["irradiance must be positive"], True),
    ("zero-direction", _edit("light", {**SUN, "direction": [0, 0, 0]}), "light.direction", ["zero-length vector"], True),
    ("zero-up", _edit("camera.up", [0, 0, 0]), "camera.up", ["zero-length vector"], True),
    ("zero-rotation-axis", _edit("shapes.0.to_world", [{"rotate": [0, 0, 0, 30]}]), "shapes[0].to_world[0].rotate",
     ["zero-length vector"], True),
    ("camera-target-is-position", _edit("camera.target", [0, 0, 3]), "camera.target",
     ["camera target equals its position"], True),
    ("spot-target-is-position", _edit("light.target", [0, 1, 0]), "light.target",
     ["light target equals its position"], True),
    ("unknown-light-type", _edit("light.type", "point"), "light.type", ["unknown light type 'point'"], True),
    ("misspelt-light-type", _edit("light.type", "spott"), "light.type", ["did you mean 'spot'"], True),
    ("misspelt-light-type-key", _edit("light", {"tpye": "spot"}, delete="type"), "light.tpye",
     ["unknown key 'tpye'", "did you mean 'type'"], True),
    ("missing-light-type", _edit("light", {}, delete="type"), "light.type",
     ["missing required key", "type = \"spot\"", "directional"], True),
    ("unknown-material", _edit("shapes.0.material", "whte"), "shapes[0].material", ["did you mean 'white'"], True),
    ("albedo-above-one", _edit("materials.white.albedo", [1.2, 0.5, 0.5]), "materials.white.albedo",
     ["exceeds 1"], True),
]


@pytest.mark.parametrize("data,key,parts,has_fix", [e[1:] for e in ERRORS], ids=[e[0] for e in ERRORS])
def test_error_names_file_key_and_fix(tmp_path, data, key, parts, has_fix):
    f = tmp_path / "broken.toml"
    with pytest.raises(SceneError) as ei:
        load_scene_dict(data, file=f)
    e = ei.value
    msg = str(e)
    assert e.file == str(f) and e.key == key
    assert msg.startswith(f"{f}: key '{key}': "), msg
    for part in parts:
        assert part in msg, msg
    if has_fix:
        assert e.fix and f"(fix: {e.fix})" in msg


def test_typo_in_a_real_toml_file(tmp_path):
    f = tmp_path / "typo.toml"
    f.write_text(
        'name = "typo"\n[camera]\npostion = [0, 0, 3]\ntarget = [0, 0, 0]\nfov = 40\n'
        '[light]\ntype = "spot"\nposition = [0, 1, 0]\ntarget = [0, -1, 0]\nintensity = [1, 1, 1]\n'
        '[[shapes]]\ntype = "rectangle"\nmaterial = "m"\n[materials.m]\n'
    )
    with pytest.raises(SceneError, match=r"typo\.toml: key 'camera\.postion': unknown key 'postion'; "
                                         r"did you mean 'position'\?"):
        load_scene(f)


def test_invalid_toml_syntax_names_the_file(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("name = \n")
    with pytest.raises(SceneError, match=r"bad\.toml: invalid TOML"):
        load_scene(f)


def test_unknown_scene_name_suggests_the_closest():
    with pytest.raises(SceneError, match="did you mean 'cornell'"):
        load_scene("cornel")


def test_missing_obj_lists_every_place_looked_in(tmp_path, monkeypatch):
    import os

    monkeypatch.setenv("LRSM_ASSETS", os.pathsep.join([str(tmp_path / "a1"), str(tmp_path / "a2")]))
    f = tmp_path / "scene.toml"
    data = _edit("shapes.0", {"name": "m", "type": "obj", "file": "nowhere/model.obj"})
    with pytest.raises(AssetNotFoundError) as ei:
        load_scene_dict(data, file=f)
    e = ei.value
    assert e.key == "shapes[0].file" and e.file == str(f)
    places = [d / "nowhere/model.obj" for d in search_path(f)]
    assert len(places) >= 4 and e.searched == [str(p) for p in places]
    for p in places:
        assert str(p) in str(e)
    assert "LRSM_ASSETS" in str(e)  # the fix


def test_missing_texture_names_the_material_key(tmp_path):
    f = tmp_path / "scene.toml"
    data = _edit("materials.white", {"albedo_texture": "tex/missing.png"})
    with pytest.raises(AssetNotFoundError, match="asset 'tex/missing.png' not found") as ei:
        load_scene_dict(data, file=f)
    assert ei.value.key == "materials.white.albedo_texture"


def test_nan_in_obj_geometry(tmp_path):
    _obj(tmp_path, "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    data = _edit("shapes.0", {"name": "m", "type": "obj", "file": "model.obj"})
    with pytest.raises(SceneError, match=r"key 'shapes\[0\]': shape 'm' has NaN/Inf in its positions"):
        load_scene_dict(data, file=tmp_path / "scene.toml")


def test_degenerate_obj_geometry(tmp_path):
    _obj(tmp_path, "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")  # collinear: zero area
    data = _edit("shapes.0", {"name": "m", "type": "obj", "file": "model.obj"})
    with pytest.raises(SceneError, match=r"shape 'm' is degenerate .*fix: fix its transform"):
        load_scene_dict(data, file=tmp_path / "scene.toml")


def test_small_obj_loads_with_flipped_v(tmp_path):
    _obj(tmp_path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    data = _edit("shapes.0", {"name": "m", "type": "obj", "file": "model.obj"})
    s = load_scene_dict(data, file=tmp_path / "scene.toml")
    m = s.meshes[0]
    assert m.triangle_count == 1
    # OBJ's v = 0 is the bottom row; the project's is the top row
    np.testing.assert_allclose(sorted(m.uvs[:, 1].tolist()), [0.0, 1.0, 1.0])


# -- shipped scenes ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("name,triangles", [("cornell", 34), ("cornell-glossy", 34), ("occluder", 18)])
def test_shipped_scenes_load(name, triangles):
    s = load_scene(name, size=(32, 24))
    assert s.triangle_count == triangles
    assert (s.camera.width, s.camera.height) == (32, 24)
    for m in s.meshes:
        assert np.all(np.isfinite(m.positions))
        np.testing.assert_allclose(np.linalg.norm(m.normals, axis=1), 1.0, atol=1e-5)
        assert m.material_ids.max() < len(s.materials)


def test_cornell_glossy_has_its_glossy_materials():
    s = load_scene("cornell-glossy")
    g = {m.name: (m.glossy_weight, m.glossy_alpha) for m in s.materials if m.is_glossy}
    assert g == {"white-glossy": (0.5, 0.15)}


@pytest.mark.sponza
def test_sponza_size_and_materials():
    s = load_scene("sponza", size=(64, 36))
    assert s.triangle_count == 262_267
    assert len(s.materials) == 25
    assert all(m.albedo_texture is not None for m in s.materials)
    assert sorted(m.name[:5] for m in s.materials if m.alpha_mask is not None) == ["mat00", "mat03", "mat20"]
    lo, hi = s.bounds()
    np.testing.assert_allclose(lo, [-1921, -126, -1183], atol=2)
    np.testing.assert_allclose(hi, [1800, 1430, 1105], atol=2)


# -- Cornell is Mitsuba's Cornell box ------------------------------------------------------------------------

CORNELL_SHAPES = ("floor", "ceiling", "back", "green-wall", "red-wall", "small-box", "large-box")


@pytest.fixture
def scalar_mi():
    import mitsuba as mi

    prev = mi.variant()
    mi.set_variant("scalar_rgb")
    yield mi
    if prev is not None:
        mi.set_variant(prev)


def test_cornell_geometry_matches_mitsuba_cornell_box(scalar_mi):
    mi = scalar_mi
    ref = mi.cornell_box()
    ours = load_scene("cornell")
    meshes = {m.name: m for m in ours.meshes}
    assert set(meshes) == set(CORNELL_SHAPES)
    for name in CORNELL_SHAPES:
        d = {k: v for k, v in ref[name].items() if k != "bsdf"}
        shape = mi.load_dict(d)
        bb = shape.bbox()
        m = meshes[name]
        np.testing.assert_allclose(m.positions.min(axis=0), np.array(bb.min), atol=1e-5, err_msg=name)
        np.testing.assert_allclose(m.positions.max(axis=0), np.array(bb.max), atol=1e-5, err_msg=name)
        if ref[name]["type"] == "rectangle":  # one-sided BSDFs: the normal must point the same way too
            n = np.array(ref[name]["to_world"].inverse_transpose)[:3, :3] @ np.array([0.0, 0.0, 1.0])
            n /= np.linalg.norm(n)
            np.testing.assert_allclose(m.normals, np.broadcast_to(n, m.normals.shape), atol=1e-5, err_msg=name)
        mat = ours.materials[int(m.material_ids[0])]
        ref_bsdf = ref[ref[name]["bsdf"]["id"]]
        np.testing.assert_allclose(mat.albedo, ref_bsdf["reflectance"]["value"], rtol=1e-6, err_msg=name)
    # the camera: same position, viewing direction and (square image, so x = smaller axis) fov
    cam = np.array(ref["sensor"]["to_world"].matrix)
    np.testing.assert_allclose(ours.camera.position, cam[:3, 3], atol=1e-6)
    fwd = np.subtract(ours.camera.target, ours.camera.position)
    np.testing.assert_allclose(fwd / np.linalg.norm(fwd), cam[:3, 2], atol=1e-6)
    assert ours.camera.fov == pytest.approx(ref["sensor"]["fov"])
    assert ours.camera.width == ours.camera.height
