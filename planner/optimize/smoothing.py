"""Smoothing a motion so that its stretch-compensated command is playable.

Every planner returns a C2 motion whose jerk may jump (Ruckig moves,
piecewise-constant jerk of the transcriptions, TOPP-RA's smoothed paths).
On elastic cables that is not enough (:mod:`planner.robot.elastic`): the tensions
then have kinks, the stretch fed forward inherits them, and the winch would
be commanded a jump of speed at every jerk jump.

:func:`smooth` convolves the motion with a triangular kernel of width
w = 2 h, the convolution of two moving averages of length h:

    p_s(t) = int_0^{2h} k(s) p(t - s) ds,   k = box_h * box_h.

Derivatives commute with the convolution, and each moving average adds one
order of smoothness: the jerk of p_s is C1 and its snap is continuous and
piecewise linear, its crackle bounded by 4 max|jerk| / h^2.  With
h = 2 pi / omega_ax, one period of the bounce mode
(:func:`planner.robot.elastic.smoothing_width`), each moving average is also the
classic input shaper of that mode: its transfer function
sin(omega h / 2) / (omega h / 2) vanishes at omega_ax, so the smoothed
motion does not excite the undamped bounce mode at all (residual vibration
zero, and zero slope of it in omega: a "ZVD"-like robust shaper).

What the convolution keeps and changes:

- a motion at rest before 0 and after T becomes one at rest before 0 and
  after T + 2 h (the trajectory is longer by w);
- since box_h f (t) = (F(t) - F(t - h)) / h, the smoothed acceleration and
  jerk are exact second differences, a_s = (p(t) - 2 p(t - h) + p(t - 2h)) /
  h^2 and j_s = (v(t) - 2 v(t - h) + v(t - 2 h)) / h^2, and so are position
  and velocity, of the second and first antiderivatives P2, P1 of p:
  p_s = (P2(t) - 2 P2(t - h) + P2(t - 2 h)) / h^2, v_s the same of P1.
  A motion of piecewise-constant jerk (the transcriptions',
  :class:`~planner.optimize.transcription.JerkTrajectory`, and an online
  run of them, :class:`planner.online.run.RunMotion`) has them in closed
  form (``has_integrals``, :meth:`~planner.feasibility.trajectory.Trajectory.integrals`):
  its p_s, v_s, a_s, j_s are exact, three evaluations of the base a sample.
  Of any other motion, p_s and v_s (= (box_h p (t) - box_h p (t - h)) / h)
  are computed by composite Gauss-Legendre quadrature on the two halves
  of the kernel (:data:`PANELS` panels of :data:`NODES` nodes each).  The
  base's jerk jumps inside the window, so one panel of 8 nodes leaves p_s
  and v_s off the exact a_s, and the platform, which follows p_s, off the
  tension of the stretch fed forward for a_s (m times the error of
  (p_s)''); 8 panels bring that error under 0.01 m/s^2 (docs/theory.md,
  "Elastic cables");
- the tensions (affine in the acceleration at a given position) are
  averaged over the window, so the rigid tension margin can shrink a little
  where the motion rides tau_min: :func:`planner.solve.solve` verifies the
  smoothed motion and re-plans with a tension back-off when it must;
- a stop (``base.stop_times``: a target reached with zero velocity but
  not zero acceleration, a path's turn or rest) is moved.  With the base
  p(t0 + u) = p0 + a u^2 / 2 + j_+- u^3 / 6 about a stop at t0 (the jerk
  may jump there), and the kernel symmetric about its centre h with second
  moment h^2 / 6,

      p_s(t0 + h + tau) = p0 + a (tau^2 + h^2 / 6) / 2 + O(j h^3),
      v_s(t0 + h + tau) = a tau + (j_+ + j_-) (h^2 / 24) + O(j tau^2),

  so the smoothed motion passes the stop a h^2 / 12 away (1.2 mm for
  a = 90 m/s^2, h = 12.6 ms), and where the jerk jumps not quite at rest.
  A motion whose jerks about the stop are opposite, j_- = -j_+, is
  time-symmetric there to third order and passes it at rest: the
  point-to-point program asks that of its targets
  (:func:`planner.motions.point_to_point.program.balance_stop_jerks`), so
  that the correction below mostly has the position to put back;

:class:`StopCorrection` puts each stop back: a C4 correction c(t), zero
with its first four derivatives at both ends, that adds
c(t_k) = p(t0_k) - p_s(t_k) (the base's ``stop_points`` where it has them
in place of p(t0_k)) and c'(t_k) = v(t0_k) - v_s(t_k) at each
t_k, the time within h / 2 of t0_k + h where the convolution is slowest.
Between two consecutive knots (0, the midpoints and the t_k in turn, the
end; c is zero at the midpoints) it is the degree-9 Hermite interpolant of
those values and slopes with zero second to fourth derivatives at the
knots (:data:`STEP`, :data:`SLOPE`), so the corrected motion keeps a
continuous snap.  Its acceleration grows with the kernel: about 9.4 |c| /
w^2 + 6.1 |c'| / w over a half-leg of width w; with a wide kernel it costs
most of the rigid tension margin the smoothing loses (docs/theory.md,
"Targets that hold the smoothed motion").  So a point-to-point plan holds
its targets where the smoothed motion passes them at rest
(:func:`planner.motions.point_to_point.program.smoothed_targets`) and says
so in its ``stop_points``: the correction aims there, not at the plan's own
positions, and has only the solver's tolerance to put back.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize_scalar

from ..feasibility.trajectory import Samples, Trajectory, stop_positions, times

#: Gauss-Legendre nodes on each panel of the kernel...
NODES = 8
#: ... and panels on each half of it.
PANELS = 8
#: Samples evaluated together: the base is evaluated at (2 PANELS NODES + 3) lags
#: of each, so the memory of an evaluation does not grow with its samples
#: (6.4 MB of base positions a chunk).
CHUNK = 2048

#: The C4 smoothstep x^5 (126 - 420 x + 540 x^2 - 315 x^3 + 70 x^4) on
#: [0, 1], coefficients of x^0 .. x^9: 0 at 0, 1 at 1, its derivatives one
#: to four zero at both ends.
STEP = np.polynomial.Polynomial([0, 0, 0, 0, 0, 126, -420, 540, -315, 70])
#: x (1 - x)^5 (1 + 5 x + 15 x^2 + 35 x^3) on [0, 1]: slope 1 at 0, value
#: and the other derivatives up to the fourth zero at both ends.
SLOPE = (np.polynomial.Polynomial([0, 1]) * np.polynomial.Polynomial([1, -1]) ** 5
         * np.polynomial.Polynomial([1, 5, 15, 35]))


class StopCorrection:
    """The C4 correction that puts the smoothed motion's stops back.

    Each stop's correction lives between the midpoints to its neighbours
    (the stops before and after it, or the motion's ends): it rises from
    zero to ``values[k]``, with slope ``slopes[k]``, at the stop and falls
    back to zero, so the middle of every leg is left as the convolution
    made it.

    Parameters
    ----------
    times : array_like, shape (S,)
        The stops t_k, s, increasing inside (0, ``duration``) (S >= 0).
    values : array_like, shape (S, 3)
        c(t_k), m.
    slopes : array_like, shape (S, 3)
        c'(t_k), m/s.
    duration : float
        The motion's end, s: c is zero outside [0, duration].

    Attributes
    ----------
    times : ndarray, shape (S,)
    values, slopes : ndarray, shape (S, 3)
    knots : ndarray, shape (2 S + 3,)
        0, then the midpoints and the stops in turn, then ``duration``.

    Raises
    ------
    ValueError
        When the stops do not increase inside (0, duration) or do not match
        the values and slopes.

    Notes
    -----
    On a half-leg [t_a, t_b] of width w, x = (t - t_a) / w, with c_a, c'_a,
    c_b, c'_b the values and slopes at its ends (zero at a midpoint or end),
    c = c_a + (c_b - c_a) STEP(x) + w (c'_a SLOPE(x) - c'_b SLOPE(1 - x)):
    the degree-9 Hermite interpolant with zero second to fourth derivatives
    at both ends.
    """

    def __init__(self, times: ArrayLike, values: ArrayLike, slopes: ArrayLike, duration: float):
        self.times = np.asarray(times, dtype=float).reshape(-1)
        self.values, self.slopes = (np.asarray(x, dtype=float).reshape(-1, 3)
                                    for x in (values, slopes))
        edges = np.concatenate([[0.0], self.times, [float(duration)]])
        if np.any(np.diff(edges) <= 0) or not len(self.values) == len(self.slopes) \
                == len(self.times):
            raise ValueError(f"the stops must increase inside (0, {duration}) s, each with a "
                             f"value and a slope: times {self.times}, values of shape "
                             f"{self.values.shape}, slopes of shape {self.slopes.shape}")
        self.knots = np.empty(2 * len(edges) - 1)
        self.knots[0::2], self.knots[1::2] = edges, 0.5 * (edges[1:] + edges[:-1])
        self._c, self._d = np.zeros((len(self.knots), 3)), np.zeros((len(self.knots), 3))
        self._c[2:-1:2], self._d[2:-1:2] = self.values, self.slopes

    def __call__(self, t) -> tuple:
        """c, c', c'' and c''' at the times ``t`` (s, shape (N,)), each (N, 3),
        in m, m/s, m/s^2, m/s^3; zero outside [0, duration]."""
        t = np.asarray(t, dtype=float)
        k = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.knots) - 2)
        w = (self.knots[k + 1] - self.knots[k])[:, None]
        x = np.clip((t - self.knots[k])[:, None] / w, 0.0, 1.0)
        c0, c1 = self._c[k], self._c[k + 1]
        d0, d1 = w * self._d[k], w * self._d[k + 1]
        out = [c0 + (c1 - c0) * STEP(x) + d0 * SLOPE(x) - d1 * SLOPE(1.0 - x)]
        for order in (1, 2, 3):
            step, slope = STEP.deriv(order), SLOPE.deriv(order)
            out.append(((c1 - c0) * step(x) + d0 * slope(x)
                        - (-1) ** order * d1 * slope(1.0 - x)) / w ** order)
        return tuple(out)


class Smoothed(Trajectory):
    """A trajectory convolved with the triangular kernel of width ``2 h``.

    Parameters
    ----------
    base : Trajectory
        At rest at both ends; its ``stop_times`` t0_k are kept: the smoothed
        motion is at p(t0_k) with velocity v(t0_k) at t0_k + h.
    width : float
        Kernel width w = 2 h, s (> 0).

    Attributes
    ----------
    base : Trajectory
    half : float
        h, s.
    stop_times : ndarray, shape (S,)
        The base's stop times + h, each moved by less than h / 2 to where
        the convolution is slowest, s.
    correction : StopCorrection
        Added to the convolution; its ``values`` (S, 3) are how far the
        convolution alone moved each stop, m.

    Notes
    -----
    The finest :meth:`sample` is kept, and :meth:`evaluate` takes the rows
    of its times from it: the export's rows t = k / rate are those of the
    check at m rate (:func:`planner.solve.check`), each row is the same
    number however it was evaluated (row by row, in any chunk), and each
    costs three evaluations of a base whose antiderivatives are in closed
    form (``has_integrals``), 2 PANELS NODES + 3 = 131 of any other.
    """

    #: The convolution's jerk is continuous, its snap bounded.
    jerk_continuous = True

    def __init__(self, base: Trajectory, width: float):
        if not width > 0:
            raise ValueError(f"the smoothing width must be > 0, got {width}")
        self.base = base
        self.half = 0.5 * float(width)
        x, w = np.polynomial.legendre.leggauss(NODES)
        # PANELS panels of NODES Gauss-Legendre nodes each on [0, 1]
        s = ((np.arange(PANELS)[:, None] + 0.5 * (x + 1.0)) / PANELS).reshape(-1)
        w = np.tile(0.5 * w / PANELS, PANELS)
        h = self.half
        # k(s) = s / h^2 on [0, h], (2h - s) / h^2 on [h, 2h]; integral 1.
        # The lags: the quadrature nodes, then 0, h, 2h for the second
        # differences (one evaluation of the base for all).
        self._lag = np.concatenate([h * s, h + h * s, [0.0, h, 2 * h]])   # (2 PANELS NODES + 3,)
        zero = np.zeros(3)
        self._weight = np.concatenate([w * s, w * (1.0 - s), zero])       # k ds, sums to 1
        # v_s = (box_h p (t) - box_h p (t - h)) / h: the same nodes, weights
        # +-w / h on the two halves (an integral of p, smoother than one of v).
        self._slope = np.concatenate([w, -w, zero]) / h
        # a_s, j_s: second differences of p and v at lags 0, h, 2h.
        self._second = np.concatenate([np.zeros(len(s) * 2), [1.0, -2.0, 1.0]]) / (h * h)
        self._kept: Optional[Samples] = None
        stops = np.asarray(base.stop_times, dtype=float).reshape(-1)
        edges = np.concatenate([[0.0], stops + h, [base.duration + 2 * h]])
        mids = 0.5 * (edges[1:] + edges[:-1])           # keep the stops in order
        self.stop_times = np.array([self._slowest(t0 + h, mids[k], mids[k + 1])
                                    for k, t0 in enumerate(stops)])
        values = slopes = np.zeros((0, 3))
        if len(stops):
            there, (p, v, _, _) = base.evaluate(stops), self._convolved(self.stop_times)
            goal = there.p if base.stop_points is None else stop_positions(base)
            values, slopes = goal - p, there.v - v
        self.correction = StopCorrection(self.stop_times, values, slopes, base.duration + 2 * h)
        super().__init__(base.duration + 2 * h, self._evaluate_smoothed)

    def evaluate(self, t: ArrayLike) -> Samples:
        """:meth:`Trajectory.evaluate`, the times of the kept sample taken from it."""
        t, kept = times(t), self._kept
        if kept is None:
            return super().evaluate(t)
        at = np.minimum(np.searchsorted(kept.t, t), len(kept.t) - 1)
        hit = kept.t[at] == t
        if not hit.any():
            return super().evaluate(t)
        rows = [np.empty((len(t), 3)) for _ in range(4)]
        rest = super().evaluate(t[~hit]) if not hit.all() else None
        for out, name in zip(rows, "pvaj"):
            out[hit] = getattr(kept, name)[at[hit]]
            if rest is not None:
                out[~hit] = getattr(rest, name)
        return Samples(t, *rows)

    def sample(self, rate: float) -> Samples:
        """:meth:`Trajectory.sample`; the finest sample so far is kept."""
        s = super().sample(rate)
        if self._kept is None or len(s) > len(self._kept):
            self._kept = s
        return s

    def _evaluate_smoothed(self, t):
        parts = [self._convolved(t[k:k + CHUNK]) for k in range(0, max(len(t), 1), CHUNK)]
        return tuple(np.concatenate(c) + d for c, d in zip(zip(*parts), self.correction(t)))

    def _slowest(self, centre: float, lo: float, hi: float) -> float:
        """The time within h / 2 of ``centre`` and inside (``lo``, ``hi``) (s)
        where the convolution's speed is least, s (to 1e-9 s)."""
        h = self.half
        found = minimize_scalar(lambda t: float(np.sum(self._convolved(np.array([t]))[1] ** 2)),
                                bounds=(max(centre - h / 2, lo), min(centre + h / 2, hi)),
                                method="bounded", options={"xatol": 1e-9})
        return float(found.x)

    def _convolved(self, t):
        """The convolution's p, v, a, j at the times ``t`` (each (n, 3)), without
        the correction: of a base ``has_integrals``, second differences of its
        antiderivatives (:meth:`_exact`); of another base, its positions
        evaluated at n x (2 PANELS NODES + 3) lagged times at once, its
        velocities at the last three lags (0, h, 2h) only."""
        if self.base.has_integrals:
            return self._exact(t)
        n, quad = len(t), len(self._lag) - 3
        lagged = t[:, None] - self._lag[None, :]
        ends = self.base.evaluate(lagged[:, quad:].reshape(-1))
        qp = np.concatenate([self.base.positions(lagged[:, :quad].reshape(-1)).reshape(n, quad, 3),
                             ends.p.reshape(n, 3, 3)], axis=1)
        qv = ends.v.reshape(n, 3, 3)
        p = np.einsum("nkc,k->nc", qp, self._weight)
        v = np.einsum("nkc,k->nc", qp, self._slope)
        c0, c1, c2 = self._second[quad:]
        a, j = qp[:, quad] * c0, qv[:, 0] * c0          # second differences, in order
        a += qp[:, quad + 1] * c1
        a += qp[:, quad + 2] * c2
        j += qv[:, 1] * c1
        j += qv[:, 2] * c2
        return p, v, a, j

    def _exact(self, t):
        """:meth:`_convolved` of a base ``has_integrals``: p_s, v_s of the
        second differences of its antiderivatives P2, P1 at the lags 0, h,
        2h (:meth:`Trajectory.integrals`), a_s, j_s of its p and v."""
        n, h = len(t), self.half
        lagged = (t[:, None] - np.array([0.0, h, 2 * h])[None, :]).reshape(-1)
        ends, (i1, i2) = self.base.evaluate(lagged), self.base.integrals(lagged)
        out = []
        for x in (i2, i1, ends.p, ends.v):
            x = x.reshape(n, 3, 3)
            out.append((x[:, 0] - 2.0 * x[:, 1] + x[:, 2]) / (h * h))
        out[0] += self.base.positions(np.zeros(1))[0]
        return tuple(out)


def smooth(trajectory: Trajectory, width: float) -> Smoothed:
    """Convolve a rest-to-rest motion with a triangular kernel of width
    ``width`` (s); see the module docstring."""
    return Smoothed(trajectory, width)
