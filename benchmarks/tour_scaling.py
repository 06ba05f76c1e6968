"""How a point-to-point tour's plan time grows with its length (issue 27).

Ring tours of N targets (N = 4, 8, 16, 32; radius 0.55 m around the start,
1.2 m below Pi, beyond the static workspace) on the robot of
problems/p2p_tour_sec7.yaml, each planned as one program by
:func:`planner.solve`: without the elastic gate (the rigid plan, smoothed
and verified) and as ``planner plan`` plans it (the gate over the damping
range and its back-off).  Prints the wall times, IPOPT iterations and
durations, and each wall time over the 4-target tour's.

Run: ``python benchmarks/tour_scaling.py`` (a minute or two).
"""

from __future__ import annotations

import dataclasses
import platform
import time
from pathlib import Path

import numpy as np

import planner
from planner.files.schema import PointToPointSpec

ROOT = Path(__file__).resolve().parents[1]
SIZES = (4, 8, 16, 32)


def ring(n: int, radius: float = 0.55, z: float = -1.2) -> list:
    """n targets evenly on a circle around the z axis, m."""
    a = 2 * np.pi * np.arange(n) / n
    return [[float(radius * np.cos(t)), float(radius * np.sin(t)), z] for t in a]


def timed(problem, simulate: bool) -> tuple:
    """(wall s, IPOPT iterations, duration s) of one plan."""
    t0 = time.perf_counter()
    result = planner.solve(problem, simulate=simulate)
    wall = time.perf_counter() - t0
    assert result.success, result.message
    return wall, result.details.solve.ipopt_iterations, float(result.trajectory.duration)


def main() -> None:
    base = planner.load_problem(ROOT / "problems" / "p2p_tour_sec7.yaml")
    print(f"# {platform.platform()}, {platform.python_version()}\n")
    print("| targets | plan, no gate (s) | iterations | x 4 targets | plan with the gate (s) "
          "| x 4 targets | duration (s) |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    first = None
    for n in SIZES:
        motion = PointToPointSpec(type="point-to-point", start=[0.0, 0.0, -1.2],
                                  targets=ring(n), end=None, objective="min-time")
        problem = dataclasses.replace(base, motion=motion)
        rigid = timed(problem, simulate=False)
        gated = timed(problem, simulate=True)
        first = first or (rigid[0], gated[0])
        print(f"| {n} | {rigid[0]:.2f} | {rigid[1]} | {rigid[0] / first[0]:.1f} | "
              f"{gated[0]:.2f} | {gated[0] / first[1]:.1f} | {gated[2]:.3f} |", flush=True)


if __name__ == "__main__":
    main()
