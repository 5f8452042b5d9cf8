"""OBJ/MTL robustness: masks, Kd x map_Kd, texture lookup, `s off`, concave polygons, warnings, overrides,
bad values named by file/line/key; `extends` replacing a table; files that are not scene TOMLs."""
from __future__ import annotations

import warnings

import numpy as np
import pytest
from PIL import Image

from scenes import SceneError, load_scene
from scenes.errors import SceneWarning
from scenes.obj import load_obj, triangulate_polygon
from scenes.textures import srgb_to_linear

HEAD = ('[camera]\nposition = [0, 0, 5]\ntarget = [0, 0, 0]\nfov = 40\nresolution = [8, 8]\n'
        '[light]\ntype = "directional"\ndirection = [0, 0, -1]\nirradiance = [1, 1, 1]\n')
QUAD = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"


def _load(path):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = load_obj(path, name="m")
    return out, [str(w.message) for w in caught if issubclass(w.category, SceneWarning)]


def _files(tmp_path, obj: str, mtl: str | None = None, mtl_name="model.mtl"):
    if mtl is not None:
        (tmp_path / mtl_name).write_text(mtl)
    p = tmp_path / "model.obj"
    p.write_text(obj)
    return p


def _png(path, arr, mode):
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.asarray(arr, np.uint8), mode).save(path)


def test_grey_map_d_is_a_mask_and_kd_multiplies_map_kd(tmp_path):
    _png(tmp_path / "Tex" / "Leaf.PNG", np.full((4, 4, 3), 200), "RGB")
    grey = np.zeros((4, 4), np.uint8)
    grey[:, 2:] = 255
    _png(tmp_path / "Tex" / "leaf_mask.png", grey, "L")
    p = _files(tmp_path, "mtllib model.mtl\n" + QUAD + "usemtl leaf\nf 1/1 2/2 3/3 4/4\n",
               "newmtl leaf\nKd 0.5 0.25 1\nmap_Kd tex\\leaf.png\nmap_d -imfchan m tex/leaf_mask.png\n")
    (mesh, mats), caught = _load(p)
    m = mats[0]
    exp = srgb_to_linear(np.array([200 / 255.0])) * np.array([0.5, 0.25, 1.0])
    np.testing.assert_allclose(m.albedo_texture.data[0, 0], exp, rtol=1e-6)  # Kd x map_Kd
    np.testing.assert_array_equal(m.alpha_mask.data[0], [0, 0, 1, 1])  # grey value, not dropped
    assert m.alpha_mask.name.endswith(":grey")
    assert caught == []


def test_missing_texture_names_the_mtllib_file_line_and_fix(tmp_path):
    (tmp_path / "mats").mkdir()
    p = _files(tmp_path, "mtllib mats/Scene.mtl\n" + QUAD + "usemtl a\nf 1 2 3\n",
               "# x\nnewmtl a\nmap_Kd nothere.png\n", mtl_name="mats/Scene.mtl")
    with pytest.raises(SceneError) as ei:
        load_obj(p, name="m")
    msg = str(ei.value)
    assert str(tmp_path / "mats" / "Scene.mtl") in msg and "line 3: map_Kd of material 'a'" in msg
    assert "relative to the MTL file" in msg and "LRSM_ASSETS" not in msg


def test_s_off_gives_flat_normals_and_default_is_smooth(tmp_path):
    # two faces of a cube corner sharing an edge, without vn
    body = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 -1\nv 0 1 -1\nf 1 2 3 4\nf 5 1 4 6\n"
    (flat, _), _ = _load(_files(tmp_path, "s off\n" + body))
    (smooth, _), _ = _load(_files(tmp_path, "s 1\n" + body))
    shared = lambda m: m.normals[np.all(np.isclose(m.positions, [0, 0, 0]), axis=1)]  # noqa: E731
    np.testing.assert_allclose(np.unique(np.round(shared(flat), 6), axis=0), [(-1, 0, 0), (0, 0, 1)], atol=1e-6)
    np.testing.assert_allclose(shared(smooth), [[-np.sqrt(0.5), 0, np.sqrt(0.5)]], atol=1e-6)


def test_concave_polygon_is_ear_clipped_and_a_bowtie_is_an_error(tmp_path):
    # an L of area 3 (fan triangulation from vertex 1 gives 4)
    L = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\n"
    (m, _), _ = _load(_files(tmp_path, L + "f 3 4 5 6 1 2\n"))
    p = m.positions.astype(np.float64)
    cr = np.cross(p[m.faces[:, 1]] - p[m.faces[:, 0]], p[m.faces[:, 2]] - p[m.faces[:, 0]])
    assert m.triangle_count == 4 and 0.5 * cr[:, 2].sum() == pytest.approx(3.0)
    assert np.all(cr[:, 2] > 0)  # every triangle keeps the polygon's orientation
    assert triangulate_polygon(np.array([[0, 0, 0], [1, 1, 0], [1, 0, 0], [0, 1, 0]], float)) is None
    assert triangulate_polygon(np.array([[0, 0, 0], [2, 1, 0], [2, 0, 0], [0, 1, 0]], float)) is None
    with pytest.raises(SceneError, match=r"line 5: f'.*not simple"):
        load_obj(_files(tmp_path, "v 0 0 0\nv 1 1 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 4\n"), name="m")


def test_unsupported_keys_warn_once_per_file_naming_each(tmp_path):
    mtl = ("newmtl a\nKd 0.5 0.5 0.5\nKe 1 1 1\nKs 0.5 0.5 0.5\nNs 50\nd 0.5\nbump b.png\n"
           "newmtl b\nKe 2 2 2\nmap_bump c.png\nKa 1 1 1\nillum 2\nTr 0\n")
    (_, mats), caught = _load(_files(tmp_path, "mtllib model.mtl\n" + QUAD + "usemtl a\nf 1 2 3\nusemtl b\nf 1 3 4\n", mtl))
    assert len(caught) == 1
    w = caught[0]
    assert str(tmp_path / "model.mtl") in w
    for part in ("Ke (emission) (line 3)", "Ks/Ns", "(line 4)", "d/Tr", "(line 6)", "bump map (line 7)"):
        assert part in w
    assert "Ka" not in w and "illum" not in w


@pytest.mark.parametrize("line, words", [
    ("Kd abc", "expected numbers, got 'abc'"),
    ("Kd 0.5 0.5", "expected 1 or 3 numbers, got 2"),
    ("Kd 5 -1 0.5", "value 5 must be in [0.0, 1.0]"),
    ("Kd nan", "expected finite numbers"),
    ("Kd spectral foo.spd", "not supported"),
])
def test_bad_mtl_values_name_file_line_and_key(tmp_path, line, words):
    p = _files(tmp_path, "mtllib model.mtl\n" + QUAD + "usemtl a\nf 1 2 3\n", f"newmtl a\n{line}\n")
    with pytest.raises(SceneError) as ei:
        load_obj(p, name="m")
    msg = str(ei.value)
    assert str(tmp_path / "model.mtl") in msg and "key 'line 2: Kd'" in msg and words in msg and "(fix: " in msg


def test_kd_single_value_is_grey(tmp_path):
    p = _files(tmp_path, "mtllib model.mtl\n" + QUAD + "usemtl a\nf 1 2 3\n", "newmtl a\nKd 0.3\n")
    (_, mats), _ = _load(p)
    assert mats[0].albedo == (0.3, 0.3, 0.3)


@pytest.mark.parametrize("face, words", [
    ("f 1/1/1 2/2/1 3/9/1", "texcoord index 9"),
    ("f 1/1/1 2/2/1 3/3/7", "normal index 7"),
    ("f 1//2 2//1 3//1", "normal index 2"),
    ("f 1 2 30", "vertex index 30"),
])
def test_face_indices_out_of_range_name_the_line(tmp_path, face, words):
    p = _files(tmp_path, QUAD + "vn 0 0 1\n" + face + "\n")
    with pytest.raises(SceneError) as ei:
        load_obj(p, name="m")
    assert f"key 'line 10: f'" in str(ei.value) and words in str(ei.value) and "out of range" in str(ei.value)


def test_zero_normal_warns_and_is_recomputed(tmp_path):
    (m, _), caught = _load(_files(tmp_path, QUAD + "vn 0 0 0\nvn 0 0 1\nf 1//1 2//2 3//2\n"))
    np.testing.assert_allclose(m.normals, np.tile([0, 0, 1], (3, 1)), atol=1e-6)
    assert len(caught) == 1 and "zero or non-finite vn" in caught[0] and "(line 11)" in caught[0]


def test_toml_overrides_for_obj_shapes(tmp_path):
    _files(tmp_path, "mtllib model.mtl\n" + QUAD + "usemtl a\nf 1/1 2/2 3/3 4/4\n", "newmtl a\nKd 0.2 0.3 0.4\n")
    sc = tmp_path / "s.toml"
    sc.write_text(HEAD + '[materials.gold]\nalbedo = [0.9, 0.7, 0.2]\nglossy = {weight = 0.5, alpha = 0.2}\n'
                  '[[shapes]]\ntype = "obj"\nfile = "model.obj"\nmaterial = "gold"\n'
                  '[[shapes]]\ntype = "obj"\nfile = "model.obj"\nalbedo = [0.1, 0.6, 0.1]\n'
                  'glossy = {weight = 0.3, alpha = 0.4}\n'
                  '[[shapes]]\ntype = "obj"\nfile = "model.obj"\n')
    s = load_scene(sc)
    mats = [s.materials[int(m.material_ids[0])] for m in s.meshes]
    assert mats[0].name == "gold" and mats[0].glossy_weight == 0.5
    assert mats[1].albedo == (0.1, 0.6, 0.1) and (mats[1].glossy_weight, mats[1].glossy_alpha) == (0.3, 0.4)
    assert mats[2].albedo == (0.2, 0.3, 0.4) and mats[2].glossy_weight == 0.0
    sc.write_text(HEAD + '[[shapes]]\ntype = "obj"\nfile = "model.obj"\nmaterial = "nope"\n')
    with pytest.raises(SceneError, match=r"shapes\[0\]\.material.*unknown material 'nope'"):
        load_scene(sc)


def test_obj_without_mtl_warns_grey(tmp_path):
    (_, mats), caught = _load(_files(tmp_path, QUAD + "f 1 2 3\n"))
    assert mats[0].albedo == (0.5, 0.5, 0.5)
    assert len(caught) == 1 and "no mtllib" in caught[0] and "albedo or material" in caught[0]


def test_extends_replace_switches_sun_to_spot(tmp_path):
    (tmp_path / "sun.toml").write_text(
        'extends = "cornell"\nname = "sun"\n[light]\nreplace = true\ntype = "directional"\n'
        'direction = [0.2, -1, -0.3]\nirradiance = [2, 2, 2]\n')
    (tmp_path / "spot.toml").write_text(
        'extends = "sun.toml"\nname = "spot"\n[light]\nreplace = true\ntype = "spot"\nposition = [0, 0.9, 0]\n'
        'target = [0, -1, 0]\nintensity = [3, 3, 3]\n')
    sun, spot = load_scene(tmp_path / "sun.toml"), load_scene(tmp_path / "spot.toml")
    assert sun.light.type == "directional" and spot.light.type == "spot"
    assert spot.light.cutoff_angle == 20.0 and spot.triangle_count == sun.triangle_count
    # without the marker the tables merge, and the sun's direction is an unknown spot key
    (tmp_path / "merge.toml").write_text(
        'extends = "sun.toml"\n[light]\ntype = "spot"\nposition = [0, 0.9, 0]\ntarget = [0, -1, 0]\n'
        'intensity = [3, 3, 3]\n')
    with pytest.raises(SceneError, match=r"light\.direction"):
        load_scene(tmp_path / "merge.toml")
    (tmp_path / "bad.toml").write_text('extends = "sun.toml"\n[light]\nreplace = "yes"\n')
    with pytest.raises(SceneError, match=r"light\.replace.*true or false"):
        load_scene(tmp_path / "bad.toml")


def test_non_toml_scene_files_get_a_clear_message(tmp_path):
    (tmp_path / "scene.xml").write_text("<scene version='3.0.0'/>")
    with pytest.raises(SceneError, match="Mitsuba XML scenes are not read.*glTF"):
        load_scene(tmp_path / "scene.xml")
    (tmp_path / "m.obj").write_text(QUAD + "f 1 2 3\n")
    with pytest.raises(SceneError, match="scene TOML"):
        load_scene(tmp_path / "m.obj")


def test_kd_times_map_kd_can_be_switched_off_per_shape(tmp_path):
    _png(tmp_path / "t.png", np.full((2, 2, 3), 255), "RGB")
    _files(tmp_path, "mtllib model.mtl\n" + QUAD + "usemtl a\nf 1/1 2/2 3/3\n", "newmtl a\nKd 0.5 0.5 0.5\nmap_Kd t.png\n")
    sc = tmp_path / "s.toml"
    base = HEAD + '[[shapes]]\ntype = "obj"\nfile = "model.obj"\n'
    sc.write_text(base)
    assert load_scene(sc).materials[0].albedo_texture.data.max() == pytest.approx(0.5)
    sc.write_text(base + "kd_times_map_kd = false\n")
    assert load_scene(sc).materials[0].albedo_texture.data.max() == pytest.approx(1.0)
    sc.write_text(base + 'kd_times_map_kd = "no"\n')
    with pytest.raises(SceneError, match=r"shapes\[0\]\.kd_times_map_kd.*true or false"):
        load_scene(sc)
