"""LRSM occlusion beyond the paper (issue 15): the solid-interval map and its effect on leak scenes."""
from __future__ import annotations

import numpy as np
import pytest

from renderers.registry import create_renderer
from scenes import load_scene
from scenes.leak import region_masks, without_occluder


@pytest.fixture(scope="module")
def lrsm():
    r = create_renderer("lrsm")
    yield r
    r.close()


def _texel_of(renderer, point):
    """Level-0 RSM texel (x, y) of a world point, from the renderer's light view."""
    lv = renderer.last_rsm.light
    p = np.append(np.asarray(point, float), 1.0)
    clip = lv.proj @ (lv.view @ p)
    uv = clip[:2] / clip[3] * 0.5 + 0.5
    return (uv * lv.size).astype(int)


def _solid_level(renderer, level):
    """(K, n, n, 4) texels of the solid pyramid at ``level``: entry, exit, occupancy along u, along v."""
    return renderer.solid_pass.read_level(level)


def _merged(texels):
    """Union over the layers of one texel's clipped intervals: (entry, exit, max occupancy u, v)."""
    full = texels[np.maximum(texels[:, 2], texels[:, 3]) > 0]
    if not len(full):
        return np.array([np.nan, np.nan, 0.0, 0.0])
    return np.array([full[:, 0].min(), full[:, 1].max(), full[:, 2].max(), full[:, 3].max()])


def test_solid_map_holds_the_walls_entry_and_exit_depths(lrsm):
    """leak-thick: the spot hangs 3 units above the floor looking straight down, so the light depth of
    height y is 3 - y: the wall (y in [0, 1]) is the interval [2, 3]; the one-sided red floor is no solid."""
    s = load_scene("leak-thick", size=(48, 27))
    lrsm.render(s, config={"solid": True, "rsm_size": 128, "blur": 0})
    lvl0 = _solid_level(lrsm, 0)
    x, y = _texel_of(lrsm, (0.0, 1.0, 0.3))  # above the wall's centre line
    entry, exit_, occ_u, occ_v = _merged(lvl0[:, y, x])
    assert entry == pytest.approx(2.0, abs=1e-3) and exit_ == pytest.approx(3.0, abs=1e-3)
    assert occ_u == 1.0 and occ_v == 1.0
    # clipped to the layers' slabs: each layer's part lies inside its slab
    bounds = lrsm.last_rsm.split.boundaries
    for k in range(lvl0.shape[0]):
        c = lvl0[k, y, x]
        if c[2] > 0:
            assert (k == 0 or c[0] >= bounds[k] - 1e-4) and (k == lvl0.shape[0] - 1 or c[1] <= bounds[k + 1] + 1e-4)
    x, y = _texel_of(lrsm, (-1.5, 0.0, 0.3))  # the red floor: a rectangle, nothing behind it
    assert _merged(lvl0[:, y, x])[2] == 0.0


def test_solid_pyramid_keeps_a_thin_wall_opaque_across_it(lrsm):
    """leak-thin's wall is ~1 texel wide: with the directional filter, the coarse texel over it still
    says 'every row holds matter' seen across the wall, while the mean filter fades it."""
    s = load_scene("leak-thin", size=(48, 27))
    n = 512  # the default: its texel (0.024 at the wall's top) is finer than the 0.03 wall
    lrsm.render(s, config={"solid": True, "rsm_size": n, "blur": 0, "solid_filter": "directional"})
    lvl0 = _solid_level(lrsm, 0)
    x0, y0 = _texel_of(lrsm, (0.0, 1.2, 0.2))
    assert lvl0[:, y0 - 1:y0 + 2, x0 - 1:x0 + 2, 2].max() == 1.0  # the wall is a solid at level 0
    assert lvl0[..., 2].max(axis=0).mean() < 0.02  # and nothing else is (a 0.03 x 2.4 strip)
    lvl = 4
    c = _merged(_solid_level(lrsm, lvl)[:, y0 >> lvl, x0 >> lvl])
    assert max(c[2], c[3]) == pytest.approx(1.0) and min(c[2], c[3]) < 0.3  # opaque across, thin along
    lrsm.render(s, config={"solid": True, "rsm_size": n, "blur": 0, "solid_filter": "mean"})
    c = _merged(_solid_level(lrsm, lvl)[:, y0 >> lvl, x0 >> lvl])
    assert c[2] == c[3] and c[2] < 0.3  # the box filter fades it to its area share


def test_solid_costs_one_scene_draw(lrsm):
    """The layered-RSM pass's depth and attribute draws fill the first two slot rows (entry; exit and next),
    so ``solid`` adds exactly one rasterisation of the scene (it added three, and four before that); the
    maps it yields are checked against their known depths in the tests around this one."""
    s = load_scene("leak-thick", size=(64, 36))
    plain = lrsm.render(s, config={"rsm_size": 128, "blur": 0}).stats["triangles_rasterized"]
    solid = lrsm.render(s, config={"rsm_size": 128, "blur": 0, "solid": True}).stats["triangles_rasterized"]
    assert solid - plain == s.triangle_count


def test_solid_pass_refuses_a_run_without_begin(lrsm):
    """Rows 0 and 1 of the slots come from the RSM pass: a run whose slots were not begun for its size
    and split would reduce stale rows, so it is refused."""
    s = load_scene("leak-thick", size=(64, 36))
    lrsm.render(s, config={"rsm_size": 128, "blur": 0, "solid": True})
    split = lrsm.last_rsm.split
    with pytest.raises(RuntimeError, match="begin"):
        lrsm.solid_pass.run(None, s, lrsm.last_rsm.light, split, max_thickness=1.0, filter="directional")


def test_solid_cuts_the_leak_on_the_thick_wall(lrsm):
    """The thick wall is invisible to the layers' depth test (its sides are parallel to the light rays);
    the solid intervals block most of the receiver's false light."""
    from harness.metrics import leaked_light

    s = load_scene("leak-thick", size=(160, 90))  # at the study's size and RSM (512): the 96x54 / 256 view
    zero, lit = region_masks(s)                    # of the tilted receiver (issue 15 step 1) blocks less
    leak = {}
    for solid in (False, True):
        f = lrsm.render(s, config={"solid": solid})
        leak[solid] = leaked_light(f.images["indirect"], zero, lit).value
    assert leak[False] > 0.2  # measured 0.43
    assert leak[True] < 0.5 * leak[False]  # measured 0.18
    # the pair without the wall gets no solid from the wall: same light as without the knob
    bare = without_occluder(s)
    a = lrsm.render(bare, config={"solid": False}).images["indirect"]
    b = lrsm.render(bare, config={"solid": True}).images["indirect"]
    assert np.abs(a - b).max() < 1e-3 * max(float(a.max()), 1e-6) + 1e-6


def test_lit_side_stops_light_seen_from_below_a_one_sided_floor(lrsm):
    """Known truth (issue 15, step 1): leak-thin's lit receiver sees only the red floor, across a 0.5 gap,
    so its one-bounce light is the floor quadrature of tests/oracle.py.  The paper's gather overshoots at
    the receiver's base, where cone samples aimed into the gap end up under the one-sided floor and still
    find its up-facing texels in their depth window; ``lit_side`` lets a lit texel light only the part of
    a sample in front of it along the light ray."""
    import dataclasses

    import oracle
    from scenes.leak import first_hits

    s = load_scene("leak-thin", size=(160, 90))
    bare = dataclasses.replace(s, name="leak-thin-floor-and-lit-receiver", leak=None,
                               meshes=tuple(m for m in s.meshes if m.name in ("lit-floor", "lit-receiver")))
    _, lit = region_masks(s)
    pts, _ = first_hits(s)
    rec = next(m for m in s.meshes if m.name == "lit-receiver")
    y = np.array([0.2126, 0.7152, 0.0722])
    truth = np.zeros(lit.shape)
    truth[lit] = oracle.floor_bounce(s, pts[lit], rec.normals[0], s.materials[int(rec.material_ids[0])].albedo) @ y
    rows = np.nonzero(lit.any(axis=1))[0]
    base = lit.copy()
    base[:rows[-len(rows) // 4]] = False  # the bottom quarter of the receiver's rows
    ratio = {}
    for side in (False, True):
        img = lrsm.render(bare, config={"lit_side": side, "rsm_size": 256}).images["indirect"] @ y
        ratio[side] = (img[lit].mean() / truth[lit].mean(), img[base].mean() / truth[base].mean())
    assert ratio[False][0] > 1.15 and ratio[False][1] > 2.0  # measured 1.27, 2.83
    assert 0.8 < ratio[True][0] < 1.1 and ratio[True][1] < 1.8  # measured 0.91, 1.58


def _stack_scene(upper: str):
    """A spot 3 units above the floor looking straight down (light depth of height y = 3 - y) over a closed
    cube B at y in [0.4, 1.0] and, above it, ``upper``: 'cube' (a closed cube A at y in [1.6, 2.0]) or
    'sheet' (a one-sided rectangle at y = 2, facing the light: no far side, so no solid)."""
    from scenes.loader import load_scene_dict

    upper_shape = ({"name": "A", "type": "cube", "material": "white",
                    "to_world": [{"scale": [0.4, 0.2, 0.4]}, {"translate": [0.0, 1.8, 0.0]}]} if upper == "cube" else
                   {"name": "A", "type": "rectangle", "material": "white",
                    "to_world": [{"scale": [0.4, 0.4, 1.0]}, {"rotate": [1, 0, 0, -90]}, {"translate": [0.0, 2.0, 0.0]}]})
    return load_scene_dict({
        "name": f"stack-{upper}", "camera": {"position": [0.0, 1.2, 6.0], "target": [0.0, 1.0, 0.0], "fov": 50.0,
                                             "resolution": [48, 27]},
        "light": {"type": "spot", "position": [0.0, 3.0, 0.0], "target": [0.0, 0.0, 0.0], "cutoff_angle": 40.0,
                  "beam_width": 35.0, "intensity": [8.0, 8.0, 8.0]},
        "materials": {"white": {"albedo": [0.8, 0.8, 0.8]}},
        "shapes": [{"name": "floor", "type": "rectangle", "material": "white",
                    "to_world": [{"scale": [2.0, 2.0, 1.0]}, {"rotate": [1, 0, 0, -90]}]},
                   {"name": "B", "type": "cube", "material": "white",
                    "to_world": [{"scale": [0.4, 0.3, 0.4]}, {"translate": [0.0, 0.7, 0.0]}]},
                   upper_shape]})


@pytest.mark.parametrize("upper, interval", [("cube", (1.0, 2.6)), ("sheet", (2.0, 2.6))])
def test_solid_map_finds_the_second_object_along_a_light_ray(lrsm, upper, interval):
    """Two objects along one light ray (a wall with a window is two): with one layer slab the texel above
    the centre holds the union of the ray's valid intervals.  Cube over cube: [1.0, 1.4] and [2.0, 2.6],
    so exit 2.6 shows the second interval was found; a one-sided sheet over the cube: the sheet is no
    matter (the next light-facing depth, B's top, comes before any far side), and the second interval,
    which starts at that next depth, is B alone: [2.0, 2.6]."""
    s = _stack_scene(upper)
    lrsm.render(s, config={"solid": True, "rsm_size": 128, "blur": 0, "layers": 1})
    x, y = _texel_of(lrsm, (0.0, 2.0, 0.0))
    entry, exit_, occ_u, occ_v = _merged(_solid_level(lrsm, 0)[:, y, x])
    assert (entry, exit_) == (pytest.approx(interval[0], abs=1e-3), pytest.approx(interval[1], abs=1e-3))
    assert occ_u == 1.0 and occ_v == 1.0


def test_one_solid_interval_keeps_only_the_first_object_along_a_light_ray(lrsm):
    """``solid_intervals = 1`` (no solid draw of its own): cube over cube keeps the upper cube's interval
    [1.0, 1.4] alone (with 2 the union reaches the lower cube's exit at 2.6, above); a one-sided sheet over
    the cube has no first interval that is matter, so the texel holds no solid at all."""
    s = _stack_scene("cube")
    f = lrsm.render(s, config={"solid": True, "rsm_size": 128, "blur": 0, "layers": 1, "solid_intervals": 1})
    x, y = _texel_of(lrsm, (0.0, 2.0, 0.0))
    entry, exit_, occ_u, occ_v = _merged(_solid_level(lrsm, 0)[:, y, x])
    assert (entry, exit_) == (pytest.approx(1.0, abs=1e-3), pytest.approx(1.4, abs=1e-3))
    plain = lrsm.render(s, config={"rsm_size": 128, "blur": 0, "layers": 1}).stats["triangles_rasterized"]
    assert f.stats["triangles_rasterized"] == plain  # the RSM pass's two draws filled the interval
    lrsm.render(_stack_scene("sheet"), config={"solid": True, "rsm_size": 128, "blur": 0, "layers": 1,
                                               "solid_intervals": 1})
    assert _merged(_solid_level(lrsm, 0)[:, y, x])[2] == 0.0


def test_solid_slabs_split_the_pyramid_apart_from_the_layers(lrsm):
    """``solid_slabs = 8`` with 5 RSM layers: the pyramid has 8 slabs, split from the same histogram as
    the layers (the same rule for 8 layers), each slab's part of the wall inside its bounds and their union
    the wall's interval [2, 3] as with the layers' own slabs; the layers themselves are unchanged."""
    s = load_scene("leak-thick", size=(48, 27))
    cfg = {"solid": True, "rsm_size": 128, "blur": 0}
    lrsm.render(s, config=cfg)
    five = lrsm.last_rsm.split.boundaries.copy()
    f8 = lrsm.render(s, config={**cfg, "layers": 8})
    eight = lrsm.last_rsm.split.boundaries.copy()
    f = lrsm.render(s, config={**cfg, "solid_slabs": 8})
    np.testing.assert_array_equal(lrsm.last_rsm.split.boundaries, five)
    lvl0 = _solid_level(lrsm, 0)
    assert lvl0.shape[0] == len(eight) - 1 == 8
    x, y = _texel_of(lrsm, (0.0, 1.0, 0.3))
    entry, exit_, occ_u, occ_v = _merged(lvl0[:, y, x])
    assert entry == pytest.approx(2.0, abs=1e-3) and exit_ == pytest.approx(3.0, abs=1e-3)
    held = [k for k in range(8) if lvl0[k, y, x, 2] > 0]
    assert len(held) >= 2  # the wall spans several of the 8 slabs
    for k in held:
        assert (k == 0 or lvl0[k, y, x, 0] >= eight[k] - 1e-4) and (k == 7 or lvl0[k, y, x, 1] <= eight[k + 1] + 1e-4)
    # the gather reads the solid through the solid slabs: 8 slabs with 5 layers block like 8 layers
    # with 8 slabs on the receiver (the leak scenes' figures are the same to 1e-3, bench/leak_study.py)
    zero, lit = region_masks(s)
    from harness.metrics import leaked_light

    plain = lrsm.render(s, config={"rsm_size": 128, "blur": 0})
    f5 = lrsm.render(s, config=cfg)
    leak = {k: leaked_light(v.images["indirect"], zero, lit).value
            for k, v in (("plain", plain), ("5", f5), ("5+8", f), ("8", f8))}
    assert leak["5+8"] < 0.1 * leak["plain"]  # measured 0.029 vs 0.60
    assert leak["5+8"] < 0.8 * leak["5"]  # thinner merged intervals at this RSM: measured 0.029 vs 0.044
    assert leak["5+8"] == pytest.approx(leak["8"], rel=0.05)  # measured 0.02919 vs 0.02915


def test_solid_cuts_the_leak_under_a_directional_light(lrsm):
    """leak-thick lit by a directional light straight down (or tilted) instead of its spot: the wall
    still shadows nothing the receiver would see directly (Mitsuba 128 spp: zero-region light 0), and the solid
    intervals, found with the directional light's rays (its folded rows in the RSM pass included), still
    block the receiver's false light.  Measured here (96x54, RSM 256, the default cones): 0.58 -> 0.044 (down),
    0.25 -> 0.041 (tilted); the `occlusion` preset at 160x90: 0.58 -> 0.018 and 0.26 -> 0.011."""
    import tomllib
    from pathlib import Path

    from harness.metrics import leaked_light
    from scenes.loader import load_scene_dict

    path = Path(__file__).resolve().parent.parent / "scenes" / "data" / "leak-thick.toml"
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    for direction in ([0.0, -1.0, 0.0], [0.15, -1.0, 0.1]):
        d = dict(data, light={"type": "directional", "direction": direction, "irradiance": [2.0, 2.0, 2.0]},
                 camera=dict(data["camera"], resolution=[96, 54]))
        s = load_scene_dict(d, file=path)
        zero, lit = region_masks(s)
        leak = {solid: leaked_light(lrsm.render(s, config={"solid": solid, "rsm_size": 256}).images["indirect"],
                                    zero, lit).value for solid in (False, True)}
        assert leak[False] > 0.15, direction
        assert leak[True] < 0.25 * leak[False], (direction, leak)
