"""Wall time and peak memory of ``planner check --no-simulate`` on a long CSV.

Plans a problem (default problems/circle_sec7.yaml, which starts and ends at
rest at the same pose) in this process, then writes a CSV of ``--rows``
rows (default 10^7) into a temporary folder: the plan's rows over and over,
each repeat after the first without its first row (the same rest pose as
the last one), with t rewritten to k / rate, up to the end of a repeat -- a
valid file that ``check`` accepts.  ``planner check --no-simulate`` runs on it in a subprocess, the
only child of this process, so ``resource.getrusage(RUSAGE_CHILDREN)``
gives its peak resident memory.  The folder is deleted afterwards.

Usage:  python benchmarks/csv_input.py [--rows 10000000] [--problem FILE] [--dir /tmp]
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from planner import export_csv, load_problem, solve


def base_rows(problem, folder) -> tuple:
    """(header, rows without t, rate) of the problem's plan."""
    prob = load_problem(problem)
    result = solve(prob, simulate=False)
    if not result.success:
        raise SystemExit(f"{problem}: {result.message}")
    path = Path(folder) / "base.csv"
    export_csv(prob.robot, result.trajectory, path, rate=prob.output.rate, simulate=False)
    lines = path.read_text().splitlines()
    return lines[0], [line.split(",", 1)[1] for line in lines[1:]], float(prob.output.rate)


def write_long(path, header, rows, rate, n) -> int:
    """At least ``n`` rows: ``rows`` repeated (all but the first after the
    first time) until the last repeat ends, at rest.  Returns the rows."""
    cycle = rows[1:]
    with open(path, "w") as fh:
        fh.write(header + "\n" + f"{0.0!r},{rows[0]}\n")
        k = 1
        while k < n:
            fh.write("".join(f"{(k + j) / rate!r},{row}\n" for j, row in enumerate(cycle)))
            k += len(cycle)
    return k


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=float, default=1e7)
    ap.add_argument("--problem", default="problems/circle_sec7.yaml")
    ap.add_argument("--dir", default=None, help="where the temporary folder goes")
    args = ap.parse_args()
    n = int(args.rows)
    with tempfile.TemporaryDirectory(dir=args.dir) as folder:
        header, rows, rate = base_rows(args.problem, folder)
        path = Path(folder) / "long.csv"
        start = time.perf_counter()
        n = write_long(path, header, rows, rate, n)
        written = time.perf_counter() - start
        size = path.stat().st_size
        start = time.perf_counter()
        proc = subprocess.run([sys.executable, "-c", "from planner.cli import main; main()",
                               "check", args.problem, str(path), "--no-simulate"],
                              capture_output=True, text=True)
        wall = time.perf_counter() - start
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        peak_kb, cpu = usage.ru_maxrss, usage.ru_utime + usage.ru_stime
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}")
    print(f"CSV: {n} rows, {size / 1e9:.2f} GB, written in {written:.0f} s")
    print(f"planner check --no-simulate: exit {proc.returncode}, wall {wall:.0f} s "
          f"({n / wall:.3g} rows/s), CPU {cpu:.0f} s, peak RSS {peak_kb / 1024:.0f} MB")
    if proc.returncode != 0:
        print(proc.stdout + proc.stderr)
    else:
        print(proc.stdout.splitlines()[0])


if __name__ == "__main__":
    main()
