"""The trajectory type every planner returns.

A :class:`Trajectory` is a C2 motion of P on [0, duration] that can be
evaluated at any times; before 0 and after ``duration`` it holds the end
states (a trajectory starts and ends at rest).  :class:`Samples` holds the
evaluation at N times.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Callable

import numpy as np


#: Most samples :meth:`Trajectory.sample` makes: 1e7 samples of
#: :class:`Samples` are 1.04 GB (13 floats each), and evaluating them takes
#: as much again in temporaries; past it, it refuses them instead of taking
#: a workstation's memory (1e8 took the 23 GB of the test machine).
MAX_SAMPLE_COUNT = 1e7


def sample_rate(rate) -> float:
    """``rate`` (Hz) as a float: TypeError unless a real number, ValueError
    unless positive and finite."""
    if isinstance(rate, bool) or not isinstance(rate, numbers.Real):
        raise TypeError(f"rate must be a number of samples per second (Hz), got "
                        f"{type(rate).__name__} {rate!r:.40}")
    try:
        rate = float(rate)
    except OverflowError:                   # an int past 1e308
        rate = math.inf
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate must be a positive finite number of samples per second (Hz), "
                         f"got {rate}")
    return rate


@dataclass
class Samples:
    """A trajectory evaluated at N times.

    Attributes
    ----------
    t : (N,) s
    p : (N, 3) m
    v : (N, 3) m/s
    a : (N, 3) m/s^2
    j : (N, 3) m/s^3
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray

    def __len__(self) -> int:
        return len(self.t)


class Trajectory:
    """A motion of P given by a function of time.

    Parameters
    ----------
    duration : float
        Length of the motion, s.
    func : callable
        ``func(t) -> (p, v, a, j)`` for t of shape (N,) inside [0, duration],
        each result of shape (N, 3).

    Attributes
    ----------
    jerk_continuous : bool
        The jerk is continuous and the snap bounded (a class that knows it
        says so); then :func:`planner.solve.playable` need not smooth it for
        the stretch-compensated command.  False unless a subclass says so.
    """

    jerk_continuous = False

    def __init__(self, duration: float, func: Callable):
        if not duration > 0:
            raise ValueError(f"duration must be > 0, got {duration}")
        self.duration = float(duration)
        self._func = func

    def evaluate(self, t) -> Samples:
        """Evaluate at times ``t`` (s, shape (N,)); times outside [0, duration]
        are clamped to the end states, with zero velocity, acceleration and jerk
        beyond the ends."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        inside = np.clip(t, 0.0, self.duration)
        p, v, a, j = (np.array(x, dtype=float).reshape(-1, 3) for x in self._func(inside))
        outside = (t < 0) | (t > self.duration)
        for x in (v, a, j):
            x[outside] = 0.0
        return Samples(t, p, v, a, j)

    def sample(self, rate: float) -> Samples:
        """Evaluate at t_k = k / rate, k = 0 .. ceil(duration * rate).

        The last sample lies at or just after the end, where the motion rests.

        Raises
        ------
        TypeError
            When ``rate`` is not a real number (None, text, a list...).
        ValueError
            When it is not positive and finite, or the samples would be more
            than :data:`MAX_SAMPLE_COUNT`.
        """
        rate = sample_rate(rate)
        count = self.duration * rate
        if not count < MAX_SAMPLE_COUNT:
            raise ValueError(f"{self.duration:g} s at {rate:g} Hz is {count:.3g} samples, "
                             f"more than {MAX_SAMPLE_COUNT:.3g}: a lower rate or a shorter "
                             "motion")
        n = max(1, int(np.ceil(count - 1e-9))) + 1       # at least one row at the end
        return self.evaluate(np.arange(n) / rate)


class Piecewise(Trajectory):
    """Trajectories played one after another.

    Parameters
    ----------
    pieces : list of Trajectory
        Each starts where the previous one ends (position, velocity and
        acceleration: the joints are C2; checked to ``tol``).
    tol : float
        Largest mismatch allowed at a joint, in SI units of each quantity.

    Raises
    ------
    ValueError
        When two pieces do not join with continuous p, v and a.
    """

    def __init__(self, pieces, tol: float = 1e-7):
        self.pieces = list(pieces)
        if not self.pieces:
            raise ValueError("Piecewise needs at least one piece")
        for k, (left, right) in enumerate(zip(self.pieces, self.pieces[1:])):
            end, start = left.evaluate([left.duration]), right.evaluate([0.0])
            for name in ("p", "v", "a"):
                gap = np.max(np.abs(getattr(end, name) - getattr(start, name)))
                if gap > tol:
                    raise ValueError(f"pieces {k} and {k + 1} do not join: {name} jumps by {gap:.3g}")
        self.starts = np.concatenate([[0.0], np.cumsum([p.duration for p in self.pieces])])
        self.jerk_continuous = all(p.jerk_continuous for p in self.pieces) and all(
            np.max(np.abs(left.evaluate([left.duration]).j - right.evaluate([0.0]).j)) <= tol
            for left, right in zip(self.pieces, self.pieces[1:]))
        super().__init__(self.starts[-1], self._evaluate_pieces)

    def _evaluate_pieces(self, t):
        k = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.pieces) - 1)
        out = [np.empty((len(t), 3)) for _ in range(4)]
        for i in np.unique(k):
            sel = k == i
            s = self.pieces[i].evaluate(t[sel] - self.starts[i])
            for o, x in zip(out, (s.p, s.v, s.a, s.j)):
                o[sel] = x
        return tuple(out)
