"""Polynomial point-to-point motions, after Jiang & Gosselin (2016): the baseline.

Jiang and Gosselin plan the point-to-point motions of a 3-cable point-mass
robot (paper ref. [5], used for the experiments of Sec. 7) as polynomials in
time between targets reached with zero velocity but non-zero acceleration.
Sec. 4 of the paper makes the special layout the same robot, so the family
carries over; here it is the comparison for :mod:`.point_to_point` and a
source of initial guesses.

The family
----------
Each leg from p_0 to p_1 is, per axis, the quintic with

    p(0) = p_0, v(0) = 0, a(0) = a_0,   p(T) = p_1, v(T) = 0, a(T) = a_1,

so consecutive legs join with continuous p, v, a (C2; the jerk jumps at the
joints and stays bounded).  The acceleration at a point is chosen to keep
the cables taut there:

- at rest (the start, the end, and targets inside the static workspace with
  every tension above the minimum): a = 0;
- elsewhere the *pendulum* acceleration: with zero velocity the cable forces
  equal m (a - g), and a - g = s (q - p), s > 0, points every cable force
  at an anchor q on plane Pi inside the triangle A*_12 A*_34 A*_56 (for the
  special layout the total tensions are then the barycentric coordinates of
  q, all positive, Sec. 4).  s is chosen so that a_z = 0, i.e.
  a = g (q - p)_xy / (q_z - p_z): the platform hangs at the target as a
  pendulum hinged at q.  q is the triangle's centroid moved towards the
  target by ``anchor_shift`` of the way to the triangle's edge.

The duration of each leg is found by a 1-D search on the verifier: a
geometric scan of T in ``[t_min, t_max]`` for the shortest T whose leg
passes :func:`planner.solve.check`, refined by bisection against the last
failing T (feasible durations form an interval: too fast and the cables go
slack or the winches saturate, too slow and the platform lingers outside the
static workspace with too little acceleration).

Single swing.  A leg swings once: it cannot reach further than the
pendulum's reach, about twice the extent of the A* triangle in the direction
of the target (the platform, released from rest with the anchor at the
triangle's far edge, oscillates about it).  Beyond that reach the family
needs a back-swing: an extra zero-velocity via point on the other side
(:func:`baseline_with_backswing`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Optional, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..feasibility.constraints import CONSTRAINTS, limit
from ..feasibility.result import check
from ..feasibility.trajectory import Piecewise, Trajectory
from ..feasibility.verify import Report, verify
from ..robot.workspace import in_static_workspace

if TYPE_CHECKING:
    from ..robot.robot import Robot


class Quintic(Trajectory):
    """The quintic leg from (p_0, 0, a_0) to (p_1, 0, a_1) in time T.

    Parameters
    ----------
    p0, p1 : array_like, shape (3,)
        End positions, m.
    a0, a1 : array_like, shape (3,)
        End accelerations, m/s^2 (velocities are zero at both ends).
    duration : float
        T, s.
    """

    def __init__(self, p0: ArrayLike, p1: ArrayLike, a0: ArrayLike, a1: ArrayLike, duration: float):
        self.p0, self.p1 = (np.asarray(x, dtype=float).reshape(3) for x in (p0, p1))
        self.a0, self.a1 = (np.asarray(x, dtype=float).reshape(3) for x in (a0, a1))
        T = float(duration)
        d = self.p1 - self.p0
        # p(s T) = p0 + a0 T^2 s^2 / 2 + c3 s^3 + c4 s^4 + c5 s^5 (s = t / T)
        A, B = self.a0 * T ** 2, self.a1 * T ** 2
        self.c = np.array([10 * d - 1.5 * A + 0.5 * B,
                           -15 * d + 1.5 * A - B,
                           6 * d - 0.5 * A + 0.5 * B])           # (3 powers, 3 axes)
        super().__init__(T, self._eval)

    def _eval(self, t):
        T = self.duration
        s = (t / T)[:, None]
        c3, c4, c5 = self.c
        A = self.a0 * T ** 2
        p = self.p0 + 0.5 * A * s ** 2 + c3 * s ** 3 + c4 * s ** 4 + c5 * s ** 5
        v = (A * s + 3 * c3 * s ** 2 + 4 * c4 * s ** 3 + 5 * c5 * s ** 4) / T
        a = (A + 6 * c3 * s + 12 * c4 * s ** 2 + 20 * c5 * s ** 3) / T ** 2
        j = (6 * c3 + 24 * c4 * s + 60 * c5 * s ** 2) / T ** 3
        return p, v, a, j


def pendulum_acceleration(robot: Robot, p: ArrayLike, anchor_shift: float = 0.0) -> np.ndarray:
    """The acceleration that hangs the platform at p, at zero velocity, from an
    anchor q on Pi (see the module docstring); m/s^2, shape (3,).

    Parameters
    ----------
    robot : Robot
    p : array_like, shape (3,)
        Position below Pi, m.
    anchor_shift : float
        0 anchors at the centroid of the A* triangle; towards 1 the anchor
        moves towards p's side of the triangle (a smaller acceleration).
    """
    p = np.asarray(p, dtype=float).reshape(3)
    q = _anchor(robot, p, anchor_shift)
    g = robot.gravity
    return np.array([g * (q[0] - p[0]) / (q[2] - p[2]),
                     g * (q[1] - p[1]) / (q[2] - p[2]), 0.0])


def _anchor(robot, p, shift):
    """Point of Pi inside the A* triangle: the centroid moved ``shift`` of the
    way to the triangle's boundary along the horizontal direction to p."""
    c = robot.plane_point
    tri = robot.astar[:, :2]
    d = p[:2] - c[:2]
    if shift == 0 or np.linalg.norm(d) < 1e-12:
        q_xy = c[:2]
    else:
        d = d / np.linalg.norm(d) * np.sign(shift)
        shift = abs(shift)
        # largest r with c + r d inside the triangle (2D, convex)
        r_max = np.inf
        for i in range(3):
            a, b = tri[i], tri[(i + 1) % 3]
            n = np.array([b[1] - a[1], a[0] - b[0]])
            if np.dot(n, c[:2] - a) > 0:
                n = -n                                  # outward normal
            den = np.dot(n, d)
            if den > 1e-12:
                r_max = min(r_max, np.dot(n, a - c[:2]) / den)
        q_xy = c[:2] + float(np.clip(shift, -1.0, 1.0)) * r_max * d
    n = robot.plane_normal
    z = c[2] - ((q_xy[0] - c[0]) * n[0] + (q_xy[1] - c[1]) * n[1]) / n[2]
    return np.array([q_xy[0], q_xy[1], z])


def point_accelerations(robot: Robot, points: ArrayLike, anchor_shift: float = 0.0) -> np.ndarray:
    """Accelerations at a sequence of zero-velocity points, m/s^2, (P, 3).

    The first and last points are at rest; inner points inside the static
    workspace (every tension at least the minimum) are at rest too; the
    others get :func:`pendulum_acceleration`.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    acc = np.zeros_like(pts)
    inside = in_static_workspace(robot, pts, limit(robot, "tension")[0])
    for i in range(1, len(pts) - 1):
        if not inside[i]:
            acc[i] = pendulum_acceleration(robot, pts[i], anchor_shift)
    return acc


@dataclass
class BaselineResult:
    """A polynomial point-to-point motion.

    Attributes
    ----------
    trajectory : Trajectory or None
        The legs joined (C2), or None when some leg has no feasible duration.
    durations : ndarray, shape (legs,)
        Leg durations, s (NaN for a leg without one).
    points : ndarray, shape (legs + 1, 3)
        The zero-velocity points, m.
    accelerations : ndarray, shape (legs + 1, 3)
        Their accelerations, m/s^2.
    report : Report or None
        The verifier on the whole motion (or on the first failing leg at
        its longest tried duration).
    search_time : float
        Wall time of the searches, s.
    """

    trajectory: Optional[Trajectory]
    durations: np.ndarray
    points: np.ndarray
    accelerations: np.ndarray
    report: Optional[Report]
    search_time: float

    @property
    def success(self) -> bool:
        return self.trajectory is not None and self.report is not None and self.report.feasible


def shortest_feasible_duration(robot: Robot, make_leg: Callable, rate: float = 1000.0,
                               t_min: float = 0.15,
                               t_max: float = 8.0, scan: int = 36, tol: float = 1e-3,
                               scan_rate: float = 250.0) -> tuple:
    """The shortest duration T for which ``make_leg(T)`` passes the verifier.

    Parameters
    ----------
    robot : Robot
    make_leg : callable
        ``T -> Trajectory``.
    rate : float
        Verification rate of the refinement and of the answer, Hz.
    t_min, t_max : float
        Search range, s.
    scan : int
        Durations of the geometric scan.
    tol : float
        Bisection tolerance, s.
    scan_rate : float
        Verification rate of the coarse scan, Hz.

    Returns
    -------
    T : float or None
        None when no scanned duration is feasible.
    report : Report
        For T, or for the scanned duration with the best worst margin when
        none passes.
    """
    grid = np.geomspace(t_min, t_max, scan)
    best_bad, prev = None, None
    for T in grid:
        rep = check_leg(robot, make_leg(T), scan_rate)
        if rep.feasible and check_leg(robot, make_leg(T), rate).feasible:
            lo, hi = (prev if prev is not None else T), T
            while hi - lo > tol:
                mid = 0.5 * (lo + hi)
                if check_leg(robot, make_leg(mid), rate).feasible:
                    hi = mid
                else:
                    lo = mid
            return hi, check_leg(robot, make_leg(hi), rate)
        prev = T
        score = min(c.margin / CONSTRAINTS[c.name].leg_scale(robot) for c in rep.violations)
        if best_bad is None or score > best_bad[0]:
            best_bad = (score, T, rep)
    return None, (check_leg(robot, make_leg(best_bad[1]), rate) if best_bad else None)


def check_leg(robot: Robot, leg: Trajectory, rate: float):
    """:func:`planner.solve.check` of a leg that may end moving: sampled at
    k / rate inside [0, T] and at T itself (``Trajectory.sample`` would add
    a sample past the end, where a trajectory is taken to rest)."""
    t = np.arange(0.0, leg.duration, 1.0 / rate)
    t = np.append(t, leg.duration)
    s = leg.evaluate(t)
    return verify(robot, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False)


def _legs(robot, pts, acc, rate, search):
    """Quintic legs through zero-velocity points with given accelerations, each
    of its shortest feasible duration: (legs, durations, None) or
    (None, durations so far, report of the failing leg)."""
    legs, durations = [], []
    for i in range(len(pts) - 1):
        def make(T, i=i):
            return Quintic(pts[i], pts[i + 1], acc[i], acc[i + 1], T)
        T, rep = shortest_feasible_duration(robot, make, rate, **search)
        if T is None:
            return None, durations, rep
        durations.append(T)
        legs.append(make(T))
    return legs, durations, None


def _finish(robot, legs, durations, pts, acc, rate, t0, report=None) -> BaselineResult:
    if legs is None:
        return BaselineResult(None, np.asarray(durations, float), np.asarray(pts),
                              np.asarray(acc), report, time.perf_counter() - t0)
    traj = Piecewise(legs) if len(legs) > 1 else legs[0]
    return BaselineResult(traj, np.asarray(durations, float), np.asarray(pts), np.asarray(acc),
                          check(robot, traj, rate), time.perf_counter() - t0)


def polynomial_point_to_point(robot: Robot, points: ArrayLike, rate: float = 1000.0,
                              anchor_shift: float = 0.0,
                              **search) -> BaselineResult:
    """The baseline through zero-velocity points (the first and last at rest).

    Parameters
    ----------
    robot : Robot
    points : array_like, shape (P, 3)
        Start, targets (and via points), end, m.
    rate : float
        Verification rate, Hz.
    anchor_shift : float
        See :func:`pendulum_acceleration`.
    **search
        Passed to :func:`shortest_feasible_duration`.

    Returns
    -------
    BaselineResult
    """
    t0 = time.perf_counter()
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    acc = point_accelerations(robot, pts, anchor_shift)
    legs, durations, report = _legs(robot, pts, acc, rate, search)
    return _finish(robot, legs, durations, pts, acc, rate, t0, report)


def backswing_point(start: ArrayLike, target: ArrayLike, amount: float) -> np.ndarray:
    """A via point ``amount`` times the horizontal distance start -> target on
    the far side of ``start``, at the start's height; m, shape (3,)."""
    start, target = np.asarray(start, float), np.asarray(target, float)
    d = target - start
    d[2] = 0.0
    return start - amount * d


def baseline_with_backswing(robot: Robot, start: np.ndarray, targets: np.ndarray,
                            end: Optional[np.ndarray] = None, rate: float = 1000.0,
                            amounts: Sequence[float] = (0.0, 0.35, 0.5),
                            target_shifts: Sequence[float] = (-0.6, -0.3, 0.0),
                            via_shifts: Sequence[float] = (-0.6, -0.3), **search) -> BaselineResult:
    """The baseline of a point-to-point problem, with back-swings where needed.

    Each leg to the next target is tried directly, then through one
    back-swing via point (:func:`backswing_point`, for each nonzero entry of
    ``amounts``).  A variant also chooses the anchor shift of the target
    (``target_shifts``) and of the via point (``via_shifts``; negative: the
    anchor on the target's side, so the via point is a turning point that
    throws the platform towards the target).  The first variant that passes
    the verifier is kept, and fixes the acceleration the next leg starts from.

    Parameters
    ----------
    robot : Robot
    start, end : array_like, shape (3,)
        Rest poses, m (``end`` defaults to ``start``).
    targets : array_like, shape (P, 3)
        Zero-velocity targets, m.
    rate : float
        Verification rate, Hz.
    amounts, target_shifts, via_shifts : sequences of float
        The variants tried per leg, in this order.
    **search
        Passed to :func:`shortest_feasible_duration`.

    Returns
    -------
    BaselineResult
        ``points`` includes the via points used; on failure ``report`` is
        the verifier's on the first failing variant of the failing leg.
    """
    t0 = time.perf_counter()
    start = np.asarray(start, float)
    end = start if end is None else np.asarray(end, float)
    stops = [start] + [np.asarray(t, float) for t in targets] + [end]
    t_min = limit(robot, "tension")[0]
    variants = [(amount, ts, vs) for amount in amounts for ts in target_shifts
                for vs in (via_shifts if amount else (None,))]
    first_report: list[Report] = []
    found = _plan_legs(robot, stops, 1, start, np.zeros(3), variants, target_shifts, t_min,
                       rate, search, first_report)
    if found is None:
        return _finish(robot, None, [], [start], [np.zeros(3)], rate, t0,
                       first_report[0] if first_report else None)
    legs, durations, pts, acc = found
    return _finish(robot, legs, durations, [start] + pts, [np.zeros(3)] + acc, rate, t0)


def _plan_legs(robot, stops, i, p0, a0, variants, target_shifts, t_min, rate, search,
               reports):
    """Legs from stop i - 1 (state p0, a0) to the end, depth first: (legs,
    durations, points, accelerations) past stop i - 1 of the first variants
    that pass, or None; the first failing variant's report is put in
    ``reports`` (when empty).  At a rest stop only ``target_shifts[0]`` is tried."""
    if i == len(stops):
        return [], [], [], []
    rest = i == len(stops) - 1 or bool(in_static_workspace(robot, stops[i], t_min)[0])
    for amount, t_shift, v_shift in variants:
        if rest and t_shift != target_shifts[0]:
            continue                              # the shift does not matter at rest
        leg_pts, leg_acc = [p0], [a0]
        if amount:
            via = backswing_point(stops[i - 1], stops[i], amount)
            leg_pts.append(via)
            leg_acc.append(pendulum_acceleration(robot, via, v_shift))
        leg_pts.append(stops[i])
        leg_acc.append(np.zeros(3) if rest else pendulum_acceleration(robot, stops[i], t_shift))
        new, times, rep = _legs(robot, np.array(leg_pts), np.array(leg_acc), rate, search)
        if new is None:
            if not reports:
                reports.append(rep)
            continue
        rest_of = _plan_legs(robot, stops, i + 1, leg_pts[-1], leg_acc[-1], variants,
                             target_shifts, t_min, rate, search, reports)
        if rest_of is not None:
            return (new + rest_of[0], times + rest_of[1], leg_pts[1:] + rest_of[2],
                    leg_acc[1:] + rest_of[3])
    return None
