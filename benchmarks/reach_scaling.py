"""Reach-map throughput on warm workers: 1 against 2 workers, cluster start left out.

25 points (0.3 m grid over +-0.6 m around the start of
problems/p2p_single_sec7.yaml).  Each cluster first plans two warm-up
points (so that the workers have compiled their programs), then the 25
points are timed from submission to the last row; also printed is the sum
of the per-case wall times, which shows whether the workers slowed each
other down (CPU taken by other processes).  The sequence 1, 2, 1, 2 is run
so that a change of the machine's load shows.

Usage:  python benchmarks/reach_scaling.py
"""

from __future__ import annotations

import os
import tempfile
import time

from planner.studies.casecache import CaseCache
from planner.cluster import dask_client
from planner.problem.problem import load_problem
from planner.studies.reach import grid_points, outward, reach_cases, reach_start
from planner.studies.sweep import run_cases
from planner.files.yamlio import load_yaml

HERE = os.path.dirname(os.path.abspath(__file__))
PROBLEM = os.path.join(HERE, "..", "problems", "p2p_single_sec7.yaml")


def main():
    prob = load_problem(PROBLEM)
    start = reach_start(prob)
    data = load_yaml(PROBLEM).data
    # Every point planned (no mirror images): this measures throughput.
    cases = reach_cases(data, start, grid_points((-0.6, 0.6, -0.6, 0.6), 0.3, float(start[2])),
                        0.3, symmetry=False).cases
    warm = reach_cases(data, start, [[0.05, 0.0, start[2]], [0.0, 0.05, start[2]]], 0.05,
                       symmetry=False).cases
    for k in (1, 2, 1, 2):
        with tempfile.TemporaryDirectory() as tmp, CaseCache(tmp) as cache, \
                dask_client(workers=k) as client:
            run_cases(outward(warm, start), cache, client, warm_started=True)
            t0 = time.perf_counter()
            rows = run_cases(outward(cases, start), cache, client, warm_started=True)
            wall = time.perf_counter() - t0
        busy = sum(rows[c.key]["solve_time"] for c in cases)
        print(f"{k} worker(s): {len(cases)} points in {wall:.1f} s after warm-up; "
              f"sum of per-case times {busy:.1f} s; load average {os.getloadavg()[0]:.1f}",
              flush=True)


if __name__ == "__main__":
    main()
