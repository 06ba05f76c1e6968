"""The path constraints of one check point of the jerk transcription: SX
rows, their bounds under the back-offs, and their labels (the table of
:mod:`planner.optimize.transcription`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional, cast

import numpy as np

from ...feasibility.constraints import CONSTRAINTS, WINCH_ROWS
from ...robot.kinetostatics import symbolic
from ...robot.winch import motor_scale, symbolic_rates

if TYPE_CHECKING:
    from .options import JerkTranscription
    from ...robot.robot import Robot

#: The path-constraint groups, in row order (see the module docstring).
GROUPS = ("tension", "singularity_plane", "cable_length", "constraint_singularity",
          "winch_speed", "winch_acceleration", "winch_jerk")
#: The groups the planners always impose: cheap rows that bind on swinging
#: motions.  The others enter when a guess comes near them or the verifier
#: finds them violated; leaving out the cable-length, constraint-singularity
#: and winch-jerk rows halves the solve time of a periodic circle and cuts a
#: figure-eight's by five (docs/point-to-point.md, "Speed").
BASE_GROUPS = ("tension", "singularity_plane", "winch_speed", "winch_acceleration")
#: The position rows, in row order: constraint name -> its quantity in
#: :func:`planner.robot.kinetostatics.symbolic` (kappa's row is kappa^2).
POSITION_ROWS = {"singularity_plane": "h", "cable_length": "rho",
                 "constraint_singularity": "kappa_sq"}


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
    fine : casadi.Function or None
        ``(p, v, a, j) -> rows`` of the groups in ``fine_groups`` alone (the
        rows :attr:`fine_rows` of ``point``), None when there are none.
    fine_rows : ndarray of int
        Which rows of ``point`` ``fine`` gives, in order.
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

    def __init__(self, robot: Robot, tr: JerkTranscription):
        import casadi as ca
        self.robot = robot
        unknown = (set(tr.constraints) | set(tr.fine_groups)) - set(GROUPS)
        if unknown:
            raise ValueError(f"unknown constraint groups {sorted(unknown)}; known: {GROUPS}")
        want = set(tr.constraints)
        p, v, a, j = (ca.SX.sym(s, 3) for s in "pvaj")
        kin = symbolic(robot, p, a)
        rows, labels, scale = [], [], []
        # per row: (constraint name, data), bounds() makes bounds
        self._rules: list[tuple[str, Any]] = []
        self.tension_rows: list[tuple[int, Optional[float], Optional[float]]] = []

        def add(expr, rule, names, divisor=1.0):
            rows.append(expr / divisor)
            self._rules.extend([rule] * expr.shape[0])
            labels.extend(names)
            scale.extend([divisor] * expr.shape[0])

        if "tension" in want:
            self._tension_rows(kin, add)
        for name, key in POSITION_ROWS.items():
            if name in want and CONSTRAINTS[name].applies(robot):
                add(kin[key], (name, None), [(name, w) for w in CONSTRAINTS[name].labels])
        self.jerk: Any = None                   # a casadi Function with the winch-jerk rows
        self.jerk_labels: list[tuple[str, str]] = []
        self.jerk_scale: Optional[np.ndarray] = None
        if robot.winch is not None:
            self._winch_rows((p, v, a, j), want, add)
        if not rows:
            rows.append(ca.SX.zeros(0, 1))
        every = ca.vertcat(*rows)
        self.point = ca.Function("path_point", [p, v, a, j], [every])
        self.labels = labels
        self.size = len(labels)
        self.fine_rows = np.array([i for i, (group, _) in enumerate(labels)
                                   if group in tr.fine_groups], dtype=int)
        self.fine = ca.Function("path_fine", [p, v, a, j], [every[self.fine_rows.tolist()]]) \
            if self.fine_rows.size else None
        self.scale = np.array(scale, dtype=float)
        self.lower, self.upper, self.jerk_lower, self.jerk_upper = self.bounds(tr)

    def _tension_rows(self, kin, add) -> None:
        """The tension rows: the least and greatest over an uncertainty set
        (six each), one per pair of a special layout (the smaller tension,
        Eq. 18), else the six tensions; each noted in :attr:`tension_rows`."""
        robot, cables = self.robot, [("tension", w) for w in CONSTRAINTS["tension"].labels]
        unc = robot.uncertainty
        if unc is not None and (unc.mass or unc.com_offset):
            for key, side, (low, high) in (("tension_low", "low", (1.0, None)),
                                           ("tension_high", "high", (None, 1.0))):
                self.tension_rows += [(len(self._rules) + i, low, high) for i in range(6)]
                add(kin[key], ("tension", side), cables)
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
            self.tension_rows += [(len(self._rules) + i, 1.0, 1.0) for i in range(6)]
            add(kin["tensions"], ("tension", 1.0), cables)

    def _winch_rows(self, pvaj, want, add) -> None:
        """The winch rows at the motor over their limits; the jerk rows also
        as :attr:`jerk` (checked at interval ends)."""
        import casadi as ca
        robot = self.robot
        assert robot.winch is not None          # called for a robot with a winch only
        c = motor_scale(robot.winch)
        rates = symbolic_rates(robot, *pvaj)
        for row in WINCH_ROWS:
            name, top = row.name, row.limit(robot)
            if top is None or name not in want:
                continue
            names = [(name, w) for w in row.labels]
            motor = c * rates["rho_" + "d" * cast(int, row.order)]     # winch rows have one
            add(motor, (name, None), names, divisor=top)
            if row.order == 3:
                self.jerk = ca.Function("path_jerk", list(pvaj), [motor / top])
                self.jerk_labels, self.jerk_scale = names, np.full(3, float(top))

    def bounds(self, tr: JerkTranscription) -> tuple:
        """(lower, upper, jerk_lower, jerk_upper) of the rows under the back-offs
        of ``tr``: each row's constraint's bounds
        (:meth:`planner.feasibility.constraints.Constraint.bounds`) in the row's terms
        (a tension row of one side or over its ratio, kappa squared, a winch
        row over its limit)."""
        robot = self.robot
        lo, hi = np.empty(self.size), np.empty(self.size)
        for i, (kind, data) in enumerate(self._rules):
            row = CONSTRAINTS[kind]
            backoff = getattr(tr, cast(str, row.backoff))  # the groups of GROUPS have one
            lo[i], hi[i] = _row_bounds(robot, row, backoff, data)
        if self.jerk is None:
            return lo, hi, None, None
        keep = 1.0 - getattr(tr, cast(str, CONSTRAINTS["winch_jerk"].backoff))
        return lo, hi, np.full(3, -keep), np.full(3, keep)


def _row_bounds(robot, row, backoff: float, data) -> tuple:
    """(lo, hi) of one row of constraint ``row`` under ``backoff``; ``data``
    says what the row stands for: a tension row ``"low"`` (held above tau_min
    only), ``"high"`` (below tau_max only) or the ratio of the upper bound
    (the smaller of a special pair's tensions); kappa's row is kappa^2, and
    a winch row is over its limit (its bounds +-(1 - b))."""
    if row.relative_backoff:
        hi = 1.0 - backoff
        return -hi, hi
    lo, hi = row.bounds(robot, backoff)
    if row.name == "tension":
        return (-np.inf if data == "high" else lo,
                np.inf if data == "low" else hi * (1.0 if data == "high" else data))
    if row.name == "constraint_singularity":
        return lo ** 2, np.inf
    return lo, np.inf if hi is None else hi
