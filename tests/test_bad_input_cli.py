"""Bad input to the CLI gets one clear line naming the path or key and the fix, exit 2 (3 for a refused
write), never a traceback: output folders that cannot be created, --hdr-flip ranges, missing scene
files, a technique's wrong-shaped indirect image; and written files/folders get the usual modes."""
from __future__ import annotations

import errno
import os
import stat
import textwrap
from pathlib import Path

import numpy as np
import pytest

from harness.cli import main
from harness.imageio import write_exr
from scenes.errors import ConfigError

TINY = "48x27"
PROC_OK = Path("/proc/self").is_dir() and Path("/proc").resolve() == Path("/proc")
needs_proc = pytest.mark.skipif(not PROC_OK, reason="needs Linux /proc, which takes no new folders")


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def _umask() -> int:
    m = os.umask(0)
    os.umask(m)
    return m


@pytest.fixture
def exr_pair(tmp_path):
    rng = np.random.default_rng(1)
    a = (0.2 + 0.5 * rng.random((27, 48, 3))).astype(np.float32)
    write_exr(tmp_path / "ref.exr", a)
    write_exr(tmp_path / "test.exr", (a * 1.05).astype(np.float32))
    return tmp_path / "ref.exr", tmp_path / "test.exr"


def _run_config(tmp_path: Path, scene: str = "cornell") -> Path:
    cfg = tmp_path / "cfg" / "run.toml"
    cfg.parent.mkdir(parents=True, exist_ok=True)
    cfg.write_text(f'name = "bad"\nsize = [48, 27]\n[reference]\nspp = 16\n[equal_quality]\nenabled = false\n'
                   f'[[scenes]]\nname = "{scene}"\n[renderers.direct]\n')
    return cfg


# -- 1. output folders that cannot be created ------------------------------------------------------------

@needs_proc
def test_run_out_in_proc_is_exit_2_naming_the_folder_and_out(tmp_path, capsys):
    assert main(["run", str(_run_config(tmp_path)), "--out", "/proc/lrsm-probe-out", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "/proc/lrsm-probe-out" in err and "cannot create the folder" in err, err
    assert "fix:" in err and "Traceback" not in err


@needs_proc
def test_run_lock_in_proc_is_a_config_error(tmp_path):
    from harness.batch.lock import run_lock

    with pytest.raises(ConfigError, match=r"/proc/lrsm-probe-lock/r: .*\(/proc takes no new folders\)"):
        with run_lock(Path("/proc/lrsm-probe-lock/r")):
            pass


@needs_proc
def test_compare_maps_in_proc_is_exit_2_naming_maps(exr_pair, capsys):
    ref, tst = exr_pair
    assert main(["compare", str(ref), str(tst), "--no-flip", "--maps", "/proc/lrsm-maps-x"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("lrsm compare: error: --maps: cannot create the folder /proc/lrsm-maps-x"), err
    assert "with --maps" in err and "--out" not in err


@pytest.mark.parametrize("below", ["", "sub"])
def test_compare_maps_that_is_a_file_is_exit_2(exr_pair, tmp_path, capsys, below):
    ref, tst = exr_pair
    afile = tmp_path / "afile.toml"
    afile.write_text("x = 1\n")
    target = afile / below if below else afile
    assert main(["compare", str(ref), str(tst), "--no-flip", "--maps", str(target)]) == 2
    err = capsys.readouterr().err
    assert f"--maps: {target} is not a folder ({afile} is a file)" in err, err
    assert afile.read_text() == "x = 1\n"


def test_compare_read_only_maps_folder_names_maps_not_out(exr_pair, tmp_path, capsys, monkeypatch):
    import harness.atomic as atomic

    ref, tst = exr_pair
    maps = tmp_path / "maps"

    def read_only(*a, **kw):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS))

    monkeypatch.setattr(atomic.tempfile, "mkstemp", read_only)
    assert main(["compare", str(ref), str(tst), "--no-flip", "--maps", str(maps)]) == 3
    err = capsys.readouterr().err
    assert str(maps) in err and "read-only" in err and "with --maps" in err, err
    assert "--out" not in err


def test_make_dir_names_the_option_and_the_blocking_file(tmp_path):
    from harness.atomic import make_dir

    (tmp_path / "f").write_text("")
    with pytest.raises(ConfigError) as ei:
        make_dir(tmp_path / "f" / "g", option="--maps")
    assert str(ei.value) == (f"--maps: {tmp_path / 'f' / 'g'} is not a folder ({tmp_path / 'f'} is a file) "
                             "(fix: pass a folder with --maps; it is created if missing)")
    assert ei.value.exit_code == 2


# -- 2. --hdr-flip START STOP ----------------------------------------------------------------------------

def test_compare_hdr_flip_stop_below_start_is_exit_2(exr_pair, capsys):
    ref, tst = exr_pair
    assert main(["compare", str(ref), str(tst), "--no-flip", "--hdr-flip", "3", "1"]) == 2
    err = capsys.readouterr().err
    assert "--hdr-flip: stop_exposure (1) is below start_exposure (3)" in err and "fix: pass start <= stop" in err
    assert "Traceback" not in err


def test_compare_hdr_flip_infinite_is_exit_2(exr_pair, capsys):
    ref, tst = exr_pair
    assert main(["compare", str(ref), str(tst), "--no-flip", "--hdr-flip", "0", "inf"]) == 2
    assert "START and STOP must be finite" in capsys.readouterr().err


# -- 4. a scene path that names no file ------------------------------------------------------------------

def test_run_config_with_a_missing_scene_file_says_not_found_and_where(tmp_path):
    from harness.batch import load_run_config

    cfg = _run_config(tmp_path, scene="../bads/missing.toml")
    with pytest.raises(ConfigError) as ei:
        load_run_config(cfg)
    msg = str(ei.value)
    assert ei.value.key == "scenes[0].name"
    assert f"scene file '../bads/missing.toml' not found (looked for {tmp_path / 'bads' / 'missing.toml'})" in msg
    assert "unknown scene" not in msg and "relative path is taken from the run config's folder" in msg
    assert "fix: check the path, or use a shipped scene: " in msg and "cornell" in msg


@pytest.mark.parametrize("name", ["nowhere/missing.toml", "nowhere/missing", "missing.toml", "gone.glb"])
def test_render_with_a_missing_scene_file_says_not_found(tmp_path, capsys, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    assert main(["render", "--scene", name, "--size", TINY, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"scene file '{name}' not found (looked for {tmp_path / name})" in err, err
    assert "unknown scene" not in err and not (tmp_path / "out").exists()


def test_unknown_scene_name_without_a_path_still_suggests(tmp_path, capsys):
    assert main(["render", "--scene", "cornel", "--size", TINY, "--out", str(tmp_path / "out")]) == 2
    assert "unknown scene 'cornel'; did you mean 'cornell'?" in capsys.readouterr().err


# -- 6. help texts from the registries, report on a file, file modes, wrong-shaped technique output --------

def test_reference_help_lists_every_shipped_scene(capsys):
    from scenes.loader import shipped_scenes

    with pytest.raises(SystemExit):
        main(["reference", "--help"])
    out = " ".join(capsys.readouterr().out.split()).replace("- ", "-")  # undo argparse's line wrapping
    for name in shipped_scenes():
        assert name in out, name
    assert "leak-window" in out


def test_render_help_lists_every_builtin_preset(capsys):
    with pytest.raises(SystemExit):
        main(["render", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "(lrsm: paper, occlusion, cones16; rsm: paper)" in out, out


def test_report_on_a_file_says_it_is_a_file(tmp_path, capsys):
    f = tmp_path / "ok.toml"
    f.write_text('name = "x"\n')
    assert main(["report", str(f)]) == 2
    err = capsys.readouterr().err
    assert f"{f}: is a file, not a run folder" in err and "run folder not found" not in err, err


def test_atomic_writes_and_temp_folders_get_the_usual_modes(tmp_path):
    from harness.atomic import make_temp_dir, write_text

    write_text(tmp_path / "a" / "f.txt", "x")
    assert _mode(tmp_path / "a" / "f.txt") == 0o666 & ~_umask()
    assert _mode(make_temp_dir(tmp_path, prefix=".t.")) == 0o777 & ~_umask()


def test_reference_cache_entry_folder_gets_the_usual_mode(tmp_path, reference_cache):
    from harness.references import get_reference
    from scenes import load_scene

    scene = load_scene("cornell", size=(16, 9))
    _, prov, hit = get_reference(scene, spp=4, seed=0, cache_dir=reference_cache)
    assert not hit
    entry = reference_cache / prov["key"]
    assert _mode(entry) == 0o777 & ~_umask()
    assert all(_mode(p) == 0o666 & ~_umask() for p in entry.iterdir())


def test_lrsm_debug_views_get_the_usual_mode(tmp_path):
    out = tmp_path / "out"
    assert main(["render", "--scene", "cornell", "--renderer", "lrsm", "--size", TINY, "--out", str(out),
                 "--debug", "debug"]) == 0
    files = sorted((out / "debug").iterdir())
    assert any(p.name == "indirect.png" for p in files) and any(p.name == "layers.txt" for p in files)
    assert {p.name: _mode(p) for p in files} == {p.name: 0o666 & ~_umask() for p in files}


@pytest.fixture
def wrong_shape_technique(tmp_path, monkeypatch):
    (tmp_path / "lrsm_test_wrong_shape.py").write_text(textwrap.dedent('''
        from typing import ClassVar
        import numpy as np
        from renderers.gl.base import GLRenderer

        class WrongShape(GLRenderer):
            name: ClassVar[str] = "wrongshape"

            def _indirect(self, inputs):
                return np.zeros((inputs.camera.height, inputs.camera.width + 1, 3), np.float32)
    '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    return "lrsm_test_wrong_shape:WrongShape"


def test_render_technique_with_a_wrong_shape_is_exit_2(wrong_shape_technique, tmp_path, capsys):
    assert main(["render", "--scene", "cornell", "--renderer", wrong_shape_technique, "--size", TINY,
                 "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert ("renderer 'wrongshape': _indirect returned an indirect image of shape (27, 49, 3), "
            "expected (27, 48, 3)") in err, err
    assert not (tmp_path / "out" / "total.exr").exists()


def test_every_command_with_a_reference_cache_takes_cache_dir():
    """One name for one thing: parity called its cache option --cache while run, reference, bench and tune say
    --cache-dir (the old spelling still works)."""
    from harness.cli import build_parser

    parser, _ = build_parser()
    for argv in (["parity", "--scene", "cornell", "--cache-dir", "/tmp/c"], ["parity", "--scene", "cornell", "--cache", "/tmp/c"],
                 ["run", "--cache-dir", "/tmp/c"], ["reference", "--scene", "cornell", "--out", "/tmp/o", "--cache-dir", "/tmp/c"]):
        args = parser.parse_args(argv)
        assert str(getattr(args, "cache", None) or getattr(args, "cache_dir", None)) == "/tmp/c", argv
