"""The online planner: a run of legs, started, appended and retargeted.

:class:`OnlinePlanner` is built once from a problem (its robot, limits,
start, end and output rate) and answers three requests, each with a
:class:`Leg` (its rows, verified) or a :class:`Refusal` (one line; the
running leg, its way to rest included, then stands):

- :meth:`~OnlinePlanner.start`: the first leg, from rest at the start;
- :meth:`~OnlinePlanner.append`: a leg that takes over at the instant the
  played run passes the running leg's target at rest, so the platform
  flows from target to target without stopping;
- :meth:`~OnlinePlanner.retarget`: a leg that takes over at a time ``at``
  of the running leg, before its target, which is dropped.

A leg's motion joins the run at a node of the running leg, the first at or
after its ``at`` (:func:`.leg.node_after`), and is solved from the rest of
the running leg for a retarget to a target nearby (:func:`.leg.rest_of`),
then from the pendulum swings; an append's swing and first back-swing are
followed by the running leg's own way to rest and a swing to the new
target (:func:`.leg.way_round`).
Each leg is planned on the robot with tau_min raised by
``tension_backoff`` (the smoothing's loss of margin), its programs kept
between requests and their derivatives compiled to C from their third
solve on (:func:`planner.optimize.compiled.compiling`), smoothed over
``smoothing`` times the default kernel (:func:`.run.smoothed_run`), its
rows from ``at`` to the end checked by the verifier on the
stretch-compensated command and the run played by the elastic gate over
the damping range from its last checkpoint before ``at`` on
(:func:`planner.simulate.gate.elastic_gate_since`: the rows before are
as they were played, and so is their simulation).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Optional, cast

import numpy as np

from ..export.export import csv_columns
from ..feasibility.retry import retry
from ..feasibility.trajectory import Samples, Trajectory, check_rate
from ..feasibility.verify import verify
from ..motions.warmstart import Restart, WarmStart
from ..optimize.compiled import compiling
from ..optimize.transcription import JerkTrajectory
from ..robot.elastic import smoothing_width
from ..simulate.checkpoint import StepChanged, last_before
from ..simulate.gate import elastic_gate_since
from ..solve import Backoff
from .answer import Answer, Leg, Refusal
from .leg import node_after, pass_window, plan_leg, rest_of, way_round
from .run import RunMotion, smoothed_run

#: The smoothing kernel of a run, times :func:`planner.robot.elastic.smoothing_width`:
#: about where the Sec. 7 point-to-point examples' back-off ladder ends
#: (3.05 to 3.81, docs/simulation.md), so that a leg holds over the damping
#: range without a wider kernel.
SMOOTHING = 3.375

#: tau_min raised for the planner, N: the convolution's loss of margin.
TENSION_BACKOFF = 0.5

#: Plans of a leg at most: a leg whose played rows lose a tension margin is
#: planned again with tau_min raised by :data:`OVERSHOOT` times the loss.
TRIES = 2

#: IPOPT iterations an append from the pass may take in all before it gives
#: way to the fallback from the planned reach (:meth:`OnlinePlanner.append`):
#: three starts of :data:`planner.online.leg.MAX_ITER`, where a plan's
#: budget is 2000.
EXACT_ITERATIONS = 450

#: Delays (s) after the pass of the running leg's target at which an append
#: takes over when no leg from the pass and none from the planned reach
#: holding the pass is found (:meth:`OnlinePlanner.append`), before it takes
#: over where the running leg comes to rest: the pass stays exact.  On the
#: conveyor demo's last append (benchmarks/conveyor.py, seed 27, planned in
#: one process) 0.05 s found a leg passing 4.7e-11 m off, where the leg
#: with the moments free passed 1.5 mm off; on two streams of unseen
#: requests (a 5 kg platform with tau_min 2 N; retargets at a leg's start)
#: 0.05, 0.1 and 0.2 s all failed, 2-3.5 s each, and the leg from rest was
#: found in 0.2 s (free legs: 2.2 and 1.6 mm off).
LATER_TAKEOVERS = (0.05,)

#: IPOPT iterations a start of those later takeovers may take (a leg's are
#: :data:`planner.online.leg.MAX_ITER`): on ``benchmarks/online.py``'s
#: request 16 (seed 0, counting from 0) its swing start converged in 185
#: (offline) where 150 gave way to a guess that led to a leg 1.35 times
#: slower (docs/api.md).
LATER_MAX_ITER = 300

#: A retarget whose target moved at most this far (m) starts from the rest
#: of the running leg (:func:`.leg.rest_of`): 26-50 mm shifts (the conveyor
#: demo's) converge from it in fewer iterations than from the swings, while
#: random targets across the ring of ``benchmarks/online.py`` (0.3-0.7 m
#: from the start) took longer from it (a solve that fails first).
NEAR = 0.1

#: How many times a lost tension margin tau_min is raised by for the re-plan
#: of a leg: more than :data:`planner.backoff.TENSION_OVERSHOOT` (1.2), since a
#: leg gets :data:`TRIES` plans where an offline plan gets
#: :data:`planner.solve.ROBUST_ATTEMPTS`.
OVERSHOOT = 1.5


@dataclass
class _Running:
    """The running leg: where its motion joins the run (run clock), its
    motion on its own clock, when it reaches its target as planned (its
    clock), the target, the answer, its plan's ``Result.warm_start`` and
    ``Result.restart`` (its final solve: program and multipliers)."""

    start: float
    motion: Trajectory
    reach: float
    target: np.ndarray
    leg: Leg
    found: WarmStart
    solved: Restart


class OnlinePlanner:
    """Legs that take over from the moving platform, verified one by one.

    Parameters
    ----------
    problem : planner.Problem
        A point-to-point problem: its robot and limits, ``motion.start``
        (where the run starts, at rest), ``motion.end`` (where every leg
        comes to rest; default the start) and ``output.rate``.  Its targets
        are not used: each request brings its own.
    smoothing : float
        The kernel's width over :func:`planner.robot.elastic.smoothing_width`.
    tension_backoff : float
        tau_min raised for the planner, N.
    simulate : bool
        Play the run on the elastic gate before a leg is accepted.
    budget_ms : float, optional
        The planner's time budget of a request, ms: past it no start or
        re-plan begins and no solve goes on, and a request with no verified
        leg by then is refused.  The checks after the plan (the verifier,
        the gate) are not counted.

    Attributes
    ----------
    run : RunMotion or None
        The accepted legs joined (None before :meth:`start`).
    """

    def __init__(self, problem, smoothing: float = SMOOTHING,
                 tension_backoff: float = TENSION_BACKOFF, simulate: bool = True,
                 budget_ms: Optional[float] = None):
        if problem.motion.type != "point-to-point":
            raise ValueError(f"an online planner needs a point-to-point problem, not "
                             f"{problem.motion.type}")
        if not (smoothing >= 1.0 and tension_backoff >= 0.0):
            raise ValueError(f"smoothing must be >= 1 and tension_backoff >= 0, got "
                             f"{smoothing!r} and {tension_backoff!r}")
        if budget_ms is not None and not budget_ms > 0:
            raise ValueError(f"budget_ms must be > 0 or None, got {budget_ms!r}")
        self.budget = None if budget_ms is None else 1e-3 * float(budget_ms)
        self.robot = problem.robot
        self.tension_backoff = float(tension_backoff)
        self.rate = float(problem.output.rate)
        self.home = np.asarray(problem.motion.start, dtype=float)
        self.end = self.home if problem.motion.end is None else \
            np.asarray(problem.motion.end, dtype=float)
        self.targets = np.asarray(problem.motion.targets, dtype=float).reshape(-1, 3)
        self.width = float(smoothing) * smoothing_width(self.robot)
        self.simulate = bool(simulate)
        self.run: Optional[RunMotion] = None
        self._running: Optional[_Running] = None
        #: The elastic gate's checkpoints of the run (planner.simulate.checkpoint).
        self._checkpoints: list = []

    @property
    def takeover(self) -> Optional[float]:
        """When an append would take over: the run time at which the played
        run passes the running leg's target at rest (:attr:`Leg.reach`, half
        the kernel's width after it is reached as planned), s, the latest
        ``at`` a retarget may take; None before the run has started."""
        r = self._running
        return None if r is None else r.leg.reach

    def checkpoint(self) -> tuple:
        """The run as it stands, for :meth:`rollback`: a caller that cannot
        deliver an accepted leg (its CSV could not be written) takes it back."""
        return self.run, self._running, self._checkpoints

    def rollback(self, point: tuple) -> None:
        """Back to ``point`` (of :meth:`checkpoint`): the legs accepted since
        are withdrawn, the running leg then is running again."""
        self.run, self._running, self._checkpoints = point

    def prepare(self, target=None) -> float:
        """Build the solvers of the requests before the first one: plan a
        first leg to ``target`` (m, (3,); default the problem's first target)
        and a retarget of it half-way to the same target, and forget both.
        Their programs are kept for the requests (the process keeps
        :data:`~planner.optimize.transcription.cache.PROGRAM_CACHE` of them)
        and their derivatives compiled to C at once
        (:func:`planner.optimize.compiled.compiling`), the libraries kept on
        disk, so that a later process on this machine only loads them.  A
        planner whose run has started is left as it is.

        Returns
        -------
        float
            Seconds it took.
        """
        t0, point = time.perf_counter(), self.checkpoint()
        goal = self.targets[0] if target is None else target
        try:
            with compiling(at_once=True):
                first = self.start(goal) if self.run is None else None
                if isinstance(first, Leg):
                    self.retarget(goal, 0.5 * (first.at + first.reach))
        finally:
            self.rollback(point)
        return time.perf_counter() - t0

    def start(self, target) -> Answer:
        """The first leg: from rest at the start to ``target`` (m, (3,)) and
        on to rest at the end."""
        if self.run is not None:
            return Refusal("the run has started: append or retarget")
        rest = (self.home, np.zeros(3), np.zeros(3))
        return self._take_over(target, 0.0, 0.0, rest, time.perf_counter())

    def append(self, target) -> Answer:
        """A leg to ``target`` that takes over when the played run passes the
        running leg's target at rest (:attr:`takeover`), so that the platform
        flows on from there without stopping.

        The played run at t is the motion over the kernel's width before t
        (:func:`.run.smoothed_run`), so the pass of the running leg's target
        is the running leg's alone, as it was planned: the appended leg
        leaves it where it was (:attr:`Leg.kept_miss_m` measures it)."""
        if self._running is None:
            return self.start(target)
        r, t0 = self._running, time.perf_counter()
        kept = (r.leg.reach, r.target)
        exact = self._from(target, r.leg.reach, t0, kept)
        if exact.ok or self._spent(t0):
            return exact
        return self._from_reach(target, t0, kept)

    def _from_reach(self, target, t0: float, kept) -> Answer:
        """An append when none from the pass is found: a leg taking over at
        the running leg's planned reach, half the kernel's width before the
        pass, so that the two legs share it.  It holds the running leg's
        jerk moments over that half width (:func:`.leg.pass_window`, within
        ``program.WINDOW_TOLERANCE``).  When no such leg is found, a leg
        taking over later than the pass, :data:`LATER_TAKEOVERS` after it on
        the running leg's way to rest, then where that way ends, at rest
        (the pass stays exact; the run is longer); and when none of those
        is found either, the leg from the planned reach with the moments
        free (:attr:`Leg.kept_miss_m` then says what that cost: up to about
        2 mm)."""
        assert self._running is not None
        r = self._running
        motion, k, at, state = self._joint(r.start + r.reach)
        guess = way_round(self.robot, motion, k, target, self.end)
        window = pass_window(motion, r.reach, self.width / 2)
        held = self._take_over(target, at, at, state, t0, kept, guess=guess, window=window)
        if held.ok or self._spent(t0):
            return held
        rest = r.start + r.motion.duration              # the running leg at rest
        for when in [r.leg.reach + d for d in LATER_TAKEOVERS if r.leg.reach + d < rest]:
            later = self._from(target, when, t0, kept, max_iter=LATER_MAX_ITER)
            if later.ok or self._spent(t0):
                return later
        _, _, joint, still = self._joint(rest)
        stopped = self._take_over(target, rest, joint, still, t0, kept)
        if stopped.ok or self._spent(t0):
            return stopped
        return self._take_over(target, at, at, state, t0, kept, guess=guess)

    def retarget(self, target, at: float) -> Answer:
        """A leg to ``target`` that takes over at the run time ``at`` (s,
        snapped to the row grid, inside the running leg), between the
        running leg's start and :attr:`takeover`; the running leg's target
        is dropped."""
        t0 = time.perf_counter()
        if self._running is None:
            return Refusal("nothing to retarget: start the run first")
        r = self._running
        lo, hi = r.leg.at, r.leg.reach
        try:
            at = float(at)
        except (TypeError, ValueError):
            return Refusal(f"at must be a time in s, not {at!r}")
        if not (np.isfinite(at) and lo <= at <= hi):
            return Refusal(f"at = {at!r} s is outside the running leg: from its start "
                           f"{lo:.6g} s to its target at {hi:.6g} s")
        k = round(at * self.rate)
        k = min(max(k, int(np.ceil(lo * self.rate - 1e-9))), int(np.floor(hi * self.rate + 1e-9)))
        return self._from(target, max(lo, k / self.rate), t0)

    def _from(self, target, at: float, t0: float, kept=None, **how) -> Answer:
        """The leg to ``target`` taking over the running one at ``at`` (s):
        its motion from the running leg's first node at or after ``at``
        (:func:`.leg.node_after`; the rows between are the running leg's).
        A retarget to a target within :data:`NEAR` of the running leg's
        starts first from the rest of that leg (:func:`.leg.rest_of`), then
        from the swings; an append (``kept``, (time, target) of the pass the
        run keeps, to measure) from the swings and that leg's way round
        (:func:`.leg.way_round`: from the pass, the running leg is on its
        way back), within :data:`EXACT_ITERATIONS` IPOPT iterations.  ``how``:
        more keywords of :func:`.leg.plan_leg` (``max_iter``)."""
        assert self._running is not None
        r = self._running
        motion, k, joint, state = self._joint(at)
        guess = None if kept is None else way_round(self.robot, motion, k, target, self.end)
        near = kept is None and np.linalg.norm(np.asarray(target, float) - r.target) <= NEAR
        warm = rest_of(motion, k, r.reach, r.found, target, self.end, r.solved) if near else None
        budget = {} if kept is None else {"iteration_budget": EXACT_ITERATIONS}
        return self._take_over(target, at, joint, state, t0, kept, guess=guess,
                               warm_start=warm, **budget, **how)

    def _joint(self, at: float) -> tuple:
        """Where a leg taking over at the run time ``at`` (s) joins the run:
        (the running leg's motion, the index of its first node at or after
        ``at``, that node's run time, s, its state (p, v, a))."""
        assert self._running is not None
        r = self._running
        motion = cast(JerkTrajectory, r.motion)
        k = node_after(motion, at - r.start)
        s = motion.states[k]
        return motion, k, r.start + float(motion.times[k]), (s[0:3], s[3:6], s[6:9])

    def _take_over(self, target, at: float, joint: float, state, t0: float, kept=None,
                   **how) -> Answer:
        """Plan the leg from ``state``, join it to the run at ``joint`` (s, a
        node of the running leg at or after ``at``), smooth and check it from
        ``at`` on, where its rows start; commit it.  ``how``: the keywords
        of :func:`.leg.plan_leg` (``guess``, ``window``, ``warm_start``,
        ``iteration_budget``).

        A leg whose played rows lose a tension margin is planned again with
        tau_min raised by :data:`OVERSHOOT` times the loss (:data:`TRIES` tries in all,
        :func:`planner.feasibility.retry.retry`)."""
        target = np.asarray(target, dtype=float).reshape(3)

        def attempt(backoff, last):
            if last is not None and self._spent(t0):
                return None, None                        # the last refusal stands
            with compiling():      # the programs solved again and again compile
                planned = plan_leg(Backoff(tension=backoff).apply(self.robot), state, target,
                                   self.end, self.rate, half=self.width / 2,
                                   time_budget=self.budget, **how)
            if not planned.result.success:
                if last is not None:         # the re-plan found nothing: the first refusal
                    return None, None        # (of its played rows) says more
                why = planned.result.message
                if self._spent(t0):
                    why = f"no verified leg within the budget of {1e3 * self.budget:g} ms: {why}"
                return (planned, None, Refusal(why)), None
            assert planned.result.trajectory is not None      # a successful plan's
            run = RunMotion([0.0], [planned.result.trajectory]) if self.run is None else \
                self.run.taken_over(joint, planned.result.trajectory)
            played = smoothed_run(run, self.width)
            why, deficit, gate, rows = self._checked(played, at)
            outcome = (planned, (run, played, gate, rows), None if why is None else Refusal(why))
            return outcome, (None if why is None else deficit)

        def tighten(backoff, deficit):
            return None if deficit is None else backoff + OVERSHOOT * deficit + 0.01

        outcome, _ = retry(attempt, tighten, self.tension_backoff, TRIES)
        assert outcome is not None                       # the first try always runs
        planned, played_run, refusal = outcome
        if refusal is not None:
            return refusal
        run, played, gate, (cols, checkpoints) = played_run
        reach, miss = self._closest(played, joint + planned.reach + self.width / 2, target)
        first = np.rint(cols["t"] * self.rate) >= np.ceil(at * self.rate - 1e-9)
        rows = {k: v[first] for k, v in cols.items()}
        solve_ms = 1e3 * planned.result.details.solve.plan_time_s
        kept_miss = None if kept is None else \
            float(np.linalg.norm(played.positions([kept[0]])[0] - kept[1]))
        leg = Leg(at, reach, float(played.duration), target, miss, rows, solve_ms,
                  1e3 * (time.perf_counter() - t0), gate, kept_miss, joint)
        self.run, self._checkpoints = run, checkpoints
        self._running = _Running(joint, planned.result.trajectory, planned.reach, target, leg,
                                 planned.result.warm_start, planned.result.restart)
        return leg

    def _spent(self, t0: float) -> bool:
        """True when the request begun at ``t0`` has used its time budget."""
        return self.budget is not None and time.perf_counter() - t0 >= self.budget

    def _checked(self, played, at: float) -> tuple:
        """(None or why the played run fails from ``at`` on, the tension
        margin it lost when only tensions fail (else None), the gate's
        summary, (the run's CSV columns from a row before ``at`` on, the
        gate's checkpoints of the run) or None when the verifier fails).

        The gate plays the run from its last checkpoint two rows or more
        before ``at`` (:func:`planner.simulate.gate.elastic_gate_since`):
        the rows before ``at`` are as they were played, and so is their
        simulation; its summary is then that of the rows after the
        checkpoint.  When those need a finer step, it plays the run whole.
        The played run is evaluated once, at the verifier's rate, a multiple
        of the rows' (:func:`planner.feasibility.trajectory.check_rate`)."""
        first = int(np.ceil(at * self.rate - 1e-9))
        gated = self.simulate and self.robot.winch is not None
        since = last_before(self._checkpoints, first - 2) if gated else None
        # the rows the gate plays (from its checkpoint, else from t = 0) or,
        # without a gate, the leg's own
        row = (0 if since is None else since.row) if gated else first
        fine = check_rate(self.rate)
        s, k, m = self._evaluated(played, row)
        check = k >= int(np.floor(at * fine))
        report = verify(self.robot, s.t[check], s.p[check], s.a[check], v=s.v[check],
                        jerk=s.j[check], commanded=True)
        if not report.feasible:
            bad = report.violations
            deficit = -min(c.margin for c in bad) if all(c.name == "tension" for c in bad) \
                else None
            return f"the played rows fail: {bad[0].describe()}", deficit, None, None
        cols = self._columns(s, k, m, row)
        if not gated:
            return None, None, None, (cols, [])
        kept = [c for c in self._checkpoints if since is not None and c.row <= since.row]
        fresh: list = []
        try:
            gate = elastic_gate_since(self.robot, cols, since, fresh)
        except StepChanged:
            s, k, m = self._evaluated(played, 0)
            kept, fresh, cols = [], [], self._columns(s, k, m, 0)
            gate = elastic_gate_since(self.robot, cols, None, fresh)
        return (None if gate.ok else gate.message), None, gate.summary, (cols, kept + fresh)

    def _evaluated(self, played, row: int) -> tuple:
        """The played run at the verifier's rate from two rows before ``row``
        to its last row: (Samples, their indices k on that grid (N,), the
        samples per row interval m)."""
        fine = check_rate(self.rate)
        m = int(round(fine / self.rate))
        last = m * int(np.ceil(played.duration * self.rate))
        k = np.arange(m * max(row - 2, 0), last + 1)
        return played.evaluate(k / fine), k, m

    def _columns(self, s, k, m: int, row: int) -> dict:
        """The CSV columns (:func:`planner.export.export.csv_columns`) of the
        rows t = n / rate from ``row`` on, from the samples ``s`` at the
        indices ``k`` of the verifier's grid (m to a row interval, from two
        rows before ``row``): the command's derivatives at the first row are
        the run's (central differences) and those rows then dropped."""
        sel = (k % m == 0) & (k >= m * max(row - 2, 0))
        n = k[sel] // m
        rows = Samples(n / self.rate, s.p[sel], s.v[sel], s.a[sel], s.j[sel])
        return {c: v[n >= row] for c, v in csv_columns(self.robot, rows).items()}

    def _closest(self, played, reach: float, target) -> tuple:
        """When the played motion passes closest to ``target`` within a
        quarter of the kernel's width of ``reach`` (where it passes at rest,
        half the width after the planned reach), and how far, (s, m)."""
        t = reach + np.linspace(-0.25, 0.25, 201) * self.width
        d = np.linalg.norm(played.positions(t) - target, axis=1)
        k = int(np.argmin(d))
        return float(t[k]), float(d[k])
