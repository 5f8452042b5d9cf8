"""A user's scene through the CLI: `lrsm parity` states its bar and exits 1 below it; `reference`, `parity`
and `run` share one reference cache (a reference rendered by one is a cache hit for the others)."""
from __future__ import annotations

import numpy as np
import pytest

from gltf_factory import write_room
from harness.cli import main
from harness.parity import DEFAULT_BARS, compare_direct, parse_bar
from scenes import load_scene

SIZE = "96x72"


@pytest.fixture(scope="module")
def room(tmp_path_factory):
    return write_room(tmp_path_factory.mktemp("user") / "room.glb")


def test_mean_rel_diff_measures_a_known_brightness_error(room):
    scene = load_scene(str(room), size=(32, 24))
    rng = np.random.default_rng(0)
    ref = rng.uniform(0.1, 0.5, (24, 32, 3)).astype(np.float32)
    mask = np.zeros((24, 32), bool)
    same = compare_direct(scene, ref, ref, mask)
    assert same.mean_rel_diff == 0.0 and same.passed
    brighter = ref.copy()
    brighter[..., 1] *= 1.05  # green 5 % too bright: above the default 3 % bar
    r = compare_direct(scene, brighter, ref, mask)
    assert r.mean_rel_diff == pytest.approx(0.05, rel=1e-4)
    assert set(r.bars) == set(DEFAULT_BARS) and not r.bars["mean_rel_diff"]["pass"] and not r.passed
    assert r.bars["ssim"]["pass"]  # a 5 % gain keeps the structure


def test_parse_bar():
    assert parse_bar("ssim>=0.97") == ("ssim", (">=", 0.97))
    assert parse_bar(" mean_rel_diff <= 0.02 ") == ("mean_rel_diff", ("<=", 0.02))
    for bad in ("ssim>0.9", "flip<=0.1", "ssim>=nan", "ssim>=x"):
        with pytest.raises(ValueError):
            parse_bar(bad)


def test_parity_on_a_user_scene_states_its_bar_and_fails_below_it(room, reference_cache, capsys):
    args = ["parity", "--scene", str(room), "--size", SIZE, "--spp", "16"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "bar = the default bar for scenes without their own: ssim >= 0.95, mean_rel_diff <= 0.03" in out
    assert "PASS" in out and "FAIL" not in out
    assert main(args + ["--bar", "ssim>=0.99999"]) == 1  # the cached reference, a bar it cannot meet
    out = capsys.readouterr().out
    assert "bar = --bar: ssim >= 0.99999" in out and "FAIL" in out
    assert main(args + ["--bar", "ssim=1"]) == 2


def test_reference_parity_and_run_share_one_cache(reference_cache, tmp_path, capsys):
    assert main(["reference", "--scene", "cornell", "--size", "32x32", "--spp", "16", "--seed", "3",
                 "--out", str(tmp_path / "ref")]) == 0
    err = capsys.readouterr().err
    assert "rendered in" in err
    entries = sorted(p.name for p in reference_cache.iterdir())
    cfg = tmp_path / "run.toml"
    cfg.write_text('name = "shared"\nsize = [32, 32]\n[reference]\nspp = 16\nseed = 3\n[equal_quality]\n'
                   'max_spp = 4\n[comparison]\nflip = false\n[[scenes]]\nname = "cornell"\n[renderers.direct]\n')
    assert main(["run", str(cfg), "--out", str(tmp_path / "reports"), "--no-progress"]) == 0
    err = capsys.readouterr().err
    assert "reference 'cornell' from cache" in err
    assert not (tmp_path / "reports" / ".cache").exists()
    # the run added its equal-quality curve, but no second copy of the reference
    after = sorted(p.name for p in reference_cache.iterdir())
    assert set(entries) <= set(after)
