"""Reach map of the Sec. 7 robot on Dask: wall time against workers, and a cross-check.

For each worker count (a fresh local cluster, a fresh case cache and an
empty cache of compiled programs each time, so every run compiles its own)
the map of problems/p2p_single_sec7.yaml (start at rest at the SEW centre,
z = -1.2 m) is computed over a square grid; the wall times and the
speed-up over the first count are printed, and the maps must agree.
Then, on a cluster of the largest count, every point is checked
independently of the map:

- a reachable point's plan is made again (from the warm start the map gave it)
  and passes ``planner.verify`` at 2 kHz on the stretch-compensated command
  (velocity and jerk too), with the map's duration; a point that the map
  took from its mirror image (:mod:`planner.robot.symmetry`) is checked on that
  plan reflected across the plane, sample by sample;
- an unreachable point has no straight-line timing either: TOPP-RA
  (:func:`planner.motions.path.plan_path`) of start -> point (stop) ->
  start must fail.

``--no-symmetry`` plans every point (the mirror images too).

Usage:  python benchmarks/reach.py [--step 0.1] [--extent 2] [--workers 1 2]
                                  [--plot out/reach_sec7.png] [--no-cross-check]
                                  [--no-symmetry]
"""

from __future__ import annotations

import argparse
import glob
import os
import platform
import tempfile
import time

import numpy as np

from planner.optimize import compiled
from planner.studies.casecache import CaseCache
from planner.cluster import dask_client
from planner.motions.path import plan_path
from planner.motions.warmstart import WarmStart
from planner.problem.problem import load_problem, problem_from_dict
from planner.studies.reach import grid_points, outward, parse_extent, reach_cases, reach_start, \
    reach_table
from planner.files.bounds import VERIFY_RATE
from planner.solve import solve
from planner.studies.studyplots import plot_reach
from planner.studies.sweep import run_cases
from planner.robot.symmetry import reflect, reflection
from planner.feasibility.verify import verify
from planner.files.yamlio import load_yaml

HERE = os.path.dirname(os.path.abspath(__file__))
PROBLEM = os.path.join(HERE, "..", "problems", "p2p_single_sec7.yaml")


def cross_check(data: dict, reachable: bool, duration: float, warm_start, mirror=None) -> str:
    """'' when the point passes its independent check, else what failed (a Dask task).

    ``warm_start`` is what the map warm-started the point with (its parent row's, a dict
    or None); ``mirror`` (normal, start), for a reachable point whose mirror
    image the map took from it: the plan reflected must pass too.
    """
    problem = problem_from_dict(data)
    robot, target = problem.robot, data["motion"]["targets"][0]
    if reachable:
        result = solve(problem, simulate=True,
                       warm_start=None if warm_start is None else WarmStart.from_dict(warm_start))
        if not result.success:
            return f"{target}: planned again, infeasible: {result.message[:120]}"
        s = result.trajectory.sample(VERIFY_RATE)
        samples = [("", s.p, s.v, s.a, s.j)]
        if mirror is not None:
            normal, start = mirror
            r = reflection(normal)
            samples.append((" (its mirror image)", reflect(s.p, normal, start), s.v @ r,
                            s.a @ r, s.j @ r))
        for what, p, v, a, j in samples:
            report = verify(robot, s.t, p, a, v=v, jerk=j, commanded=True)
            if not report.feasible:
                return f"{target}{what}: fails verify at 2 kHz: " \
                    f"{report.violations[0].describe()}"
        if result.trajectory.duration != duration:
            return f"{target}: duration {result.trajectory.duration!r} != map {duration!r}"
        return ""
    start = data["motion"]["start"]
    straight = plan_path(robot, {"waypoints": [start, target, start], "stops": [1]},
                         problem.output.rate)
    return f"{target}: unreachable, but TOPP-RA times the straight path" \
        if straight.success else ""


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step", type=float, default=0.1)
    ap.add_argument("--extent", default="2")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--plot", default=None)
    ap.add_argument("--no-cross-check", action="store_true",
                    help="skip the independent check of every point")
    ap.add_argument("--no-symmetry", action="store_true",
                    help="plan every point, the mirror images too")
    args = ap.parse_args()
    prob = load_problem(PROBLEM)
    start = reach_start(prob)
    points = grid_points(parse_extent(args.extent, start), args.step, float(start[2]))
    grid = reach_cases(load_yaml(PROBLEM).data, start, points, args.step, not args.no_symmetry)
    cases, planned = grid.cases, grid.to_run(start)
    print(f"{platform.machine()}, {os.cpu_count()} cores, CPython {platform.python_version()}; "
          f"{len(cases)} points, step {args.step} m, extent {args.extent} m, z = {start[2]} m; "
          f"{len(planned)} planned, {len(grid.mirrors)} mirror images")
    tables, walls = {}, {}
    for k in args.workers:
        with tempfile.TemporaryDirectory() as tmp, tempfile.TemporaryDirectory() as built, \
                CaseCache(tmp) as cache:
            os.environ[compiled.CACHE] = built          # the workers inherit it
            t0 = time.perf_counter()
            with dask_client(workers=k) as client:
                rows = run_cases(planned, cache, client, warm_started=True)
            walls[k] = time.perf_counter() - t0
            libraries = len(glob.glob(os.path.join(built, "*.so")))
            del os.environ[compiled.CACHE]
        tables[k] = reach_table(cases, rows, grid.mirrors)
        warm_starts = {c.key: rows[c.key].get("warm_start") for c in planned}
        t = tables[k]
        times = np.sort([rows[c.key]["solve_time"] for c in planned])
        print(f"{k} worker(s): {walls[k]:.1f} s wall (cluster start included), "
              f"{sum(t['reachable'])} reachable of {len(cases)}, "
              f"{walls[k] / len(cases):.2f} s wall per point; per planned point: time median "
              f"{np.median(times):.2f} s, p90 {np.quantile(times, 0.9):.2f} s, max "
              f"{times[-1]:.1f} s, sum {times.sum():.0f} s; {libraries} programs compiled; "
              "load average "
              f"{os.getloadavg()[0]:.1f}", flush=True)
    first = args.workers[0]
    for k in args.workers[1:]:
        same = all(x == y or (x != x and y != y) for c in tables[first]
                   for x, y in zip(tables[k][c], tables[first][c]))
        print(f"speed-up {first} -> {k} workers: {walls[first] / walls[k]:.2f}x; "
              f"maps {'identical' if same else 'DIFFER'}")
    table = tables[args.workers[-1]]
    report_blocking(table)
    if args.plot:
        with open(args.plot, "wb") as fh:
            plot_reach(prob.robot, table, start, fh)
        print(f"wrote {args.plot}")
    if not args.no_cross_check:
        cross_check_all(grid, table, warm_starts, start, args.workers[-1])


def report_blocking(table):
    """Print the unreachable points and what blocks them."""
    blocks = {}
    for x, y, b in zip(table["x"], table["y"], table["blocking"]):
        if b:
            blocks.setdefault(b, []).append(f"({x:g}, {y:g})")
    print("blocking:", "; ".join(f"{b} {len(p)}: {' '.join(p)}" for b, p in sorted(blocks.items()))
          or "none")


def cross_check_all(grid, table, warm_starts, start, workers):
    """Check every point of the map independently, on Dask, and print the failures.

    A reachable mirror image is checked on its image's plan reflected (in
    the image's task); an unreachable one on its own straight line."""
    cases = grid.cases
    by_case = dict(zip([c.key for c in cases], range(len(cases))))
    images = set(grid.mirrors.values())
    t0 = time.perf_counter()
    with dask_client(workers=workers) as client:
        futures = []
        for c in outward(cases, start):
            k = by_case[c.key]
            reachable = bool(table["reachable"][k])
            if reachable and c.key in grid.mirrors:
                continue
            mirror = (grid.normal, start) if reachable and c.key in images else None
            warm_start = None if c.parent is None else warm_starts[c.parent]
            futures.append(client.submit(cross_check, c.data, reachable,
                                         table["duration"][k], warm_start, mirror, pure=False))
        problems = [p for p in client.gather(futures) if p]
    print(f"cross-check ({time.perf_counter() - t0:.1f} s): "
          f"{sum(table['reachable'])} reachable points verified at 2 kHz, "
          f"{len(cases) - sum(table['reachable'])} unreachable points without a straight-line "
          f"TOPP-RA timing: {len(problems)} failures")
    for p in problems[:20]:
        print("  " + p)


if __name__ == "__main__":
    main()
