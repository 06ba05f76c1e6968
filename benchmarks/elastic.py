"""Do the plans hold on elastic cables?  Every example and every template.

For each problem file in problems/ and each ``planner init`` template:

- *rigid*: the planner's own motion (no smoothing), exported the way
  versions before the stretch compensation did (drum columns following the
  geometric lengths), played on the nominal elastic simulation;
- *elastic*: what ``planner plan`` exports now (smoothed, stretch and damping
  fed forward, re-planned with a back-off where the gate asked for it),
  played on the same simulation (the gate of ``plan``).

"plan" is ``solve`` without the gate, "gate" the simulation on its own.

Prints one markdown table: durations, simulated minimum tension (and the
threshold tau_min / 2), tracking error, tilt, and the time the gate adds to
the plan.  Run: ``python benchmarks/elastic.py`` (a few minutes);
``--docs docs/img`` also draws p2p_single before and after (rigid vs
simulated tensions) into that folder.

``python benchmarks/elastic.py --range [cubic] [linear]`` prints the other
table (:func:`damping_table`): every plan played over the damping ratios
0 to 0.2 with the drive's playback (half an hour or so for both);
``--match A,B`` keeps the problems whose name holds A or B (e.g.
``--match p2p,point-to-point``).
"""

from __future__ import annotations

import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

import planner
from planner.export.export import csv_columns
from planner.simulate.gate import _CACHE, elastic_gate
from planner.robot.robot import PAIR_NAMES
from planner.simulate import simulate
from planner.solve import solve
from planner.robot.winch import home_lengths

ROOT = Path(__file__).resolve().parents[1]


def _planner(kind):
    if kind == "periodic":
        from planner.motions.periodic import plan_periodic
        return plan_periodic
    if kind == "path":
        from planner.motions.path import plan_path
        return plan_path
    from planner.motions.point_to_point import plan_point_to_point
    return plan_point_to_point


def geometric_columns(robot, samples) -> dict:
    """CSV columns whose drum columns follow the geometric lengths (the
    export before the stretch was fed forward)."""
    cols = csv_columns(robot, samples)
    r_eff = robot.winch.effective_radius
    home = home_lengths(robot)
    from planner.robot.winch import cable_rates
    rho, rho_d, _, _ = cable_rates(robot, samples.p, samples.v)
    for k, name in enumerate(PAIR_NAMES):
        cols[f"theta_{name}"] = (rho[:, k] - home[k]) / r_eff
        cols[f"omega_{name}"] = rho_d[:, k] / r_eff
    return cols


def problems():
    """(name, path) of every example and template, or of those ``--match`` names."""
    keep = sys.argv[sys.argv.index("--match") + 1].split(",") if "--match" in sys.argv else [""]
    yield from ((name, path) for name, path in _problems() if any(k in name for k in keep))


def _problems():
    for path in sorted((ROOT / "problems").glob("*.yaml")):
        yield path.stem, path
    tmp = Path(tempfile.mkdtemp())
    for layout in ("sec7", "general"):
        for motion in ("periodic", "point-to-point", "path"):
            text = subprocess.run([sys.executable, "-m", "planner.cli", "init", "--layout",
                                   layout, "--motion", motion], capture_output=True, text=True,
                                  check=True).stdout
            path = tmp / f"init_{layout}_{motion}.yaml"
            path.write_text(text)
            yield path.stem, path


def figures(folder: Path) -> None:
    """p2p_single on elastic cables: the rigid plan with geometric drums, and
    the exported plan."""
    from planner.motions.point_to_point import plan_point_to_point
    from planner.simulate import plot_simulation
    prob = planner.load_problem(ROOT / "problems" / "p2p_single_sec7.yaml")
    robot, rate = prob.robot, prob.output.rate
    rigid = plan_point_to_point(robot, prob.motion, rate)
    before = simulate(robot, geometric_columns(robot, rigid.trajectory.sample(rate)))
    plot_simulation(before, folder / "elastic_p2p_single_before.png",
                    title="before: the rigid plan, drums on the geometric lengths")
    after = simulate(robot, csv_columns(robot, solve(prob).trajectory.sample(rate)))
    plot_simulation(after, folder / "elastic_p2p_single_after.png",
                    title="after: smoothed, stretch and damping fed forward")
    print(f"wrote {folder}/elastic_p2p_single_before.png and _after.png\n")


#: The damping ratios every plan is played at (``--range``).
ZETAS = (0.0, 0.01, 0.05, 0.1, 0.2)


def with_playback(path: Path, playback: str, folder: Path) -> Path:
    """The problem file at ``path`` with ``robot.winch.playback`` set, in
    ``folder``: planned as ``planner plan`` plans that file (its row rate the
    playback's default when the file gives none)."""
    data = yaml.safe_load(path.read_text())
    if data["robot"].get("winch") is not None:
        data["robot"]["winch"]["playback"] = playback
    out = folder / f"{path.stem}-{playback}.yaml"
    out.write_text(yaml.safe_dump(data))
    return out


def damping_table(playbacks) -> None:
    """Every example and template planned as ``planner plan`` does (the gate
    over the default damping range), once per drive playback (the file with
    ``robot.winch.playback`` set, :func:`with_playback`), then played at each
    of :data:`ZETAS` with that playback: row rate, duration, plan time, the
    back-off, the smallest tension and largest tracking error at each ratio,
    and the default step's error on the nominal smallest tension against
    dt / 4."""
    folder = Path(tempfile.mkdtemp())
    print("| problem | playback | rate (Hz) | duration (s) | plan (s) | kernel x | tau_min + (N) | "
          + " | ".join(f"zeta {z:g}: min tension (N) / tracking (mm)" for z in ZETAS)
          + " | step error (mN) |")
    print("|---|---|---:|---:|---:|---:|---:|" + "---|" * len(ZETAS) + "---:|")
    for name, path in problems():
        for playback in playbacks:
            prob = planner.load_problem(with_playback(path, playback, folder))
            robot, rate = prob.robot, prob.output.rate
            t0 = time.perf_counter()
            res = solve(prob)
            t_plan = time.perf_counter() - t0
            if not res.success:
                print(f"| {name} | {playback} | {rate:g} | FAILED | {t_plan:.1f} | "
                      f"{res.message[-120:]} |" + " |" * (len(ZETAS) + 2))
                continue
            cols = csv_columns(robot, res.trajectory.sample(rate))
            runs = [simulate(robot, cols, damping=z, playback=playback) for z in ZETAS]
            nominal = simulate(robot, cols, playback=playback)
            fine = simulate(robot, cols, playback=playback, dt=nominal.settings["dt"] / 4)
            step = nominal.figures["min_tension"] - fine.figures["min_tension"]
            b = res.details.smoothing.backoff if res.details.smoothing else None
            print(f"| {name} | {playback} | {rate:g} | {res.trajectory.duration:.3f} "
                  f"| {t_plan:.1f} | {b.smoothing_factor if b else 1.0:.3g} "
                  f"| {b.tension_N if b else 0.0:.2f} | "
                  + " | ".join(f"{r.figures['min_tension']:.3f} / {1e3 * r.max_error:.2f}"
                               for r in runs)
                  + f" | {1e3 * step:+.2f} |")
            sys.stdout.flush()


def main() -> None:
    if "--range" in sys.argv:
        rest = sys.argv[sys.argv.index("--range") + 1:]
        damping_table([p for p in rest if p in ("cubic", "linear")] or ["cubic", "linear"])
        return
    if "--docs" in sys.argv:
        figures(Path(sys.argv[sys.argv.index("--docs") + 1]))
    print(f"# {platform.platform()}, {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}, numpy {np.__version__}\n")
    print("| problem | rigid duration (s) | rigid on elastic cables | elastic duration (s) "
          "| +% | min tension (N) | threshold (N) | tracking (mm) | tilt (deg) "
          "| plan (s) | gate (s) | gate / plan |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, path in problems():
        prob = planner.load_problem(path)
        robot, rate = prob.robot, prob.output.rate
        rigid = _planner(prob.motion.type)(robot, prob.motion, rate)
        before = "-"
        if rigid.success:
            try:
                old = simulate(robot, geometric_columns(robot, rigid.trajectory.sample(rate)))
                before = ("holds" if old.ok and not old.slack else
                          f"slack at {old.slack[0].start:.3f} s" if old.slack else
                          f"strays {1e3 * old.max_error:.3g} mm")
            except ValueError as exc:       # e.g. not at rest at the ends
                before = f"not playable ({str(exc)[:40]})"
        t0 = time.perf_counter()
        res = solve(prob, simulate=False)
        t_plan = time.perf_counter() - t0
        if not res.success:
            print(f"| {name} | {rigid.trajectory.duration if rigid.success else float('nan'):.3f} "
                  f"| {before} | FAILED: {res.message[-80:]} | | | | | | | |")
            continue
        if res.success:                     # the gated plan (re-planned if it must be)
            gated = solve(prob)
            res = gated if gated.success else res
        cols = csv_columns(robot, res.trajectory.sample(rate))
        _CACHE.clear()                      # time the simulation itself
        t0 = time.perf_counter()
        gate = elastic_gate(robot, cols)
        t_gate = time.perf_counter() - t0
        s = gate.summary
        d0 = rigid.trajectory.duration
        d1 = res.trajectory.duration
        print(f"| {name} | {d0:.3f} | {before} | {d1:.3f} | {100 * (d1 / d0 - 1):.1f} "
              f"| {s.min_tension.value_N:.3f} | {s.tension_threshold_N:g} "
              f"| {1e3 * s.max_tracking_error.value_m:.3g} | {s.max_tilt_deg:.2g} "
              f"| {t_plan:.2f} | {t_gate:.2f} | {100 * t_gate / t_plan:.0f} % |"
              + ("" if gate.ok else " GATE FAILS")
              + (f" re-planned: {res.details.smoothing.backoff.to_dict()}"
                 if res.details.smoothing and res.details.smoothing.backoff else ""))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
