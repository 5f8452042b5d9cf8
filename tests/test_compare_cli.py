"""`lrsm compare`: metrics, intervals and floors of two image files, and one-line errors (exit 2)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from harness.cli import main
from harness.imageio import write_exr, write_png
from harness.tonemap import tonemap


def _scene(h=48, w=64, seed=0):
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w]
    g = np.stack([0.2 + 0.3 * xx / w, 0.1 + 0.4 * yy / h, 0.3 + 0.1 * np.sin(xx / 4.0)], -1)
    a = g * rng.gamma(128.0, 1 / 128.0, g.shape)     # two independent "half" renders, 128 spp each
    b = g * rng.gamma(128.0, 1 / 128.0, g.shape)
    return g.astype(np.float32), a.astype(np.float32), b.astype(np.float32)


@pytest.fixture
def ref_dir(tmp_path):
    g, a, b = _scene()
    d = tmp_path / "ref"
    d.mkdir()
    write_exr(d / "total.exr", (a + b) / 2)
    write_exr(d / "half0.total.exr", a)
    write_exr(d / "half1.total.exr", b)
    (d / "provenance.json").write_text(json.dumps({"spp_halves": [128, 128], "preview_exposure": 1.0}))
    write_exr(tmp_path / "truth.exr", g)
    return d


def test_compare_json_keys_are_results_columns_and_floors_come_from_halves(ref_dir, capsys):
    from harness.comparison import METRIC_NAMES

    assert main(["compare", str(ref_dir), str(ref_dir.parent / "truth.exr"), "--json", "--no-flip"]) == 0
    out = json.loads(capsys.readouterr().out)
    for m in METRIC_NAMES:
        assert f"total.{m}" in out and f"noise.total.{m}" in out
    for m in ("ssim", "relmse", "psnr", "mare"):
        assert out[f"total.{m}.lo"] <= out[f"total.{m}"] <= out[f"total.{m}.hi"]
    assert out["noise.total.psnr"] is not None and out["noise.total.ssim"] is not None
    # the truth is a perfect technique: it scores near the reference's PSNR floor
    assert out["total.psnr"] == pytest.approx(out["noise.total.psnr"], abs=0.5)


def test_compare_same_image_scores_ideal_and_text_table(ref_dir, tmp_path, capsys):
    assert main(["compare", str(ref_dir / "total.exr"), str(ref_dir / "total.exr"), "--no-flip",
                 "--maps", str(tmp_path / "maps")]) == 0
    text = capsys.readouterr().out
    assert "no noise floor" in text and "relmse" in text
    assert (tmp_path / "maps" / "total.ssim.png").is_file()


def test_compare_warns_when_the_reference_is_black(ref_dir, tmp_path, capsys):
    """A black reference (a wrong file, or a scene whose indirect light is exactly 0) has no scale for the
    relative metrics: relMSE and MARE silently became absolute errors with small, good-looking values."""
    black = tmp_path / "black.exr"
    write_exr(black, np.zeros_like(_scene()[0]))
    assert main(["compare", str(black), str(ref_dir / "total.exr"), "--no-flip", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["warnings"]) == 1 and "reference's 'total' image is black" in out["warnings"][0]
    assert main(["compare", str(black), str(ref_dir / "total.exr"), "--no-flip"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("lrsm compare: warning: the reference's 'total' image is black")
    assert main(["compare", str(ref_dir / "total.exr"), str(black), "--no-flip", "--json"]) == 0  # a black test is fine
    assert "warnings" not in json.loads(capsys.readouterr().out)


def test_compare_png_test_is_decoded_with_srgb(ref_dir, tmp_path, capsys):
    g = _scene()[0]
    write_png(tmp_path / "t.png", tonemap(g, 1.0))
    assert main(["compare", str(ref_dir.parent / "truth.exr"), str(tmp_path / "t.png"), "--json", "--no-flip"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["total.psnr"] > 45                # only 8-bit quantisation separates them


@pytest.mark.parametrize("case", ["size", "channels", "nan", "negative", "missing", "png_reference", "exposure"])
def test_compare_bad_input_is_one_line_exit_2(case, ref_dir, tmp_path, capsys):
    good = ref_dir.parent / "truth.exr"
    bad = tmp_path / "bad.exr"
    g = _scene()[0]
    args = [str(good), str(bad)]
    if case == "size":
        write_exr(bad, g[:40])
        want = "bad.exr: test image is 64x40 pixels"
    elif case == "channels":
        import mitsuba as mi

        mi.Bitmap(np.ascontiguousarray(g[..., :2])).write(str(bad))
        want = "bad.exr: 2 channel(s), RGB expected"
    elif case == "nan":
        x = g.copy()
        x[3, 5, 1] = np.nan
        write_exr(bad, x)
        want = "bad.exr: 1 NaN/Inf value(s), first at pixel (row, col) (3, 5)"
    elif case == "negative":
        x = g.copy()
        x[0, 0, 0] = -0.5
        write_exr(bad, x)
        want = "bad.exr: 1 negative radiance value(s)"
    elif case == "missing":
        want = "bad.exr: test image not found"
    elif case == "png_reference":
        write_png(tmp_path / "r.png", tonemap(g, 1.0))
        args = [str(tmp_path / "r.png"), str(good)]
        want = "r.png: an 8-bit PNG is display-referred"
    else:
        args = [str(good), str(good), "--exposure", "0"]
        want = "--exposure must be a positive number"
    assert main(["compare", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert want in err and "fix:" in err
    assert len(err.splitlines()) == 1


def test_compare_hdr_flip_with_given_exposures(ref_dir, capsys):
    truth = str(ref_dir.parent / "truth.exr")
    assert main(["compare", str(ref_dir / "total.exr"), truth, "--json", "--no-flip", "--hdr-flip", "-1", "2"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert 0 < out["total.flip_hdr"] < 1
    assert main(["compare", str(ref_dir / "total.exr"), truth, "--hdr-flip", "1"]) == 2
    assert "START STOP" in capsys.readouterr().err


def test_compare_floor_reference_gives_relmse_and_mare_floors(ref_dir, tmp_path, capsys):
    g = _scene(seed=0)[0]
    rng = np.random.default_rng(9)
    hi = tmp_path / "hi"
    hi.mkdir()
    ha = (g * rng.gamma(2048.0, 1 / 2048.0, g.shape)).astype(np.float32)    # 16x the samples of a half
    hb = (g * rng.gamma(2048.0, 1 / 2048.0, g.shape)).astype(np.float32)
    write_exr(hi / "total.exr", (ha + hb) / 2)
    write_exr(hi / "half0.total.exr", ha)
    write_exr(hi / "half1.total.exr", hb)
    truth = str(ref_dir.parent / "truth.exr")
    assert main(["compare", str(ref_dir), truth, "--json", "--no-flip"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert plain["noise.total.relmse"] is None                # no estimator from the halves alone
    assert main(["compare", str(ref_dir), truth, "--json", "--no-flip", "--floor-reference", str(hi)]) == 0
    out = json.loads(capsys.readouterr().out)
    # the truth is the perfect technique: its score is the floor (within the validated 5 %)
    assert out["noise.total.relmse"] == pytest.approx(out["total.relmse"], rel=0.05)
    assert out["noise.total.mare"] == pytest.approx(out["total.mare"], rel=0.05)
    assert main(["compare", str(ref_dir), truth, "--floor-reference", str(ref_dir.parent / "truth.exr")]) == 2
