"""Solve times and durations of planner.motions.path.plan_path.

For a few paths on the Sec. 7 and the general template robots, prints the
TOPP-RA duration (time-optimal with the exact limits, before smoothing), the
duration after smoothing to C2, the slow-down factor, the margin and kernel
half-width that verified, the number of tries and the solve time (best of
``--repeat`` runs, after one warm-up that imports toppra), or the message of
a path that cannot be timed.

Usage:  python benchmarks/path_timing.py [--repeat 5] [--rate 1000]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from planner import Robot
from planner.motions.path import plan_path

HOME = [0.0, 0.0, -1.2]

PATHS = [
    ("sec7", "out and back to 0.35 m (turn outside the SEW)",
     [HOME, [0.35, 0, -1.2], HOME], [1]),
    ("sec7", "two turns: +0.33 m, -0.30 m",
     [HOME, [0.33, 0, -1.2], [-0.3, 0, -1.2], HOME], [1, 2]),
    ("sec7", "corner with a rest stop inside the SEW",
     [HOME, [0.1, 0, -1.2], [0, 0.1, -1.2]], [1]),
    ("sec7", "3D curve through 4 waypoints, no stop",
     [HOME, [0.1, 0.1, -1.1], [0.0, 0.15, -1.3], [-0.1, 0, -1.2]], []),
    ("sec7", "loop of 9 waypoints around the centre, no stop",
     [HOME] + [[0.15 * np.cos(a), 0.15 * np.sin(a), -1.2 + 0.05 * np.sin(2 * a)]
               for a in np.linspace(0, 2 * np.pi, 8, endpoint=False)[1:]] + [HOME], []),
    ("general", "out and back to 0.3 m (turn)",
     [HOME, [0.3, 0, -1.2], HOME], [1]),
    ("sec7", "template path: stop at 0.6 m (beyond the reach)",
     [HOME, [0.6, 0, -1.2], HOME], [1]),
    ("sec7", "stop at 2.0 m (far beyond the reach)",
     [HOME, [2.0, 0, -1.2], HOME], [1]),
]


def robots():
    here = os.path.join(os.path.dirname(__file__), "..", "planner", "templates")
    return {name: Robot.from_yaml(os.path.join(here, f"robot_{name}.yaml"))
            for name in ("sec7", "general")}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rate", type=float, default=1000.0)
    args = ap.parse_args()
    rs = robots()
    print(f"python {platform.python_version()}, numpy {np.__version__}, "
          f"{platform.processor() or platform.machine()}; rate {args.rate:g} Hz, "
          f"best of {args.repeat}")
    t0 = time.perf_counter()
    plan_path(rs["sec7"], {"waypoints": [HOME, [0.1, 0, -1.2]], "stops": []}, args.rate)
    print(f"first call (imports toppra): {time.perf_counter() - t0:.2f} s\n")
    head = (f"{'robot':8s} {'path':50s} {'toppra s':>9s} {'final s':>8s} {'slow':>6s} "
            f"{'margin':>7s} {'h ms':>5s} {'tries':>5s} {'solve s':>8s}")
    print(head)
    print("-" * len(head))
    failures = []
    for robot_name, label, waypoints, stops in PATHS:
        spec = {"waypoints": waypoints, "stops": stops}
        best, res = np.inf, None
        for _ in range(args.repeat):
            t = time.perf_counter()
            res = plan_path(rs[robot_name], spec, args.rate)
            best = min(best, time.perf_counter() - t)
        d = res.details.motion
        if res.success:
            print(f"{robot_name:8s} {label:50s} {d.toppra_duration_s:9.4f} {d.duration_s:8.4f} "
                  f"{d.slowdown:6.3f} {d.backoff_fraction:7.3g} "
                  f"{1e3 * d.smoothing_half_width_s:5.1f} {d.tries:5d} {best:8.3f}")
        else:
            print(f"{robot_name:8s} {label:50s} {'fails':>9s} {'':8s} {'':6s} {'':7s} {'':5s} "
                  f"{'':5s} {best:8.3f}")
            failures.append((label, res.message))
    for label, msg in failures:
        print(f"\n{label}:\n  {msg}")


if __name__ == "__main__":
    main()
