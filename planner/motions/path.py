"""Time-optimal timing along a given path (TOPP-RA), smoothed to C2.

The motion ``type: path`` is a geometric path through the waypoints, timed
as fast as the cable and winch limits allow.

Geometry
--------
The stops (first and last waypoint always) split the waypoints into
*segments*.  Each segment is one quintic interpolating spline p(s) through
its waypoints, in the chord-length parameter s (metres, close to arc
length), with p'' = p''' = 0 at its ends: p is C4 in s between consecutive
stops.  (A cubic spline would do for C2, but its p''' jumps at the
waypoints; the tensions then have kinks in s that the smoothing below turns
into narrow dips.  With a quintic the jerk is continuous too.)  What happens
at an intermediate stop depends on where it is:

- inside the static workspace (every tension >= the minimum at rest): the
  platform **rests** there (v = a = 0) and the path may turn any corner;
- outside it, the platform cannot rest, the acceleration at the stop is not
  zero and must stay continuous: the stop is a **turning point** (the
  pendulum's turn).  The next segment leaves along minus the arrival tangent,
  p'_next(0) = -p'_prev(S) (and p'' = 0 there), so p'(s) s-ddot is the same
  vector on both sides and the motion is C2 (even C3) through the turn.

Timing
------
Along p(s), with u = s-ddot and x = s-dot^2, pdd = p' u + p'' x, so each cable
tension tau_i = L_i(p) (pdd - g) (L the 6x3 map of
:mod:`planner.kinetostatics`, linear in pdd - g) and each winch acceleration
rho'' = (|p'_perp|^2 / rho - e.p'') x - (e.p') u are linear in (u, x); the
winch speed |rho'| = |e.p'| sqrt(x) bounds x.  TOPP-RA (:mod:`toppra`, the
seidel solver, interpolation discretisation) times each segment from zero to
zero path speed, so toppra's known problems with a non-zero start speed never
arise.  A segment that cannot be timed is diagnosed from toppra's reachable
and controllable sets: the message names the segment, the place, the speed
the swing can reach against the speed the stop needs, and the constraints
(cable, winch) that bind on either side.

Smoothing
---------
TOPP-RA's s-ddot is piecewise constant: the tensions jump.  Segments joined by
turning points form a *run* between two rests; along a run the signed
coordinate sigma (it changes direction at every turn) is convolved in time
with a triangle kernel of half-width h.  That gives a profile with continuous
jerk that starts and ends at rest exactly (the convolution of a constant is
the constant), lasting 2h longer.  The kernel averages nearby feasible states
and the constraints are linear in (u, x) at fixed s, so the smoothed state is
feasible up to the change of position inside the window: TOPP-RA runs with
limits tightened by a small margin that covers it.  Averaging also lowers
each turning point a little; a C3 correction (smoothstep hats between the
turns, zero at the run's ends) puts every turn back exactly on its waypoint
with zero speed.  The result is checked with :func:`planner.solve.check` at
the output rate and at four times it (the controller interpolates between
samples).  While it fails, the margin grows through :data:`MARGINS` (or,
where TOPP-RA finds no timing with the larger margin, bisects back towards
the last one that worked), and a winch-jerk violation scales h by the
measured excess (the smoothing's jerk is about the jump of s-ddot over h).
The details report the slow-down, duration / TOPP-RA's duration with the
exact limits: typically 0.5-2% (2h per run, plus the margin), more for short
moves whose jerk the winch limit binds, which TOPP-RA does not model.
"""

from __future__ import annotations

import contextlib
import copy
import logging
import time
import warnings
from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy.interpolate import BSpline, PPoly, make_interp_spline

from ..constraints import CONSTRAINTS, POSITION_ONLY, limit
from ..kinetostatics import evaluate_rows
from ..result import Result, check
from ..robot import PAIR_NAMES
from ..trajectory import Piecewise, Trajectory
from ..verify import verify
from ..winch import motor_scale
from ..workspace import in_static_workspace
from .transitions import smoothstep7

#: Grid spacing of TOPP-RA along a segment, m, and the bounds on its points.
GRID_STEP = 5e-4
GRID_MIN, GRID_MAX = 400, 4000
#: Margins tried in turn: tension limits move inwards by mu * m g / 3 (a
#: pair's share of the weight), the winch limits shrink by the factor 1 - mu.
MARGINS = (0.001, 0.003, 0.01, 0.03, 0.1, 0.3)
#: Smoothing half-width h of the first try, s, and its bounds.
SMOOTH_H = 0.005
SMOOTH_H_MAX = 0.2
#: Tries (TOPP-RA with a margin, smoothing, check) before giving up.
MAX_TRIES = 12
#: The smoothed timing must also pass the check at this multiple of the rate.
FINE_FACTOR = 4
#: Samples per metre (at least 200 per segment) for the position-only checks.
POSITION_SAMPLES_PER_M = 2000
_POSITION_CONSTRAINTS = POSITION_ONLY


# ---------------------------------------------------------------- geometry
@dataclass
class Segment:
    """The geometric path between two consecutive stops.

    Attributes
    ----------
    index : int
        0-based segment number (segment k runs from stop k to stop k + 1).
    first, last : int
        Waypoint indices at its ends.
    spline : scipy.interpolate.BSpline
        p(s), quintic, s in [0, length], values (3,) in m; ``spline(s, k)``
        is the k-th derivative.
    length : float
        Parameter range S, m (the chord length through the waypoints).
    start_turn, end_turn : bool
        Whether the segment starts / ends at a turning point (a stop outside
        the static workspace); otherwise at a rest.
    """

    index: int
    first: int
    last: int
    spline: BSpline
    length: float
    start_turn: bool = False
    end_turn: bool = False

    def derivatives(self, s):
        """p(s) and its first three s-derivatives.

        Parameters
        ----------
        s : array_like, shape (N,)
            Path parameter, m; clipped to [0, length].

        Returns
        -------
        p, d1, d2, d3 : ndarray, shape (N, 3)
            m, dimensionless, 1/m, 1/m^2.
        """
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        return tuple(self.spline(s, k) for k in range(4))

    def label(self) -> str:
        """E.g. ``"segment 1 (waypoints 0 -> 1)"``, numbered from 1 for people."""
        return f"segment {self.index + 1} (waypoints {self.first} -> {self.last})"


def build_segments(robot, waypoints, stops) -> list:
    """Split the waypoints at the stops and fit one quintic spline per segment.

    Each spline has p'' = p''' = 0 at both ends, except at the start of a
    segment that leaves a turning point: there p' is minus the previous
    segment's end tangent and p'' = 0.

    Parameters
    ----------
    robot : Robot
    waypoints : array_like, shape (n, 3)
        m; n >= 2.
    stops : sequence of int
        Waypoint indices reached with zero velocity (0 and n - 1 are added).

    Returns
    -------
    list of Segment

    Raises
    ------
    ValueError
        When two consecutive waypoints coincide or a stop index is out of
        range.
    """

    pts = np.asarray(waypoints, dtype=float).reshape(-1, 3)
    n = len(pts)
    if n < 2:
        raise ValueError("a path needs at least two waypoints")
    bad = [k for k in stops if not 0 <= int(k) < n]
    if bad:
        raise ValueError(f"stop index {bad[0]} is not a waypoint (there are {n}, from 0)")
    marks = sorted(set(int(k) for k in stops) | {0, n - 1})
    chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    for k, c in enumerate(chords):
        if c <= 1e-9:
            raise ValueError(f"waypoints {k} and {k + 1} coincide: a path cannot pass the "
                             "same point twice in a row")
    turning = {k: not bool(in_static_workspace(robot, pts[k], limit(robot, "tension")[0])[0])
               for k in marks[1:-1]}
    segments = []
    tangent = None
    zero = np.zeros(3)
    for j, (a, b) in enumerate(zip(marks, marks[1:])):
        s = np.concatenate([[0.0], np.cumsum(chords[a:b])])
        start_turn = turning.get(a, False)
        start_bc = [(1, -tangent), (2, zero)] if start_turn else [(2, zero), (3, zero)]
        spline = make_interp_spline(s, pts[a:b + 1], k=5,
                                    bc_type=(start_bc, [(2, zero), (3, zero)]), axis=0)
        seg = Segment(j, a, b, spline, float(s[-1]), start_turn, turning.get(b, False))
        tangent = spline(seg.length, 1)
        segments.append(seg)
    return segments


# ------------------------------------------------------- linear constraints
@dataclass
class Rows:
    """The timing constraints at N path points, linear in (u, x).

    Row r at point n reads lo[r] <= A[n, r] u + B[n, r] x + C[n, r] <= hi[r],
    with u = s-ddot (m/s^2) and x = s-dot^2 (m^2/s^2).

    Attributes
    ----------
    A, B, C : ndarray, shape (N, R)
        Tension rows in N, winch-acceleration rows in rad/s^2 at the motor.
    lo, hi : ndarray, shape (R,)
        Bounds (+-inf where there is none).
    labels : list of str
        What each row is, e.g. ``"tension of cable 3"``.
    units : list of str
    xmax : ndarray, shape (N,)
        Winch-speed bound on x, m^2/s^2 (inf without a speed limit).
    xmax_winch : ndarray of int, shape (N,)
        Pair (0, 1, 2) whose speed sets ``xmax``.
    speed_limit : float or None
        The motor speed limit used, rad/s.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    labels: list
    units: list
    xmax: np.ndarray
    xmax_winch: np.ndarray
    speed_limit: Optional[float] = None

    def values(self, u, x):
        """Row values at every point for (u, x) of shape (N,): (N, R)."""
        return self.A * np.asarray(u)[:, None] + self.B * np.asarray(x)[:, None] + self.C


def tension_matrix(robot, p) -> np.ndarray:
    """L(p): cable tensions per unit of pdd - g, so tau = L (pdd - g).

    Parameters
    ----------
    robot : Robot
    p : array_like, shape (N, 3)
        Positions, m.

    Returns
    -------
    ndarray, shape (N, 6, 3)
        kg (N per m/s^2).
    """
    p = np.atleast_2d(np.asarray(p, dtype=float))
    g = np.array([0.0, 0.0, -robot.gravity])
    cols = [evaluate_rows(robot, p, np.broadcast_to(g + e, p.shape)).tensions.T
            for e in np.eye(3)]
    return np.stack(cols, axis=2)


def _tension_sets(robot, p) -> list:
    """The tension matrices the timing must keep within the limits:
    [(L (N, 6, 3), bounds tau_min, bounds tau_max)].

    Without an uncertainty set, L(p) itself.  With one, its mass and CoM
    errors in linear rows (TOPP-RA's constraints are linear in the timing):
    the CoM at the eight corners c0 + r (+-1, +-1, +-1) of the cube around
    the ball |c - c0| <= r, the least mass m (1 - a) against tau_min and the
    greatest m (1 + a) against tau_max.  Every tension is linear in the CoM,
    so the cube's corners bound it over the cube: conservative by at most
    sqrt(3) in the CoM's share, exact in the mass.
    """
    unc = robot.uncertainty
    if unc is None or not (unc.mass or unc.com_offset):
        return [(tension_matrix(robot, p), True, True)]
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) \
        if unc.com_offset else np.zeros((1, 3))
    out = []
    for c in corners:
        shifted = copy.copy(robot)
        shifted.com_offset = robot.com_offset + unc.com_offset * c
        shifted.uncertainty = None
        L = tension_matrix(shifted, p)
        out += [((1.0 - unc.mass) * L, True, False), ((1.0 + unc.mass) * L, False, True)]
    return out


def path_rows(robot, p, d1, d2, mu: float = 0.0) -> Rows:
    """The tension and winch rows along a path, limits tightened by ``mu``.

    Parameters
    ----------
    robot : Robot
    p, d1, d2 : ndarray, shape (N, 3)
        p(s), p'(s), p''(s) at N path points (m, -, 1/m).
    mu : float
        Margin: tension bounds move inwards by mu m g / 3 (N), the winch
        speed and acceleration limits shrink by the factor 1 - mu.

    Returns
    -------
    Rows
    """
    g = np.array([0.0, 0.0, -robot.gravity])
    delta = mu * robot.mass * robot.gravity / 3
    tension, speed, accel = (CONSTRAINTS[k] for k in
                             ("tension", "winch_speed", "winch_acceleration"))
    t_lo, t_hi = tension.limit(robot)
    A, B, C, lo, hi = [], [], [], [], []
    for L, low, high in _tension_sets(robot, p):
        A.append(np.einsum("nij,nj->ni", L, d1))
        B.append(np.einsum("nij,nj->ni", L, d2))
        C.append(np.einsum("nij,j->ni", L, -g))
        lo.append(np.full(6, t_lo + delta if low else -np.inf))
        hi.append(np.full(6, t_hi - delta if high else np.inf))
    labels = [f"tension of cable {i + 1}" for i in range(6)] * len(A)
    units = [tension.unit] * len(labels)
    n = len(p)
    xmax, xarg, vlim = np.full(n, np.inf), np.zeros(n, dtype=int), None
    max_speed, max_acceleration = speed.limit(robot), accel.limit(robot)
    if max_speed is not None or max_acceleration is not None:
        scale = motor_scale(robot.winch)
        u = robot.astar[None, :, :] - p[:, None, :]
        rho = np.linalg.norm(u, axis=2)
        e = u / rho[..., None]
        ep = np.einsum("nkc,nc->nk", e, d1)
        if max_acceleration is not None:
            epp = np.einsum("nkc,nc->nk", e, d2)
            perp2 = np.einsum("nc,nc->n", d1, d1)[:, None] - ep ** 2
            amax = max_acceleration * (1 - mu)
            A.append(-scale * ep)
            B.append(scale * (perp2 / rho - epp))
            C.append(np.zeros_like(ep))
            lo.append(np.full(3, -amax))
            hi.append(np.full(3, amax))
            labels += [f"acceleration of winch {nm}" for nm in PAIR_NAMES]
            units += [accel.unit] * 3
        if max_speed is not None:
            vlim = max_speed * (1 - mu)
            with np.errstate(divide="ignore"):
                per = (vlim / (scale * np.abs(ep))) ** 2
            xarg = np.argmin(per, axis=1)
            xmax = per[np.arange(n), xarg]
    return Rows(np.hstack(A), np.hstack(B), np.hstack(C), np.concatenate(lo),
                np.concatenate(hi), labels, units, xmax, xarg, vlim)


# ------------------------------------------------------------- toppra glue
@contextlib.contextmanager
def _quiet_toppra():
    """Silence toppra's warnings for the duration (failures are diagnosed here)."""
    log = logging.getLogger("toppra")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            # toppra 0.6 calls the deprecated Logger.warn when a set is empty.
            warnings.simplefilter("ignore", DeprecationWarning)
            yield
    finally:
        log.setLevel(level)


def _toppra_classes():
    """Import toppra lazily (it pulls in matplotlib) and build the adapters."""
    from toppra.constraint import (DiscretizationType, LinearConstraint,
                                   canlinear_colloc_to_interpolate)
    from toppra.interpolator import AbstractGeometricPath

    class ToppraPath(AbstractGeometricPath):
        """A :class:`Segment` as toppra's geometric path (dof 3)."""

        def __init__(self, segment):
            self.segment = segment

        def __call__(self, s, order=0):
            scalar = np.ndim(s) == 0
            out = self.segment.spline(np.clip(s, 0.0, self.segment.length), order)
            return out.reshape(3) if scalar else out

        @property
        def dof(self):
            return 3

        @property
        def path_interval(self):
            return np.array([0.0, self.segment.length])

        def get_duration(self):          # older solver wrappers ask for it
            return self.segment.length

    class CableConstraint(LinearConstraint):
        """Tension and winch-acceleration rows (canonical a u + b x + c = v,
        F v <= g, F constant) and the winch-speed bound on x."""

        def __init__(self, robot, mu):
            super().__init__()
            self.robot, self.mu, self.dof = robot, mu, 3
            self.identical = True
            self.set_discretization_type(DiscretizationType.Interpolation)
            self._format_string = f"    cable tensions and winch limits, margin {mu:g}\n"

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            s = np.asarray(gridpoints, dtype=float)
            p, d1, d2 = path(s, 0), path(s, 1), path(s, 2)
            rows = path_rows(self.robot, p, d1, d2, self.mu)
            # Rows scaled to order one; infinite bounds dropped.
            scale = np.maximum(np.maximum(np.abs(np.where(np.isfinite(rows.hi), rows.hi, 0)),
                                          np.abs(np.where(np.isfinite(rows.lo), rows.lo, 0))),
                               1e-3)
            a, b, c = rows.A / scale, rows.B / scale, rows.C / scale
            m = a.shape[1]
            up, down = np.isfinite(rows.hi), np.isfinite(rows.lo)
            F = np.vstack([np.eye(m)[up], -np.eye(m)[down]])
            g = np.concatenate([rows.hi[up] / scale[up], -rows.lo[down] / scale[down]])
            xmax = np.minimum(rows.xmax, 1e8)
            xbound = np.column_stack([np.zeros_like(xmax), xmax])
            # NB: toppra's solvers read (a, b, c, F, g, ubound, xbound);
            # canlinear_colloc_to_interpolate names its 6th and 7th
            # arguments the other way round but passes them through in order.
            return canlinear_colloc_to_interpolate(a, b, c, F, g, None, xbound, s,
                                                   identical=True)

    return ToppraPath, CableConstraint


def _grid(segment) -> np.ndarray:
    n = int(np.clip(np.ceil(segment.length / GRID_STEP), GRID_MIN, GRID_MAX))
    return np.linspace(0.0, segment.length, n + 1)


@dataclass
class SegmentTiming:
    """TOPP-RA's timing of one segment: s-dot on a grid of s.

    Attributes
    ----------
    grid : ndarray, shape (M,)
        s, m.
    sd : ndarray, shape (M,)
        s-dot, m/s; zero at both ends.
    duration : float
        s.
    """

    grid: np.ndarray
    sd: np.ndarray
    duration: float

    @property
    def dt(self) -> np.ndarray:
        """Time of each grid interval, s, shape (M - 1,)."""
        return 2 * np.diff(self.grid) / (self.sd[1:] + self.sd[:-1])

    @property
    def u(self) -> np.ndarray:
        """s-ddot on each grid interval (constant there), m/s^2, shape (M - 1,)."""
        return np.diff(self.sd ** 2) / (2 * np.diff(self.grid))


def time_segment(robot, segment, mu: float = 0.0):
    """Time one segment from rest (zero path speed) to zero path speed.

    Parameters
    ----------
    robot : Robot
    segment : Segment
    mu : float
        Margin on the limits (see :func:`path_rows`).

    Returns
    -------
    SegmentTiming or None
        None when TOPP-RA finds no timing.
    toppra.algorithm.TOPPRA
        The instance (its sets serve the diagnosis).
    """
    import toppra.algorithm as algo
    ToppraPath, CableConstraint = _toppra_classes()
    grid = _grid(segment)
    with _quiet_toppra():
        inst = algo.TOPPRA([CableConstraint(robot, mu)], ToppraPath(segment), gridpoints=grid,
                           solver_wrapper="seidel")
        _, sd, _ = inst.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        return None, inst
    sd = np.asarray(sd, dtype=float).copy()
    sd[0] = sd[-1] = 0.0
    if np.any(sd[1:-1] <= 0):
        return None, inst
    timing = SegmentTiming(grid, sd, 0.0)
    timing.duration = float(np.sum(timing.dt))
    return timing, inst


class ToppraTrajectory(Trajectory):
    """TOPP-RA's own timing of one segment, unsmoothed (for comparison).

    s(t) is piecewise quadratic (s-ddot piecewise constant), so the
    acceleration, and with it every tension, jumps at the grid points.

    Parameters
    ----------
    segment : Segment
    timing : SegmentTiming
    speed : float
        Play it ``speed`` times faster (duration / speed), for the brute-force
        optimality checks; 1 for TOPP-RA's timing itself.
    """

    def __init__(self, segment, timing, speed: float = 1.0):
        self.segment, self.timing, self.speed = segment, timing, float(speed)
        self._t = np.concatenate([[0.0], np.cumsum(timing.dt)]) / self.speed
        super().__init__(self._t[-1], self._eval)

    def _eval(self, t):
        tm, c = self.timing, self.speed
        k = np.clip(np.searchsorted(self._t, t, side="right") - 1, 0, len(tm.u) - 1)
        tau = (t - self._t[k]) * c
        u, sd0 = tm.u[k], tm.sd[k]
        s = tm.grid[k] + sd0 * tau + 0.5 * u * tau ** 2
        sd, sdd = (sd0 + u * tau) * c, u * c ** 2
        p, d1, d2, d3 = self.segment.derivatives(s)
        v = d1 * sd[:, None]
        a = d1 * sdd[:, None] + d2 * (sd ** 2)[:, None]
        j = 3 * d2 * (sd * sdd)[:, None] + d3 * (sd ** 3)[:, None]
        return p, v, a, j


# --------------------------------------------------------------- diagnosis
def _fmt(p) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in np.asarray(p, dtype=float)) + "]"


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


def diagnose(robot, segment, inst, mu: float = 0.0) -> str:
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
    mu : float
        The margin it ran with.

    Returns
    -------
    str
        One paragraph for :attr:`planner.solve.Result.message`: the segment,
        the place, the constraints and cables that bind.
    """
    grid = inst.gridpoints
    n = len(grid) - 1
    with _quiet_toppra():
        K = np.array(inst.compute_controllable_sets(0.0, 0.0), dtype=float)
        L = np.array(inst.compute_reachable_sets(0.0, 0.0), dtype=float)
        X = np.array(inst.problem_data.X, dtype=float)
    p, d1, d2 = (segment.spline(grid, k) for k in range(3))
    rows = path_rows(robot, p, d1, d2, mu)
    origin = f"{'the turn at' if segment.start_turn else 'rest at'} waypoint {segment.first}"
    goal = f"waypoint {segment.last} {_fmt(p[-1])}"
    head = f"{segment.label()} cannot be timed"

    def where(k):
        return f"p = {_fmt(p[k])} ({100 * grid[k] / grid[-1]:.0f}% of the way)"

    sd = inst.problem_data.sd_vec
    if sd is not None and np.all(np.isfinite(sd)) and np.any(np.asarray(sd)[1:-1] <= 0):
        k = int(np.flatnonzero(np.asarray(sd)[1:-1] <= 0)[0]) + 1
        return (f"{head}: the fastest timing comes to a standstill at {where(k)}, inside the "
                "segment (the limits leave no path speed there); make it a stop or move it")
    nan_x = np.flatnonzero(np.isnan(X).any(axis=1))
    if nan_x.size:
        k = int(nan_x[0])
        return (f"{head}: at {where(k)} no acceleration along the path keeps every cable "
                f"within its limits at any speed ({_conflict_at_zero_speed(rows, k, robot)})")
    nan_k = np.flatnonzero(np.isnan(K).any(axis=1))
    nan_l = np.flatnonzero(np.isnan(L).any(axis=1))
    k_valid = int(nan_k.max()) + 1 if nan_k.size else 0          # K valid on [k_valid, n]
    l_valid = int(nan_l.min()) - 1 if nan_l.size else n          # L valid on [0, l_valid]

    # The furthest the swing can stop: the last s whose reachable set holds x = 0.
    tol = 1e-9 + 1e-6 * np.nanmax(np.abs(L[:l_valid + 1]))
    stoppable = np.flatnonzero(L[:l_valid + 1, 0] <= tol)
    reach = int(stoppable.max()) if stoppable.size else 0
    if reach > 0:
        text = (f"{head}: {goal} lies beyond the reach of the swing from {origin}; along "
                f"this path the platform can come to a stop no further than {where(reach)}")
    else:
        text = (f"{head}: from {origin} the platform cannot come to a stop anywhere along "
                "this path")
    if nan_l.size and l_valid > reach + 2:
        text += f" and gets no further than {where(l_valid)} at all"

    gap = None
    for k in range(k_valid, l_valid + 1):
        if L[k, 1] < K[k, 0] * (1 - 1e-6) - 1e-12 or L[k, 0] > K[k, 1] * (1 + 1e-6) + 1e-12:
            gap = k
            break
    if gap is None:
        gap = k_valid - 1 if nan_k.size else min(l_valid + 1, n)
    gap = int(np.clip(gap, 0, n - 1))

    def forward_binding(k):
        """What limits the fastest profile from the start at grid point k."""
        if k + 1 <= l_valid and np.all(np.isfinite(L[k:k + 2, 1])):
            u = (L[k + 1, 1] - L[k, 1]) / (2 * (grid[k + 1] - grid[k]))
            return _binding(rows, k, u, L[k, 1], robot)
        return None

    def backward_binding(k):
        """What limits the slowest profile that still stops at the end, at k."""
        k = max(k, k_valid)
        if k + 1 <= n and np.all(np.isfinite(K[k:k + 2, 0])):
            u = (K[k + 1, 0] - K[k, 0]) / (2 * (grid[k + 1] - grid[k]))
            return _binding(rows, min(k, n - 1), u, K[k, 0], robot)
        return None

    def fastest_binding(k):
        """What sets the largest admissible path speed at k."""
        u, x = inst.solver_wrapper.solve_stagewise_optim(
            k, None, np.array([0.0, -1.0]), np.nan, np.nan, np.nan, np.nan)[:2]
        if not np.isfinite(x):
            return None
        if rows.speed_limit is not None and x >= rows.xmax[k] * (1 - 1e-6):
            return _describe_rows(rows, [(0.0, -1, "speed")], k, robot)
        return _binding(rows, k, u, x, robot)

    if nan_k.size and gap == k_valid - 1:
        vmax = np.sqrt(max(X[gap, 1], 0.0))
        detail = (f"to stop at {goal} it would have to pass {where(gap)} faster than "
                  f"{vmax:.3g} m/s, which {fastest_binding(gap) or 'the limits'} forbids")
    elif gap == 0 and L[0, 1] <= tol:
        detail = (f"to stop at {goal} it would have to leave waypoint {segment.first} at "
                  f"{np.sqrt(max(K[0, 0], 0.0)):.3g} m/s along the path instead of from zero "
                  "speed")
    elif L[gap, 0] > K[gap, 1]:
        detail = (f"at {where(gap)} it moves at least {np.sqrt(max(L[gap, 0], 0.0)):.3g} m/s "
                  f"but stopping at {goal} allows at most {np.sqrt(max(K[gap, 1], 0.0)):.3g} m/s")
    else:
        detail = (f"at {where(gap)} it moves at most {np.sqrt(max(L[gap, 1], 0.0)):.3g} m/s "
                  f"but stopping at {goal} needs at least {np.sqrt(max(K[gap, 0], 0.0)):.3g} m/s")
    kf = int(np.clip(gap - 1, 0, max(l_valid - 1, 0)))
    limits = []
    fwd, bwd = forward_binding(kf), backward_binding(gap)
    if fwd:
        limits.append(f"speeding up is limited by {fwd}")
    if bwd:
        limits.append(f"slowing down by {bwd}")
    return text + "; " + detail + (f" ({', '.join(limits)})" if limits else "")


def position_violation(robot, segments) -> Optional[str]:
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
        for name in _POSITION_CONSTRAINTS:
            c = report.constraints.get(name)
            if c is not None and not c.satisfied:
                return (f"{seg.label()} breaks the {name} constraint at {c.where}, at "
                        f"p = {_fmt(p[c.index])} ({100 * s[c.index] / seg.length:.0f}% along "
                        f"it): worst margin {c.margin:.4g} {c.unit}; no timing can fix a "
                        "position constraint, move the waypoints")
    return None


# --------------------------------------------------------------- smoothing
class SmoothRun(Trajectory):
    """A run of segments joined by turning points, from rest to rest, timed
    by TOPP-RA and smoothed by a triangle kernel in time.

    Parameters
    ----------
    segments : list of Segment
        Consecutive segments; all joints are turning points.
    timings : list of SegmentTiming
        TOPP-RA's timing of each.
    h : float
        Half-width of the triangle kernel, s; the run lasts sum of the
        timings' durations + 2 h.

    Notes
    -----
    sigma*(t) is the signed path coordinate of the TOPP-RA profile: on
    segment k, s_k = eps_k (sigma - o_k) with eps_k = (-1)^k and o_k the
    value of sigma where segment k starts.  The smoothed
    sigma_h = (P2(t + h) - 2 P2(t) + P2(t - h)) / h^2, P2 the second
    antiderivative of sigma*, and its derivatives follow the same way from
    P1, sigma* and sigma*'.  Turn k happens where sigma_h' = 0; the
    correction sum_k Delta_k phi_k (smoothstep7 hats on the turn times) sets
    sigma there to o_k exactly.
    """

    def __init__(self, segments, timings, h: float):
        self.segments, self.timings, self.h = list(segments), list(timings), float(h)
        m = len(self.segments)
        self.eps = np.array([(-1.0) ** k for k in range(m)])
        self.offsets = np.concatenate([[0.0], np.cumsum(self.eps * [s.length for s in segments])])
        breaks, coefs = [], []
        t0 = 0.0
        for k, tm in enumerate(timings):
            dt = tm.dt
            t = t0 + np.concatenate([[0.0], np.cumsum(dt)])
            e, o = self.eps[k], self.offsets[k]
            coefs.append(np.vstack([e * tm.u / 2, e * tm.sd[:-1], o + e * tm.grid[:-1]]))
            breaks.append(t[:-1])
            t0 = t[-1]
        self.toppra_duration = t0
        self.joints = np.concatenate([[0.0], np.cumsum([tm.duration for tm in timings])])
        pad = 4 * self.h
        c = np.hstack([np.array([[0.0], [0.0], [0.0]])] + coefs + [np.array([[0.0], [0.0], [self.offsets[-1]]])])
        x = np.concatenate([[-pad], np.concatenate(breaks), [t0, t0 + pad]])
        keep = np.concatenate([[True], np.diff(x) > 0])
        # Zero-length intervals (none in practice) would break PPoly.
        x, c = x[keep], c[:, keep[:-1]]
        self._sig = PPoly(c, x, extrapolate=True)
        self._sig_d = self._sig.derivative(1)
        self._p1 = self._sig.antiderivative(1)
        self._p2 = self._sig.antiderivative(2)
        self.corrections = np.zeros(m + 1)
        self.knots = np.concatenate([[0.0], self.joints[1:-1] + self.h, [t0 + 2 * self.h]])
        super().__init__(t0 + 2 * self.h, self._eval)
        self._place_turns()

    # smoothed sigma before the turn correction, on the run's own clock
    def _smoothed(self, t):
        t = np.asarray(t, dtype=float) - self.h           # the kernel's centre on sigma*'s clock
        h, h2 = self.h, self.h ** 2
        out = []
        for f in (self._p2, self._p1, self._sig, self._sig_d):
            out.append((f(t + h) - 2 * f(t) + f(t - h)) / h2)
        # Where the window lies wholly outside sigma*'s span the result is
        # exactly the end value: snap away the round-off.
        before, after = t + h <= 0.0, t - h >= self.toppra_duration
        for k, val in enumerate((self.offsets[0], self.offsets[-1])):
            sel = before if k == 0 else after
            out[0][sel] = val
            for d in out[1:]:
                d[sel] = 0.0
        return out

    def _place_turns(self):
        """Find each turn (sigma_h' = 0) and the correction that puts it on o_k.

        On sigma*'s clock the kernel at turn k's joint time +- h averages
        sigma*' over a window on one side of the joint only (every segment
        lasts at least 2 h), where it has the sign of that side: a bracket.
        """
        from scipy.optimize import brentq
        m = len(self.segments)

        def speed(t):
            return float(self._smoothed(np.array([t]))[1][0])

        for k in range(1, m):
            tj = self.joints[k] + self.h
            lo, hi = tj - self.h, tj + self.h
            if speed(lo) * speed(hi) >= 0:
                raise RuntimeError(f"turn {k}: no sign change of the path speed in "
                                   f"[{lo:.6g}, {hi:.6g}] s (a segment shorter than 2 h?)")
            self.knots[k] = brentq(speed, lo, hi, xtol=1e-13, rtol=1e-15, maxiter=200)
        for k in range(1, m):
            self.corrections[k] = self.offsets[k] - float(self._smoothed(np.array([self.knots[k]]))[0][0])

    def _correction(self, t):
        """sum_k Delta_k phi_k(t) and its three derivatives, each (N,)."""
        knots, delta = self.knots, self.corrections
        j = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2)
        t0, t1 = knots[j], knots[j + 1]
        width = t1 - t0
        x = (t - t0) / width
        s0, s1, s2, s3 = smoothstep7(x)
        d = delta[j + 1] - delta[j]
        return (delta[j] + d * s0, d * s1 / width, d * s2 / width ** 2, d * s3 / width ** 3)

    def signed(self, t):
        """sigma and its first three time derivatives at times t (s, shape (N,))."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        base = self._smoothed(t)
        corr = self._correction(t)
        return [b + c for b, c in zip(base, corr)]

    def _eval(self, t):
        sig, sd, sdd, sddd = self.signed(t)
        seg = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.segments) - 1)
        out = [np.empty((len(t), 3)) for _ in range(4)]
        for k in np.unique(seg):
            sel = seg == k
            e, o = self.eps[k], self.offsets[k]
            s = e * (sig[sel] - o)
            v, a, j = e * sd[sel], e * sdd[sel], e * sddd[sel]
            p, d1, d2, d3 = self.segments[k].derivatives(s)
            out[0][sel] = p
            out[1][sel] = d1 * v[:, None]
            out[2][sel] = d1 * a[:, None] + d2 * (v ** 2)[:, None]
            out[3][sel] = (d1 * j[:, None] + 3 * d2 * (v * a)[:, None]
                           + d3 * (v ** 3)[:, None])
        return tuple(out)


def _runs(segments) -> list:
    """Group segment indices into runs (split at the rests)."""
    runs, current = [], []
    for seg in segments:
        current.append(seg.index)
        if not seg.end_turn:
            runs.append(current)
            current = []
    return runs


def _jerk_bound_h(robot, timings, segments) -> float:
    """A half-width that keeps the smoothing's jerk within the winch limit.

    With the triangle kernel the path jerk is about the jump of s-ddot over
    h; through the winch it is at most |p'| motor_scale times that.
    """
    max_jerk = CONSTRAINTS["winch_jerk"].limit(robot)
    if max_jerk is None:
        return 0.0
    worst = 0.0
    for seg, tm in zip(segments, timings):
        u = tm.u
        jumps = np.abs(np.diff(np.concatenate([[0.0], u, [0.0]])))
        speed = np.max(np.linalg.norm(seg.spline(tm.grid, 1), axis=1))
        worst = max(worst, float(np.max(jumps)) * speed)
    return worst * motor_scale(robot.winch) / max_jerk


# ---------------------------------------------------------------- planner
def _field(spec, name, default=None):
    if isinstance(spec, dict):
        return spec.get(name, default)
    return getattr(spec, name, default)


def plan_path(robot, spec, rate: float = 1000.0, progress: bool = False):
    """Plan ``type: path``: the time-optimal timing of a smooth path through
    the waypoints, smoothed to continuous acceleration and verified.

    Parameters
    ----------
    robot : Robot
    spec : planner.schema.PathSpec or dict
        ``waypoints`` (n, 3) in m, n >= 2, and ``stops`` (waypoint indices
        reached with zero velocity; the first and last always are).
    rate : float
        Verification rate, Hz (the export rate).
    progress : bool
        Show a progress bar over the tries.

    Returns
    -------
    planner.solve.Result
        ``trajectory`` starts and ends at rest at the first and last
        waypoint and passes every stop with zero velocity (with zero
        acceleration too where the stop is inside the static workspace).
        ``details`` holds ``duration`` (s), ``toppra_duration`` (s, the
        time-optimal timing with the exact limits, before smoothing),
        ``slowdown`` (duration / toppra_duration), ``margin``,
        ``smoothing_half_width`` (s), ``segments`` (per segment: waypoints,
        length in m, end kind, toppra duration in s), ``tries`` and
        ``solve_time`` (s).
    """

    clock = time.perf_counter()
    waypoints = np.asarray(_field(spec, "waypoints"), dtype=float).reshape(-1, 3)
    stops = list(_field(spec, "stops", []) or [])
    details = {"waypoints": len(waypoints)}
    n = len(waypoints)
    for k in (0, n - 1):
        if not in_static_workspace(robot, waypoints[k], limit(robot, "tension")[0])[0]:
            return Result(False, None, None,
                          f"waypoint {k} {_fmt(waypoints[k])} is where the platform "
                          f"{'starts' if k == 0 else 'ends'} at rest, so it must lie inside the "
                          "static workspace with every tension >= the minimum", details)
    try:
        segments = build_segments(robot, waypoints, stops)
    except ValueError as exc:
        return Result(False, None, None, str(exc), details)
    details["segments"] = [{"waypoints": [s.first, s.last], "length": s.length,
                            "end": "turn" if s.end_turn else "rest"} for s in segments]
    bad = position_violation(robot, segments)
    if bad is not None:
        details["solve_time"] = time.perf_counter() - clock
        return Result(False, None, None, bad, details)

    # The time-optimal timing with the exact limits: the reference duration.
    exact = []
    for seg in segments:
        timing, inst = time_segment(robot, seg, 0.0)
        if timing is None:
            details["solve_time"] = time.perf_counter() - clock
            return Result(False, None, None, diagnose(robot, seg, inst, 0.0), details)
        exact.append(timing)
        details["segments"][seg.index]["toppra_duration"] = timing.duration
    toppra_duration = float(sum(t.duration for t in exact))
    details["toppra_duration"] = toppra_duration

    runs = _runs(segments)
    cache = {0.0: exact}

    def timings_for(mu):
        if mu not in cache:
            found = [time_segment(robot, seg, mu)[0] for seg in segments]
            cache[mu] = None if any(t is None for t in found) else found
        return cache[mu]

    def build(timings, h):
        pieces = []
        for run in runs:
            hk = min(h, min(timings[k].duration for k in run) / 4)
            pieces.append(SmoothRun([segments[k] for k in run], [timings[k] for k in run], hk))
        return Piecewise(pieces) if len(pieces) > 1 else pieces[0]

    fine_rate = FINE_FACTOR * rate
    mu, mu_ok, mu_bad = MARGINS[0], None, None
    h = report = trajectory = None
    failed, between, attempt = [], False, 0
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=MAX_TRIES, desc="path timing", unit="try", leave=False)
    while attempt < MAX_TRIES:
        attempt += 1
        if bar is not None:
            bar.update(1)
        timings = timings_for(mu)
        if timings is None:
            # No timing with this margin (the path is only just feasible): go
            # back towards the last margin that had one (or towards none).
            mu_bad = mu
            if mu_ok is None:
                mu = mu / 3 if mu > 1e-4 else 0.0          # mu = 0: the exact timing
                continue
            if mu - mu_ok > 1e-4:
                mu = 0.5 * (mu_ok + mu)
                continue
            break
        mu_ok = mu
        if h is None:
            h = max(SMOOTH_H, _jerk_bound_h(robot, timings, segments))
        trajectory = build(timings, h)
        report = check(robot, trajectory, rate)
        failed, between = report.violations, False
        if not failed:
            # Also between the output samples: the controller interpolates them.
            failed, between = check(robot, trajectory, fine_rate).violations, True
            if not failed:
                break
        changed = False
        jerk = [c for c in failed if c.name == "winch_jerk"]
        if jerk and h < SMOOTH_H_MAX:
            max_jerk = CONSTRAINTS["winch_jerk"].limit(robot)
            h = min(SMOOTH_H_MAX, h * 1.15 * (max_jerk - jerk[0].margin) / max_jerk)
            changed = True
        if any(c.name != "winch_jerk" for c in failed):
            bigger = [m for m in MARGINS if m > mu]
            nxt = bigger[0] if bigger else None
            if mu_bad is not None:
                nxt = 0.5 * (mu + mu_bad) if mu_bad - mu > 1e-4 else None
            if nxt is not None:
                mu, changed = nxt, True
        if not changed:
            break
    if bar is not None:
        bar.close()
    details["tries"] = attempt
    details["solve_time"] = time.perf_counter() - clock
    pieces = trajectory.pieces if isinstance(trajectory, Piecewise) else [trajectory]
    h = max(piece.h for piece in pieces)
    details.update(duration=trajectory.duration, slowdown=trajectory.duration / toppra_duration,
                   margin=mu_ok, smoothing_half_width=h)
    stop_text = (", ".join(f"{s.last} ({'turn' if s.end_turn else 'rest'})" for s in segments[:-1])
                 or "none between the ends")
    if failed:
        where = f" between the output samples (checked at {fine_rate:g} Hz)" if between else ""
        return Result(False, trajectory, report,
                      f"after {attempt} tries (margin {mu_ok:g}, smoothing half-width "
                      f"{h * 1e3:.1f} ms) the smoothed timing of the path still breaks a "
                      f"limit{where}: {failed[0].describe()}", details)
    mu = mu_ok
    message = (f"path through {n} waypoints in {len(segments)} segment(s), stops at waypoints "
               f"{stop_text}: duration {trajectory.duration:.4f} s, {100 * (details['slowdown'] - 1):.2f}% "
               f"over the time-optimal {toppra_duration:.4f} s of TOPP-RA (C2 smoothing, "
               f"half-width {h * 1e3:.1f} ms, margin {mu:g})")
    return Result(True, trajectory, report, message, details)
