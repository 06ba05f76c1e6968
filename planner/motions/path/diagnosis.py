"""Why a segment cannot be timed: from toppra's reachable and controllable
sets, the place, the speed the swing can reach against the speed the stop
needs, and the constraints (cable, winch) that bind on either side; and the
position-only constraints that no timing can fix."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional

import numpy as np

from ...feasibility.constraints import CONSTRAINTS, POSITION_ONLY
from ...robot.robot import PAIR_NAMES
from ...feasibility.verify import verify
from .geometry import point_text
from .rows import Rows, path_rows
from .timing import quiet_toppra

if TYPE_CHECKING:
    from ...robot.robot import Robot
    from .geometry import Segment

#: Samples per metre (at least 200 per segment) for the position-only checks.
POSITION_SAMPLES_PER_M = 2000


def _binding(rows: Rows, k: int, u: float, x: float, robot) -> str:
    """The constraint(s) with the least normalised slack at grid point k for (u, x)."""
    val = rows.A[k] * u + rows.B[k] * x + rows.C[k]
    finite = np.where(np.isfinite(rows.lo), rows.lo, np.where(np.isfinite(rows.hi), rows.hi, 0.0))
    width = np.where(np.isfinite(rows.hi - rows.lo), rows.hi - rows.lo, np.abs(finite) + 1.0)
    slack_lo = (val - rows.lo) / width
    slack_hi = (rows.hi - val) / width
    cands = []
    for r in range(len(val)):
        cands.append((slack_lo[r], r, "lo"))
        cands.append((slack_hi[r], r, "hi"))
    if rows.speed_limit is not None and np.isfinite(rows.xmax[k]):
        cands.append(((rows.xmax[k] - x) / max(rows.xmax[k], 1e-12), -1, "speed"))
    cands.sort(key=lambda c: c[0])
    best = cands[0][0]
    tied = [c for c in cands if c[0] <= best + 1e-6 and c[2] == cands[0][2]]
    return _describe_rows(rows, tied, k, robot)


def _describe_rows(rows: Rows, picks, k, robot) -> str:
    kind = picks[0][2]
    if kind == "speed":
        w = PAIR_NAMES[rows.xmax_winch[k]]
        speed = CONSTRAINTS["winch_speed"]
        return f"the speed limit of winch {w} ({speed.limit(robot):g} {speed.unit})"
    idx = [r for _, r, _ in picks]
    if all(rows.labels[r].startswith("tension") for r in idx):
        cables = " and ".join(sorted({str(r % 6 + 1) for r in idx}))
        bound = CONSTRAINTS["tension"].limit(robot)[0 if kind == "lo" else 1]
        sign = ">=" if kind == "lo" else "<="
        noun = "cables" if len(idx) > 1 else "cable"
        return f"tension {sign} {bound:g} N on {noun} {cables}"
    r = idx[0]
    accel = CONSTRAINTS["winch_acceleration"]
    return f"the {rows.labels[r]} limit ({accel.limit(robot):g} {accel.unit})"


def _conflict_at_zero_speed(rows: Rows, k: int, robot) -> str:
    """Which rows leave no s-ddot at grid point k with x = 0."""
    lo_u, hi_u = -np.inf, np.inf
    lo_r = hi_r = None
    for r in range(rows.A.shape[1]):
        a, c = rows.A[k, r], rows.C[k, r]
        for bound, side in ((rows.lo[r], "lo"), (rows.hi[r], "hi")):
            if not np.isfinite(bound):
                continue
            if abs(a) < 1e-12:
                if (side == "lo" and c < bound) or (side == "hi" and c > bound):
                    return _describe_rows(rows, [(0, r, side)], k, robot)
                continue
            lim = (bound - c) / a
            upper = (a > 0) == (side == "hi")
            if upper and lim < hi_u:
                hi_u, hi_r = lim, (0, r, side)
            if not upper and lim > lo_u:
                lo_u, lo_r = lim, (0, r, side)
    parts = [_describe_rows(rows, [x], k, robot) for x in (lo_r, hi_r) if x is not None]
    return " against ".join(parts) if parts else "the cable limits"


def diagnose(robot: Robot, segment: Segment, inst: Any, backoff: float = 0.0) -> str:
    """Explain why TOPP-RA found no timing for a segment.

    From toppra's sets: the forward reachable sets L (path speeds the
    platform can have at each s, starting from zero speed) and the backward
    controllable sets K (speeds from which the end can still be reached with
    zero speed).  The furthest s where L holds zero speed is where the swing
    can come to a stop at most; the first s where L and K part is where the
    speed the swing can build falls short of the speed the stop needs.  The
    constraints with the least slack on the fastest forward and on the
    slowest backward profile there are the ones that limit speeding up and
    slowing down.

    Parameters
    ----------
    robot : Robot
    segment : Segment
    inst : toppra.algorithm.TOPPRA
        The failed instance.
    backoff : float
        The margin it ran with.

    Returns
    -------
    str
        One paragraph for :attr:`planner.solve.Result.message`: the segment,
        the place, the constraints and cables that bind.
    """
    sets = _Sets(robot, segment, inst, backoff)
    head = f"{segment.label()} cannot be timed"
    stuck = sets.standstill()
    if stuck is not None:
        return (f"{head}: the fastest timing comes to a standstill at {sets.where(stuck)}, "
                "inside the segment (the limits leave no path speed there); make it a stop "
                "or move it")
    nan_x = np.flatnonzero(np.isnan(sets.X).any(axis=1))
    if nan_x.size:
        k = int(nan_x[0])
        return (f"{head}: at {sets.where(k)} no acceleration along the path keeps every cable "
                f"within its limits at any speed ({_conflict_at_zero_speed(sets.rows, k, robot)})")
    return sets.explain(head)


class _Sets:
    """toppra's sets of a failed segment and the rows on its grid.

    K (controllable), L (reachable) and X (feasible) are (n + 1, 2) in x =
    s-dot^2; K holds on [k_valid, n], L on [0, l_valid] (NaN elsewhere).
    """

    def __init__(self, robot, segment, inst, backoff):
        self.robot, self.segment, self.inst = robot, segment, inst
        self.grid = grid = inst.gridpoints
        self.n = n = len(grid) - 1
        with quiet_toppra():
            self.K = np.array(inst.compute_controllable_sets(0.0, 0.0), dtype=float)
            self.L = np.array(inst.compute_reachable_sets(0.0, 0.0), dtype=float)
            self.X = np.array(inst.problem_data.X, dtype=float)
        self.p, d1, d2 = (segment.spline(grid, k) for k in range(3))
        self.rows = path_rows(robot, self.p, d1, d2, backoff)
        self.nan_k = np.flatnonzero(np.isnan(self.K).any(axis=1))
        self.nan_l = np.flatnonzero(np.isnan(self.L).any(axis=1))
        self.k_valid = int(self.nan_k.max()) + 1 if self.nan_k.size else 0
        self.l_valid = int(self.nan_l.min()) - 1 if self.nan_l.size else n

    def where(self, k) -> str:
        return f"p = {point_text(self.p[k])} ({100 * self.grid[k] / self.grid[-1]:.0f}% of the way)"

    def standstill(self):
        """The first inner grid point where the fastest timing stops, or None."""
        sd = self.inst.problem_data.sd_vec
        if sd is not None and np.all(np.isfinite(sd)) and np.any(np.asarray(sd)[1:-1] <= 0):
            return int(np.flatnonzero(np.asarray(sd)[1:-1] <= 0)[0]) + 1
        return None

    def explain(self, head: str) -> str:
        """How far the swing gets, where it falls short, and what binds."""
        segment, L = self.segment, self.L
        origin = f"{'the turn at' if segment.start_turn else 'rest at'} waypoint {segment.first}"
        # The furthest the swing can stop: the last s whose reachable set holds x = 0.
        tol = 1e-9 + 1e-6 * np.nanmax(np.abs(L[:self.l_valid + 1]))
        stoppable = np.flatnonzero(L[:self.l_valid + 1, 0] <= tol)
        reach = int(stoppable.max()) if stoppable.size else 0
        if reach > 0:
            text = (f"{head}: {self.goal()} lies beyond the reach of the swing from {origin}; "
                    "along this path the platform can come to a stop no further than "
                    f"{self.where(reach)}")
        else:
            text = (f"{head}: from {origin} the platform cannot come to a stop anywhere along "
                    "this path")
        if self.nan_l.size and self.l_valid > reach + 2:
            text += f" and gets no further than {self.where(self.l_valid)} at all"
        gap = self.gap()
        detail = self.detail(gap, tol)
        kf = int(np.clip(gap - 1, 0, max(self.l_valid - 1, 0)))
        limits = []
        fwd, bwd = self.forward_binding(kf), self.backward_binding(gap)
        if fwd:
            limits.append(f"speeding up is limited by {fwd}")
        if bwd:
            limits.append(f"slowing down by {bwd}")
        return text + "; " + detail + (f" ({', '.join(limits)})" if limits else "")

    def goal(self) -> str:
        return f"waypoint {self.segment.last} {point_text(self.p[-1])}"

    def gap(self) -> int:
        """The first grid point where L and K part (or where K ends)."""
        L, K, n = self.L, self.K, self.n
        gap = None
        for k in range(self.k_valid, self.l_valid + 1):
            if L[k, 1] < K[k, 0] * (1 - 1e-6) - 1e-12 or L[k, 0] > K[k, 1] * (1 + 1e-6) + 1e-12:
                gap = k
                break
        if gap is None:
            gap = self.k_valid - 1 if self.nan_k.size else min(self.l_valid + 1, n)
        return int(np.clip(gap, 0, n - 1))

    def detail(self, gap: int, tol: float) -> str:
        """The speeds at ``gap``: what the swing has against what the stop needs."""
        L, K, X, goal = self.L, self.K, self.X, self.goal()
        if self.nan_k.size and gap == self.k_valid - 1:
            vmax = np.sqrt(max(X[gap, 1], 0.0))
            return (f"to stop at {goal} it would have to pass {self.where(gap)} faster than "
                    f"{vmax:.3g} m/s, which {self.fastest_binding(gap) or 'the limits'} forbids")
        if gap == 0 and L[0, 1] <= tol:
            return (f"to stop at {goal} it would have to leave waypoint {self.segment.first} at "
                    f"{np.sqrt(max(K[0, 0], 0.0)):.3g} m/s along the path instead of from zero "
                    "speed")
        if L[gap, 0] > K[gap, 1]:
            return (f"at {self.where(gap)} it moves at least {np.sqrt(max(L[gap, 0], 0.0)):.3g} "
                    f"m/s but stopping at {goal} allows at most "
                    f"{np.sqrt(max(K[gap, 1], 0.0)):.3g} m/s")
        return (f"at {self.where(gap)} it moves at most {np.sqrt(max(L[gap, 1], 0.0)):.3g} m/s "
                f"but stopping at {goal} needs at least {np.sqrt(max(K[gap, 0], 0.0)):.3g} m/s")

    def forward_binding(self, k):
        """What limits the fastest profile from the start at grid point k."""
        L, grid = self.L, self.grid
        if k + 1 <= self.l_valid and np.all(np.isfinite(L[k:k + 2, 1])):
            u = (L[k + 1, 1] - L[k, 1]) / (2 * (grid[k + 1] - grid[k]))
            return _binding(self.rows, k, u, L[k, 1], self.robot)
        return None

    def backward_binding(self, k):
        """What limits the slowest profile that still stops at the end, at k."""
        K, grid, n = self.K, self.grid, self.n
        k = max(k, self.k_valid)
        if k + 1 <= n and np.all(np.isfinite(K[k:k + 2, 0])):
            u = (K[k + 1, 0] - K[k, 0]) / (2 * (grid[k + 1] - grid[k]))
            return _binding(self.rows, min(k, n - 1), u, K[k, 0], self.robot)
        return None

    def fastest_binding(self, k):
        """What sets the largest admissible path speed at k."""
        u, x = self.inst.solver_wrapper.solve_stagewise_optim(
            k, None, np.array([0.0, -1.0]), np.nan, np.nan, np.nan, np.nan)[:2]
        if not np.isfinite(x):
            return None
        if self.rows.speed_limit is not None and x >= self.rows.xmax[k] * (1 - 1e-6):
            return _describe_rows(self.rows, [(0.0, -1, "speed")], k, self.robot)
        return _binding(self.rows, k, u, x, self.robot)


def position_violation(robot: Robot, segments: list[Segment]) -> Optional[str]:
    """The first position-only constraint the geometric path breaks, or None.

    Cable lengths, plane Pi, the quadric Sigma and interference do not
    depend on the timing; they are checked on a dense sampling of each
    segment with :func:`planner.verify`.
    """
    for seg in segments:
        n = max(200, int(np.ceil(seg.length * POSITION_SAMPLES_PER_M)))
        s = np.linspace(0.0, seg.length, n)
        p = seg.spline(s)
        report = verify(robot, s, p, np.zeros_like(p))
        for name in POSITION_ONLY:
            c = report.constraints.get(name)
            if c is not None and not c.satisfied:
                return (f"{seg.label()} breaks the {name} constraint at {c.where}, at "
                        f"p = {point_text(p[c.index])} ({100 * s[c.index] / seg.length:.0f}% along "
                        f"it): worst margin {c.margin:.4g} {c.unit}; no timing can fix a "
                        "position constraint, move the waypoints")
    return None
