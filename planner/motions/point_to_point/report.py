"""What a point-to-point plan returns: the whole motion and the :class:`Result`.

Owns the motion of an attempt as the plan returns it (a mirrored plan's
half swing joined to its reverse: :func:`whole`, :func:`motion`), the
:class:`~planner.motions.warmstart.WarmStart` and :class:`~planner.motions.warmstart.Restart`
a success hands on, and the three outcomes of a plan: no verified min-time
motion (:func:`unreached`), a min-jerk or max-margin motion that fails
(:func:`objective_failed`), and a success (:func:`succeeded`) with its
one-line message.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...feasibility.result import Result
from ...feasibility.stats import PlanDetails, PointToPointStats, floats
from ...optimize.transcription import Multipliers
from ..attempts import failure, why
from ..warmstart import Restart, WarmStart


def whole(problem, trajectory):
    """The whole motion of a program's trajectory: a mirrored plan's half
    swing joined to its reverse (:meth:`JerkTrajectory.and_back`), which
    is what the verifier checks and the plan returns."""
    return trajectory.and_back() if problem.mirrored else trajectory


def motion(problem, attempt) -> tuple:
    """:func:`stopped` of an attempt's solve."""
    return stopped(problem, attempt.program, attempt.solution)


def stopped(problem, prog, sol, stops=None) -> tuple:
    """The whole motion of a solve ``sol`` of ``prog`` (:func:`whole`), its
    ``stop_times`` set at the targets (the joints of the legs), and its leg
    durations, s (each of a mirrored plan's half swing twice).  With a
    ``stop_kernel`` its ``stop_points`` are the targets of ``stops`` (default
    the problem's ``plan_stops``; a continuation step's are others): the
    program put the smoothed motion there (:func:`.program.smoothed_targets`),
    not the motion itself."""
    out = whole(problem, prog.trajectory(sol))
    durations = np.tile(sol.durations, 2 if problem.mirrored else 1)
    out.stop_times = np.cumsum(durations)[:-1]
    if problem.stop_kernel:
        stops = problem.plan_stops if stops is None else np.asarray(stops, dtype=float)
        out.stop_points = stops[1:1 + len(problem.targets)].copy()
    return out, durations


def trajectory_or_none(problem, attempt):
    """The whole motion of an attempt, or None when its solution makes none."""
    try:
        return whole(problem, attempt.program.trajectory(attempt.solution))
    except ValueError:
        return None


def warm_start_of(problem, attempt) -> WarmStart:
    """The min-time motion of a verified attempt as a :class:`WarmStart` of the
    whole motion (both legs of a mirrored plan)."""
    out, durations = motion(problem, attempt)
    sol = attempt.solution
    return WarmStart(problem.stops, durations, out.states, out.jerks,
                     attempt.transcription.constraints, attempt.transcription.fine_groups,
                     Multipliers(sol.lam_g, sol.lam_x), attempt.program.segments)


def unreached(problem, best, details: PlanDetails) -> Result:
    """The failure of a plan with no verified min-time motion: the closest
    attempt ``best`` (or None) as its trajectory and report."""
    return Result(False, None if best is None else trajectory_or_none(problem, best),
                  None if best is None else best.report,
                  failure(problem.attempts, len(problem.targets), best), details)


def objective_failed(problem, best, second, details: PlanDetails) -> Result:
    """The failure of the min-jerk or max-margin attempt ``second`` started
    from the verified min-time attempt ``best``."""
    target = problem.time_factor * best.duration
    return Result(False, trajectory_or_none(problem, second), second.report,
                  f"the {problem.objective} motion at {target:.3f} s "
                  f"({problem.time_factor:g} x the min-time {best.duration:.3f} s) "
                  "failed: " + why(second), details)


def succeeded(problem, best, final, details: PlanDetails) -> Result:
    """The success of a plan: the verified attempt ``final`` of the
    objective, ``best`` the verified min-time one (the same for min-time).

    Parameters
    ----------
    problem : PointToPointProblem
    best, final : planner.motions.attempts.Attempt
    details : planner.feasibility.stats.PlanDetails
        The result's ``details`` (:func:`planner.motions.attempts.solve_details`;
        a mirrored plan's ``motion`` gets both halves' durations).

    Returns
    -------
    planner.solve.Result
        With the warm start and restart of ``best``.
    """
    (traj, durations), rep = motion(problem, final), final.report
    if problem.mirrored:
        figures = details.motion
        assert isinstance(figures, PointToPointStats)      # a point-to-point plan's
        details = replace(details, motion=replace(
            figures, mirrored=True, durations_s=floats(durations),
            duration_s=traj.duration))
    tension = rep["tension"]
    message = (f"point-to-point, {problem.objective}: {len(problem.targets)} target(s) "
               f"reached with zero velocity, duration {traj.duration:.3f} s (legs "
               + ", ".join(f"{d:.3f}" for d in durations)
               + f" s), verified at {problem.rate:g} Hz; smallest tension margin "
               f"{tension.margin:.3g} N at {tension.where}, t = {tension.time:.3f} s")
    if problem.objective != "min-time":
        message += (f"; total time fixed at {problem.time_factor:g} x the min-time "
                    f"{best.duration:.3f} s")
    return Result(True, traj, rep, message, details, warm_start=warm_start_of(problem, best),
                  restart=Restart(problem.plan_stops, best.transcription, best.solution,
                                  best.program))
