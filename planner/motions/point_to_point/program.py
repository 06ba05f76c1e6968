"""The program of a point-to-point plan: the transcription with its stops fixed.

Owns what a solve is a solve of: the transcribed program with the boundary
conditions of the stops (:func:`build_program`, :func:`fix_stops`), its
objective (:func:`set_objective`), the programs kept for reuse
(:func:`cached_program`), the constraint groups of a start's first program
(:func:`screen_groups`) and a transcription's grid (:func:`grid`).  The
functions that take ``problem`` read its robot, stops and settings (a
:class:`~planner.motions.point_to_point.PointToPointProblem`).
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from ...feasibility.constraints import CONSTRAINTS, limit
from ...feasibility.verify import margins
from ...optimize.transcription import BASE_GROUPS, GROUPS, JerkTranscription
from ...optimize.transcription import smoothed
from ...optimize.transcription.cache import cached, fingerprint


#: The program variable of :func:`smoothed_targets`: the kernel's half-width,
#: s (that of the smoothed-tension rows too).
KERNEL = smoothed.KERNEL

#: The rows of :func:`smoothed_targets` of a plan from rest read 1 / REACH
#: of each leg's intervals on either side of a target (rows of all of them
#: would couple every jerk of two legs).
REACH = 4

#: How far a held :attr:`start_window` may move the previous target's
#: smoothed pass: 20 um, then 2 mm/s.
WINDOW_TOLERANCE = np.r_[np.full(3, 2e-5), np.full(3, 2e-3)]


def build_program(problem, transcription: JerkTranscription, stops=None):
    """The transcribed program with the boundary conditions fixed.

    Rest (v = a = 0) at the first and last node, p = stop and v = 0 at
    every leg joint; the accelerations at the targets are free (and at
    the last node of a mirrored plan, its target).  At every leg joint the
    jerks on its two sides add up to zero (:func:`balance_stop_jerks`).

    Parameters
    ----------
    problem : PointToPointProblem
    transcription : JerkTranscription
    stops : array_like, shape (legs + 1, 3), optional
        Default: the problem's ``plan_stops``, m.

    Returns
    -------
    planner.optimize.transcription.JerkProgram
    """
    prog = smoothed_reach(problem, transcription).transcribe(problem.robot, problem.legs)
    if problem.stop_kernel:
        smoothed_targets(prog, len(problem.targets), problem.stop_kernel, problem.mirrored,
                         window_reach(problem, prog.n))
        prog.fix_variable(KERNEL, problem.stop_kernel)
    fix_stops(prog, problem.plan_stops if stops is None else stops, not problem.mirrored,
              problem.start_state, problem.start_window)
    balance_stop_jerks(prog, problem.legs)
    return prog


def smoothed_reach(problem, tr: JerkTranscription) -> JerkTranscription:
    """``tr`` with the smoothed-tension rows of a plan whose
    ``shortest_leg`` is set (``smoothed_tension``): reading as many
    intervals on either side as the kernel's half-width needs on a leg that
    short (:func:`planner.optimize.transcription.smoothed.reach`); else as
    it is."""
    if problem.shortest_leg is None:
        return tr
    return tr.with_options(smoothed_reach=smoothed.reach(
        tr.nodes_per_segment, problem.stop_kernel, problem.shortest_leg))


def window_reach(problem, n: int) -> Optional[int]:
    """How many intervals on either side of a target the rows of
    :func:`smoothed_targets` read: a quarter of a leg's (:data:`REACH`) for
    a plan from rest, with each leg held at least that long
    (4 h), else (a start in motion, :mod:`planner.online`, whose legs may be
    short) all of them."""
    if problem.moving or not problem.stop_kernel:
        return None
    return max(1, n // REACH)


def window_sums(jerks, offsets, half: Any, power: int, fmax=np.maximum):
    """sum_m (j_m - j_(m-1)) max(0, h - c_m)^power, j_(-1) = 0: the moments
    power int_0^h (h - u)^(power - 1) j(u) du of a piecewise-constant jerk
    over the half-width h of a smoothing kernel from a node, its pieces
    j_m beginning c_m after (or before) it.

    One definition for the program's rows (CasADi expressions, ``fmax`` =
    ``casadi.fmax``) and for a planned motion's values (numpy, the default).

    Parameters
    ----------
    jerks : sequence of (3,) arrays or expressions
        j_m, m/s^3, in order away from the node.
    offsets : sequence of floats or expressions
        c_m >= 0, s, increasing; c_0 = 0.
    half : float or expression
        h, s (the program's :data:`KERNEL` variable in its rows).
    power : int
        5 (the position's moment) or 4 (the velocity's).

    Returns
    -------
    (3,) array or expression, m/s^3 s^power
    """
    total, before = 0.0, 0.0
    for j, c in zip(jerks, offsets):
        total = total + (j - before) * fmax(0.0, half - c) ** power
        before = j
    return total


def pass_moments(jerks, offsets, half: Any, fmax=np.maximum) -> tuple:
    """What the jerk pieces on one side of a node add to the smoothed
    motion's pass there: (position, m: the power-5 :func:`window_sums` over
    120 h^2; velocity, m/s: the power-4 one over 24 h^2), the terms of
    :func:`smoothed_pass` and :func:`smoothed_speed`.  The values a held
    :attr:`start_window` compares (CasADi rows or numpy, as there)."""
    return (window_sums(jerks, offsets, half, 5, fmax) / (120.0 * half * half),
            window_sums(jerks, offsets, half, 4, fmax) / (24.0 * half * half))


def smoothed_pass(node_p, node_a, after5, before5, half: Any):
    """Where the motion smoothed by the triangular kernel of half-width h
    passes a node at rest (v = 0 there), m: p + (h^2 / 12) a + (R5 - L5) /
    (120 h^2), R5 and L5 the :func:`window_sums` of power 5 after and before
    it (exact for a piecewise-constant jerk whose pieces lie within its
    segments; :mod:`planner.optimize.smoothing`)."""
    return node_p + (half * half / 12.0) * node_a + (after5 - before5) / (120.0 * half * half)


def smoothed_speed(after4, before4, half: Any):
    """The smoothed motion's velocity at the same instant, m/s: (R4 + L4) /
    (24 h^2)."""
    return (after4 + before4) / (24.0 * half * half)


def smoothed_targets(prog, targets: int, half: float, mirrored: bool = False,
                     reach: Optional[int] = None) -> None:
    """Hold, at each of the ``targets`` target nodes, the motion smoothed over
    a kernel of half-width ``half`` (s) on the target at rest, instead of
    p = target.

    The kernel moves a stop by (h^2 / 12) a and by the jerk's moments about
    it (:func:`smoothed_pass`), and leaves a speed where those moments are
    not balanced (:func:`smoothed_speed`): rows for both, on the jerks of
    the segments on either side (a mirrored plan's tail is its approach
    reversed, jerks negated).  The smoothed motion then passes each target
    exactly, at rest, with no stop correction (what :mod:`planner.online`
    plays).  The half-width is the variable :data:`KERNEL`, fixed by its
    bounds (:meth:`~planner.optimize.transcription.JerkProgram.fix_variable`),
    so a program built for one kernel serves every other.  The rows are
    added here, once; :func:`fix_stops` frees the
    targets' positions and sets the rows' bounds to the targets.  The
    first node gets the rows of its jerk's moments (:attr:`start_window`,
    free until :func:`fix_stops` is given values to hold).  With ``reach``,
    the rows read that many intervals on either side, and every leg next to
    a target lasts at least ``n / reach`` times h, so the window holds no
    other interval.
    """
    import casadi as ca
    n = prog.n
    r = n if reach is None else min(int(reach), n)
    h = prog.kernel if prog.kernel is not None else \
        prog.add_variable(KERNEL, 1, lb=float(half), ub=float(half), init=float(half))
    target = _target_rows(r, n, mirrored)
    moments = []
    for i in range(1, targets + 1):
        k = prog.node(i)
        before = prog.J[:, k - r:k]
        after = before if mirrored else prog.J[:, k:k + r]
        t_out = prog.T[i - 1] if mirrored else prog.T[i]
        moments.append(target(prog.X[0:3, k], prog.X[6:9, k], before, after,
                              prog.T[i - 1], t_out, h))
    rows = ca.vertcat(*moments)
    prog.target_rows = (prog.subject_to(rows, 0.0, 0.0, "targets of the smoothed motion"),
                        [prog.node(i) for i in range(1, targets + 1)])
    if r < n:                                    # the window ends inside the legs
        legs = sorted({i - 1 for i in range(1, targets + 1)}
                      | (set() if mirrored else set(range(1, targets + 1))))
        prog.subject_to(ca.vertcat(*[prog.T[s] * (r / n) - h for s in legs]), 0.0, np.inf,
                        "legs longer than the smoothing window")
    first = [prog.J[:, m] for m in range(n)]
    gaps = [m * prog.T[0] / n for m in range(n)]
    window = ca.vertcat(*pass_moments(first, gaps, h, ca.fmax))
    prog.start_window = prog.subject_to(window, -np.inf, np.inf,
                                        "the previous target's smoothed pass")


def _target_rows(r: int, n: int, mirrored: bool):
    """The rows of :func:`smoothed_targets` at one target as an SX function
    of (p, a at the target, the r jerks before it in time order and the r
    after, the two legs' durations, h), built once and called in the
    program (its derivatives are then SX too)."""
    import casadi as ca
    p, a, h = ca.SX.sym("p", 3), ca.SX.sym("a", 3), ca.SX.sym("h")
    jb, ja = ca.SX.sym("jb", 3, r), ca.SX.sym("ja", 3, r)
    tb, ta = ca.SX.sym("tb"), ca.SX.sym("ta")
    before = [jb[:, r - 1 - m] for m in range(r)]
    gaps_in = [m * tb / n for m in range(r)]
    if mirrored:
        after, gaps_out = [-j for j in before], gaps_in
    else:
        after = [ja[:, m] for m in range(r)]
        gaps_out = [m * ta / n for m in range(r)]
    r5, r4 = (window_sums(after, gaps_out, h, q, ca.fmax) for q in (5, 4))
    l5, l4 = (window_sums(before, gaps_in, h, q, ca.fmax) for q in (5, 4))
    rows = ca.vertcat(smoothed_pass(p, a, r5, l5, h), smoothed_speed(r4, l4, h))
    return ca.Function("smoothed_target", [p, a, jb, ja, tb, ta, h], [rows])


def balance_stop_jerks(prog, legs: int) -> None:
    """Make the motion time-symmetric to third order at each leg joint.

    The jerks of the two intervals that meet at a joint add up to zero,
    j_- + j_+ = 0: about the stop the motion is then p0 + a u^2 / 2 +
    j u^3 / 6 on both sides with one j, and the smoothing kernel, which is
    symmetric, passes it at rest (its residual speed (j_+ + j_-) h^2 / 24 is
    zero: :mod:`planner.optimize.smoothing`), so the stop correction only
    has the position offset a h^2 / 12 to put back.  A mirrored plan's
    turn is balanced by construction (its reverse negates the jerk).

    Parameters
    ----------
    prog : planner.optimize.transcription.JerkProgram
    legs : int
        The legs of the program; joints at nodes ``prog.node(1)`` ..
        ``prog.node(legs - 1)``.
    """
    if legs < 2:
        return
    import casadi as ca
    scale = 10.0 * prog.robot.gravity
    joints = [prog.node(i) for i in range(1, legs)]
    sums = ca.horzcat(*[prog.J[:, k - 1] + prog.J[:, k] for k in joints]) / scale
    prog.subject_to(sums, 0.0, 0.0, "balanced jerk at the stops")


def fix_stops(prog, stops, rest_end: bool = True, start_state=None, start_window=None):
    """Fix the stop positions (m, shape (legs + 1, 3)) and the velocities,
    the acceleration at the start, and at the last stop when
    ``rest_end`` (else free it there); ``start_state``, the start's
    (velocity, acceleration) (m/s, m/s^2), default rest; ``start_window``,
    the (6,) values the first node's :attr:`start_window` rows hold (m, then
    m/s; default free)."""
    for i, p in enumerate(stops):
        node = prog.node(i)
        prog.fix(node, "p", p)
        prog.fix(node, "v", 0.0)
    v0, a0 = (0.0, 0.0) if start_state is None else start_state
    prog.fix(0, "v", v0)
    prog.fix(0, "a", a0)
    prog.free_first_node(bool(np.any(v0) or np.any(a0)))
    handle, nodes = getattr(prog, "target_rows", (None, []))
    if handle is not None:                       # smoothed_targets: the smoothed pass at rest
        for k in nodes:
            prog.free(k, "p")
        goal = np.concatenate([np.r_[np.asarray(stops[i], dtype=float), np.zeros(3)]
                               for i in range(1, len(nodes) + 1)])
        prog.set_bounds(handle, goal, goal)
        if start_window is None:
            prog.set_bounds(prog.start_window, np.full(6, -np.inf), np.full(6, np.inf))
        else:
            held = np.asarray(start_window, dtype=float).reshape(6)
            prog.set_bounds(prog.start_window, held - WINDOW_TOLERANCE, held + WINDOW_TOLERANCE)
    if rest_end:
        prog.fix(prog.node(len(stops) - 1), "a", 0.0)
    else:
        prog.free(prog.node(len(stops) - 1), "a")


def cached_program(problem, tr: JerkTranscription, kind: str, total_time=None, stops=None):
    """A program for ``tr`` with the objective ``kind``, reused when one of
    the same structure was built before (for this robot and leg count, in
    this process): its bounds are retuned and the stops fixed anew, its
    IPOPT solvers kept.  The robot's tension limits are bounds of the rows
    (but in the max-margin objective), so a re-plan with tau_min raised
    (:class:`planner.backoff.Backoff`) keeps its programs too.

    Parameters
    ----------
    problem : PointToPointProblem
    tr : JerkTranscription
    kind : str
        ``"min-time"``, ``"min-jerk"`` or ``"max-margin"``.
    total_time : float, optional
        The fixed total time of the other objectives, s.
    stops : array_like, shape (legs + 1, 3), optional
        Default: the problem's ``plan_stops``, m.

    Returns
    -------
    planner.optimize.transcription.JerkProgram
    """
    tr = smoothed_reach(problem, tr)
    # tension limits: bounds alone, but for the max-margin objective's rows
    key = (fingerprint(problem.robot, tension=kind == "max-margin"), problem.legs,
           problem.mirrored, tr.structure(), kind, problem.jerk_weight, bool(problem.stop_kernel),
           window_reach(problem, tr.nodes_per_segment))
    stops = problem.plan_stops if stops is None else stops

    def build():
        prog = build_program(problem, tr, stops)
        set_objective(prog, kind, problem.jerk_weight, total_time)
        return prog

    def reuse(prog):
        prog.retune(tr, problem.robot)
        if problem.stop_kernel:
            prog.fix_variable(KERNEL, problem.stop_kernel)
        fix_stops(prog, stops, not problem.mirrored, problem.start_state, problem.start_window)
        if kind != "min-time":
            prog.set_bounds(prog.total_time_handle, total_time, total_time)

    return cached(key, build, reuse)


def set_objective(prog, kind: str, jerk_weight: float, total_time: Optional[float] = None):
    """Objective of ``kind`` on a program (fixed total time ``total_time``, s,
    for the min-jerk and max-margin objectives; ``jerk_weight``, s^6/m^2, of
    the jerk regularisation)."""
    if kind == "min-time":
        prog.minimize(prog.total_time() + jerk_weight * prog.jerk_energy())
        return
    prog.total_time_handle = prog.subject_to(prog.total_time(), total_time, total_time,
                                             "total time")
    if kind == "min-jerk":
        prog.minimize(prog.jerk_energy())
    else:
        margin = prog.add_variable("margin", 1, init=0.0)
        prog.subject_to(prog.tension_margins() - margin, 0.0, np.inf, "tension margin")
        prog.minimize(-margin + jerk_weight * prog.jerk_energy())


def screen_groups(robot, rate: float, trajectory) -> tuple:
    """The constraint groups of the first program: ``BASE_GROUPS`` and
    each other group that the guess brings near its limit.

    The winch jerk and the quadric Sigma enter within half of their
    limits.  The cable lengths enter when the guess comes within
    max(0.5 m, 20 % of the range) of rho_max, or when rho_min exceeds the
    singularity margin (rho_k >= h always, as the A* lie on Pi, so the
    plane rows imply rho >= rho_min otherwise).  The verifier adds any
    group that the motion then violates.

    Parameters
    ----------
    robot : Robot
    rate : float
        Verification rate, Hz (the guess is sampled at min(rate, 200 Hz)).
    trajectory : Trajectory
        The guess.

    Returns
    -------
    tuple of str
        Groups of ``GROUPS``, in its order.
    """
    s = trajectory.sample(min(rate, 200.0))
    rows = margins(robot, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False)
    groups = set(BASE_GROUPS)
    limits = {"winch_jerk": CONSTRAINTS["winch_jerk"].limit(robot),
              "constraint_singularity": 1.0}
    for name, top in limits.items():
        if name in rows and top and rows[name].min() < 0.5 * top:
            groups.add(name)
    lengths = limit(robot, "cable_length")
    if lengths is not None:
        lo, hi = lengths
        if lo > limit(robot, "singularity_plane") or \
                hi - robot.cable_lengths(s.p).max() < max(0.5, 0.2 * (hi - lo)):
            groups.add("cable_length")
    return tuple(g for g in GROUPS if g in groups)


def grid(tr: JerkTranscription) -> tuple:
    """The grid of a transcription: intervals per leg, check points per
    interval, the groups also checked half-way."""
    return tr.nodes_per_segment, tr.samples_per_interval, tuple(tr.fine_groups)
