"""The point-to-point problem: its stops and settings, and the plan run in order.

Owns :class:`PointToPointProblem`, a thin coordinator: it holds the robot,
the stops, the objective and the solver settings, and the record of one
plan's solves (``attempts``); :meth:`PointToPointProblem.solve` checks the
stops (:mod:`.stops`), searches the starts (:mod:`.search`, which warm-starts
with :mod:`.starts` and solves with :mod:`.solving` on the programs of
:mod:`.program`) and assembles the result (:mod:`.report`).  Also
:func:`plan_point_to_point`, the planner of ``type: point-to-point``.
"""

from __future__ import annotations

import time
from typing import Optional

import numpy as np

from ...feasibility.result import Result
from ...optimize.transcription import JerkTranscription
from ..attempts import Attempt, solve_details
from ..warmstart import Restart, WarmStart
from . import program as _program, report, search
from .settings import JERK_WEIGHT, SHORTEST_LEG, SHORTEST_SHARE, TIME_FACTOR, \
    default_transcription
from .stops import unusable_stop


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
    warm_start : planner.motions.warmstart.WarmStart, optional
        A neighbouring min-time motion (e.g. ``Result.warm_start`` of an earlier
        plan) carried onto these stops (:meth:`~planner.motions.warmstart.WarmStart.moved`)
        and solved from first, on its grid and with its constraint groups;
        ignored when it cannot be carried (another number of legs, or stops
        that no rotation and scaling about the start relates).
    restart : planner.motions.warmstart.Restart, optional
        The final min-time solve of an earlier plan of the same stops
        (``Result.restart``, e.g. before the limits were narrowed): solved
        from first, on its grid with its groups, from its solution and
        multipliers (no coarse solve); ignored for other stops.
    mirror : bool
        Plan a min-time swing out to one target and back to the start as a
        half swing and its time reverse (:attr:`mirrored`); False plans both
        legs in one program.
    start_velocity, start_acceleration : array_like, shape (3,), optional
        A start in motion (m/s, m/s^2; default at rest): the first node
        takes this state, anywhere a verified motion passes, beyond the
        static workspace too (:mod:`planner.online` starts its legs so).
        Such a plan is never mirrored.
    time_budget : float, optional
        Seconds: once a plan has taken them, no start or refinement begins,
        and no IPOPT solve takes longer (for :mod:`planner.online`; the
        iteration budgets alone make a plan the same on any machine, this
        does not).
    hessian_bound : float, optional
        IPOPT's ``max_hessian_perturbation`` for every solve: a search
        direction that needs a larger perturbation is given up (for
        :mod:`planner.online`, whose solves are bounded anyway); default
        IPOPT's (1e20), but for the far starts
        (:data:`~planner.motions.point_to_point.settings.FAR_START_OPTIONS`).
    stop_kernel : float
        s; when > 0, the half-width h of the triangular kernel the motion
        will be smoothed over, with no stop correction
        (:mod:`planner.online`): each target is then held where that
        smoothed motion passes it at rest (:func:`.program.smoothed_targets`),
        not at p = target.
    smoothed_tension : bool
        With ``stop_kernel``: hold the tension rows on the smoothed motion
        too, at every node (the transcription's ``smoothed_reach``,
        :mod:`planner.optimize.transcription.smoothed`): the played
        tensions, which the smoothing moves by up to a newton where the
        jerk changes within the kernel.
    start_window : array_like, shape (6,), optional
        With ``stop_kernel``: what the jerk's moments over h from the start
        add to the smoothed position (m) and velocity (m/s) of the motion
        this one takes over from (:func:`.program.window_sums`), held, so
        that the smoothed run passes that motion's target as it did
        (an online append); default free.
    guess : tuple, optional
        (trajectory, leg durations (S,), s): a motion through this problem's
        stops, or near them, solved from after the pendulum swing and the
        first back-swing (which land in the faster optima where they
        converge, :func:`.search.start_order`), from the motion itself on
        the default grid (:mod:`planner.online` gives the
        running leg's way to rest, then a swing to the new target and back).
    """

    def __init__(self, robot, start, targets, end=None, objective: str = "min-time",
                 rate: float = 1000.0, transcription: Optional[JerkTranscription] = None,
                 jerk_weight: float = JERK_WEIGHT, time_factor: float = TIME_FACTOR,
                 refinements: int = 4, max_iter: int = 400, iteration_budget: int = 2000,
                 warm_start: Optional[WarmStart] = None, mirror: bool = True,
                 restart: Optional[Restart] = None, start_velocity=None,
                 start_acceleration=None, stop_kernel: float = 0.0,
                 start_window=None, time_budget: Optional[float] = None, guess=None,
                 hessian_bound: Optional[float] = None, smoothed_tension: bool = False):
        if objective not in ("min-time", "min-jerk", "max-margin"):
            raise ValueError(f"unknown objective {objective!r}")
        self.robot = robot
        self.start = np.asarray(start, dtype=float).reshape(3)
        self.targets = np.asarray(targets, dtype=float).reshape(-1, 3)
        self.end = self.start.copy() if end is None else np.asarray(end, dtype=float).reshape(3)
        self.stops = np.vstack([self.start, self.targets, self.end])
        #: The velocity and acceleration at the start (m/s, m/s^2, shape (3,) each).
        self.start_state = tuple(np.zeros(3) if x is None else
                                 np.asarray(x, dtype=float).reshape(3)
                                 for x in (start_velocity, start_acceleration))
        moving = bool(np.any(self.start_state[0]) or np.any(self.start_state[1]))
        #: True when the start is not at rest.
        self.moving = moving
        #: A min-time swing out to one target and back: planned as the half
        #: swing to the target (velocity zero there, acceleration free) and
        #: its time reverse (:meth:`JerkTrajectory.and_back`).  The reverse
        #: meets every limit the half swing meets, and the out-and-back
        #: problem splits at the target into two problems with the same
        #: optimum (the back leg's is the out leg's reversed), so this is the
        #: same optimum from a program of half the size.
        self.mirrored = bool(mirror and objective == "min-time" and len(self.targets) == 1
                             and np.array_equal(self.end, self.start) and not moving)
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
        self.warm_start = warm_start
        self.restart = restart
        self.stop_kernel = float(stop_kernel)
        #: The shortest leg (s) of the smoothed-tension rows (:func:`_shortest_leg`), or None.
        self.shortest_leg = _shortest_leg(restart) if smoothed_tension and stop_kernel else None
        self.start_window = None if start_window is None else \
            np.asarray(start_window, dtype=float).reshape(6)
        self.time_budget = None if time_budget is None else float(time_budget)
        self.hessian_bound = None if hessian_bound is None else float(hessian_bound)
        self.guess = guess
        #: When the last plan began (:func:`time.perf_counter`).
        self.started = time.perf_counter()
        #: The solves of the last plan, in order (:class:`Attempt`).
        self.attempts: list[Attempt] = []
        #: The outcome of each refined start by each of its solves' (objective,
        #: duration to 1e-6 s, transcription), which a later start whose solve
        #: lands there returns (:func:`.solving.verified`).
        self.outcomes: dict = {}

    @property
    def legs(self) -> int:
        """Legs of the programs (one for a mirrored plan)."""
        return len(self.plan_stops) - 1

    def program(self, transcription: JerkTranscription, stops=None):
        """The transcribed program with the boundary conditions fixed
        (:func:`.program.build_program`).

        Rest (v = a = 0) at the first and last node, p = stop and v = 0 at
        every leg joint; the accelerations at the targets are free (and at
        the last node of a mirrored plan, its target).
        """
        return _program.build_program(self, transcription, stops)

    fix_stops = staticmethod(_program.fix_stops)

    def cached_program(self, tr: JerkTranscription, kind: str, total_time=None, stops=None):
        """A program for ``tr`` with the objective ``kind``, reused when one of
        the same structure was built before (:func:`.program.cached_program`)."""
        return _program.cached_program(self, tr, kind, total_time, stops)

    def set_objective(self, prog, kind: str, total_time: Optional[float] = None):
        """Objective of ``kind`` on a program (fixed total time for the
        min-jerk and max-margin objectives; :func:`.program.set_objective`)."""
        _program.set_objective(prog, kind, self.jerk_weight, total_time)

    def validate_stops(self) -> Optional[str]:
        """None when the stops can be used, else the reason (one line;
        :func:`.stops.unusable_stop`)."""
        return unusable_stop(self.robot, self.start, self.end, self.targets,
                             start_at_rest=not self.moving)

    def screen(self, trajectory) -> tuple:
        """The constraint groups of the first program: ``BASE_GROUPS`` and
        each other group that the guess brings near its limit
        (:func:`.program.screen_groups`)."""
        return _program.screen_groups(self.robot, self.rate, trajectory)

    def solve(self, progress: bool = False):
        """Plan: min-time, then the objective; returns a :class:`planner.solve.Result`.

        Parameters
        ----------
        progress : bool
            Show a progress bar over the starts.

        Returns
        -------
        planner.solve.Result
        """
        t_start = self.started = time.perf_counter()
        self.attempts, self.outcomes = [], {}
        reason = self.validate_stops()
        if reason is not None:
            return Result(False, None, None, reason, solve_details(self.objective, [], None,
                                                                   t_start))
        best = search.min_time(self, progress)
        details = solve_details(self.objective, self.attempts, best, t_start)
        if best is None or not best.verified:
            return report.unreached(self, best, details)
        final = best
        if self.objective != "min-time":
            final = search.other_objective(self, best)
            details = solve_details(self.objective, self.attempts, final, t_start,
                                    min_time=best)
            if not final.verified:
                return report.objective_failed(self, best, final, details)
        return report.succeeded(self, best, final, details)


def _shortest_leg(restart: Optional[Restart]) -> float:
    """The shortest leg (s) a plan's smoothed-tension rows are made for:
    ``SHORTEST_SHARE`` of the shortest leg of the plan it re-plans
    (``restart``), else ``SHORTEST_LEG``."""
    last = getattr(getattr(restart, "solution", None), "durations", None)
    return SHORTEST_LEG if last is None else SHORTEST_SHARE * float(np.min(last))


def plan_point_to_point(robot, spec, rate: float = 1000.0, progress: bool = False,
                        transcription: Optional[JerkTranscription] = None,
                        warm_start: Optional[WarmStart] = None, restart: Optional[Restart] = None,
                        stop_kernel: float = 0.0, smoothed_tension: bool = False):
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
    warm_start : planner.motions.warmstart.WarmStart, optional
        A neighbouring min-time motion to start from (``Result.warm_start``).
    restart : planner.motions.warmstart.Restart, optional
        An earlier plan's final solve of the same stops (``Result.restart``).
    stop_kernel : float
        s: the half-width of the triangular kernel the motion will be
        smoothed over (:func:`planner.solve.playable`); when > 0 each target
        holds that smoothed motion's pass at rest (:class:`PointToPointProblem`).
    smoothed_tension : bool
        With ``stop_kernel``: the tension rows held on that smoothed motion
        too (:class:`PointToPointProblem`).

    Returns
    -------
    planner.solve.Result
        ``trajectory`` is a :class:`planner.optimize.transcription.JerkTrajectory`
        (exact p, v, a, j at any t); ``details.motion``
        (:class:`~planner.feasibility.stats.PointToPointStats`) holds the leg
        durations (``durations_s``) and the final solve's IPOPT iterations
        and time, ``details.solve`` (:class:`~planner.feasibility.stats.SolveStats`)
        the total time and iterations and every solve tried.
    """
    problem = PointToPointProblem(robot, spec.start, spec.targets, spec.end, spec.objective,
                                  rate, transcription, warm_start=warm_start, restart=restart,
                                  stop_kernel=stop_kernel, smoothed_tension=smoothed_tension)
    return problem.solve(progress)
