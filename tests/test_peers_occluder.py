"""Light leaking on the ``occluder`` scene: a spot high on the left lights a red floor and the
left face of a tall wall; the receiver (floor right of the wall and the wall at x = 2) lies in the
wall's shadow but INSIDE the light's frustum, and sees no lit surface, so Mitsuba's one-bounce
indirect there is exactly 0.  Each technique's leak is its mean indirect radiance over the receiver
pixels, compared with what it gives when the wall is removed (``*_open``).

Measured at 160x90 (llvmpipe, reference 32 spp): Mitsuba 0 (unoccluded 1.59e-2); rsm 1.45e-3
(open 6.45e-3, 22 %), rsm with r_max 1.0 7.2e-4; vct 6.2e-4 (open 1.07e-2, 5.8 %; with opacity
interpolated, before issue 16's optical-depth interpolation, 5.0e-4, open 6.5e-3, 8 %); lrsm 2.5e-3
(open 1.16e-2, 22 %), lrsm with occlusion off 4.8e-3.  Measured ordering of the absolute leak:
lrsm > rsm > vct > reference; relative to their own unoccluded light, lrsm ~ rsm > vct.  The
LRSM's depth-distribution occlusion halves its leak but does not beat plain RSM here.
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
            ("vct_iso", "vct", {"mipmap": "isotropic"})]  # the default's leaves, pre-filtered isotropically
    try:
        importlib.import_module("renderers.lrsm.renderer")
        runs += [("lrsm", "lrsm", {}), ("lrsm_noocc", "lrsm", {"occlusion": False})]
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
            if key in ("rsm", "vct"):
                out[key + "_open"] = float(r.render(open_scene, config=cfg).images["indirect"][receiver].mean())
    out["ref"], out["ref_lit"] = float(ref[receiver].mean()), float(ref[lit].mean())
    out["unoccluded"] = float(ref_open[receiver].mean())
    out["pixels"] = int(receiver.sum())
    return out


def test_reference_receiver_is_dark(measured):
    assert measured["pixels"] > 1000
    assert measured["ref"] == 0.0
    assert measured["unoccluded"] > 1e-3  # without the wall the receiver does get light


def test_rsm_leaks_through_the_wall(measured):
    floor = LEAK_FLOOR * measured["unoccluded"]
    assert measured["rsm"] > floor > measured["ref"]
    assert measured["rsm"] > 0.1 * measured["rsm_open"]  # measured 22 % of its unoccluded light
    assert measured["rsm_r1"] > floor


def test_vct_leaks_less_than_rsm(measured):
    # Absolute receiver light: measured 0.42x RSM's (0.34x pre-issue-16, 0.58x with opacity
    # interpolated, which lost ~30 % of VCT's light everywhere: its lit side was 0.47x Mitsuba's, now 0.63x).
    assert measured["vct"] < 0.6 * measured["rsm"]
    # Relative to each technique's own unoccluded receiver light (measured 5.8 % vs 22 %):
    assert measured["vct"] / measured["vct_open"] < 0.4 * measured["rsm"] / measured["rsm_open"]
    assert measured["vct"] < 0.1 * measured["vct_open"]  # the wall removes most of it (measured 94 %)


def test_vct_isotropic_voxels_add_self_illumination(measured):
    # The same knobs with isotropic pre-filtering: a lit surface lights itself through its own voxels
    # and the wall's voxels shine on the receiver from both sides; measured lit side 2.2x and
    # receiver 6.8x the one-sided (anisotropic) voxels' light
    assert measured["vct_iso_lit"] > 1.5 * measured["vct_lit"]
    assert measured["vct_iso"] > 3.0 * measured["vct"]


def test_lrsm_leak_ordering(measured):
    if "lrsm" not in measured:
        pytest.skip("renderers.lrsm does not import")
    assert np.isfinite(measured["lrsm"])
    # occlusion (the depth distribution approximation) measurably reduces the LRSM's leak ...
    assert measured["lrsm_noocc"] > 1.3 * measured["lrsm"]
    # ... but the LRSM still leaks more than VCT (measured 5x)
    assert measured["lrsm"] > measured["vct"], (
        f"measured ordering changed: lrsm {measured['lrsm']:.3g} vs vct {measured['vct']:.3g} "
        "(update this test and the README numbers)")
