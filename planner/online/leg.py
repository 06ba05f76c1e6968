"""State-to-state legs: from a moving platform to a target, then to rest.

A leg starts from a state (p, v, a) that a verified motion passes,
anywhere, beyond the static workspace too; it reaches its target with
zero velocity (at rest inside the static workspace, or as a turning point
beyond it, as a point-to-point target is reached) and then comes to rest
at the end point inside the static workspace.  That tail is the leg's
verified way to stop.  It is the point-to-point program of
:class:`~planner.motions.point_to_point.PointToPointProblem` with its
first node fixed to the moving state (and its rows there left free: that
state is given).  It starts from the pendulum swings of a point-to-point
plan, solved on the fine grid at once (from a moving state the coarse grid
rarely fits).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, cast

import numpy as np

from ..feasibility.result import Result
from ..feasibility.trajectory import Trajectory, played_in_turn
from ..motions.point_to_point import PointToPointProblem
from ..motions.point_to_point.program import pass_moments
from ..motions.swings import swing_guess
from ..motions.warmstart import Restart, WarmStart
from ..optimize.transcription import JerkProgram, JerkTrajectory, node_times
from ..optimize.transcription.solution import Solution

#: IPOPT iterations a leg's solve may take: a pendulum-swing start that has
#: not converged by then (most converge in 30-70) gives way to the next.
MAX_ITER = 150

#: IPOPT's ``max_hessian_perturbation`` of a leg's solves: a direction that
#: needs more is given up rather than factorised again with the Hessian's
#: perturbation raised 8 times a round up to 1e20 (up to 140 ms an
#: iteration in failing point-to-point solves).  Measured with
#: ``benchmarks/online.py --requests 100`` against e944bb3, twice
#: (docs/api.md): the same requests accepted, the answers' p99 31-41 %
#: shorter.
HESSIAN_BOUND = 1e8


@dataclass(frozen=True)
class Planned:
    """A leg's motion on its own clock, from its start.

    Attributes
    ----------
    result : Result
        The planner's, with its ``trajectory`` (a
        :class:`~planner.optimize.transcription.JerkTrajectory`).
    reach : float
        When the target is reached, s after the start.
    """

    result: Result
    reach: float


def plan_leg(robot, state, target, end, rate: float, half: float = 0.0, window=None,
             guess=None, warm_start: Optional[WarmStart] = None, max_iter: int = MAX_ITER,
             iteration_budget: int = 2000, time_budget: Optional[float] = None) -> Planned:
    """The min-time leg from ``state`` to ``target`` and on to rest at ``end``.

    Parameters
    ----------
    robot : Robot
        The robot the leg is planned on (limits narrowed by the caller).
    state : tuple of ndarray
        (p, v, a) at the start, m, m/s, m/s^2, shape (3,) each; at rest
        (v = a = 0) for the first leg of a run.
    target, end : array_like, shape (3,)
        The target (zero velocity) and the rest pose after it, m.
    rate : float
        Verification rate, Hz.
    half : float
        s: the half-width h of the kernel the run is smoothed over; the
        smoothed motion passes the target at rest
        (:func:`~planner.motions.point_to_point.program.smoothed_targets`;
        0: the leg itself does).
    window : array_like, shape (6,), optional
        :func:`pass_window` of the motion this leg takes over from, at its
        target: held, so that the run still passes that target at rest (an
        append at the planned reach); default free.
    guess : tuple, optional
        (trajectory, leg durations): a motion from ``state`` to start from
        (:func:`way_round`), after the single pendulum swing.
    warm_start : WarmStart, optional
        A motion near this leg's optimum, solved from first (:func:`rest_of`).
    max_iter : int
        IPOPT iterations a solve may take (a start that does not converge
        within them gives way to the next).
    iteration_budget : int
        IPOPT iterations of all its solves after which no start or
        refinement begins (PointToPointProblem's).
    time_budget : float, optional
        Seconds the planner may take: past them no start begins and no
        solve goes on (the first verified leg is the answer).

    Returns
    -------
    Planned
    """
    p, v, a = (np.asarray(x, dtype=float).reshape(3) for x in state)
    problem = PointToPointProblem(robot, p, [target], end, rate=rate, start_velocity=v,
                                  start_acceleration=a, max_iter=max_iter, stop_kernel=half,
                                  start_window=window, guess=guess, warm_start=warm_start,
                                  iteration_budget=iteration_budget, time_budget=time_budget,
                                  hessian_bound=HESSIAN_BOUND)
    result = problem.solve()
    reach = 0.0
    if result.success and result.details.motion is not None:
        reach = float(result.details.motion.durations_s[0])
    return Planned(result, reach)


def node_after(motion: JerkTrajectory, tau: float) -> int:
    """The index of the first node of ``motion`` at or after ``tau`` (s, on
    its clock; the last node past its end).

    A leg takes over there: its grid's first interval then starts where one
    of the running leg's does.  From a state inside an interval a leg of
    another grid often cannot follow: the running leg may be riding a limit
    (a winch speed) with a jerk that changes at its next node, and no
    constant jerk over the new grid's first interval stays within it."""
    k = int(np.searchsorted(motion.times, tau - 1e-9))
    return min(k, len(motion.times) - 1)


def way_round(robot, motion: JerkTrajectory, k: int, target, end) -> tuple:
    """A guess for a leg taking over ``motion`` at its node ``k``: the
    running leg's own way to rest at ``end`` (verified), then a pendulum
    swing out to ``target`` and back (:func:`~planner.motions.swings.swing_guess`).

    Returns
    -------
    tuple
        (Trajectory, leg durations (2,), s): through ``target`` (zero
        velocity) to rest at ``end``.
    """
    rest = JerkTrajectory(motion.times[k:] - motion.times[k], motion.states[k:],
                          motion.jerks[k:])
    swing, legs = swing_guess(robot, [end, target, end], 1)
    starts = np.array([0.0, rest.duration])

    def evaluate(t):
        return played_in_turn([rest, swing], starts, t)

    return Trajectory(rest.duration + swing.duration, evaluate), \
        np.array([rest.duration + legs[0], legs[1]])


def rest_of(motion: JerkTrajectory, k: int, reach: float, found: WarmStart, target,
            end, solved: Optional[Restart] = None) -> Optional[WarmStart]:
    """The rest of a running leg from its node ``k`` as the warm start of a
    leg from there to ``target`` (a retarget): its motion on to its own
    target (reached at ``reach``, s on its clock) and to rest, on its grid
    and with its constraint groups (``found``, the running leg's
    ``Result.warm_start``), and with its final solve's multipliers carried
    in time onto the nodes of that rest (``solved``, the leg's
    ``Result.restart``, when its program has the leg's two segments:
    :meth:`~planner.optimize.transcription.JerkProgram.carried`; else
    ``found``'s as they are, node by node).

    From any state a min-time motion passes, the rest of it is the min-time
    motion to its target (the principle of optimality), so for a target
    moved a little this starts next to the new optimum.  None when ``k`` is
    not before ``reach``.
    """
    tau = float(motion.times[k])
    durations = np.array([reach - tau, motion.duration - reach])
    if not durations[0] > 1e-9:
        return None
    n = found.nodes_per_segment
    t = tau + node_times(durations, n)
    s = motion.evaluate(t)
    jerks = motion.evaluate(0.5 * (t[1:] + t[:-1])).j
    stops = [motion.states[k][0:3], np.asarray(target, dtype=float), np.asarray(end, float)]
    multipliers = found.multipliers
    if multipliers is not None and solved is not None:
        program = cast(Optional[JerkProgram], solved.program)
        solution = cast(Solution, solved.solution)
        if program is not None and program.segments == found.solved_legs == len(durations):
            multipliers = program.carried(program, solution,
                                          node_times(solution.durations, program.n), t)
    return WarmStart(np.vstack(stops), durations, np.hstack([s.p, s.v, s.a]), jerks,
                     found.constraints, found.fine_groups, multipliers, found.solved_legs)


def pass_window(motion: JerkTrajectory, reach: float, half: float) -> np.ndarray:
    """What the jerk of ``motion`` over ``half`` (s) after ``reach`` (s, one
    of its node times) adds to its smoothed position (m) and velocity (m/s)
    there (:func:`~planner.motions.point_to_point.program.pass_moments`),
    shape (6,): the values a leg appended at ``reach`` holds."""
    k = node_after(motion, reach)
    jerks, gaps = list(motion.jerks[k:]), list(motion.times[k:-1] - motion.times[k])
    return np.concatenate(pass_moments(jerks, gaps, half))
