"""Online planning on a conveyor (issue 27's demo, docs/online.md).

Picks along a belt that runs past the robot of
problems/p2p_single_sec7.yaml: ``--targets`` items at seeded random places
on the belt (the line y = :data:`BELT_Y` m, x from -:data:`BELT_HALF` to
+:data:`BELT_HALF` m, up to :data:`BELT_WIDTH` / 2 across it, z fixed at
the start's height), many beyond the static workspace (SEW, inradius 0.231
m around (0, 0, -1.2)).  ``planner stream`` is driven through a real pipe,
one request at a time, each answer read before the next request is sent:
every item is appended while the platform moves, and ``--retargets`` of
them (seeded) are shifted by up to :data:`MAX_SHIFT` m mid-approach (a
retarget: ``at`` on the running leg, a seeded fraction of the way from its
``at`` to its ``append_at``).  At EOF the stream writes the run the drive
plays, ``DIR/run.csv``; then:

- ``planner check PROBLEM DIR/run.csv`` (a subprocess);
- ``planner simulate PROBLEM DIR/run.csv --damping Z --json`` at each Z of
  :data:`DAMPING` (subprocesses): slack, smallest tension, tracking;
- every accepted leg on its own: the run as it stood when the leg was
  accepted (the rows before its ``at``, then the leg whole, its way to rest
  included) checked by :func:`planner.simulate.csvcheck.check_csv`
  (verifier only: the stream gated each);
- per target the run reaches (an accepted leg no later retarget replaced):
  the row of DIR/run.csv closest to it within :data:`WINDOW` s of the
  leg's ``reach``, its distance and speed (from x, y, z, vx, vy, vz), and
  the lowest speed in that window.

Prints a table of the measured figures and draws docs/img/online_conveyor.png
(the path from above over the SEW, the targets, the retargeted ones marked).

Usage:
    python benchmarks/conveyor.py [--targets 30] [--retargets 10] [--seed 27]
                                  [--out out/conveyor] [--picture docs/img/online_conveyor.png]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import queue
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import planner  # noqa: E402
from planner.export.export import ALL_COLUMNS, write_columns  # noqa: E402
from planner.simulate.csvcheck import check_csv  # noqa: E402

PROBLEM = "problems/p2p_single_sec7.yaml"
#: The belt: its centre line y, m, its half-length along x, m, its width, m.
BELT_Y, BELT_HALF, BELT_WIDTH = 0.12, 0.6, 0.08
#: Largest shift of a retarget, m.
MAX_SHIFT = 0.05
#: The damping range the run is played over (``planner simulate --damping``).
DAMPING = (0.0, 0.01, 0.05, 0.1, 0.2)
#: Half-width of the window about a leg's reach where its target is sought, s.
WINDOW = 0.05
#: The demo's goals: tracking, m; a target's miss, m.
TRACKING_GOAL, MISS_GOAL = 2e-3, 1e-4


@dataclass
class Plan:
    """The requests: every item's target (m, (n, 3)), and per retargeted
    item its shift (m, (3,)) and the fraction of the approach it comes at."""

    targets: np.ndarray
    shifts: dict = field(default_factory=dict)


def make_plan(targets: int = 30, retargets: int = 10, seed: int = 27) -> Plan:
    """The seeded items on the belt and the retargeted ones' shifts."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-BELT_HALF, BELT_HALF, targets)
    y = BELT_Y + rng.uniform(-BELT_WIDTH / 2, BELT_WIDTH / 2, targets)
    points = np.c_[x, y, np.full(targets, -1.2)]
    shifts = {}
    for i in sorted(rng.choice(targets, size=min(retargets, targets), replace=False)):
        size, angle = rng.uniform(0.02, MAX_SHIFT), rng.uniform(-0.5, 0.5)
        shift = size * np.array([np.cos(angle), np.sin(angle), 0.0])   # mostly along the belt
        shifts[int(i)] = (shift * rng.choice([-1.0, 1.0]), float(rng.uniform(0.3, 0.7)))
    return Plan(points, shifts)


class Stream:
    """``planner stream PROBLEM --out DIR -q`` in a subprocess, one line at a time."""

    def __init__(self, folder: Path):
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "planner", "stream", PROBLEM, "--out", str(folder), "-q"],
            cwd=ROOT, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE)
        self.lines: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.put(line.decode("utf-8"))
        self.lines.put(None)

    def ask(self, rid: str, target, at: Optional[float] = None) -> dict:
        """One request; its answer (read before anything else is sent)."""
        request = {"id": rid, "target": [float(c) for c in target]}
        if at is not None:
            request["at"] = float(at)
        assert self.proc.stdin is not None
        self.proc.stdin.write((json.dumps(request) + "\n").encode())
        self.proc.stdin.flush()
        answer = self.lines.get(timeout=600)
        if answer is None:
            raise RuntimeError(f"the stream ended: {self.proc.stderr.read().decode()}")
        return json.loads(answer)

    def close(self) -> int:
        """EOF; the exit code (the stream writes DIR/run.csv then)."""
        assert self.proc.stdin is not None and self.proc.stderr is not None
        self.proc.stdin.close()
        code = self.proc.wait(timeout=600)
        said = self.proc.stderr.read().decode()
        if code != 0:
            raise RuntimeError(f"planner stream exit {code}: {said}")
        return code


def drive(plan: Plan, folder: Path) -> list:
    """Every request through the pipe: [(item, kind, target, answer)], kind
    "append" or "retarget", in the order sent."""
    stream, asked = Stream(folder), []
    for i, target in enumerate(plan.targets):
        answer = stream.ask(f"t{i + 1:02d}", target)
        asked.append((i, "append", target, answer))
        if answer["ok"] and i in plan.shifts:
            shift, frac = plan.shifts[i]
            at = answer["at"] + frac * (answer["append_at"] - answer["at"])
            moved = target + shift
            asked.append((i, "retarget", moved, stream.ask(f"t{i + 1:02d}s", moved, at)))
    stream.close()
    return asked


def reached(asked: list) -> list:
    """The targets the run reaches: (item, kind, target, answer) of every
    accepted leg that no accepted retarget replaced."""
    final: dict = {}
    for item, kind, target, answer in asked:
        if answer["ok"]:
            final[item] = (item, kind, target, answer)
    return [final[k] for k in sorted(final)]


def command(*args, timeout: float = 1800) -> subprocess.CompletedProcess:
    """``planner ARGS`` in a subprocess, in the repository."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "planner", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


def simulate_all(run_csv: Path, damping=DAMPING) -> dict:
    """``planner simulate PROBLEM CSV --damping Z --json`` at each Z: Z ->
    its JSON object (``ok``, ``min_tension``, ``max_error``, ``slack_event_count``)."""
    out = {}
    for zeta in damping:
        done = command("simulate", PROBLEM, str(run_csv), "--damping", str(zeta), "--json")
        out[zeta] = json.loads(done.stdout)
    return out


@dataclass(frozen=True)
class Reached:
    """How the run passes one target (m, m/s): the closest row; the closest
    approach between rows (p + v tau + a tau^2 / 2 about that row, |tau| <=
    one row) and the speed there; the slowest row within :data:`WINDOW` of
    the leg's reach (where the platform turns) and its distance; the
    stream's own ``miss_m``."""

    item: int
    kind: str
    row_miss: float
    miss: float
    speed: float
    turn_speed: float
    turn_miss: float
    said: float


def target_figures(run: dict, final: list) -> list:
    """A :class:`Reached` per target the run reaches, from the CSV's x, y,
    z, vx, vy, vz, ax, ay, az columns."""
    p, v, a = (np.c_[run[f"{c}x"], run[f"{c}y"], run[f"{c}z"]] for c in ("", "v", "a"))
    speed = np.linalg.norm(v, axis=1)
    tau = np.linspace(-1.0, 1.0, 401)[:, None] * (run["t"][1] - run["t"][0])
    out = []
    for item, kind, target, answer in final:
        near = np.flatnonzero(np.abs(run["t"] - answer["reach"]) <= WINDOW)
        d = np.linalg.norm(p[near] - target, axis=1)
        k, slow = near[int(np.argmin(d))], int(np.argmin(speed[near]))
        q = p[k] + v[k] * tau + a[k] * tau ** 2 / 2
        j = int(np.argmin(np.linalg.norm(q - target, axis=1)))
        out.append(Reached(item, kind, float(d.min()), float(np.linalg.norm(q[j] - target)),
                           float(np.linalg.norm(v[k] + a[k] * tau[j])),
                           float(speed[near][slow]), float(d[slow]), answer["miss_m"]))
    return out


def legs_verified(asked: list) -> list:
    """Every accepted leg checked on its own (:func:`check_csv`, verifier
    only): the run as it stood when it was accepted, the rows before its
    ``at`` then its CSV whole.  [(id, ok, summary)]."""
    robot = planner.load_problem(ROOT / PROBLEM).robot
    rows, out = None, []
    with tempfile.TemporaryDirectory() as tmp:
        for _, _, _, answer in asked:
            if not answer["ok"]:
                continue
            leg = planner.read_csv(answer["csv"], required=ALL_COLUMNS[1:])
            rows = leg if rows is None else \
                {c: np.r_[rows[c][rows["t"] < answer["at"]], leg[c]] for c in ALL_COLUMNS}
            path = Path(tmp) / "leg.csv"
            write_columns(path, rows)
            result = check_csv(robot, path, simulate=False)
            out.append((answer["id"], result.ok, result.report.summary().splitlines()[0]
                        if result.report is not None else "; ".join(result.disagreements)))
    return out


@dataclass
class Demo:
    """What :func:`run_demo` measured."""

    plan: Plan
    asked: list
    run_csv: Path
    check: subprocess.CompletedProcess
    simulated: dict
    targets: list
    legs: list
    wall_s: float


def run_demo(folder, targets: int = 30, retargets: int = 10, seed: int = 27,
             damping=DAMPING, legs: bool = True) -> Demo:
    """The whole demo in ``folder`` (made; the stream's DIR): requests,
    stream, check, simulate at each of ``damping``, the targets' figures
    and (``legs``) every leg checked on its own."""
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    plan = make_plan(targets, retargets, seed)
    t0 = time.perf_counter()
    asked = drive(plan, folder)
    wall = time.perf_counter() - t0
    run_csv = folder / "run.csv"
    check = command("check", PROBLEM, str(run_csv))
    simulated = simulate_all(run_csv, damping)
    run = planner.read_csv(run_csv, required=ALL_COLUMNS)
    return Demo(plan, asked, run_csv, check, simulated, target_figures(run, reached(asked)),
                legs_verified(asked) if legs else [], wall)


def plan_summary(plan: Plan) -> str:
    """The requests in words: how far out, how many beyond the SEW, the shifts."""
    from planner.robot.workspace import in_static_workspace
    robot = planner.load_problem(ROOT / PROBLEM).robot
    r = np.linalg.norm(plan.targets[:, :2], axis=1)
    outside = ~in_static_workspace(robot, plan.targets)
    moved = np.array([plan.targets[i] + s for i, (s, _) in plan.shifts.items()]).reshape(-1, 3)
    sizes = [1e3 * np.linalg.norm(s) for s, _ in plan.shifts.values()]
    fracs = [f for _, f in plan.shifts.values()]
    return (f"{len(r)} targets {r.min():.2f} to {r.max():.2f} m from the SEW's centre axis, "
            f"{outside.sum()} outside the SEW; shifted: "
            f"{', '.join(f't{i + 1:02d}' for i in plan.shifts)} by "
            + (f"{min(sizes):.0f} to {max(sizes):.0f} mm at {min(fracs):.2f} to "
               f"{max(fracs):.2f} of the approach, "
               f"{(~in_static_workspace(robot, moved)).sum()} of them outside the SEW"
               if sizes else "-"))


def p50_max(values) -> str:
    v = np.asarray(values, dtype=float)
    return "-" if not len(v) else f"{np.percentile(v, 50):.0f} / {v.max():.0f}"


def report(demo: Demo) -> str:
    """The measured figures, as Markdown tables."""
    ok = [a for *_, a in demo.asked if a["ok"]]
    lines = ["| requests | accepted | refused | appends accepted | retargets accepted "
             "| solve_ms p50 / max | total_ms p50 / max | run duration | stream wall time |",
             "|---|---|---|---|---|---|---|---|---|"]
    kinds = {k: [a for _, kk, _, a in demo.asked if kk == k] for k in ("append", "retarget")}
    run = planner.read_csv(demo.run_csv, required=ALL_COLUMNS)
    lines.append(
        f"| {len(demo.asked)} | {len(ok)} | {len(demo.asked) - len(ok)} "
        f"| {sum(a['ok'] for a in kinds['append'])} of {len(kinds['append'])} "
        f"| {sum(a['ok'] for a in kinds['retarget'])} of {len(kinds['retarget'])} "
        f"| {p50_max([a['solve_ms'] for a in ok])} | {p50_max([a['total_ms'] for a in ok])} "
        f"| {run['t'][-1]:.3f} s ({len(run['t'])} rows) | {demo.wall_s:.1f} s |")
    refused = [(a["id"], a["error"]) for *_, a in demo.asked if not a["ok"]]
    lines += ["", "Refused:" if refused else "Refused: none"]
    lines += [f"- {rid}: {why}" for rid, why in refused]
    first = (demo.check.stdout or demo.check.stderr).splitlines()
    lines += ["", f"`planner check`: exit {demo.check.returncode}: "
              f"{first[0] if first else ''}", "",
              "| damping ratio | exit | slack events | smallest tension | tracking (largest "
              "error) |", "|---|---|---|---|---|"]
    for zeta, s in demo.simulated.items():
        lines.append(f"| {zeta:g} | {0 if s['ok'] else 1} | {s['slack_event_count']} "
                     f"| {s['min_tension']:.3f} N | {1e3 * s['max_error']:.4f} mm |")
    if demo.legs:
        bad = [rid for rid, good, _ in demo.legs if not good]
        lines += ["", f"Accepted legs checked on their own (the run as it stood, then the leg "
                  f"whole): {len(demo.legs) - len(bad)} of {len(demo.legs)} pass"
                  + (f"; fail: {', '.join(bad)}" if bad else "")]
    kept = [(i, a["kept_miss_m"]) for i, kind, _, a in demo.asked
            if a.get("ok") and a.get("kept_miss_m") is not None]
    loose = [f"t{i + 1:02d} ({1e3 * m:.3f} mm)" for i, m in kept if m > 1e-4]
    lines += ["", f"Appends that kept the earlier target's pass within 0.1 mm (kept_miss_m): "
              f"{len(kept) - len(loose)} of {len(kept)}"
              + (f"; not: {', '.join(loose)}" if loose else "")]
    lines += ["", "| target | its leg | closest row | closest approach | speed there "
              f"| slowest row within {WINDOW:g} s of reach | its distance | stream's miss_m |",
              "|---|---|---|---|---|---|---|---|"]
    for r in demo.targets:
        lines.append(f"| t{r.item + 1:02d} | {r.kind} | {1e3 * r.row_miss:.3f} mm "
                     f"| {1e3 * r.miss:.3f} mm | {1e3 * r.speed:.1f} mm/s "
                     f"| {1e3 * r.turn_speed:.1f} mm/s | {1e3 * r.turn_miss:.3f} mm "
                     f"| {1e3 * r.said:.3f} mm |")
    return "\n".join(lines)


def goals(demo: Demo) -> str:
    """Each goal of the demo, met or not, with the figure that decides it."""
    misses = [r.miss for r in demo.targets]
    speeds = [r.speed for r in demo.targets]
    turns = [r.turn_miss for r in demo.targets]
    slow = [r.turn_speed for r in demo.targets]
    worst = max(s["max_error"] for s in demo.simulated.values())
    slack = sum(s["slack_event_count"] for s in demo.simulated.values())
    legs_ok = all(good for _, good, _ in demo.legs) if demo.legs else None
    rows = [("every accepted leg verified", legs_ok,
             f"{sum(g for _, g, _ in demo.legs)} of {len(demo.legs)} legs pass check_csv"),
            ("run.csv passes planner check", demo.check.returncode == 0,
             f"exit {demo.check.returncode}"),
            ("no slack at any damping ratio", slack == 0 and all(
                s["ok"] for s in demo.simulated.values()), f"{slack} slack events"),
            ("tracking <= 2 mm", worst <= TRACKING_GOAL, f"largest {1e3 * worst:.4f} mm"),
            ("every target within 0.1 mm", max(misses) <= MISS_GOAL,
             f"closest approach: worst {1e3 * max(misses):.3f} mm, median "
             f"{1e3 * np.median(misses):.3f} mm; {sum(m > MISS_GOAL for m in misses)} of "
             f"{len(misses)} over 0.1 mm"),
            ("at zero velocity", None, f"speed at the closest approach {1e3 * min(speeds):.1f} "
             f"to {1e3 * max(speeds):.1f} mm/s (median {1e3 * np.median(speeds):.1f})"),
            ("within 0.1 mm where it turns", max(turns) <= MISS_GOAL,
             f"the slowest row ({1e3 * min(slow):.1f} to {1e3 * max(slow):.1f} mm/s) "
             f"{1e3 * min(turns):.3f} to {1e3 * max(turns):.3f} mm from the target (median "
             f"{1e3 * np.median(turns):.3f}); {sum(m > MISS_GOAL for m in turns)} of "
             f"{len(turns)} over 0.1 mm")]
    out = ["| goal | met | measured |", "|---|---|---|"]
    for goal, met, figure in rows:
        out.append(f"| {goal} | {'-' if met is None else 'yes' if met else 'NO'} | {figure} |")
    return "\n".join(out)


def picture(demo: Demo, path) -> Path:
    """The path of P from above over the SEW (:func:`planner.plots.pathview.draw_top_view`),
    the inradius circle, the belt, the targets: reached (dots), shifted by a
    retarget (stars, an arrow from the dropped one), refused (crosses)."""
    from matplotlib.patches import Circle, Rectangle
    from planner.plots.common import finish, new_figure
    from planner.plots.pathview import draw_top_view
    from planner.robot.workspace import in_static_workspace
    robot = planner.load_problem(ROOT / PROBLEM).robot
    run = planner.read_csv(demo.run_csv, required=ALL_COLUMNS)
    p = np.c_[run["x"], run["y"], run["z"]]
    fig = new_figure((8.0, 6.6))
    ax = fig.add_subplot(1, 1, 1)
    draw_top_view(ax, robot, p, ~in_static_workspace(robot, p))
    ax.add_patch(Rectangle((-BELT_HALF - 0.05, BELT_Y - BELT_WIDTH / 2), 2 * BELT_HALF + 0.1,
                           BELT_WIDTH, color="#bbbbbb", alpha=0.35, zorder=1))
    ax.add_patch(Circle((0.0, 0.0), 0.231, fill=False, linestyle="--", color="#1b6e1b",
                        zorder=4))
    answers = {(i, k): a for i, k, _, a in demo.asked}
    for i, target in enumerate(demo.plan.targets):
        first, moved = answers.get((i, "append")), answers.get((i, "retarget"))
        if first is None or not first["ok"]:
            ax.scatter(*target[:2], marker="x", s=50, color="black", zorder=12)
        elif moved is not None and moved["ok"]:
            shifted = target + demo.plan.shifts[i][0]
            ax.scatter(*target[:2], s=30, facecolor="none", edgecolor="#555555", zorder=12)
            ax.annotate("", shifted[:2], target[:2], zorder=12,
                        arrowprops={"arrowstyle": "->", "color": "#ff7f0e"})
            ax.scatter(*shifted[:2], marker="*", s=120, color="#ff7f0e", edgecolor="black",
                       linewidth=0.5, zorder=13)
        else:
            ax.scatter(*target[:2], s=30, color="#1f77b4", edgecolor="black", linewidth=0.5,
                       zorder=12)
    ax.set_title(f"conveyor: {len(demo.plan.targets)} picks, {len(demo.plan.shifts)} "
                 "shifted mid-approach (stars); dashed: SEW inradius 0.231 m; grey: belt",
                 fontsize=9, loc="left")
    out = finish(fig, path)
    assert isinstance(out, Path)
    return out


def offline_reference(folder) -> Reached:
    """The same figures for ``planner plan PROBLEM`` (the offline plan of one
    swing to its target [0.7, 0, -1.2], with its stops put back), to compare."""
    csv = Path(folder) / "offline" / "p2p_single_sec7.csv"
    done = command("plan", PROBLEM, "-o", str(csv), "-q")
    if done.returncode != 0:
        raise RuntimeError(done.stderr)
    run = planner.read_csv(csv)
    problem = planner.load_problem(ROOT / PROBLEM)
    target = np.asarray(problem.motion.targets[0], dtype=float)
    p = np.c_[run["x"], run["y"], run["z"]]
    reach = float(run["t"][int(np.argmin(np.linalg.norm(p - target, axis=1)))])
    return target_figures(run, [(0, "plan", target, {"reach": reach, "miss_m": np.nan})])[0]


def single_leg(target=(0.7, 0.0, -1.2)) -> tuple:
    """One online leg alone, from rest at the start to ``target``
    (:class:`planner.online.OnlinePlanner`, in this process): its
    :class:`Reached` from its rows, and the played motion itself at the
    centre of the kernel over the planned reach (t = reach + h, h half the
    kernel's width: where a symmetric kernel passes a balanced stop at
    rest): its distance to the target (m), its speed (m/s), and the largest
    |j(reach - u) + j(reach + u)| of the plan within h (m/s^3: zero when
    the jerks about the target are odd)."""
    from planner.online import OnlinePlanner
    from planner.online.run import smoothed_run
    online = OnlinePlanner(planner.load_problem(ROOT / PROBLEM))
    leg = online.start(list(target))
    if not leg.ok:
        raise RuntimeError(leg.error)
    answer = {"reach": leg.reach, "miss_m": leg.miss_m}
    rows = target_figures(leg.rows, [(0, "start", np.asarray(target), answer)])[0]
    running, h = online._running, online.width / 2
    assert online.run is not None and running is not None
    there = smoothed_run(online.run, online.width).evaluate([running.reach + h])
    u = np.linspace(1e-4, h, 200)
    plan = running.motion
    odd = plan.evaluate(running.reach - u).j + plan.evaluate(running.reach + u).j
    return (rows, float(np.linalg.norm(there.p[0] - target)), float(np.linalg.norm(there.v[0])),
            float(np.abs(odd).max()))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--targets", type=int, default=30)
    ap.add_argument("--retargets", type=int, default=10)
    ap.add_argument("--seed", type=int, default=27)
    ap.add_argument("--out", default="out/conveyor", help="the stream's DIR (a new folder)")
    ap.add_argument("--picture", default="docs/img/online_conveyor.png")
    args = ap.parse_args(argv)
    demo = run_demo(args.out, args.targets, args.retargets, args.seed)
    print(f"conveyor: {args.targets} targets, {args.retargets} retargets, seed {args.seed}; "
          f"{platform.python_implementation()} {platform.python_version()}, "
          f"{os.cpu_count()} cores; {time.strftime('%Y-%m-%d')}")
    print(plan_summary(demo.plan) + "\n")
    print(report(demo))
    print()
    print(goals(demo))
    ref = offline_reference(args.out)
    print(f"\noffline reference (planner plan {PROBLEM}, measured alike): closest approach "
          f"{1e3 * ref.miss:.4f} mm at {1e3 * ref.speed:.2f} mm/s")
    one, rest, still, odd = single_leg()
    print(f"one online leg alone (start from rest to [0.7, 0, -1.2]): closest approach "
          f"{1e3 * one.miss:.3f} mm at {1e3 * one.speed:.1f} mm/s; slowest row "
          f"{1e3 * one.turn_speed:.1f} mm/s, {1e3 * one.turn_miss:.3f} mm away; "
          f"miss_m {1e3 * one.said:.3f} mm; at reach + h: {1e3 * rest:.3f} mm from the target "
          f"at {1e3 * still:.3f} mm/s (jerks about the target odd within {odd:.2g} m/s^3)")
    print(f"\npicture: {picture(demo, args.picture)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
