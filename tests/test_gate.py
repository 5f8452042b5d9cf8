"""The CI regression gate (``lrsm gate``, issue 8).

* verdicts, tolerances and the baseline file (pure, fast);
* the z-test of a fresh reference against the committed one (synthetic, then a real Mitsuba render);
* committed references: staleness is detected with the exact message, in the library and the CLI;
* the gate end to end on the committed suite, restricted with ``--only`` to keep CI short:
  it is stable (two runs, identical verdicts) and it fails (exit 1, metric named) on deliberately
  broken variants: occlusion off, the smallest cone count, one march step, flipped normals.

The gate's full-suite running time is a benchmark figure (``lrsm gate gate/suite.toml`` prints it),
not a timed test.
"""
from __future__ import annotations

import dataclasses
import json
import math
import shutil
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from harness import cli
from harness.gate import baselines as bl
from harness.gate import statistics as st
from harness.gate.references import (STALE_MESSAGE, StaleReferenceError, load_committed, reference_dir,
                                     render_reference)
from harness.gate.suite import load_suite, parse_suite
from harness.gate.verdict import FAIL, IMPROVED, NO_BASELINE, NOT_MEASURED, PASS, Tolerance, judge, sort_checks
from scenes.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
SUITE = ROOT / "gate" / "suite.toml"
#: Where the consistency test leaves its images when it fails (fresh, committed, z-map).
OUTPUT = ROOT / "tests" / "output" / "gate"
REGENERATE = "lrsm gate gate/suite.toml --rebuild-references --update"


# -- verdicts --------------------------------------------------------------------------------------

def test_tolerance_is_direction_aware():
    ssim = Tolerance(better="higher", abs=0.01)
    assert judge("j", "total.ssim", 0.90, 0.895, ssim).verdict == PASS
    assert judge("j", "total.ssim", 0.90, 0.889, ssim).verdict == FAIL
    assert judge("j", "total.ssim", 0.90, 0.95, ssim).verdict == IMPROVED
    rel = Tolerance(better="lower", rel=0.10, abs=1e-4)
    assert rel.slack(0.01) == pytest.approx(0.0011)
    assert judge("j", "total.relmse", 0.01, 0.0110, rel).verdict == PASS
    assert judge("j", "total.relmse", 0.01, 0.0112, rel).verdict == FAIL
    assert judge("j", "total.relmse", 0.01, 0.0080, rel).verdict == IMPROVED
    # a dropping SSIM is a regression, a dropping relMSE is not
    assert judge("j", "m", 1.0, 0.5, Tolerance(better="higher", abs=0.1)).failed
    assert not judge("j", "m", 1.0, 0.5, Tolerance(better="lower", abs=0.1)).failed


def test_missing_values_fail_and_undefined_baselines_must_stay_undefined():
    tol = Tolerance(better="lower", abs=0.01)
    assert judge("j", "m", None, 0.3, None).verdict == NO_BASELINE
    assert judge("j", "m", 0.2, math.nan, tol).verdict == NOT_MEASURED
    assert judge("j", "m", 0.2, None, tol).verdict == NOT_MEASURED
    assert judge("j", "m", math.nan, math.nan, tol).verdict == PASS
    assert judge("j", "m", math.nan, 0.1, tol).verdict == FAIL
    checks = sort_checks([judge("b", "m", 0.2, 0.2, tol), judge("a", "m", 0.2, 0.5, tol),
                          judge("c", "m", 0.2, 0.0, tol)])
    assert [c.verdict for c in checks] == [FAIL, IMPROVED, PASS]  # failures first


def test_tolerance_validation_names_the_key():
    with pytest.raises(ConfigError, match=r"t\.better"):
        Tolerance.from_mapping({"better": "up", "abs": 0.1}, source="f.toml", key="t")
    with pytest.raises(ConfigError, match="zero"):
        Tolerance.from_mapping({"better": "lower"}, source="f.toml", key="t")
    with pytest.raises(ConfigError, match=r"t\.rel"):
        Tolerance.from_mapping({"better": "lower", "rel": -1}, source="f.toml", key="t")


# -- baseline file ---------------------------------------------------------------------------------

def _sample_baselines():
    ssim = Tolerance(better="higher", abs=0.01)
    rel = Tolerance(better="lower", rel=0.1, abs=1e-4)
    return {
        "occluder/lrsm": {"total.ssim": (0.8123456789, ssim), "indirect.leak_fraction": (math.nan, rel)},
        "cornell/lrsm": {"total.relmse": (0.00724866123, rel), "total.ssim": (0.926155, ssim)},
    }


def test_baselines_roundtrip_sorted_and_byte_stable(tmp_path):
    text = bl.render_baselines(_sample_baselines(), meta={"suite": "gate"})
    # stable ordering: jobs and metrics sorted
    assert text.index('[jobs."cornell/lrsm"]') < text.index('[jobs."occluder/lrsm"]')
    assert text.index('"total.relmse"') < text.index('"total.ssim"')
    path = tmp_path / "baselines.toml"
    bl.write_baselines(path, text)
    back, meta = bl.read_baselines(path)
    assert meta == {"suite": "gate"}
    assert back["cornell/lrsm"]["total.relmse"][0] == pytest.approx(0.00724866, rel=1e-6)
    assert back["cornell/lrsm"]["total.relmse"][1] == Tolerance(better="lower", rel=0.1, abs=1e-4)
    assert math.isnan(back["occluder/lrsm"]["indirect.leak_fraction"][0])
    # re-rendering what was read gives the same bytes: --update on unchanged code shows no diff
    again = bl.render_baselines(back, meta=meta)
    assert again == text
    assert bl.diff_text(text, again, path="b.toml") == ""


def test_baselines_diff_shows_the_changed_value():
    old = bl.render_baselines(_sample_baselines())
    changed = _sample_baselines()
    changed["cornell/lrsm"]["total.ssim"] = (0.5, changed["cornell/lrsm"]["total.ssim"][1])
    diff = bl.diff_text(old, bl.render_baselines(changed), path="gate/baselines.toml")
    minus = [ln for ln in diff.splitlines() if ln.startswith("-") and not ln.startswith("---")]
    plus = [ln for ln in diff.splitlines() if ln.startswith("+") and not ln.startswith("+++")]
    assert len(minus) == 1 and "0.926155" in minus[0]
    assert len(plus) == 1 and "value = 0.5," in plus[0]


def test_bad_baseline_file_is_a_config_error(tmp_path):
    p = tmp_path / "b.toml"
    p.write_text('[jobs."a/b"]\n"total.ssim" = { value = "x", better = "higher", abs = 0.1 }\n')
    with pytest.raises(ConfigError, match=r'total\.ssim.*value'):
        bl.read_baselines(p)


# -- statistics ------------------------------------------------------------------------------------

def _noisy(truth, sigma, rng):
    """Two independent halves and their mean, per-pixel noise sigma (relative to truth)."""
    a = truth * (1 + sigma * rng.standard_normal(truth.shape))
    b = truth * (1 + sigma * rng.standard_normal(truth.shape))
    return (a + b) / 2, (a, b)


def test_consistency_test_on_synthetic_images():
    rng = np.random.default_rng(5)
    y, x = np.mgrid[0:64, 0:64] / 64.0
    truth = np.stack([0.2 + x, 0.3 + y, 0.5 + x * y], axis=-1)
    fresh, fh = _noisy(truth, 0.1, rng)  # ~7 % noise per pixel of the mean
    committed, ch = _noisy(truth, 0.02, rng)
    ok = st.consistency_test(fresh, fh, committed, ch)
    assert ok.passed, ok.summary()
    assert 0.8 < ok.mean_z2 < 1.6
    # a global 10 % bias is caught by the mean z^2 (chi-square) criterion
    biased = st.consistency_test(fresh * 1.10, tuple(h * 1.10 for h in fh), committed, ch)
    assert not biased.passed and biased.mean_z2 > st.MAX_MEAN_Z2
    # a local change (a bright 12x12 patch) is caught by the outlier fraction
    patched = fresh.copy()
    patched[10:22, 10:22] *= 3.0
    local = st.consistency_test(patched, fh, committed, ch)
    assert not local.passed and local.outlier_fraction > st.MAX_OUTLIER_FRACTION
    # exact match of noiseless pixels: z = 0, no division by zero
    zero = np.zeros((16, 16, 3))
    assert st.consistency_test(zero, (zero, zero), zero, (zero, zero)).passed


def _write_failure_images(name, fresh, committed, z, exposure):
    from harness.imageio import write_exr, write_png, write_preview

    OUTPUT.mkdir(parents=True, exist_ok=True)
    write_exr(OUTPUT / f"{name}.fresh.exr", fresh)
    write_exr(OUTPUT / f"{name}.committed.exr", committed)
    write_preview(OUTPUT / f"{name}.fresh.png", fresh, exposure)
    write_preview(OUTPUT / f"{name}.committed.png", committed, exposure)
    zmax = np.max(np.abs(z), axis=-1)
    write_png(OUTPUT / f"{name}.zmap.png", np.clip(zmax / (2 * st.Z_OUTLIER), 0, 1))


#: Fresh reference of the consistency test: few samples and a seed different from the committed one.
FRESH_SPP = 64
FRESH_SEED = 12345


def test_committed_reference_agrees_with_a_fresh_render_within_noise():
    suite = load_suite(SUITE)
    ref = suite.run.reference
    spec = next(s for s in suite.run.scenes if s.name == "cornell")
    from scenes.loader import load_scene

    scene = load_scene(spec.source, size=spec.size)
    committed, prov = load_committed(suite.references, scene, spp=ref.spp, seed=ref.seed)
    assert FRESH_SEED != ref.seed
    fresh = render_reference(scene, spp=FRESH_SPP, seed=FRESH_SEED, variant=ref.variant)
    failures = []
    for comp in ("total", "indirect"):
        res = st.consistency_test(fresh.images[comp], fresh.aux["halves"][comp],
                                  committed.images[comp], committed.aux["halves"][comp])
        if not res.passed:
            _write_failure_images(f"cornell.{comp}", fresh.images[comp], committed.images[comp], res.z,
                                  scene.exposure)
            failures.append(f"{comp}: {res.summary()}; " + "; ".join(res.reasons))
    assert not failures, (
        "the committed Cornell reference disagrees with a fresh Mitsuba render beyond its noise: "
        + " | ".join(failures) + f". Images (fresh, committed, z-map) are in {OUTPUT}. If the change is "
        f"intended (Mitsuba or scene builder changed), regenerate with `{REGENERATE}` and review the diff.")


# -- staleness -------------------------------------------------------------------------------------

def test_changed_scene_makes_the_committed_reference_stale():
    suite = load_suite(SUITE)
    ref = suite.run.reference
    spec = next(s for s in suite.run.scenes if s.name == "cornell")
    from scenes.loader import load_scene

    scene = load_scene(spec.source, size=spec.size)
    load_committed(suite.references, scene, spp=ref.spp, seed=ref.seed)  # current: fine
    light = dataclasses.replace(scene.light, intensity=tuple(1.1 * c for c in scene.light.intensity))
    with pytest.raises(StaleReferenceError) as exc:
        load_committed(suite.references, scene.with_light(light), spp=ref.spp, seed=ref.seed)
    assert STALE_MESSAGE in str(exc.value) and "cornell" in str(exc.value)
    other = load_scene(spec.source, size=(spec.size[0] * 2, spec.size[1]))  # another resolution
    with pytest.raises(StaleReferenceError, match="size"):
        load_committed(suite.references, other, spp=ref.spp, seed=ref.seed)


def _copy_gate_folder(tmp_path) -> Path:
    dst = tmp_path / "gate"
    shutil.copytree(ROOT / "gate", dst)
    return dst / "suite.toml"


def test_cli_fails_with_the_exact_stale_message(tmp_path, capsys):
    suite = _copy_gate_folder(tmp_path)
    prov_path = reference_dir(suite.parent / "references", "cornell") / "provenance.json"
    prov = json.loads(prov_path.read_text())
    prov["scene_hash"] = "0" * 64  # as if the scene had changed since the reference was committed
    prov_path.write_text(json.dumps(prov))
    rc = cli.main(["gate", str(suite), "--only", "cornell/direct", "--out", str(tmp_path / "out"), "--no-report"])
    err = capsys.readouterr().err
    assert rc == 1  # the gate ran and found the committed data wrong
    assert "reference is stale, run `lrsm gate --rebuild-references`" in err
    assert "scene 'cornell'" in err
    assert "--rebuild-references`, review and commit" in err  # the exact command for this suite
    assert not (tmp_path / "out" / "gate" / "jobs").exists()  # nothing was rendered


# -- reference fingerprint and the fresh sample ------------------------------------------------------

def test_fingerprint_changes_with_reference_code_and_names_what_differs(tmp_path):
    from harness.gate import fingerprint as fp

    src = Path(fp._mitsuba_dir())
    dst = tmp_path / "mitsuba"
    shutil.copytree(src, dst)
    assert fp.code_hash(dst) == fp.code_hash()
    f = dst / "renderer.py"
    f.write_text(f.read_text().replace("TOTAL_DEPTH = 3", "TOTAL_DEPTH = 4"))
    assert fp.code_hash(dst) != fp.code_hash()
    from scenes.loader import load_scene

    scene = load_scene("cornell", size=(16, 16))
    now = fp.reference_fingerprint(scene, variant="llvm_ad_rgb")
    assert fp.fingerprint_diff(now, now) == []
    old = json.loads(json.dumps(now))
    old["constants"]["total_depth"] = 4
    old["mitsuba"] = "3.0.0"
    old["code"] = "f" * 64
    diff = fp.fingerprint_diff(old, now)
    assert any("total_depth: committed 4, now 3" in d for d in diff)
    assert any("mitsuba: committed '3.0.0', now" in d for d in diff)
    assert any("renderers/mitsuba/*.py" in d for d in diff)
    unrecorded = fp.fingerprint_diff(None, now)  # a provenance from before fingerprints: every field differs
    assert len(unrecorded) == len(now) and all("committed" in d for d in unrecorded)


@pytest.mark.parametrize("field, value, named", [
    (("constants", "total_depth"), 4, "total_depth: committed 4, now 3"),
    (("mitsuba",), "3.5.0", "mitsuba: committed '3.5.0'"),
    (("drjit",), "0.4.6", "drjit: committed '0.4.6'"),
    (("code",), "0" * 64, "reference renderer code"),
])
def test_references_of_another_reference_code_or_version_fail_with_the_command(tmp_path, capsys, field, value,
                                                                               named):
    suite = _copy_gate_folder(tmp_path)
    prov_path = reference_dir(suite.parent / "references", "cornell") / "provenance.json"
    prov = json.loads(prov_path.read_text())
    node = prov["fingerprint"]
    for k in field[:-1]:
        node = node[k]
    node[field[-1]] = value
    prov_path.write_text(json.dumps(prov))
    rc = cli.main(["gate", str(suite), "--only", "cornell/direct", "--out", str(tmp_path / "out"), "--no-report"])
    err = capsys.readouterr().err
    assert rc == 1, err
    assert STALE_MESSAGE in err and "scene 'cornell'" in err and named in err
    assert f"lrsm gate {suite} --rebuild-references" in err or "suite.toml --rebuild-references" in err
    assert "Traceback" not in err
    assert not (tmp_path / "out" / "gate" / "jobs").exists()  # nothing was rendered


def _cornell_committed():
    suite = load_suite(SUITE)
    ref = suite.run.reference
    spec = next(s for s in suite.run.scenes if s.name == "cornell")
    from scenes.loader import load_scene

    scene = load_scene(spec.source, size=spec.size)
    committed, _ = load_committed(suite.references, scene, spp=ref.spp, seed=ref.seed)
    return suite, scene, committed


def test_fresh_sample_catches_reference_drift_the_fingerprint_cannot_see(monkeypatch):
    """max_depth 4 (a second bounce) set where no fingerprint looks: the 64-spp sample's z-test fails."""
    from harness.gate.references import ReferenceDriftError, check_sample
    from renderers.mitsuba import renderer as mr

    suite, scene, committed = _cornell_committed()
    ok = check_sample(scene, committed, spp=suite.sample_spp, seed=suite.sample_seed, variant="auto")
    assert ok.passed and set(ok) == {"direct", "indirect", "total"}
    monkeypatch.setattr(mr, "TOTAL_DEPTH", 4)
    with pytest.raises(ReferenceDriftError) as exc:
        check_sample(scene, committed, spp=suite.sample_spp, seed=suite.sample_seed, variant="auto",
                     command="lrsm gate gate/suite.toml --rebuild-references")
    msg = str(exc.value)
    assert STALE_MESSAGE in msg and "scene 'cornell'" in msg and "reference sample" in msg
    assert "total:" in msg and "FAILS" in msg and "--rebuild-references" in msg
    assert "direct: outliers" in msg and msg.split("direct: ")[1].split(";")[0].count("FAILS") == 0  # direct unchanged


# -- noise-derived tolerances ------------------------------------------------------------------------

def test_metric_noise_matches_the_analytic_spread_of_a_known_case():
    """Reference 0.5 everywhere with halves 0.5 +- d: bias_rel's sigma is d * |w| / sqrt(N) / 0.5 (Rec. 709 w)."""
    from harness.gate.noise import metric_noise, noise_tolerance
    from renderers.frame import Frame

    n, d = 32, 0.05
    flat = np.full((n, n, 3), 0.5, np.float32)
    sign = np.where((np.indices((n, n)).sum(0) % 2) == 0, 1.0, -1.0)[..., None].astype(np.float32)
    halves = {"direct": (flat + d * sign, flat - d * sign), "indirect": (flat * 0.5, flat * 0.5)}
    ref = Frame(images={"direct": flat, "indirect": flat * 0.5, "total": flat * 1.5}, renderer="mitsuba",
                aux={"halves": {**halves, "total": tuple(a + b for a, b in zip(halves["direct"], halves["indirect"]))},
                     "spp_halves": (8, 8)})
    test = Frame(images=dict(ref.images), renderer="t")
    sig = metric_noise(ref, test, ["direct.bias_rel", "indirect.bias_rel"], exposure=1.0, draws=64, seed=3)
    w = np.array([0.2126, 0.7152, 0.0722])
    truth = d * np.sqrt((w ** 2).sum()) / n / 0.5
    assert sig["direct.bias_rel"] == pytest.approx(truth, rel=0.3)
    assert sig["indirect.bias_rel"] == 0.0  # noiseless halves: no spread
    assert noise_tolerance(truth, z=4.0) == pytest.approx(4 * math.sqrt(2) * truth)


def test_metrics_probe_catches_a_changed_metric_definition(monkeypatch):
    """The probe job's values repeat exactly, and a relMSE that returns the median instead of the mean fails."""
    import harness.metrics as hm
    from harness.gate import baselines as gbl
    from harness.gate.run import PROBE_TOLERANCE, probe_metric_names, probe_metrics

    suite, scene, committed = _cornell_committed()
    names = probe_metric_names(suite)
    assert {"direct.relmse", "total.ssim", "indirect.bias_rel"} <= set(names)
    a = probe_metrics(committed, names, exposure=scene.exposure)
    again = probe_metrics(committed, names, exposure=scene.exposure)
    assert all(a[m] == again[m] or (math.isnan(a[m]) and math.isnan(again[m])) for m in names)  # deterministic
    base, _ = gbl.read_baselines(suite.baselines)
    for m in names:  # the committed baselines are today's probe values
        assert judge("cornell/probe", m, base["cornell/probe"][m][0], a[m], PROBE_TOLERANCE).verdict == PASS, m
    orig = hm.relmse

    def median_relmse(reference, test, **kw):
        r = orig(reference, test, **kw)
        return dataclasses.replace(r, value=float(np.median(r.map)))

    monkeypatch.setattr(hm, "relmse", median_relmse)
    b = probe_metrics(committed, names, exposure=scene.exposure)
    for m in ("total.relmse", "indirect.relmse", "direct.relmse"):
        assert judge("cornell/probe", m, a[m], b[m], PROBE_TOLERANCE).verdict == FAIL, (m, a[m], b[m])
    assert b["total.ssim"] == a["total.ssim"]


def test_either_tolerance_is_two_sided():
    tol = Tolerance(better="either", abs=0.01)
    assert judge("j", "direct.bias_rel", 0.02, 0.029, tol).verdict == PASS
    assert judge("j", "direct.bias_rel", 0.02, 0.031, tol).verdict == FAIL
    assert judge("j", "direct.bias_rel", 0.02, 0.009, tol).verdict == FAIL  # no "improved" for a signed bias
    assert tol.describe() == "may move <= 0.01"


def test_suite_errors_name_the_key():
    data = tomllib.loads(SUITE.read_text())
    bad = json.loads(json.dumps(data))
    bad["gate"]["tolerence"] = {}
    with pytest.raises(ConfigError, match=r"gate\.tolerence.*did you mean 'tolerances'"):
        parse_suite(bad, source="s.toml", base_dir=SUITE.parent)
    bad = json.loads(json.dumps(data))
    bad["gate"]["metrics"]["default"] = ["total.psnr"]
    with pytest.raises(ConfigError, match="total.psnr' has no tolerance"):
        parse_suite(bad, source="s.toml", base_dir=SUITE.parent)
    with pytest.raises(ConfigError, match="renderer 'lrsn' is not in the suite.*did you mean 'lrsm'"):
        parse_suite(data, source="s.toml", base_dir=SUITE.parent, sets={"lrsn.cones": "5"})
    with pytest.raises(ConfigError, match="cones"):
        parse_suite(data, source="s.toml", base_dir=SUITE.parent, sets={"lrsm.cones": "1"})  # not a cone count


# -- the gate end to end ---------------------------------------------------------------------------

def _gate(args, tmp, capsys):
    rc = cli.main(["gate", str(SUITE), "--out", str(tmp), "--no-report", *args])
    out = capsys.readouterr().out
    verdicts = json.loads((Path(tmp) / "gate" / "gate.json").read_text())["checks"]
    return rc, out, {(c["job"], c["metric"]): c for c in verdicts}


#: The jobs the stability test and the broken variants use (with their direct-only cost bases).
CLEAN_JOBS = ["--only", "cornell/lrsm", "--only", "occluder/lrsm"]


@pytest.fixture(scope="module")
def clean_runs(tmp_path_factory):
    """Two consecutive gate runs of the LRSM jobs of Cornell and the occluder scene on the current code."""
    runs = []
    for i in range(2):
        out = tmp_path_factory.mktemp(f"gate{i}")
        rc = cli.main(["gate", str(SUITE), *CLEAN_JOBS, "--out", str(out), "--no-report"])
        verdicts = json.loads((out / "gate" / "gate.json").read_text())["checks"]
        runs.append((rc, {(c["job"], c["metric"]): c for c in verdicts}))
    return runs


#: Largest relative difference of a cost ratio between two consecutive runs (as a fraction of the larger):
#: measured run to run up to 1 - 4.9/7.8 = 0.37 on a quiet machine; the suite's tolerance is 100 %.
COST_REPEATABILITY = 0.5


def test_gate_is_stable(clean_runs):
    (rc1, v1), (rc2, v2) = clean_runs
    assert set(v1) == set(v2) and {j for j, _ in v1} == {"cornell/lrsm", "occluder/lrsm"}
    quality = [k for k in v1 if not k[1].startswith("cost.")]
    assert {k: v1[k]["verdict"] for k in quality} == {k: v2[k]["verdict"] for k in quality}
    for k in quality:  # quality metrics are deterministic, bit for bit
        m1, m2 = v1[k]["measured"], v2[k]["measured"]
        assert (m1 is None and m2 is None) or m1 == m2 or (math.isnan(m1) and math.isnan(m2)), k
    committed, _ = bl.read_baselines(ROOT / "gate" / "baselines.toml")
    for k in set(v1) - set(quality):  # cost ratios are timings: they repeat within a fraction of their tolerance
        m1, m2 = v1[k]["measured"], v2[k]["measured"]
        assert abs(m1 - m2) <= COST_REPEATABILITY * max(m1, m2), (k, m1, m2)
        if v1[k]["verdict"] != v2[k]["verdict"]:  # possible only when a threshold lies between the two
            base, tol = committed[k[0]][k[1]]
            # the thresholds of the tolerance's direction: a cost ratio is 'either', two-sided (it had checked
            # only base + slack, and failed a fresh-clone CI whose two runs, 6.94 and 5.45, straddled base - slack)
            edges = {"lower": [base + tol.slack(base)], "higher": [base - tol.slack(base)],
                     "either": [base - tol.slack(base), base + tol.slack(base)]}[tol.better]
            assert any(min(m1, m2) <= e <= max(m1, m2) for e in edges), (k, m1, m2, base, edges)
    if all(v1[k]["verdict"] == v2[k]["verdict"] for k in v1):
        assert rc1 == rc2


#: The broken variants are judged on quality metrics only: one timed frame is enough.
QUICK = ["--timing-repeats", "1"]


def _assert_breaks(clean_runs, rc, out, verdicts, job, metrics):
    _, clean = clean_runs[0]
    assert rc == 1, out
    failed = {m for (j, m), c in verdicts.items() if j == job and c["verdict"].startswith("FAIL")}
    for m in metrics:
        assert clean[(job, m)]["verdict"] != FAIL, f"{job} {m} already fails on the unbroken code"
        assert m in failed, f"{job} {m} did not fail: {verdicts.get((job, m))}"
        assert any(line.startswith(job) and m in line and "FAIL" in line for line in out.splitlines()), out
    assert "GATE FAILED" in out


@pytest.mark.parametrize("job, override, metrics", [
    # the occluder scene is built so that light without a visibility test reaches the shadowed receiver
    ("occluder/lrsm", "lrsm.occlusion=false", ["total.relmse", "indirect.relmse", "total.ssim"]),
    ("cornell/lrsm", "lrsm.cones=5", ["total.relmse", "indirect.relmse"]),  # the smallest cone set allowed
    ("cornell/lrsm", "lrsm.max_steps=1", ["total.ssim", "total.relmse", "indirect.relmse"]),
])
def test_gate_fails_on_broken_knobs(clean_runs, tmp_path, capsys, job, override, metrics):
    rc, out, verdicts = _gate(["--only", job, "--set", override, *QUICK], tmp_path, capsys)
    _assert_breaks(clean_runs, rc, out, verdicts, job, metrics)


def _flipped_normals_renderer():
    """The registered LRSM renderer, but every mesh's shading normals point the wrong way."""
    from renderers.registry import renderer_class

    base = renderer_class("lrsm")

    class FlippedNormals(base):
        def _render(self, scene, camera, config):
            meshes = tuple(dataclasses.replace(m, normals=-m.normals) for m in scene.meshes)
            return super()._render(dataclasses.replace(scene, meshes=meshes), camera, config)

    return FlippedNormals


def test_gate_fails_on_flipped_normals(clean_runs, tmp_path, capsys, monkeypatch):
    from renderers import registry

    monkeypatch.setattr(sys.modules[__name__], "FlippedNormals", _flipped_normals_renderer(), raising=False)
    monkeypatch.setitem(registry.RENDERERS, "lrsm", f"{__name__}:FlippedNormals")
    rc, out, verdicts = _gate(["--only", "cornell/lrsm", *QUICK], tmp_path, capsys)
    _assert_breaks(clean_runs, rc, out, verdicts, "cornell/lrsm", ["total.ssim", "total.relmse"])


def test_update_rewrites_only_the_run_jobs_and_prints_the_diff(tmp_path, capsys):
    suite = _copy_gate_folder(tmp_path)
    text = suite.read_text()
    paper = "knobs = { layers = 5, cones = 9, occlusion = true, gather_scale = 1 }"
    assert paper in text
    suite.write_text(text.replace(paper, "knobs = { layers = 5, cones = 5, occlusion = true, gather_scale = 1 }"))
    path = suite.parent / "baselines.toml"
    before = path.read_text()
    rc = cli.main(["gate", str(suite), "--only", "cornell/lrsm", "--update",
                   "--out", str(tmp_path / "out"), "--no-report", *QUICK])
    out = capsys.readouterr().out
    assert rc == 0
    after = path.read_text()
    assert after != before
    assert "--- " in out and "+++ " in out and "(committed)" in out  # the unified diff
    new, _ = bl.read_baselines(path)
    old, _ = bl.read_baselines(ROOT / "gate" / "baselines.toml")
    measured = json.loads((tmp_path / "out" / "gate" / "gate.json").read_text())["checks"]
    got = {c["metric"]: c["measured"] for c in measured if c["job"] == "cornell/lrsm"}
    assert new["cornell/lrsm"]["total.relmse"][0] == pytest.approx(got["total.relmse"], rel=1e-5)
    assert new["cornell/lrsm"]["total.relmse"][0] != pytest.approx(old["cornell/lrsm"]["total.relmse"][0], rel=1e-3)
    for job in old:  # every other job is kept exactly
        if job != "cornell/lrsm":
            assert new[job].keys() == old[job].keys()
            for m, (v, tol) in old[job].items():
                assert (math.isnan(v) and math.isnan(new[job][m][0])) or new[job][m][0] == v
                assert new[job][m][1] == tol


def test_update_refuses_a_set_variant(tmp_path, capsys):
    rc = cli.main(["gate", str(SUITE), "--update", "--set", "lrsm.cones=5", "--out", str(tmp_path)])
    assert rc == 2
    assert "--set variant" in capsys.readouterr().err


class _Raises:
    """A renderer class whose construction fails (stands in for a crashing technique)."""

    name = "lrsm"

    def __init__(self, *args, **kwargs):
        raise RuntimeError("boom: renderer could not be created")


def test_a_crashing_renderer_fails_the_gate(tmp_path, capsys, monkeypatch):
    from renderers import registry
    from renderers.registry import renderer_class

    _Raises.Config = renderer_class("lrsm").Config
    monkeypatch.setattr(sys.modules[__name__], "RaisingLRSM", _Raises, raising=False)
    monkeypatch.setitem(registry.RENDERERS, "lrsm", f"{__name__}:RaisingLRSM")
    rc, out, verdicts = _gate(["--only", "cornell/lrsm", *QUICK], tmp_path, capsys)
    assert rc == 1
    assert "job cornell/lrsm failed: RuntimeError: boom" in out
    assert all(c["verdict"] == NOT_MEASURED for (j, _), c in verdicts.items() if j == "cornell/lrsm")


def test_a_set_typo_is_blamed_on_set():
    """gate --set lrsm.conez=3 was reported as the suite file's 'renderers.lrsm.knobs' error."""
    with pytest.raises(ConfigError, match="unknown knob 'conez'.*did you mean 'cones'") as exc:
        load_suite(SUITE, sets={"lrsm.conez": "3"})
    assert exc.value.source == "--set lrsm.conez=3" and "suite.toml" not in str(exc.value)
    assert load_suite(SUITE, sets={"lrsm.cones": "16"}) is not None
