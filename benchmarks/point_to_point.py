"""Point-to-point motions: optimum vs the polynomial baseline, and solve times.

Prints, on the Sec. 7 robot (problems/ layout, start at rest at the centre
of the static workspace, 1.2 m below Pi):

1. Durations of the min-time optimum (:mod:`planner.motions.point_to_point`),
   of the time-optimal timing of the straight path through the same stops
   (TOPP-RA, :mod:`planner.motions.path`, stopping at every target, smoothed
   to C2) and of the polynomial baseline after Jiang & Gosselin
   (:mod:`planner.motions.baseline`), for the same targets and limits, each
   verified at 1 kHz; "-" where the straight path cannot be timed or the
   baseline finds no feasible duration.
2. Solve times against the grid: min-time IPOPT solves of a single target
   (0.7 m, outside the SEW) for 24 .. 200 intervals in all (two legs), from
   the pendulum-swing guess and from the coarse solve the planner makes
   first, with the iterations, the time per iteration and the build time of
   the program; then the whole planner (guesses, solves, verification at
   1 kHz, refinement) for the single target and for a 4-target tour.

Usage:  python benchmarks/point_to_point.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import casadi
import numpy as np

from planner import Robot
from planner.motions.baseline import baseline_with_backswing
from planner.motions.path import plan_path
from planner.motions.point_to_point import (COARSE_NODES_PER_SEGMENT, WARM_NEAR_OPTIMUM,
                                            PointToPointProblem, swing_guess)
from planner.solve import check
from planner.robot.workspace import in_static_workspace

HERE = os.path.dirname(os.path.abspath(__file__))
START = [0.0, 0.0, -1.2]
CASES = {
    "0.30 m along +x": [[0.30, 0.0, -1.2]],
    "0.45 m along +x": [[0.45, 0.0, -1.2]],
    "0.45 m along +y": [[0.0, 0.45, -1.2]],
    "0.65 m along -y (vertex)": [[0.0, -0.65, -1.2]],
    "+-0.4 m along x, 4 targets": [[0.4, 0.0, -1.2], [-0.4, 0.0, -1.2], [0.4, 0.0, -1.2],
                                   [-0.4, 0.0, -1.2]],
    "0.7 m along +x": [[0.7, 0.0, -1.2]],
    "1.0 m along +x (back-swing)": [[1.0, 0.0, -1.2]],
    "tour of 4 (problems/p2p_tour)": [[0.6, 0.0, -1.2], [0.0, 0.6, -1.2], [-0.6, 0.0, -1.2],
                                      [0.0, -0.75, -1.2]],
}


def robot():
    return Robot.from_yaml(os.path.join(HERE, "..", "planner", "templates", "robot_sec7.yaml"))


def compare(r, quick):
    print("\n1. durations, optimum (min-time) vs TOPP-RA on the straight path through the "
          "same stops vs polynomial baseline, each verified at 1 kHz; ratios: the "
          "optimum's duration over theirs")
    print(f"{'targets':32s} {'outside SEW':>11s} {'optimum s':>10s} {'plan s':>7s} "
          f"{'TOPP-RA s':>10s} {'plan s':>7s} {'baseline s':>11s} {'search s':>9s} "
          f"{'ratios':>11s}")
    for name, targets in CASES.items():
        outside = int(np.sum(~in_static_workspace(r, targets)))
        t0 = time.perf_counter()
        opt = PointToPointProblem(r, START, targets).solve()
        t_opt = time.perf_counter() - t0
        t0 = time.perf_counter()
        path = plan_path(r, {"waypoints": [START] + targets + [START],
                             "stops": list(range(1, len(targets) + 1))})
        t_path = time.perf_counter() - t0
        base = None
        if not (quick and len(targets) > 1 and "tour" in name):
            base = baseline_with_backswing(r, START, targets)
        ok = opt.success and check(r, opt.trajectory, 1000.0).feasible
        d_opt = f"{opt.trajectory.duration:10.3f}" if ok else f"{'fail':>10s}"
        ratios = []
        cells = []
        for other, width in ((path, 10), (base, 11)):
            if other is not None and other.success and check(r, other.trajectory, 1000.0).feasible:
                cells.append(f"{other.trajectory.duration:{width}.3f}")
                ratios.append(f"{opt.trajectory.duration / other.trajectory.duration:5.2f}"
                              if ok else "  -  ")
            else:
                cells.append(f"{'-':>{width}s}")
                ratios.append("  -  ")
        t_base = f"{base.search_time:9.2f}" if base is not None else f"{'skipped':>9s}"
        print(f"{name:32s} {outside:>5d} of {len(targets):<3d} {d_opt} {t_opt:7.2f} "
              f"{cells[0]} {t_path:7.2f} {cells[1]} {t_base} {' '.join(ratios)}")


def grid(r, quick):
    print("\n2a. one min-time solve of a single target (0.7 m) against the grid: from the "
          "pendulum-swing guess ('cold'), and the planner's way, a coarse solve "
          f"({COARSE_NODES_PER_SEGMENT} intervals per leg) from the guess, then the fine grid "
          "from that motion and its multipliers (build: program + IPOPT solvers; IPOPT "
          "times: best of 3)")
    print(f"{'intervals':>9s} {'build s':>8s} {'cold s':>7s} {'iter':>5s} {'ms/iter':>8s} "
          f"{'coarse s':>9s} {'iter':>5s} {'fine s':>7s} {'iter':>5s} {'c+f s':>6s} "
          f"{'duration s':>10s} {'verified':>9s}")
    problem = PointToPointProblem(r, START, [[0.7, 0.0, -1.2]])
    guess, legs = swing_guess(r, problem.stops, 1)
    groups = problem.screen(guess)

    def build(per_leg):
        tr = problem.transcription.with_options(nodes_per_segment=per_leg, constraints=groups)
        t0 = time.perf_counter()
        prog = problem.program(tr)
        problem.set_objective(prog, "min-time")
        prog._build()
        prog._build(WARM_NEAR_OPTIMUM)
        return prog, time.perf_counter() - t0

    def best_of(solve):
        runs = [solve() for _ in range(1 if quick else 3)]
        return min(runs, key=lambda s: s.solve_time)

    coarse, _ = build(COARSE_NODES_PER_SEGMENT)
    c = best_of(lambda: coarse.solve(coarse.guess_from(guess, legs)))
    for per_leg in ((12, 25, 50) if quick else (12, 25, 50, 100)):
        prog, t_build = build(per_leg)
        cold = best_of(lambda prog=prog: prog.solve(prog.guess_from(guess, legs)))
        head = (f"{2 * per_leg:9d} {t_build:8.3f} {cold.solve_time:7.3f} {cold.iterations:5d} "
                f"{1000 * cold.solve_time / max(cold.iterations, 1):8.1f}")
        if per_leg < 2 * COARSE_NODES_PER_SEGMENT:          # the planner solves it cold
            ok = check(r, prog.trajectory(cold), 1000.0).feasible
            print(f"{head} {'-':>9s} {'-':>5s} {'-':>7s} {'-':>5s} {'-':>6s} "
                  f"{np.sum(cold.durations):10.4f} {str(ok):>9s}")
            continue
        z0, multipliers = prog.resample(coarse, c)
        fine = best_of(lambda prog=prog, z0=z0, multipliers=multipliers:
                       prog.solve(z0, warm=multipliers, options=WARM_NEAR_OPTIMUM))
        ok = check(r, prog.trajectory(fine), 1000.0).feasible
        print(f"{head} {c.solve_time:9.3f} {c.iterations:5d} {fine.solve_time:7.3f} "
              f"{fine.iterations:5d} {c.solve_time + fine.solve_time:6.3f} "
              f"{np.sum(fine.durations):10.4f} {str(ok):>9s}")

    print("\n2b. the whole planner (guesses, coarse and fine solves, 1 kHz verification, "
          "refinement); 'again': the same problem planned a second time, its programs and "
          "IPOPT solvers reused from the first")
    print(f"{'case':34s} {'run':>6s} {'plan s':>7s} {'IPOPT s':>8s} {'solves':>6s} "
          f"{'iter':>5s} {'duration s':>10s}")
    tour = CASES["tour of 4 (problems/p2p_tour)"]
    for name, targets, per_leg in (("single 0.7 m, 2 x 50 intervals", [[0.7, 0.0, -1.2]], 50),
                                   ("single 0.7 m, 2 x 40 (default)", [[0.7, 0.0, -1.2]], 40),
                                   ("tour of 4, 5 x 40 (default)", tour, 40)):
        for run in ("first", "again"):
            problem = PointToPointProblem(r, START, targets)
            problem.transcription = problem.transcription.with_options(
                nodes_per_segment=per_leg)
            t0 = time.perf_counter()
            res = problem.solve()
            wall = time.perf_counter() - t0
            d = res.details.solve
            print(f"{name:34s} {run:>6s} {wall:7.2f} {d.solve_time_s:8.2f} "
                  f"{len(d.solves):6d} {d.ipopt_iterations:5d} "
                  f"{res.trajectory.duration if res.success else float('nan'):10.3f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer grids, no baseline tours")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python "
          f"{platform.python_version()}, numpy {np.__version__}, casadi {casadi.__version__} "
          f"(IPOPT, MUMPS); load average {os.getloadavg()[0]:.2f}")
    r = robot()
    compare(r, args.quick)
    grid(r, args.quick)


if __name__ == "__main__":
    main()
