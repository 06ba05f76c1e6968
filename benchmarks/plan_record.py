"""The plan of every example problem, recorded, to show that a change of code
changes no plan (issue 12's before/after record).

``record`` runs ``python -m planner plan PROBLEM -o CSV --json`` on each
problems/*.yaml (the command a user runs: smoothing, elastic gate and
export included) and writes one JSON record: per problem the exit code, the
duration, the IPOPT iterations of each solve, the margins the report gives,
and the SHA-256 of the exported CSV.  ``compare`` reads two records and
prints, per problem, whether the CSV bytes are the same and, when they are
not, the largest difference in any number of the two CSVs (both kept beside
their records).  Wall times are printed but never compared.

Usage:
    python benchmarks/plan_record.py record OUT_DIR       # OUT_DIR/record.json + CSVs
    python benchmarks/plan_record.py compare OLD_DIR NEW_DIR
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def plan_one(problem: Path, out: Path) -> dict:
    """Plan one problem with the command line; its record entry."""
    csv = out / f"{problem.stem}.csv"
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(ROOT))
    start = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "planner", "plan", str(problem), "-o", str(csv),
                          "--json", "--force"], capture_output=True, text=True, env=env,
                         cwd=ROOT)
    wall = time.perf_counter() - start
    doc = json.loads(run.stdout) if run.stdout.strip() else {}
    duration, iterations = _solve_figures(doc.get("details") or {})
    report = doc.get("report") or {}
    return {"exit": run.returncode, "wall_s": wall, "message": doc.get("message"),
            "duration_s": duration, "iterations": iterations,
            "margins": {k: c["margin"] for k, c in report.get("constraints", {}).items()},
            "csv_sha256": hashlib.sha256(csv.read_bytes()).hexdigest() if csv.exists() else None}


def _solve_figures(details: dict) -> tuple:
    """(the planner's duration in s, the IPOPT iterations: per solve, else
    their total) of a plan's ``details``: schema 2 (``details.solve``,
    ``details.motion``: planner.feasibility.stats.PlanDetails) or the flat
    dict of schema 1, so that a record of either compares with the other."""
    if "solve" in details:                                    # schema 2
        solve, motion = details["solve"], details.get("motion") or {}
        return (motion.get("duration_s"),
                [s["iterations"] for s in solve["solves"]] or solve["ipopt_iterations"])
    return (details.get("duration_s"),
            [s.get("iterations") for s in details.get("solves", [])]
            or details.get("ipopt_iterations"))


def record(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    entries = {}
    for problem in sorted((ROOT / "problems").glob("*.yaml")):
        entries[problem.stem] = plan_one(problem, out)
        e = entries[problem.stem]
        print(f"{problem.stem:28s} exit {e['exit']}  {e['wall_s']:6.1f} s  "
              f"csv {str(e['csv_sha256'])[:12]}")
    (out / "record.json").write_text(json.dumps(entries, indent=1, sort_keys=True))


def _numbers(path: Path) -> np.ndarray:
    return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def compare(old: Path, new: Path) -> int:
    a = json.loads((old / "record.json").read_text())
    b = json.loads((new / "record.json").read_text())
    differ = 0
    for name in sorted(set(a) | set(b)):
        x, y = a.get(name), b.get(name)
        if x is None or y is None:
            print(f"{name:28s} only in {'new' if x is None else 'old'}")
            differ += 1
            continue
        same = {k: x[k] == y[k] for k in ("exit", "duration_s", "iterations", "margins",
                                          "message", "csv_sha256")}
        # a figure the old record's details did not give (a path's duration
        # before schema 2: its key was "duration") is not compared
        same.update({k: True for k in ("duration_s", "iterations") if x[k] is None})
        text = "identical" if all(same.values()) else \
            "differs in " + ", ".join(k for k, v in same.items() if not v)
        if not same["csv_sha256"] and x["csv_sha256"] and y["csv_sha256"]:
            u, v = _numbers(old / f"{name}.csv"), _numbers(new / f"{name}.csv")
            text += (f" (largest CSV difference {np.max(np.abs(u - v)):.3g})"
                     if u.shape == v.shape else f" (CSV rows {len(u)} -> {len(v)})")
        differ += not all(same.values())
        print(f"{name:28s} {text}")
    print("all plans identical" if not differ else f"{differ} plan(s) differ")
    return 1 if differ else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("record").add_argument("out", type=Path)
    cmp = sub.add_parser("compare")
    cmp.add_argument("old", type=Path)
    cmp.add_argument("new", type=Path)
    args = parser.parse_args()
    if args.command == "record":
        record(args.out)
        return 0
    return compare(args.old, args.new)


if __name__ == "__main__":
    sys.exit(main())
