"""``lrsm gate``: the CI regression gate (fixed suite vs committed references and reviewed baselines).

Exit status: 0 when every check holds, 1 when any metric regressed (or a job failed), 2 on a usage or
environment error (bad suite, stale or missing reference, missing asset).
"""
from __future__ import annotations

import functools
import sys
from pathlib import Path

from harness.gate.verdict import format_value

from .common import parse_sets

__all__ = ["add_parser", "run", "format_table", "GateFailure"]

from scenes.errors import ConfigError, LrsmError


class GateFailure(LrsmError):
    """The gate ran and at least one check failed."""

    exit_code = 1


def add_parser(sub):
    p = sub.add_parser(
        "gate",
        help="CI regression gate: run the fixed suite against committed references and baselines",
        description="Run a small fixed suite (scenes x techniques at the paper's configuration, plus direct-only "
        "as the cost unit) against COMMITTED Mitsuba references and the reviewed baseline file, and print one "
        "table (job, metric, baseline, measured, tolerance, verdict; failures first). Exit 0 if all checks hold, "
        "1 if any regresses, 2 on a usage or environment error. Jobs are named <scene>/<renderer>.",
    )
    p.add_argument("suite", type=Path, metavar="SUITE.toml", help="the gate suite (e.g. gate/suite.toml)")
    p.add_argument("--update", action="store_true",
                   help="rewrite the baseline file from this run (tolerances from the suite) and print the diff")
    p.add_argument("--rebuild-references", action="store_true",
                   help="re-render the committed Mitsuba references of the suite's scenes (then run the gate)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output root; the run folder <DIR>/<suite name> is replaced on every run (default: reports/gate)")
    p.add_argument("--set", action="append", default=[], metavar="RENDERER.KNOB=VALUE",
                   help="override a renderer knob of the suite, e.g. --set lrsm.occlusion=false (jobs keep their "
                   "names and are judged against the unchanged baselines)")
    p.add_argument("--only", action="append", default=[], metavar="GLOB",
                   help="run only jobs whose name matches, e.g. --only 'cornell/*' (repeatable)")
    p.add_argument("--timing-repeats", type=int, default=None, metavar="N",
                   help="timed rounds per scene instead of the suite's gate.timing_repeats (quick checks; the cost "
                   "baselines were measured with the suite's value, so fewer repeats make cost verdicts noisier)")
    p.add_argument("--no-report", action="store_true", help="do not write the HTML report")
    return p


_fmt = functools.partial(format_value, missing="-")


def format_table(checks) -> str:
    """The gate table as fixed-width text (rows in the given order)."""
    head = ("job", "metric", "baseline", "measured", "tolerance", "verdict")
    rows = [(c.job, c.metric, _fmt(c.baseline), _fmt(c.measured),
             c.tolerance.describe() if c.tolerance else "-", c.verdict) for c in checks]
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(head)]
    line = lambda r: "  ".join(str(x).ljust(w) for x, w in zip(r, widths)).rstrip()  # noqa: E731
    out = [line(head), line(tuple("-" * w for w in widths))]
    out += [line(r) for r in rows]
    return "\n".join(out)


def _progress(event: str, info: dict) -> None:
    if event == "warning":
        print(f"lrsm gate: warning: {info['message']}", file=sys.stderr)
    elif event == "reference":
        print(f"lrsm gate: rebuilt reference of {info['scene']} ({info['seconds']:.1f} s)", file=sys.stderr)
    elif event == "sample":
        print(f"lrsm gate: reference sample of {info['scene']} agrees ({info['seconds']:.1f} s): {info['summary']}",
              file=sys.stderr)
    elif event == "retime":
        print(f"lrsm gate: {', '.join(info['jobs'])}: cost outside its tolerance; re-timing {info['scene']} "
              f"with {info['rounds']} fresh rounds (those are judged)", file=sys.stderr)
    elif event == "job" and info.get("error"):
        print(f"lrsm gate: job {info['job']} failed: {info['error']}", file=sys.stderr)


def run(args) -> int:
    from harness.gate.run import DEFAULT_OUT, run_gate
    from harness.gate.suite import load_suite

    if args.update and args.set:
        raise ConfigError("--update", None, "refusing to record baselines of a --set variant the suite does not run",
                          "change the knobs in the suite file instead, then run --update")
    suite = load_suite(args.suite, sets=parse_sets(args.set), only=args.only, timing_repeats=args.timing_repeats)
    from harness.confine import check_output_root

    check_output_root(Path(args.out or DEFAULT_OUT))
    if not args.update and not Path(suite.baselines).is_file():  # a misspelt name must not mean "no baselines"
        raise ConfigError(str(suite.file), "gate.baselines", f"baseline file {suite.baselines} not found",
                          f"check the name in {suite.file}, or record the baselines with "
                          f"`lrsm gate {args.suite} --update`")
    result = run_gate(suite, out_dir=args.out or DEFAULT_OUT, update=args.update,
                      rebuild_references=args.rebuild_references, progress=_progress)
    print(format_table(result.checks))
    for name, err in sorted(result.job_errors.items()):
        print(f"job {name} failed: {err}")
    for name, r in sorted(result.retimed.items()):
        print(f"re-timed {name}: {suite.cost_metric} {_fmt(r['first'])} over {r['rounds_first']} rounds, "
              f"judged {_fmt(r['judged'])} over {r['rounds_judged']} fresh rounds")
    if result.machine:
        print(f"machine factor {_fmt(result.machine['factor'])}: the median of measured / baseline over "
              f"{result.machine['jobs']} cost ratios; each ratio above was judged after dividing by it"
              + (" and by its scene's factor" if result.machine.get("scenes") else ""))
        for scene, sf in result.machine.get("scenes", {}).items():
            print(f"scene factor {scene} {_fmt(sf['factor'])}: the median of its {sf['jobs']} shifts / the machine "
                  "factor (its cost unit's frame moved by this much)")
    n_fail = len(result.failed)
    if not args.no_report:
        from harness.gate.html import write_gate_page

        try:
            from harness.report import write_report
        except ImportError:
            index = None
        else:
            index = write_report(result.run_dir)
        page = write_gate_page(result, suite_file=suite.file, baselines=suite.baselines, report_index=index)
        print(f"report: {page}" + (f" (quality report: {index})" if index is not None else ""))
    print(f"run folder: {result.run_dir}")
    if args.update:
        print(result.diff if result.diff else f"{suite.baselines}: unchanged")
        print(f"baselines {'written' if result.updated else 'unchanged'}: {suite.baselines} "
              f"({len(result.checks)} checks; review the diff before committing)")
        return 0
    if not result.passed:
        bad = sorted({f"{c.job} {c.metric}" for c in result.failed})
        print(f"GATE FAILED: {n_fail} of {len(result.checks)} checks failed"
              + (f", {len(result.job_errors)} jobs raised" if result.job_errors else "")
              + f" in {result.seconds:.0f} s: " + "; ".join(bad[:10]) + (" ..." if len(bad) > 10 else ""))
        return GateFailure.exit_code
    from harness.gate.verdict import NOT_COMPARABLE

    skipped = sum(c.verdict == NOT_COMPARABLE for c in result.checks)
    print(f"gate passed: {len(result.checks)} checks in {result.seconds:.0f} s"
          + (f" ({skipped} cost checks not comparable on this machine, not judged: see the warning above)"
             if skipped else ""))
    return 0
