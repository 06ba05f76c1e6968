"""Speed of the elastic-cable simulator's integrator on the paper's experiment.

Plans problems/circle_sec7.yaml (swing-up into the 0.6 m circle, three
cycles, swing-down: 19.8 s of motion), exports it at 1 kHz and reads it back
(not timed), then times :func:`planner.simulate.simulate` on it (one run,
B = 1) and :func:`planner.simulate.simulate_cases` on a batch of 8 cases
(CoM offsets 0-17.5 mm along x), best of ``--repeat``, and prints the
simulated seconds per wall-clock second with the machine it ran on.  The
first run of a process also builds the compiled step map; its time is
printed apart.

``--reference`` times the numpy reference integrator as well (the private
switch ``planner.simulate.kernel._REFERENCE``; ~8 s a run) and prints the largest
differences of the two runs.

Usage:  python benchmarks/simulate_speed.py [--repeat 3] [--batch 8] [--reference]
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time

import casadi
import numpy as np

import planner
import planner.simulate.kernel as simulate_module
from planner.export.export import export_csv, read_csv
from planner.simulate import Case, simulate, simulate_cases
from planner.solve import solve
from simulate import best_of          # benchmarks/simulate.py, beside this script

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def rows_of_the_experiment():
    problem = planner.load_problem(os.path.join(ROOT, "problems", "circle_sec7.yaml"))
    result = solve(problem)
    assert result.success, result.message
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "circle.csv")
        export_csv(problem.robot, result.trajectory, path, rate=1000.0)
        return problem.robot, read_csv(path)


def machine() -> str:
    return (f"{platform.platform()}, {platform.machine()}, {os.cpu_count()} CPU(s); "
            f"{platform.python_implementation()} {platform.python_version()}, "
            f"numpy {np.__version__}, casadi {casadi.__version__}")


def report(label, wall, duration, steps, cases=1):
    print(f"{label}: {wall:.3f} s wall, {duration * cases / wall:.1f} simulated s per wall s"
          + (f" in all ({duration / wall:.1f} per case)" if cases > 1 else "")
          + f", {1e6 * wall / (steps * cases):.2f} us per case-step")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--batch", type=int, default=8)
    parser.add_argument("--reference", action="store_true",
                        help="also time the numpy reference integrator")
    args = parser.parse_args()

    robot, rows = rows_of_the_experiment()
    duration = float(rows["t"][-1])
    print(f"machine: {machine()}")
    print(f"motion: problems/circle_sec7.yaml, {duration:.3f} s, {len(rows['t'])} rows")

    start = time.perf_counter()
    first = simulate(robot, rows)
    steps = first.settings["steps"]
    report("first run (builds the step map)", time.perf_counter() - start, duration, steps)
    print(f"  dt = {1e3 * first.settings['dt']:.4g} ms ({first.settings['substeps']} per row), "
          f"{steps} steps")
    wall, one = best_of(args.repeat, lambda: simulate(robot, rows))
    report(f"one run, best of {args.repeat}", wall, duration, steps)

    cases = [Case.of(robot, com_offset=(0.02 * k / args.batch, 0, 0)) for k in range(args.batch)]
    wall_b, batch = best_of(args.repeat, lambda: simulate_cases(robot, rows, cases))
    report(f"batch of {args.batch}, best of {args.repeat}", wall_b, duration, steps, len(cases))

    if args.reference:
        simulate_module._REFERENCE = True
        try:
            wall_r, ref = best_of(1, lambda: simulate(robot, rows))
            report("numpy reference, one run", wall_r, duration, steps)
            wall_rb, ref_b = best_of(1, lambda: simulate_cases(robot, rows, cases))
            report(f"numpy reference, batch of {args.batch}", wall_rb, duration, steps, len(cases))
        finally:
            simulate_module._REFERENCE = False
        pairs = [(one, ref)] + list(zip(batch, ref_b))
        dp = max(np.abs(a.p - b.p).max() for a, b in pairs)
        dt_ = max(np.abs(a.tensions - b.tensions).max() for a, b in pairs)
        print(f"compiled - reference: positions {dp:.3g} m, tensions {dt_:.3g} N at most")


if __name__ == "__main__":
    main()
