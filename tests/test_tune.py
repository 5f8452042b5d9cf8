"""Equal-budget tuning (harness/tune, ``lrsm tune``): config errors, reproducible knob samples inside
the declared space, presets files, and a tiny end-to-end run."""
from __future__ import annotations

import numpy as np
import pytest

from harness.tune import build_space, parse_tune_config
from harness.tune.presets_io import format_presets
from renderers.gl.cones import CONE_COUNTS
from renderers.presets import load_presets_file
from scenes.errors import ConfigError


def _data(**over):
    d = {"name": "t", "size": [32, 24], "budget": 4, "tune_scenes": ["cornell"], "eval_scenes": ["occluder"],
         "reference": {"spp": 8}, "techniques": {"rsm": {"samples": [16, 32]}, "vct": {"cones": True}}}
    d.update(over)
    return d


def test_bad_tuning_configs_are_clear_errors():
    with pytest.raises(ConfigError, match="empty knob space for 'vct'"):
        parse_tune_config(_data(techniques={"rsm": {"samples": [16]}, "vct": {}}), source="x.toml")
    with pytest.raises(ConfigError, match="budget 1 is below the number of techniques \\(2\\)"):
        parse_tune_config(_data(budget=1), source="x.toml")
    with pytest.raises(ConfigError, match="unknown knob 'cone'"):
        parse_tune_config(_data(techniques={"vct": {"cone": True}}), source="x.toml")
    with pytest.raises(ConfigError, match="cones") as exc:
        parse_tune_config(_data(techniques={"vct": {"cones": [7]}}), source="x.toml")
    assert exc.value.source == "x.toml" and exc.value.key == "techniques.vct.cones" and "{" + ", ".join(map(str, CONE_COUNTS)) + "}" in exc.value.fix
    with pytest.raises(ConfigError, match="above the maximum") as exc:
        parse_tune_config(_data(techniques={"vct": {"step": {"lo": 0.5, "hi": 99.0}}}), source="x.toml")
    assert exc.value.key == "techniques.vct.step" and "[0.05, 2.0]" in exc.value.fix
    with pytest.raises(ConfigError, match="unknown renderer 'voxels'") as exc:
        parse_tune_config(_data(techniques={"voxels": {"cones": True}}), source="x.toml")
    assert exc.value.source == "x.toml" and exc.value.key == "techniques.voxels"
    with pytest.raises(ConfigError, match="Mitsuba reference.*not a technique to tune") as exc:
        parse_tune_config(_data(techniques={"mitsuba": {"spp": True}}), source="x.toml")
    assert exc.value.key == "techniques.mitsuba"
    with pytest.raises(ConfigError, match="unknown scene"):
        parse_tune_config(_data(eval_scenes=["cornel"]), source="x.toml")
    # a path to a missing file is not an 'unknown scene': it says where it looked
    with pytest.raises(ConfigError, match=r"scene file '../nowhere/missing.toml' not found \(looked for /") as exc:
        parse_tune_config(_data(tune_scenes=["../nowhere/missing.toml"]), source="x.toml", base_dir="/tmp")
    assert "tuning config's folder" in str(exc.value)
    # a mistyped objective used to pass (it only had to contain a dot): every job rendered, the presets came out
    # as the defaults (no finite score) and the tuning page's log-scale plot crashed
    with pytest.raises(ConfigError, match="unknown objective 'total.relmsee'.*did you mean 'total.relmse'") as exc:
        parse_tune_config(_data(objective="total.relmsee"), source="x.toml")
    assert exc.value.key == "objective" and "indirect.relmse" in exc.value.fix
    with pytest.raises(ConfigError, match="better when higher") as exc:  # the tuner keeps the lowest mean
        parse_tune_config(_data(objective="total.ssim"), source="x.toml")
    assert "total.relmse" in exc.value.fix
    assert parse_tune_config(_data(objective="leak.leaked_light"), source="x.toml").objective == "leak.leaked_light"
    for tech, knob in (("vct", "grid_phase"), ("lrsm", "march_phase")):  # tuning a placement picks the luckiest one
        with pytest.raises(ConfigError, match=f"'{knob}' is a placement knob") as exc:
            parse_tune_config(_data(techniques={tech: {knob: True}}), source="x.toml")
        assert exc.value.key == f"techniques.{tech}.{knob}" and "sweep it in a run config" in exc.value.fix


def test_tuning_and_evaluating_on_the_same_scene_warns():
    cfg = parse_tune_config(_data(eval_scenes=["cornell", "occluder"]), source="x.toml")
    assert len(cfg.warnings) == 1 and "cornell" in cfg.warnings[0] and "not held out" in cfg.warnings[0]
    assert parse_tune_config(_data(), source="x.toml").warnings == ()
    assert parse_tune_config(_data(budget=7), source="x.toml").per_technique == 3  # same for every technique


@pytest.mark.parametrize("method", ["sobol", "random"])
def test_samples_are_reproducible_and_inside_the_declared_space(method):
    space = build_space("vct", {"cones": True, "start_offset": {"lo": 1.0, "hi": 5.0}, "resolution": [32, 64],
                                "conservative": True, "voxel_supersample": True}, source="x", key="techniques.vct")
    a = space.sample(16, seed=3, method=method)
    assert a == space.sample(16, seed=3, method=method)
    assert a != space.sample(16, seed=4, method=method)
    assert {p["cones"] for p in a} == set(CONE_COUNTS)  # 16 points cover the declared choices
    assert all(1.0 <= p["start_offset"] <= 5.0 for p in a)
    assert {p["resolution"] for p in a} <= {32, 64} and {p["conservative"] for p in a} == {False, True}
    assert all(isinstance(p["voxel_supersample"], int) and 1 <= p["voxel_supersample"] <= 4 for p in a)
    if method == "sobol":  # a Sobol sequence stratifies: each half of the range gets half the points
        lo = sum(p["start_offset"] < 3.0 for p in a)
        assert lo == 8



def test_candidates_are_distinct_and_never_the_defaults_again():
    """An equal budget is not spent twice on one configuration.  In a finite space a Sobol sequence
    repeats points within a few draws (the old first-n draw gave LRSM 3 distinct candidates of 4 here,
    its first Sobol point being its default, and RSM 2, never trying samples = 1024); candidates skip
    repeats and the technique's default (t000), an exhausted space is searched exhaustively, and a
    continuous one keeps the sequence's first points exactly (the shipped tuning is unchanged)."""
    from scipy.stats import qmc

    from harness.tune.protocol import _candidates, default_point

    cfg = parse_tune_config(_data(budget=12, techniques={
        "lrsm": {"cones": [6, 9], "gather_scale": [1, 2]},           # 4 points, the default (9, 2) among them
        "rsm": {"samples": [100, 400, 1024]},                          # 3 points, the default 400 among them
        "vct": {"cones": True, "step": {"lo": 0.25, "hi": 1.0}}}), source="x.toml")
    assert cfg.per_technique == 4
    cands = _candidates(cfg)
    lrsm = list(cands["lrsm"].values())
    assert lrsm[0] == {} and sorted((p["cones"], p["gather_scale"]) for p in lrsm[1:]) == [(6, 1), (6, 2), (9, 1)]
    assert list(cands["rsm"].values()) == [{}, {"samples": 100}, {"samples": 1024}]  # exhausted: 3, not 4
    vct = list(cands["vct"].values())[1:]
    assert len(vct) == 3 and len({tuple(sorted(p.items())) for p in vct}) == 3
    space = cfg.spaces[2]
    assert default_point(space) == {"cones": 9, "step": 0.5} and space.size() is None
    u = qmc.Sobol(2, scramble=True, seed=cfg.seed + 7919 * 2).random_base2(2)[:3]
    assert vct == [{d.knob: d.value(ui[k]) for k, d in enumerate(space.dims)} for ui in u]
    assert cfg.spaces[0].size() == 4 and cfg.spaces[1].size() == 3
    # the old draw (each sequence's first 3 points, repeats and the default included) wasted budget
    def first3(k):
        sp = cfg.spaces[k]
        u = qmc.Sobol(len(sp.dims), scramble=True, seed=cfg.seed + 7919 * k).random_base2(2)[:3]
        return {tuple(d.value(ui[j]) for j, d in enumerate(sp.dims)) for ui in u}
    assert first3(0) - {(9, 2)} == {(6, 1), (6, 2)} and first3(1) - {(400,)} == {(100,)}

def test_presets_file_round_trip(tmp_path):
    p = {"vct": {"tuned": {"cones": 16, "start_offset": 2.5, "opacity_model": "occupancy", "conservative": False}},
         "rsm": {"tuned": {}}}
    f = tmp_path / "p.toml"
    f.write_text(format_presets(p, header="a\nb"))
    assert load_presets_file(f) == p


def test_tiny_tuning_run_end_to_end(tmp_path):
    from harness.tune import run_tuning

    cfg = parse_tune_config({"name": "tiny", "size": [32, 24], "budget": 3, "tune_scenes": ["cornell"],
                             "eval_scenes": ["occluder"], "reference": {"spp": 8},
                             "knobs": {"rsm": {"rsm_size": 64}},
                             "techniques": {"rsm": {"sampling": ["disc", "flux"]}}}, source="tiny.toml")
    res = run_tuning(cfg, out_dir=tmp_path, cache_dir=tmp_path / "cache")
    assert res.evaluations_per_technique == {"rsm": 2}  # a budget of 3, but the space holds 2 configurations
    assert any("rsm: its knob space holds only 1 configuration(s) besides its defaults, so it got 2 evaluations, "
               "not 3" in w for w in res.warnings)
    page = res.page_path.read_text()
    assert "searched exhaustively" in page and "held-out evaluation on occluder" in page
    assert page.index("warning:") < page.index("evaluations per technique")  # failures first
    scores = {c["preset"]: c["score"] for c in res.candidates}
    assert set(scores) == {"t000", "t001"} and all(np.isfinite(list(scores.values())))
    best = min(scores, key=scores.get)
    assert res.chosen["rsm"]["preset"] == best
    tuned = load_presets_file(res.presets_path)["rsm"]["tuned"]
    assert tuned == res.chosen["rsm"]["knobs"]
    assert res.page_path.is_file() and (res.run_dir / "tuning.svg").read_text().startswith("<?xml")
    assert {r["scene"] for r in res.evaluation} == {"occluder"}
    assert "default" in {r["preset"] for r in res.evaluation}
    # resumable: a second run renders nothing new and chooses the same
    again = run_tuning(cfg, out_dir=tmp_path, cache_dir=tmp_path / "cache")
    assert again.chosen == res.chosen


def test_a_relative_output_root_works(tmp_path, monkeypatch):
    """``lrsm tune CONFIG`` with the default ``--out reports`` (relative): the candidates presets file the
    tuning run config names must not be resolved against the run folder a second time."""
    from harness.tune import run_tuning

    monkeypatch.chdir(tmp_path)
    cfg = parse_tune_config({"name": "rel", "size": [24, 16], "budget": 2, "tune_scenes": ["cornell"],
                             "eval_scenes": ["occluder"], "reference": {"spp": 4},
                             "knobs": {"rsm": {"rsm_size": 32}},
                             "techniques": {"rsm": {"sampling": ["disc", "flux"]}}}, source="rel.toml")
    res = run_tuning(cfg, out_dir="reports", cache_dir=tmp_path / "cache")
    assert res.presets_path == tmp_path / "reports" / "rel" / "tuned-presets.toml" and res.presets_path.is_file()


def test_scene_files_of_the_user_tune_and_evaluate(tmp_path):
    """``tune_scenes`` / ``eval_scenes`` take a path to the user's own scene file (relative to the tuning
    config), as run configs do; the results' scene column (its ``name``) scores the candidates."""
    from harness.tune import load_tune_config, run_tuning
    from scenes.loader import shipped_scenes

    own = tmp_path / "scenes" / "my-box.toml"
    own.parent.mkdir()
    own.write_text(shipped_scenes()["cornell"].read_text().replace('name = "cornell"', 'name = "my-box"'))
    cfgfile = tmp_path / "tune.toml"
    cfgfile.write_text('name = "own"\nsize = [24, 16]\nbudget = 2\ntune_scenes = ["scenes/my-box.toml"]\n'
                       'eval_scenes = ["occluder"]\n[reference]\nspp = 4\n[knobs.rsm]\nrsm_size = 32\n'
                       '[techniques.rsm]\nsampling = ["disc", "flux"]\n')
    cfg = load_tune_config(cfgfile)
    assert cfg.tune_scenes == ("my-box",) and cfg.sources("tune") == (str(own.resolve()),)
    assert cfg.sources("eval") == ("occluder",) and cfg.warnings == ()
    res = run_tuning(cfg, out_dir=tmp_path / "out", cache_dir=tmp_path / "cache")
    scores = [c["score"] for c in res.candidates]
    assert len(scores) == 2 and all(np.isfinite(scores))  # NaN if the rows' scene did not match "my-box"
    # the same file on both lists (once by a relative path, once absolute) is not held out
    both = parse_tune_config(_data(tune_scenes=["scenes/my-box.toml"], eval_scenes=[str(own)]), source=str(cfgfile),
                             base_dir=tmp_path)
    assert len(both.warnings) == 1 and "my-box" in both.warnings[0] and "not held out" in both.warnings[0]
    with pytest.raises(ConfigError, match="scene file 'scenes/none.toml' not found.*the tuning config's folder"):
        parse_tune_config(_data(tune_scenes=["scenes/none.toml"]), source=str(cfgfile), base_dir=tmp_path)
    (tmp_path / "room.glb").write_bytes(b"glTF\x02\x00\x00\x00\xff\xfe")  # binary: named after the file, not parsed
    assert parse_tune_config(_data(tune_scenes=["room.glb"]), source=str(cfgfile), base_dir=tmp_path).tune_scenes \
        == ("room",)
    (tmp_path / "bad.toml").write_text("name = [")
    with pytest.raises(ConfigError, match="not a readable scene TOML"):
        parse_tune_config(_data(tune_scenes=["bad.toml"]), source=str(cfgfile), base_dir=tmp_path)


def test_tuning_plot_survives_candidates_without_a_score():
    """No candidate scored (e.g. an objective missing on the tuning scenes): the page's plot used a log axis
    regardless and matplotlib raised 'Data cannot be log-scaled', losing the page."""
    from types import SimpleNamespace

    from harness.tune.page import plot_svg

    res = SimpleNamespace(candidates=[{"renderer": "rsm", "cost_ms": 10.0, "score": float("nan")},
                                      {"renderer": "vct", "cost_ms": 12.0, "score": float("nan")}], chosen={})
    assert plot_svg(res, "leak.leaked_light").lstrip().startswith(b"<?xml")
    res.candidates.append({"renderer": "rsm", "cost_ms": 11.0, "score": 0.02})
    assert b"<svg" in plot_svg(res, "total.relmse")


def test_tuning_page_does_not_call_a_tuned_on_scene_held_out(tmp_path):
    """The page said 'held-out evaluation on cornell, occluder' beside its own warning that cornell is tuned on."""
    from types import SimpleNamespace

    from harness.tune.page import write_tuning_page

    cfg = parse_tune_config(_data(eval_scenes=["cornell", "occluder"]), source="x.toml")
    res = SimpleNamespace(run_dir=tmp_path, page_path=tmp_path / "tuning.html", warnings=list(cfg.warnings),
                          candidates=[{"renderer": "rsm", "preset": "t000", "score": 0.02, "cost_ms": 5.0}],
                          chosen={"rsm": {"preset": "t000", "knobs": {}, "score": 0.02, "cost_ms": 5.0}},
                          evaluation=[], evaluations_per_technique={"rsm": 1})
    write_tuning_page(res, cfg)
    page = res.page_path.read_text()
    assert "evaluation (not held out: cornell is also tuned on) on cornell, occluder" in page
    assert "held-out evaluation" not in page.lower()
