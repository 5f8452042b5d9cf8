"""Known truth: a one-bounce image does not depend on the scene's unit or where it stands.

Scaling every position by s (and a spot light's intensity by s^2, so the irradiance stays) or
translating the whole scene leaves the true image unchanged.  Every GL technique must reproduce
that; a length hard-coded in world units, or a grid fitted with an absolute epsilon, would show up
here.  Scales by powers of two are exact in floating point, so there the image must be the same bit
for bit; for other scales and for translations LRSM and RSM keep 99.5 % of the pixels within 1e-3
(at 160x90: relMSE <= 1e-9 on leak-window and occluder).  VCT is tested at powers of two only: with a scale of 10, rounding moved a leak-window wall
across a voxel face and its mean indirect by 1.13x -- a change of grid placement, which its knob
``grid_phase`` measures (renderers/vct/README.md).
"""
from __future__ import annotations

import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

from harness.metrics import relmse
from renderers.registry import create_renderer
from scenes.loader import load_scene_dict
from scenes.transform import transform_scene_data

DATA = Path(__file__).resolve().parents[1] / "scenes" / "data"
SIZE = (64, 36)


def transformed(name: str, scale: float = 1.0, shift=(0.0, 0.0, 0.0)):
    """Shipped scene ``name`` with every position p -> scale p + shift (camera, light, shapes, leak boxes)."""
    path = DATA / f"{name}.toml"
    data = transform_scene_data(tomllib.loads(path.read_text()), scale=scale, shift=shift)
    return load_scene_dict(data, file=path, size=SIZE)


@pytest.fixture(scope="module", params=["lrsm", "rsm", "vct"])
def renderer(request):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = create_renderer(request.param)
    yield request.param, r
    r.close()


@pytest.mark.parametrize("scene", ["cornell", "leak-window"])
def test_power_of_two_scale_leaves_the_image_bit_for_bit(renderer, scene):
    _, r = renderer
    base = r.render(transformed(scene), config={})
    for s in (4.0, 0.25):
        f = r.render(transformed(scene, scale=s), config={})
        for image in ("indirect", "total"):
            err = relmse(base.images[image], f.images[image]).value
            assert err < 1e-10, (scene, s, image, err)


@pytest.mark.parametrize("scene", ["cornell", "occluder", "leak-window"])
def test_any_scale_and_translation_leave_lrsm_and_rsm_unchanged(renderer, scene):
    """A length in world units would change most pixels; rounding may flip the odd pixel whose
    geometry is degenerate (a receiver in the plane of a sender's edge, a silhouette on a sample
    point: 0-4 of 2304 pixels here, one of them from 0.024 to 0).  So: 99.5 % of the pixels within
    1e-3 of the pixel's value (plus 1e-3 of the mean), and the mean within 3 %."""
    name, r = renderer
    if name == "vct":
        pytest.skip("VCT's grid placement moves with rounding: measured by its grid_phase knob instead")
    base = r.render(transformed(scene), config={}).images["indirect"]
    for kw in ({"scale": 10.0}, {"scale": 0.1}, {"shift": (50.0, 20.0, -30.0)}):
        f = r.render(transformed(scene, **kw), config={}).images["indirect"]
        close = np.all(np.abs(f - base) <= 1e-3 * np.abs(base) + 1e-3 * base.mean(), axis=-1)
        assert close.mean() >= 0.995, (scene, kw, int((~close).sum()))
        assert f.mean() == pytest.approx(base.mean(), rel=0.03), (scene, kw)


def test_transform_scene_data_moves_everything_and_copies():
    data = tomllib.loads((DATA / "cornell.toml").read_text())
    before = repr(data)
    d = transform_scene_data(data, scale=2.0, rotate_y=90.0, shift=(1.0, 0.0, 0.0))
    assert repr(data) == before  # the input is not modified
    # camera (0, 0, 3.9) -> scaled (0, 0, 7.8) -> turned 90 deg about +y (x' = z, z' = -x) -> shifted
    np.testing.assert_allclose(d["camera"]["position"], [8.8, 0.0, 0.0], atol=1e-12)
    assert d["light"]["intensity"] == [4 * c for c in data["light"]["intensity"]]
    assert d["shapes"][0]["to_world"][-3:] == [{"scale": [2.0] * 3}, {"rotate": [0, 1, 0, 90.0]},
                                              {"translate": [1.0, 0.0, 0.0]}]
    assert transform_scene_data(data)["shapes"][0]["to_world"] == data["shapes"][0]["to_world"]  # identity
    with pytest.raises(ValueError, match="world-axis boxes"):
        transform_scene_data(tomllib.loads((DATA / "leak-thin.toml").read_text()), rotate_y=30.0)


def test_a_turn_about_a_tilted_axis_moves_shapes_camera_and_light_alike():
    """Known truth: every vertex, the camera and the light of the turned scene land where an independent
    rotation (tests/oracle.py) puts the originals.  90 degrees about +x maps z to -y (right-handed, as Mitsuba)."""
    import oracle

    from scenes.loader import load_scene_dict

    data = tomllib.loads((DATA / "cornell.toml").read_text())
    d = transform_scene_data(data, rotate_y=90.0, axis=(2.0, 0.0, 0.0))
    np.testing.assert_allclose(d["camera"]["position"], [0.0, -data["camera"]["position"][2], 0.0], atol=1e-12)
    axis, deg = np.array([0.6, 0.7, 0.2]), 35.0
    a, b = load_scene_dict(data), load_scene_dict(transform_scene_data(data, rotate_y=deg, axis=tuple(axis)))
    R = oracle.rotation(axis, deg)
    for ma, mb in zip(a.meshes, b.meshes):
        np.testing.assert_allclose(mb.positions, ma.positions @ R.T, atol=1e-5)
    np.testing.assert_allclose(b.light.position, R @ np.asarray(a.light.position), atol=1e-9)
    np.testing.assert_allclose(b.camera.position, R @ np.asarray(a.camera.position), atol=1e-9)
    with pytest.raises(ValueError, match="axis must not be zero"):
        transform_scene_data(data, rotate_y=10.0, axis=(0, 0, 0))
