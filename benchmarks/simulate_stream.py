"""Wall time and peak memory of ``planner simulate`` on long CSVs (streamed).

For each ``--rows`` value, writes a CSV of at least that many rows into a
temporary folder -- the plan of ``--problem`` (default
problems/circle_sec7.yaml, at rest at both ends) repeated, as
``benchmarks/csv_input.py`` does -- and runs ``planner simulate PROBLEM CSV
--json`` on it in a subprocess, whose own peak resident memory comes from
:func:`os.wait4`.  Prints per file: rows, integration steps, wall time,
rows/s and peak RSS.  The simulation reads the file twice in chunks and
integrates it window by window (:func:`planner.simulate.simulate_stream`),
so the peak should not grow with the rows.  The folder is deleted after.

Usage:  python benchmarks/simulate_stream.py [--rows 1e6 2e6] [--rate HZ] [--problem FILE]
        [--dir /tmp]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

from planner import export_csv, load_problem, solve

sys.path.insert(0, str(Path(__file__).resolve().parent))
from csv_input import write_long  # noqa: E402  (a sibling script)


def base_rows(problem, folder, rate=None) -> tuple:
    """(header, rows without t, rate) of the problem's plan, exported at
    ``rate`` (default the problem's output.rate)."""
    prob = load_problem(problem)
    result = solve(prob, simulate=False)
    if not result.success:
        raise SystemExit(f"{problem}: {result.message}")
    rate = float(rate or prob.output.rate)
    path = Path(folder) / "base.csv"
    export_csv(prob.robot, result.trajectory, path, rate=rate, simulate=False)
    lines = path.read_text().splitlines()
    return lines[0], [line.split(",", 1)[1] for line in lines[1:]], rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=float, nargs="+", default=[1e6, 2e6])
    ap.add_argument("--problem", default="problems/circle_sec7.yaml")
    ap.add_argument("--rate", type=float, default=None,
                    help="export rate, Hz (default the problem's; 3200 Hz gives the circle "
                         "one step a row, so 10^7 rows fit the step limit)")
    ap.add_argument("--dir", default=None, help="where the temporary folder goes")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory(dir=args.dir) as folder:
        header, rows, rate = base_rows(args.problem, folder, args.rate)
        for want in args.rows:
            path = Path(folder) / "long.csv"
            n = write_long(path, header, rows, rate, int(want))
            start = time.perf_counter()
            pid = os.posix_spawn(sys.executable,
                                 [sys.executable, "-c", "from planner.cli import main; main()",
                                  "simulate", args.problem, str(path), "--json", "-q"],
                                 os.environ, file_actions=[
                                     (os.POSIX_SPAWN_OPEN, 1, str(path) + ".out",
                                      os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)])
            _, status, usage = os.wait4(pid, 0)
            wall = time.perf_counter() - start
            code = os.waitstatus_to_exitcode(status)
            data = json.loads(Path(str(path) + ".out").read_text() or "{}")
            steps = data.get("settings", {}).get("steps")
            print(f"{n} rows ({path.stat().st_size / 1e9:.2f} GB), {steps} steps: exit {code}, "
                  f"wall {wall:.0f} s ({n / wall:.3g} rows/s), CPU "
                  f"{usage.ru_utime + usage.ru_stime:.0f} s, peak RSS "
                  f"{usage.ru_maxrss / 1024:.0f} MB; bin_rows {data.get('bin_rows')}, "
                  f"min tension {data.get('min_tension')}", flush=True)
            if code != 0:
                print(data.get("error") or data.get("message"))
            path.unlink()


if __name__ == "__main__":
    main()
