"""Argument helpers shared by subcommands."""
from __future__ import annotations

import argparse
import re

from scenes.errors import ConfigError

__all__ = ["parse_size", "add_size_arg", "parse_sets"]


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


def parse_sets(items: list[str] | None) -> dict:
    """``["cones=16", "layers=3"]`` -> ``{"cones": "16", "layers": "3"}`` (typed later by the config)."""
    out = {}
    for it in items or []:
        if "=" not in it:
            raise ConfigError("--set", it, "expected KEY=VALUE", "e.g. --set cones=16")
        k, v = it.split("=", 1)
        out[k.strip()] = v.strip()
    return out
