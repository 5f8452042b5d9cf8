"""``gate.html``: the gate's table as a page, failing rows first, with the failing jobs' images.

It sits in the gate run folder beside the quality report of :mod:`harness.report` (``index.html``,
which it links to when present); images are relative links into the run folder, so the page opens
from the file system.
"""
from __future__ import annotations

import functools
from pathlib import Path

from harness.atomic import write_text
from harness.gate.suite import MACHINE_JOB, MACHINE_METRIC
from harness.gate.verdict import format_value

__all__ = ["write_gate_page", "GATE_PAGE", "TEMPLATE"]

GATE_PAGE = "gate.html"
TEMPLATE = Path(__file__).resolve().parent / "templates" / "gate.html"


_fmt = functools.partial(format_value, missing="–")


def write_gate_page(result, *, suite_file: Path, baselines: Path, report_index: Path | None = None) -> Path:
    """Write ``<run_dir>/gate.html`` for a :class:`~harness.gate.run.GateResult`; return its path."""
    import jinja2

    from harness.batch.store import safe_name

    run_dir = Path(result.run_dir)
    rows = []
    for c in result.checks:  # already failures first
        job_id = result.job_ids.get(c.job)
        page = run_dir / "report" / "jobs" / f"{safe_name(job_id)}.html" if job_id else None
        rows.append({"job": c.job, "metric": c.metric, "baseline": _fmt(c.baseline), "measured": _fmt(c.measured),
                     "tolerance": c.tolerance.describe() if c.tolerance else "–", "verdict": c.verdict,
                     "cls": "fail" if c.failed else ("improved" if c.verdict == "improved" else ""),
                     "href": str(page.relative_to(run_dir)) if page is not None and page.is_file() else None})
    failing = []
    for job in sorted({c.job for c in result.checks if c.failed}):
        job_id = result.job_ids.get(job)
        scene_key = result.scene_keys.get(job)
        images = []
        if scene_key:
            for comp in ("total", "indirect"):
                ref = run_dir / "references" / safe_name(scene_key) / f"{comp}.png"
                if ref.is_file():
                    images.append((f"reference {comp}", str(ref.relative_to(run_dir))))
        if job_id:
            for comp in ("total", "indirect"):
                img = run_dir / "jobs" / safe_name(job_id) / f"{comp}.png"
                if img.is_file():
                    images.append((f"{job} {comp}", str(img.relative_to(run_dir))))
            sig = run_dir / "jobs" / safe_name(job_id) / "maps" / "total.signed_error.png"
            if sig.is_file():
                images.append(("total signed error", str(sig.relative_to(run_dir))))
        failing.append({"job": job, "metrics": ", ".join(sorted(c.metric for c in result.checks
                                                                 if c.job == job and c.failed)),
                        "images": images})
    env = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined)
    html = env.from_string(TEMPLATE.read_text(encoding="utf-8")).render(
        passed=result.passed, checks=result.checks, n_failed=len(result.failed), job_errors=result.job_errors,
        seconds=result.seconds, suite=str(suite_file), baselines=str(baselines), warnings=result.warnings,
        report=(str(Path(report_index).resolve().relative_to(run_dir.resolve()))
                if report_index is not None else None),
        rows=rows, failing=failing,
        retimed=[{"job": name, "first": _fmt(r["first"]), "rounds_first": r["rounds_first"],
                  "judged": _fmt(r["judged"]),
                  "rounds_judged": r["rounds_judged"]} for name, r in sorted(result.retimed.items())],
        machine=({"factor": _fmt(result.machine["factor"]), "jobs": result.machine["jobs"], "job": MACHINE_JOB,
                  "metric": MACHINE_METRIC, "cost_metric": result.machine["cost_metric"],
                  "scenes": [{"scene": sc, "factor": _fmt(sf["factor"]), "jobs": sf["jobs"]}
                             for sc, sf in result.machine.get("scenes", {}).items()]} if result.machine else None))
    out = run_dir / GATE_PAGE
    write_text(out, html)
    return out
