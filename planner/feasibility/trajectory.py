"""The trajectory type every planner returns.

A :class:`Trajectory` is a C2 motion of P on [0, duration] that can be
evaluated at any times (``traj(t)`` or ``traj.evaluate(t)``); before 0 and
after ``duration`` it holds the end states (a trajectory starts and ends at
rest).  :class:`Samples` holds the evaluation at N times.
:class:`Sampled` is a motion given by samples (numpy arrays), and
:func:`read_trajectory` reads one back from a controller CSV.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Callable, Iterable, Optional

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError, real_array, real_number
from ..files import bounds
from ..files.csvread import read_columns
import os


def sample_rate(rate: float) -> float:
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
    if not math.isfinite(1.0 / rate):
        raise ValueError(f"rate must be a positive finite number of samples per second (Hz) "
                         f"whose sample period 1 / rate is finite, got {rate}")
    return rate


def check_rate(rate: float) -> float:
    """The rate :func:`planner.feasibility.result.check` samples at, Hz: m x
    ``rate``, m the smallest integer that makes it >=
    :data:`~planner.files.bounds.VERIFY_RATE` (``VERIFY_RATE`` itself for a
    rate so low that m passes 2^53: then one period of ``rate`` holds the
    whole motion and there is no grid of rows to keep).  The work estimate
    of a problem file (:func:`planner.problem.problem.work_estimate`) uses
    it too."""
    rate = sample_rate(rate)
    m = bounds.VERIFY_RATE / rate
    return rate * max(1, int(np.ceil(m - 1e-9))) if m < 2.0 ** 53 else bounds.VERIFY_RATE


def times(t: ArrayLike) -> np.ndarray:
    """``t`` (s, a number or shape (N,)) as a 1-D float array: TypeError for
    None or what is not real numbers (:func:`planner.errors.real_array`),
    ValueError for a non-finite time or more than one dimension."""
    try:
        arr = np.atleast_1d(real_array(t, "t", "Trajectory.evaluate",
                                       "a time or an array of times, s"))
    except ValueError as exc:                           # a ragged list
        raise TypeError(f"t must be a time or an array of times, s, got "
                        f"{type(t).__name__} {t!r:.40} ({exc})") from None
    if arr.ndim != 1:
        raise ValueError(f"t must be a time or a 1-D array of times, s, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        k = int(np.flatnonzero(~np.isfinite(arr))[0])
        raise ValueError(f"t must hold finite times, s: t[{k}] = {arr[k]}")
    return arr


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
    has_integrals : bool
        :meth:`integrals` gives the antiderivatives of the position in
        closed form (a class that has them says so); then
        :func:`planner.optimize.smoothing.smooth` convolves exactly.  False
        unless a subclass says so.
    stop_times : array_like, shape (S,)
        s, increasing, inside (0, duration): the stops the problem fixes (a
        point-to-point target reached with zero velocity, a path's stop),
        whose position and velocity :func:`planner.optimize.smoothing.smooth` keeps.
        Empty unless a planner sets them.
    stop_points : ndarray, shape (S, 3), or None
        m: where the smoothed motion is to pass each stop at rest, when the
        planner says (a point-to-point plan whose targets hold the smoothed
        motion, :func:`planner.motions.point_to_point.program.smoothed_targets`:
        its own positions there are off the targets by the kernel's shift);
        None: its own positions at ``stop_times``.

    Raises
    ------
    TypeError
        When ``duration`` is not a real number.
    ValueError
        When it is not > 0.
    """

    jerk_continuous = False
    has_integrals = False
    stop_times: tuple[float, ...] | np.ndarray = ()
    stop_points: Optional[np.ndarray] = None

    def __init__(self, duration: float, func: Callable):
        duration = real_number(duration, "duration", "Trajectory")
        if not duration > 0:
            raise ValueError(f"duration must be > 0, got {duration}")
        self.duration = duration
        self._func = func

    def evaluate(self, t: ArrayLike) -> Samples:
        """Evaluate at times ``t`` (s, shape (N,)); times outside [0, duration]
        are clamped to the end states, with zero velocity, acceleration and jerk
        beyond the ends.  TypeError for None or what is not numbers,
        ValueError for a non-finite time (:func:`times`)."""
        t = times(t)
        inside = np.clip(t, 0.0, self.duration)
        p, v, a, j = (np.array(x, dtype=float).reshape(-1, 3) for x in self._func(inside))
        outside = (t < 0) | (t > self.duration)
        for x in (v, a, j):
            x[outside] = 0.0
        return Samples(t, p, v, a, j)

    def positions(self, t: ArrayLike) -> np.ndarray:
        """The positions of :meth:`evaluate` alone, m, shape (N, 3) (a
        subclass may skip the rest)."""
        return self.evaluate(t).p

    def __call__(self, t) -> Samples:
        """``traj(t)``: the same as :meth:`evaluate` (t in s, shape (N,) or a
        number)."""
        return self.evaluate(t)

    def integrals(self, t: ArrayLike) -> tuple:
        """(P1, P2), each (N, 3): the first and second antiderivatives of
        p - p(0), zero at t = 0, in m s and m s^2, at any real times ``t``
        (s, (N,)), the motion held at its ends outside [0, duration]; of a
        class with ``has_integrals`` only (NotImplementedError here)."""
        raise NotImplementedError(f"{type(self).__name__} has no closed-form integrals")

    def sample(self, rate: float) -> Samples:
        """Evaluate at t_k = k / rate, k = 0 .. ceil(duration * rate).

        The last sample lies at or just after the end, where the motion rests.

        Raises
        ------
        TypeError
            When ``rate`` is not a real number (None, text, a list...).
        ValueError
            When it is not positive and finite, or the samples would be more
            than :data:`planner.files.bounds.MAX_SAMPLES`, the one cap on the
            samples of a motion (that of a problem file's work, too).
        """
        rate = sample_rate(rate)
        count = self.duration * rate
        if not count < bounds.MAX_SAMPLES:
            raise ValueError(f"{self.duration:g} s at {rate:g} Hz is {count:.3g} samples, "
                             f"more than {bounds.MAX_SAMPLES:.3g}: a lower rate or a shorter "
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

    Attributes
    ----------
    stop_times : ndarray, shape (S,)
        s: the pieces' stops, and every joint at which the motion is at rest
        (max |v| <= ``tol``: where a rest-to-rest piece meets the next).
    stop_points : ndarray, shape (S, 3), or None
        m: the pieces' ``stop_points`` (their own positions where a piece
        has none, and at the joints), None when no piece has any.

    Raises
    ------
    ValueError
        When two pieces do not join with continuous p, v and a.
    """

    def __init__(self, pieces: Iterable[Trajectory], tol: float = 1e-7):
        self.pieces = list(pieces)
        if not self.pieces:
            raise ValueError("Piecewise needs at least one piece")
        self.starts = np.concatenate([[0.0], np.cumsum([p.duration for p in self.pieces])])
        stops: list[np.ndarray] = [start + np.asarray(p.stop_times, dtype=float)
                                   for start, p in zip(self.starts, self.pieces)]
        joints: list[np.ndarray] = []             # where the motion rests between pieces
        for k, (left, right) in enumerate(zip(self.pieces, self.pieces[1:])):
            end, start = left.evaluate([left.duration]), right.evaluate([0.0])
            for name in ("p", "v", "a"):
                gap = np.max(np.abs(getattr(end, name) - getattr(start, name)))
                if gap > tol:
                    raise ValueError(f"pieces {k} and {k + 1} do not join: "
                                     f"{name} jumps by {gap:.3g}")
            if np.max(np.abs(end.v)) <= tol:
                stops.append(self.starts[k + 1:k + 2])
                joints.append(end.p)
        order = np.argsort(np.concatenate(stops), kind="stable")
        self.stop_times = np.concatenate(stops)[order]
        if any(p.stop_points is not None for p in self.pieces):
            points = [stop_positions(p) for p in self.pieces] + joints
            self.stop_points = np.concatenate(points)[order]
        self.jerk_continuous = all(p.jerk_continuous for p in self.pieces) and all(
            np.max(np.abs(left.evaluate([left.duration]).j - right.evaluate([0.0]).j)) <= tol
            for left, right in zip(self.pieces, self.pieces[1:]))
        super().__init__(self.starts[-1], self._evaluate_pieces)

    def _evaluate_pieces(self, t):
        return played_in_turn(self.pieces, self.starts, t)


def stop_positions(trajectory: Trajectory) -> np.ndarray:
    """Where the smoothed ``trajectory`` is to pass each of its stops at
    rest, m, shape (S, 3): its ``stop_points``, else its own positions at
    its ``stop_times``."""
    if trajectory.stop_points is not None:
        return np.asarray(trajectory.stop_points, dtype=float).reshape(-1, 3)
    stops = np.asarray(trajectory.stop_times, dtype=float).reshape(-1)
    return trajectory.positions(stops) if len(stops) else np.zeros((0, 3))


def played_in_turn(pieces, starts, t) -> tuple:
    """p, v, a, j (each (N, 3)) at the times ``t`` (s, (N,)) of ``pieces``
    (Trajectory), each played on its own clock from its start time in
    ``starts`` (s, increasing; one a piece, or one more) to the next one's,
    the last on to its end."""
    k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(pieces) - 1)
    out = [np.empty((len(t), 3)) for _ in range(4)]
    for i in np.unique(k):
        sel = k == i
        s = pieces[i].evaluate(t[sel] - starts[i])
        for o, x in zip(out, (s.p, s.v, s.a, s.j)):
            o[sel] = x
    return tuple(out)


# Quintic Hermite basis on s in [0, 1]: rows p0, h v0, h^2 a0, p1, h v1,
# h^2 a1; columns the coefficients of s^0 .. s^5.
_QUINTIC = np.array([[1, 0, 0, -10, 15, -6], [0, 1, 0, -6, 8, -3],
                     [0, 0, 0.5, -1.5, 1.5, -0.5], [0, 0, 0, 10, -15, 6],
                     [0, 0, 0, -4, 7, -3], [0, 0, 0, 0.5, -1, 0.5]], dtype=float)
# Cubic Hermite basis: rows p0, h v0, p1, h v1 (coefficients of s^0 .. s^3).
_CUBIC = np.array([[1, 0, -3, 2], [0, 1, -2, 1], [0, 0, 3, -2], [0, 0, -1, 1]], dtype=float)


def _array(name, x, shape):
    """``x`` as a float array of ``shape`` (-1 for any length), finite, or
    InputError naming the argument; TypeError when not of real numbers
    (:func:`planner.errors.real_array`)."""
    if x is None:
        raise InputError((name,), "is required", None)
    try:
        a = real_array(x, name, "Sampled")
    except ValueError:                                  # a ragged list
        raise InputError((name,), "must be an array of numbers", type(x).__name__) from None
    if a.ndim != len(shape) or any(want not in (-1, got) for want, got in zip(shape, a.shape)):
        want = "(N,)" if len(shape) == 1 else "(N, 3)"
        raise InputError((name,), f"must have shape {want}", f"shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError((name,), "must hold finite numbers only")
    return a


class Sampled(Trajectory):
    """A motion given by its samples, interpolated piecewise between them.

    With accelerations, each interval [t_k, t_k+1] is the quintic Hermite
    polynomial that matches p, v and a at both ends: the motion is C2 and
    its position, velocity and acceleration at every t_k are the samples'
    exactly (to rounding); the jerk is the interpolant's (a piecewise
    quadratic, not continuous at the samples).  Without accelerations, the
    cubic Hermite polynomial on p and v: C1, p and v exact at the samples,
    the acceleration piecewise linear and discontinuous at them (a
    verifier then sees the interpolant's accelerations, not yours).
    Between samples either is an interpolation, not the motion that made
    the samples: a controller that plays the samples at their rate plays
    what the samples say, whatever happens between them.

    Parameters
    ----------
    t : array_like, shape (N,)
        Times, s, strictly increasing, N >= 2.  The trajectory's time 0
        is ``t[0]`` (``duration = t[-1] - t[0]``); for a CSV, ``t[0] = 0``.
    p : array_like, shape (N, 3)
        Positions of P, m.
    v : array_like, shape (N, 3)
        Velocities, m/s.
    a : array_like, shape (N, 3), optional
        Accelerations, m/s^2.

    Raises
    ------
    TypeError
        Naming the argument, for an array that is not of real numbers
        (complex, object, text...), e.g. ``Sampled: p must be an array of
        real numbers, got complex128``.
    InputError
        A ValueError naming the argument: a missing array, a wrong shape,
        a non-finite value, fewer than two samples, times not strictly
        increasing.
    """

    def __init__(self, t: np.ndarray, p: np.ndarray, v: np.ndarray, a: Optional[np.ndarray] = None):
        t = _array("t", t, (-1,))
        n = len(t)
        if n < 2:
            raise InputError(("t",), "needs at least two samples", f"{n} sample(s)")
        arrays = [_array(name, x, (n, 3)) for name, x in (("p", p), ("v", v))]
        if a is not None:
            arrays.append(_array("a", a, (n, 3)))
        steps = np.diff(t)
        if not np.all(steps > 0):
            k = int(np.argmax(~(steps > 0)))
            raise InputError(("t",), f"must increase strictly: t[{k + 1}] = {t[k + 1]!r} "
                             f"after t[{k}] = {t[k]!r}")
        self.t0 = float(t[0])
        self.knots = t - t[0]
        self.p, self.v = arrays[0], arrays[1]
        self.a = arrays[2] if a is not None else None
        super().__init__(float(self.knots[-1]), self._interpolate)

    def _interpolate(self, t):
        k = np.clip(np.searchsorted(self.knots, t, side="right") - 1, 0, len(self.knots) - 2)
        h = (self.knots[k + 1] - self.knots[k])[:, None]
        s = (t - self.knots[k])[:, None] / h
        if self.a is None:
            basis = _CUBIC
            ends = [self.p[k], h * self.v[k], self.p[k + 1], h * self.v[k + 1]]
        else:
            basis = _QUINTIC
            ends = [self.p[k], h * self.v[k], h * h * self.a[k],
                    self.p[k + 1], h * self.v[k + 1], h * h * self.a[k + 1]]
        coef = np.einsum("bc,bnd->ncd", basis, np.stack(ends))     # (N, powers, 3)
        out = []
        for order in range(4):                                      # p, v, a, j
            powers = np.arange(coef.shape[1])
            factor = np.ones(len(powers))
            for m in range(order):
                factor *= np.clip(powers - m, 0, None)
            exps = np.clip(powers - order, 0, None)
            terms = factor * s ** exps                              # (N, powers)
            out.append(np.einsum("nc,ncd->nd", terms, coef) / h ** order)
        last = t >= self.knots[-1]                 # the last sample exactly (s = 1 rounds)
        for x, given in zip(out, (self.p, self.v, self.a)):
            if given is not None:
                x[last] = given[-1]
        return tuple(out)


#: The columns :func:`read_trajectory` needs.
TRAJECTORY_COLUMNS = ("t", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az")


def read_trajectory(csv_path: str | os.PathLike) -> Sampled:
    """The motion of a controller CSV (:func:`planner.export_csv`'s
    format, or any CSV with the columns :data:`TRAJECTORY_COLUMNS`).

    A :class:`Sampled` trajectory on the rows' t, p, v and a: at every row's
    time it gives that row's position, velocity and acceleration back
    exactly (to rounding); between rows the quintic Hermite interpolant
    (C2).  The cable, drum and tension columns are not read: they follow
    from the motion and the robot.

    Parameters
    ----------
    csv_path : str or os.PathLike

    Returns
    -------
    Sampled
        Time 0 at the first row (the CSV's t = 0).

    Raises
    ------
    ValueError
        Naming the file (and line and column): from
        :func:`planner.read_csv`, or an :class:`InputError` naming the
        file for times that do not increase or fewer than two rows.
    """
    cols = read_columns(csv_path, required=TRAJECTORY_COLUMNS)

    def xyz(*names):
        return np.column_stack([cols[n] for n in names])

    try:
        return Sampled(cols["t"], xyz("x", "y", "z"), xyz("vx", "vy", "vz"),
                       xyz("ax", "ay", "az"))
    except InputError as err:
        raise err.located(file=str(csv_path)) from None
