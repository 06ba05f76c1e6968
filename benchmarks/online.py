"""Latency of online planning (issue 27): random retargets and appends.

For each robot (those of problems/p2p_single_sec7.yaml and
problems/p2p_general.yaml), sessions of ``--session`` requests: a start to
a random target, then appends and retargets at random times of the
running leg, each to a random target on a ring beyond the static workspace
around the start (radius 0.3-0.7 m, the start's height).  Prints, per
robot, how many were accepted and refused (with the commonest reasons) and
the p50 / p99 / max of the planner's time and of the whole answer (checks
and elastic gate included), in ms.

``--optimum K`` also plans the first K accepted legs of each robot again
offline: the same start state, target, tail and rows (the smoothed target,
an append's held pass, tau_min raised as online), solved with 3000 IPOPT
iterations a solve instead of the online budget, and prints the ratio of
each online leg's time to its target (``reach - at``) to that offline
optimum's (p50 / p95 / max; the issue's goal is <= 1.05).

``--first K`` measures instead the issue's two other goals on each robot:
building the solvers (:meth:`OnlinePlanner.prepare`, timed: its derivatives
compiled to C, or loaded when an earlier run left them on disk), then K
first legs from rest to random targets on the ring, each of a new planner
(the process keeps the programs prepare built), elastic gate on: their
answers' p50 / p99 / max, ms.

Usage:
    python benchmarks/online.py [--requests 1000] [--session 10] [--seed 0] [--no-gate]
                                [--optimum K] [--first K]
"""

from __future__ import annotations

import argparse
import collections
import os
import platform
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import planner  # noqa: E402
from planner.online import OnlinePlanner  # noqa: E402
from planner.online.leg import node_after, pass_window, plan_leg  # noqa: E402
from planner.solve import Backoff  # noqa: E402

PROBLEMS = ("p2p_single_sec7", "p2p_general")


def target(rng, centre) -> np.ndarray:
    """A random target on the ring 0.3-0.7 m around ``centre``, at its height."""
    r, phi = rng.uniform(0.3, 0.7), rng.uniform(0.0, 2 * np.pi)
    return np.asarray(centre) + [r * np.cos(phi), r * np.sin(phi), 0.0]


def request(online, rng, centre):
    """One random request on ``online``: (kind, answer, what an offline plan
    of the same leg needs: (state, target, window) or None)."""
    running = online._running
    if running is None:
        goal = target(rng, centre)
        rest = (np.asarray(online.home), np.zeros(3), np.zeros(3))
        return "start", online.start(goal), (rest, goal, None)
    if rng.random() < 0.5:
        kind, answer = "append", online.append(target(rng, centre))
    else:
        at = running.leg.at + rng.uniform(0.1, 0.9) * (running.leg.reach - running.leg.at)
        kind, answer = "retarget", online.retarget(target(rng, centre), at)
    if not answer.ok:
        return kind, answer, None
    motion = running.motion
    s = motion.states[node_after(motion, answer.joint - running.start)]
    window = None
    if kind == "append" and answer.at < running.leg.reach and answer.kept_miss_m < 1e-4:
        # the fallback from the planned reach, holding the pass's moments
        window = pass_window(motion, running.reach, online.width / 2)
    return kind, answer, ((s[0:3], s[3:6], s[6:9]), answer.target, window)


def offline_ratio(online, leg, same) -> float:
    """The online leg's time to its target over the offline optimum's of the
    same leg (:func:`plan_leg` with 3000 iterations a solve); nan when the
    offline plan finds none."""
    state, goal, window = same
    robot = Backoff(tension=online.tension_backoff).apply(online.robot)
    best = plan_leg(robot, state, goal, online.end, online.rate, half=online.width / 2,
                    window=window, max_iter=3000)
    if not best.result.success:
        return float("nan")
    return (leg.reach - leg.at) / (leg.joint - leg.at + best.reach + online.width / 2)


def figures(values) -> str:
    if not values:
        return "-"
    v = np.asarray(values)
    return f"{np.percentile(v, 50):.0f} / {np.percentile(v, 99):.0f} / {v.max():.0f}"


def run(name: str, requests: int, session: int, seed: int, gate: bool,
        optimum: int = 0) -> None:
    problem = planner.load_problem(ROOT / "problems" / f"{name}.yaml")
    centre = problem.motion.start
    rng = np.random.default_rng(seed)
    solve, total, refused = [], [], collections.Counter()
    kinds = collections.Counter()
    online = None
    ratios = []
    for k in range(requests):
        if k % session == 0:
            online = OnlinePlanner(problem, simulate=gate)
        kind, answer, same = request(online, rng, centre)
        kinds[kind] += 1
        if answer.ok:
            solve.append(answer.solve_ms)
            total.append(answer.total_ms)
            if len(ratios) < optimum:
                ratios.append(offline_ratio(online, answer, same))
        else:
            refused[" ".join(answer.error.split()[:6])] += 1
    print(f"| {name} | {requests} | {dict(kinds)} | {len(solve)} | {sum(refused.values())} "
          f"| {figures(solve)} | {figures(total)} |")
    for why, n in refused.most_common(3):
        print(f"|   refused {n}: {why} ... | | | | | | |")
    if ratios:
        r = np.asarray(ratios)
        ok = r[np.isfinite(r)]
        print(f"|   {len(r)} legs against their offline optimum: time to target ratio p50 / p95 "
              f"/ max {np.percentile(ok, 50):.4f} / {np.percentile(ok, 95):.4f} / {ok.max():.4f}; "
              f"{int(np.sum(ok > 1.05))} over 1.05; {int(np.sum(ok < 1.0 - 1e-3))} under 1 "
              f"(the online leg faster); {len(r) - len(ok)} with no offline plan | | | | | | |")
    sys.stdout.flush()


def first_legs(name: str, count: int, seed: int, gate: bool) -> None:
    """``--first``: the solvers built, then ``count`` first legs (module docstring)."""
    problem = planner.load_problem(ROOT / "problems" / f"{name}.yaml")
    centre, rng = problem.motion.start, np.random.default_rng(seed)
    build = OnlinePlanner(problem, simulate=gate).prepare()
    total, refused = [], 0
    for _ in range(count):
        answer = OnlinePlanner(problem, simulate=gate).start(target(rng, centre))
        if answer.ok:
            total.append(answer.total_ms)
        else:
            refused += 1
    print(f"| {name} | {build:.2f} | {count} | {len(total)} | {refused} | {figures(total)} |")
    sys.stdout.flush()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--requests", type=int, default=1000)
    ap.add_argument("--session", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-gate", action="store_true")
    ap.add_argument("--optimum", type=int, default=0, metavar="K")
    ap.add_argument("--first", type=int, default=0, metavar="K")
    args = ap.parse_args()
    sessions = "" if args.first else f"sessions of {args.session} requests, "
    print(f"# {platform.platform()}, {os.cpu_count()} CPUs, Python {platform.python_version()}; "
          f"{sessions}seed {args.seed}, elastic gate {'off' if args.no_gate else 'on'}\n")
    if args.first:
        print("| robot | building the solvers (s) | first legs | accepted | refused "
              "| answer p50 / p99 / max (ms) |")
        print("|---|---:|---:|---:|---:|---:|")
        for name in PROBLEMS:
            first_legs(name, args.first, args.seed, not args.no_gate)
        return
    print("| robot | requests | kinds | accepted | refused | solve p50 / p99 / max (ms) "
          "| answer p50 / p99 / max (ms) |")
    print("|---|---:|---|---:|---:|---:|---:|")
    for name in PROBLEMS:
        run(name, args.requests, args.session, args.seed, not args.no_gate, args.optimum)

if __name__ == "__main__":
    main()
