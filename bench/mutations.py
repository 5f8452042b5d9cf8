"""The gate's mutation suite: plant each defect of ``gate/mutations/*.toml`` in a copy of the tree, run the gate.

For every spec (format: ``gate/mutations/README.md``) and, first, for the unmodified tree (twice):

1. copy the working tree (``git ls-files --cached --others --exclude-standard``: tracked and untracked,
   not ignored) to a temporary folder;
2. apply the spec's text edits to the copy (an edit whose ``old`` text is not found exactly once makes
   the defect "not applied": the spec must be updated, it is never silently skipped);
3. run ``lrsm gate <copy>/gate/suite.toml`` in the copy (``PYTHONPATH`` = the copy, the spec's
   ``prelude`` executed first in the same process), output under the temporary folder;
4. read the verdicts: the failing checks from ``gate.json``, or, when the gate refused a committed
   reference, ``reference.scene_hash`` / ``reference.fingerprint`` / ``reference.sample`` from its message.

A defect is **caught** when the gate exits 1 and one of its ``expect``ed metrics fails on a job matching
``jobs``; exit 1 on other metrics only is "caught (other metric)".  The unmodified tree must pass twice
with identical verdicts.  Prints a Markdown table and writes it (with the run's settings and time) to
``--out`` (default ``docs/GATE_MUTATIONS.md``).

    .venv/bin/python bench/mutations.py                       # all specs, full suite (~1.5 min a spec here)
    .venv/bin/python bench/mutations.py --no-sponza           # without the optional Sponza scene (faster)
    .venv/bin/python bench/mutations.py --only 07 --only 14   # specs whose file name contains 07 or 14
"""
from __future__ import annotations

import argparse
import fnmatch
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

__all__ = ["main", "load_spec", "apply_edits", "run_gate_on_copy", "judge_spec"]

ROOT = Path(__file__).resolve().parent.parent
SPECS = ROOT / "gate" / "mutations"
DEFAULT_OUT = ROOT / "docs" / "GATE_MUTATIONS.md"
#: Seconds one gate run may take before it counts as a failure of the driver.
GATE_TIMEOUT_S = 900

_RUNNER = r"""
import sys
prelude = open(sys.argv[1]).read()
exec(compile(prelude, "<mutation prelude>", "exec"), {"__name__": "__mutation__"})
from harness.cli import main
sys.exit(main(sys.argv[2:]))
"""


class SpecError(Exception):
    """A mutation spec is malformed or its edit does not apply to today's code."""


def load_spec(path: Path) -> dict:
    data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    for k in ("area", "defect", "expect"):
        if k not in data:
            raise SpecError(f"{path}: missing key '{k}'")
    if not data.get("edit") and not data.get("prelude"):
        raise SpecError(f"{path}: neither [[edit]] nor prelude: plants nothing")
    data["name"] = Path(path).stem
    return data


def copy_tree(dst: Path) -> None:
    """The working tree (tracked + untracked, not ignored) into ``dst``."""
    files = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                           capture_output=True, check=True).stdout.decode().split("\0")
    for f in files:
        if not f:
            continue
        src = ROOT / f
        if src.is_file():
            (dst / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / f)


def apply_edits(tree: Path, edits: list[dict]) -> None:
    for e in edits:
        p = tree / e["file"]
        if not p.is_file():
            raise SpecError(f"{e['file']}: no such file in the tree")
        text = p.read_text(encoding="utf-8")
        if "append" in e:
            text += e["append"]
        else:
            n = text.count(e["old"])
            if n != 1:
                raise SpecError(f"{e['file']}: the text to replace occurs {n} times (want 1): {e['old']!r}")
            text = text.replace(e["old"], e["new"])
        p.write_text(text, encoding="utf-8")


def _reference_failures(stderr: str) -> list[tuple[str, str]]:
    """(scene, 'reference.<what>') from a stale/drift message."""
    out = []
    for m in re.finditer(r"reference is stale.*?\(scene '([^']+)'(.*)", stderr):
        scene, rest = m.group(1), m.group(2)
        if "reference sample" in rest:
            out.append((scene, "reference.sample"))
        elif "scene_hash" in rest:
            out.append((scene, "reference.scene_hash"))
        else:
            out.append((scene, "reference.fingerprint"))
    return out


def run_gate_on_copy(tree: Path, out: Path, *, prelude: str = "", no_sponza: bool = False,
                     extra: list[str] | None = None) -> dict:
    """Run the gate in ``tree``; return rc, seconds, failing (job, metric) list, verdicts, stderr tail."""
    pre = out / "prelude.py"
    pre.parent.mkdir(parents=True, exist_ok=True)
    pre.write_text(prelude or "", encoding="utf-8")
    env = dict(os.environ, PYTHONPATH=str(tree))
    if no_sponza:
        empty = out / "no-assets"
        empty.mkdir(exist_ok=True)
        env["LRSM_ASSETS"] = str(empty)  # the copy's ../shared/assets does not exist either
    else:  # the copy lives elsewhere: point it at the checkout's asset search path
        from scenes.assets import search_path

        env["LRSM_ASSETS"] = os.pathsep.join(str(d) for d in search_path() if d.is_dir())
    args = [sys.executable, "-c", _RUNNER, str(pre), "gate", str(tree / "gate" / "suite.toml"),
            "--out", str(out / "gate-out"), "--no-report", *(extra or [])]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(args, cwd=tree, env=env, capture_output=True, text=True, timeout=GATE_TIMEOUT_S)
    except (OSError, subprocess.TimeoutExpired) as exc:  # the interpreter could not start, or the gate hung
        p = subprocess.CompletedProcess(args, -1, "", f"{type(exc).__name__}: {exc}")
    secs = time.perf_counter() - t0
    failing, verdicts = [], {}
    gj = out / "gate-out" / "gate" / "gate.json"
    if gj.is_file():
        summary = json.loads(gj.read_text())
        if summary.get("state") == "finished":
            for c in summary["checks"]:
                verdicts[(c["job"], c["metric"])] = (c["verdict"], c["measured"], c["baseline"], c["tolerance"])
                if c["verdict"].startswith("FAIL"):
                    failing.append((c["job"], c["metric"]))
    failing += [(f"{s}/*", m) for s, m in _reference_failures(p.stderr)]
    return {"rc": p.returncode, "seconds": secs, "failing": failing, "verdicts": verdicts,
            "stderr": p.stderr[-2000:], "stdout": p.stdout[-3000:]}


def judge_spec(spec: dict, res: dict) -> tuple[str, str]:
    """(status, failing metrics text) of one planted defect."""
    jobs = spec.get("jobs") or ["*"]
    hits = sorted({f"{j} {m}" for j, m in res["failing"] if m in spec["expect"]
                   and (j.endswith("/*") or any(fnmatch.fnmatchcase(j, g) for g in jobs))})
    others = sorted({f"{j} {m}" for j, m in res["failing"]} - set(hits))
    if res["rc"] == 1 and hits:
        status = "caught"
    elif res["rc"] == 1 and others:
        status = "caught (other metric)"
    elif res["rc"] == 0:
        status = "MISSED"
    else:
        status = f"error (exit {res['rc']})"
    margins = []
    for j, m in res["failing"]:
        v = res["verdicts"].get((j, m))
        if m in spec["expect"] and v is not None:
            k = _margin(*v[1:])
            if k is not None:
                margins.append((k, f"{j} {m}"))
    if margins:  # show the check that failed by the widest margin first
        best = max(margins)[1]
        hits = [best] + [h for h in hits if h != best]
    shown = hits[:3] + (["..."] if len(hits) > 3 else [])
    text = "; ".join(shown) if hits else "; ".join(others[:4]) or "-"
    n = len(hits) + len(others)
    if margins:
        text += f"; widest: {max(margins)[0]:.3g}x its tolerance"
    return status, f"{text} ({n} failing)" if n else text


def _margin(measured, baseline, tolerance: str):
    """|measured - baseline| / allowed slack, from a check row's tolerance text ("may rise <= 10% + 0.0001")."""
    if not isinstance(measured, (int, float)) or not isinstance(baseline, (int, float)) or not tolerance:
        return None
    rel = sum(float(x) for x in re.findall(r"([0-9.eE+-]+)%", tolerance)) / 100.0
    rest = re.sub(r"[0-9.eE+-]+%", "", tolerance.split("<=", 1)[-1])
    absv = sum(float(x) for x in re.findall(r"[0-9][0-9.eE+-]*", rest))
    slack = absv + rel * abs(baseline)
    return abs(measured - baseline) / slack if slack > 0 else None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", action="append", default=[], help="run specs whose file name contains this")
    ap.add_argument("--no-sponza", action="store_true", help="skip the optional Sponza scene (faster)")
    ap.add_argument("--no-clean", action="store_true", help="skip the two runs of the unmodified tree")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--keep", action="store_true", help="keep the temporary trees")
    args = ap.parse_args(argv)
    specs = [load_spec(p) for p in sorted(SPECS.glob("*.toml"))
             if not args.only or any(o in p.stem for o in args.only)]
    t_all = time.perf_counter()
    rows, clean = [], []
    tmp = Path(tempfile.mkdtemp(prefix="lrsm-mutations-"))
    try:
        if not args.no_clean:
            tree = tmp / "clean" / "tree"
            copy_tree(tree)
            for i in range(2):
                r = run_gate_on_copy(tree, tmp / "clean" / f"run{i}", no_sponza=args.no_sponza)
                clean.append(r)
                print(f"unmodified run {i + 1}: exit {r['rc']}, {r['seconds']:.0f} s, "
                      f"{len(r['failing'])} failing", flush=True)
                if r["rc"] != 0:
                    print(r["stdout"][-1500:], r["stderr"][-1500:], sep="\n")
        for spec in specs:
            tree = tmp / spec["name"] / "tree"
            copy_tree(tree)
            try:
                apply_edits(tree, spec.get("edit", []))
            except SpecError as exc:
                rows.append((spec, "NOT APPLIED", str(exc), 0.0))
                print(f"{spec['name']}: NOT APPLIED: {exc}", flush=True)
                continue
            r = run_gate_on_copy(tree, tmp / spec["name"], prelude=spec.get("prelude", ""), no_sponza=args.no_sponza)
            status, text = judge_spec(spec, r)
            rows.append((spec, status, text, r["seconds"]))
            print(f"{spec['name']}: {status} (exit {r['rc']}, {r['seconds']:.0f} s): {text}", flush=True)
            if status.startswith("error"):
                print(r["stderr"][-1500:])
            if not args.keep:
                shutil.rmtree(tmp / spec["name"], ignore_errors=True)
    finally:
        if not args.keep:
            shutil.rmtree(tmp, ignore_errors=True)
    total = time.perf_counter() - t_all
    caught = sum(1 for _, s, _, _ in rows if s == "caught")
    lines = ["| # | area | planted defect | gate | failing checks (expected metric) | s |", "|---|---|---|---|---|---|"]
    for spec, status, text, secs in rows:
        lines.append(f"| {spec['name'][:2]} | {spec['area']} | {spec['defect']} | {status} | {text} | {secs:.0f} |")
    same = None
    if len(clean) == 2:
        v1 = {k: v[0] for k, v in clean[0]["verdicts"].items()}
        v2 = {k: v[0] for k, v in clean[1]["verdicts"].items()}
        same = v1 == v2
    head = [f"caught {caught} of {len(rows)} planted defects (expected metric failing, exit 1)"
            + (f"; unmodified tree: exit {clean[0]['rc']} and {clean[1]['rc']}, "
               f"{len(clean[0]['verdicts'])} checks, verdicts identical: {same}, "
               f"{clean[0]['seconds']:.0f} s and {clean[1]['seconds']:.0f} s" if len(clean) == 2 else ""),
            f"total {total / 60:.1f} min" + (", without Sponza" if args.no_sponza else ", full suite")]
    table = "\n".join(lines)
    print("\n" + table + "\n\n" + "\n".join(head))
    _write_doc(args.out, table, head, specs_run=len(specs))
    ok = caught == len(rows) and (not clean or (same and all(c["rc"] == 0 for c in clean)))
    return 0 if ok else 1


def _write_doc(path: Path, table: str, head: list[str], *, specs_run: int) -> None:
    from harness.atomic import write_text

    marker_a, marker_b = "<!-- mutations:begin -->", "<!-- mutations:end -->"
    block = f"{marker_a}\n{table}\n\n" + "\n".join(f"- {h}" for h in head) + f"\n{marker_b}"
    if path.is_file() and marker_a in path.read_text():
        old = path.read_text()
        text = old[:old.index(marker_a)] + block + old[old.index(marker_b) + len(marker_b):]
    else:
        text = "# The gate's mutation suite\n\n(generated by `bench/mutations.py`)\n\n" + block + "\n"
    write_text(path, text)


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    raise SystemExit(main())
