"""The settings of the point-to-point planner: grids, IPOPT options, weights,
the order of the starts, and the default transcription.

Every other module of :mod:`planner.motions.point_to_point` reads its
numbers from here; the names stay importable from the package.
"""

from __future__ import annotations

import numpy as np

from ...feasibility.constraints import CONSTRAINTS, POSITION_ONLY
from ...optimize.transcription import WARM_OPTIONS, JerkTranscription
from ...robot.winch import motor_scale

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
#: a warm start).  The slacks of the inequality rows start at least 1e-2 inside
#: their bounds (the variables and multipliers at 1e-8, as
#: :data:`planner.optimize.transcription.WARM_OPTIONS`): a carried warm start violates
#: some rows, and slacks pushed against their bounds cut IPOPT's steps short
#: for tens of iterations (measured: docs/point-to-point.md, "Warm starts").
WARM_NEAR_OPTIMUM = dict(WARM_OPTIONS, **NEAR_OPTIMUM_OPTIONS,
                         **{"ipopt.warm_start_slack_bound_push": 1e-2,
                            "ipopt.warm_start_slack_bound_frac": 1e-2})
#: IPOPT iterations of a restart's first solve
#: (:func:`planner.motions.point_to_point.starts.from_restart`): far more than
#: a converging restart takes, far fewer than a failing one would spend
#: before the cold starts (docs/point-to-point.md, "Warm starts").
RESTART_ITERATIONS = 100
#: IPOPT iterations of a verification round's re-solve (tension back-off
#: raised, or a finer grid, from the last solution).  Measured on the
#: examples' and ``init`` tours' plans: the re-solves that converged took 4
#: to 60 iterations; the two that did not (the ``init`` Sec. 7 tour's
#: single swing with tau_min raised 0.475 N) ran to the 400 of
#: ``max_iter``, 2.6 and 3.0 s, before a back-swing found the plan.
REFINE_ITERATIONS = 150
#: IPOPT options of a first solve that starts far from an optimum or from a
#: carried one: a fine solve from the guess itself after its coarse solve
#: failed (:func:`~.starts.far_start`), and a warm start's solve with its
#: multipliers.  Measured on the
#: smoothing re-plans of the examples and the ``init`` tours: those that
#: converged took 48 to 50 iterations; those that did not ran to 314-400
#: (5 to 37 s each) before the next start found the plan, 68-140 ms an
#: iteration, most of it factorising the KKT matrix again and again with
#: the Hessian's perturbation raised 8 times a round up to 1e20.  Such a
#: start gets 150 iterations, and gives up a search direction that needs a
#: perturbation over 1e8 (the failing swing of the ``init`` Sec. 7 tour
#: re-planned with tau_min 0.529 N higher: 150 iterations in 1.9 s instead
#: of 10.3 s, the same outcome).  The bound is not IPOPT's default for every
#: solve: a 6-interval swing from its guess needs more and converges.
#: MUMPS scales and permutes such a start's KKT matrices (its own defaults,
#: which the other solves turn off: ``IPOPT_OPTIONS`` of
#: :mod:`planner.optimize.transcription.solving`): far from an optimum they are ill-conditioned, and
#: unscaled each factorisation pivots at length (the ``init`` general tour's
#: failing warm start on a linear drive: 150 iterations in 17.4 s, 116 ms
#: each, against about 5 ms near an optimum).  Scaled, that tour plans in
#: 13.3 s instead of 25.9 s; every example, ``init`` tour and ring tour,
#: cubic and linear, plans the same to the byte.
FAR_START_OPTIONS = {"ipopt.max_iter": 150, "ipopt.max_hessian_perturbation": 1e8,
                     "ipopt.mumps_permuting_scaling": 7, "ipopt.mumps_scaling": 77}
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

    Parameters
    ----------
    robot : Robot

    Returns
    -------
    JerkTranscription
    """
    w = robot.winch
    jl = None
    max_jerk = CONSTRAINTS["winch_jerk"].limit(robot)
    if max_jerk is not None:
        jl = 0.5 * max_jerk / (motor_scale(w) * np.sqrt(3.0))
    return JerkTranscription(nodes_per_segment=NODES_PER_SEGMENT, samples_per_interval=1,
                             tension_backoff=0.1, jerk_limit=jl)


#: The shortest leg (s) the smoothed-tension rows of a plan with no earlier
#: plan to go by read far enough for
#: (:func:`planner.optimize.transcription.smoothed.reach`) ...
SHORTEST_LEG = 0.5
#: ... and, re-planning an earlier plan, this share of its shortest leg:
#: every interval more on either side adds to each node's rows and to the
#: factorisation's fill (p2p_general's re-plans on 80 intervals a leg took
#: 56 ms an iteration reading 10 intervals on either side).
SHORTEST_SHARE = 0.75
