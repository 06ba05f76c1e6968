"""The verified solves of a point-to-point plan and their iteration budget.

Owns one start's solve-verify-refine loop (:func:`verified`, on
:func:`planner.optimize.transcription.refine.solve_refined` with the
:data:`~planner.optimize.transcription.refine.POINT_TO_POINT` preset), the
record of each solve as an :class:`~planner.motions.attempts.Attempt`
(:func:`attempt_of`, appended to ``problem.attempts``), the IPOPT options of
one solve (:func:`ipopt_options`) and the budget that ends the search
(:func:`spent`).
"""

from __future__ import annotations

import time

import numpy as np

from ...feasibility.result import check
from ...optimize.smoothing import smooth
from ...optimize.transcription.refine import POINT_TO_POINT, solve_refined
from ..attempts import Attempt
from .program import cached_program, grid
from .report import stopped, whole
from .settings import NEAR_OPTIMUM_OPTIONS, REFINE_ITERATIONS, WARM_NEAR_OPTIMUM


def attempt_of(label: str, sol, prog, tr, report=None, verified: bool = False,
               intermediate: bool = False) -> Attempt:
    """The :class:`Attempt` of one solve ``sol`` of ``prog`` (transcription
    ``tr``), with its verifier ``report`` when it has one."""
    return Attempt(label, sol.success, verified, sol.status, sol.iterations, sol.solve_time,
                   sol.max_violation, float(np.sum(sol.durations)), sol, prog, report,
                   intermediate=intermediate, transcription=tr)


def verified(problem, tr, z0, kind, total_time, label, stops=None, warm=None, options=None):
    """Solve, verify, refine (:data:`~planner.optimize.transcription.refine.POINT_TO_POINT`):
    the last :class:`Attempt`.

    ``options`` are IPOPT options of the first solve (the re-solves use
    ``NEAR_OPTIMUM_OPTIONS``, at most ``REFINE_ITERATIONS`` iterations).
    ``stops`` other than the problem's (a continuation step) are solved
    once, without verification rounds, and their attempt is never
    ``verified``: its motion goes through those stops, not the plan's (a
    continuation that ran out of budget after such a step returned it as
    the plan: a 20-target ring's, whose stop correction then cost 41 N).
    A start whose solve (the first or
    a round's) lands on a motion another start already refined from (same
    duration to 1e-6 s, same transcription) returns that outcome instead of
    repeating it (``problem.outcomes``).
    """
    keys = []                                        # the rounds' motions

    def solve(tr, last):
        """One round on ``tr`` from the last attempt: (attempt, report to refine on)."""
        nonlocal z0, warm
        prog = cached_program(problem, tr, kind, total_time, stops)
        if last is not None and grid(tr) != grid(last.transcription):
            z0, warm = prog.resample(last.program, last.solution)   # a new grid
        elif last is not None:
            z0, warm = last.solution.z, last.solution
        same = warm is not None and prog.constraint_count() == len(warm.lam_g)
        if last is not None and spent(problem):
            return None, None                        # out of budget: keep the last one
        if last is None:
            ipopt = options
        else:                                        # from the last solution
            ipopt = dict(WARM_NEAR_OPTIMUM if same else NEAR_OPTIMUM_OPTIONS,
                         **{"ipopt.max_iter": REFINE_ITERATIONS})
        sol = prog.solve(z0, warm=warm if same else None, options=ipopt_options(problem, ipopt))
        report = check(problem.robot, played(problem, prog, sol, stops), problem.rate)
        # a continuation step's motion goes through other stops: never this plan's
        attempt = attempt_of(label, sol, prog, tr, report,
                             bool(sol.success and report.feasible and stops is None),
                             intermediate=stops is not None)
        problem.attempts.append(attempt)
        if not sol.success or attempt.verified or stops is not None:
            return attempt, None
        keys.append((kind, round(attempt.duration, 6), tr))
        if keys[-1] in problem.outcomes:
            return problem.outcomes[keys[-1]], None
        return attempt, report

    attempt = solve_refined(solve, tr, problem.robot, POINT_TO_POINT, problem.refinements + 1)
    for key in keys:
        problem.outcomes.setdefault(key, attempt)
    return attempt


def played(problem, prog, sol, stops=None):
    """What the verifier checks of a solve ``sol`` of ``prog``: the whole
    motion (:func:`.report.whole`); when the plan's tension rows hold the
    motion smoothed over the kernel of ``stop_kernel`` (``shortest_leg``
    set, :mod:`planner.optimize.transcription.smoothed`), that smoothed
    motion with its targets put back at rest (``stops``, default the
    problem's: :func:`.report.stopped`, as the plan's result sets them), the
    one the drive plays and :func:`planner.solve.playable` checks."""
    if problem.shortest_leg is None:
        return whole(problem, prog.trajectory(sol))
    motion, _ = stopped(problem, prog, sol, stops)
    return smooth(motion, 2.0 * problem.stop_kernel)


def ipopt_options(problem, options=None) -> dict:
    """IPOPT options of one solve: ``options`` and the iteration limit
    (``problem.max_iter``, or the lower one ``options`` asks for); with a
    ``problem.time_budget``, no solve longer than it (one value, so that
    the solver built for these options is kept); with a
    ``problem.hessian_bound``, that ``max_hessian_perturbation`` unless
    ``options`` give one."""
    out = dict(options or {})
    out["ipopt.max_iter"] = min(problem.max_iter, out.get("ipopt.max_iter", problem.max_iter))
    if problem.hessian_bound is not None:
        out.setdefault("ipopt.max_hessian_perturbation", problem.hessian_bound)
    if problem.time_budget is not None:
        out["ipopt.max_wall_time"] = problem.time_budget
    return out


def spent(problem, iterations: bool = True) -> bool:
    """True when the plan used up its ``time_budget`` (from
    ``problem.started``, a :func:`time.perf_counter` time), or, with
    ``iterations``, the solves so far ``problem.iteration_budget``."""
    if problem.time_budget is not None and \
            time.perf_counter() - problem.started >= problem.time_budget:
        return True
    return iterations and \
        sum(max(a.iterations, 0) for a in problem.attempts) >= problem.iteration_budget
