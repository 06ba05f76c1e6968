"""CasADi transcriptions of the motion of P, shared by the planners.

A transcription is a strategy object (as rockit's ``MultipleShooting(N=...)``):
the planner chooses one and passes it in; :meth:`JerkTranscription.transcribe`
turns a robot and a number of segments into a :class:`JerkProgram`, a
nonlinear program that holds the dynamics and the path constraints of the
robot, and nothing else.  Boundary conditions (rest at the ends, zero
velocity at targets, periodicity) and the objective belong to the motion
planner that uses the program: a point-to-point motion fixes states with
:meth:`JerkProgram.fix`; a periodic optimiser would add
``prog.subject_to(prog.X[:, -1] - prog.X[:, 0])`` and leave the ends free.

The C2 jerk transcription
-------------------------
State x = (p, v, a) in R^9 (m, m/s, m/s^2), control the jerk j (m/s^3),
piecewise constant.  The motion is split into ``S`` segments (the legs of a
point-to-point motion), each of duration T_s (s, a decision variable) cut
into ``n`` equal intervals of h_s = T_s / n.  The triple integrator is
discretised exactly (multiple shooting on its closed-form flow):

    p+ = p + v h + a h^2 / 2 + j h^3 / 6
    v+ = v + a h + j h^2 / 2
    a+ = a + j h

Consecutive segments share their joint node, so p, v and a are continuous
everywhere (the motion is C2, the tensions continuous) and the jerk is
bounded and piecewise constant, as a winch that cannot step its torque needs.

Path constraints come from the same definitions as the verifier's
(:func:`planner.kinetostatics.symbolic`, :func:`planner.winch.symbolic_rates`)
and are imposed at ``samples_per_interval`` equally spaced points of every
interval (default 2: each node and each interval midpoint, where p, v, a are
the exact flow), and at the last node:

========================  ==================================================
``tension``               tau_min + b_tau <= tau_i <= tau_max - b_tau
``singularity_plane``     h >= singularity_margin + b_len (h: depth below Pi)
``cable_length``          rho_min + b_len <= rho_k <= rho_max - b_len
``constraint_singularity`` kappa^2 >= (constraint_margin + b_kappa)^2
``winch_speed``           |c rho_k'| <= (1 - b_w) max_speed
``winch_acceleration``    |c rho_k''| <= (1 - b_w) max_acceleration
``winch_jerk``            |c rho_k'''| <= (1 - b_w) max_jerk, also at the
                          end of each interval (the next node's state, equal
                          to the flow at a solution, with that interval's jerk)
========================  ==================================================

with c = gear_ratio / r_eff (:func:`planner.winch.motor_scale`).  The winch
rows are divided by their limits (IPOPT sees |c rho_k'| / max_speed <= 1 - b_w):
in rad/s at the motor their gradients are 10-100 times those of the tension
rows, which costs IPOPT a third more iterations (37 against 24 on a swing to
0.7 m, 12 intervals per leg); :meth:`JerkProgram.violations` reports them in
their units again.  For a
special layout (Sec. 4) the two cables of a pair carry sigma tau_tot and
(1 - sigma) tau_tot with a constant sigma, so one row per pair (the smaller
of the two tensions, with the upper bound scaled by their ratio) states both
cables' limits exactly; two identical rows would make the constraint
Jacobian rank-deficient.  With an uncertainty set on the robot the rows are
the least tensions over it (>= tau_min + b_tau) and the greatest (<= tau_max
- b_tau), six each (:func:`planner.kinetostatics.symbolic`).

Back-offs.  The verifier samples the motion at the output rate, between the
check points too.  Every quantity above is smooth on an interval (p is a
cubic, a is linear in t), so between two check points dt = h / m apart it
can undershoot the straight line between them by at most
dt^2 / 8 max |d^2 q / dt^2|.  The back-offs b (``tension_backoff`` in N,
``length_backoff`` in m, ``kappa_backoff``, ``winch_backoff`` as a fraction
of each limit) cover that gap: the default 0.05 N covers |d^2 tau / dt^2| up
to 4000 N/s^2 at dt = 0.01 s.  The planners verify every result at the
output rate and tighten the back-off when the check fails.  Cable
interference (a non-smooth segment distance) is left to the verifier; for
layouts with the A_i on one plane and the B_i on a parallel one (Sec. 6, the
Sec. 7 robot) it can only happen on Pi, which the ``singularity_plane`` rows
keep away.

Variables are scaled (p by 1 m, v by 1 m/s, a by g, j by 10 g/s, T by 1 s)
so that IPOPT sees numbers of order one.  The dynamics and path rows of
one interval are one SX function of its 22 scaled variables (the two nodes,
the jerk, the segment duration), applied at every interval; its Jacobian and
weighted Hessian are derived once and scattered into the program's sparse
matrices (:mod:`planner.stagewise`).  Building a program takes 0.05-0.1 s
and an IPOPT iteration costs 7.5-8 ms for 100 intervals on a 2-core
x86_64: 1.7 ms evaluating the derivatives (SX code), the rest in IPOPT and
its sparse linear solver (MUMPS).

Cost.  Per check point the rows cost, in Hessian operations: tensions ~600
(special layout, 3 rows), plane 0, cable lengths ~140, Sigma ~400, winch
speed ~420, acceleration ~1160, jerk ~2000; rows at the interval midpoints
(``samples_per_interval=2``) also depend on h through the flow and cost
about three times more.  Planners therefore check at the nodes with a
back-off and leave out the groups that cannot bind, and let the verifier
tell them when to add a group, raise a back-off or refine the grid.
"""


from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Optional

import numpy as np

from .constraints import CONSTRAINTS, WINCH_ROWS
from .kinetostatics import symbolic
from .robot import PAIR_NAMES
from .stagewise import Stage, Stagewise
from .trajectory import Trajectory
from .winch import motor_scale, symbolic_rates

#: The path-constraint groups, in row order (see the module docstring).
GROUPS = ("tension", "singularity_plane", "cable_length", "constraint_singularity",
          "winch_speed", "winch_acceleration", "winch_jerk")
#: The groups the planners always impose: cheap rows that bind on swinging
#: motions.  The others enter when a guess comes near them or the verifier
#: finds them violated; leaving out the cable-length, constraint-singularity
#: and winch-jerk rows halves the solve time of a periodic circle and cuts a
#: figure-eight's by five (benchmarks/periodic.py).
BASE_GROUPS = ("tension", "singularity_plane", "winch_speed", "winch_acceleration")

#: Default IPOPT options of :meth:`JerkProgram.solve` (overridable per call).
IPOPT_OPTIONS = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.max_iter": 800,
    "ipopt.tol": 1e-8,
    "ipopt.constr_viol_tol": 1e-8,
    "ipopt.acceptable_constr_viol_tol": 1e-4,     # a winch row: 1e-4 of its limit
    "ipopt.mu_strategy": "adaptive",
    # MUMPS on IPOPT's KKT matrices of these programs (rows and variables
    # scaled to order one): without MC64 permutation and scaling, in AMD
    # order, a factorisation costs 10-20 % less (IPOPT's own default with
    # MA27 scales nothing either).
    "ipopt.mumps_permuting_scaling": 0,
    "ipopt.mumps_scaling": 0,
    "ipopt.mumps_pivot_order": 0,
    # No residual check (and refinement) of each KKT solve: 10-15 % less
    # per iteration, the same iterations on every point-to-point benchmark
    # case; the verifier checks every result independently anyway.
    "ipopt.fast_step_computation": "yes",
}

#: IPOPT options for a re-solve that starts from a previous solution (its
#: multipliers too when the constraints are the same).
WARM_OPTIONS = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.mu_init": 1e-4,
    "ipopt.warm_start_bound_push": 1e-8,
    "ipopt.warm_start_mult_bound_push": 1e-8,
    "ipopt.bound_push": 1e-8,
    "ipopt.bound_frac": 1e-8,
}


@dataclass(frozen=True)
class JerkTranscription:
    """The C2 transcription: exact triple integrator, piecewise-constant jerk.

    Parameters
    ----------
    nodes_per_segment : int
        Intervals n per segment (a segment's grid has n + 1 nodes).
    samples_per_interval : int
        Path-constraint points per interval, at t_k + i h / m for
        i = 0 .. m - 1 (and the last node): 1 = nodes, 2 = nodes and midpoints.
    tension_backoff : float
        b_tau, N, taken off both tension limits.
    length_backoff : float
        b_len, m, on the depth below Pi and the cable-length limits.
    kappa_backoff : float
        b_kappa, added to the constraint-singularity margin.
    winch_backoff : float
        b_w, fraction of each winch limit held in reserve.
    constraints : tuple of str
        The groups of :data:`GROUPS` to impose (a planner may screen out
        groups that cannot bind and verify the result).
    jerk_limit : float or None
        Optional bound on each Cartesian jerk component, m/s^3.
    duration_bounds : (float, float)
        Bounds on each segment duration T_s, s.

    The back-offs, ``jerk_limit`` and ``duration_bounds`` only set bounds:
    two transcriptions with the same :meth:`structure` give the same
    program, and :meth:`JerkProgram.retune` moves a built one to the other's
    bounds without rebuilding its solver.
    """

    nodes_per_segment: int = 25
    samples_per_interval: int = 2
    tension_backoff: float = 0.05
    length_backoff: float = 1e-3
    kappa_backoff: float = 1e-3
    winch_backoff: float = 0.01
    constraints: tuple = GROUPS
    jerk_limit: Optional[float] = None
    duration_bounds: tuple = (0.05, 60.0)

    def with_options(self, **changes) -> "JerkTranscription":
        """A copy with some options changed (e.g. a larger back-off)."""
        return replace(self, **changes)

    def structure(self) -> tuple:
        """The options that shape the program (the others are bounds only)."""
        return (self.nodes_per_segment, self.samples_per_interval, tuple(self.constraints))

    def transcribe(self, robot, segments: int) -> "JerkProgram":
        """Build the program of ``segments`` segments for ``robot``.

        Parameters
        ----------
        robot : Robot
        segments : int
            Number S of segments of free duration.

        Returns
        -------
        JerkProgram
            Dynamics and path constraints; no boundary condition and a zero
            objective.
        """
        return JerkProgram(self, robot, int(segments))


# ------------------------------------------------------------------ helpers
def flow(x, j, tau):
    """State after a time tau under constant jerk (exact).

    Parameters
    ----------
    x : (9, ...) p, v, a stacked (numpy or CasADi)
    j : (3, ...) jerk, m/s^3
    tau : scalar or (1, ...), s

    Returns
    -------
    p, v, a : (3, ...) each
    """
    p, v, a = x[0:3], x[3:6], x[6:9]
    return (p + v * tau + a * (tau ** 2 / 2) + j * (tau ** 3 / 6),
            v + a * tau + j * (tau ** 2 / 2),
            a + j * tau)


def node_times(durations, nodes_per_segment: int) -> np.ndarray:
    """Node times, s, shape (S n + 1,), of segments of the given durations
    (s, shape (S,)) cut into ``nodes_per_segment`` equal intervals each."""
    durations = np.asarray(durations, dtype=float).reshape(-1)
    steps = np.repeat(durations / nodes_per_segment, nodes_per_segment)
    return np.concatenate([[0.0], np.cumsum(steps)])


class PathRows:
    """The path constraints of one point: SX functions, bounds and labels.

    The rows (their expressions) depend on the robot and on the groups
    selected; their bounds also on the back-offs, and are recomputed by
    :meth:`bounds` for any transcription of the same structure.

    Attributes
    ----------
    point : casadi.Function
        ``(p, v, a, j) -> rows`` (R, 1), every group selected.
    lower, upper : ndarray, shape (R,)
        Bounds for the transcription the rows were built with.
    labels : list of (group, where)
        e.g. ``("tension", "cable 3")``.
    jerk : casadi.Function or None
        The ``winch_jerk`` rows alone (checked at interval ends too).
    jerk_lower, jerk_upper : ndarray, shape (3,) or None
    scale, jerk_scale : ndarray, shape (R,) and (3,) or None
        What each row was divided by: a winch row reads as a fraction of its
        limit (its gradients would otherwise be 10-100 times those of the
        tension rows, and IPOPT's gradient scaling only scales rows down),
        the other rows are in their units (scale 1).  ``lower``, ``upper``
        and the values of ``point`` and ``jerk`` are scaled alike.
    tension_rows : list of (row, low_weight, high_weight)
        For each tension row q the cable tensions it stands for are
        q * low_weight (the smaller) and q * high_weight (the larger); None
        where the row bounds one side only (with an uncertainty set on the
        robot: rows of the least tensions over the set, held above tau_min,
        and rows of the greatest, held below tau_max).
    """

    def __init__(self, robot, tr: JerkTranscription):
        import casadi as ca
        self.robot = robot
        unknown = set(tr.constraints) - set(GROUPS)
        if unknown:
            raise ValueError(f"unknown constraint groups {sorted(unknown)}; known: {GROUPS}")
        want = set(tr.constraints)
        p, v, a, j = (ca.SX.sym(s, 3) for s in "pvaj")
        kin = symbolic(robot, p, a)
        rows, labels, scale = [], [], []
        self._rules = []          # per row: (constraint name, data), bounds() makes bounds
        self.tension_rows = []

        def add(expr, rule, names, divisor=1.0):
            rows.append(expr / divisor)
            self._rules.extend([rule] * expr.shape[0])
            labels.extend(names)
            scale.extend([divisor] * expr.shape[0])

        if "tension" in want:
            unc = robot.uncertainty
            if unc is not None and (unc.mass or unc.com_offset):
                # the least and greatest tensions over the uncertainty set
                for i in range(6):
                    self.tension_rows.append((len(self._rules) + i, 1.0, None))
                add(kin["tension_low"], ("tension", "low"),
                    [("tension", f"cable {i + 1}") for i in range(6)])
                for i in range(6):
                    self.tension_rows.append((len(self._rules) + i, None, 1.0))
                add(kin["tension_high"], ("tension", "high"),
                    [("tension", f"cable {i + 1}") for i in range(6)])
            elif robot.special and not np.any(robot.com_offset):
                # cables 2k, 2k+1 carry sigma tau_tot and (1 - sigma) tau_tot (Eq. 18)
                sig = np.asarray(robot.sigma, dtype=float)
                small, large = np.minimum(sig, 1 - sig), np.maximum(sig, 1 - sig)
                for k in range(3):
                    self.tension_rows.append((len(self._rules), 1.0, large[k] / small[k]))
                    where = (f"cables {2 * k + 1}, {2 * k + 2}" if np.isclose(sig[k], 0.5)
                             else f"cable {2 * k + 1 + int(sig[k] > 0.5)}")
                    add(small[k] * kin["tau_tot"][k], ("tension", small[k] / large[k]),
                        [("tension", where)])
            else:
                for i in range(6):
                    self.tension_rows.append((len(self._rules) + i, 1.0, 1.0))
                add(kin["tensions"], ("tension", 1.0),
                    [("tension", f"cable {i + 1}") for i in range(6)])
        if "singularity_plane" in want:
            add(kin["h"], ("singularity_plane", None), [("singularity_plane", "plane Pi")])
        if "cable_length" in want and CONSTRAINTS["cable_length"].limit(robot) is not None:
            add(kin["rho"], ("cable_length", None),
                [("cable_length", f"pair {k}") for k in PAIR_NAMES])
        if "constraint_singularity" in want:
            add(kin["kappa_sq"], ("constraint_singularity", None), [("constraint_singularity", "quadric Sigma")])
        self.jerk, self.jerk_labels, self.jerk_scale = None, [], None
        winch = robot.winch
        if winch is not None:
            c = motor_scale(winch)
            rates = symbolic_rates(robot, p, v, a, j)
            for row in WINCH_ROWS:
                name, top = row.name, row.limit(robot)
                if top is None or name not in want:
                    continue
                names = [(name, f"winch {k}") for k in PAIR_NAMES]
                motor = c * rates["rho_" + "d" * row.order]
                add(motor, (name, None), names, divisor=top)
                if row.order == 3:
                    self.jerk = ca.Function("path_jerk", [p, v, a, j], [motor / top])
                    self.jerk_labels, self.jerk_scale = names, np.full(3, float(top))
        if not rows:
            rows.append(ca.SX.zeros(0, 1))
        self.point = ca.Function("path_point", [p, v, a, j], [ca.vertcat(*rows)])
        self.labels = labels
        self.size = len(labels)
        self.scale = np.array(scale, dtype=float)
        self.lower, self.upper, self.jerk_lower, self.jerk_upper = self.bounds(tr)

    def bounds(self, tr: JerkTranscription):
        """(lower, upper, jerk_lower, jerk_upper) of the rows under the back-offs of ``tr``."""
        robot = self.robot
        lo, hi = np.empty(self.size), np.empty(self.size)
        for i, (kind, data) in enumerate(self._rules):
            row = CONSTRAINTS[kind]
            b = getattr(tr, row.backoff)
            if kind == "tension":
                t_lo, t_hi = row.limit(robot)
                lo[i] = -np.inf if data == "high" else t_lo + b
                hi[i] = np.inf if data == "low" else (t_hi - b) * (1.0 if data == "high" else data)
            elif kind == "singularity_plane":
                lo[i], hi[i] = row.limit(robot) + b, np.inf
            elif kind == "cable_length":
                r_lo, r_hi = row.limit(robot)
                lo[i] = r_lo + b
                hi[i] = r_hi - b
            elif kind == "constraint_singularity":
                lo[i], hi[i] = (row.limit(robot) + b) ** 2, np.inf
            else:                                        # a winch row, over its limit
                hi[i] = 1.0 - b
                lo[i] = -hi[i]
        if self.jerk is None:
            return lo, hi, None, None
        keep = 1.0 - getattr(tr, CONSTRAINTS["winch_jerk"].backoff)
        return lo, hi, np.full(3, -keep), np.full(3, keep)


@dataclass
class Solution:
    """One IPOPT solve of a :class:`JerkProgram`.

    Attributes
    ----------
    success : bool
        IPOPT converged (``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``).
    status : str
        IPOPT's return status.
    x : ndarray, shape (K + 1, 9)
        Node states (p, v, a): m, m/s, m/s^2.
    jerk : ndarray, shape (K, 3)
        Jerk of each interval, m/s^3.
    durations : ndarray, shape (S,)
        Segment durations, s.
    extras : dict of str -> ndarray
        Values of the variables a planner added (:meth:`JerkProgram.add_variable`).
    objective : float
    iterations : int
        IPOPT iterations.
    solve_time : float
        Wall time of the IPOPT call, s.
    max_violation : float
        Violation of the most violated constraint at the returned point, as
        IPOPT sees the rows (a winch row as a fraction of its limit), given
        in the constraint's unit (dynamics defects in scaled units).
    worst : str
        That constraint, where and when (empty if none is violated).
    z, lam_x, lam_g : ndarray
        Scaled primal vector and multipliers (for warm starts).
    """

    success: bool
    status: str
    x: np.ndarray
    jerk: np.ndarray
    durations: np.ndarray
    extras: dict
    objective: float
    iterations: int
    solve_time: float
    max_violation: float
    worst: str
    z: np.ndarray = field(repr=False, default=None)
    lam_x: np.ndarray = field(repr=False, default=None)
    lam_g: np.ndarray = field(repr=False, default=None)


@dataclass
class Multipliers:
    """Multipliers to warm-start a solve (:meth:`JerkProgram.resample`).

    Attributes
    ----------
    lam_g : ndarray, shape (rows,)
        Of the constraint rows.
    lam_x : ndarray, shape (variables,)
        Of the (scaled) variable bounds.
    """

    lam_g: np.ndarray
    lam_x: np.ndarray


class JerkProgram:
    """The nonlinear program of a :class:`JerkTranscription` (see the module docstring).

    Attributes
    ----------
    robot : Robot
    transcription : JerkTranscription
    segments : int
        S.
    n : int
        Intervals per segment.
    intervals : int
        K = S n.
    X : casadi.MX, shape (9, K + 1)
        Node states (p, v, a), in m, m/s, m/s^2.
    J : casadi.MX, shape (3, K)
        Interval jerks, m/s^3.
    T : casadi.MX, shape (S, 1)
        Segment durations, s.
    path : PathRows
        The per-point constraint rows.
    """

    def __init__(self, transcription: JerkTranscription, robot, segments: int):
        import casadi as ca
        if segments < 1:
            raise ValueError("a program needs at least one segment")
        tr = transcription
        self.robot, self.transcription, self.segments = robot, tr, segments
        self.n = n = int(tr.nodes_per_segment)
        self.intervals = K = segments * n
        self.m = m = int(tr.samples_per_interval)
        if n < 1 or m < 1:
            raise ValueError("nodes_per_segment and samples_per_interval must be >= 1")
        self._vars = []            # name, symbol (scaled), shape, scale
        self._lbz, self._ubz, self._z0 = [], [], []
        self._g, self._lbg, self._ubg, self._gblocks = [], [], [], []
        self._objective = ca.MX(0)
        self._nlp, self._gfun, self._solvers = None, None, {}

        g = robot.gravity
        self._xscale = np.concatenate([np.ones(6), np.full(3, g)])
        self.X = self._variable("X", (9, K + 1), self._xscale[:, None])
        jl = np.inf if tr.jerk_limit is None else float(tr.jerk_limit)
        self.J = self._variable("J", (3, K), 10.0 * g, -jl, jl)
        self.T = self._variable("T", (segments, 1), 1.0, *tr.duration_bounds, init=1.0)
        self._extras = []

        # One interval as an SX function of its scaled variables, applied at
        # every interval; the last node's rows as another (planner.stagewise).
        self.path = path = PathRows(robot, tr)
        zx, zx1, zj, zt = ca.SX.sym("x", 9), ca.SX.sym("x1", 9), ca.SX.sym("j", 3), ca.SX.sym("T")
        xs, js = ca.DM(self._xscale), 10.0 * g
        xk, xk1, jk, hk = zx * xs, zx1 * xs, zj * js, zt / n
        p1, v1, a1 = flow(xk, jk, hk)
        defect = (ca.vertcat(p1, v1, a1) - xk1) / xs
        rows = []
        for q in range(m):
            pq, vq, aq = flow(xk, jk, hk * (q / m)) if q else (xk[0:3], xk[3:6], xk[6:9])
            rows.append(path.point(pq, vq, aq, jk))
        if path.jerk is not None:
            rows.append(path.jerk(xk1[0:3], xk1[3:6], xk1[6:9], jk))   # = the flow at a solution
        interval = ca.Function("interval", [ca.vertcat(zx, zx1, zj, zt)],
                               [ca.vertcat(defect, *rows)])
        last = ca.Function("last", [ca.vertcat(zx, zj)],
                           [path.point(xk[0:3], xk[3:6], xk[6:9], jk)])
        per = path.size * m + (3 if path.jerk is not None else 0)
        k = np.arange(K)
        i9, i3 = np.arange(9)[:, None], np.arange(3)[:, None]
        at = dict(zip(("X", "J", "T"), np.cumsum([0] + [v[2][0] * v[2][1] for v in self._vars])))
        x_at, j_at = at["X"] + 9 * k + i9, at["J"] + 3 * k + i3         # (9, K), (3, K)
        t_at = at["T"] + k // n
        path_rows = 9 * K + per * k + np.arange(per)[:, None]           # (per, K)
        last_rows = 9 * K + per * K + np.arange(path.size)
        self._stages = [
            Stage(interval, np.vstack([x_at, x_at + 9, j_at, t_at[None, :]]),
                  np.vstack([x_at, path_rows])),
            Stage(last, np.concatenate([at["X"] + 9 * K + i9[:, 0], j_at[:, -1]])[:, None],
                  last_rows[:, None])]
        # Placeholders of the path rows for the planner's expressions
        # (tension_margins), replaced by the rows themselves in _ensure_nlp.
        self._path_values = ca.MX.sym("path_values", per, K)
        self._last_values = ca.MX.sym("last_values", path.size, 1)
        self._placeholders = [(self._path_values, path_rows), (self._last_values, last_rows)]
        self._add_g(None, 0.0, 0.0, ("dynamics", 9), size=9 * K)
        self._path_block = self._add_g(None, 0.0, 0.0, ("path", per), size=per * K)
        self._last_block = self._add_g(None, 0.0, 0.0, ("last", path.size), size=path.size)
        self._set_path_bounds(tr)

    def _path_block_values(self, point, jerk):
        """A value per row of the path block, shape (per K,): ``point`` (R,)
        at each of the m check points of every interval, then ``jerk`` (3,)
        when the winch-jerk rows are there."""
        per = [np.tile(point, self.m)] + ([jerk] if self.path.jerk is not None else [])
        return np.tile(np.concatenate(per), self.intervals)

    def _set_path_bounds(self, tr):
        lower, upper, jlo, jhi = self.path.bounds(tr)
        self.set_bounds(self._path_block, self._path_block_values(lower, jlo),
                        self._path_block_values(upper, jhi))
        self.set_bounds(self._last_block, lower, upper)

    def retune(self, transcription: JerkTranscription):
        """Move to the bounds of another transcription of the same structure
        (back-offs, jerk limit, duration bounds); the solver is kept.

        Raises
        ------
        ValueError
            When ``transcription.structure()`` differs from the program's.
        """
        if transcription.structure() != self.transcription.structure():
            raise ValueError("retune needs a transcription of the same structure "
                             f"({transcription.structure()} != {self.transcription.structure()})")
        jl = np.inf if transcription.jerk_limit is None else float(transcription.jerk_limit)
        scale = self._vars[1][3].ravel("F")
        self._lbz[1][:], self._ubz[1][:] = -jl / scale, jl / scale
        self._lbz[2][:], self._ubz[2][:] = transcription.duration_bounds
        self._set_path_bounds(transcription)
        self.transcription = transcription

    # ------------------------------------------------------------ building
    def _variable(self, name, shape, scale, lb=-np.inf, ub=np.inf, init=0.0):
        import casadi as ca
        z = ca.MX.sym(name, shape[0] * shape[1])
        scale = np.broadcast_to(np.asarray(scale, dtype=float), shape).astype(float)

        def flat(value):
            return (np.broadcast_to(np.asarray(value, dtype=float), shape) / scale).ravel("F")

        self._vars.append((name, z, shape, scale))
        self._lbz.append(flat(lb)), self._ubz.append(flat(ub)), self._z0.append(flat(init))
        self._nlp = None                                 # the program changed
        return ca.reshape(z, shape[0], shape[1]) * ca.DM(scale)

    def _add_g(self, expr, lb, ub, block, size=None) -> int:
        """Add a block of rows: an MX expression, or (``expr`` None) ``size``
        stage rows (see :mod:`planner.stagewise`); returns its handle."""
        import casadi as ca
        if expr is not None:
            expr = ca.vec(expr)
            size = expr.shape[0]
        self._gblocks.append((self.constraint_count(), size, block))
        self._g.append((expr, size))
        self._lbg.append(np.broadcast_to(np.asarray(lb, dtype=float), (size,)).astype(float))
        self._ubg.append(np.broadcast_to(np.asarray(ub, dtype=float), (size,)).astype(float))
        self._nlp = None                                 # the program changed
        return len(self._g) - 1

    def set_bounds(self, handle: int, lb, ub):
        """New bounds for the constraints added under ``handle`` (returned by
        :meth:`subject_to`); the solver is kept."""
        size = self._lbg[handle].size
        self._lbg[handle] = np.broadcast_to(np.asarray(lb, dtype=float), (size,)).astype(float)
        self._ubg[handle] = np.broadcast_to(np.asarray(ub, dtype=float), (size,)).astype(float)

    def add_variable(self, name: str, size: int = 1, lb=-np.inf, ub=np.inf, init=0.0,
                     scale=1.0):
        """Add a planner's decision variable (e.g. a margin, N); returns its MX (size, 1)."""
        var = self._variable(name, (int(size), 1), scale, lb, ub, init)
        self._extras.append(name)
        return var

    def subject_to(self, expr, lb=0.0, ub=0.0, label: str = "constraint") -> int:
        """Add lb <= expr <= ub elementwise (e.g. periodicity, a margin).

        Returns a handle for :meth:`set_bounds` (new bounds, same solver).
        """
        return self._add_g(expr, lb, ub, ("user", label))

    def minimize(self, expr):
        """Set the objective: a scalar MX of X, J, T and the added variables."""
        self._objective = expr
        self._nlp = None                                 # the program changed

    # ------------------------------------------------ boundary conditions
    def node(self, segment: int, i: int = 0) -> int:
        """Index of node i of a segment; ``node(s + 1)`` is the end of segment s."""
        return int(segment) * self.n + int(i)

    def _state_index(self, node, which):
        rows = {"p": np.arange(0, 3), "v": np.arange(3, 6), "a": np.arange(6, 9)}[which]
        return node * 9 + rows, rows

    def fix(self, node: int, which: str, value):
        """Fix p, v or a (``which``) at a node to ``value`` (m, m/s, m/s^2).

        Done through the variable bounds, which are inputs of the solver:
        fixing other values between solves (another target, a continuation)
        does not rebuild it.
        """
        idx, rows = self._state_index(node, which)
        z = np.broadcast_to(np.asarray(value, dtype=float), (3,)) / self._xscale[rows]
        self._lbz[0][idx] = z
        self._ubz[0][idx] = z

    def free(self, node: int, which: str):
        """Undo :meth:`fix`."""
        idx, _ = self._state_index(node, which)
        self._lbz[0][idx] = -np.inf
        self._ubz[0][idx] = np.inf

    def variable_bounds(self) -> dict:
        """Current bounds of every variable, unscaled: name -> (lower, upper),
        each of the variable's shape (fixed states have lower == upper)."""
        out = {}
        for (name, _, shape, scale), lo, hi in zip(self._vars, self._lbz, self._ubz):
            out[name] = (lo.reshape(shape, order="F") * scale, hi.reshape(shape, order="F") * scale)
        return out

    def bound_durations(self, lower, upper):
        """Bounds on the segment durations, s (scalars or shape (S,); equal
        bounds fix them)."""
        self._lbz[2][:] = np.broadcast_to(lower, (self.segments,))
        self._ubz[2][:] = np.broadcast_to(upper, (self.segments,))

    # ------------------------------------------------ objective helpers
    def total_time(self):
        """Sum of the segment durations, s (MX)."""
        import casadi as ca
        return ca.sum1(self.T)

    def jerk_energy(self):
        """Integral of |j|^2 over the motion, m^2/s^5 (exact: j is piecewise constant)."""
        import casadi as ca
        hrow = ca.kron(self.T.T, ca.DM.ones(1, self.n)) / self.n
        return ca.sum2(hrow * ca.sum1(self.J ** 2))

    def tension_margins(self):
        """The tension margins at every check point, N (MX column).

        tau_i - tau_min and tau_max - tau_i of every cable at every check
        point (the winch-jerk end points excepted); a common lower bound on
        them is the max-margin objective.
        """
        import casadi as ca
        path = self.path
        t_lo, t_hi = CONSTRAINTS["tension"].limit(self.robot)
        if not path.tension_rows:
            raise ValueError("the program has no tension rows")
        out = []
        for values in [self._path_values[q * path.size:(q + 1) * path.size, :]
                       for q in range(self.m)] + [self._last_values]:
            for row, low, high in path.tension_rows:
                if low is not None:
                    out.append(ca.vec(values[row, :] * low - t_lo))
                if high is not None:
                    out.append(ca.vec(t_hi - values[row, :] * high))
        return ca.vertcat(*out)

    # ------------------------------------------------------------ solving
    def _build(self, options=None):
        """The IPOPT solver for these options: built on first use, kept (one
        per set of options) until the program changes."""
        import casadi as ca
        merged = dict(IPOPT_OPTIONS)
        merged.update(options or {})
        key = tuple(sorted((k, repr(v)) for k, v in merged.items()))
        self._ensure_nlp()
        if key not in self._solvers:
            self._solvers[key] = ca.nlpsol("jerk_program", "ipopt", self._nlp,
                                           dict(merged, **self._derivatives))
        return self._solvers[key]

    def _ensure_nlp(self):
        """The NLP, its derivative functions and the constraint function, after any change."""
        import casadi as ca
        if self._nlp is None:
            self._solvers = {}
            z = ca.vertcat(*[v[1] for v in self._vars])
            user = [e for e, _ in self._g if e is not None]
            core = Stagewise(z, self._stages)
            self._nlp, self._derivatives = core.nlp(
                self._objective, ca.vertcat(*user) if user else ca.MX(0, 1), self._placeholders)
            self._gfun = ca.Function("g", [z], [self._nlp["g"]])

    def initial(self, x=None, jerk=None, durations=None, **extras) -> np.ndarray:
        """A scaled initial vector.

        Parameters
        ----------
        x : array_like, shape (K + 1, 9), optional
            Node states.
        jerk : array_like, shape (K, 3), optional
        durations : array_like, shape (S,), optional
        **extras
            Values of added variables, by name.
        """
        values = {"X": None if x is None else np.asarray(x, float).T,
                  "J": None if jerk is None else np.asarray(jerk, float).T,
                  "T": None if durations is None else np.asarray(durations, float).reshape(-1, 1)}
        values.update({k: np.asarray(v, float).reshape(-1, 1) for k, v in extras.items()})
        out = []
        for (name, _, shape, scale), z0 in zip(self._vars, self._z0):
            value = values.get(name)
            out.append(z0 if value is None
                       else (np.broadcast_to(value, shape) / scale).ravel("F"))
        return np.concatenate(out)

    def guess_from(self, trajectory, durations, **extras) -> np.ndarray:
        """A scaled initial vector sampled from a trajectory.

        Parameters
        ----------
        trajectory : Trajectory
            Evaluated at the node times; the jerks are the differences of its
            accelerations, so the guess's a and j agree.
        durations : array_like, shape (S,)
            Segment durations, s (summing to the trajectory's duration).
        **extras
            Values of added variables, by name.
        """
        t = node_times(durations, self.n)
        s = trajectory.evaluate(t)
        jerk = np.diff(s.a, axis=0) / np.diff(t)[:, None]
        return self.initial(np.hstack([s.p, s.v, s.a]), jerk, durations, **extras)

    def resample(self, program: "JerkProgram", solution: Solution):
        """A solution of ``program`` (the same segments, another grid) as a warm
        start of this program: (scaled z0, :class:`Multipliers` or None).

        The primal point samples the solution's motion (:meth:`guess_from`).
        The multipliers, when the two programs have the same path rows, are
        interpolated in time: those of the dynamics are discrete costates,
        about the same on any grid; those of the path rows and of the jerk
        bounds weigh an interval of length h, so they are scaled by
        h_this / h_that.  The durations and added variables keep theirs; the
        planner's constraint blocks of the same label and size keep theirs,
        the others start at zero.
        """
        if program.segments != self.segments:
            raise ValueError(f"resample needs a program of {self.segments} segments, "
                             f"not {program.segments}")
        z0 = self.guess_from(program.trajectory(solution), solution.durations, **solution.extras)
        if (program.m, program.path.labels) != (self.m, self.path.labels):
            return z0, None
        t_from = node_times(solution.durations, program.n)
        t_to = node_times(solution.durations, self.n)
        ratio = program.n / self.n

        def interp(values, width, at):
            """Values (width per interval of ``program``) at the interval starts ``at``."""
            v = np.asarray(values, dtype=float).reshape(-1, width)
            return np.stack([np.interp(at, t_from[:-1], v[:, i]) for i in range(width)],
                            axis=1).ravel()

        def key(block):
            """Blocks of the transcription by kind, a planner's by kind and label."""
            return block if block[0] == "user" else block[0]

        starts = t_to[:-1]
        theirs = {key(block): solution.lam_g[off:off + size]
                  for off, size, block in program._gblocks}
        lam_g = []
        for _, size, block in self._gblocks:
            value = theirs.get(key(block), np.zeros(0))
            if block[0] == "dynamics":
                lam_g.append(interp(value, 9, starts))
            elif block[0] == "path":
                lam_g.append(interp(value, block[1], starts) * ratio)
            elif value.size == size:                     # the last node, a planner's block
                lam_g.append(value * (ratio if block[0] == "last" else 1.0))
            else:
                lam_g.append(np.zeros(size))
        theirs_x, lam_x = program._split(solution.lam_x), []
        for name, _, shape, _ in self._vars:             # multipliers of the scaled bounds
            if name == "J":                              # column-major (3, K): by interval
                lam_x.append(interp(theirs_x["J"], 3, starts) * ratio)
            elif name != "X" and theirs_x.get(name, np.zeros(0)).size == shape[0] * shape[1]:
                lam_x.append(theirs_x[name])
            else:
                lam_x.append(np.zeros(shape[0] * shape[1]))
        return z0, Multipliers(np.concatenate(lam_g), np.concatenate(lam_x))

    def _split(self, vector) -> dict:
        """A vector over the decision variables split by variable, each part flat
        as stored (scaled, column-major)."""
        out, off = {}, 0
        for name, _, shape, _ in self._vars:
            size = shape[0] * shape[1]
            out[name] = np.asarray(vector[off:off + size], dtype=float)
            off += size
        return out

    def solve(self, z0: np.ndarray, warm=None,
              options: Optional[dict] = None) -> Solution:
        """Run IPOPT from a scaled initial vector (:meth:`initial`, :meth:`guess_from`).

        Parameters
        ----------
        z0 : ndarray
        warm : Solution or Multipliers, optional
            Multipliers that start this solve, e.g. a previous solution's
            (use with ``{"ipopt.warm_start_init_point": "yes"}``).
        options : dict, optional
            IPOPT options replacing :data:`IPOPT_OPTIONS` (each set of options
            has its own solver, built once and kept until the program changes).

        Returns
        -------
        Solution
        """
        solver = self._build(options)
        args = dict(x0=z0, lbx=np.concatenate(self._lbz), ubx=np.concatenate(self._ubz),
                    lbg=np.concatenate(self._lbg), ubg=np.concatenate(self._ubg))
        if warm is not None and warm.lam_g is not None and len(warm.lam_g) == len(args["lbg"]):
            args.update(lam_g0=warm.lam_g, lam_x0=warm.lam_x)
        start = time.perf_counter()
        res = solver(**args)
        elapsed = time.perf_counter() - start
        stats = solver.stats()
        z = np.array(res["x"]).ravel()
        vals = self.unpack(z)
        seen = self._excess(np.array(res["g"]).ravel())  # the rows as IPOPT sees them
        worst = int(np.argmax(seen)) if seen.size else -1
        status = stats.get("return_status", "unknown")
        return Solution(
            success=bool(stats.get("success", False))
            or status in ("Solve_Succeeded", "Solved_To_Acceptable_Level"),
            status=status, x=vals["X"].T, jerk=vals["J"].T, durations=vals["T"].ravel(),
            extras={k: vals[k].ravel() for k in self._extras}, objective=float(res["f"]),
            iterations=int(stats.get("iter_count", -1)), solve_time=elapsed,
            max_violation=float(seen[worst] * self._row_units()[worst]) if seen.size else 0.0,
            worst=self.describe_row(worst, vals["T"].ravel())
            if seen.size and seen[worst] > 0 else "",
            z=z, lam_x=np.array(res["lam_x"]).ravel(), lam_g=np.array(res["lam_g"]).ravel())

    def constraint_count(self) -> int:
        """Number of constraint rows (the length of a solution's ``lam_g``)."""
        return int(sum(size for _, size in self._g))

    def unpack(self, z) -> dict:
        """Unscaled values of every variable of a scaled vector, by name, in its shape."""
        parts = self._split(z)
        return {name: parts[name].reshape(shape, order="F") * scale
                for name, _, shape, scale in self._vars}

    def violations(self, z) -> np.ndarray:
        """How far each constraint row is violated at a scaled vector (0 where
        it holds), in the row's units (a winch row's in rad/s, rad/s^2 or
        rad/s^3 at the motor, not as a fraction of its limit)."""
        self._ensure_nlp()
        return self._excess(np.array(self._gfun(z)).ravel()) * self._row_units()

    def _excess(self, g) -> np.ndarray:
        """How far constraint values ``g`` (rows as IPOPT sees them, winch rows
        over their limits) lie outside their bounds."""
        lbg, ubg = np.concatenate(self._lbg), np.concatenate(self._ubg)
        return np.maximum(0.0, np.maximum(lbg - g, g - ubg))

    def _row_units(self) -> np.ndarray:
        """What each constraint row was divided by (:attr:`PathRows.scale`), shape (rows,)."""
        path = self.path
        units = np.ones(self.constraint_count())
        for handle, rows in ((self._path_block,
                              self._path_block_values(path.scale, path.jerk_scale)),
                             (self._last_block, path.scale)):
            offset, size, _ = self._gblocks[handle]
            units[offset:offset + size] = rows
        return units

    def describe_row(self, i: int, durations) -> str:
        """Which constraint row ``i`` is: its group, where and when."""
        for offset, size, block in self._gblocks:
            if offset <= i < offset + size:
                r = i - offset
                kind = block[0]
                t = node_times(durations, self.n)
                if kind == "dynamics":
                    k = r // 9
                    return f"dynamics defect at node {k + 1}, t = {t[k + 1]:.4f} s"
                if kind == "path":
                    per = block[1]
                    k, q = divmod(r, per)
                    if q < self.path.size * self.m:
                        point, row = divmod(q, self.path.size)
                        group, where = self.path.labels[row]
                        frac = point / self.m
                    else:
                        group, where = self.path.jerk_labels[q - self.path.size * self.m]
                        frac = 1.0
                    return f"{group} at {where}, t = {t[k] + frac * (t[k + 1] - t[k]):.4f} s"
                if kind == "last":
                    group, where = self.path.labels[r]
                    return f"{group} at {where}, t = {t[-1]:.4f} s"
                return block[1]
        return "unknown"

    # ------------------------------------------------------------ results
    def trajectory(self, solution: Solution) -> "JerkTrajectory":
        """The exact piecewise-cubic motion of a solution."""
        return JerkTrajectory(node_times(solution.durations, self.n), solution.x,
                              solution.jerk)


class JerkTrajectory(Trajectory):
    """A motion of piecewise-constant jerk, evaluated exactly.

    On interval k, t in [t_k, t_{k+1}), tau = t - t_k:
    p = p_k + v_k tau + a_k tau^2 / 2 + j_k tau^3 / 6, v = v_k + a_k tau +
    j_k tau^2 / 2, a = a_k + j_k tau, j = j_k.  Each interval starts from its
    own node, so the joints carry the solver's dynamics defects (about 1e-10
    after a converged solve); at t = duration the last node is returned
    exactly (a motion that ends at rest ends exactly at rest).

    Parameters
    ----------
    times : array_like, shape (K + 1,)
        Node times, s, increasing from 0.
    states : array_like, shape (K + 1, 9)
        Node states (p, v, a): m, m/s, m/s^2.
    jerks : array_like, shape (K, 3)
        Interval jerks, m/s^3.
    """

    def __init__(self, times, states, jerks):
        self.times = np.asarray(times, dtype=float).reshape(-1)
        self.states = np.asarray(states, dtype=float).reshape(-1, 9)
        self.jerks = np.asarray(jerks, dtype=float).reshape(-1, 3)
        if not (len(self.times) == len(self.states) == len(self.jerks) + 1):
            raise ValueError("times (K+1,), states (K+1, 9) and jerks (K, 3) do not match")
        if self.times[0] != 0.0 or np.any(np.diff(self.times) <= 0):
            raise ValueError("node times must start at 0 and increase")
        super().__init__(self.times[-1], self._eval)

    def _eval(self, t):
        k = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.jerks) - 1)
        tau = t - self.times[k]
        j = self.jerks[k]
        p, v, a = flow(self.states[k].T, j.T, tau)
        p, v, a = p.T, v.T, a.T
        end = t >= self.times[-1]
        if np.any(end):
            p[end], v[end], a[end] = self.states[-1, 0:3], self.states[-1, 3:6], self.states[-1, 6:9]
        return p, v, a, j.copy()
