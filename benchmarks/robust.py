"""Robust plans against nominal ones, certified over the same uncertainty set.

For p2p_single_sec7_uncertain.yaml and circle_sec7_uncertain.yaml (the set
of the robust-planning issue: mass +-10 %, CoM within 1 cm, lengths +-1 mm,
EA +-30 %, winch lag up to 5 ms):

- *nominal*: the motion planned as if the robot were known exactly (the
  ``uncertainty:`` block left out of the planning), gated on the nominal
  elastic robot;
- *robust*: what ``planner plan`` does with the block: tension bounds over
  the mass and CoM errors, the worst corners of the elastic errors in the
  gate, the smoothing kernel widened while one goes slack.

Each plan is certified (``planner.simulate.robust.certify``, seed 1, two local Dask
workers) over the set.  ``--scaling`` also times one certificate of the
robust p2p plan with one and with two workers.

Run: ``python benchmarks/robust.py [--runs 1000] [--circle-runs 1000] [--scaling 200]``
(tens of minutes at 1000 runs).  Prints markdown tables.
"""

from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import planner
from planner.export.export import csv_columns
from planner.simulate.robust import certify
from planner.solve import solve

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ("p2p_single_sec7_uncertain", "circle_sec7_uncertain")


def plan(name: str, robust: bool):
    """(problem, result, CSV columns, planning wall time s) of one example:
    the columns as ``planner plan`` writes them (the nominal plan's without
    the winch lead, which only an uncertain lag asks for)."""
    prob = planner.load_problem(ROOT / "problems" / f"{name}.yaml")
    unc = prob.robot.uncertainty
    if not robust:
        prob.robot.uncertainty = None
    t0 = time.perf_counter()
    res = solve(prob)
    wall = time.perf_counter() - t0
    rows = csv_columns(prob.robot, res.trajectory.sample(prob.output.rate)) \
        if res.success else None
    prob.robot.uncertainty = unc
    return prob, res, rows, wall


def certified(prob, rows, runs: int, workers: int = 2):
    """(Certificate, wall time s) of CSV columns over the problem's set."""
    robot = prob.robot
    t0 = time.perf_counter()
    cert = certify(robot, rows, robot.uncertainty, runs, seed=1, workers=workers)
    return cert, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000, help="runs per p2p certificate")
    ap.add_argument("--circle-runs", type=int, default=1000, help="runs per circle certificate")
    ap.add_argument("--scaling", type=int, default=0,
                    help="runs of the 1- and 2-worker timing (0: skip)")
    args = ap.parse_args()
    print(f"# machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
          f"Python {platform.python_version()}\n")
    print("| example | plan | duration (s) | planned in (s) | kernel widened | runs | slack runs "
          "| P(slack) 95 % bound | min tension min / p01 (N) | tracking p99 (mm) "
          "| tilt p99 (deg) | certified in (s) |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    robust_p2p = None
    for name in EXAMPLES:
        runs = args.runs if name.startswith("p2p") else args.circle_runs
        for robust in (False, True):
            prob, res, rows, wall = plan(name, robust)
            if not res.success:
                print(f"| {name} | {'robust' if robust else 'nominal'} | failed: {res.message} |")
                continue
            if robust and name.startswith("p2p"):
                robust_p2p = (prob, rows)
            backoff = res.details.smoothing.backoff if res.details.smoothing else None
            widened = backoff.smoothing_factor if backoff else 1.0
            cert, cwall = certified(prob, rows, runs)
            print(f"| {name} | {'robust' if robust else 'nominal'} | {res.trajectory.duration:.3f} "
                  f"| {wall:.1f} | {widened:.3g} | {cert.runs} | {cert.slack_runs} "
                  f"| {cert.slack_probability_upper95:.2g} "
                  f"| {cert.min_tension['min']:.3f} / {cert.min_tension['p01']:.3f} "
                  f"| {1e3 * cert.max_tracking_error['p99']:.2f} "
                  f"| {cert.max_tilt_deg['p99']:.3f} | {cwall:.0f} |", flush=True)
    if args.scaling and robust_p2p is not None:
        print("\n| workers | runs | wall (s) | runs/s |\n|---:|---:|---:|---:|")
        base = None
        for workers in (1, 2):
            _, wall = certified(*robust_p2p, args.scaling, workers)
            base = base or wall
            print(f"| {workers} | {args.scaling} | {wall:.1f} | {args.scaling / wall:.2f} "
                  f"(speed-up {base / wall:.2f}) |", flush=True)


if __name__ == "__main__":
    main()
