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
from typing import Optional

import numpy as np

from ..feasibility.result import Result
from ..motions.point_to_point import PointToPointProblem
from ..motions.point_to_point.program import pass_moments
from ..optimize.transcription import JerkTrajectory

#: IPOPT iterations a leg's solve may take: a pendulum-swing start that has
#: not converged by then (most converge in 30-70) gives way to the next.
MAX_ITER = 150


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
             max_iter: int = MAX_ITER, time_budget: Optional[float] = None) -> Planned:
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
        append); default free.
    max_iter : int
        IPOPT iterations a solve may take (a start that does not converge
        within them gives way to the next).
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
                                  start_window=window, time_budget=time_budget)
    result = problem.solve()
    reach = 0.0
    if result.success and result.details.motion is not None:
        reach = float(result.details.motion.durations_s[0])
    return Planned(result, reach)


def pass_window(motion: JerkTrajectory, reach: float, half: float) -> np.ndarray:
    """What the jerk of ``motion`` over ``half`` (s) after ``reach`` (s, one
    of its node times) adds to its smoothed position (m) and velocity (m/s)
    there (:func:`~planner.motions.point_to_point.program.pass_moments`),
    shape (6,): the values a leg appended at ``reach`` holds."""
    k = int(np.argmin(np.abs(motion.times - reach)))
    jerks, gaps = list(motion.jerks[k:]), list(motion.times[k:-1] - motion.times[k])
    return np.concatenate(pass_moments(jerks, gaps, half))
