"""Light leaking on the ``occluder`` scene: a spot lights a red floor left of a tall wall; the
receiver (floor right of the wall and the wall at x = 2) sees no lit surface, so Mitsuba's one-bounce
indirect there is exactly 0.  Each technique's leak is its mean indirect radiance over the receiver
pixels, compared with what the receiver gets when the wall is removed (``unoccluded``).

Measured at 160x90 (llvmpipe, this commit): unoccluded Mitsuba 2.2e-3; with the wall: Mitsuba 0,
rsm (default r_max 0.5) 0 -- its gather never reaches the lit floor from the receiver, whose
projection falls outside the spot's map --, rsm with r_max 1.0 1.5e-6, vct 5.3e-4 (vct without
the wall 6.3e-4), lrsm 6.4e-3.  So the measured ordering is lrsm > vct > rsm > reference: the
plain RSM does not leak much here because it cannot gather from far outside its map, not because
of any visibility.
"""
from __future__ import annotations

import importlib
import tomllib

import numpy as np
import pytest

from harness.references import get_reference
from renderers.registry import create_renderer
from scenes.loader import load_scene_dict, scene_path

SIZE = (160, 90)
SPP = 32
#: World x beyond which a visible pixel belongs to the receiver (the wall's right face is at x = 0.05).
RECEIVER_X = 0.1
#: World x below which a visible pixel belongs to the lit side.
LIT_X = -0.1
#: A receiver mean below this fraction of the unoccluded receiver light counts as "no leak".
LEAK_FLOOR = 1e-4


def _scene(*, wall: bool):
    path = scene_path("occluder")
    data = tomllib.loads(path.read_text())
    data["camera"]["resolution"] = list(SIZE)
    if not wall:
        data["shapes"] = [s for s in data["shapes"] if s["name"] != "wall"]
    return load_scene_dict(data, file=path)


def _masks(renderer, scene):
    cam = scene.camera
    pos = renderer.gbuffer_pass.run(renderer.resources, cam, width=cam.width, height=cam.height).read("position")
    covered = pos[..., 3] > 0.5
    return covered & (pos[..., 0] > RECEIVER_X), covered & (pos[..., 0] < LIT_X)


@pytest.fixture(scope="module")
def measured():
    scene, open_scene = _scene(wall=True), _scene(wall=False)
    out = {}
    ref = get_reference(scene, spp=SPP, seed=0)[0].images["indirect"]
    ref_open = get_reference(open_scene, spp=SPP, seed=0)[0].images["indirect"]
    runs = [("rsm", "rsm", {}), ("rsm_r1", "rsm", {"radius": 1.0}), ("vct", "vct", {}),
            ("vct_iso", "vct", {"mipmap": "isotropic"})]
    try:
        importlib.import_module("renderers.lrsm.renderer")
        runs.append(("lrsm", "lrsm", {}))
    except ImportError:
        pass
    receiver = lit = None
    for key, name, cfg in runs:
        with create_renderer(name) as r:
            img = r.render(scene, config=cfg).images["indirect"]
            if receiver is None:
                receiver, lit = _masks(r, scene)
            out[key] = float(img[receiver].mean())
            out[key + "_lit"] = float(img[lit].mean())
            if key == "vct":
                out["vct_open"] = float(r.render(open_scene, config=cfg).images["indirect"][receiver].mean())
    out["ref"], out["ref_lit"] = float(ref[receiver].mean()), float(ref[lit].mean())
    out["unoccluded"] = float(ref_open[receiver].mean())
    out["pixels"] = int(receiver.sum())
    return out


def test_reference_receiver_is_dark(measured):
    assert measured["pixels"] > 1000
    assert measured["ref"] == 0.0
    assert measured["unoccluded"] > 1e-3  # without the wall the receiver does get light


def test_rsm_leaks_when_its_gather_reaches_the_lit_floor(measured):
    floor = LEAK_FLOOR * measured["unoccluded"]
    assert measured["rsm_r1"] > floor > measured["ref"]
    assert measured["rsm"] <= measured["rsm_r1"]


def test_vct_occludes_only_partly_and_leaks_more_than_rsm(measured):
    # measured ordering: vct's coarse cone samples average the wall away (anisotropic voxels let
    # light pass "around" the wall through the y-direction composites)
    assert measured["vct"] > measured["rsm_r1"]
    assert measured["vct"] < 0.95 * measured["vct_open"]  # the wall does remove some of it
    assert measured["vct"] < 0.5 * measured["unoccluded"]


def test_vct_one_sided_voxels_avoid_self_illumination(measured):
    # lit side: isotropic voxels light the red floor with itself (measured ~40x the reference),
    # one-sided directional voxels do not (measured ~0.4x)
    assert measured["vct_iso_lit"] > 10.0 * measured["ref_lit"]
    assert measured["vct_lit"] < 3.0 * measured["ref_lit"]


def test_lrsm_leak_ordering(measured):
    if "lrsm" not in measured:
        pytest.skip("renderers.lrsm does not import")
    assert np.isfinite(measured["lrsm"])
    assert measured["lrsm"] > measured["vct"], (
        f"measured ordering changed: lrsm {measured['lrsm']:.3g} vs vct {measured['vct']:.3g} "
        "(update this test and the README numbers)")
