"""The motion of piecewise-constant jerk: the exact flow of the triple
integrator, the node times of a grid, and the trajectory of a solution."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ...feasibility.trajectory import Trajectory, times


def flow(x: Any, j: Any, tau: Any) -> tuple:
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


def node_times(durations: ArrayLike, nodes_per_segment: int) -> np.ndarray:
    """Node times, s, shape (S n + 1,), of segments of the given durations
    (s, shape (S,)) cut into ``nodes_per_segment`` equal intervals each."""
    durations = np.asarray(durations, dtype=float).reshape(-1)
    steps = np.repeat(durations / nodes_per_segment, nodes_per_segment)
    return np.concatenate([[0.0], np.cumsum(steps)])


def _position(p0, v0, a0, j, tau, h2, h3):
    """p0 + v0 tau + a0 tau^2 / 2 + j tau^3 / 6 on rows (N, 3), summed in
    :func:`flow`'s order (``h2``, ``h3``: tau^2 / 2, tau^3 / 6)."""
    p = v0 * tau
    p += p0
    p += a0 * h2
    p += j * h3
    return p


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

    has_integrals = True

    def __init__(self, times: ArrayLike, states: ArrayLike, jerks: ArrayLike):
        self.times = np.asarray(times, dtype=float).reshape(-1)
        self.states = np.asarray(states, dtype=float).reshape(-1, 9)
        self.jerks = np.asarray(jerks, dtype=float).reshape(-1, 3)
        if not (len(self.times) == len(self.states) == len(self.jerks) + 1):
            raise ValueError("times (K+1,), states (K+1, 9) and jerks (K, 3) do not match")
        if self.times[0] != 0.0 or np.any(np.diff(self.times) <= 0):
            raise ValueError("node times must start at 0 and increase")
        # The node p, v, a as contiguous (K + 1, 3) arrays, for _eval.
        self._pva = tuple(np.ascontiguousarray(self.states[:, i:i + 3]) for i in (0, 3, 6))
        self._integrals: tuple | None = None
        super().__init__(self.times[-1], self._eval)

    def _eval(self, t):
        # flow() on rows (N, 3) gathered from contiguous copies of p, v, a,
        # summed in the same order: the same numbers, about 1.5x faster.
        k, tau, h2, h3 = self._steps(t)
        p0, v0, a0 = (x.take(k, axis=0) for x in self._pva)
        j = self.jerks.take(k, axis=0)
        p = _position(p0, v0, a0, j, tau, h2, h3)
        v = a0 * tau
        v += v0
        v += j * h2
        a = j * tau
        a += a0
        end = t >= self.times[-1]
        if np.any(end):
            p[end], v[end], a[end] = (x[-1] for x in self._pva)
        return p, v, a, j

    def positions(self, t: ArrayLike) -> np.ndarray:
        """The positions of :meth:`evaluate` (the same numbers), m, shape
        (N, 3), without the velocities, accelerations and jerks."""
        t = np.clip(times(t), 0.0, self.duration)
        k, tau, h2, h3 = self._steps(t)
        p0, v0, a0 = (x.take(k, axis=0) for x in self._pva)
        p = _position(p0, v0, a0, self.jerks.take(k, axis=0), tau, h2, h3)
        p[t >= self.times[-1]] = self._pva[0][-1]
        return p

    def integrals(self, t: ArrayLike) -> tuple:
        """The first and second antiderivatives of p - p(0), both zero at
        t = 0, exactly (the motion at rest before 0 and after the end).

        On interval k, tau = t - t_k, q = p - p(0):
        P1 = P1_k + q_k tau + v_k tau^2 / 2 + a_k tau^3 / 6 + j_k tau^4 / 24,
        P2 = P2_k + P1_k tau + q_k tau^2 / 2 + v_k tau^3 / 6 + a_k tau^4 / 24
        + j_k tau^5 / 120, the node values P1_k, P2_k summed interval by
        interval; before 0 both are zero, after the end they go on with q
        held at its last node.  :class:`planner.optimize.smoothing.Smoothed`
        convolves with their second differences.

        Parameters
        ----------
        t : array_like, shape (N,)
            s, any real times.

        Returns
        -------
        P1 : ndarray, shape (N, 3)
            m s.
        P2 : ndarray, shape (N, 3)
            m s^2.
        """
        t = times(t)
        if self._integrals is None:
            self._integrals = self._node_integrals()
        p1, p2 = self._integrals
        p0 = self._pva[0][0]
        inside = np.clip(t, 0.0, self.duration)
        k, tau, h2, h3 = self._steps(inside)
        q, v, a = self._pva[0].take(k, axis=0) - p0, self._pva[1].take(k, axis=0), \
            self._pva[2].take(k, axis=0)
        j = self.jerks.take(k, axis=0)
        h4, h5 = h3 * tau / 4, h3 * tau * tau / 20
        c1, c2 = p1.take(k, axis=0), p2.take(k, axis=0)
        out1 = c1 + q * tau + v * h2 + a * h3 + j * h4
        out2 = c2 + c1 * tau + q * h2 + v * h3 + a * h4 + j * h5
        after = (t - self.duration)[:, None]
        late = after[:, 0] > 0
        if np.any(late):                         # at rest at the last node
            s, qe = after[late], self._pva[0][-1] - p0
            out2[late] = p2[-1] + p1[-1] * s + qe * (s * s / 2)
            out1[late] = p1[-1] + qe * s
        return out1, out2

    def _node_integrals(self) -> tuple:
        """P1 and P2 of :meth:`integrals` at the nodes, each (K + 1, 3)."""
        d = np.diff(self.times)[:, None]
        q = self._pva[0][:-1] - self._pva[0][0]
        v, a, j = self._pva[1][:-1], self._pva[2][:-1], self.jerks
        d2, d3, d4, d5 = d * d / 2, d ** 3 / 6, d ** 4 / 24, d ** 5 / 120
        p1 = np.zeros((len(self.times), 3))
        p1[1:] = np.cumsum(q * d + v * d2 + a * d3 + j * d4, axis=0)
        p2 = np.zeros_like(p1)
        p2[1:] = np.cumsum(p1[:-1] * d + q * d2 + v * d3 + a * d4 + j * d5, axis=0)
        return p1, p2

    def _steps(self, t):
        """Interval of each time and tau, tau^2 / 2, tau^3 / 6 (as columns)."""
        k = np.searchsorted(self.times, t, side="right") - 1
        np.clip(k, 0, len(self.jerks) - 1, out=k)
        tau = t - self.times[k]
        h2, h3 = tau * tau, tau ** 3
        h2 /= 2
        h3 /= 6
        return k, tau[:, None], h2[:, None], h3[:, None]

    def and_back(self) -> "JerkTrajectory":
        """This motion followed by its time reverse: out and back, twice as long.

        Where the motion ends with zero velocity (a half swing to a target),
        its reverse q(t) = p(2T - t), with q' = -p', q'' = p'' and q''' = -p''',
        starts there, so the two join with continuous p, v and a.  The reverse
        passes the same positions with the same accelerations, hence the same
        cable tensions, and the same winch speeds, accelerations and jerks up
        to their sign: it meets every limit the motion meets.

        Returns
        -------
        JerkTrajectory
            2K intervals over 2T: the K + 1 nodes of this motion, then its
            nodes in reverse order with the velocity negated, and its jerks
            in reverse order, negated.

        Raises
        ------
        ValueError
            When the motion does not end with zero velocity.
        """
        if np.abs(self.states[-1, 3:6]).max() > 0:
            raise ValueError("only a motion that ends with zero velocity joins its reverse")
        back = self.states[-2::-1].copy()
        back[:, 3:6] *= -1
        times = np.concatenate([self.times, 2 * self.times[-1] - self.times[-2::-1]])
        return JerkTrajectory(times, np.vstack([self.states, back]),
                              np.vstack([self.jerks, -self.jerks[::-1]]))
