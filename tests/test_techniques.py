"""Out-of-tree techniques: ``package.module:Class`` names, the ``lrsm.renderers`` entry-point group, clear errors,
and the template under examples/ run end to end (``lrsm run`` + report)."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from harness.cli import main
from renderers import registry
from scenes.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
TEMPLATE = ROOT / "examples" / "technique-template"
SPEC = "lrsm_example_technique:AmbientTechnique"


@pytest.fixture
def template_on_path(monkeypatch):
    monkeypatch.syspath_prepend(str(TEMPLATE))
    monkeypatch.setenv("PYTHONPATH", f"{TEMPLATE}:{ROOT}")
    yield


def test_module_class_spec_resolves_and_is_gl(template_on_path):
    cls = registry.renderer_class(SPEC)
    assert cls.__name__ == "AmbientTechnique" and registry.is_gl(SPEC)
    cfg = cls.Config.from_mapping({"strength": "0.25"}, source="--set")
    assert cfg.strength == 0.25 and cfg.shadow == "hard"
    with pytest.raises(ConfigError, match="strength.*above the maximum 10"):
        cls.Config.from_mapping({"strength": 11}, source="--set")


def test_entry_point_group_registers_an_installed_technique(template_on_path, tmp_path, monkeypatch):
    # a real (metadata-only) installed distribution on sys.path, found by importlib.metadata
    dist = tmp_path / "lrsm_example_technique-0.1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: lrsm-example-technique\nVersion: 0.1.0\n")
    (dist / "entry_points.txt").write_text(f"[{registry.ENTRY_POINT_GROUP}]\nambient = {SPEC}\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert registry.available()["ambient"] == SPEC
    assert registry.renderer_class("ambient").__name__ == "AmbientTechnique"
    with pytest.raises(ConfigError, match="did you mean 'ambient'"):
        registry.resolve("ambeint")


@pytest.mark.parametrize("name, words", [
    ("no_such_pkg.tech:Tech", "cannot import module 'no_such_pkg.tech'"),
    ("lrsm_example_technique:Nope", "has no class 'Nope'"),
    ("scenes.model:Scene", "not a subclass of renderers.base.Renderer"),
    ("bad name:X", "not a valid"),
])
def test_bad_technique_names_are_config_errors(template_on_path, name, words):
    with pytest.raises(ConfigError, match=words):
        registry.renderer_class(name)


def test_template_technique_runs_end_to_end_with_report(template_on_path, tmp_path, capsys):
    cfg = tmp_path / "run.toml"
    cfg.write_text((TEMPLATE / "run.toml").read_text().replace("size = [96, 72]", "size = [48, 36]")
                   .replace("spp = 64", "spp = 16").replace("max_spp = 16", "max_spp = 4")
)
    out = tmp_path / "reports"
    rc = main(["run", str(cfg), "--out", str(out), "--no-progress", "--cache-dir", str(tmp_path / "cache")])
    assert rc == 0, capsys.readouterr().err
    run_dir = out / "ambient-template"
    df = pd.read_parquet(run_dir / "results.parquet")
    assert set(df["renderer"]) == {"direct", SPEC}
    amb, direct = df[df["renderer"] == SPEC].iloc[0], df[df["renderer"] == "direct"].iloc[0]
    assert "time.ambient_ms" in df.columns and amb["time.ambient_ms"] > 0
    # Cornell's bounce light is real: a non-zero ambient guess gets closer to the reference than none
    err = [c for c in df.columns if c.startswith("total.") and "relmse" in c][0]
    assert amb[err] < direct[err]
    assert (run_dir / "index.html").is_file()
    html = (run_dir / "index.html").read_text()
    assert "AmbientTechnique" in html


def test_render_cli_accepts_a_module_class_name(template_on_path, tmp_path):
    assert main(["render", "--scene", "cornell", "--renderer", SPEC, "--size", "32x32", "--out", str(tmp_path),
                 "--set", "strength=1"]) == 0
    import json

    meta = json.loads((tmp_path / "frame.json").read_text())
    assert meta["renderer"] == "ambient" and meta["config"]["strength"] == 1.0
    assert "ambient" in meta["timings_ms"] and sys.modules.get("lrsm_example_technique") is not None
    from harness.imageio import read_exr

    ind = read_exr(tmp_path / "indirect.exr")
    assert np.all(ind >= 0) and ind.mean() > 0


def test_bench_times_a_users_technique_after_the_built_in_ones(template_on_path, tmp_path):
    """``lrsm bench --techniques direct,package.module:Class`` (it refused every name but the four)."""
    from harness.perf.plots import write_plots
    from harness.perf.runner import RunOptions, run_suite
    from harness.perf.suite import build_suite

    suite = build_suite(techniques=[SPEC, "direct"], scenes=["cornell"], sizes=[(32, 18)], sweeps=False,
                        triangles=False, mitsuba=False, equal_quality=False)
    assert [c.technique for c in suite.cases] == ["direct", SPEC]
    res = run_suite(suite, options=RunOptions(warmup=0, repeats=2, min_repeats=2, case_budget_s=None))
    row = res.rows[1]
    assert row["technique"] == SPEC and row["repeats"] == 2
    assert row["pass.ambient_ms"] > 0 and row["total_ms"] > row["pass.ambient_ms"]
    assert "passes.png" in write_plots(res, tmp_path)
