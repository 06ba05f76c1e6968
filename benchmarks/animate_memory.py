"""Peak memory, wall time and file size of ``planner animate`` at 2,000 frames.

Plans ``--problem`` (default problems/circle_sec7.yaml: 19.78 s of motion,
1,979 frames at 100 frames per second in real time) into a temporary
folder with ``planner plan``, unless ``--csv`` gives the CSV, then runs
``planner animate PROBLEM CSV -o a.gif --fps 100`` (and ``a.html``, one run
per ``--formats`` entry) in a subprocess, whose own peak resident memory
comes from :func:`os.wait4`.  Prints per file: frames, peak RSS (MB), wall
time (s) and size (MB).  The frames are streamed to the file one at a time
(:func:`planner.plots.animate.save`), so the peak should not grow with the frame
count.  The folder is deleted after.

The subprocesses run in the temporary folder, so that ``PYTHONPATH`` picks
the ``planner`` measured (e.g. an older checkout exported with ``git
archive``) rather than this one.

Usage:  python benchmarks/animate_memory.py [--problem FILE] [--csv FILE] [--fps 100]
        [--speed 1] [--formats gif html] [--dir /tmp]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def run(args, cwd) -> tuple:
    """Run ``python -m planner ARGS`` in ``cwd``: (exit code, wall time s,
    peak RSS MB, stdout)."""
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "planner", *map(str, args)], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    out = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, time.perf_counter() - start, usage.ru_maxrss / 1024.0, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default=str(REPO / "problems" / "circle_sec7.yaml"))
    ap.add_argument("--csv", default=None, help="the CSV to animate (default: plan --problem)")
    ap.add_argument("--fps", type=float, default=100.0)
    ap.add_argument("--speed", type=float, default=1.0)
    ap.add_argument("--formats", nargs="+", default=["gif", "html"], choices=["gif", "html", "mp4"])
    ap.add_argument("--dir", default=None, help="where the temporary folder goes")
    args = ap.parse_args()
    problem = Path(args.problem).resolve()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory(dir=args.dir) as folder:
        csv = Path(args.csv).resolve() if args.csv else Path(folder) / "plan.csv"
        if not args.csv:
            code, wall, _, _ = run(["plan", problem, "-o", csv, "--quiet"], folder)
            if code:
                raise SystemExit(f"planner plan {problem} exited {code}")
            print(f"planned {problem.name} in {wall:.1f} s")
        print(f"{'file':>8} {'frames':>7} {'peak RSS MB':>12} {'wall s':>8} {'size MB':>8}")
        for fmt in args.formats:
            target = Path(folder) / f"a.{fmt}"
            code, wall, rss, out = run(["animate", problem, csv, "-o", target, "--fps", args.fps,
                                        "--speed", args.speed, "--json"], folder)
            if code:
                raise SystemExit(f"planner animate -o {target.name} exited {code}")
            frames = json.loads(out)["frames"]
            size = target.stat().st_size / 1e6
            print(f"{target.name:>8} {frames:>7} {rss:>12.0f} {wall:>8.1f} {size:>8.1f}")
            target.unlink()


if __name__ == "__main__":
    main()
