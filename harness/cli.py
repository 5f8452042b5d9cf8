"""``lrsm`` command line.  Each subcommand lives in ``harness/commands/<name>.py``
and exposes ``add_parser(subparsers)`` and ``run(args) -> int``.

The CLI is the only place that prints errors: library code raises
:class:`~scenes.errors.LrsmError` and this module formats it (exit status 2 for
usage and environment errors, 1 for a failed check such as a gate regression,
3 when the file system refuses a write: full, read-only or not permitted).
"""
from __future__ import annotations

import argparse
import importlib
import sys

from scenes.errors import LrsmError

__all__ = ["main", "build_parser", "EXIT_CODES"]

#: exit statuses, shown by --help
EXIT_CODES = ("exit status: 0 success; 1 a failed check (gate regression, failed jobs, report error); "
              "2 bad input, usage or environment (the message names the file, the key and the fix); "
              "3 the file system refused a write (no space left, read-only, permission denied: the message "
              "names the path; free space or choose another --out, then rerun to resume); 130 interrupted.")

#: subcommand modules, in --help order
COMMANDS = ["scenes", "inspect", "reference", "render", "parity", "run", "tune", "report", "gate", "bench",
            "compare"]


def build_parser() -> tuple[argparse.ArgumentParser, dict]:
    p = argparse.ArgumentParser(
        prog="lrsm",
        description="Validation harness for real-time indirect lighting (layered reflective shadow maps) "
        "against a Mitsuba 3 one-bounce reference.",
        epilog=EXIT_CODES,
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
    import warnings

    def show(message, category, filename, lineno, file=None, line=None):  # one line, no source excerpt
        print(f"lrsm {args.command}: warning: {message}", file=sys.stderr)

    previous, warnings.showwarning = warnings.showwarning, show
    try:
        return int(handlers[args.command](args) or 0)
    except LrsmError as exc:
        print(f"lrsm {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except OSError as exc:  # a write refused by the file system outside harness.atomic (mkdir, a library)
        from harness.atomic import disk_error

        err = disk_error(exc, exc.filename or "?") if exc.errno is not None else None
        if err is None:
            raise
        print(f"lrsm {args.command}: error: {err}", file=sys.stderr)
        return err.exit_code
    except KeyboardInterrupt:
        print(f"lrsm {args.command}: interrupted; finished work is kept", file=sys.stderr)
        return 130
    finally:
        warnings.showwarning = previous


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
