"""Named presets (renderers/presets.py) in run configs: the LRSM's paper-literal preset, tuned presets
from a file, the preset sweep axis, labels carried to the jobs, and clear errors."""
from __future__ import annotations

import pytest

from harness.batch.config import parse_run_config
from renderers.lrsm.config import LRSMConfig
from renderers.presets import BUILTIN_PRESETS, load_presets_file
from scenes.errors import ConfigError


def _cfg(renderers, **top):
    return parse_run_config({"size": [32, 32], "scenes": [{"name": "cornell"}], "renderers": renderers,
                             "equal_quality": {"enabled": False}, **top}, source="t.toml")


def test_paper_preset_is_the_papers_literal_choices():
    p = BUILTIN_PRESETS["lrsm"]["paper"]
    assert p == {"falloff": "linear", "g_form": "paper", "coverage": "light", "overlap_layers": False, "gather_scale": 1}
    d = LRSMConfig()
    assert all(getattr(d, k) != v for k, v in p.items())  # every one differs from our defaults


def test_preset_axis_expands_and_labels_configs(tmp_path):
    f = tmp_path / "tuned.toml"
    f.write_text("[vct.tuned]\ncones = 16\nstart_offset = 2.0\n[lrsm.tuned]\nlayers = 3\n")
    cfg = parse_run_config({
        "size": [32, 32], "scenes": [{"name": "cornell"}], "equal_quality": {"enabled": False},
        "presets": "tuned.toml",
        "renderers": {
            "lrsm": {"knobs": {"rsm_size": 128}, "include_base": False,
                     "sweep": {"preset": ["paper", "default", "tuned"]}},
            "vct": {"preset": "tuned"},
        }}, source=str(tmp_path / "run.toml"), base_dir=tmp_path)
    lrsm, vct = cfg.renderers
    assert lrsm.labels == ("paper", "default", "tuned")
    paper, default, tuned = lrsm.configs
    assert paper["falloff"] == "linear" and paper["rsm_size"] == 128  # the renderer's knobs win over the preset
    assert default["falloff"] == "none" and default["rsm_size"] == 128
    assert tuned["layers"] == 3 and tuned["falloff"] == "none"
    assert vct.labels == ("tuned",) and vct.configs[0]["cones"] == 16 and vct.configs[0]["start_offset"] == 2.0


def test_unknown_preset_and_missing_file_are_clear_errors(tmp_path):
    with pytest.raises(ConfigError, match="no preset 'papr'.*paper"):
        _cfg({"lrsm": {"preset": "papr"}})
    with pytest.raises(ConfigError, match="presets file 'nope.toml' not found"):
        parse_run_config({"size": [32, 32], "scenes": [{"name": "cornell"}], "renderers": {"vct": {}},
                          "presets": "nope.toml"}, source="t.toml", base_dir=tmp_path)
    bad = tmp_path / "bad.toml"
    bad.write_text("[vct.tuned]\ncones = 7\n")
    with pytest.raises(ConfigError, match="cones"):
        parse_run_config({"size": [32, 32], "scenes": [{"name": "cornell"}], "renderers": {"vct": {"preset": "tuned"}},
                          "presets": str(bad)}, source="t.toml")
    # the presets file and its table are named, for a knob typo and for a renderer typo (which was ignored)
    typo = tmp_path / "typo.toml"
    typo.write_text("[lrsm.tuned]\ncnoes = 16\n")
    with pytest.raises(ConfigError, match="unknown knob 'cnoes'.*did you mean 'cones'") as exc:
        load_presets_file(typo)
    assert exc.value.source == f"{typo}: [lrsm.tuned]"
    typo.write_text("[lrsmm.tuned]\ncones = 16\n")
    with pytest.raises(ConfigError, match="unknown renderer 'lrsmm'.*did you mean 'lrsm'") as exc:
        load_presets_file(typo)
    assert exc.value.source == str(typo) and exc.value.key == "lrsmm"
    flat = tmp_path / "flat.toml"
    flat.write_text("cones = 7\n")
    with pytest.raises(ConfigError, match="table of presets"):
        load_presets_file(flat)


def test_default_label_without_preset():
    cfg = _cfg({"rsm": {"sweep": {"samples": [100, 200]}}})
    assert cfg.renderers[0].labels == ("default", "", "")


def test_occlusion_preset_is_valid_and_differs_from_the_defaults():
    p = BUILTIN_PRESETS["lrsm"]["occlusion"]
    cfg = LRSMConfig.from_mapping(p)
    assert cfg.solid is True and cfg.solid_slabs == 8 and cfg.layers == 5 and cfg.cones == 16
    d = LRSMConfig()
    assert all(getattr(d, k) != v for k, v in p.items())


def test_presets_of_a_module_class_technique_round_trip(tmp_path):
    """A technique named ``package.module:Class`` (docs/TECHNIQUES.md) is one TOML key: ``lrsm tune``
    wrote it unquoted, and its own candidates file then failed to parse."""
    from harness.tune.presets_io import format_presets

    presets = {"mypkg.tech:MyTech": {"tuned": {"strength": 0.25, "mode": "a b"}},
               "vct": {"t.001": {"cones": 16}}}
    f = tmp_path / "p.toml"
    f.write_text(format_presets(presets))
    assert '["mypkg.tech:MyTech".tuned]' in f.read_text()
    assert load_presets_file(f) == presets


def test_a_list_of_presets_outside_a_sweep_says_to_sweep_them():
    with pytest.raises(ConfigError, match=r"renderers\.rsm\.preset.*list.*\[\[renderers\.rsm\.sweep\]\] preset"):
        _cfg({"rsm": {"preset": ["default", "tuned"]}})


def test_cones16_preset_is_valid_and_differs_from_the_defaults():
    p = BUILTIN_PRESETS["lrsm"]["cones16"]
    cfg = LRSMConfig.from_mapping(p)
    assert cfg.cones == 16 and cfg.interleave == 2 and cfg.interleave_filter and cfg.blur >= cfg.interleave
    d = LRSMConfig()
    assert all(getattr(d, k) != v for k, v in p.items())


def test_a_quoted_number_in_a_typed_file_is_an_error_but_not_on_the_command_line():
    """``cones = "16"`` in a run config, presets file or tuning config was silently read as 16 (while a quoted
    ``reference.spp`` was refused); the command line's ``--set cones=16`` still parses its strings."""
    from renderers.lrsm.config import LRSMConfig

    with pytest.raises(ConfigError, match="expected an integer, got the string '16'") as exc:
        _cfg({"lrsm": {"knobs": {"cones": "16"}}})
    assert "without quotes" in exc.value.fix
    with pytest.raises(ConfigError, match="expected true or false, got the string 'false'"):
        _cfg({"lrsm": {"knobs": {"occlusion": "false"}}})
    with pytest.raises(ConfigError, match="expected a number"):
        _cfg({"vct": {"sweep": [{"step": ["0.5"]}]}})
    assert _cfg({"lrsm": {"knobs": {"split": "quantile"}}})  # a string knob takes a string
    assert LRSMConfig.from_mapping({"cones": "16", "occlusion": "false"}, source="--set").cones == 16
