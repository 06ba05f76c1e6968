"""Which solver should the online layer use (issue 27)?  Measured figures.

On the robots of problems/p2p_single_sec7.yaml and problems/p2p_general.yaml:

(a) the cold min-time plan as the planner makes it (IPOPT: coarse solve, fine
    solve, verification), first in the process, then a cold solve of the
    final program from the planner's pendulum-swing guess by each solver;
(b) warm re-solves: the final program re-solved from the optimum with one
    target moved by 1-5 cm in a random direction (an online retarget), the
    same ``--moves`` random moves for every solver: median / p90 / max solve
    time and iterations, and how many results the verifier passes at 1 kHz
    (planner.solve.check of the whole motion) and how far their duration is
    from IPOPT's warm optimum of the same move.

The solvers: IPOPT as configured today (planner.optimize.transcription
IPOPT_OPTIONS) from the previous optimum (primal only), IPOPT with the
planner's warm-start options and the previous multipliers (WARM_NEAR_OPTIMUM),
the same with the stage derivatives compiled to C (planner.optimize.compiled),
fatrop on the stage-major form of the program (benchmarks/solvers_ocp.py;
``structure_detection: auto``; the CasADi interface takes no multipliers, so
a primal warm start with a small initial barrier), and sqpmethod with hpipm
(the OCP structure given; exact Hessian regularised) and with qpOASES
(one move only: one solve takes tens of seconds).

Usage:  python benchmarks/solvers.py [--moves 30] [--seed 0] [--cap 90]
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time

import casadi as ca
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from solvers_ocp import StageMajor  # noqa: E402

from planner.motions.point_to_point import WARM_NEAR_OPTIMUM, PointToPointProblem  # noqa: E402
from planner.motions.point_to_point.report import whole  # noqa: E402
from planner.motions.swings import swing_guess  # noqa: E402
from planner.optimize import compiled  # noqa: E402
from planner.optimize.transcription import IPOPT_OPTIONS, JerkTrajectory, node_times  # noqa: E402
from planner.problem.problem import load_problem  # noqa: E402
from planner.solve import check  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
PROBLEMS = ("p2p_single_sec7", "p2p_general")
FATROP = {"mu_init": 1e-5, "bound_push": 1e-8, "bound_frac": 1e-8, "tolerance": 1e-6,
          "max_iter": 400, "print_level": 0}
SQP = {"print_time": False, "print_header": False, "print_iteration": False,
       "print_status": False, "max_iter": 50, "tol_pr": 1e-8, "tol_du": 1e-8,
       "convexify_strategy": "regularize", "error_on_fail": False}


class Case:
    """A problem planned cold, its final program and optimum, and the moves."""

    def __init__(self, name: str, moves: int, seed: int):
        doc = load_problem(os.path.join(HERE, "..", "problems", f"{name}.yaml"))
        m = doc.motion
        self.name, self.robot = name, doc.robot
        self.problem = PointToPointProblem(doc.robot, m.start, m.targets, m.end, m.objective,
                                           doc.output.rate)
        start = time.perf_counter()
        result = self.problem.solve()
        self.plan_time = time.perf_counter() - start
        self.plan_ok = bool(result.success)
        best = [a for a in self.problem.attempts if a.verified][-1]
        self.plan_iterations = sum(max(a.iterations, 0) for a in self.problem.attempts)
        self.prog, self.base = best.program, best.solution
        self.stops = np.array(self.problem.plan_stops)
        rng = np.random.default_rng(seed)
        targets = np.arange(1, len(self.stops) - (0 if self.problem.mirrored else 1))
        self.moves = []
        for _ in range(moves):
            d = rng.normal(size=3)
            self.moves.append((int(rng.choice(targets)),
                               d / np.linalg.norm(d) * rng.uniform(0.01, 0.05)))

    def move(self, i=None, shift=None) -> None:
        """Fix the program's stops with target i moved by ``shift`` (None: back)."""
        stops = self.stops.copy()
        if i is not None:
            stops[i] = stops[i] + shift
        self.problem.fix_stops(self.prog, stops, not self.problem.mirrored)

    def verdict(self, z) -> tuple:
        """(verified at 1 kHz, duration s) of a program vector."""
        vals = self.prog.unpack(z)
        traj = JerkTrajectory(node_times(vals["T"].ravel(), self.prog.n), vals["X"].T,
                              vals["J"].T)
        try:
            ok = check(self.robot, whole(self.problem, traj), 1000.0).feasible
        except ValueError:
            ok = False
        return bool(ok), float(np.sum(vals["T"]))

    def guess(self):
        """The planner's first start (one half swing) on the final program."""
        guess, legs = swing_guess(self.robot, self.stops, 1, not self.problem.mirrored)
        return self.prog.guess_from(guess, legs)


def ipopt_runner(case, options, warm: bool, compile_: bool):
    """A solve(z0, multipliers) -> (z, iterations, seconds, success) on IPOPT."""
    prog = case.prog
    if compile_:
        with compiled.compiling():
            prog._compiled, prog._nlp = True, None
            prog._ensure_nlp()
        if not prog.compiled:
            raise RuntimeError("the stage derivatives did not compile")
    else:
        prog._compiled, prog._nlp = False, None
    opts = dict(options, **{"ipopt.max_iter": 400})

    def solve(z0, lam):
        sol = prog.solve(z0, warm=lam if warm else None, options=opts)
        return sol.z, sol.iterations, sol.solve_time, sol.success, sol
    return solve


def casadi_runner(case, plugin: str):
    """fatrop or sqpmethod+hpipm/qpoases on the stage-major form."""
    sm = StageMajor(case.prog, case.problem.jerk_weight)
    if plugin == "fatrop":
        opts = {"structure_detection": "auto", "equality": sm.equality, "fatrop": FATROP,
                "print_time": False}
        solver = ca.nlpsol("fatrop", "fatrop", sm.nlp, opts)
    else:
        counts = [0] * (sm.K + 1)
        for kind, k, size in sm._kinds:
            if kind != "gap":
                counts[k] += size
        qp = {"hpipm": {"N": sm.K, "nx": [sm.ns] * (sm.K + 1), "nu": [3] * sm.K + [0],
                        "ng": counts},
              "qpoases": {"printLevel": "none", "sparse": True}}[plugin]
        solver = ca.nlpsol("sqp", "sqpmethod", sm.nlp,
                           dict(SQP, qpsol=plugin, qpsol_options=dict(qp, error_on_fail=False)))

    def solve(z0, lam):
        sm.refresh()
        args = dict(x0=sm.from_program(z0), lbx=sm.lbx, ubx=sm.ubx, lbg=sm.lbg, ubg=sm.ubg)
        if lam is not None and plugin != "fatrop":
            args["lam_g0"], args["lam_x0"] = sm.multipliers_from_program(lam.lam_g, lam.lam_x) \
                if not isinstance(lam, tuple) else lam
        start = time.perf_counter()
        res = solver(**args)
        elapsed = time.perf_counter() - start
        st = solver.stats()
        z = sm.to_program(np.array(res["x"]).ravel())
        out = (np.array(res["lam_g"]).ravel(), np.array(res["lam_x"]).ravel())
        return z, int(st.get("iter_count", -1)), elapsed, bool(st.get("success", False)), out
    return solve


SOLVERS = {
    "ipopt today (primal start)": lambda c: ipopt_runner(c, IPOPT_OPTIONS, False, False),
    "ipopt warm options + multipliers": lambda c: ipopt_runner(c, WARM_NEAR_OPTIMUM, True, False),
    "ipopt warm, compiled C": lambda c: ipopt_runner(c, WARM_NEAR_OPTIMUM, True, True),
    "fatrop (primal warm start)": lambda c: casadi_runner(c, "fatrop"),
    "sqpmethod + hpipm": lambda c: casadi_runner(c, "hpipm"),
    "sqpmethod + qpoases": lambda c: casadi_runner(c, "qpoases"),
}
#: Solvers measured on one move only (a solve takes tens of seconds), and
#: on the smaller program only.
ONE_MOVE = ("sqpmethod + qpoases",)
SMALL_ONLY = ("sqpmethod + qpoases",)


def measure(case, name, cap: float, reference: dict) -> dict:
    """One solver on a case: its build, its cold solve from the guess, and the
    warm re-solves of the moves (until ``cap`` seconds of solving)."""
    out = {"name": name}
    start = time.perf_counter()
    try:
        solve = SOLVERS[name](case)
    except Exception as exc:                           # report, do not hide
        out["error"] = f"{type(exc).__name__}: {str(exc).strip().splitlines()[-1][:300]}"
        return out
    out["build"] = time.perf_counter() - start
    case.move()
    try:
        out["cold"] = (np.nan, -1, False, np.nan)
        if name not in ONE_MOVE:
            z, it, sec, ok, _ = solve(case.guess(), None)
            out["cold"] = (sec, it, ok and case.verdict(z)[0], case.verdict(z)[1])
        base_z, its, _, ok, base_lam = solve(case.base.z, case.base)
        if not ok:
            out["note"] = f"re-solve of the unmoved optimum did not converge ({its} it)"
    except Exception as exc:
        out["error"] = f"{type(exc).__name__}: {str(exc).strip().splitlines()[-1][:300]}"
        return out
    rows, spent = [], 0.0
    for m, (i, shift) in enumerate(case.moves[:1] if name in ONE_MOVE else case.moves):
        case.move(i, shift)
        z, it, sec, ok, _ = solve(base_z, base_lam)
        verified, duration = case.verdict(z)
        if name.startswith("ipopt warm options"):
            reference[m] = duration
        rows.append((sec, it, ok, verified, duration - reference.get(m, np.nan)))
        spent += sec
        if spent > cap:
            break
    case.move()
    out["rows"] = rows
    return out


def report(case, results) -> None:
    print(f"\n## {case.name}: {case.prog.intervals} intervals, {case.prog.variable_count()} "
          f"variables, {case.prog.constraint_count()} rows")
    print(f"(a) planner cold plan (IPOPT, first in process): {case.plan_time * 1e3:.0f} ms, "
          f"{case.plan_iterations} iterations over {len(case.problem.attempts)} solves, "
          f"verified {case.plan_ok}")
    print("\n| solver | build s | cold from guess: ms, it, verified | warm moves | "
          "solve ms p50 / p90 / max | iterations p50 / p90 / max | converged | verified | "
          "duration - IPOPT warm, max |, ms |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in results:
        if "error" in r:
            print(f"| {r['name']} | - | error: {r['error']} | | | | | | |")
            continue
        rows = np.array(r["rows"], dtype=float)
        sec, it = rows[:, 0] * 1e3, rows[:, 1]
        gap = np.nanmax(np.abs(rows[:, 4])) * 1e3 if np.any(np.isfinite(rows[:, 4])) else np.nan
        c = r["cold"]
        print(f"| {r['name']} | {r['build']:.2f} | {c[0] * 1e3:.0f}, {c[1]}, {c[2]} | "
              f"{len(rows)} | {np.median(sec):.1f} / {np.percentile(sec, 90):.1f} / "
              f"{sec.max():.1f} | {np.median(it):.0f} / {np.percentile(it, 90):.0f} / "
              f"{it.max():.0f} | {int(rows[:, 2].sum())}/{len(rows)} | "
              f"{int(rows[:, 3].sum())}/{len(rows)} | {gap:.3f} |")
        if "note" in r:
            print(f"|   note: {r['note']} | | | | | | | | |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moves", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cap", type=float, default=90.0,
                    help="seconds of warm solves per solver and problem")
    ap.add_argument("--only", nargs="*", default=None, help="solver names to run")
    args = ap.parse_args()
    print(f"machine: {platform.platform()}, {platform.machine()}, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}, casadi {ca.__version__}")
    for name in PROBLEMS:
        case = Case(name, args.moves, args.seed)
        reference: dict = {}
        names = [n for n in SOLVERS if (args.only is None or n in args.only)
                 and not (n in SMALL_ONLY and case.prog.intervals > 50)]
        order = sorted(names, key=lambda n: not n.startswith("ipopt warm options"))
        results = {n: measure(case, n, args.cap, reference) for n in order}
        report(case, [results[n] for n in names])


if __name__ == "__main__":
    main()
