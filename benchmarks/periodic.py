"""Periodic motions: time of the closed-form band and of planning the examples
end to end (band or optimisation, swing-up search or optimised transitions,
verification), and solve time and IPOPT iterations of the periodic
transcription for 50 .. 800 points.

Usage:  python benchmarks/periodic.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from planner import load_problem, solve
from planner.motions import curves
from planner.motions.periodic import Ellipse, frequency_band
from planner.motions.periodic_opt import optimise_periodic

HERE = os.path.dirname(os.path.abspath(__file__))


def best_of(func, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = func()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}, numpy {np.__version__}; best of {args.repeat}")
    for name in ("circle_sec7", "circle_sec7_in_band", "ellipse_general_tilted"):
        problem = load_problem(os.path.join(HERE, "..", "problems", name + ".yaml"))
        m = problem.motion
        e = Ellipse.of(m.center, m.u, m.v)
        t_band, band = best_of(lambda problem=problem, e=e: frequency_band(problem.robot, e),
                               args.repeat)
        t_plan, result = best_of(lambda problem=problem: solve(problem), args.repeat)
        print(f"{name:>24}: band {band.low:.4f}..{band.high:.4f} rad/s in {1e3 * t_band:.1f} ms; "
              f"plan {result.trajectory.duration:.2f} s of motion "
              f"({result.report.samples} samples verified) in {1e3 * t_plan:.0f} ms, "
              f"{'feasible' if result.success else 'INFEASIBLE'}")
    problem = load_problem(os.path.join(HERE, "..", "problems", "figure_eight_sec7.yaml"))
    t_plan, result = best_of(lambda: solve(problem), 1)
    print(f"{'figure_eight_sec7':>24}: plan {result.trajectory.duration:.2f} s of motion in "
          f"{t_plan:.2f} s, {'feasible' if result.success else 'INFEASIBLE'}")

    robot = problem.robot
    print("\nperiodic transcription: circle of radius 0.5 m at 2.8 rad/s (feasible) and the "
          "figure-eight of figure_eight_sec7.yaml at T = 2.9 s, one period")
    print(f"{'points':>7} {'circle: total s':>16} {'IPOPT s':>8} {'iter':>5}"
          f" {'fig-8: total s':>15} {'IPOPT s':>8} {'iter':>5}")
    circle = curves.ellipse([0, 0, -1.2], [0.5, 0, 0], [0, 0.5, 0])
    eight = curves.figure_eight([0, 0, -1.2], [0.6, 0, 0], [0, 0.6, 0])
    for nodes in (50, 100, 200, 400, 800):
        row = [f"{nodes:>7}"]
        for ref, period in ((circle, 2 * np.pi / 2.8), (eight, 2.9)):
            t0 = time.perf_counter()
            sol = optimise_periodic(robot, ref, period, nodes=nodes)
            total = time.perf_counter() - t0
            row.append(f"{total:>15.3f}{'' if sol.success else '!'} {sol.solve_time:>8.3f} "
                       f"{sol.iterations:>5}")
        print(" ".join(row))
    print("(! = not verified feasible)")


if __name__ == "__main__":
    main()
