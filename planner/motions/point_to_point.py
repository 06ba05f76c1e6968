"""Optimal point-to-point motions beyond the static workspace (paper Sec. 7, ref. [5]).

The platform starts at rest inside the static workspace (SEW), reaches each
target with zero velocity -- but not zero acceleration: outside the SEW it
cannot rest, so at a target it hangs like a pendulum whose cable forces
point into the A* triangle -- and ends at rest.  The motion is C2 and of
bounded, piecewise-constant jerk.

How it is planned
-----------------
:class:`PointToPointProblem` holds the robot and the stops (start, targets,
end).  It transcribes the motion with a :class:`~planner.optimize.transcription.JerkTranscription`
(one segment per leg; the boundary conditions p = stop, v = 0 at every
stop, a = 0 at the two rest ends are fixed here, apart from the
transcription) and solves, in this order:

1. **Min-time** (every objective starts here): minimise sum T_s plus a tiny
   jerk regularisation ``jerk_weight`` * integral |j|^2 (1e-8 s^6/m^2 by
   default: 0.1-1 % of the duration for the Sec. 7 robot; it picks one of the
   many bang-bang-like optima and keeps the jerk finite where no winch jerk
   limit does).  Initial guesses, tried until one converges to a verified
   motion:

   - pendulum swings: each leg a chain of ``k`` half-periods of the linear
     pendulum (omega^2 = g / depth) hinged half-way between its turning
     points, which alternate sides with growing amplitude:  k = 1 is a
     single swing, k = 2 a back-swing first (the target lies beyond the
     reach of one swing from rest, about twice the triangle's extent
     towards it), k = 3 two pumps;
   - a continuation in the target distance: the targets pulled towards the
     start by lambda = 0.5, 0.75 and back to 1, each solve starting from
     the previous one (the bounds change, the solver is not rebuilt).

   Each swing guess is solved first on a coarse grid
   (``COARSE_NODES_PER_SEGMENT`` = 12 intervals per leg, each IPOPT
   iteration about a third of the cost), and the fine program starts from
   that motion and its multipliers; from there IPOPT needs 15-16 iterations
   for one target on 100 intervals instead of 26 from the guess.

2. **Verification and refinement.**  The result is checked by the verifier
   at the output rate (:func:`planner.solve.check`).  The program starts
   with the tensions, plane Pi and the winch speed and acceleration, and
   the other groups only where the guess comes near them
   (:meth:`PointToPointProblem.screen`: their rows cost the most, and
   rarely bind); a group the motion violates is added.  A group violated
   between the grid nodes gets a larger back-off, or, for a large
   violation, a grid twice as fine, and on the finest grid (80 intervals
   per leg) the violated group checked at the interval midpoints too
   (:data:`planner.optimize.transcription.refine.POINT_TO_POINT`).  The program is then
   solved again from the previous solution, up to ``refinements`` times.


3. **Min-jerk** / **max-margin** (the other objectives), at a fixed total
   time ``time_factor`` (1.2) times the min-time duration, the split
   between the legs free: minimise integral |j|^2, or maximise the smallest
   tension margin min_i,t min(tau_i - tau_min, tau_max - tau_i) (an extra
   variable below every margin, plus the same tiny jerk regularisation).
   They start from the min-time motion stretched in time.  Max-margin is
   capped by the static margin at the two rest ends.

When no start gives a verified motion, the failure names the constraint that
blocks: the attempt closest to feasible (smallest constraint violation) is
evaluated as a trajectory and checked by the verifier, whose first violation
gives the constraint, cable and time.  Targets that violate a position
constraint by themselves (cable length, plane Pi, quadric Sigma,
interference) are rejected before any solve.
"""

from __future__ import annotations

import time
from typing import Optional

import numpy as np

from ..feasibility.constraints import CONSTRAINTS, POSITION_ONLY, limit
from ..robot.kinetostatics import evaluate
from ..feasibility.result import Result, check
from ..optimize.transcription import (BASE_GROUPS, GROUPS, WARM_OPTIONS, JerkTrajectory,
                                      JerkTranscription, Multipliers, node_times)
from ..optimize.transcription.cache import cached, fingerprint
from ..optimize.transcription.refine import POINT_TO_POINT, solve_refined
from ..feasibility.verify import margins, verify
from ..robot.winch import motor_scale
from ..robot.workspace import in_static_workspace
from .attempts import Attempt, closest, failure, solve_details, why
from .baseline import pendulum_acceleration
from .seed import Restart, Seed
from .swings import SwingGuess, half_swing_time, stretched, swing_guess

# The guesses and the attempts live in their own modules; their public names
# stay importable from here, where they were first.
__all__ = ["Attempt", "COARSE_NODES_PER_SEGMENT", "CONTINUATION", "HALF_SWINGS", "JERK_WEIGHT",
           "NEAR_OPTIMUM_OPTIONS", "NODES_PER_SEGMENT", "POSITION_CONSTRAINTS",
           "PointToPointProblem", "RESTART_ITERATIONS", "SwingGuess", "TIME_FACTOR",
           "WARM_NEAR_OPTIMUM", "default_transcription", "half_swing_time",
           "plan_point_to_point", "stretched", "swing_guess"]

#: Intervals per leg of the default transcription.
NODES_PER_SEGMENT = 40
#: Intervals per leg of the coarse first solve of each start.
COARSE_NODES_PER_SEGMENT = 12
#: IPOPT options of the solves that start near an optimum (the fine solve
#: from the coarse motion, a refinement's re-solve): from there IPOPT's
#: default (a switch to monotone mode when the barrier parameter's free mode
#: stalls) takes up to twice the iterations.
NEAR_OPTIMUM_OPTIONS = {"ipopt.adaptive_mu_globalization": "never-monotone-mode"}
#: ... and with multipliers given (from the coarse solve, the last solve or
#: a seed).  The slacks of the inequality rows start at least 1e-2 inside
#: their bounds (the variables and multipliers at 1e-8, as
#: :data:`planner.optimize.transcription.WARM_OPTIONS`): a carried seed violates
#: some rows, and slacks pushed against their bounds cut IPOPT's steps short
#: for tens of iterations.  On seeded chains out along seven rays from the
#: start of ``problems/p2p_single_sec7.yaml`` (140 points) IPOPT took 3966
#: iterations instead of 4764 and the plans 54.1 s of CPU instead of 61.8 s,
#: the same durations to 1e-5 relative.
WARM_NEAR_OPTIMUM = dict(WARM_OPTIONS, **NEAR_OPTIMUM_OPTIONS,
                         **{"ipopt.warm_start_slack_bound_push": 1e-2,
                            "ipopt.warm_start_slack_bound_frac": 1e-2})
#: IPOPT iterations of a restart's first solve (:meth:`PointToPointProblem._restarted`):
#: the restarts of the examples' smoothing re-plans that converged took 5 to
#: 13; those that did not ran to 200 or 400 (24 s on p2p_general) before the
#: cold starts.
RESTART_ITERATIONS = 100
#: Weight of integral |j|^2 in the min-time objective, s^6/m^2.
JERK_WEIGHT = 1e-8
#: Min-jerk and max-margin: total time = TIME_FACTOR x the min-time duration.
TIME_FACTOR = 1.2
#: Half-swings per leg of the pendulum guesses, tried in this order.
HALF_SWINGS = (1, 2, 3)
#: Target fractions of the continuation.
CONTINUATION = (0.5, 0.75, 1.0)

#: Constraints that depend on the position only (checked at each target first).
POSITION_CONSTRAINTS = POSITION_ONLY


def default_transcription(robot) -> JerkTranscription:
    """The transcription the planner uses unless told otherwise.

    ``NODES_PER_SEGMENT`` intervals per leg, path constraints at the nodes
    with a 0.1 N tension back-off (raised when the verifier finds a dip
    between nodes), and, when the winch has a jerk limit, a bound on each
    Cartesian jerk component of max_jerk / (2 sqrt(3) motor_scale), m/s^3:
    the e.j part of the cable jerk then uses at most half of the motor's
    jerk limit, so the costly winch-jerk rows rarely need to enter the
    program.
    """
    w = robot.winch
    jl = None
    max_jerk = CONSTRAINTS["winch_jerk"].limit(robot)
    if max_jerk is not None:
        jl = 0.5 * max_jerk / (motor_scale(w) * np.sqrt(3.0))
    return JerkTranscription(nodes_per_segment=NODES_PER_SEGMENT, samples_per_interval=1,
                             tension_backoff=0.1, jerk_limit=jl)


# ------------------------------------------------------------------ problem
class PointToPointProblem:
    """The point-to-point problem: robot, stops, objective and solver settings.

    Parameters
    ----------
    robot : Robot
    start : array_like, shape (3,)
        Rest pose inside the static workspace, m.
    targets : array_like, shape (P, 3)
        Zero-velocity targets, m.
    end : array_like, shape (3,), optional
        Final rest pose (default ``start``), m.
    objective : str
        ``"min-time"``, ``"min-jerk"`` or ``"max-margin"``.
    rate : float
        Verification rate, Hz.
    transcription : JerkTranscription, optional
        Default: ``NODES_PER_SEGMENT`` intervals per leg, nodes-only checks
        with a 0.1 N tension back-off (raised when the verifier asks).
    jerk_weight : float
        Regularisation weight of integral |j|^2, s^6/m^2.
    time_factor : float
        Total time of min-jerk and max-margin relative to min-time.
    refinements : int
        Verification rounds (re-solves) allowed per start.
    max_iter : int
        IPOPT iterations allowed per solve.
    iteration_budget : int
        IPOPT iterations (of all solves together) after which no new start
        or refinement begins; the planner then reports the closest attempt.
        The budgets count iterations, not seconds, so that a plan is the
        same on a busy machine as on an idle one.
    seed : planner.motions.seed.Seed, optional
        A neighbouring min-time motion (e.g. ``Result.seed`` of an earlier
        plan) carried onto these stops (:meth:`~planner.motions.seed.Seed.moved`)
        and solved from first, on its grid and with its constraint groups;
        ignored when it cannot be carried (another number of legs, or stops
        that no rotation and scaling about the start relates).
    restart : planner.motions.seed.Restart, optional
        The final min-time solve of an earlier plan of the same stops
        (``Result.restart``, e.g. before the limits were narrowed): solved
        from first, on its grid with its groups, from its solution and
        multipliers (no coarse solve); ignored for other stops.
    mirror : bool
        Plan a min-time swing out to one target and back to the start as a
        half swing and its time reverse (:attr:`mirrored`); False plans both
        legs in one program.
    """

    def __init__(self, robot, start, targets, end=None, objective: str = "min-time",
                 rate: float = 1000.0, transcription: Optional[JerkTranscription] = None,
                 jerk_weight: float = JERK_WEIGHT, time_factor: float = TIME_FACTOR,
                 refinements: int = 4, max_iter: int = 400, iteration_budget: int = 2000,
                 seed: Optional[Seed] = None, mirror: bool = True,
                 restart: Optional[Restart] = None):
        if objective not in ("min-time", "min-jerk", "max-margin"):
            raise ValueError(f"unknown objective {objective!r}")
        self.robot = robot
        self.start = np.asarray(start, dtype=float).reshape(3)
        self.targets = np.asarray(targets, dtype=float).reshape(-1, 3)
        self.end = self.start.copy() if end is None else np.asarray(end, dtype=float).reshape(3)
        self.stops = np.vstack([self.start, self.targets, self.end])
        #: A min-time swing out to one target and back: planned as the half
        #: swing to the target (velocity zero there, acceleration free) and
        #: its time reverse (:meth:`JerkTrajectory.and_back`).  The reverse
        #: meets every limit the half swing meets, and the out-and-back
        #: problem splits at the target into two problems with the same
        #: optimum (the back leg's is the out leg's reversed), so this is the
        #: same optimum from a program of half the size.
        self.mirrored = bool(mirror and objective == "min-time" and len(self.targets) == 1
                             and np.array_equal(self.end, self.start))
        #: The stops of the programs: start and target for a mirrored plan.
        self.plan_stops = self.stops[:2] if self.mirrored else self.stops
        self.objective = objective
        self.rate = float(rate)
        self.transcription = transcription or default_transcription(robot)
        self.jerk_weight = float(jerk_weight)
        self.time_factor = float(time_factor)
        self.refinements = int(refinements)
        self.max_iter = int(max_iter)
        self.iteration_budget = int(iteration_budget)
        self.seed = seed
        self.restart = restart
        self.attempts: list[Attempt] = []
        self._seen = {}

    @property
    def legs(self) -> int:
        """Legs of the programs (one for a mirrored plan)."""
        return len(self.plan_stops) - 1

    # ------------------------------------------------------------ programs
    def program(self, transcription: JerkTranscription, stops=None):
        """The transcribed program with the boundary conditions fixed.

        Rest (v = a = 0) at the first and last node, p = stop and v = 0 at
        every leg joint; the accelerations at the targets are free (and at
        the last node of a mirrored plan, its target).
        """
        prog = transcription.transcribe(self.robot, self.legs)
        self.fix_stops(prog, self.plan_stops if stops is None else stops, not self.mirrored)
        return prog

    @staticmethod
    def fix_stops(prog, stops, rest_end: bool = True):
        """Fix the stop positions (m, shape (legs + 1, 3)) and the velocities,
        the acceleration at the start, and at the last stop when
        ``rest_end`` (else free it there)."""
        for i, p in enumerate(stops):
            node = prog.node(i)
            prog.fix(node, "p", p)
            prog.fix(node, "v", 0.0)
        prog.fix(0, "a", 0.0)
        if rest_end:
            prog.fix(prog.node(len(stops) - 1), "a", 0.0)
        else:
            prog.free(prog.node(len(stops) - 1), "a")

    def cached_program(self, tr: JerkTranscription, kind: str, total_time=None, stops=None):
        """A program for ``tr`` with the objective ``kind``, reused when one of
        the same structure was built before (for this robot and leg count, in
        this process): its bounds are retuned and the stops fixed anew, its
        IPOPT solvers kept."""
        key = (fingerprint(self.robot), self.legs, self.mirrored, tr.structure(), kind,
               self.jerk_weight)
        stops = self.plan_stops if stops is None else stops

        def build():
            prog = self.program(tr, stops)
            self.set_objective(prog, kind, total_time)
            return prog

        def reuse(prog):
            prog.retune(tr)
            self.fix_stops(prog, stops, not self.mirrored)
            if kind != "min-time":
                prog.set_bounds(prog.total_time_handle, total_time, total_time)

        return cached(key, build, reuse)

    def set_objective(self, prog, kind: str, total_time: Optional[float] = None):
        """Objective of ``kind`` on a program (fixed total time for the
        min-jerk and max-margin objectives)."""
        if kind == "min-time":
            prog.minimize(prog.total_time() + self.jerk_weight * prog.jerk_energy())
            return
        prog.total_time_handle = prog.subject_to(prog.total_time(), total_time, total_time,
                                                 "total time")
        if kind == "min-jerk":
            prog.minimize(prog.jerk_energy())
        else:
            margin = prog.add_variable("margin", 1, init=0.0)
            prog.subject_to(prog.tension_margins() - margin, 0.0, np.inf, "tension margin")
            prog.minimize(-margin + self.jerk_weight * prog.jerk_energy())

    # ------------------------------------------------------------ checks
    def check_stops(self) -> Optional[str]:
        """None when the stops can be used, else the reason (one line)."""
        lo = limit(self.robot, "tension")[0]
        for name, p in (("start", self.start), ("end", self.end)):
            if not in_static_workspace(self.robot, p, lo)[0]:
                worst = evaluate(self.robot, p, np.zeros(3)).tensions[0]
                i = int(np.nanargmin(worst))
                return (f"the {name} {np.round(p, 4).tolist()} must be a rest pose inside the "
                        f"static workspace with every tension >= {lo:g} N, but at rest cable "
                        f"{i + 1} would carry {worst[i]:.4g} N")
        for k, p in enumerate(self.targets):
            rep = verify(self.robot, [0.0], p[None, :],
                         pendulum_acceleration(self.robot, p)[None, :])
            for name in POSITION_CONSTRAINTS:
                c = rep.constraints.get(name)
                if c is not None and not c.satisfied:
                    return (f"target {k + 1} {np.round(p, 4).tolist()} is out of reach: "
                            f"{name} is violated there at {c.where} by {-c.margin:.4g} {c.unit} "
                            f"(a position constraint: no motion can reach it)")
        return None

    def screen(self, trajectory) -> tuple:
        """The constraint groups of the first program: ``BASE_GROUPS`` and
        each other group that the guess brings near its limit.

        The winch jerk and the quadric Sigma enter within half of their
        limits.  The cable lengths enter when the guess comes within
        max(0.5 m, 20 % of the range) of rho_max, or when rho_min exceeds the
        singularity margin (rho_k >= h always, as the A* lie on Pi, so the
        plane rows imply rho >= rho_min otherwise).  The verifier adds any
        group that the motion then violates.
        """
        s = trajectory.sample(min(self.rate, 200.0))
        rows = margins(self.robot, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False)
        groups = set(BASE_GROUPS)
        limits = {"winch_jerk": CONSTRAINTS["winch_jerk"].limit(self.robot),
                  "constraint_singularity": 1.0}
        for name, top in limits.items():
            if name in rows and top and rows[name].min() < 0.5 * top:
                groups.add(name)
        lengths = limit(self.robot, "cable_length")
        if lengths is not None:
            lo, hi = lengths
            if lo > limit(self.robot, "singularity_plane") or \
                    hi - self.robot.cable_lengths(s.p).max() < max(0.5, 0.2 * (hi - lo)):
                groups.add("cable_length")
        return tuple(g for g in GROUPS if g in groups)

    # ------------------------------------------------------------ solving
    def _verified(self, tr, z0, kind, total_time, label, stops=None, warm=None, options=None):
        """Solve, verify, refine (:data:`~planner.optimize.transcription.refine.POINT_TO_POINT`):
        the last :class:`Attempt`.

        ``options`` are IPOPT options of the first solve (the re-solves use
        ``NEAR_OPTIMUM_OPTIONS``).  ``stops`` other than the problem's (a
        continuation step) are solved once, without verification rounds.  A
        start whose first solve lands on a motion another start already
        refined (same duration to 1e-6 s, same transcription) returns that
        outcome instead of repeating it.
        """
        first = []                                       # the first solve's key

        def solve(tr, last):
            """One round on ``tr`` from the last attempt: (attempt, report to refine on)."""
            nonlocal z0, warm
            prog = self.cached_program(tr, kind, total_time, stops)
            if last is not None and grid(tr) != grid(last.transcription):
                z0, warm = prog.resample(last.program, last.solution)   # a new grid
            elif last is not None:
                z0, warm = last.solution.z, last.solution
            same = warm is not None and prog.constraint_count() == len(warm.lam_g)
            if last is not None and self._spent():
                return None, None                        # out of budget: keep the last one
            if last is None:
                ipopt = options
            else:                                        # from the last solution
                ipopt = WARM_NEAR_OPTIMUM if same else NEAR_OPTIMUM_OPTIONS
            sol = prog.solve(z0, warm=warm if same else None, options=self._options(ipopt))
            report = check(self.robot, self._whole(prog.trajectory(sol)), self.rate)
            attempt = Attempt(label, sol.success, bool(sol.success and report.feasible),
                              sol.status, sol.iterations, sol.solve_time, sol.max_violation,
                              float(np.sum(sol.durations)), sol, prog, report,
                              intermediate=stops is not None, transcription=tr)
            self.attempts.append(attempt)
            if not sol.success or attempt.verified or stops is not None:
                return attempt, None
            if not first:
                first.append((kind, round(attempt.duration, 6), tr))
                if first[0] in self._seen:
                    return self._seen[first[0]], None
            return attempt, report

        attempt = solve_refined(solve, tr, self.robot, POINT_TO_POINT, self.refinements + 1)
        if first:
            self._seen[first[0]] = attempt
        return attempt

    def _options(self, options=None) -> dict:
        """IPOPT options of one solve: ``options`` and the iteration limit
        (``max_iter``, or the lower one ``options`` asks for)."""
        out = dict(options or {})
        out["ipopt.max_iter"] = min(self.max_iter, out.get("ipopt.max_iter", self.max_iter))
        return out

    def _spent(self) -> bool:
        """True when the solves so far used up ``iteration_budget``."""
        return sum(max(a.iterations, 0) for a in self.attempts) >= self.iteration_budget

    def _seed(self, tr, guess, legs, label, fallback: bool = True):
        """How a start's first solve on the grid of ``tr`` begins: (scaled z0,
        IPOPT options, multipliers or None).

        The guess is first solved on a coarse grid (``COARSE_NODES_PER_SEGMENT``
        intervals per leg, each iteration about a third of the cost), and the
        fine program starts from that motion and its multipliers
        (:meth:`planner.optimize.transcription.JerkProgram.resample`), with
        ``NEAR_OPTIMUM_OPTIONS``; if the coarse solve fails, or the grid is
        not much finer, from the guess itself with IPOPT's defaults (None
        instead when the coarse solve fails and not ``fallback``).
        """
        prog = self.cached_program(tr, "min-time")
        if tr.nodes_per_segment < 2 * COARSE_NODES_PER_SEGMENT:
            return prog.guess_from(guess, legs), None, None
        coarse_tr = tr.with_options(nodes_per_segment=COARSE_NODES_PER_SEGMENT, fine_groups=())
        coarse = self.cached_program(coarse_tr, "min-time")
        sol = coarse.solve(coarse.guess_from(guess, legs), options=self._options())
        self.attempts.append(Attempt(f"{label} (coarse)", sol.success, False, sol.status,
                                     sol.iterations, sol.solve_time, sol.max_violation,
                                     float(np.sum(sol.durations)), sol, coarse,
                                     intermediate=True, transcription=coarse_tr))
        if not sol.success:
            return (prog.guess_from(guess, legs), None, None) if fallback else None
        z0, multipliers = prog.resample(coarse, sol)
        return z0, WARM_NEAR_OPTIMUM, multipliers

    def solve(self, progress: bool = False):
        """Plan: min-time, then the objective; returns a :class:`planner.solve.Result`."""
        t_start = time.perf_counter()
        self.attempts, self._seen = [], {}
        problem = self.check_stops()
        if problem is not None:
            return Result(False, None, None, problem, {"objective": self.objective})
        best = self._min_time(progress)
        details = solve_details(self.objective, self.attempts, best, t_start)
        if best is None or not best.verified:
            return Result(False, None if best is None else self._trajectory(best),
                          None if best is None else best.report,
                          failure(self.attempts, len(self.targets), best), details)
        final = best
        if self.objective != "min-time":
            target = self.time_factor * best.duration
            sol = best.solution
            guess = stretched(best.program.trajectory(sol), self.time_factor)
            tr = best.transcription
            prog = self.cached_program(tr, self.objective, target)
            z0 = prog.guess_from(guess, sol.durations * self.time_factor,
                                 **({"margin": 0.0} if self.objective == "max-margin" else {}))
            second = self._verified(tr, z0, self.objective, target, self.objective)
            details = solve_details(self.objective, self.attempts, second, t_start, min_time=best)
            if not second.verified:
                return Result(False, self._trajectory(second), second.report,
                              f"the {self.objective} motion at {target:.3f} s "
                              f"({self.time_factor:g} x the min-time {best.duration:.3f} s) "
                              "failed: " + why(second), details)
            final = second
        (traj, durations), rep = self._motion(final), final.report
        if self.mirrored:
            details.update(mirrored=True, durations_s=durations.tolist(),
                           duration_s=traj.duration)
        tension = rep["tension"]
        message = (f"point-to-point, {self.objective}: {len(self.targets)} target(s) reached "
                   f"with zero velocity, duration {traj.duration:.3f} s (legs "
                   + ", ".join(f"{d:.3f}" for d in durations)
                   + f" s), verified at {self.rate:g} Hz; smallest tension margin "
                   f"{tension.margin:.3g} N at {tension.where}, t = {tension.time:.3f} s")
        if self.objective != "min-time":
            message += (f"; total time fixed at {self.time_factor:g} x the min-time "
                        f"{best.duration:.3f} s")
        return Result(True, traj, rep, message, details, seed=self._seed_of(best),
                      restart=Restart(self.plan_stops, best.transcription, best.solution))

    def _seed_of(self, attempt) -> Seed:
        """The min-time motion of a verified attempt as a :class:`Seed` of the
        whole motion (both legs of a mirrored plan)."""
        whole, durations = self._motion(attempt)
        sol = attempt.solution
        return Seed(self.stops, durations, whole.states, whole.jerks,
                    attempt.transcription.constraints, attempt.transcription.fine_groups,
                    Multipliers(sol.lam_g, sol.lam_x), attempt.program.segments)

    def _motion(self, attempt) -> tuple:
        """The whole motion of an attempt (:meth:`_whole`), its ``stop_times``
        set at the targets (the joints of the legs), and its leg durations, s
        (each of a mirrored plan's half swing twice)."""
        whole = self._whole(attempt.program.trajectory(attempt.solution))
        durations = np.tile(attempt.solution.durations, 2 if self.mirrored else 1)
        whole.stop_times = np.cumsum(durations)[:-1]
        return whole, durations

    def _trajectory(self, attempt):
        """The whole motion of an attempt, or None when its solution makes none."""
        try:
            return self._whole(attempt.program.trajectory(attempt.solution))
        except ValueError:
            return None

    def _whole(self, trajectory):
        """The whole motion of a program's trajectory: a mirrored plan's half
        swing joined to its reverse (:meth:`JerkTrajectory.and_back`), which
        is what the verifier checks and the plan returns."""
        return trajectory.and_back() if self.mirrored else trajectory

    def _min_time(self, progress):
        """The first verified min-time attempt over the starts, else the best one."""
        tr0 = self.transcription
        starts = [("swing" if k == 1 else f"{k - 1} back-swing(s)", k) for k in HALF_SWINGS]
        starts.append(("continuation", None))
        if progress:
            from tqdm import tqdm
            starts = tqdm(starts, desc="point-to-point starts", unit="start", leave=False)
        if self.restart is not None and self.restart.fits(self.plan_stops):
            attempt = self._restarted(self.restart)
            if attempt.verified:
                return attempt
        if self.seed is not None:
            attempt = self._seeded(self.seed.moved(self.stops))
            if attempt is not None and attempt.verified:
                return attempt
        for label, k in starts:
            if self._spent():
                break
            if k is not None:
                guess, legs = swing_guess(self.robot, self.plan_stops, k, not self.mirrored)
                tr = tr0.with_options(constraints=self.screen(guess))
                z0, options, multipliers = self._seed(tr, guess, legs, label)
                attempt = self._verified(tr, z0, "min-time", None, label, warm=multipliers,
                                         options=options)
            else:
                attempt = self._continuation(tr0)
            if attempt is not None and attempt.verified:
                return attempt
        return closest(self.robot, self.attempts)

    def _seeded(self, seed):
        """The start from a seed carried onto the stops (None without one):
        solved on the seed's grid, with its constraint groups (and those
        checked half-way) and those the motion brings near their limits
        (:meth:`screen`).

        When the program is the one the seed's multipliers belong to (no
        group added), the solve starts from the carried motion and those
        multipliers; else from a coarse solve first (:meth:`_seed`), and not
        at all when that fails (None).  On seeded chains out along seven rays
        from the start of ``problems/p2p_single_sec7.yaml`` (140 points) the
        first saves the coarse solves for about as many fine iterations:
        74.6 s of CPU instead of 101.1 s, the same durations to 1e-4 at 136 points, two
        shorter and two longer by up to 1.6 % (other local optima).
        """
        if seed is None:
            return None
        if self.mirrored:
            seed = seed.leading(1)
        n = seed.nodes_per_segment
        guess = JerkTrajectory(node_times(seed.durations, n), seed.states, seed.jerks)
        groups = set(seed.constraints) | set(self.screen(guess))
        tr = self.transcription.with_options(
            nodes_per_segment=n, constraints=tuple(g for g in GROUPS if g in groups),
            fine_groups=tuple(g for g in seed.fine_groups if g in groups))
        prog = self.cached_program(tr, "min-time")
        warm = seed.multipliers
        if warm is not None and groups == set(seed.constraints) \
                and seed.solved_legs == prog.segments \
                and (len(warm.lam_g), len(warm.lam_x)) == (prog.constraint_count(),
                                                           prog.variable_count()):
            z0, options = prog.guess_from(guess, seed.durations), WARM_NEAR_OPTIMUM
        else:
            # a seed whose coarse solve fails is not refined on the fine grid:
            # the cold starts follow (on p2p_general, re-planned with tau_min
            # raised by 2.2 N, that fine solve ran 400 iterations, 70 s, and
            # failed too)
            start = self._seed(tr, guess, seed.durations, "seed", fallback=False)
            if start is None:
                return None
            z0, options, warm = start
        return self._verified(tr, z0, "min-time", None, "seed", warm=warm, options=options)

    def _restarted(self, restart):
        """The start from an earlier plan's final solve of the same stops: from
        its solution with its multipliers, on its grid with its groups (and
        those checked half-way) and this problem's back-offs, with no coarse
        solve.

        It lands where a start from the plan's :class:`Seed` lands (the
        re-plan before).  Against a seed without multipliers (which starts
        from a coarse solve) it took fewer iterations: on the 28-point seeded
        chain of ``problems/p2p_single_sec7.yaml`` the 12 points that needed
        a smoothing re-plan took 1242 IPOPT iterations instead of 1631, with
        the same durations to 2e-5 relative; a seed that carries its
        multipliers now starts the same way (as many iterations on the swing
        to 0.5 m in ``tests/test_seed.py``).  Keeping the plan's raised
        back-offs too (fewer refinement rounds: 1007 iterations) moved the
        durations by up to 1 % (a shorter or a longer local optimum).
        """
        last = restart.transcription
        tr = self.transcription.with_options(nodes_per_segment=last.nodes_per_segment,
                                             constraints=last.constraints,
                                             fine_groups=last.fine_groups)
        sol = restart.solution
        return self._verified(tr, sol.z, "min-time", None, "restart", warm=sol,
                              options=dict(WARM_NEAR_OPTIMUM,
                                           **{"ipopt.max_iter": RESTART_ITERATIONS}))

    def _continuation(self, tr0):
        """Targets pulled towards the start, then pushed back out (warm starts)."""
        guess, legs = swing_guess(self.robot, self.plan_stops, 1, not self.mirrored)
        tr = tr0.with_options(constraints=self.screen(guess))
        z0, attempt = None, None
        for lam in CONTINUATION:
            if attempt is not None and self._spent():
                return attempt
            stops = self.plan_stops.copy()
            stops[1:1 + len(self.targets)] = self.start + lam * (self.targets - self.start)
            if z0 is None:
                g, lg = swing_guess(self.robot, stops, 1, not self.mirrored)
                z0 = self.cached_program(tr, "min-time", None, stops).guess_from(g, lg)
            last = lam == CONTINUATION[-1]
            attempt = self._verified(tr, z0, "min-time", None, f"continuation {lam:g}",
                                     None if last else stops)
            if not attempt.success:
                return attempt
            z0 = attempt.solution.z
        return attempt



def grid(tr: JerkTranscription) -> tuple:
    """The grid of a transcription: intervals per leg, check points per
    interval, the groups also checked half-way."""
    return tr.nodes_per_segment, tr.samples_per_interval, tuple(tr.fine_groups)


def plan_point_to_point(robot, spec, rate: float = 1000.0, progress: bool = False,
                        transcription: Optional[JerkTranscription] = None,
                        seed: Optional[Seed] = None, restart: Optional[Restart] = None):
    """Plan ``type: point-to-point``: rest -> targets (zero velocity) -> rest.

    Parameters
    ----------
    robot : Robot
    spec : planner.files.schema.PointToPointSpec
        ``start``, ``targets``, ``end`` (default ``start``), ``objective``.
    rate : float
        Verification rate, Hz (the export rate).
    progress : bool
        Show a progress bar over the initial guesses.
    transcription : JerkTranscription, optional
        Replaces the default transcription.
    seed : planner.motions.seed.Seed, optional
        A neighbouring min-time motion to start from (``Result.seed``).
    restart : planner.motions.seed.Restart, optional
        An earlier plan's final solve of the same stops (``Result.restart``).

    Returns
    -------
    planner.solve.Result
        ``trajectory`` is a :class:`planner.optimize.transcription.JerkTrajectory`
        (exact p, v, a, j at any t); ``details`` holds the leg durations
        (``durations_s``), the solve time and IPOPT iterations (total and of
        the final solve) and every solve tried.
    """
    problem = PointToPointProblem(robot, spec.start, spec.targets, spec.end, spec.objective,
                                  rate, transcription, seed=seed, restart=restart)
    return problem.solve(progress)
