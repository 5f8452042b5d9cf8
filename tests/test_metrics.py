"""Image metrics: analytic values, validation before any library call, noise floor."""
from __future__ import annotations

import math

import numpy as np
import pytest

from harness import metrics as M

SIZE = 64
DTYPES = (np.float32, np.float64)
SHAPES = ((SIZE, SIZE), (SIZE, SIZE, 1), (SIZE, SIZE, 3))


def _rand(shape, dtype, lo=0.1, hi=0.9, seed=0):
    return np.random.default_rng(seed).uniform(lo, hi, shape).astype(dtype)


# ---------------------------------------------------------------- identical images
@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("shape", SHAPES)
def test_identical_images_score_ideal(dtype, shape):
    a = _rand(shape, dtype)
    assert M.psnr(a, a.copy()).value == math.inf
    assert M.ssim(a, a.copy()).value == pytest.approx(1.0, abs=1e-6)
    assert M.relmse(a, a.copy()).value == 0.0
    assert M.mare(a, a.copy()).value == 0.0


@pytest.mark.parametrize("dtype", DTYPES)
def test_identical_images_flip_and_de2000_zero(dtype):
    a = _rand((SIZE, SIZE, 3), dtype)
    f = M.flip(a, a.copy())
    assert f.value == 0.0
    assert f.map.shape == (SIZE, SIZE) and f.map.max() == 0.0
    d = M.ciede2000(a, a.copy())
    assert d.value == pytest.approx(0.0, abs=1e-9)
    assert d.stats["p95"] == pytest.approx(0.0, abs=1e-9)


# ---------------------------------------------------------------- known shift
@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("shape", SHAPES)
def test_constant_offset_gives_analytic_values(dtype, shape):
    r = np.full(shape, 0.3, dtype)
    t = np.full(shape, 0.4, dtype)
    res = M.psnr(r, t)
    assert res.stats["mse"] == pytest.approx(0.01, rel=1e-5)
    assert res.value == pytest.approx(20.0, abs=1e-4)       # 10 log10(1 / 0.01)
    # scale-free: m = mean(r) = 0.3; relMSE = 0.1^2 / (0.3^2 (1 + 1)); MARE = 0.1 / (0.3 (1 + 1))
    assert M.relmse(r, t).value == pytest.approx(0.01 / (0.09 * 2), rel=1e-5)
    assert M.relmse(r, t).params["eps"] == M.RELMSE_EPSILON == 1.0
    assert M.relmse(r, t).params["eps_abs"] == pytest.approx(0.09, rel=1e-5)
    assert M.mare(r, t).value == pytest.approx(0.1 / (0.3 * 2), rel=1e-5)
    # eps=0.01, scale=1 is the literature's absolute form r^2 + 0.01: 0.1^2 / (0.09 + 0.01) = 0.1
    assert M.relmse(r, t, eps=0.01, scale=1.0).value == pytest.approx(0.1, rel=1e-5)
    assert M.mare(r, t, eps=0.01, scale=1.0).value == pytest.approx(0.1 / 0.31, rel=1e-5)
    # SSIM of two constants: luminance term only, (2 mu_x mu_y + C1) / (mu_x^2 + mu_y^2 + C1), C1 = (0.01)^2
    c1 = 1e-4
    assert M.ssim(r, t).value == pytest.approx((2 * 0.12 + c1) / (0.25 + c1), abs=1e-6)


def test_relmse_is_per_channel_average():
    r = np.full((16, 16, 3), 0.3)
    t = r.copy()
    t[..., 0] = 0.4                     # one channel off: mean over channels is a third
    m = 0.3
    assert M.relmse(r, t).value == pytest.approx(0.01 / (0.09 + 1.0 * m * m) / 3, rel=1e-9)
    assert M.relmse(r, t, eps=0.01).value == pytest.approx(0.01 / (0.09 + 0.01 * m * m) / 3, rel=1e-9)


@pytest.mark.parametrize("k", (0.5, 2.0, 10.0))
def test_relative_errors_are_invariant_to_a_common_scale(k):
    """Scaling reference and test by one factor leaves relMSE and MARE unchanged (the absolute
    epsilon form changed by 40x between k = 0.5 and 10 on Cornell)."""
    rng = np.random.default_rng(5)
    r = rng.gamma(0.5, 0.05, (48, 48, 3))            # dark, skewed radiance: most pixels below 0.1
    r[:8] = 0.0                                       # and some black ones
    t = r * rng.uniform(0.7, 1.3, r.shape) + rng.uniform(0, 0.01, r.shape)
    for fn in (M.relmse, M.mare):
        base = fn(r, t).value
        assert fn(k * r, k * t).value == pytest.approx(base, rel=1e-9)
        # the absolute form is not invariant: the test can fail
        assert fn(k * r, k * t, eps=0.01, scale=1.0).value != pytest.approx(fn(r, t, eps=0.01, scale=1.0).value,
                                                                           rel=1e-3)


def test_relative_error_of_black_reference_falls_back_to_unit_scale():
    r = np.zeros((16, 16, 3))
    t = np.full((16, 16, 3), 0.1)
    res = M.relmse(r, t)
    assert res.params["scale_fallback"] is True
    assert res.value == pytest.approx(0.01 / 1.0, rel=1e-9)       # 0.1^2 / (0 + eps * 1^2)


# ---------------------------------------------------------------- known noise
@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("sigma", (0.01, 0.03))
def test_gaussian_noise_psnr(dtype, sigma):
    rng = np.random.default_rng(7)
    r = np.full((SIZE, SIZE, 3), 0.5, dtype)
    t = (r + rng.normal(0.0, sigma, r.shape)).astype(dtype)   # 0.5 +- 0.15 at 5 sigma: no clipping
    # MSE of 12288 samples has relative std sqrt(2/N) = 1.3 % -> 0.06 dB
    assert M.psnr(r, t).value == pytest.approx(20 * math.log10(1 / sigma), abs=0.25)


def test_more_noise_is_worse_for_every_metric():
    rng = np.random.default_rng(3)
    r = _rand((SIZE, SIZE, 3), np.float32, 0.2, 0.7)
    lo = np.clip(r + rng.normal(0, 0.01, r.shape), 0, 1).astype(np.float32)
    hi = np.clip(r + rng.normal(0, 0.05, r.shape), 0, 1).astype(np.float32)
    assert M.psnr(r, lo).value > M.psnr(r, hi).value + 10
    assert M.ssim(r, lo).value > M.ssim(r, hi).value
    assert M.relmse(r, lo).value < M.relmse(r, hi).value
    assert M.mare(r, lo).value < M.mare(r, hi).value
    assert 0 < M.flip(r, lo).value < M.flip(r, hi).value <= 1
    assert 0 < M.ciede2000(r, lo).value < M.ciede2000(r, hi).value


# ---------------------------------------------------------------- FLIP specifics
def test_flip_reports_parameters_and_ignores_memory_layout():
    rng = np.random.default_rng(1)
    r = rng.uniform(0, 1, (SIZE, SIZE, 3)).astype(np.float32)
    t = np.clip(r + rng.normal(0, 0.05, r.shape), 0, 1).astype(np.float32)
    res = M.flip(r, t)
    assert res.params["ppd"] == pytest.approx(67.02, abs=0.01)
    assert res.params["dynamic_range"] == "LDR"
    assert res.value == pytest.approx(float(res.map.mean()), rel=1e-5)
    # memory layout and dtype do not change the score
    assert M.flip(np.asfortranarray(r), np.asfortranarray(t)).value == pytest.approx(res.value, rel=1e-6)
    assert M.flip(r.astype(np.float64), t.astype(np.float64)).value == pytest.approx(res.value, rel=1e-6)
    assert M.flip(r, t, ppd=30.0).params["ppd"] == pytest.approx(30.0)


def test_flip_hdr_runs_on_linear_values():
    rng = np.random.default_rng(2)
    r = rng.uniform(0, 4, (32, 32, 3)).astype(np.float32)
    res = M.flip(r, r * 1.5, dynamic_range="HDR")
    assert 0 < res.value < 1
    assert res.params["dynamic_range"] == "HDR"
    assert res.params["numExposures"] >= 1


# ---------------------------------------------------------------- CIEDE2000
def test_srgb_to_lab_known_values():
    px = np.array([[[1.0, 1.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]])
    lab = M.srgb_to_lab(px)
    np.testing.assert_allclose(lab[0, 0], [100.0, 0.0, 0.0], atol=0.01)
    np.testing.assert_allclose(lab[0, 1], [53.24, 80.09, 67.20], atol=0.05)
    np.testing.assert_allclose(lab[0, 2], [0.0, 0.0, 0.0], atol=0.01)


def test_de2000_black_vs_white_is_100():
    white = np.ones((8, 8, 3))
    black = np.zeros((8, 8, 3))
    res = M.ciede2000(white, black)
    # lightness only, mean L' = 50 so S_L = 1: dE00 = |dL| = 100
    assert res.value == pytest.approx(100.0, abs=0.01)
    assert res.stats["p95"] == pytest.approx(100.0, abs=0.01)
    half = white.copy()
    half[:, 4:] = 0.0
    r2 = M.ciede2000(white, half)
    assert r2.value == pytest.approx(50.0, abs=0.01)
    assert r2.stats["p95"] == pytest.approx(100.0, abs=0.01)
    assert r2.map.shape == (8, 8)


# ---------------------------------------------------------------- validation
BAD_LDR_CALLS = [M.psnr, M.ssim, M.flip, M.ciede2000]
ALL = [M.psnr, M.ssim, M.relmse, M.mare, M.flip, M.ciede2000]


@pytest.mark.parametrize("fn", ALL, ids=lambda f: f.__name__)
def test_nan_is_reported_with_image_and_pixel_count(fn):
    r = _rand((SIZE, SIZE, 3), np.float32)
    t = r.copy()
    t[3, 4, 1] = np.nan
    t[10, 10, :] = np.inf
    with pytest.raises(ValueError, match=r"test image has 2 pixel\(s\) with non-finite values \(1 NaN, 3 Inf"):
        fn(r, t)
    with pytest.raises(ValueError, match="reference image has 2 pixel"):
        fn(t, r)


@pytest.mark.parametrize("fn", ALL, ids=lambda f: f.__name__)
def test_shape_mismatch(fn):
    with pytest.raises(ValueError, match=r"differ in shape: \(64, 64, 3\) vs \(32, 64, 3\).*--size"):
        fn(_rand((64, 64, 3), np.float32), _rand((32, 64, 3), np.float32))


@pytest.mark.parametrize("fn", ALL, ids=lambda f: f.__name__)
def test_integer_dtype_is_rejected_with_fix(fn):
    r = (np.ones((SIZE, SIZE, 3)) * 100).astype(np.uint8)
    with pytest.raises(ValueError, match=r"reference image has dtype uint8.*astype\(np.float32\) / 255"):
        fn(r, r)


@pytest.mark.parametrize("fn", BAD_LDR_CALLS, ids=lambda f: f.__name__)
def test_ldr_metrics_reject_linear_hdr(fn):
    r = _rand((SIZE, SIZE, 3), np.float32)
    t = r * 3.0
    with pytest.raises(ValueError, match="test image is not display-referred.*tonemap"):
        fn(r, t)


@pytest.mark.parametrize("fn", [M.relmse, M.mare], ids=lambda f: f.__name__)
def test_negative_radiance(fn):
    r = _rand((SIZE, SIZE, 3), np.float64)
    t = r.copy()
    t[0, 0, 0] = -0.5
    with pytest.raises(ValueError, match=r"test image has 1 negative radiance value"):
        fn(r, t)
    # rounding noise of total - direct (far inside the tolerance) is clamped, not an error
    r2 = r.copy()
    r2[0, 0, 0] = -1e-6
    assert fn(r2, r2.clip(0)).value == 0.0


def test_four_channels_and_ssim_minimum_size():
    a = _rand((SIZE, SIZE, 4), np.float32)
    with pytest.raises(ValueError, match=r"4 channel\(s\).*image\[\.\.\., :3\]"):
        M.psnr(a, a)
    with pytest.raises(ValueError, match="at least 11x11"):
        M.ssim(_rand((5, 40, 3), np.float32), _rand((5, 40, 3), np.float32))


@pytest.fixture
def flip_never_called(monkeypatch):
    import flip_evaluator

    def boom(*args, **kwargs):
        raise AssertionError("flip_evaluator.evaluate was reached with invalid input")

    monkeypatch.setattr(flip_evaluator, "evaluate", boom)


@pytest.mark.parametrize("case", ["nan", "shape", "grey", "range", "hdr_negative", "ppd", "ppd_nan",
                                  "tonemapper", "tonemapper_ldr", "dynamic_range", "int"])
def test_flip_invalid_input_never_reaches_flip_evaluator(case, flip_never_called):
    r = _rand((SIZE, SIZE, 3), np.float32)
    t = r.copy()
    kwargs = {}
    if case == "nan":
        t[1, 1, 1] = np.nan
    elif case == "shape":
        t = t[:32]
    elif case == "grey":
        r, t = r[..., 0], t[..., 0]
    elif case == "range":
        t = t + 2.0
    elif case == "hdr_negative":
        t = t - 1.0
        kwargs["dynamic_range"] = "HDR"
    elif case == "ppd":
        kwargs["ppd"] = -1.0            # flip_evaluator would sys.exit(1)
    elif case == "ppd_nan":
        kwargs["ppd"] = float("nan")
    elif case == "tonemapper":
        kwargs.update(dynamic_range="HDR", tonemapper="filmic")   # flip_evaluator would sys.exit(1)
    elif case == "tonemapper_ldr":
        kwargs["tonemapper"] = "aces"
    elif case == "dynamic_range":
        kwargs["dynamic_range"] = "XDR"  # flip_evaluator would sys.exit(1)
    elif case == "int":
        r, t = (r * 255).astype(np.uint8), (t * 255).astype(np.uint8)
    with pytest.raises(ValueError):
        M.flip(r, t, **kwargs)


def test_grey_flip_error_names_the_fix():
    g = _rand((SIZE, SIZE), np.float32)
    with pytest.raises(ValueError, match=r"needs 3.*np.repeat"):
        M.flip(g, g)


# ---------------------------------------------------------------- noise floor
def test_noise_floor_matches_score_of_a_perfect_technique():
    """metric((A+B)/2, A) estimates metric(R, G): the score of the noise-free image."""
    rng = np.random.default_rng(11)
    h, w = 96, 96
    yy, xx = np.mgrid[0:h, 0:w]
    g = np.stack([0.2 + 0.3 * xx / w, 0.3 + 0.2 * yy / h, np.full((h, w), 0.25)], axis=-1)
    sigma_half = 0.04                     # each half: N/2 spp -> twice the variance of R
    a = g + rng.normal(0, sigma_half, g.shape)
    b = g + rng.normal(0, sigma_half, g.shape)
    r = (a + b) / 2
    fr, ft = M.noise_floor_pair(a, b)
    np.testing.assert_allclose(fr, r)
    np.testing.assert_array_equal(ft, a)
    floor = M.noise_floor(M.psnr, a, b).value
    truth = M.psnr(r, g).value
    halves = M.psnr(a, b).value
    assert floor == pytest.approx(truth, abs=0.2)
    assert floor == pytest.approx(halves + 10 * math.log10(4), abs=1e-6)   # MSE(R, A) = MSE(A, B) / 4
    assert M.noise_floor(M.mare, a, b).value == pytest.approx(M.mare(r, g).value, rel=0.05)
    # relMSE's r^2 + eps denominator correlates with the noise: the floor is low by ~6 s^2
    # (s: relative noise of R; here s = 0.028 / 0.3 -> ~5 %)
    ratio = M.noise_floor(M.relmse, a, b).value / M.relmse(r, g).value
    assert 0.90 < ratio < 1.0
    a2 = g + rng.normal(0, sigma_half / 4, g.shape)      # s / 4 -> bias / 16: now within 2 %
    b2 = g + rng.normal(0, sigma_half / 4, g.shape)
    r2 = (a2 + b2) / 2
    assert M.noise_floor(M.relmse, a2, b2).value == pytest.approx(M.relmse(r2, g).value, rel=0.02)
    assert M.noise_floor(M.psnr, a, b).params["noise_floor"] == "metric(w_a A + w_b B, A)"


def test_noise_floor_with_unequal_halves_and_errors():
    a = np.full((8, 8, 3), 0.2)
    b = np.full((8, 8, 3), 0.5)
    ref, test = M.noise_floor_pair(a, b, weights=(0.75, 0.25))
    np.testing.assert_allclose(ref, 0.275)
    with pytest.raises(ValueError, match="summing to 1"):
        M.noise_floor_pair(a, b, weights=(0.5, 0.6))
    with pytest.raises(ValueError, match="halves differ in shape"):
        M.noise_floor_pair(a, b[:4])


# ---------------------------------------------------------------- SSIM convention
def test_ssim_default_is_wang_gaussian_and_map_mean_equals_score():
    from harness.maps import ssim_map

    rng = np.random.default_rng(8)
    r = _rand((40, 52, 3), np.float64)
    t = np.clip(r + rng.normal(0, 0.05, r.shape), 0, 1)
    g = M.ssim(r, t)
    assert g.params["gaussian_weights"] is True and g.params["sigma"] == 1.5
    assert g.params["use_sample_covariance"] is False and g.params["win_size"] == 11
    assert g.params["crop"] == 5
    u = M.ssim(r, t, window="uniform")
    assert u.params["win_size"] == 7 and u.params["crop"] == 3
    assert abs(g.value - u.value) > 1e-4                      # the conventions really differ
    for res in (g, u):
        assert ssim_map(res.map, crop=res.params["crop"]).summary["mean"] == pytest.approx(res.value, abs=1e-12)
    # the uncropped mean is what the job page used to show: not the score
    assert abs(float(g.map.mean()) - g.value) > 1e-5
    with pytest.raises(ValueError, match="window must be one of"):
        M.ssim(r, t, window="box")


def test_ssim_gaussian_matches_an_independent_formula():
    """Wang et al. 2004 eq. 13 with an 11x11 Gaussian (sigma 1.5) written out with scipy."""
    from scipy import ndimage

    rng = np.random.default_rng(9)
    r = rng.uniform(0, 1, (32, 32))
    t = np.clip(r + rng.normal(0, 0.1, r.shape), 0, 1)
    f = lambda x: ndimage.gaussian_filter(x, 1.5, truncate=3.5)  # noqa: E731
    mx, my = f(r), f(t)
    vx, vy, cxy = f(r * r) - mx * mx, f(t * t) - my * my, f(r * t) - mx * my
    c1, c2 = 0.01 ** 2, 0.03 ** 2
    s = (2 * mx * my + c1) * (2 * cxy + c2) / ((mx * mx + my * my + c1) * (vx + vy + c2))
    assert M.ssim(r, t).value == pytest.approx(float(s[5:-5, 5:-5].mean()), abs=1e-6)


# ---------------------------------------------------------------- intervals
def test_tile_bootstrap_interval_covers_the_mean_and_is_reproducible():
    rng = np.random.default_rng(4)
    m = rng.exponential(1.0, (64, 96))
    iv = M.tile_bootstrap({"e": m}, {"mean": ("e", "mean"), "p": ("e", "psnr"), "q": ("e", "p95")}, seed=3)
    lo, hi = iv["mean"]
    assert lo < m.mean() < hi
    # iid pixels: the standard error of the mean is 1/sqrt(N); a 95 % interval is ~4 of them wide
    se = 1.0 / math.sqrt(m.size)
    assert 2.5 * se < hi - lo < 6 * se
    assert iv["p"][0] < 10 * math.log10(1 / m.mean()) < iv["p"][1]
    assert iv["q"][0] < np.percentile(m, 95) < iv["q"][1]
    assert M.tile_bootstrap({"e": m}, {"mean": ("e", "mean")}, seed=3)["mean"] == iv["mean"]
    assert M.tile_bootstrap({"e": m}, {"mean": ("e", "mean")}, seed=4)["mean"] != iv["mean"]


def test_tile_bootstrap_is_wider_for_spatially_correlated_errors():
    """A blocky error (constant over 16 px tiles) has 256x fewer independent values than pixels:
    the tile bootstrap must see it (a pixel bootstrap would report a 16x narrower interval)."""
    rng = np.random.default_rng(6)
    blocks = rng.exponential(1.0, (4, 6))
    m = np.kron(blocks, np.ones((16, 16)))
    lo, hi = M.tile_bootstrap({"e": m}, {"mean": ("e", "mean")})["mean"]
    se = blocks.std() / math.sqrt(blocks.size)
    assert 2.5 * se < hi - lo < 6 * se


def test_hdr_flip_exposure_range_from_lit_pixels_when_the_median_is_black():
    """Occluder case: most pixels black -> FLIP's own median rule runs to absurd exposures."""
    import flip_evaluator

    rng = np.random.default_rng(12)
    r = np.zeros((48, 48, 3), np.float32)
    r[:16] = rng.uniform(0.2, 0.6, (16, 48, 3))          # a third of the image is lit
    r[2:6, 2:6] = 4.0                                     # a bright spot
    t = (r * 1.1).astype(np.float32)
    _, _, own = flip_evaluator.evaluate(r, t, "HDR", applyMagma=False, computeMeanError=True, parameters={})
    start, stop, n = M.flip_exposure_range(r)
    xmax = 2.0 ** own["startExposure"] * 4.0               # FLIP: start = log2(x_max / Y_max), Y_max = 4
    assert start == pytest.approx(own["startExposure"], abs=1e-5)
    lum = 0.2126 * r[..., 0] + 0.7152 * r[..., 1] + 0.0722 * r[..., 2]
    assert stop == pytest.approx(math.log2(xmax / np.median(lum[lum > 0])), abs=1e-5)
    assert n == max(2, math.ceil(stop - start)) and n < own["numExposures"]
    res = M.flip(r, t, dynamic_range="HDR")
    assert res.params["startExposure"] == pytest.approx(start, abs=1e-5)
    assert res.params["numExposures"] == n
    assert "lit pixels" in res.params["exposure_range"]
    given = M.flip(r, t, dynamic_range="HDR", start_exposure=-1.0, stop_exposure=1.0)
    assert given.params["startExposure"] == -1.0 and given.params["numExposures"] == 2
    assert given.params["exposure_range"] == "given"
    with pytest.raises(ValueError, match="below start_exposure"):
        M.flip(r, t, dynamic_range="HDR", start_exposure=2.0, stop_exposure=1.0)
    with pytest.raises(ValueError, match="HDR' only"):
        M.flip(np.clip(r, 0, 1), np.clip(t, 0, 1), start_exposure=0.0)
