"""Argument helpers shared by subcommands."""
from __future__ import annotations

import argparse
import re

from scenes.errors import ConfigError

__all__ = ["parse_size", "add_size_arg", "parse_sets", "parse_camera", "add_camera_arg"]


def parse_size(text: str) -> tuple[int, int]:
    """``"320x240"`` -> ``(320, 240)``; rejects zero/negative sizes and sides above ``scenes.loader.MAX_SIZE``."""
    m = re.fullmatch(r"\s*(-?\d+)\s*[xX]\s*(-?\d+)\s*", text or "")
    if not m:
        raise argparse.ArgumentTypeError(f"size must look like WIDTHxHEIGHT (e.g. 320x240), got {text!r}")
    w, h = int(m.group(1)), int(m.group(2))
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"size {w}x{h} must be positive")
    from scenes.loader import MAX_SIZE

    if w > MAX_SIZE or h > MAX_SIZE:
        raise argparse.ArgumentTypeError(f"size {w}x{h} is above the largest accepted side {MAX_SIZE} "
                                         f"(give at most {MAX_SIZE}x{MAX_SIZE})")
    return w, h


def add_size_arg(p: argparse.ArgumentParser, default=None) -> None:
    p.add_argument("--size", type=parse_size, default=default, metavar="WxH",
                   help="image size, overrides the scene's camera resolution (e.g. 320x240)")


def parse_camera(text: str) -> dict:
    """``"0,1.5,6:0,1,0:60"`` -> ``{"position": [0, 1.5, 6], "target": [0, 1, 0], "fov": 60}``.

    POSITION:TARGET:FOV (horizontal degrees), optionally :UP as a fourth part.  Values are checked by
    the scene loader's rules for a ``[camera]`` table (:func:`scenes.loader.check_view`) here, so the
    error names ``--camera``, not the scene file.
    """
    from scenes.errors import ConfigError
    from scenes.loader import check_view

    parts = (text or "").split(":")
    if len(parts) not in (3, 4):
        raise argparse.ArgumentTypeError(f"camera must look like X,Y,Z:X,Y,Z:FOV[:UPX,UPY,UPZ], got {text!r}")
    try:
        vec = [[float(c) for c in parts[i].split(",")] for i in (0, 1)]
        fov = float(parts[2])
        up = [float(c) for c in parts[3].split(",")] if len(parts) == 4 else None
    except ValueError:
        raise argparse.ArgumentTypeError(f"camera values must be numbers, got {text!r}") from None
    if any(len(v) != 3 for v in vec + ([up] if up else [])):
        raise argparse.ArgumentTypeError(f"camera position, target and up need 3 numbers each, got {text!r}")
    out = {"position": vec[0], "target": vec[1], "fov": fov}
    if up:
        out["up"] = up
    try:
        return check_view(out, source="--camera", key="camera")
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: key '{exc.key}': {exc.message}"
                                         + (f" (fix: {exc.fix})" if exc.fix else "")) from None


def add_camera_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--camera", type=parse_camera, default=None, metavar="POS:TARGET:FOV",
                   help="camera replacing the scene's (needed by a glTF file without one), e.g. "
                   "0,1.5,6:0,1,0:60 = position : look-at point : horizontal fov in degrees [: up]")


def parse_sets(items: list[str] | None) -> dict:
    """``["cones=16", "layers=3"]`` -> ``{"cones": "16", "layers": "3"}`` (typed later by the config)."""
    out = {}
    for it in items or []:
        if "=" not in it:
            raise ConfigError("--set", it, "expected KEY=VALUE", "e.g. --set cones=16")
        k, v = it.split("=", 1)
        out[k.strip()] = v.strip()
    return out
