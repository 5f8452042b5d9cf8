"""``lrsm`` command line.  Each subcommand lives in ``harness/commands/<name>.py``
and exposes ``add_parser(subparsers)`` and ``run(args) -> int``.

The CLI is the only place that prints errors: library code raises
:class:`~scenes.errors.LrsmError` and this module formats it (exit status 2 for
usage and environment errors, 1 for a failed check such as a gate regression).
"""
from __future__ import annotations

import argparse
import importlib
import sys

from scenes.errors import LrsmError

__all__ = ["main", "build_parser"]

#: subcommand modules, in --help order
COMMANDS = ["scenes", "reference", "render", "parity", "run", "report", "gate", "bench", "compare"]


def build_parser() -> tuple[argparse.ArgumentParser, dict]:
    p = argparse.ArgumentParser(
        prog="lrsm",
        description="Validation harness for real-time indirect lighting (layered reflective shadow maps) "
        "against a Mitsuba 3 one-bounce reference.",
    )
    p.add_argument("--assets", action="append", default=[], metavar="DIR",
                   help="extra folder to search for scene assets (before $LRSM_ASSETS and ../shared/assets)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    handlers = {}
    for name in COMMANDS:
        try:
            mod = importlib.import_module(f"harness.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"harness.commands.{name}":
                continue  # command not built yet
            raise
        mod.add_parser(sub)
        handlers[name] = mod.run
    return p, handlers


def main(argv: list[str] | None = None) -> int:
    parser, handlers = build_parser()
    args = parser.parse_args(argv)
    if not args.command:
        parser.print_help()
        return 2
    from scenes.assets import set_extra_asset_dirs

    set_extra_asset_dirs(args.assets)
    try:
        return int(handlers[args.command](args) or 0)
    except LrsmError as exc:
        print(f"lrsm {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"lrsm {args.command}: interrupted; finished work is kept", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
