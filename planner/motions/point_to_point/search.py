"""The order of the solves of a point-to-point plan.

Owns the search: min-time over the starts in turn -- an earlier plan's
restart, a warm start, the pendulum swings of ``HALF_SWINGS`` half-periods
(a given motion after the first; a swing whose coarse solve fails solved
from its guess after the others), the continuation -- until one gives a
verified motion or the iteration budget is spent (:func:`min_time`), then
the min-jerk or max-margin motion from the min-time one stretched in time
(:func:`other_objective`).
"""

from __future__ import annotations

from typing import Optional

from ..attempts import closest
from ..swings import stretched, swing_guess
from .program import cached_program
from .starts import coarse_start, continuation, far_start, from_guess, from_restart, \
    from_warm_start
from .settings import HALF_SWINGS
from .solving import spent, verified


def min_time(problem, progress: bool):
    """The first verified min-time attempt over the starts, else the best one
    (:func:`~planner.motions.attempts.closest`; None without any).

    A plan with the smoothed-tension rows (``shortest_leg`` set: a re-plan
    of :func:`planner.solve.solve` for a wide kernel) and a ``restart``
    starts from it only: on the examples, the ``init`` tours and 30 unseen
    problems every such plan that was found came from it, and the one that
    was not (a 20-target ring) spent 296 s in the other starts before the
    ladder fell back to the plan without the rows (docs/point-to-point.md).

    Parameters
    ----------
    problem : PointToPointProblem
    progress : bool
        Show a progress bar over the starts.

    Returns
    -------
    planner.motions.attempts.Attempt or None
    """
    tr0 = problem.transcription
    starts = start_order(problem)
    if progress:
        from tqdm import tqdm
        starts = tqdm(starts, desc="point-to-point starts", unit="start", leave=False)
    if problem.restart is not None and problem.restart.fits(problem.plan_stops):
        attempt = from_restart(problem, problem.restart)
        if attempt.verified:
            return attempt
        if problem.shortest_leg is not None:     # smoothed-tension rows: the restart only
            return closest(problem.robot, problem.attempts)
    if problem.warm_start is not None:
        attempt = from_warm_start(problem, problem.warm_start.moved(problem.stops))
        if attempt is not None and attempt.verified:
            return attempt
    far: list = []                                   # starts whose coarse solve failed
    for label, k in starts:
        if spent(problem, iterations=k != 0):        # the given motion past the budget too
            continue
        if k == 0:
            attempt = from_guess(problem, *problem.guess)
        elif k is not None:
            guess, legs = swing_guess(problem.robot, problem.plan_stops, k,
                                      not problem.mirrored)
            tr = tr0.with_options(constraints=problem.screen(guess))
            start = coarse_start(problem, tr, guess, legs, label)
            if start is None:
                far.append((tr, guess, legs, label))
                continue
            z0, options, multipliers = start
            attempt = verified(problem, tr, z0, "min-time", None, label, warm=multipliers,
                               options=options)
        else:
            attempt = _far_starts(problem, far) or continuation(problem, tr0)
        if attempt is not None and attempt.verified:
            return attempt
    return closest(problem.robot, problem.attempts)


def _far_starts(problem, far: list):
    """The first verified :func:`~.starts.far_start` of the starts ``far``
    (their transcription, guess, leg durations and label, in turn) within
    the iteration budget, else None."""
    for tr, guess, legs, label in far:
        if spent(problem, iterations=True):
            return None
        attempt = far_start(problem, tr, guess, legs, label)
        if attempt.verified:
            return attempt
    return None


def start_order(problem) -> list[tuple[str, Optional[int]]]:
    """The starts of :func:`min_time` in turn, (label, half swings a leg:
    0 the given motion, None the continuation): the pendulum swings
    (:data:`~.settings.HALF_SWINGS`), the given motion (``problem.guess``)
    after the swing and the first back-swing, the continuation last.

    The given motion of an online append (the running leg's way round,
    :func:`planner.online.leg.way_round`) lands in slower optima than the
    swings where they converge: tried after the swing alone, one of 40 legs
    of ``benchmarks/online.py --optimum 40`` (p2p_single_sec7, seed 0,
    request 41) took 1.1046 times the offline plan's time to its target,
    where the first back-swing converges to that plan.  The given motion
    is tried even when the swings before it used up the iteration budget
    (:func:`min_time`): it is the start an append relies on when they fail
    (the time budget still ends the search)."""
    starts: list[tuple[str, Optional[int]]] = [
        ("swing" if k == 1 else f"{k - 1} back-swing(s)", k) for k in HALF_SWINGS]
    if problem.guess is not None:
        starts.insert(2, ("given motion", 0))
    return starts + [("continuation", None)]


def other_objective(problem, best):
    """The min-jerk or max-margin attempt at ``problem.time_factor`` times the
    duration of the verified min-time attempt ``best``, started from its
    motion stretched in time on its transcription (the split between the
    legs free)."""
    target = problem.time_factor * best.duration
    sol = best.solution
    guess = stretched(best.program.trajectory(sol), problem.time_factor)
    tr = best.transcription
    prog = cached_program(problem, tr, problem.objective, target)
    z0 = prog.guess_from(guess, sol.durations * problem.time_factor,
                         **({"margin": 0.0} if problem.objective == "max-margin" else {}))
    return verified(problem, tr, z0, problem.objective, target, problem.objective)
