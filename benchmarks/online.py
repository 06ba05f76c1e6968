"""Latency of online planning (issue 27): random retargets and appends.

For each robot (those of problems/p2p_single_sec7.yaml and
problems/p2p_general.yaml), sessions of ``--session`` requests: a start to
a random target, then appends and retargets at random times of the
running leg, each to a random target on a ring beyond the static workspace
around the start (radius 0.3-0.7 m, the start's height).  Prints, per
robot, how many were accepted and refused (with the commonest reasons) and
the p50 / p99 / max of the planner's time and of the whole answer (checks
and elastic gate included), in ms.

Usage:
    python benchmarks/online.py [--requests 1000] [--session 10] [--seed 0] [--no-gate]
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

PROBLEMS = ("p2p_single_sec7", "p2p_general")


def target(rng, centre) -> np.ndarray:
    """A random target on the ring 0.3-0.7 m around ``centre``, at its height."""
    r, phi = rng.uniform(0.3, 0.7), rng.uniform(0.0, 2 * np.pi)
    return np.asarray(centre) + [r * np.cos(phi), r * np.sin(phi), 0.0]


def request(online, rng, centre):
    """One random request on ``online``: (kind, answer)."""
    running = online._running
    if running is None:
        return "start", online.start(target(rng, centre))
    if rng.random() < 0.5:
        return "append", online.append(target(rng, centre))
    at = running.start + rng.uniform(0.1, 0.9) * running.reach
    return "retarget", online.retarget(target(rng, centre), at)


def figures(values) -> str:
    if not values:
        return "-"
    v = np.asarray(values)
    return f"{np.percentile(v, 50):.0f} / {np.percentile(v, 99):.0f} / {v.max():.0f}"


def run(name: str, requests: int, session: int, seed: int, gate: bool) -> None:
    problem = planner.load_problem(ROOT / "problems" / f"{name}.yaml")
    centre = problem.motion.start
    rng = np.random.default_rng(seed)
    solve, total, refused = [], [], collections.Counter()
    kinds = collections.Counter()
    online = None
    for k in range(requests):
        if k % session == 0:
            online = OnlinePlanner(problem, simulate=gate)
        kind, answer = request(online, rng, centre)
        kinds[kind] += 1
        if answer.ok:
            solve.append(answer.solve_ms)
            total.append(answer.total_ms)
        else:
            refused[" ".join(answer.error.split()[:6])] += 1
    print(f"| {name} | {requests} | {dict(kinds)} | {len(solve)} | {sum(refused.values())} "
          f"| {figures(solve)} | {figures(total)} |")
    for why, n in refused.most_common(3):
        print(f"|   refused {n}: {why} ... | | | | | | |")
    sys.stdout.flush()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--requests", type=int, default=1000)
    ap.add_argument("--session", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-gate", action="store_true")
    args = ap.parse_args()
    print(f"# {platform.platform()}, {os.cpu_count()} CPUs, Python {platform.python_version()}; "
          f"sessions of {args.session} requests, seed {args.seed}, "
          f"elastic gate {'off' if args.no_gate else 'on'}\n")
    print("| robot | requests | kinds | accepted | refused | solve p50 / p99 / max (ms) "
          "| answer p50 / p99 / max (ms) |")
    print("|---|---:|---|---:|---:|---:|---:|")
    for name in PROBLEMS:
        run(name, args.requests, args.session, args.seed, not args.no_gate)


if __name__ == "__main__":
    main()
