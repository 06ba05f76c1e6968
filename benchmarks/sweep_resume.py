"""A sweep killed with SIGKILL at random moments, resumed, against an uninterrupted run.

The sweep: problems/p2p_single_sec7.yaml with the platform mass over
``--masses`` values from 1.5 to 3 kg times ``--targets`` targets from 0.2 to
0.6 m along +x (25 x 20 = 500 cases by default).  First ``planner sweep``
runs it to the end (``full.csv``); then a second ``planner sweep`` on
another output is started and killed (SIGKILL to its process group: the
command and its Dask workers, as when a job or a machine dies) after a
random time, ``--kills`` times (seeded), and finally run to the end
(``resumed.csv``).  After each kill the cache must hold only whole rows,
each once; at the end both tables must have the same rows, in the same
order, bit-identical in every column but ``solve_time`` (a wall time).

Usage:  python benchmarks/sweep_resume.py [--kills 4] [--workers 2] [--seed 0]
                                          [--masses 25] [--targets 20]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time

from planner.studies.sweep import read_table

HERE = os.path.dirname(os.path.abspath(__file__))
BASE = os.path.abspath(os.path.join(HERE, "..", "problems", "p2p_single_sec7.yaml"))


def sweep_command(sweep, output, workers):
    return [sys.executable, "-m", "planner.cli", "sweep", sweep, "-o", output,
            "--workers", str(workers), "--quiet"]


def cache_rows(folder) -> int:
    """Rows in a cache folder; raises if one is not whole JSON of its case."""
    names = [n for n in os.listdir(folder) if n.endswith(".json") and not n.startswith(".")]
    for n in names:
        with open(os.path.join(folder, n), encoding="utf-8") as fh:
            row = json.load(fh)
        assert row["case"] + ".json" == n, n
    return len(names)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kills", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--masses", type=int, default=25)
    ap.add_argument("--targets", type=int, default=20)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    tmp = tempfile.mkdtemp(prefix="sweep_resume_")
    sweep = os.path.join(tmp, "sweep.yaml")
    targets = [[round(0.2 + 0.4 * k / max(1, args.targets - 1), 6), 0.0, -1.2]
               for k in range(args.targets)]
    with open(sweep, "w") as fh:
        fh.write(f"base: {BASE}\nvary:\n  robot.mass: {{from: 1.5, to: 3.0, num: {args.masses}}}\n"
                 f"  motion.targets.0: {json.dumps(targets)}\n")
    cases = args.masses * args.targets
    env = dict(os.environ, MPLBACKEND="Agg")
    full, resumed = os.path.join(tmp, "full.csv"), os.path.join(tmp, "resumed.csv")
    t0 = time.perf_counter()
    subprocess.run(sweep_command(sweep, full, args.workers), check=True, env=env)
    wall = time.perf_counter() - t0
    print(f"{cases} cases, {args.workers} workers: uninterrupted run {wall:.0f} s")
    for k in range(args.kills):
        proc = subprocess.Popen(sweep_command(sweep, resumed, args.workers), env=env,
                                start_new_session=True)
        delay = rng.uniform(0.1, 0.5) * wall / max(1, args.kills - k)
        time.sleep(delay)
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        time.sleep(1.0)
        rows = cache_rows(resumed + ".cache")
        print(f"kill {k + 1} after {delay:.1f} s: {rows} whole rows in the cache")
    t0 = time.perf_counter()
    subprocess.run(sweep_command(sweep, resumed, args.workers), check=True, env=env)
    print(f"resumed to the end in {time.perf_counter() - t0:.0f} s")
    a, b = read_table(full), read_table(resumed)
    differ = [c for c in a if c != "solve_time" and not all(
        x == y or (x != x and y != y) for x, y in zip(a[c], b[c]))]
    same_rows = a["case"] == b["case"] and len(a["case"]) == cases
    print(f"rows: {len(a['case'])} and {len(b['case'])}, same cases in the same order: "
          f"{same_rows}; columns that differ (solve_time left out): {differ or 'none'}")
    print("statuses: " + ", ".join(f"{s} {a['status'].count(s)}" for s in
                                     dict.fromkeys(a["status"])))
    print(f"files in {tmp}")
    return 0 if same_rows and not differ else 1


if __name__ == "__main__":
    sys.exit(main())
