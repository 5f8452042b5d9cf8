"""LRSM renderer (renderers/lrsm): layer split math, knobs, and rendered images against Mitsuba.

GL tests render small (Cornell 96x96, occluder 128x72, RSM 256^2).  The Mitsuba references are
rendered once and kept in pytest's cache folder (``.pytest_cache``), so a warm run renders no Mitsuba.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from skimage.metrics import structural_similarity

from harness.references import get_reference
from harness.tonemap import tonemap
from renderers.lrsm.config import LRSMConfig
from renderers.lrsm.layers import (LayerSplit, cap_bins, compute_split, layer_index, split_even, split_kmeans,
                                   split_quantile)
from renderers.registry import create_renderer
from scenes import load_scene
from scenes.errors import ConfigError

#: CI sizes (acceptance is asserted here; bench/lrsm_study.py prints the full tables)
CORNELL_SIZE = (96, 96)
OCCLUDER_SIZE = (128, 72)
RSM_SIZE = 256
#: Reference samples per pixel: Cornell's total-image SSIM noise floor at 1024 spp is ~0.93 at 96x96
CORNELL_SPP = 1024
OCCLUDER_SPP = 256
#: Acceptance bars of the issue
MIN_TOTAL_SSIM = 0.90
#: The indirect mean must match Mitsuba's within "tens of percent"
MEAN_RATIO_RANGE = (0.7, 1.3)
#: A region's reference chroma counts as clear when |r - g| exceeds this share of (r + g)
CLEAR_CHROMA = 0.15


def _relmse(test: np.ndarray, ref: np.ndarray, eps: float = 1e-2) -> float:
    """Relative MSE, absolute form (eps added to ref^2): harness.metrics.relmse(ref, test, eps=0.01, scale=1)."""
    return float(np.mean((test - ref) ** 2 / (ref ** 2 + eps)))


def _ssim(ref: np.ndarray, test: np.ndarray, exposure: float) -> float:
    return float(structural_similarity(tonemap(ref, exposure), tonemap(test, exposure), channel_axis=-1,
                                       data_range=1.0))


# -- layer split (numpy) -------------------------------------------------------------------------------

def test_even_split_covers_range_equally():
    b = split_even(1.0, 3.0, 4)
    np.testing.assert_allclose(b, [1.0, 1.5, 2.0, 2.5, 3.0])


def test_quantile_split_equal_mass():
    rng = np.random.default_rng(5)
    z = np.concatenate([rng.normal(2.0, 0.05, 20000), rng.uniform(2.5, 6.0, 5000)])
    edges = np.linspace(0.0, 8.0, 1025)
    counts, _ = np.histogram(z, edges)
    b = split_quantile(counts, edges, 5)
    assert len(b) == 6 and np.all(np.diff(b) > 0)
    mass = np.histogram(z, b)[0] / len(z)
    np.testing.assert_allclose(mass, 0.2, atol=0.01)
    # dense cluster around 2.0 gets 4 of 5 layers ("where objects are concentrated, more stratified")
    assert np.sum(b[1:-1] < 2.2) == 3
    assert b[0] == pytest.approx(z.min(), abs=8 / 1024) and b[-1] == pytest.approx(z.max(), abs=8 / 1024)


def test_quantile_split_caps_a_single_dense_depth():
    edges = np.linspace(0.0, 4.0, 257)
    counts = np.zeros(256)
    counts[40:200] = 10.0  # surfaces spread over depth
    counts[230] = 1e5      # a ground plane facing a spot light: 98 % of the fragments at one light depth
    raw = split_quantile(counts, edges, 5, cap=False)
    assert np.sum(raw[1:-1] >= edges[230]) == 4  # uncapped: every inner boundary falls into the plane's bin
    w = cap_bins(counts, 5)
    assert w[230] == pytest.approx(w.sum() / 5, rel=1e-9) and np.all(w[40:200] == 10.0)
    capped = split_quantile(counts, edges, 5)
    assert np.all(np.diff(capped) > 0)
    # the spread surfaces get the other four layers' weight: three boundaries inside them
    np.testing.assert_allclose(capped[1:4], edges[[80, 120, 160]], atol=1e-9)
    # a histogram without a bin above 1/K of the weight is split exactly as before
    rng = np.random.default_rng(5)
    z = np.concatenate([rng.normal(2.0, 0.05, 20000), rng.uniform(2.5, 6.0, 5000)])
    c2, e2 = np.histogram(z, np.linspace(0.0, 8.0, 1025))
    np.testing.assert_array_equal(split_quantile(c2, e2, 5), split_quantile(c2, e2, 5, cap=False))
    np.testing.assert_array_equal(cap_bins(c2, 5), c2)


def test_kmeans_split_separates_clusters():
    edges = np.linspace(0.0, 10.0, 201)
    x = 0.5 * (edges[:-1] + edges[1:])
    counts = (np.exp(-((x - 2.0) / 0.2) ** 2) * 1000 + np.exp(-((x - 5.0) / 0.2) ** 2) * 300
              + np.exp(-((x - 8.0) / 0.2) ** 2) * 100).astype(int)
    b = split_kmeans(counts, edges, 3)
    assert 2.5 < b[1] < 4.5 and 5.5 < b[2] < 7.5
    q = split_quantile(counts, edges, 3)
    assert q[2] < 4.5  # quantiles put two boundaries into the heavy first cluster instead


def test_split_degenerate_histograms():
    edges = np.linspace(0.0, 4.0, 257)
    one_bin = np.zeros(256)
    one_bin[100] = 5000  # a flat floor facing the light: all depth in one bin
    for mode in ("quantile", "quantile_raw", "kmeans", "even"):
        s = compute_split(mode, one_bin, edges, 5)
        assert isinstance(s, LayerSplit) and s.count == 5
        assert np.all(np.diff(s.boundaries) > 0), mode
    empty = compute_split("quantile", np.zeros(256), edges, 3)
    np.testing.assert_allclose(empty.boundaries, [0.0, 4 / 3, 8 / 3, 4.0])
    with pytest.raises(ValueError):
        compute_split("median", one_bin, edges, 3)


def test_layer_index_matches_boundaries():
    b = np.array([1.0, 2.0, 3.0, 5.0])
    np.testing.assert_array_equal(layer_index([0.5, 1.0, 1.99, 2.0, 4.9, 5.0, 9.0], b), [0, 0, 0, 1, 2, 2, 2])
    pad = LayerSplit(b, "even").uniform_array(16)
    assert pad.shape == (17,) and pad[3] == 5.0 and pad[-1] == 5.0


# -- knobs -----------------------------------------------------------------------------------------------

def test_config_defaults_follow_paper_and_cli_strings_parse():
    d = LRSMConfig()
    assert d.layers == 5 and d.cones == 9 and d.g_form == "cdf" and d.occlusion
    c = LRSMConfig.from_mapping({"cones": "16", "layers": "3", "occlusion": "false", "split": "kmeans"}, source="--set")
    assert (c.cones, c.layers, c.occlusion, c.split) == (16, 3, False, "kmeans")


@pytest.mark.parametrize("key,value", [("layers", 0), ("layers", 17), ("cones", 7), ("split", "median"),
                                       ("g_form", "gauss"), ("blur", -1), ("rsm_size", 8), ("step", 0.0)])
def test_config_rejects_out_of_range(key, value):
    with pytest.raises(ConfigError) as e:
        LRSMConfig.from_mapping({key: value}, source="--set")
    assert e.value.key == key and key in str(e.value)


def test_config_rejects_unknown_knob_with_suggestion():
    with pytest.raises(ConfigError, match="did you mean 'layers'"):
        LRSMConfig.from_mapping({"layer": 3})


# -- rendering -------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def lrsm():
    r = create_renderer("lrsm")
    yield r
    r.close()


@pytest.fixture(scope="module")
def ref_cache(request, tmp_path_factory):
    cache = getattr(request.config, "cache", None)  # None under -p no:cacheprovider: a fresh folder instead
    return cache.mkdir("lrsm-references") if cache is not None else tmp_path_factory.mktemp("lrsm-references")


@pytest.fixture(scope="module")
def cornell():
    return load_scene("cornell", size=CORNELL_SIZE)


@pytest.fixture(scope="module")
def cornell_ref(cornell, ref_cache):
    frame, _, _ = get_reference(cornell, spp=CORNELL_SPP, seed=0, cache_dir=ref_cache)
    return frame


@pytest.fixture(scope="module")
def cornell_frame(lrsm, cornell):
    return lrsm.render(cornell, config={"rsm_size": RSM_SIZE}, capture_buffers=True)


def _region_masks(frame) -> dict[str, np.ndarray]:
    """White receivers near the red (x = -1) and green (x = +1) walls, from the G-buffer positions."""
    b = frame.aux["buffers"]
    s = b["supersample"]
    p = b["position"][s // 2::s, s // 2::s]
    x, y, z, cov = p[..., 0], p[..., 1], p[..., 2], p[..., 3] > 0
    floor, ceiling, back = cov & (y < -0.99), cov & (y > 0.99), cov & (z < -0.99)
    return {"floor.red": floor & (x < -0.6), "floor.green": floor & (x > 0.6),
            "ceiling.red": ceiling & (x < -0.6), "ceiling.green": ceiling & (x > 0.6),
            "back.red": back & (x < -0.6), "back.green": back & (x > 0.6)}


def test_cornell_colour_bleeding_matches_reference(cornell_frame, cornell_ref):
    ind, ref = cornell_frame.images["indirect"], cornell_ref.images["indirect"]
    masks = _region_masks(cornell_frame)
    clear = 0
    for name, m in masks.items():
        assert m.sum() >= 10, f"region {name} has only {m.sum()} pixels"
        r, t = ref[m].mean(axis=0), ind[m].mean(axis=0)
        cr, ct = r[0] - r[1], t[0] - t[1]
        print(f"{name}: reference r-g {cr:+.4f}, lrsm r-g {ct:+.4f}")
        if abs(cr) > CLEAR_CHROMA * (r[0] + r[1]):
            clear += 1
            assert np.sign(ct) == np.sign(cr), f"{name}: chroma r-g {ct:+.4f}, reference {cr:+.4f}"
    assert clear >= 3
    # red bleeds on the left, green on the right, on every surface pair, as in the reference
    for surf in ("floor", "ceiling", "back"):
        def chroma(img, side):
            v = img[masks[f"{surf}.{side}"]].mean(axis=0)
            return (v[0] - v[1]) / (v[0] + v[1])
        assert chroma(ref, "red") > chroma(ref, "green")
        assert chroma(ind, "red") > chroma(ind, "green"), surf


def test_cornell_total_ssim_and_units(cornell_frame, cornell_ref, cornell):
    ind, ref = cornell_frame.images["indirect"], cornell_ref.images["indirect"]
    ratio = float(ind.mean() / ref.mean())
    ssim_total = _ssim(cornell_ref.images["total"], cornell_frame.images["total"], cornell.exposure)
    rel = _relmse(ind, ref)
    print(f"cornell 96x96: indirect mean ratio {ratio:.3f}, indirect relMSE {rel:.4f}, total SSIM {ssim_total:.4f}")
    assert MEAN_RATIO_RANGE[0] < ratio < MEAN_RATIO_RANGE[1]
    assert ssim_total >= MIN_TOTAL_SSIM
    # without indirect light the total is far off: the gather is what carries the SSIM
    assert _ssim(cornell_ref.images["total"], cornell_frame.images["direct"], cornell.exposure) < 0.7


def test_timings_and_gpu_bytes(cornell_frame):
    t = cornell_frame.timings_ms
    for k in ("lrsm.layers", "lrsm.mipmaps", "lrsm.gather", "lrsm.blur", "compose"):
        assert k in t and t[k] >= 0.0
    assert t["lrsm.gather"] > 0.0
    st = cornell_frame.stats
    # 6 RGBA16F directional texels + one RGBA32F moments texel + one RGBA16F glossy texel per layer, mips
    texels = sum((RSM_SIZE >> i) ** 2 for i in range(9)) * 5
    assert st["lrsm_gpu_bytes"] == texels * (6 * 8 + 16 + 8)
    assert st["gpu_bytes"] >= st["lrsm_gpu_bytes"]
    b = st["lrsm_layer_bounds"]
    assert len(b) == 6 and all(b2 > b1 for b1, b2 in zip(b, b[1:]))
    np.testing.assert_allclose(cornell_frame.images["total"],
                               cornell_frame.images["direct"] + cornell_frame.images["indirect"])


def test_occlusion_off_worsens_occluder(lrsm, ref_cache):
    scene = load_scene("occluder", size=OCCLUDER_SIZE)
    ref = get_reference(scene, spp=OCCLUDER_SPP, seed=0, cache_dir=ref_cache)[0].images["indirect"]
    w = ref.shape[1]
    on = lrsm.render(scene, config={"rsm_size": RSM_SIZE}).images["indirect"]
    off = lrsm.render(scene, config={"rsm_size": RSM_SIZE, "occlusion": False}).images["indirect"]
    right = [float(a[:, w // 2:].mean()) for a in (ref, on, off)]
    rel_on, rel_off = _relmse(on, ref), _relmse(off, ref)
    print(f"occluder right-half indirect: reference {right[0]:.5f}, occlusion on {right[1]:.5f}, off {right[2]:.5f}; "
          f"relMSE on {rel_on:.5f}, off {rel_off:.5f}")
    assert right[0] < 1e-4  # the reference's receiver sees no lit surface
    assert right[2] > 1.2 * right[1]
    assert rel_off > 1.3 * rel_on


@pytest.mark.parametrize("name,size", [("cornell", (64, 48)), ("occluder", (128, 72))])
def test_march_jitter_makes_the_image_independent_of_the_sample_phase(lrsm, name, size):
    """The samples along a cone are d_i = start q^i, so `start` sets their phase against thin geometry:
    a 25 % change of it moved the mean indirect by up to 36 % (the sample either lands in a wall's depth
    window or steps over it).  With march_jitter every pixel and cone draws its own phase, so the mean
    stops depending on it (within 3 %, measured <= 1.5 %)."""
    scene = load_scene(name, size=size)
    spread = {}
    for jitter in (False, True):
        m = np.array([lrsm.render(scene, config={"start": st, "march_jitter": jitter}).images["indirect"].mean()
                      for st in (0.003, 0.0035, 0.004, 0.005)])
        spread[jitter] = float(np.max(np.abs(m / m[2] - 1.0)))
    print(f"{name}: largest mean change over start 0.003-0.005: {spread}")
    assert spread[True] < 0.03
    assert spread[False] > 0.1  # the aliasing the knob removes (the test can fail)


def test_march_phase_zero_is_the_default_and_other_phases_move_the_samples(lrsm):
    """march_phase (a placement knob, pooled by the claims) shifts every cone's samples by a fraction of a
    step; 0 is the default bit for bit, and on Cornell other phases change the mean by several percent
    (160x120: 0.957 / 0.998 / 1.070 / 1.027x Mitsuba's at phases 0 / 0.25 / 0.5 / 0.75)."""
    scene = load_scene("cornell", size=(64, 48))
    base = lrsm.render(scene, config={}).images["indirect"]
    np.testing.assert_array_equal(base, lrsm.render(scene, config={"march_phase": 0.0}).images["indirect"])
    means = [lrsm.render(scene, config={"march_phase": p}).images["indirect"].mean() / base.mean() for p in (0.25, 0.5, 0.75)]
    assert max(abs(m - 1.0) for m in means) > 0.02
    with pytest.raises(ConfigError, match="march_phase"):
        LRSMConfig.from_mapping({"march_phase": 1.0})


GROUND_PLANE = """
[materials.black-ground]
albedo = [0.0, 0.0, 0.0]

[[shapes]]
name = "black-ground"
type = "rectangle"
material = "black-ground"
to_world = [{scale = [8.0, 8.0, 1.0]}, {rotate = [1, 0, 0, -90]}, {translate = [0.0, -0.01, 0.0]}]
"""


def test_an_albedo_zero_ground_plane_adds_no_light(lrsm, tmp_path):
    """Known truth: a black plane just below leak-window (under its one-sided floor and the void
    around it) reflects nothing and hides nothing the receivers see, so their one-bounce light is
    unchanged.  The plane holds most of the light-space fragments at one light depth: the uncapped
    quantile split gave it 4 of the 5 layers and the LRSM's mean indirect rose 6.9x."""
    from pathlib import Path

    shipped = Path(__file__).resolve().parents[1] / "scenes" / "data" / "leak-window.toml"
    grounded = tmp_path / "leak-window-ground.toml"
    grounded.write_text(shipped.read_text() + GROUND_PLANE)
    size = (96, 54)
    ratio = {}
    for split in ("quantile", "quantile_raw"):
        cfg = {"rsm_size": RSM_SIZE, "split": split}
        base = lrsm.render(load_scene(shipped, size=size), config=cfg).images["indirect"].mean()
        ground = lrsm.render(load_scene(grounded, size=size), config=cfg).images["indirect"].mean()
        ratio[split] = float(ground / base)
    print(f"mean indirect with / without the black ground plane: {ratio}")
    assert 0.8 <= ratio["quantile"] <= 1.25
    assert ratio["quantile_raw"] > 3.0  # the failure the cap removes (the test can fail)


def test_moved_light_is_recomputed_and_matches_fresh_renderer(lrsm, cornell):
    cfg = {"rsm_size": 128, "supersample": 1}
    first = lrsm.render(cornell, config=cfg)
    moved = cornell.with_light(dataclasses.replace(cornell.light, position=(-0.5, 0.9, 0.3),
                                                   target=(-0.6, -1.0, 0.2)))
    second = lrsm.render(moved, config=cfg)
    a, b = first.images["indirect"], second.images["indirect"]
    assert np.abs(a - b).mean() > 0.2 * a.mean()
    w = a.shape[1]
    # light moved towards the red wall: more red light bounced on the whole image
    assert (b[..., 0] - b[..., 1]).mean() > (a[..., 0] - a[..., 1]).mean()
    with create_renderer("lrsm") as fresh:
        third = fresh.render(moved, config=cfg)
    for comp in ("direct", "indirect", "total"):
        assert np.array_equal(second.images[comp], third.images[comp]), comp
    assert w == CORNELL_SIZE[0]


def test_knobs_change_the_image(lrsm, cornell):
    base = {"rsm_size": 128, "supersample": 1}
    ref = lrsm.render(cornell, config=base).images["indirect"]
    for change in ({"g_form": "paper"}, {"cones": 16}, {"layers": 1}, {"split": "even"}, {"falloff": "linear"},
                   {"coverage": "light"}, {"lit_test": "shadow_map"}):
        img = lrsm.render(cornell, config={**base, **change}).images["indirect"]
        assert np.isfinite(img).all() and img.min() >= 0.0, change
        assert not np.array_equal(img, ref), change
    # blur: smoother (less energy in pixel-to-pixel differences), same mean within 5 %
    sharp = lrsm.render(cornell, config={**base, "blur": 0}).images["indirect"]
    soft = lrsm.render(cornell, config={**base, "blur": 4, "blur_mode": "gaussian"}).images["indirect"]
    def rough(img):
        return float(np.mean(np.diff(img, axis=1) ** 2) + np.mean(np.diff(img, axis=0) ** 2))
    assert rough(soft) < 0.8 * rough(sharp)
    assert soft.mean() == pytest.approx(sharp.mean(), rel=0.05)


def test_glossy_cone_adds_reflection(lrsm):
    scene = load_scene("cornell-glossy", size=(64, 64))
    on = lrsm.render(scene, config={"rsm_size": 128, "supersample": 1}, capture_buffers=True)
    off = lrsm.render(scene, config={"rsm_size": 128, "supersample": 1, "glossy": False})
    b = on.aux["buffers"]
    glossy = b["albedo"][::1, ::1, 3] > 0  # supersample 1: same grid as the image
    diff = on.images["indirect"] - off.images["indirect"]
    assert np.all(np.abs(diff[~glossy]) < 1e-6)
    assert diff[glossy].mean() > 0.0 and (diff[glossy] > 0).mean() > 0.3


def _sun_scene():
    from scenes.loader import load_scene_dict

    # a sunlit floor and a wall facing it, half of the floor under a roof: indirect on the wall
    return load_scene_dict({
        "name": "sun-wall",
        "camera": {"position": [0.0, 1.2, 4.0], "target": [0.0, 0.6, 0.0], "up": [0.0, 1.0, 0.0],
                   "fov": 60.0, "resolution": [64, 48]},
        "light": {"type": "directional", "direction": [0.4, -1.0, -0.3], "irradiance": [3.0, 3.0, 3.0]},
        "materials": {"white": {"albedo": [0.8, 0.8, 0.8]}, "red": {"albedo": [0.8, 0.2, 0.1]}},
        "shapes": [
            {"name": "floor", "type": "rectangle", "material": "red",
             "to_world": [{"scale": [2.0, 2.0, 1.0]}, {"rotate": [1, 0, 0, -90]}]},
            {"name": "wall", "type": "rectangle", "material": "white",
             "to_world": [{"scale": [2.0, 1.0, 1.0]}, {"translate": [0.0, 1.0, -2.0]}]},
            {"name": "roof", "type": "rectangle", "material": "white",
             "to_world": [{"scale": [1.0, 2.0, 1.0]}, {"rotate": [1, 0, 0, 90]}, {"translate": [-1.0, 1.5, 0.0]}]},
        ],
    })


def test_directional_light_units_against_mitsuba(lrsm, ref_cache):
    scene = _sun_scene()
    ref = get_reference(scene, spp=256, seed=0, cache_dir=ref_cache)[0].images["indirect"]
    img = lrsm.render(scene, config={"rsm_size": RSM_SIZE}).images["indirect"]
    ratio = float(img.mean() / ref.mean())
    print(f"sun-wall: indirect mean ratio {ratio:.3f}, relMSE {_relmse(img, ref):.5f}")
    assert MEAN_RATIO_RANGE[0] < ratio < MEAN_RATIO_RANGE[1]
    # the wall gets red light bounced off the floor, in both
    assert (ref[..., 0] - ref[..., 1]).mean() > 0 and (img[..., 0] - img[..., 1]).mean() > 0


def test_glossy_senders_light_the_ceiling(lrsm):
    # cornell-glossy: the spot's mirror-like reflection off the glossy floor lights the ceiling
    scene = load_scene("cornell-glossy", size=(64, 64))
    cfg = {"rsm_size": 128, "supersample": 1}
    on = lrsm.render(scene, config=cfg, capture_buffers=True)
    off = lrsm.render(scene, config={**cfg, "glossy_senders": False})
    ceiling = on.aux["buffers"]["position"][..., 1] > 0.99
    assert ceiling.sum() > 50
    gain = on.images["indirect"][ceiling].mean() / off.images["indirect"][ceiling].mean()
    print(f"cornell-glossy ceiling indirect, glossy senders on / off: {gain:.2f}")
    assert gain > 1.3


def test_debug_views_written(lrsm, cornell, tmp_path):
    lrsm.render(cornell.with_camera(cornell.camera.with_size(48, 48)),
                config={"rsm_size": 64, "supersample": 1, "layers": 3, "cones": 5, "debug_dir": str(tmp_path)})
    names = {p.name for p in tmp_path.iterdir()}
    for k in range(3):
        assert {f"layer{k}.flux.png", f"layer{k}.normal.png", f"layer{k}.depth.png"} <= names
    assert {f"cone{c}.png" for c in range(5)} <= names
    assert {"layers.camera.png", "indirect.png", "layers.txt"} <= names
    assert not any(n.startswith(".") for n in names)  # no temp files left
    from PIL import Image

    cam = np.asarray(Image.open(tmp_path / "layers.camera.png"))
    assert cam.shape == (48, 48, 3) and len({tuple(c) for c in cam.reshape(-1, 3)}) >= 3


def test_cli_render_with_sets(tmp_path):
    from harness.cli import main

    out = tmp_path / "out"
    dbg = out / "debug"  # --debug is relative to --out (write paths stay inside the output folder)
    rc = main(["render", "--scene", "cornell", "--renderer", "lrsm", "--size", "48x48", "--out", str(out),
               "--set", "cones=16", "--set", "layers=3", "--set", "rsm_size=64", "--set", "supersample=1",
               "--debug", "debug"])
    assert rc == 0
    assert (out / "indirect.exr").is_file() and (out / "total.png").is_file()
    assert (dbg / "cone15.png").is_file() and (dbg / "layer2.depth.png").is_file()
    assert main(["render", "--scene", "cornell", "--renderer", "lrsm", "--out", str(out), "--set", "layers=40"]) == 2


def test_step_is_a_cost_knob_not_a_bias(lrsm, cornell):
    # with the opacity correction, halving the step adds samples but not energy (without it: +41 %)
    base = {"rsm_size": 128, "supersample": 1}
    coarse = lrsm.render(cornell, config={**base, "step": 1.0}).images["indirect"].mean()
    fine = lrsm.render(cornell, config={**base, "step": 0.5}).images["indirect"].mean()
    assert fine / coarse == pytest.approx(1.0, abs=0.1)


def test_render_command_applies_a_named_preset_before_set(tmp_path):
    """``lrsm render --preset NAME [--presets FILE]``: a built-in or tuned preset, --set over it, recorded
    in frame.json (before, a preset could only be named in run configs)."""
    import json

    from harness.cli import main

    out = tmp_path / "p"
    assert main(["render", "--scene", "cornell", "--renderer", "lrsm", "--size", "32x24", "--out", str(out),
                 "--preset", "cones16", "--set", "blur=2"]) == 0
    rec = json.loads((out / "frame.json").read_text())
    assert rec["preset"] == "cones16"
    assert (rec["config"]["cones"], rec["config"]["interleave"], rec["config"]["blur"]) == (16, 2, 2)
    presets = tmp_path / "tuned.toml"
    presets.write_text("[lrsm.tuned]\nlayers = 3\n")
    assert main(["render", "--scene", "cornell", "--renderer", "lrsm", "--size", "32x24", "--out", str(out),
                 "--preset", "tuned", "--presets", str(presets)]) == 0
    assert json.loads((out / "frame.json").read_text())["config"]["layers"] == 3
    assert main(["render", "--scene", "cornell", "--renderer", "lrsm", "--out", str(out), "--preset", "cone16"]) == 2
    assert main(["render", "--scene", "cornell", "--renderer", "lrsm", "--out", str(out), "--presets", str(presets)]) == 2
