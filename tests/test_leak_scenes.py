"""Leak scenes (issue 15): the [leak] table, region masks, the paired scene, the reference check."""
from __future__ import annotations

import dataclasses

import numpy as np
import oracle
import pytest

from scenes import load_scene, load_scene_dict
from scenes.errors import SceneError
from scenes.leak import LeakSceneError, check_reference, region_masks, without_occluder

LEAK_SCENES = ("leak-thin", "leak-thick", "leak-window", "leak-door")  # leak-door: held out, not in the default run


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


def test_inspect_shows_the_leak_regions_pixels_and_warns_when_one_is_empty():
    from harness.commands.inspect import describe

    s = load_scene_dict(_base())
    zero, lit = region_masks(s)
    line = next(t for t in describe(s, []) if t.startswith("leak "))
    assert f"zero region {int(zero.sum())} px, lit region {int(lit.sum())} px at 32x32" in line
    assert int(zero.sum()) > 0 and int(lit.sum()) > 0
    bad = load_scene_dict(_base(zero=[{"min": [5, 5, 5], "max": [6, 6, 6]}]), file="x.toml")
    out = describe(bad, [])
    assert "regions not usable at 32x32" in next(t for t in out if t.startswith("leak "))
    assert out[out.index("warnings   1") + 1] == "  - x.toml: key 'leak.zero': the zero region covers no pixel at 32x32 " \
        "(fix: move its boxes onto surfaces the camera sees)"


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
    # a caller that uses only the direct light (lrsm parity) asks without the check: it refused the scene,
    # and with it every scene after it on the command line
    frame, _, _ = get_reference(bad, spp=16, cache_dir=reference_cache, renderer=mitsuba_renderer, check_leak=False)
    assert frame.images["direct"].max() > 0
    with pytest.raises(LeakSceneError, match="not dark"):  # the now cached entry is still checked on a hit
        get_reference(bad, spp=16, cache_dir=reference_cache, renderer=mitsuba_renderer)
    frame, _, _ = get_reference(s, spp=16, cache_dir=reference_cache, renderer=mitsuba_renderer)
    zero, lit = region_masks(s)
    y = frame.images["indirect"].mean(axis=2)
    assert y[zero].max() == 0.0 and y[lit].mean() > 0


@pytest.mark.parametrize("name", LEAK_SCENES)
def test_region_masks_select_the_pixels_the_renderers_draw(name):
    """Known truth for the masks' pixel convention (issue 15, step 1): at every zero- and lit-region
    pixel the GL direct image equals the direct-light oracle (tests/oracle.py: Mitsuba's spot, diffuse
    BSDF, exact shadow rays) at the mask's own hit point (all regions are planar shapes).  A row flip or an x mirror of the masks would pick
    other surfaces or the background: checked below to fail by a wide margin."""
    from renderers.registry import create_renderer
    from scenes.leak import first_hits

    s = load_scene(name, size=(160, 90))
    zero, lit = region_masks(s)
    pts, which = first_hits(s)
    with create_renderer("direct") as r:
        direct = r.render(s).images["direct"]

    def err(mask, img):
        """Mean |image - oracle| over the mask's pixels; the oracle at the mask's own hit points."""
        idx = np.nonzero(mask)
        mesh_ids = which[idx]
        normals = np.array([s.meshes[i].normals[0] for i in mesh_ids])  # planar shapes
        mats = [int(s.meshes[i].material_ids[0]) for i in mesh_ids]
        truth = oracle.direct_radiance(s, pts[idx], normals, mats, s.camera.position)
        return float(np.abs(img[idx] - truth).mean())

    scale = float(direct[lit].mean())
    assert scale > 1e-3
    for mask in (zero, lit):
        assert err(mask, direct) < 0.01 * scale  # measured <= 0.03 % (rasteriser vs ray-cast hit point)
    # the same masks on a mirrored / flipped image land on other surfaces (measured 0.18-1.0x the lit mean)
    assert err(zero, direct[:, ::-1]) > 0.1 * scale
    assert err(lit, direct[::-1]) > 0.1 * scale and err(lit, direct[:, ::-1]) > 0.1 * scale


@pytest.mark.parametrize("name", ["leak-thin", "leak-thick"])
def test_lit_region_light_does_not_depend_on_the_occluder(name, reference_cache, mitsuba_renderer):
    """Known truth for the instrument (issue 15, step 1): the lit region normalises the leak, so its
    true one-bounce light must not change when the occluder is removed, or a technique without
    visibility gets a brighter lit region (RSM 1.28x Mitsuba's in leak-thin before the fix, all of it
    the directly lit zero receiver seen through the wall).  The zero receiver is tilted 30 degrees
    away from the light (unlit directly), so the lit receiver sees only the red floor either way."""
    from harness.references import get_reference

    s = load_scene(name, size=(64, 36))
    zero, lit = region_masks(s)
    y = lambda f: f.images["indirect"] @ np.array([0.2126, 0.7152, 0.0722])  # noqa: E731
    with_, _, _ = get_reference(s, spp=32, cache_dir=reference_cache, renderer=mitsuba_renderer)
    bare, _, _ = get_reference(without_occluder(s), spp=32, cache_dir=reference_cache, renderer=mitsuba_renderer)
    a, b = float(y(with_)[lit].mean()), float(y(bare)[lit].mean())
    assert a > 0 and abs(a / b - 1) < 0.03  # measured 4.367e-3 vs 4.366e-3 at 160x90, 256 spp
    assert float(y(bare)[zero].mean()) > 0.3 * a  # the occluder alone removes the zero region's light
    # the zero receiver is unlit directly, with and without the occluder
    assert float(with_.images["direct"][zero].max()) == 0.0 and float(bare.images["direct"][zero].max()) == 0.0


def test_door_scene_is_dark_only_because_of_the_wall(reference_cache, mitsuba_renderer):
    """The held-out doorway scene (scenes/data/leak-door.toml): with the black wall no path reaches
    the zero region (Mitsuba's indirect there is exactly 0), the lit region is lit through the doorway,
    and without the wall the zero region sees the red floor (measured at 64x36, 32 spp: lit 1.05e-3,
    zero region without the wall 2.2x the lit region's light; 160x90, 256 spp: 1.22e-3, 1.7x)."""
    from harness.references import get_reference

    s = load_scene("leak-door", size=(64, 36))
    zero, lit = region_masks(s)
    y = lambda f: f.images["indirect"] @ np.array([0.2126, 0.7152, 0.0722])  # noqa: E731
    with_, _, _ = get_reference(s, spp=32, cache_dir=reference_cache, renderer=mitsuba_renderer)
    bare, _, _ = get_reference(without_occluder(s), spp=32, cache_dir=reference_cache, renderer=mitsuba_renderer)
    lit_light = float(y(with_)[lit].mean())
    assert lit_light > 1e-4
    assert float(y(with_)[zero].max()) == 0.0
    assert float(y(bare)[zero].mean()) > 0.5 * lit_light


@pytest.mark.parametrize("name", ["leak-thin", "leak-thick"])
def test_reference_lit_region_equals_the_quadrature(name, reference_cache, mitsuba_renderer):
    """Known truth for the reference and its indirect split (issue 15, step 1, hypothesis a): the lit
    receiver sees the red floor alone, unobstructed, so its one-bounce light is an integral over the
    floor; Mitsuba's ``indirect`` (max_depth 3 minus max_depth 2) in the lit region matches a quadrature
    of it (measured 0.994x at 160x90 / 256 spp, 1.008x at 1024 spp; per channel alike)."""
    from harness.references import get_reference
    from scenes.leak import first_hits

    s = load_scene(name, size=(96, 54))
    _, lit = region_masks(s)
    pts, which = first_hits(s)
    rec = next(m for m in s.meshes if m.name == "lit-receiver")
    truth = oracle.floor_bounce(s, pts[lit], rec.normals[0], s.materials[int(rec.material_ids[0])].albedo)
    ref, _, _ = get_reference(s, spp=128, cache_dir=reference_cache, renderer=mitsuba_renderer)
    got = ref.images["indirect"][lit].mean(axis=0)
    np.testing.assert_allclose(got / truth.mean(axis=0), 1.0, atol=0.04)
    # the quadrature has converged (100 x 100 cells give the same mean within 0.1 %)
    coarse = oracle.floor_bounce(s, pts[lit], rec.normals[0], s.materials[int(rec.material_ids[0])].albedo, n=100)
    assert abs(coarse.mean() / truth.mean() - 1) < 1e-3


def _leak_thin_variant(folder, name: str, old: str, new: str):
    """A copy of leak-thin.toml named ``name`` (in ``folder``) with ``old`` replaced by ``new`` (which must occur)."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "scenes" / "data" / "leak-thin.toml").read_text()
    assert old in text
    path = folder / f"{name}.toml"
    path.write_text(text.replace('name = "leak-thin"', f'name = "{name}"').replace(old, new))
    return path


def test_a_run_refuses_a_leak_box_outside_the_view_before_anything_renders(tmp_path, monkeypatch):
    """The zero box of a user's leak scene misses every pixel: the run's plan says so, naming the file and the
    key, before any reference or job runs (it stopped the run after the scenes listed before it had rendered)."""
    from harness.batch.config import parse_run_config
    from harness.batch import runner

    bad = _leak_thin_variant(tmp_path, "far-zero", "min = [0.55, 0.08, -0.95]\nmax = [1.05, 0.72, 0.95]",
                             "min = [50, 50, 50]\nmax = [51, 51, 51]")
    cfg = parse_run_config({"size": [48, 27], "scenes": [{"name": "cornell"}, {"name": str(bad)}],
                            "renderers": {"rsm": {}}}, source=str(tmp_path / "run.toml"), base_dir=tmp_path)
    with pytest.raises(LeakSceneError, match="zero region covers no pixel") as e:
        runner.plan_run(cfg)
    assert e.value.key == "leak.zero" and "far-zero.toml" in str(e.value)


def test_a_run_goes_on_past_a_leak_scene_whose_zero_region_is_lit(tmp_path):
    """Bad input found when the reference renders (a wall too low to hide the zero region): that scene is
    reported, naming it and the light measured there, and its jobs fail; the scenes around it are evaluated
    and the table is written (the run stopped, and lost the table of the scenes that had finished)."""
    from harness.batch import load_run_config, run_batch

    low = _leak_thin_variant(tmp_path, "low-wall", "to_world = [{scale = [0.015, 0.6, 1.2]}, {translate = [0.0, 0.6, 0.0]}]",
                             "to_world = [{scale = [0.015, 0.1, 1.2]}, {translate = [0.0, 0.1, 0.0]}]")
    cfg = tmp_path / "run.toml"
    cfg.write_text(f"""
name = "past-a-bad-scene"
size = [48, 27]
[reference]
spp = 16
cache_dir = "{(tmp_path / 'cache').as_posix()}"
[equal_quality]
max_spp = 2
[comparison]
flip = false
[timing]
interleaved = false
repeats = 1
[[scenes]]
name = "cornell"
[[scenes]]
name = "{low.as_posix()}"
[renderers.rsm]
""")
    from harness.batch.runner import BatchError

    with pytest.raises(BatchError, match="1 of 2 jobs failed") as e:  # exit status 1: a job failed
        run_batch(load_run_config(cfg), out_dir=tmp_path / "out")
    result = e.value.result
    assert any("low-wall" in w and "not dark in the Mitsuba reference" in w for w in result.warnings)
    assert len(result.failed) == 1 and len(result.computed) == 1
    table = (tmp_path / "out" / "past-a-bad-scene" / "results.csv").read_text()
    assert "cornell" in table and "low-wall" not in table
