"""docs/SCENES.md's tutorial "Evaluate your own scene" works as written: its TOML blocks and commands,
taken from the document itself, on a camera-less, light-less glTF written here (sizes made tiny)."""
from __future__ import annotations

import re
import shlex
from pathlib import Path

import pandas as pd

from gltf_factory import write_room
from harness.cli import main

DOC = Path(__file__).resolve().parent.parent / "docs" / "SCENES.md"
TINY = ["--size", "48x27"]


def _tutorial() -> tuple[list[str], list[str]]:
    text = DOC.read_text()
    section = text[text.index("## Evaluate your own scene"):]
    tomls = re.findall(r"```toml\n(.*?)```", section, re.S)
    cmds = [ln.split("#")[0].strip() for block in re.findall(r"```sh\n(.*?)```", section, re.S)
            for ln in block.splitlines() if ln.strip().startswith("lrsm ")]
    return tomls, cmds


def test_tutorial_commands_run_as_written(tmp_path, reference_cache, monkeypatch, capsys):
    tomls, cmds = _tutorial()
    assert len(tomls) == 2 and [c.split()[1] for c in cmds] == ["inspect", "inspect", "parity", "run", "report"]
    write_room(tmp_path / "my-model.glb", camera=False, light=None)
    (tmp_path / "my-scene.toml").write_text(tomls[0])
    (tmp_path / "my-run.toml").write_text(tomls[1])
    monkeypatch.chdir(tmp_path)
    # 1: the bare file has no camera: the message says what to do (exit 2)
    assert main(shlex.split(cmds[0])[1:]) == 2
    assert "write a scene TOML with a [camera] table" in capsys.readouterr().err
    # 2-5 as written (spp and configs included), only the image size made small for the test machine
    # (parity at 96x54: at 48x27 a few edge pixels decide the image mean)
    for cmd, extra in zip(cmds[1:], (TINY, ["--size", "96x54"], TINY + ["--no-progress"], [])):
        argv = shlex.split(cmd)[1:] + extra
        assert main(argv) == 0, (cmd, capsys.readouterr().err)
    assert (tmp_path / "preview.png").is_file()
    df = pd.read_parquet(tmp_path / "reports" / "my-scene" / "results.parquet")
    assert set(df["renderer"]) == {"direct", "lrsm", "rsm", "vct"} and (df["width"] == 48).all()
    assert (tmp_path / "reports" / "my-scene" / "index.html").is_file()
