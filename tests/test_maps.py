"""Artifact maps: signed error, colormaps, leak map, stripe detector."""
from __future__ import annotations

import numpy as np
import pytest

from harness import maps as MP

H = W = 64
DTYPES = (np.float32, np.float64)


def _grid(h=H, w=W):
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    return yy, xx


def _as(img2d, dtype, channels):
    """(H, W) grey -> (H, W) or (H, W, 3) of the given dtype."""
    a = img2d if channels == 1 else np.repeat(img2d[..., None], 3, axis=-1)
    return a.astype(dtype)


# ---------------------------------------------------------------- colormaps and signed error
def test_apply_colormap_ends_nan_and_errors():
    v = np.array([[-1.0, 0.0, 1.0, np.nan]])
    rgb = MP.apply_colormap(v, cmap="RdBu_r", vmin=-1.0, vmax=1.0)
    assert rgb.dtype == np.uint8 and rgb.shape == (1, 4, 3)
    assert rgb[0, 0, 2] > rgb[0, 0, 0]            # low end blue
    assert rgb[0, 2, 0] > rgb[0, 2, 2]            # high end red
    assert rgb[0, 1].min() > 230                  # centre near white
    assert rgb[0, 3].tolist() == [0, 0, 0]        # NaN drawn black
    with pytest.raises(ValueError, match="unknown colormap 'nope'"):
        MP.apply_colormap(v, cmap="nope", vmin=0, vmax=1)
    with pytest.raises(ValueError, match="must be greater"):
        MP.apply_colormap(v, cmap="magma", vmin=1, vmax=1)


def test_luminance_weights():
    px = np.array([[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]]])
    np.testing.assert_allclose(MP.luminance(px)[0], [0.2126, 0.7152, 0.0722, 1.0])


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("channels", (1, 3))
def test_signed_error_constant_offset(dtype, channels):
    rng = np.random.default_rng(0)
    r = _as(rng.uniform(0.1, 0.5, (H, W)), dtype, channels)
    t = (r + 0.1).astype(dtype)
    t[:, :32] = r[:, :32] - 0.1
    m = MP.signed_error_map(r, t, exposure=2.0)
    assert m.values.shape == (H, W)
    np.testing.assert_allclose(np.abs(m.values), 0.2, rtol=1e-5)
    assert m.summary["bias"] == pytest.approx(0.0, abs=1e-6)
    assert m.summary["mean_abs"] == pytest.approx(0.2, rel=1e-5)
    assert m.summary["frac_brighter"] == pytest.approx(0.5)
    assert m.legend["vmin"] == -m.legend["vmax"] == pytest.approx(-0.2, rel=1e-5)
    assert (m.rgb[:, 40, 0] > m.rgb[:, 40, 2]).all()     # brighter half red
    assert (m.rgb[:, 10, 2] > m.rgb[:, 10, 0]).all()     # darker half blue
    assert "red" in m.description and "blue" in m.description


def test_signed_error_relative_bias():
    r = np.full((16, 16, 3), 0.5)
    m = MP.signed_error_map(r, r * 1.25)
    assert m.summary["bias_rel"] == pytest.approx(0.25)


def test_metric_maps_ranges():
    v = np.linspace(0, 1, 64).reshape(8, 8)
    f = MP.flip_map(v)
    assert f.legend == {"cmap": "magma", "vmin": 0.0, "vmax": 1.0, "label": "FLIP error"}
    assert f.rgb[0, 0].tolist() == MP.apply_colormap(np.zeros((1, 1)), cmap="magma", vmin=0, vmax=1)[0, 0].tolist()
    d = MP.de2000_map(v * 20)
    assert d.summary["frac_above_jnd"] == pytest.approx(float((v * 20 > 1).mean()))
    s = MP.ssim_map(v * 2 - 1)
    assert s.summary["frac_below_0.5"] == pytest.approx(float(((v * 2 - 1) < 0.5).mean()))


# ---------------------------------------------------------------- leak map
def _leak_scene(dtype, channels):
    rng = np.random.default_rng(5)
    ref = 0.5 + 0.05 * rng.standard_normal((H, W))
    ref[20:36, 20:36] = 0.0                      # a 16x16 region without indirect light
    return _as(np.clip(ref, 0, None), dtype, channels)


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("channels", (1, 3))
def test_leak_map_finds_light_where_reference_is_black(dtype, channels):
    ref = _leak_scene(dtype, channels)
    test = ref.copy()
    test[20:36, 20:28] = 0.2                     # left half of the black patch receives light
    m = MP.leak_map(ref, test)
    # the 3x3 blur makes the patch's 1-pixel rim "lit": dark = the 14x14 interior, 7 of its 14 columns leak
    assert m.summary["dark_fraction"] == pytest.approx(14 * 14 / (H * W))
    assert m.summary["leak_fraction"] == pytest.approx(0.5)
    assert m.summary["leak_mean"] == pytest.approx(0.2, rel=1e-5)           # brightness of the leak
    assert m.summary["leak_mean_dark"] == pytest.approx(0.1, rel=1e-5)      # 0.2 on half the dark pixels
    y = MP.luminance(ref)
    lit = np.ones((H, W), bool)
    lit[21:35, 21:35] = False
    assert m.summary["leak_mean_relative"] == pytest.approx(0.2 / float(y[lit].mean()), rel=1e-5)
    assert m.values[25, 24] == pytest.approx(0.2, rel=1e-5) and m.values[25, 32] == 0.0
    assert m.rgb[25, 24].max() > 100                 # leaking: bright colour
    assert m.rgb[25, 32].tolist() == [48, 48, 48]    # dark and not leaking: grey
    assert m.rgb[5, 5].tolist() == [0, 0, 0]         # lit in the reference: black
    assert "leak" in m.description


def test_leak_map_no_leak_for_equal_or_noisy_lit_images():
    ref = _leak_scene(np.float32, 3)
    assert MP.leak_map(ref, ref.copy()).summary["leak_fraction"] == 0.0
    rng = np.random.default_rng(9)
    noisy = ref * (1 + 0.3 * rng.standard_normal(ref.shape))        # errors only where the reference is lit
    s = MP.leak_map(ref, np.clip(noisy, 0, None)).summary
    assert s["leak_fraction"] == 0.0 and s["leak_mean"] == 0.0


def test_leak_map_weak_light_below_threshold_is_not_a_leak():
    ref = _leak_scene(np.float64, 1)
    test = ref.copy()
    mean = ref.mean()
    test[20:36, 20:36] = 0.05 * mean              # below LEAK_LIT_RELATIVE = 0.1 of the mean
    assert MP.leak_map(ref, test).summary["leak_fraction"] == 0.0
    test[20:36, 20:36] = 0.15 * mean
    assert MP.leak_map(ref, test).summary["leak_fraction"] == 1.0


def test_leak_map_reference_without_dark_pixels_and_bad_thresholds():
    ref = np.full((16, 16, 3), 0.4)
    s = MP.leak_map(ref, ref * 2).summary
    assert np.isnan(s["leak_fraction"]) and s["dark_fraction"] == 0.0
    with pytest.raises(ValueError, match="dark_relative < lit_relative"):
        MP.leak_map(ref, ref, dark_relative=0.2, lit_relative=0.1)


# ---------------------------------------------------------------- stripes
BASE = 0.5


def _stripe_cases():
    yy, xx = _grid()
    rng = np.random.default_rng(21)
    noise = rng.normal(0, 0.01, (H, W))
    return {
        "rows_period8": BASE + 0.05 * np.sin(2 * np.pi * yy / 8) + noise,
        "cols_square_period11": BASE + 0.03 * np.sign(np.sin(2 * np.pi * xx / 11)) + 2 * noise,
        "diagonal_period10": BASE + 0.05 * np.sin(2 * np.pi * (xx + yy) / 10) + noise,
        "rows_on_gradient": BASE - 0.2 + 0.4 * xx / W + 0.03 * np.sin(2 * np.pi * yy / 12) + noise,
        "white_noise": BASE + 5 * noise,
        "gradient": BASE + 0.3 * xx / W,
        "gradient_plus_noise": BASE + 0.15 * (xx + yy) / W + noise,
        "quadratic": BASE + 0.3 * ((xx / W - 0.3) ** 2 + (yy / H - 0.6) ** 2),
        "blob": BASE + 0.2 * np.exp(-((xx - 20) ** 2 + (yy - 40) ** 2) / 50),
        "edge": BASE + 0.2 * (xx > yy),
    }


STRIPED = {"rows_period8": (0.8, 8.0), "cols_square_period11": (0.4, 11.0), "diagonal_period10": (0.8, 10.0),
           "rows_on_gradient": (0.7, 12.0)}
SMOOTH = ("white_noise", "gradient", "gradient_plus_noise", "quadratic", "blob", "edge")


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("channels", (1, 3))
@pytest.mark.parametrize("case", list(STRIPED))
def test_stripe_score_finds_periodic_error(case, dtype, channels):
    ref = _as(np.full((H, W), BASE), dtype, channels)
    test = _as(_stripe_cases()[case], dtype, channels)
    s = MP.stripe_map(ref, test).summary
    lo, period = STRIPED[case]
    assert s["stripe_score"] > lo
    assert s["period_px"] == pytest.approx(period, rel=0.1)


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("channels", (1, 3))
@pytest.mark.parametrize("case", SMOOTH)
def test_stripe_score_ignores_noise_and_smooth_error(case, dtype, channels):
    ref = _as(np.full((H, W), BASE), dtype, channels)
    test = _as(_stripe_cases()[case], dtype, channels)
    s = MP.stripe_map(ref, test).summary
    assert s["stripe_score"] < 0.05


def test_stripe_axis_and_map_localise_the_stripes():
    yy, xx = _grid(90, 160)
    rng = np.random.default_rng(4)
    ref = np.full((90, 160), BASE)
    test = BASE + 0.05 * np.sin(2 * np.pi * yy / 6) * (xx < 50) + rng.normal(0, 0.01, (90, 160))
    m = MP.stripe_map(ref, test)
    assert m.summary["score_rows"] > 0.5 and m.summary["score_cols"] < 0.05
    assert m.summary["period_px"] == pytest.approx(6.0, rel=0.05)
    left = m.values[:, 5:40].mean()
    right = m.values[:, 80:].mean()
    assert left > 5 * right
    assert m.summary["amplitude"] > 0.01
    assert m.rgb.shape == (90, 160, 3)


def test_stripe_score_is_zero_for_equal_images_and_needs_8_pixels():
    a = np.full((32, 32, 3), 0.3)
    s = MP.stripe_map(a, a).summary
    assert s["stripe_score"] == 0.0 and s["amplitude"] == 0.0
    with pytest.raises(ValueError, match="at least 8x8"):
        MP.stripe_map(np.zeros((4, 32)), np.zeros((4, 32)))
