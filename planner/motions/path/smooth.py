"""TOPP-RA's timing smoothed to continuous jerk: along a run of segments
between two rests, the signed path coordinate convolved in time with a
triangle kernel of half-width h, and a C3 correction that puts every
turning point back on its waypoint (:mod:`planner.motions.path`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import PPoly
from scipy.optimize import brentq

from ...feasibility.constraints import CONSTRAINTS
from ...feasibility.trajectory import Trajectory
from ...robot.winch import motor_scale
from ..transitions import smoothstep7

if TYPE_CHECKING:
    from ...robot.robot import Robot
    from .geometry import Segment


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

    Attributes
    ----------
    stop_times : ndarray, shape (len(segments) - 1,)
        The turns, s (where the path speed is zero on a waypoint).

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

    def __init__(self, segments: list[Segment], timings: list, h: float):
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
        c = np.hstack([np.array([[0.0], [0.0], [0.0]])] + coefs
                      + [np.array([[0.0], [0.0], [self.offsets[-1]]])])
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
        self.stop_times = self.knots[1:-1].copy()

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
            smoothed = float(self._smoothed(np.array([self.knots[k]]))[0][0])
            self.corrections[k] = self.offsets[k] - smoothed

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

    def signed(self, t: ArrayLike) -> list:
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


def runs(segments: list[Segment]) -> list:
    """Group segment indices into runs (split at the rests)."""
    runs, current = [], []
    for seg in segments:
        current.append(seg.index)
        if not seg.end_turn:
            runs.append(current)
            current = []
    return runs


def jerk_bound_h(robot: Robot, timings: list, segments: list[Segment]) -> float:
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
    assert robot.winch is not None              # a winch-jerk limit needs a winch
    return worst * motor_scale(robot.winch) / max_jerk
