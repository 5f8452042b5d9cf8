"""``lrsm scenes``: list the shipped scenes."""
from __future__ import annotations

from scenes.loader import shipped_scenes
import tomllib


def add_parser(sub):
    p = sub.add_parser("scenes", help="list the shipped scenes", description="List the shipped scenes with their description.")
    return p


def run(args) -> int:
    for name, path in shipped_scenes().items():
        data = tomllib.loads(path.read_text())
        print(f"{name:16s} {data.get('description', '')}  [{path}]")
    return 0
