"""The project's simulator against MuJoCo on every problems/ plan.

Plans each problem file of problems/ into ``OUT/NAME.csv`` (``planner
plan``; skipped when the CSV is there already), then plays every CSV at the
nominal damping on both engines (``planner.simulate_csv``, ``engine=
"builtin"`` and ``"mujoco"``) and prints one markdown table: smallest
tension, slack or not, largest tracking error and tilt for both, the
relative difference of the smallest tensions, and MuJoCo's smallest tension
at twice its steps (a check that its step does not set the result).

Run: ``python benchmarks/mujoco_judge.py [--out out]`` (a few minutes,
mostly the plans; docs/simulation.md, "MuJoCo as a second judge").
"""

from __future__ import annotations

import argparse
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import planner

ROOT = Path(__file__).resolve().parent.parent


def _plan(problem: Path, csv: Path) -> None:
    if not csv.exists():
        subprocess.run([sys.executable, "-m", "planner", "plan", str(problem), "-o", str(csv),
                        "-q"], check=True)


def _row(name: str, problem: Path, csv: Path) -> str:
    t0 = time.perf_counter()
    a = planner.simulate_csv(problem, csv)
    t1 = time.perf_counter()
    b = planner.simulate_csv(problem, csv, engine="mujoco")
    t2 = time.perf_counter()
    fine = planner.simulate_csv(problem, csv, engine="mujoco",
                                substeps=2 * b.settings["substeps"])
    fa, fb = a.figures, b.figures
    rel = (fb["min_tension"] - fa["min_tension"]) / fa["min_tension"]

    def slack(r):
        return f"yes ({len(r.slack)}, first {r.slack[0].start:.3f} s)" if r.slack else "no"

    return (f"| {name} | {fa['min_tension']:.4f} (cable {fa['min_tension_cable']}, "
            f"{fa['min_tension_time']:.3f} s) | {fb['min_tension']:.4f} (cable "
            f"{fb['min_tension_cable']}, {fb['min_tension_time']:.3f} s) | {100 * rel:+.4f} | "
            f"{slack(a)} / {slack(b)} | {1e3 * fa['max_error']:.3g} / "
            f"{1e3 * fb['max_error']:.3g} | {np.degrees(fa['max_tilt']):.2g} / "
            f"{np.degrees(fb['max_tilt']):.2g} | {fine.figures['min_tension']:.4f} | "
            f"{1e3 * a.settings['dt']:.3g} / {1e3 * b.settings['dt']:.3g} | "
            f"{t1 - t0:.1f} / {t2 - t1:.1f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out", help="folder of the CSVs (default out)")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(exist_ok=True)
    import mujoco
    print(f"{platform.machine()}, CPython {platform.python_version()}, numpy "
          f"{np.__version__}, mujoco {mujoco.__version__}, planner {planner.__version__}\n")
    print("| problem | builtin min tension (N) | MuJoCo min tension (N) | diff (%) | slack "
          "builtin / MuJoCo | tracking (mm) builtin / MuJoCo | tilt (deg) builtin / MuJoCo | "
          "MuJoCo at 2x steps (N) | dt (ms) builtin / MuJoCo | wall (s) builtin / MuJoCo |")
    print("|---|---|---|---:|---|---|---|---:|---|---|")
    for problem in sorted((ROOT / "problems").glob("*.yaml")):
        csv = out / f"{problem.stem}.csv"
        _plan(problem, csv)
        print(_row(problem.stem, problem, csv), flush=True)


if __name__ == "__main__":
    main()
