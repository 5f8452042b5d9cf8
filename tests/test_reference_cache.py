"""Reference cache: hits without rendering, misses on any input change, corrupt entries re-rendered."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from harness.references import (
    ReferenceCacheError,
    default_cache_dir,
    get_reference,
    load_entry,
    reference_key,
)
from renderers.mitsuba.renderer import MitsubaRenderer
from scenes import load_scene

SIZE = (24, 24)
SPP = 4


class CountingRenderer(MitsubaRenderer):
    """A Mitsuba renderer that counts its renders."""

    def __init__(self):
        super().__init__()
        self.calls = 0

    def render(self, *args, **kwargs):
        self.calls += 1
        return super().render(*args, **kwargs)


@pytest.fixture(scope="module")
def renderer():
    r = CountingRenderer()
    yield r
    r.close()


@pytest.fixture(scope="module")
def cornell():
    return load_scene("cornell", size=SIZE)


def _get(scene, cache, renderer, **kw):
    args = {"spp": SPP, "seed": 0, **kw}
    return get_reference(scene, cache_dir=cache, renderer=renderer, **args)


def test_second_call_is_a_hit_without_rendering(cornell, reference_cache, renderer):
    n0 = renderer.calls
    f1, p1, hit1 = _get(cornell, reference_cache, renderer)
    f2, p2, hit2 = _get(cornell, reference_cache, renderer)
    assert (hit1, hit2) == (False, True)
    assert renderer.calls == n0 + 1
    assert p1["key"] == p2["key"]
    for c in ("direct", "indirect", "total"):
        np.testing.assert_array_equal(f1.images[c], f2.images[c])  # EXR float32 round trip is lossless
        for h in (0, 1):
            np.testing.assert_array_equal(f1.aux["halves"][c][h], f2.aux["halves"][c][h])
    assert f2.aux["spp_halves"] == (2, 2) and f2.device == p1["variant"]
    # provenance: inputs, versions, timing and the hash of every EXR
    assert p2["scene"] == "cornell" and p2["spp"] == SPP and p2["seed"] == 0
    assert p2["content_hash"] == cornell.content_hash()
    assert {"mitsuba", "drjit"} <= set(p2["versions"]) and p2["seconds"] > 0
    assert len(p2["files"]) == 9 and all(len(h) == 64 for h in p2["files"].values())
    # atomic write: only the finished entry is in the cache folder, no temp folders
    assert [p.name for p in reference_cache.iterdir()] == [p1["key"]]


def _variants(scene):
    lit = dataclasses.replace(scene.light, intensity=(4.0, 3.4, 2.5))
    white = scene.materials[0]
    mats = (dataclasses.replace(white, albedo=(0.885809, 0.698859, 0.6664)),) + scene.materials[1:]
    return {
        "spp": (scene, {"spp": SPP + 2}),
        "seed": (scene, {"seed": 1}),
        "resolution": (scene.with_camera(scene.camera.with_size(SIZE[0], SIZE[1] + 2)), {}),
        "light": (scene.with_light(lit), {}),
        "albedo": (dataclasses.replace(scene, materials=mats), {}),
    }


@pytest.mark.parametrize("change", ["spp", "seed", "resolution", "light", "albedo"])
def test_any_input_change_is_a_miss(change, cornell, reference_cache, renderer):
    _get(cornell, reference_cache, renderer)
    scene, kw = _variants(cornell)[change]
    n0 = renderer.calls
    frame, prov, hit = _get(scene, reference_cache, renderer, **kw)
    assert not hit and renderer.calls == n0 + 1
    assert len(list(reference_cache.iterdir())) == 2
    if change == "resolution":
        assert frame.shape == (SIZE[1] + 2, SIZE[0])


def test_key_depends_on_every_input(cornell, mitsuba_variant):
    keys = {reference_key(cornell, spp=SPP, seed=0, variant=mitsuba_variant)[0]}
    for scene, kw in _variants(cornell).values():
        keys.add(reference_key(scene, **{"spp": SPP, "seed": 0, "variant": mitsuba_variant, **kw})[0])
    keys.add(reference_key(cornell, spp=SPP, seed=0, variant="scalar_rgb")[0])
    assert len(keys) == 7


def _corrupt_truncate(entry):
    p = entry / "indirect.exr"
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])


def _corrupt_sidecar_edit(entry):
    side = entry / "provenance.json"
    prov = json.loads(side.read_text())
    prov["files"]["total.exr"] = "0" * 64
    side.write_text(json.dumps(prov))


def _corrupt_sidecar_garbage(entry):
    (entry / "provenance.json").write_text("{not json")


def _corrupt_missing_half(entry):
    (entry / "half1.direct.exr").unlink()


def _corrupt_same_size_bytes(entry):
    p = entry / "direct.exr"
    b = bytearray(p.read_bytes())
    b[-10] ^= 0xFF
    p.write_bytes(bytes(b))


@pytest.mark.parametrize("corrupt", [_corrupt_truncate, _corrupt_sidecar_edit, _corrupt_sidecar_garbage,
                                     _corrupt_missing_half, _corrupt_same_size_bytes],
                         ids=["truncated-exr", "sidecar-hash-edited", "sidecar-garbage", "missing-half",
                              "flipped-byte"])
def test_corrupt_entry_is_detected_and_rerendered(corrupt, cornell, reference_cache, renderer):
    f1, p1, _ = _get(cornell, reference_cache, renderer)
    entry = reference_cache / p1["key"]
    corrupt(entry)
    with pytest.raises(ReferenceCacheError):
        load_entry(entry, key=p1["key"])
    n0 = renderer.calls
    f2, p2, hit = _get(cornell, reference_cache, renderer)
    assert not hit and renderer.calls == n0 + 1
    np.testing.assert_array_equal(f1.images["total"], f2.images["total"])  # same seed, same image
    load_entry(entry, key=p1["key"])  # the new entry verifies
    assert _get(cornell, reference_cache, renderer)[2]


def test_entry_for_another_key_is_rejected(cornell, reference_cache, renderer):
    _, p, _ = _get(cornell, reference_cache, renderer)
    with pytest.raises(ReferenceCacheError, match="expected"):
        load_entry(reference_cache / p["key"], key="f" * 64)


def test_cache_root_from_environment(tmp_path, monkeypatch):
    monkeypatch.setenv("LRSM_CACHE", str(tmp_path / "c"))
    assert default_cache_dir() == tmp_path / "c" / "references"
    monkeypatch.delenv("LRSM_CACHE")
    assert default_cache_dir().parts[-3:] == (".cache", "lrsm", "references")


def test_default_cache_dir_used_without_parameter(cornell, reference_cache, renderer):
    _, p, hit = get_reference(cornell, spp=SPP, seed=0, renderer=renderer)
    assert not hit and (reference_cache / p["key"] / "provenance.json").is_file()


def test_no_cache_neither_reads_nor_writes(cornell, reference_cache, renderer):
    _, _, hit = _get(cornell, reference_cache, renderer, use_cache=False)
    assert not hit and not reference_cache.exists()


def test_cache_path_that_is_a_file_is_an_error(cornell, tmp_path, renderer):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ReferenceCacheError, match="not a folder"):
        _get(cornell, f, renderer)


def test_cli_reference_writes_outputs_and_hits_the_cache(tmp_path, reference_cache, capsys):
    from harness.cli import main
    from harness.imageio import read_exr

    out = tmp_path / "out"
    argv = ["reference", "--scene", "cornell", "--spp", "4", "--size", "16x12", "--seed", "2", "--out", str(out)]
    assert main(argv) == 0
    names = {p.name for p in out.iterdir()}
    assert names == ({f"{c}.{e}" for c in ("direct", "indirect", "total") for e in ("exr", "png")}
                     | {f"half{h}.{c}.exr" for h in (0, 1) for c in ("direct", "indirect", "total")}
                     | {"provenance.json"})     # the halves give `lrsm compare` its noise floors
    assert read_exr(out / "total.exr").shape == (12, 16, 3)
    prov = json.loads((out / "provenance.json").read_text())
    assert prov["spp"] == 4 and prov["seed"] == 2 and prov["resolution"] == [16, 12]
    assert "rendered" in capsys.readouterr().err
    assert main(argv) == 0
    assert "from cache" in capsys.readouterr().err
    assert main(["reference", "--scene", "cornel", "--out", str(out)]) == 2
    assert "did you mean 'cornell'" in capsys.readouterr().err
