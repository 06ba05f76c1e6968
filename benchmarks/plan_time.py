"""Plan time of the point-to-point examples and ``init`` tours, against other trees.

``planner.solve`` on each problems/p2p_*.yaml and on the two ``planner init``
point-to-point templates, the problems one after the other in one process per
tree, in interleaved rounds (each round every tree in turn: this machine's
speed drifts by 10-30 % within an hour, so trees timed an hour apart cannot
be compared).  A tree is a checkout of the project (``git worktree add DIR
COMMIT``); it plans its own problems/ files and this tree's templates.
Prints one markdown table of the medians over the rounds, and the durations.

Run: ``python benchmarks/plan_time.py --tree before=/path/to/checkout
[--tree NAME=DIR ...] [--rounds 3]`` (this tree is "now"; a few minutes a
round).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: What each child process runs: plan every path of argv, print a JSON line each.
CHILD = """
import json, sys, time
import planner
for path in sys.argv[1:]:
    problem = planner.load_problem(path)
    start = time.perf_counter()
    result = planner.solve(problem)
    wall = time.perf_counter() - start
    print(json.dumps({"path": path, "wall": wall, "ok": bool(result.success),
                      "duration": result.trajectory.duration if result.success else None}),
          flush=True)
"""


def templates(folder: Path) -> list:
    """The two ``planner init`` point-to-point templates of this tree, in ``folder``."""
    out = []
    for layout in ("sec7", "general"):
        text = subprocess.run([sys.executable, "-m", "planner.cli", "init", "--layout", layout,
                               "--motion", "point-to-point"], capture_output=True, text=True,
                              check=True, cwd=ROOT).stdout
        path = folder / f"init_{layout}.yaml"
        path.write_text(text)
        out.append(path)
    return out


def run_tree(tree: Path, paths: list) -> dict:
    """{problem name: (wall s, duration s)} of one process planning ``paths``
    with the package of ``tree``."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    done = subprocess.run([sys.executable, "-c", CHILD, *map(str, paths)], env=env, cwd=tree,
                          capture_output=True, text=True, check=True)
    rows = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    return {Path(r["path"]).stem: (r["wall"], r["duration"]) for r in rows}


def _duration(value) -> str:
    return "failed" if value is None else f"{value:.3f}"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", default=[], metavar="NAME=DIR")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    trees = [tuple(t.split("=", 1)) for t in args.tree] + [("now", str(ROOT))]
    inits = templates(Path(tempfile.mkdtemp()))
    times: dict = {}
    for _ in range(args.rounds):
        for name, folder in trees:
            paths = sorted(Path(folder, "problems").glob("p2p_*.yaml")) + inits
            for problem, figures in run_tree(Path(folder), paths).items():
                times.setdefault((problem, name), []).append(figures)
    names = [n for n, _ in trees]
    print(f"{args.rounds} rounds, median plan time (s) / duration (s) of each tree")
    print("| problem | " + " | ".join(names) + " | now / " + " | now / ".join(names[:-1]) + " |")
    print("|---|" + "---|" * (2 * len(names) - 1))
    for problem in sorted({p for p, _ in times}):
        med = {n: statistics.median(w for w, _ in times.get((problem, n), [(float("nan"), 0)]))
               for n in names}
        cells = [f"{med[n]:.2f} / {_duration(times[(problem, n)][0][1])}"
                 if (problem, n) in times else "-" for n in names]
        ratios = [f"{med['now'] / med[n]:.2f}" for n in names[:-1]]
        print(f"| {problem} | " + " | ".join(cells + ratios) + " |")


if __name__ == "__main__":
    main()
