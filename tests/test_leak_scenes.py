"""Leak scenes (issue 15): the [leak] table, region masks, the paired scene, the reference check."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from scenes import load_scene, load_scene_dict
from scenes.errors import SceneError
from scenes.leak import LeakSceneError, check_reference, region_masks, without_occluder

LEAK_SCENES = ("leak-thin", "leak-thick", "leak-window")


def _base(**leak):
    d = {
        "camera": {"position": [0, 0, 4], "target": [0, 0, 0], "fov": 40.0, "resolution": [32, 32]},
        "light": {"type": "spot", "position": [0, 2, 0], "target": [0, 0, 0], "intensity": [1, 1, 1]},
        "materials": {"white": {"albedo": [0.5, 0.5, 0.5]}},
        "shapes": [{"name": "back", "type": "rectangle", "material": "white"},
                   {"name": "occ", "type": "cube", "material": "white",
                    "to_world": [{"scale": 0.1}, {"translate": [0, 0, 2]}]}],
    }
    d["leak"] = {"occluder": ["occ"], "zero": [{"min": [-1, -1, -0.1], "max": [0, 1, 0.1]}],
                 "lit": [{"min": [0, -1, -0.1], "max": [1, 1, 0.1], "shape": "back"}], **leak}
    return d


@pytest.mark.parametrize("name", LEAK_SCENES)
def test_leak_scene_regions_and_pair(name):
    s = load_scene(name, size=(160, 90))
    zero, lit = region_masks(s)
    assert zero.shape == lit.shape == (90, 160)
    assert zero.sum() > 150 and lit.sum() > 150 and not np.any(zero & lit)
    bare = without_occluder(s)
    assert {m.name for m in s.meshes} - {m.name for m in bare.meshes} == set(s.leak.occluder)
    assert bare.content_hash() != s.content_hash() and bare.leak is None
    lo, hi = s.bounds()
    if name == "leak-thin":  # thin: <= 1 % of the scene's largest extent
        wall = next(m for m in s.meshes if m.name == "wall")
        t = np.ptp(wall.positions[:, 0])
        assert t <= 0.01 * float(np.max(hi - lo))


def test_region_masks_follow_the_boxes():
    s = load_scene_dict(_base())
    zero, lit = region_masks(s)
    # the back rectangle fills the centre; zero = its left half (x < 0), lit = its right half
    cols_z = np.nonzero(zero.any(axis=0))[0]
    cols_l = np.nonzero(lit.any(axis=0))[0]
    assert cols_z.max() < 16 <= cols_l.min()
    # the occluder cube at z = 2 covers the image centre: those pixels hit it, not the back
    assert not zero[15:17, 15].any() and not lit[15:17, 16].any()


@pytest.mark.parametrize("leak,key", [
    ({"occluder": ["nope"]}, "leak.occluder"),
    ({"zero": [{"min": [1, 0, 0], "max": [0, 1, 1]}]}, "leak.zero[0]"),
    ({"lit": [{"min": [0, 0, 0], "max": [1, 1, 1], "shape": "bak"}]}, "leak.lit[0].shape"),
    ({"zero_tolerance": 0}, "leak.zero_tolerance"),
    ({"colour": 1}, "leak.colour"),
])
def test_bad_leak_table_names_the_key(leak, key):
    with pytest.raises(SceneError) as e:
        load_scene_dict(_base(**leak), file="x.toml")
    assert e.value.key == key and "x.toml" in str(e.value)


def test_region_outside_the_view_is_an_error():
    s = load_scene_dict(_base(zero=[{"min": [5, 5, 5], "max": [6, 6, 6]}]), file="x.toml")
    with pytest.raises(LeakSceneError, match="zero region covers no pixel"):
        region_masks(s)


def test_check_reference_flags_a_lit_zero_region():
    s = load_scene_dict(_base(zero_tolerance=0.05), file="bad-leak.toml")
    zero, lit = region_masks(s)
    img = np.zeros((32, 32, 3), np.float32)
    img[lit] = 1.0
    img[zero] = 0.04  # 4 % of the lit light: within tolerance
    assert check_reference(s, img)["ratio"] == pytest.approx(0.04)
    img[zero] = 0.2
    with pytest.raises(LeakSceneError) as e:
        check_reference(s, img)
    msg = str(e.value)
    assert "scene" in msg and "not dark in the Mitsuba reference" in msg and "0.2" in msg and "20.00%" in msg
    assert e.value.key == "leak.zero" and "bad-leak.toml" in msg


def test_get_reference_rejects_a_wrong_leak_scene(reference_cache, mitsuba_renderer):
    """A leak scene whose zero region is lit (here: its occluder removed) fails when rendered."""
    from harness.references import get_reference

    s = load_scene("leak-thin", size=(48, 27))
    bad = dataclasses.replace(without_occluder(s), leak=s.leak)  # nothing blocks the red floor now
    with pytest.raises(LeakSceneError, match="leak-thin-without-occluder.*not dark"):
        get_reference(bad, spp=16, cache_dir=reference_cache, renderer=mitsuba_renderer)
    assert not reference_cache.exists() or not any(reference_cache.iterdir())  # nothing cached
    frame, _, _ = get_reference(s, spp=16, cache_dir=reference_cache, renderer=mitsuba_renderer)
    zero, lit = region_masks(s)
    y = frame.images["indirect"].mean(axis=2)
    assert y[zero].max() == 0.0 and y[lit].mean() > 0
