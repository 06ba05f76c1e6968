"""Which cable modes does the damping range ring?  The point-to-point plans.

For each point-to-point file in problems/ and each ``planner init``
point-to-point template, planned as ``planner plan`` plans it:

- the bounce mode at home (:func:`planner.robot.elastic.axial_frequency`),
  whose two periods make the default smoothing kernel;
- the slowest translational mode at any stop of the motion
  (:func:`planner.robot.elastic.lateral_frequency`), and its period as a
  multiple of the default kernel;
- the multiple the back-off of :func:`planner.solve.solve` widened the
  kernel to (``smoothing_backoff`` of the sidecar);
- the tension error (simulated less rigid) of the final plan's own motion
  smoothed one back-off step narrower than its final kernel, played at
  both ends of the damping range: its largest value and the share of
  its spectrum's energy between half and twice the slowest mode's
  frequency.

Prints one markdown table.  Run: ``python benchmarks/lateral_modes.py``
(a minute or two).
"""

from __future__ import annotations

import math
import platform
import sys
from pathlib import Path

import numpy as np

import planner
from planner.export.export import csv_columns
from planner.robot.elastic import axial_frequency, lateral_frequency, smoothing_width
from planner.robot.uncertainty import damping_range
from planner.simulate.case import Case
from planner.simulate.inmemory import simulate_cases
from planner.optimize.smoothing import smooth
from planner.optimize.transcription import JerkTrajectory, node_times
from planner.solve import SMOOTHING_GROWTH, solve

sys.path.insert(0, str(Path(__file__).resolve().parent))
from elastic import problems  # noqa: E402  (the examples and the templates)


def error_figures(robot, trajectory, rate, zeta, f_lat):
    """(largest |tension error| N, share of its energy in [f_lat / 2, 2 f_lat])
    of ``trajectory`` played at damping ratio ``zeta``."""
    res = simulate_cases(robot, csv_columns(robot, trajectory.sample(rate)),
                         [Case.of(robot, damping=zeta)])[0]
    err = res.tensions - res.tensions_plan
    n = len(res.t)
    f = np.fft.rfftfreq(n, float(res.t[1] - res.t[0]))
    power = np.sum(np.abs(np.fft.rfft(err * np.hanning(n)[:, None], axis=0)) ** 2, axis=1)
    band = (f >= f_lat / 2) & (f <= 2 * f_lat)
    return float(np.abs(err).max()), float(power[band].sum() / power.sum())


def row(name, path) -> str:
    """The table's row of the problem file at ``path``."""
    prob = planner.load_problem(path)
    robot, motion, rate = prob.robot, prob.motion, prob.output.rate
    stops = motion.stops()
    f_bounce = axial_frequency(robot) / (2 * math.pi)
    f_lat = min(lateral_frequency(robot, q) for q in stops) / (2 * math.pi)
    default = smoothing_width(robot)
    result = solve(prob)
    backoff = result.details.smoothing.backoff
    factor = backoff.smoothing_factor if backoff is not None else 1.0
    # the same motion with the kernel one back-off step narrower
    ws = result.warm_start                  # the min-time motion before smoothing
    rigid = JerkTrajectory(node_times(ws.durations, ws.nodes_per_segment), ws.states, ws.jerks)
    lo, hi = damping_range(robot)
    narrower = smooth(rigid, max(1.0, factor / SMOOTHING_GROWTH) * default)
    cells = []
    for zeta in (lo, hi):
        peak, share = error_figures(robot, narrower, rate, zeta, f_lat)
        cells.append(f"{peak:.3f} / {share:.2f}")
    return (f"| {name} | {f_bounce:.1f} | {f_lat:.1f} | {1 / f_lat / default:.2f} | "
            f"{factor:.3g} | " + " | ".join(cells) + " |")


def main() -> None:
    print(f"# {platform.platform()}, {platform.python_version()}\n")
    print("| problem | bounce at home (Hz) | slowest mode at a stop (Hz) | its period / "
          "default kernel | kernel x (back-off) | error max (N) / share near the slow mode, "
          "zeta lo | same, zeta hi |")
    print("|---|---:|---:|---:|---:|---|---|")
    for name, path in problems():
        if planner.load_problem(path).motion.type == "point-to-point":
            print(row(name, path), flush=True)


if __name__ == "__main__":
    main()
