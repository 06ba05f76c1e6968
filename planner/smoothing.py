"""Smoothing a motion so that its stretch-compensated command is playable.

Every planner returns a C2 motion whose jerk may jump (Ruckig moves,
piecewise-constant jerk of the transcriptions, TOPP-RA's smoothed paths).
On elastic cables that is not enough (:mod:`planner.elastic`): the tensions
then have kinks, the stretch fed forward inherits them, and the winch would
be commanded a jump of speed at every jerk jump.

:func:`smooth` convolves the motion with a triangular kernel of width
w = 2 h, the convolution of two moving averages of length h:

    p_s(t) = int_0^{2h} k(s) p(t - s) ds,   k = box_h * box_h.

Derivatives commute with the convolution, and each moving average adds one
order of smoothness: the jerk of p_s is C1 and its snap is continuous and
piecewise linear, its crackle bounded by 4 max|jerk| / h^2.  With
h = 2 pi / omega_ax, one period of the bounce mode
(:func:`planner.elastic.smoothing_width`), each moving average is also the
classic input shaper of that mode: its transfer function
sin(omega h / 2) / (omega h / 2) vanishes at omega_ax, so the smoothed
motion does not excite the undamped bounce mode at all (residual vibration
zero, and zero slope of it in omega: a "ZVD"-like robust shaper).

What the convolution keeps and changes:

- a motion at rest before 0 and after T becomes one at rest before 0 and
  after T + 2 h (the trajectory is longer by w);
- since box_h f (t) = (F(t) - F(t - h)) / h, the smoothed acceleration and
  jerk are exact second differences, a_s = (p(t) - 2 p(t - h) + p(t - 2h)) /
  h^2 and j_s = (v(t) - 2 v(t - h) + v(t - 2 h)) / h^2; position and
  velocity are integrals of p (v_s = (box_h p (t) - box_h p (t - h)) / h),
  computed by Gauss-Legendre quadrature on the two halves of the kernel
  (:data:`NODES` nodes each);
- the tensions (affine in the acceleration at a given position) are
  averaged over the window, so the rigid tension margin can shrink a little
  where the motion rides tau_min: :func:`planner.solve.solve` verifies the
  smoothed motion and re-plans with a tension back-off when it must;
- a rest-to-rest target reached with zero velocity is reached by the
  smoothed motion within a fraction of a millimetre (reported by solve).
"""

from __future__ import annotations

import numpy as np

from .trajectory import Samples, Trajectory, times

#: Gauss-Legendre nodes on each half of the kernel.
NODES = 8
#: Samples evaluated together: the base is evaluated at (2 NODES + 3) lags
#: of each, so the memory of an evaluation does not grow with its samples.
CHUNK = 16384


class Smoothed(Trajectory):
    """A trajectory convolved with the triangular kernel of width ``2 h``.

    Parameters
    ----------
    base : Trajectory
        At rest at both ends.
    width : float
        Kernel width w = 2 h, s (> 0).

    Attributes
    ----------
    base : Trajectory
    half : float
        h, s.

    Notes
    -----
    The finest :meth:`sample` is kept, and :meth:`evaluate` takes the rows
    of its times from it: the export's rows t = k / rate are those of the
    check at m rate (:func:`planner.solve.check`), each row is the same
    number however it was evaluated (row by row, in any chunk), and each
    costs 19 evaluations of the base.
    """

    #: The convolution's jerk is continuous, its snap bounded.
    jerk_continuous = True

    def __init__(self, base: Trajectory, width: float):
        if not width > 0:
            raise ValueError(f"the smoothing width must be > 0, got {width}")
        self.base = base
        self.half = 0.5 * float(width)
        x, w = np.polynomial.legendre.leggauss(NODES)
        s = 0.5 * (x + 1.0)                                   # nodes on [0, 1]
        w = 0.5 * w
        h = self.half
        # k(s) = s / h^2 on [0, h], (2h - s) / h^2 on [h, 2h]; integral 1.
        # The lags: the quadrature nodes, then 0, h, 2h for the second
        # differences (one evaluation of the base for all).
        self._lag = np.concatenate([h * s, h + h * s, [0.0, h, 2 * h]])   # (2 NODES + 3,)
        zero = np.zeros(3)
        self._weight = np.concatenate([w * s, w * (1.0 - s), zero])       # k ds, sums to 1
        # v_s = (box_h p (t) - box_h p (t - h)) / h: the same nodes, weights
        # +-w / h on the two halves (an integral of p, smoother than one of v).
        self._slope = np.concatenate([w, -w, zero]) / h
        # a_s, j_s: second differences of p and v at lags 0, h, 2h.
        self._second = np.concatenate([np.zeros(2 * NODES), [1.0, -2.0, 1.0]]) / (h * h)
        self._kept = None
        super().__init__(base.duration + 2 * h, self._evaluate_smoothed)

    def evaluate(self, t) -> Samples:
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
        parts = [self._smoothed_chunk(t[k:k + CHUNK]) for k in range(0, max(len(t), 1), CHUNK)]
        return tuple(np.concatenate(c) for c in zip(*parts))

    def _smoothed_chunk(self, t):
        """p, v, a, j at the times ``t`` (each (n, 3)); the base positions are
        evaluated at n x (2 NODES + 3) lagged times at once, its velocities
        at the last three lags (0, h, 2h) only."""
        n, quad = len(t), 2 * NODES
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


def smooth(trajectory: Trajectory, width: float) -> Smoothed:
    """Convolve a rest-to-rest motion with a triangular kernel of width
    ``width`` (s); see the module docstring."""
    return Smoothed(trajectory, width)
