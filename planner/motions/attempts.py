"""The solves of a point-to-point plan: one :class:`Attempt` per solve, the
closest to a feasible motion, and what they report (the failure message and
the result's ``details``)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..feasibility.constraints import CONSTRAINTS
from ..feasibility.stats import PlanDetails, PointToPointStats, SolveRecord, SolveStats, floats


@dataclass
class Attempt:
    """One solve: what was tried and how it ended (for the details and the
    diagnosis of a failure)."""

    guess: str
    success: bool
    verified: bool
    status: str
    iterations: int
    solve_time: float
    max_violation: float
    duration: float
    solution: object = field(repr=False, default=None)
    program: object = field(repr=False, default=None)
    report: object = field(repr=False, default=None)
    intermediate: bool = False          # a continuation step (other stops)
    transcription: object = field(repr=False, default=None)


def badness(robot, report) -> float:
    """The worst violation of a report relative to its constraint's scale."""
    return max([0.0] + [-c.margin / CONSTRAINTS[c.name].scale(robot)
                        for c in report.violations])


def closest(robot, attempts):
    """The attempt closest to a feasible motion of the real problem: a
    converged one with the smallest normalised verifier violation, else
    the one with the smallest constraint violation (None without one)."""
    tried = [a for a in attempts if a.solution is not None and not a.intermediate]
    if not tried:
        return None
    converged = [a for a in tried if a.success and a.report is not None]
    if converged:
        return min(converged, key=lambda a: badness(robot, a.report))
    return min(tried, key=lambda a: (a.max_violation, a.duration))


def why(attempt) -> str:
    """What blocks an attempt: the verifier's first violation, else the optimiser's."""
    if attempt.report is not None and not attempt.report.feasible:
        return attempt.report.violations[0].describe()
    return (f"the optimiser stopped ({attempt.status}) with "
            f"{attempt.solution.worst or 'no named constraint'} "
            f"violated by {attempt.max_violation:.3g}")


def failure(attempts, targets: int, best) -> str:
    """The message of a plan through ``targets`` targets that found no motion."""
    starts = len({a.guess.split()[0] for a in attempts})
    head = (f"no motion through the {targets} target(s) was found "
            f"({len(attempts)} solves from {starts} initial guesses)")

    if best is None:
        return head
    return f"{head}; the closest attempt ({best.guess}) is blocked by " + why(best)


def solve_details(objective: str, attempts, final, t_start: float, min_time=None) -> PlanDetails:
    """A plan's ``Result.details``: every solve, the final one's grid and
    durations, and (``min_time``, the min-time attempt of another objective)
    the min-time durations and the margin.

    Parameters
    ----------
    objective : str
    attempts : list of Attempt
        Every solve, in order.
    final : Attempt or None
        The final solve (None: the plan stopped before one).
    t_start : float
        ``time.perf_counter()`` at the start of the plan, s.
    min_time : Attempt, optional
        The verified min-time attempt of a min-jerk or max-margin plan.

    Returns
    -------
    planner.feasibility.stats.PlanDetails
        ``solve`` (:class:`~planner.feasibility.stats.SolveStats`) and ``motion``
        (:class:`~planner.feasibility.stats.PointToPointStats`).
    """
    solve = SolveStats(
        plan_time_s=time.perf_counter() - t_start,
        solve_time_s=float(sum(a.solve_time for a in attempts)),
        ipopt_iterations=int(sum(max(a.iterations, 0) for a in attempts)),
        solves=tuple(SolveRecord(a.guess, a.status, a.verified, a.iterations, a.solve_time,
                                 a.duration, a.transcription.nodes_per_segment,
                                 len(a.transcription.constraints)) for a in attempts))
    motion = PointToPointStats(objective=objective)
    if final is not None:
        tr = final.transcription
        motion = replace(motion, durations_s=floats(final.solution.durations),
                         duration_s=float(np.sum(final.solution.durations)),
                         final_iterations=final.iterations, final_solve_time_s=final.solve_time,
                         nodes_per_segment=tr.nodes_per_segment,
                         samples_per_interval=tr.samples_per_interval,
                         fine_groups=tuple(tr.fine_groups), tension_backoff_N=tr.tension_backoff,
                         constraints=tuple(tr.constraints), start=final.guess)
    if min_time is not None:
        margin = final.solution.extras.get("margin")
        motion = replace(motion, min_time_duration_s=min_time.duration,
                         min_time_durations_s=floats(min_time.solution.durations),
                         margin_N=None if margin is None else float(margin[0]))
    return PlanDetails(solve, motion)
