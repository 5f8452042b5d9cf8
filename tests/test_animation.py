"""Keyframed animation: interpolation, slerp, rigid transforms, validation."""
import numpy as np
import pytest

from scenes import SceneError, load_scene, load_scene_dict
from scenes.animation import quat_from_axis_angle, slerp


def test_spot_sweep_interpolates_linearly():
    s = load_scene("cornell-spot-sweep")
    assert s.frame_count == 8
    mid = s.at_frame(3.5)
    np.testing.assert_allclose(mid.light.position, (0.0, 0.98, 0.0), atol=1e-12)
    np.testing.assert_allclose(s.at_frame(7).light.target, (0.6, -1.0, 0.0))
    # outside the keyframes the end values hold; outside the animation range is an error
    with pytest.raises(ValueError, match="outside the animation"):
        s.at_frame(8)


def test_box_move_is_rigid_and_others_static():
    s = load_scene("cornell-box-move")
    f0, f7 = s.at_frame(0), s.at_frame(7)
    a = {m.name: m for m in f0.meshes}
    b = {m.name: m for m in f7.meshes}
    # edge lengths of the moving box are preserved (rigid), its centre moved by the keyed translation
    e = lambda m: np.linalg.norm(m.positions[m.faces[:, 1]] - m.positions[m.faces[:, 0]], axis=1)
    np.testing.assert_allclose(e(a["small-box"]), e(b["small-box"]), rtol=1e-5)
    c0 = (a["small-box"].positions.min(0) + a["small-box"].positions.max(0)) / 2
    dc = b["small-box"].positions.mean(0) - a["small-box"].positions.mean(0)
    np.testing.assert_allclose(dc, (-0.835, 0.0, 0.17), atol=1e-5)
    # normals rotate with the box (20 degrees about y)
    ang = np.degrees(np.arccos(np.clip(np.sum(a["small-box"].normals * b["small-box"].normals, 1), -1, 1)))
    side = np.abs(a["small-box"].normals[:, 1]) < 0.5
    np.testing.assert_allclose(ang[side], 20.0, atol=1e-3)
    np.testing.assert_array_equal(a["large-box"].positions, b["large-box"].positions)
    assert c0[1] == pytest.approx(-0.7, abs=1e-6)


def test_slerp_halfway_and_quaternion_shortest_arc():
    v = slerp([1, 0, 0], [0, 1, 0], 0.5)
    np.testing.assert_allclose(v, [np.sqrt(0.5), np.sqrt(0.5), 0], atol=1e-12)
    q = slerp(quat_from_axis_angle([0, 1, 0], 0), quat_from_axis_angle([0, 1, 0], 90), 0.5)
    np.testing.assert_allclose(q, quat_from_axis_angle([0, 1, 0], 45), atol=1e-12)


def _base():
    import tomllib
    from scenes.loader import shipped_scenes

    return tomllib.loads(shipped_scenes()["cornell"].read_text())


@pytest.mark.parametrize(
    "anim, key",
    [
        ({"frames": 4, "objects": {"smal-box": [{"frame": 0}]}}, "animation.objects.smal-box"),
        ({"frames": 4, "light": [{"frame": 9, "position": [0, 0.9, 0]}]}, "animation.light[0].frame"),
        ({"frames": 4, "light": [{"frame": 0, "direction": [0, -1, 0]}]}, "animation.light[0].direction"),
        ({"frames": 4, "speed": 2}, "animation.speed"),
    ],
)
def test_bad_animation_names_key(anim, key):
    d = _base()
    d["animation"] = anim
    with pytest.raises(SceneError) as ei:
        load_scene_dict(d, file="x.toml")
    assert ei.value.key == key
    assert "x.toml" in str(ei.value)


def test_misspelled_shape_suggests_name():
    d = _base()
    d["animation"] = {"frames": 2, "objects": {"smal-box": [{"frame": 0}]}}
    with pytest.raises(SceneError, match="did you mean 'small-box'"):
        load_scene_dict(d, file="x.toml")
