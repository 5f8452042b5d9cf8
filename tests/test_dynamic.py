"""Dynamic scenes (issue 9): moving lights and objects, per-frame GL resources, sequences in ``lrsm run``.

All images are 64x64 with a 64-spp Mitsuba reference (cached per frame under a temporary folder).
The bounds below were measured first with ``harness.temporal.pair_metrics`` on these sizes and
reference seeds 1, 2 and 3 (renderer defaults, llvmpipe); each test's docstring gives the figures.
"""
import math

import numpy as np
import pytest

from harness.references import get_reference
from harness.temporal import pair_metrics
from renderers.registry import create_renderer
from scenes import load_scene

SIZE = (64, 64)
SPP = 64
SEED = 1

#: Spot sweep 0 -> 7: corr(dT, dR) of the LRSM indirect measured 0.795 / 0.776 / 0.788 (seeds 1/2/3).
#: A technique whose indirect did not follow the light would score ~0 (see tests/test_temporal.py:
#: an unrelated change gives |corr| < 0.1); the margin covers the reference's 64-spp noise.
MIN_SWEEP_CORR = 0.6
#: Box move 0 -> 7, lower red wall: relative change of the red indirect, reference -0.303 / -0.320 / -0.359,
#: LRSM -0.117 / -0.130 / -0.140 (ratio LRSM/reference 0.36 - 0.43; the LRSM under-estimates the darkening).
MAX_REF_WALL_CHANGE = -0.2
MAX_LRSM_WALL_CHANGE = -0.06
MIN_WALL_CHANGE_RATIO = 0.2
MAX_WALL_CHANGE_RATIO = 1.5
#: Box move 0 -> 7: corr of the change of the DIRECT image (shadow map update) measured 0.992 - 0.993.
MIN_DIRECT_CORR = 0.95


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("refcache")


@pytest.fixture(scope="module")
def lrsm():
    r = create_renderer("lrsm")
    yield r
    r.close()


def _frames(name, t0, t1, renderer, cache):
    s = load_scene(name, size=SIZE)
    scenes = [s.at_frame(t0), s.at_frame(t1)]
    tech = [renderer.render(x) for x in scenes]
    ref = [get_reference(x, spp=SPP, seed=SEED, cache_dir=cache)[0] for x in scenes]
    return tech, ref


def test_moving_light_indirect_follows_reference_change(lrsm, cache):
    """cornell-spot-sweep frames 0 and 7: the LRSM's indirect change correlates with the reference's.

    Measured corr(dT, dR) = 0.795 (seed 1; 0.776 / 0.788 with seeds 2 / 3), change_error 0.62;
    bound :data:`MIN_SWEEP_CORR` = 0.6.
    """
    tech, ref = _frames("cornell-spot-sweep", 0, 7, lrsm, cache)
    m = pair_metrics(tech[0].images["indirect"], tech[1].images["indirect"],
                     ref[0].images["indirect"], ref[1].images["indirect"])
    assert m["ref_change"] > 0.1  # the light really moved the indirect light
    assert m["change_corr"] > MIN_SWEEP_CORR, m
    # the light's move is visible in the layers the LRSM rebuilt
    assert tech[0].stats["lrsm_layer_bounds"] != tech[1].stats["lrsm_layer_bounds"]


def _red_wall_mask(ref):
    """Pixels of the lower half that are red-dominated in both reference totals (the red wall, not the box)."""
    def red(im):
        return im[..., 0] > 2 * np.maximum(im[..., 1], im[..., 2])

    rows = np.arange(SIZE[1])[:, None] >= SIZE[1] // 2
    return red(ref[0].images["total"]) & red(ref[1].images["total"]) & rows


def test_moving_box_changes_bleeding_like_reference(lrsm, cache):
    """cornell-box-move frames 0 and 7: the box moving next to the red wall darkens the wall's lower part.

    Region: lower half, red-dominated in both reference frames (335 px).  Relative change of the red
    indirect there: reference -0.303, LRSM -0.117 (seed 1; seeds 2/3: -0.320/-0.130, -0.359/-0.140).
    Bounds: reference < -0.2, LRSM < -0.06, LRSM/reference ratio in [0.2, 1.5].  The shadow map
    follows the box: corr of the direct image's change 0.993 (> 0.95); the layers are rebuilt
    (their depth bounds change with the geometry).
    """
    tech, ref = _frames("cornell-box-move", 0, 7, lrsm, cache)
    mask = _red_wall_mask(ref)
    assert mask.sum() > 200

    def rel_red_change(fr):
        a, b = (f.images["indirect"][mask][:, 0].mean() for f in fr)
        return float((b - a) / a)

    r, t = rel_red_change(ref), rel_red_change(tech)
    assert r < MAX_REF_WALL_CHANGE, r
    assert t < MAX_LRSM_WALL_CHANGE, t
    assert MIN_WALL_CHANGE_RATIO < t / r < MAX_WALL_CHANGE_RATIO, (t, r)
    d = pair_metrics(tech[0].images["direct"], tech[1].images["direct"],
                     ref[0].images["direct"], ref[1].images["direct"])
    assert d["change_corr"] > MIN_DIRECT_CORR, d
    assert tech[0].stats["lrsm_layer_bounds"] != tech[1].stats["lrsm_layer_bounds"]


RESOURCE_STATS = ("gl_objects", "gpu_bytes", "scene_gpu_bytes")


@pytest.mark.parametrize("renderer, sequence", [
    ("lrsm", "cornell-spot-sweep"), ("lrsm", "cornell-box-move"),
    ("rsm", "cornell-box-move"), ("vct", "cornell-box-move"),
])
def test_sequence_is_stateless_and_does_not_leak(renderer, sequence):
    """Render every frame with one long-lived renderer: the GL object count and bytes after frame 1
    equal those after frame F, and its last frame equals, bit for bit, that frame from a fresh renderer
    (and frame 0 rendered again after the sequence equals the first frame 0)."""
    s = load_scene(sequence, size=SIZE)
    long_lived = create_renderer(renderer)
    try:
        frames = [long_lived.render(s.at_frame(t)) for t in range(s.frame_count)]
        again = long_lived.render(s.at_frame(0))
    finally:
        long_lived.close()
    first, last = frames[0].stats, frames[-1].stats
    for k in RESOURCE_STATS:
        assert first[k] > 0
        assert [f.stats[k] for f in frames] == [first[k]] * len(frames), k
    # every other counter is unchanged too (the layers' depth bounds follow the scene, so they may differ)
    stable = {k: v for k, v in first.items() if not k.endswith("layer_bounds")}
    assert stable == {k: last[k] for k in stable}
    fresh = create_renderer(renderer)
    try:
        single = fresh.render(s.at_frame(s.frame_count - 1))
    finally:
        fresh.close()
    for c in ("direct", "indirect", "total"):
        np.testing.assert_array_equal(frames[-1].images[c], single.images[c])
        np.testing.assert_array_equal(frames[0].images[c], again.images[c])
    # consecutive frames differ (the animation is really rendered)
    assert not np.array_equal(frames[0].images["total"], frames[-1].images["total"])


def test_lrsm_run_sequence_jobs_and_temporal_tables(tmp_path):
    """``lrsm run`` with a sequence entry: a job and reference per frame, temporal tables that match
    :func:`pair_metrics` on the written images, and no GL resource growth in the summary."""
    import pandas as pd

    from harness.batch.config import parse_run_config
    from harness.batch.runner import run_batch
    from harness.imageio import read_exr

    cfg = parse_run_config({
        "name": "seq", "size": [32, 32], "reference": {"spp": 16, "seed": 1},
        "equal_quality": {"enabled": False}, "comparison": {"flip": False, "maps": False},
        "scenes": [{"name": "cornell-spot-sweep", "frames": [0, 3, 7]}],
        "renderers": {"lrsm": {}},
    }, source="test")
    res = run_batch(cfg, out_dir=tmp_path)
    df = res.table
    assert sorted(df["frame"]) == [0, 3, 7]
    assert all(f"-f{f:03d}-lrsm-" in j for j, f in zip(df["job_id"], df["frame"]))
    assert set(df["sequence"]) == {"cornell-spot-sweep"}
    assert len(set(df["job_id"])) == 3
    t = pd.read_csv(res.run_dir / "temporal.csv").sort_values("frame")
    assert list(t["frame"]) == [0, 3, 7]
    assert math.isnan(t["flicker"].iloc[0]) and list(t["prev_frame"].iloc[1:]) == [0, 3]
    img = {int(r.frame): read_exr(res.run_dir / "jobs" / r.job_id / "indirect.exr") for r in df.itertuples()}
    ref = {int(r.frame): read_exr(res.run_dir / "references" / r.scene_key / "indirect.exr")
           for r in df.itertuples()}
    want = pair_metrics(img[3], img[7], ref[3], ref[7])
    got = t[t["frame"] == 7].iloc[0]
    for k in ("flicker", "change_error", "change_corr"):
        assert got[k] == pytest.approx(want[k], rel=1e-9)
    # the reference's own frame-to-frame noise: its half-spp render in the technique's place
    half = {f: read_exr(res.run_dir / "references" / f"cornell-spot-sweep-f{f:03d}" / "half0.indirect.exr") for f in (3, 7)}
    floor = pair_metrics(half[3], half[7], ref[3], ref[7])
    assert got["flicker_floor"] == pytest.approx(floor["flicker"], rel=1e-9)
    assert got["change_corr_ceiling"] == pytest.approx(floor["change_corr"], rel=1e-9)
    assert got["flicker_floor"] > 0 and 0 < got["change_corr_ceiling"] <= 1  # 16 spp: the floor is far from 0
    assert "time.total_ms" in t.columns and (t["time.total_ms"] > 0).all()
    s = pd.read_csv(res.run_dir / "temporal_summary.csv")
    assert len(s) == 1 and s["pairs"].iloc[0] == 2
    assert s["stats.gl_objects_growth"].iloc[0] == 0 and s["stats.gpu_bytes_growth"].iloc[0] == 0
    # a rerun skips every frame's job (the frame index is part of the job's identity)
    again = run_batch(cfg, out_dir=tmp_path)
    assert sorted(again.skipped) == sorted(df["job_id"]) and not again.computed
    _check_sequence_page(res.run_dir)
    # the quality report links its sequence page
    from harness.report import write_report

    index = write_report(res.run_dir).read_text(encoding="utf-8")
    assert 'href="report/sequences.html"' in index


def _check_sequence_page(run_dir):
    """The report's sequence page: an animated PNG [technique | reference] x [total, indirect] per technique
    with one frame per sequence frame, and the per-frame plot."""
    from PIL import Image

    from harness.report.sequence import GAP_PX, write_sequence_page

    page = write_sequence_page(run_dir, run_name="seq")
    html = page.read_text(encoding="utf-8")
    assert "cornell-spot-sweep" in html and "frames 0, 3, 7" in html
    anims = sorted((run_dir / "report" / "sequences").glob("cornell-spot-sweep-lrsm-*.png"))
    assert len(anims) == 1 and f"sequences/{anims[0].name}" in html
    with Image.open(anims[0]) as im:
        assert getattr(im, "n_frames", 1) == 3
        assert im.size == (2 * 32 + GAP_PX, 2 * 32 + GAP_PX)
        im.seek(0)
        first = np.asarray(im.convert("RGB"))
        im.seek(2)
        last = np.asarray(im.convert("RGB"))
    assert not np.array_equal(first, last)  # the light moved
    # top-right panel of the first frame is the reference's own preview
    ref_png = np.asarray(Image.open(run_dir / "references" / "cornell-spot-sweep-f000" / "total.png").convert("RGB"))
    np.testing.assert_array_equal(first[:32, 32 + GAP_PX:], ref_png)
    assert (run_dir / "report" / "sequences" / "cornell-spot-sweep-plots.png").is_file()


def test_frames_validation():
    from harness.batch.config import parse_run_config
    from harness.batch.runner import plan_run
    from scenes.errors import ConfigError

    base = {"size": [16, 16], "equal_quality": {"enabled": False}, "renderers": {"lrsm": {}}}
    with pytest.raises(ConfigError, match=r"scenes\[0\]\.frames"):
        parse_run_config({**base, "scenes": [{"name": "cornell-spot-sweep", "frames": [3, 1]}]})
    with pytest.raises(ConfigError, match=r"scenes\[0\]\.stride"):
        parse_run_config({**base, "scenes": [{"name": "cornell-spot-sweep", "frames": [1], "stride": 2}]})
    with pytest.raises(ConfigError, match=r"scenes\[0\]\.frames.*0\.\.7"):
        plan_run(parse_run_config({**base, "scenes": [{"name": "cornell-spot-sweep", "frames": [0, 8]}]}))
    with pytest.raises(ConfigError, match="not animated"):
        plan_run(parse_run_config({**base, "scenes": [{"name": "cornell", "frames": [0]}]}))
    plan = plan_run(parse_run_config({**base, "scenes": [{"name": "cornell-box-move", "stride": 3}]}))
    assert [p.frame for p in plan.scenes] == [0, 3, 6]
    assert [p.key for p in plan.scenes] == ["cornell-box-move-f000", "cornell-box-move-f003", "cornell-box-move-f006"]
