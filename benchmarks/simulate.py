"""Speed of planner.simulate on the paper's experiment (Sec. 7).

Plans problems/circle_sec7.yaml (swing-up into the 0.6 m circle at w*, three
cycles, swing-down; ~20 s of motion, 1 kHz rows), then simulates the rows on
the elastic-cable model at the default step and prints simulated seconds per
wall-clock second (the real-time factor), for one case and for a batch of
cases run together (:func:`planner.simulate.simulate_cases`, as the tilt
sensitivity does).  Best of ``--repeat`` runs; planning is not timed.

With ``--docs DIR`` it also measures everything docs/simulation.md reports
and writes its figures into DIR: the tilt sensitivity (CoM offset 0-20 mm
along x and z, length mismatch 0-5 mm in pair 12), a stiffness and a winch-lag
sweep, the run of an imperfect robot, and a motion whose cables go slack.

Usage:  python benchmarks/simulate.py [--repeat 3] [--batch 14] [--docs docs/img]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import planner
from planner.export.export import csv_columns
from planner.simulate import (Case, plot_sensitivity, plot_simulation, simulate,
                              simulate_cases, tilt_sensitivity)

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def rows_of_the_experiment():
    problem = planner.load_problem(os.path.join(ROOT, "problems", "circle_sec7.yaml"))
    result = planner.solve(problem)
    assert result.success, result.message
    rows = csv_columns(problem.robot, result.trajectory.sample(problem.output.rate))
    return problem.robot, rows


def best_of(repeat, func):
    best, out = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        out = func()
        best = min(best, time.perf_counter() - start)
    return best, out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--batch", type=int, default=14)
    parser.add_argument("--docs", default=None, help="measure the docs' figures, write "
                        "their PNGs into this folder")
    args = parser.parse_args()

    robot, rows = rows_of_the_experiment()
    duration = float(rows["t"][-1])
    print(f"machine: {platform.machine()}, {os.cpu_count()} CPU(s), "
          f"{platform.python_implementation()} {platform.python_version()}, "
          f"numpy {np.__version__}")
    print(f"motion: problems/circle_sec7.yaml, {duration:.3f} s, {len(rows['t'])} rows")

    wall, res = best_of(args.repeat, lambda: simulate(robot, rows))
    s = res.settings
    print(f"default step: dt = {1e3 * s['dt']:.4g} ms ({s['substeps']} per row), "
          f"omega_axial = {s['omega_axial']:.4g} rad/s, omega_max = {s['omega_max']:.4g} rad/s, "
          f"omega_bound dt = {s['step_factor']:.3g}; {s['steps']} steps")
    print(f"one case:   {wall:.3f} s wall, {duration / wall:.2f} simulated s per wall s, "
          f"{1e6 * wall / s['steps']:.1f} us per step  ({res.message[:60]}...)")

    cases = [Case.of(robot, com_offset=(0.02 * k / args.batch, 0, 0)) for k in range(args.batch)]
    wall_b, _ = best_of(max(1, args.repeat - 1), lambda: simulate_cases(robot, rows, cases))
    print(f"batch of {args.batch}: {wall_b:.3f} s wall, {duration * args.batch / wall_b:.2f} "
          f"simulated s per wall s in all ({duration / wall_b:.2f} per case-batch)")

    if args.docs:
        docs(robot, rows, args.docs)


def docs(robot, rows, folder):
    """The measurements of docs/simulation.md, printed as markdown."""
    os.makedirs(folder, exist_ok=True)
    deg = np.degrees

    print("\n## Tilt sensitivity (paper's experiment, defaults)")
    sens = tilt_sensitivity(robot, rows)
    print(f"{sens.settings['cases']} cases in one batch: {sens.wall_time:.2f} s wall")
    print(sens.markdown())
    plot_sensitivity(sens, os.path.join(folder, "simulation_tilt_sensitivity.png"),
                     title="paper's experiment (problems/circle_sec7.yaml): "
                           + f"{sens.settings['case']}, {sens.settings['duration']:.3g} s, "
                           + f"dt = {1e3 * sens.settings['dt']:.3g} ms")

    print("\n## Nominal robot, default step against a step four times shorter")
    nominal = simulate(robot, rows)
    fine = simulate(robot, rows, dt=nominal.settings["dt"] / 4)
    print(nominal.message)
    deviation = np.max(np.abs(nominal.tensions - nominal.tensions_plan))
    print(f"max |tau - tau_plan| {deviation:.3g} N, "
          f"max rotation {deg(nominal.max_rotation):.3g} deg; against dt / 4: "
          f"max |dp| {np.max(np.abs(nominal.p - fine.p)):.3g} m, "
          f"max |dtau| {np.max(np.abs(nominal.tensions - fine.tensions)):.3g} N")

    print("\n## Imperfect robot: CoM offset (10, 0, 10) mm, 2 mm mismatch in pair 12")
    res = simulate(robot, rows, com_offset=(0.01, 0, 0.01),
                   length_error=(0.001, -0.001, 0, 0, 0, 0))
    print(res.message)
    print(f"max tilt {deg(res.max_tilt):.3g} deg (at rest {deg(res.tilt[0]):.3g} deg), "
          f"max |roll, pitch, yaw| {np.round(deg(np.abs(res.rpy).max(axis=0)), 4).tolist()} deg")
    plot_simulation(res, os.path.join(folder, "simulation_circle_sec7.png"),
                    title="paper's experiment on elastic cables: " + res.case.describe())

    print("\n## Cable stiffness, with a 20 mm CoM offset along x")
    cases = [Case.of(robot, stiffness=ea, com_offset=(0.02, 0, 0))
             for ea in (1e4, 3e4, 1e5, 3e5)]
    print("| EA (kN) | axial mode (Hz) | max tilt (deg) | max \\|dp\\| (mm) | "
          "max \\|tau - tau_plan\\| (N) | min tension (N) |")
    print("|---:|---:|---:|---:|---:|---:|")
    for case, r in zip(cases, simulate_cases(robot, rows, cases)):
        print(f"| {case.stiffness[0] / 1e3:g} | {r.settings['omega_axial'] / (2 * np.pi):.3g} | "
              f"{deg(r.max_tilt):.3g} | {1e3 * r.max_error:.3g} | "
              f"{np.max(np.abs(r.tensions - r.tensions_plan)):.3g} | "
              f"{r.min_tension.min():.3g} |")
    print(f"(dt = {1e3 * r.settings['dt']:.3g} ms for the stiffest)")

    print("\n## Winch tracking lag")
    lags = (None, 0.002, 0.005, 0.01)
    cases = [Case.of(robot, lag=lag) for lag in lags]
    print("| lag (ms) | max \\|dp\\| (mm) | min tension (N) | ok | message |")
    print("|---:|---:|---:|---|---|")
    for lag, r in zip(lags, simulate_cases(robot, rows, cases)):
        print(f"| {0 if lag is None else 1e3 * lag:g} | {1e3 * r.max_error:.3g} | "
              f"{r.min_tension.min():.3g} | {r.ok} | {r.message[:90]}... |")

    print("\n## A motion whose cables go slack: the circle at 4 rad/s, 1-cycle swing-up")
    from planner.motions.periodic import Ellipse
    from planner.motions.transitions import SwingEllipse
    swing = SwingEllipse(Ellipse.of((0, 0, -1.2), (0.6, 0, 0), (0, 0.6, 0)), 4.0, 1, 1, 1)
    fast = csv_columns(robot, swing.sample(1000))
    tau = np.column_stack([fast[f"tau_{i}"] for i in range(1, 7)])
    k = int(np.flatnonzero(tau.min(axis=1) < 0)[0])
    print(f"rigid-cable model: first negative tension at t = {fast['t'][k]:.3f} s "
          f"(cable {int(np.argmin(tau[k])) + 1}), min {tau.min():.3g} N")
    r = simulate(robot, fast)
    print(r.message)
    plot_simulation(r, os.path.join(folder, "simulation_slack.png"),
                    title="circle at 4 rad/s (outside the feasible band): " + r.case.describe())


if __name__ == "__main__":
    main()
