"""compare_frames: the contract the batch runner uses, on synthetic and on real frames."""
from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from harness.comparison import (
    METRIC_NAMES,
    ComparisonError,
    ComparisonResult,
    MapInfo,
    compare_frames,
    display_exposure,
)
from renderers.frame import Frame
from scenes.errors import LrsmError

H, W = 48, 64


def _scene_images(seed=0):
    """A smooth 'lit room': direct light plus an indirect image with a dark corner."""
    yy, xx = np.mgrid[0:H, 0:W].astype(np.float64)
    direct = np.stack([0.2 + 0.5 * xx / W, 0.3 + 0.3 * yy / H, np.full((H, W), 0.25)], axis=-1)
    indirect = 0.3 * direct[..., ::-1].copy()
    indirect[:16, :16] = 0.0                     # no indirect light reaches this corner
    return direct, indirect


def _reference(*, halves=True, noise=0.03, seed=1):
    rng = np.random.default_rng(seed)
    direct, indirect = _scene_images()
    hd = [np.clip(direct * (1 + rng.normal(0, noise, direct.shape)), 0, None) for _ in range(2)]
    hi = [np.clip(indirect * (1 + rng.normal(0, noise, indirect.shape)), 0, None) for _ in range(2)]
    ht = [d + i for d, i in zip(hd, hi)]
    comp = {"direct": hd, "indirect": hi, "total": ht}
    images = {c: ((v[0] + v[1]) / 2).astype(np.float32) for c, v in comp.items()}
    aux = {"halves": {c: tuple(x.astype(np.float32) for x in v) for c, v in comp.items()},
           "spp_halves": (128, 128)} if halves else {}
    return Frame(images=images, renderer="mitsuba", aux=aux)


def _technique(images: dict, name="lrsm") -> Frame:
    return Frame(images={k: np.asarray(v, np.float32) for k, v in images.items()}, renderer=name)


CONTRACT_METRICS = [f"{c}.{m}" for c in ("total", "indirect") for m in METRIC_NAMES] + [
    f"noise.{c}.{m}" for c in ("total", "indirect") for m in METRIC_NAMES] + [
    "indirect.leak_fraction", "indirect.leak_mean", "total.stripe_score", "indirect.stripe_score"]
CONTRACT_MAPS = ["total.signed_error", "total.ssim", "total.flip", "total.de2000", "total.stripes",
                 "indirect.signed_error", "indirect.ssim", "indirect.flip", "indirect.de2000",
                 "indirect.stripes", "indirect.leak"]


def test_contract_keys_and_map_files(tmp_path):
    ref = _reference()
    test = _technique({c: v * 1.1 for c, v in ref.images.items()})
    res = compare_frames(ref, test, exposure=1.5, maps_dir=tmp_path / "maps")
    assert isinstance(res, ComparisonResult)
    assert set(CONTRACT_METRICS) <= set(res.metrics)
    assert all(isinstance(v, float) for v in res.metrics.values())
    assert sorted(res.maps) == sorted(CONTRACT_MAPS)
    for name, info in res.maps.items():
        assert isinstance(info, MapInfo)
        assert info.path == tmp_path / "maps" / f"{name}.png"
        with Image.open(info.path) as im:
            assert im.size == (W, H) and im.mode == "RGB"
        assert len(info.description) > 20 and "\n" not in info.description
        assert all(isinstance(v, float) for v in info.summary.values())
    assert not list((tmp_path / "maps").glob(".*"))          # atomic writes leave no temp files
    p = res.params
    assert p["exposure"] == 1.5 and p["relmse_eps"] == 1.0 and p["mare_eps"] == 1.0
    for m in METRIC_NAMES:                   # the 95 % interval contains the score
        assert res.metrics[f"total.{m}.lo"] <= res.metrics[f"total.{m}"] <= res.metrics[f"total.{m}.hi"], m
    assert p["interval"]["tile_px"] == 16 and p["interval"]["level"] == 0.95
    assert p["flip"]["ppd"] == pytest.approx(67.02, abs=0.01)
    assert p["leak"]["dark_relative"] == 0.02
    # 10 % too bright everywhere: relative bias +0.1, relMSE ~ 0.01 r^2/(r^2+eps) < 0.01
    assert res.metrics["total.bias_rel"] == pytest.approx(0.1, rel=1e-4)
    assert 0.004 < res.metrics["total.relmse"] < 0.01


def test_identical_frames_score_ideal_and_floor_is_finite():
    ref = _reference()
    res = compare_frames(ref, _technique(ref.images, "mitsuba"), exposure=1.0, maps_dir=None)
    for c in ("total", "indirect"):
        m = res.metrics
        assert m[f"{c}.psnr"] == math.inf
        assert m[f"{c}.ssim"] == pytest.approx(1.0, abs=1e-6)
        assert m[f"{c}.relmse"] == 0.0 and m[f"{c}.mare"] == 0.0
        assert m[f"{c}.flip"] == 0.0
        assert m[f"{c}.de2000_mean"] == pytest.approx(0.0, abs=1e-9)
        assert m[f"{c}.stripe_score"] == 0.0
        assert 20 < m[f"noise.{c}.psnr"] < 80
        assert 0 < m[f"noise.{c}.ssim"] < 1
        assert 0 < m[f"noise.{c}.flip"] < 0.2
        assert 0 < m[f"noise.{c}.de2000_p95"] < 10
        # no estimator from the halves alone is within 5 % for relMSE and MARE (docs/NOISE_FLOORS.md)
        assert math.isnan(m[f"noise.{c}.relmse"]) and math.isnan(m[f"noise.{c}.mare"])
        # the scale fit has no floor estimator: no all-NaN noise columns for it
        assert f"noise.{c}.relmse_scaled" not in m and f"noise.{c}.relmse_scale" not in m
    assert {k.split(".", 2)[2] for k in res.metrics if k.startswith("noise.total.")} == set(METRIC_NAMES) | {"stripe_score"}
    assert res.params["noise_floor"]["relmse"].startswith("none: ")
    assert res.params["noise_floor"]["ssim"].startswith("noise-corrected SSIM")
    assert res.metrics["indirect.leak_fraction"] == 0.0
    assert all(info.path is None for info in res.maps.values())


def test_noise_floor_predicts_an_independent_render():
    """An independent render with the reference's noise scores 3 dB below the floor (MSE 2 sigma^2 vs sigma^2)."""
    ref = _reference(seed=1)
    other = _reference(seed=2)
    res = compare_frames(ref, _technique(other.images, "mitsuba"), exposure=1.0, flip=False)
    for c in ("total", "indirect"):
        gap = res.metrics[f"noise.{c}.psnr"] - res.metrics[f"{c}.psnr"]
        assert gap == pytest.approx(10 * math.log10(2), abs=0.25)


def test_no_halves_gives_nan_floor_and_flip_off_gives_nan_flip():
    ref = _reference(halves=False)
    res = compare_frames(ref, _technique(ref.images), exposure=1.0, flip=False, components=("total",))
    assert math.isnan(res.metrics["total.flip"])
    assert "total.flip" not in res.maps
    assert all(math.isnan(res.metrics[f"noise.total.{m}"]) for m in METRIC_NAMES)
    assert not any(k.startswith("indirect") for k in res.metrics)


def test_leak_and_missing_indirect_light():
    ref = _reference()
    leaky = {c: v.copy() for c, v in ref.images.items()}
    leaky["indirect"][:16, :16] = 0.05            # light in the corner the reference leaves dark
    leaky["total"] = leaky["direct"] + leaky["indirect"]
    res = compare_frames(ref, _technique(leaky), exposure=1.0, flip=False)
    assert res.metrics["indirect.leak_fraction"] == pytest.approx(1.0)
    assert res.metrics["indirect.leak_mean"] == pytest.approx(0.05, rel=1e-4)
    direct_only = _technique({"direct": ref.images["direct"], "indirect": np.zeros((H, W, 3)),
                              "total": ref.images["direct"]}, "direct")
    res = compare_frames(ref, direct_only, exposure=1.0, flip=False)
    assert res.metrics["indirect.bias_rel"] == pytest.approx(-1.0)
    assert res.metrics["indirect.leak_fraction"] == 0.0
    assert res.metrics["total.bias_rel"] < -0.2


def test_stripes_in_the_technique_are_scored():
    ref = _reference()
    yy = np.arange(H)[:, None, None]
    striped = {c: v * (1 + 0.15 * np.sin(2 * np.pi * yy / 6)) for c, v in ref.images.items()}
    res = compare_frames(ref, _technique(striped), exposure=1.0, flip=False)
    assert res.metrics["total.stripe_score"] > 0.5
    assert res.metrics["indirect.stripe_score"] > 0.5
    assert res.maps["total.stripes"].summary["period_px"] == pytest.approx(6.0, rel=0.05)
    assert res.metrics["noise.total.stripe_score"] < 0.05
    smooth = compare_frames(ref, _technique({c: v * 1.1 for c, v in ref.images.items()}),
                            exposure=1.0, flip=False)
    assert smooth.metrics["total.stripe_score"] < 0.05


def test_errors_name_component_frame_and_fix():
    ref = _reference()
    bad = {c: v.copy() for c, v in ref.images.items()}
    bad["indirect"][5, 5] = np.nan
    with pytest.raises(ComparisonError, match=r"'indirect' of test \(renderer 'lrsm'\).*1 pixel") as ei:
        compare_frames(ref, _technique(bad), exposure=1.0, flip=False)
    assert isinstance(ei.value, LrsmError) and isinstance(ei.value, ValueError)
    neg = {c: v.copy() for c, v in ref.images.items()}
    neg["total"][0, 0] = -1.0
    with pytest.raises(ComparisonError, match="negative radiance"):
        compare_frames(ref, _technique(neg), exposure=1.0, flip=False)
    small = {c: v[:24] for c, v in ref.images.items()}
    with pytest.raises(ComparisonError, match="differ in shape"):
        compare_frames(ref, _technique(small), exposure=1.0, flip=False)
    with pytest.raises(ComparisonError, match="has no 'indirect' image.*components="):
        compare_frames(ref, _technique({"total": ref.images["total"]}), exposure=1.0)
    for e in (0.0, -1.0, float("nan"), "bright"):
        with pytest.raises(ComparisonError, match="exposure must be a positive"):
            compare_frames(ref, ref, exposure=e)


def test_tiny_negative_reference_indirect_is_clamped():
    ref = _reference()
    ref.images["indirect"][0, 0, 0] = -1e-6        # rounding noise of total - direct
    res = compare_frames(ref, _technique(ref.images), exposure=1.0, flip=False, components=("indirect",))
    assert res.params["clamped_negative"]["indirect"]["reference"] == 1
    assert res.metrics["indirect.relmse"] == pytest.approx(0.0, abs=1e-12)


def test_display_exposure_maps_p99_to_target():
    img = np.zeros((100, 100, 3))
    img[..., 1] = np.linspace(0, 2, 10000).reshape(100, 100)
    assert 2 * 0.99 * display_exposure(img) == pytest.approx(0.8, rel=1e-3)
    assert display_exposure(np.zeros((4, 4, 3))) == 1.0


# ---------------------------------------------------------------- real renderers (small)
@pytest.fixture(scope="module")
def cornell_frames():
    from renderers.registry import create_renderer
    from scenes import load_scene

    scene = load_scene("cornell", size=(64, 64))
    with create_renderer("mitsuba") as m:
        ref = m.render(scene, config={"spp": 256, "seed": 0})   # the PSNR floor is validated from 256 spp
        other = m.render(scene, config={"spp": 256, "seed": 1})
    return scene, ref, other


def test_real_reference_against_independent_render(cornell_frames):
    scene, ref, other = cornell_frames
    res = compare_frames(ref, other, exposure=scene.exposure, flip=False)
    for c in ("total", "indirect"):
        gap = res.metrics[f"noise.{c}.psnr"] - res.metrics[f"{c}.psnr"]
        # theory: 3.01 dB; Monte Carlo noise is heavy-tailed and the tone curve clips
        assert 2.2 < gap < 3.8, (c, gap)
        assert res.metrics[f"{c}.stripe_score"] < 0.05
    # at 256 spp the 64x64 Cornell reference may have no pixel below the dark threshold (NaN)
    assert not res.metrics["indirect.leak_fraction"] >= 0.02


def test_real_direct_only_technique(cornell_frames):
    from renderers.registry import create_renderer

    scene, ref, _ = cornell_frames
    with create_renderer("direct") as d:
        frame = d.render(scene)
    res = compare_frames(ref, frame, exposure=scene.exposure, flip=True)
    assert res.metrics["indirect.bias_rel"] == pytest.approx(-1.0)
    assert res.metrics["total.bias_rel"] < -0.2                 # the Cornell box has a lot of indirect light
    assert res.metrics["total.psnr"] < res.metrics["noise.total.psnr"] - 5
    assert res.metrics["total.flip"] > res.metrics["noise.total.flip"]


def test_params_are_strict_json_and_options():
    import json

    ref = _reference()
    test = _technique({c: v * 0.9 for c, v in ref.images.items()})
    res = compare_frames(ref, test, exposure=1.0, components=("total",), flip_hdr=True, noise_floor=False)
    text = json.dumps(res.params, allow_nan=False)          # no inf/NaN: reports parse it as JSON
    assert '"dynamic_range": "LDR"' in text and '"dynamic_range": "HDR"' in text
    assert 0 < res.metrics["total.flip_hdr"] < 1
    assert math.isnan(res.metrics["noise.total.psnr"]) and "noise.total.flip_hdr" not in res.metrics  # no HDR-FLIP floor estimator
    assert res.params["display_exposure"]["total"] > 0


def test_recorded_display_exposure_is_the_one_the_report_uses():
    """One constant: the job's params['display_exposure'] and the report's indirect previews (were 0.8 vs 0.9)."""
    from harness.report.templating import INDIRECT_DISPLAY_LEVEL, INDIRECT_PERCENTILE
    from harness.tonemap import DISPLAY_PERCENTILE, DISPLAY_TARGET, display_exposure

    assert (INDIRECT_DISPLAY_LEVEL, INDIRECT_PERCENTILE) == (DISPLAY_TARGET, DISPLAY_PERCENTILE)
    img = np.linspace(0, 2, 20 * 30 * 3, dtype=np.float32).reshape(20, 30, 3)
    level = float(np.percentile(img.max(axis=2), INDIRECT_PERCENTILE))
    assert display_exposure(img) == pytest.approx(INDIRECT_DISPLAY_LEVEL / level, rel=1e-6)
