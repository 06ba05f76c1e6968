"""Where the solves of a point-to-point plan start: coarse solves, warm
starts, restarts and the continuation.

Owns how a start's first solve begins: a guess solved on a coarse grid
first (:func:`coarse_start`), or from itself when that failed
(:func:`far_start`), a neighbouring motion carried onto the stops
(:func:`from_warm_start`), an earlier plan's final solve of the same stops
(:func:`from_restart`), and the targets pulled towards the start and pushed
back out (:func:`continuation`).  Each runs its verified solves with
:func:`~planner.motions.point_to_point.solving.verified`.
"""

from __future__ import annotations

from ...optimize.transcription import GROUPS, JerkTrajectory, node_times
from ..swings import swing_guess
from .program import cached_program
from .settings import COARSE_NODES_PER_SEGMENT, CONTINUATION, FAR_START_OPTIONS, \
    RESTART_ITERATIONS, WARM_NEAR_OPTIMUM
from .solving import attempt_of, ipopt_options, spent, verified


def coarse_start(problem, tr, guess, legs, label):
    """How a start's first solve on the grid of ``tr`` begins: (scaled z0,
    IPOPT options, multipliers or None), or None when its coarse solve fails.

    The guess is first solved on a coarse grid (``COARSE_NODES_PER_SEGMENT``
    intervals per leg, each iteration about a third of the cost), and the
    fine program starts from that motion and its multipliers
    (:meth:`planner.optimize.transcription.JerkProgram.resample`), with
    ``NEAR_OPTIMUM_OPTIONS``; if the grid is not much finer, from the guess
    itself with IPOPT's defaults.  A start whose coarse solve fails may
    still be solved from the guess itself on the fine grid
    (:func:`far_start`), after the other starts.

    Parameters
    ----------
    problem : PointToPointProblem
    tr : JerkTranscription
        The fine transcription.
    guess : Trajectory
        The start's motion.
    legs : array_like
        Its leg durations, s.
    label : str
        The start's name in the attempts (``"<label> (coarse)"``).

    Returns
    -------
    tuple or None
    """
    prog = cached_program(problem, tr, "min-time")
    # a start in motion is solved on its own grid: on the coarse one its
    # given state (an acceleration the jerk limit must unwind) rarely fits
    if tr.nodes_per_segment < 2 * COARSE_NODES_PER_SEGMENT or problem.moving:
        return prog.guess_from(guess, legs), None, None
    coarse_tr = tr.with_options(nodes_per_segment=COARSE_NODES_PER_SEGMENT, fine_groups=())
    coarse = cached_program(problem, coarse_tr, "min-time")
    sol = coarse.solve(coarse.guess_from(guess, legs), options=ipopt_options(problem))
    problem.attempts.append(attempt_of(f"{label} (coarse)", sol, coarse, coarse_tr,
                                       intermediate=True))
    if not sol.success:
        return None
    z0, multipliers = prog.resample(coarse, sol)
    return z0, WARM_NEAR_OPTIMUM, multipliers


def far_start(problem, tr, guess, legs, label):
    """The verified solves of a start whose coarse solve failed
    (:func:`coarse_start`): on the grid of ``tr`` from the guess itself,
    with ``FAR_START_OPTIONS``.  :func:`~.search.min_time` tries them after
    the other pendulum starts, which find the plan in the measured cases
    where this start fails and cost less than it where it converges
    (docs/point-to-point.md, "Warm starts")."""
    z0 = cached_program(problem, tr, "min-time").guess_from(guess, legs)
    return verified(problem, tr, z0, "min-time", None, label, options=FAR_START_OPTIONS)


def from_warm_start(problem, warm_start):
    """The start from a warm start carried onto the stops (None without one):
    solved on the warm start's grid, with its constraint groups (and those
    checked half-way) and those the motion brings near their limits
    (:meth:`~planner.motions.point_to_point.PointToPointProblem.screen`).

    When the program is the one the warm start's multipliers belong to (no
    group added), the solve starts from the carried motion and those
    multipliers, with ``FAR_START_OPTIONS`` (which saves the coarse solves:
    docs/point-to-point.md, "Warm starts"); else from a coarse solve first
    (:func:`coarse_start`), and not at all when that fails (None).
    """
    if warm_start is None:
        return None
    if problem.mirrored:
        warm_start = warm_start.leading(1)
    n = warm_start.nodes_per_segment
    guess = JerkTrajectory(node_times(warm_start.durations, n), warm_start.states, warm_start.jerks)
    groups = set(warm_start.constraints) | set(problem.screen(guess))
    tr = problem.transcription.with_options(
        nodes_per_segment=n, constraints=tuple(g for g in GROUPS if g in groups),
        fine_groups=tuple(g for g in warm_start.fine_groups if g in groups))
    prog = cached_program(problem, tr, "min-time")
    warm = warm_start.multipliers
    if warm is not None and groups == set(warm_start.constraints) \
            and warm_start.solved_legs == prog.segments \
            and (len(warm.lam_g), len(warm.lam_x)) == (prog.constraint_count(),
                                                       prog.variable_count()):
        z0 = prog.guess_from(guess, warm_start.durations)
        options = dict(WARM_NEAR_OPTIMUM, **FAR_START_OPTIONS)
    else:
        # a warm start whose coarse solve fails is not refined on the fine
        # grid (that fine solve fails too, at length): the cold starts follow
        start = coarse_start(problem, tr, guess, warm_start.durations, "warm start")
        if start is None:
            return None
        z0, options, warm = start
    return verified(problem, tr, z0, "min-time", None, "warm start", warm=warm, options=options)


def from_guess(problem, guess, legs):
    """The start from a given motion ``guess`` (Trajectory) of leg durations
    ``legs`` (s, (S,)): solved on the default grid, with the constraint
    groups it brings near their limits, from the motion itself (no coarse
    solve: a start in motion rarely fits the coarse grid)."""
    tr = problem.transcription.with_options(constraints=problem.screen(guess))
    z0 = cached_program(problem, tr, "min-time").guess_from(guess, legs)
    return verified(problem, tr, z0, "min-time", None, "given motion")


def from_restart(problem, restart):
    """The start from an earlier plan's final solve of the same stops: from
    its solution with its multipliers, on its grid with its groups (and
    those checked half-way) and this problem's back-offs, with no coarse
    solve (at most ``RESTART_ITERATIONS`` iterations in its first solve).

    It lands where a start from the plan's
    :class:`~planner.motions.warmstart.WarmStart` lands, in fewer iterations
    than a warm start without multipliers; the plan's raised back-offs are
    not kept, since they move the durations to other local optima
    (docs/point-to-point.md, "Warm starts").  A plan whose tension rows hold
    the smoothed motion (``shortest_leg`` set) starts on the default grid
    whatever grid the earlier plan ended on: its verifier checks the
    smoothed motion, which the dips between the nodes that refined the
    earlier plan do not reach.
    """
    last = restart.transcription
    n = problem.transcription.nodes_per_segment if problem.shortest_leg is not None \
        else last.nodes_per_segment
    tr = problem.transcription.with_options(nodes_per_segment=n,
                                            constraints=last.constraints,
                                            fine_groups=last.fine_groups)
    sol, z0, warm = restart.solution, restart.solution.z, restart.solution
    prog = cached_program(problem, tr, "min-time")
    if restart.program is not None and not prog.same_layout(restart.program):
        z0, warm = prog.resample(restart.program, sol)   # other rows: carried over
    return verified(problem, tr, z0, "min-time", None, "restart", warm=warm,
                    options=dict(WARM_NEAR_OPTIMUM, **{"ipopt.max_iter": RESTART_ITERATIONS}))


def continuation(problem, tr0):
    """Targets pulled towards the start, then pushed back out (warm starts):
    the last attempt, or the first that fails to converge."""
    guess, _ = swing_guess(problem.robot, problem.plan_stops, 1, not problem.mirrored)
    tr = tr0.with_options(constraints=problem.screen(guess))
    z0, attempt = None, None
    for lam in CONTINUATION:
        if attempt is not None and spent(problem):
            return attempt
        stops = problem.plan_stops.copy()
        pulled = problem.start + lam * (problem.targets - problem.start)
        stops[1:1 + len(problem.targets)] = pulled
        if z0 is None:
            g, lg = swing_guess(problem.robot, stops, 1, not problem.mirrored)
            z0 = cached_program(problem, tr, "min-time", None, stops).guess_from(g, lg)
        last = lam == CONTINUATION[-1]
        attempt = verified(problem, tr, z0, "min-time", None, f"continuation {lam:g}",
                           None if last else stops)
        if not attempt.success:
            return attempt
        z0 = attempt.solution.z
    return attempt
