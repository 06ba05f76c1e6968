"""The CSV rows a simulation reads: the sources (columns in memory, a file
read in chunks), the first pass that checks them (:class:`Overview`), the
windows of the second, and the winch command between rows as the drive
plays it (:func:`command`: cubic Hermite through (theta, omega), or straight
lines between the thetas, ``robot.winch.playback``); the winch's lag is
:mod:`planner.simulate.lag`'s."""

from __future__ import annotations

import math
import numbers
from typing import TYPE_CHECKING, Any, Callable, Iterator, Optional, Sequence

import numpy as np

from ..robot.columns import COLUMNS
from ..files.csvread import READ_CHUNK, iter_csv
from ..robot.elastic import home_command, stiffness, winch_lead
from ..errors import InputError
from ..robot.hardware import PLAYBACKS
from ..robot.robot import PAIR_NAMES
from ..robot.winch import cable_rates
import os

if TYPE_CHECKING:
    from ..robot.robot import Robot

#: Largest mismatch between a CSV's rho columns and |a*_k - p|, m.
GEOMETRY_TOL = 1e-6

#: The floor of the tolerance on the drum columns, m (:class:`Overview`):
#: the damper's share of the feed-forward and the rounding of the columns.
WINCH_TOL = 1e-3

#: How many times its largest feed-forward a pair's commanded length may
#: differ from its geometric one (:class:`Overview`).
WINCH_FACTOR = 2.0


def stack_columns(cols: dict, names: Sequence[str]) -> np.ndarray:
    """The columns ``names`` of a window side by side, (R, len(names))."""
    return np.column_stack([np.asarray(cols[c], dtype=float) for c in names])


class RowError(InputError):
    """A row of a CSV that the simulation refuses: an
    :class:`~planner.errors.InputError` keyed by the column, with the row's
    value and its file ``line`` when the source knows it
    (:func:`csv_source`); the caller that knows the file places it there
    (:meth:`~planner.errors.InputError.located`)."""


class Overview:
    """The first pass over a CSV's rows: what the simulation must know before
    its first step (the rows, the row interval, the first row, the shortest
    commanded length of each pair, which sets the step) and the checks of the
    columns against the robot, fed window by window (:meth:`feed`).

    Each row is checked as it comes, and the first bad one refused
    (:class:`RowError`):

    - ``rho_k`` against |a*_k - p| of the robot, within :data:`GEOMETRY_TOL`
      (a CSV of another robot);
    - ``theta_k`` against the positions: the pair length it commands,
      l_k(home) + r_eff theta_k, may differ from rho_k by the stretch fed
      forward (rho_k |tau| / EA of the pair's tauter cable, its softer EA)
      and the winch lead (:func:`planner.robot.elastic.winch_lead` x |rho_k'|),
      :data:`WINCH_FACTOR` times over, plus :data:`WINCH_TOL`;
    - with the ``cubic`` playback (``playback``, the one simulated),
      ``omega_k`` against rho_k' (from the positions and velocities): r_eff
      omega_k may differ from it by 27 / 4 x that tolerance / h, the error
      whose cubic alone would move the command between two rows (by at most
      4 / 27 h x the error) by the tolerance.
    """

    def __init__(self, robot: Robot, playback: str = "cubic"):
        self.robot, self.playback, self.rows = robot, playback, 0
        self.first: Optional[dict[str, Any]] = None
        self.t0: Optional[float] = None
        self.t_last: Optional[float] = None
        self.step_lo, self.step_hi = math.inf, -math.inf
        self.cmd_min = np.full(3, np.inf)
        self.held: Optional[dict] = None    # a lone first row, until the row interval is known
        self.h: Optional[float] = None      # the first row interval, s

    def feed(self, cols: dict) -> None:
        """The next rows: a dict of columns, each (R,), with ``line``, the
        file line of each row, when the source knows it.

        Raises
        ------
        RowError
            At the first row whose rho, theta or omega columns disagree with
            its positions (see :class:`Overview`).
        """
        if self.first is None:
            missing = [c for c in COLUMNS if c not in cols]
            if missing:
                raise ValueError(f"the CSV lacks the column(s) {', '.join(missing)}")
        if self.held is not None:
            cols = {c: np.concatenate([self.held[c], np.asarray(cols[c])]) for c in self.held}
            self.held = None
        t = np.asarray(cols["t"], dtype=float)
        if not len(t):
            return
        if self.first is None and len(t) == 1:
            self.held = cols
            return
        step = np.diff(t if self.t_last is None else np.r_[self.t_last, t])
        self.step_lo = min(self.step_lo, float(step.min()))
        self.step_hi = max(self.step_hi, float(step.max()))
        if self.h is None:
            self.h = float(step[0])
        p = stack_columns(cols, ("x", "y", "z"))
        cmd = self._check(cols, t, p)
        if cmd is not None:
            self.cmd_min = np.minimum(self.cmd_min, cmd.min(axis=0))
        if self.first is None:
            self.t0 = float(t[0])
            self.first = {"p": p[0], "v": stack_columns(cols, ("vx", "vy", "vz"))[0],
                          "a": stack_columns(cols, ("ax", "ay", "az"))[0],
                          "cmd": None if cmd is None else cmd[0]}
        self.rows += len(t)
        self.t_last = float(t[-1])

    def _check(self, cols, t, p):
        """Check the rows (see :class:`Overview`); their commanded pair
        lengths (R, 3), m, or None for a robot without a winch."""
        robot = self.robot
        rho = stack_columns(cols, [f"rho_{k}" for k in PAIR_NAMES])
        geometric = np.linalg.norm(robot.astar[None] - p[:, None], axis=2)
        found = [("rho", rho, rho - geometric, np.full_like(rho, GEOMETRY_TOL))]
        cmd = None
        if robot.winch is not None:
            r_eff = robot.winch.effective_radius
            theta = stack_columns(cols, [f"theta_{k}" for k in PAIR_NAMES])
            cmd = home_command(robot) + r_eff * theta
            rate = cable_rates(robot, p, stack_columns(cols, ("vx", "vy", "vz")))[1]
            tau = np.abs(stack_columns(cols, [f"tau_{i}" for i in range(1, 7)]))
            ea = stiffness(robot).reshape(3, 2).min(axis=1)
            fed = rho * tau.reshape(-1, 3, 2).max(axis=2) / ea + winch_lead(robot) * np.abs(rate)
            tol = WINCH_TOL + WINCH_FACTOR * fed
            found.append(("theta", theta, cmd - rho, tol))
            if self.playback == "cubic" and self.h > 0:      # else finish refuses t
                omega = stack_columns(cols, [f"omega_{k}" for k in PAIR_NAMES])
                found.append(("omega", omega, r_eff * omega - rate, 6.75 * tol / self.h))
        bad = [~(np.abs(off) <= tol) for _, _, off, tol in found]        # NaN: bad too
        rows = [int(np.argmax(b.any(axis=1))) if b.any() else len(t) for b in bad]
        row = min(rows)
        if row == len(t):
            return cmd
        which = rows.index(row)
        name, value, off, tol = found[which]
        k = int(np.argmax(bad[which][row]))
        pair, off, tol = PAIR_NAMES[k], abs(off[row, k]), tol[row, k]
        where = f"row {self.rows + row} (t = {t[row]:.6g} s): "
        if name == "rho":
            text = (f"{off:.3g} m off |a*_{pair} - p| = {geometric[row, k]:.6g} m of the "
                    f"problem's robot (tolerance {tol:.3g} m): the CSV was planned for "
                    "another robot")
        elif name == "theta":
            text = (f"it commands pair {pair} a length of {cmd[row, k]:.6g} m, {off:.3g} m "
                    f"off rho_{pair} = {rho[row, k]:.6g} m (tolerance {tol:.3g} m)")
        else:
            text = (f"it pays pair {pair} out at {r_eff * value[row, k]:.6g} m/s, {off:.3g} "
                    f"m/s off d rho_{pair}/dt = {rate[row, k]:.6g} m/s of the positions and "
                    f"velocities (tolerance {tol:.3g} m/s)")
        line = int(cols["line"][row]) if "line" in cols else None
        raise RowError((f"{name}_{pair}",), where + text, float(value[row, k]), line=line)

    def finish(self, t0: float = 0.0) -> float:
        """The row interval h, s, once every row was fed; ``t0``, where the
        rows start (s: 0, or a checkpoint's time, :mod:`.checkpoint`).

        Raises
        ------
        ValueError
            Fewer than two rows, rows off t_k = t0 + k h, or a robot
            without a winch.
        """
        if self.rows < 2:
            raise ValueError("the CSV needs at least two rows")
        assert self.t0 is not None and self.t_last is not None     # set by the first rows
        h = (self.t_last - self.t0) / (self.rows - 1)
        tol = 1e-9 + 1e-6 * abs(h)
        if not (h > 0 and abs(self.step_lo - h) <= tol and abs(self.step_hi - h) <= tol
                and abs(self.t0 - t0) < 1e-12 + 1e-12 * abs(t0)):
            raise ValueError("the CSV's rows must be at t_k = k / rate from t = 0 "
                             "(uniform steps)")
        if self.robot.winch is None:
            raise ValueError("the robot has no winch (robot.winch): the drum columns theta_* "
                             "and omega_* cannot be turned into cable lengths")
        return h


def windows(chunks, size, ahead: int = 0) -> Iterator[tuple]:
    """Windows of ``size`` + 1 rows from consecutive chunks of rows (dicts of
    columns): rows [0, size], [size, 2 size], ... -- each starts at the row
    the one before ended at -- the last one shorter.  Only the columns the
    simulation reads are kept.  With ``ahead`` > 0 every window but the last
    also holds the ``ahead`` rows after it (size + 1 + ahead rows; the last
    window, at most size + 1 rows, has none after it).

    ``size`` is an int, or an iterable of the windows' sizes in turn (its
    last one then repeated).  Yields (the window's columns, whether it
    holds the ``ahead`` rows)."""
    sizes = _sizes(size)
    size = next(sizes)
    buf = None
    for cols in chunks:
        cols = {c: np.asarray(cols[c], dtype=float) for c in COLUMNS}
        buf = cols if buf is None else {c: np.concatenate([buf[c], cols[c]]) for c in buf}
        start, n = 0, len(buf["t"])
        while n - start > size + ahead:
            yield {c: v[start:start + size + 1 + ahead] for c, v in buf.items()}, ahead > 0
            start += size
            size = next(sizes)
        buf = {c: v[start:] for c, v in buf.items()}
    if buf is not None and len(buf["t"]) > 1:
        yield buf, False


def _sizes(size) -> Iterator[int]:
    """``size`` (an int) forever, or the ints of an iterable, its last forever."""
    last = size
    if not isinstance(size, numbers.Integral):
        for last in size:
            yield last
    while True:
        yield last


def array_source(rows: dict) -> Callable:
    """A source of :func:`simulate_stream` for CSV columns in memory.

    Parameters
    ----------
    rows : dict of str -> ndarray, shape (N,)

    Returns
    -------
    callable
        Each call gives an iterator of dicts of columns (here one: ``rows``).
    """
    return lambda: iter([rows])


#: Rows :func:`csv_source` reads at a time: a quarter of the checker's
#: :data:`~planner.files.csvread.READ_CHUNK`, whose text buffers (about 2 kB a row
#: while a chunk is parsed) would otherwise set the peak memory.
STREAM_CHUNK = READ_CHUNK // 4


def csv_source(path: str | os.PathLike, chunk_rows: int = STREAM_CHUNK):
    """A source of :func:`simulate_stream` that reads a CSV file in chunks.

    Each pass reads the file again through :func:`planner.files.csvread.iter_csv`
    (checked as it goes: a malformed file raises its one-line ValueError
    naming the file and line), ``chunk_rows`` rows at a time, so the
    simulation never holds the whole file.

    Parameters
    ----------
    path : str or os.PathLike
    chunk_rows : int

    Returns
    -------
    callable
        Each call gives an iterator of dicts of columns (R,), with
        ``line``, the file line of each row (:class:`Overview` names it).
    """
    def chunks():
        reader = iter_csv(path, COLUMNS, chunk_rows)
        names = next(reader)
        for data, lines in reader:
            yield {"line": lines, **{name: data[:, c] for c, name in enumerate(names)}}
    return chunks


def hermite(h: float, y: np.ndarray, dy: np.ndarray, n_sub: int) -> tuple:
    """Cubic Hermite interpolation of rows (y, dy at t_k = k h) at the
    n_sub equal substeps of every row interval.  Returns values and
    derivatives at t = j h / n_sub, j = 0 .. (N-1) n_sub, shape (M, ...)."""
    s = np.arange(n_sub) / n_sub                                     # (n_sub,)
    h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
    h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
    d00, d10 = (6 * s ** 2 - 6 * s) / h, 3 * s ** 2 - 4 * s + 1
    d01, d11 = (-6 * s ** 2 + 6 * s) / h, 3 * s ** 2 - 2 * s
    y0, y1, m0, m1 = y[:-1, None], y[1:, None], dy[:-1, None], dy[1:, None]
    ex = (None, slice(None)) + (None,) * (y.ndim - 1)
    val = (h00[ex] * y0 + h10[ex] * h * m0 + h01[ex] * y1 + h11[ex] * h * m1)
    der = (d00[ex] * y0 + d10[ex] * m0 + d01[ex] * y1 + d11[ex] * m1)
    shape = (-1,) + y.shape[1:]
    val = np.concatenate([val.reshape(shape), y[-1:]])
    der = np.concatenate([der.reshape(shape), dy[-1:]])
    return val, der


def linear(h: float, y: np.ndarray, n_sub: int, after: Optional[np.ndarray] = None) -> tuple:
    """Straight lines between rows (y at t_k = k h), as a drive that
    interpolates the positions linearly plays them (the rows' rates are not
    read): the values at the n_sub equal substeps of every row interval, the
    rate, piecewise constant (y_{k+1} - y_k) / h, and its step at each row.

    At a row inside the motion the rate steps from the interval before to the
    one after; there the rate given is the mean of the two (the velocity
    Verlet kick at that step spans half of each interval, so the mean keeps
    the integrator second order) and ``jump`` is the step, after minus
    before, for the caller to recover the two one-sided values (0 at every
    other point).  The first row takes the first interval's rate (the motion
    starts there), the last row the last interval's, unless ``after``, the
    row after the last (a window of a longer CSV), is given.

    Parameters
    ----------
    h : float
        Row interval, s.
    y : ndarray, shape (N, ...)
        N >= 2 rows.
    n_sub : int
    after : ndarray, shape y.shape[1:], optional

    Returns
    -------
    val, der, jump : ndarray, shape ((N - 1) n_sub + 1, ...)
        At t = j h / n_sub, j = 0 .. (N - 1) n_sub.
    """
    slope = np.diff(y, axis=0) / h                                   # (N - 1, ...)
    s = np.arange(n_sub) / n_sub
    ex = (None, slice(None)) + (None,) * (y.ndim - 1)
    val = y[:-1, None] + s[ex] * (y[1:, None] - y[:-1, None])
    der = np.repeat(slope[:, None], n_sub, axis=1)
    jump = np.zeros_like(der)
    der[1:, 0] = 0.5 * (slope[:-1] + slope[1:])
    jump[1:, 0] = slope[1:] - slope[:-1]
    shape = (-1,) + y.shape[1:]
    last_der, last_jump = slope[-1:], np.zeros_like(slope[-1:])
    if after is not None:
        next_slope = (np.asarray(after, dtype=float)[None] - y[-1:]) / h
        last_der, last_jump = 0.5 * (slope[-1:] + next_slope), next_slope - slope[-1:]
    return (np.concatenate([val.reshape(shape), y[-1:]]),
            np.concatenate([der.reshape(shape), last_der]),
            np.concatenate([jump.reshape(shape), last_jump]))


def commanded_windows(robot, chunks, size, h: float, n_sub: int,
                      playback: str = "cubic") -> Iterator[tuple]:
    """The CSV's windows of ``size`` rows (:func:`windows` of ``chunks``; an
    int, or the sizes in turn), each as (its columns, :func:`command` over
    it: the pair lengths commanded since the home assembly at the substeps,
    their rates and rate jumps).

    With ``linear`` playback each window is read with the row after it, so
    that the rate at its last row is the mean of the intervals on either
    side, the rate the next window's first step runs on.  The builtin
    engine and MuJoCo read their windows here, so they play the same command.
    """
    names = [f"theta_{k}" for k in PAIR_NAMES]
    home, r_eff = home_command(robot), robot.winch.effective_radius
    ahead = 1 if playback == "linear" else 0
    for cols, with_after in windows(chunks, size, ahead):
        after = None
        if with_after:                                  # the row after the window
            after = home + r_eff * np.array([cols[c][-1] for c in names])
            cols = {c: v[:-1] for c, v in cols.items()}
        cmd = home + r_eff * stack_columns(cols, names)
        cmd_dot = r_eff * stack_columns(cols, [f"omega_{k}" for k in PAIR_NAMES])
        yield cols, command(h, cmd, cmd_dot, n_sub, playback, after)


def command(h: float, y: np.ndarray, dy: np.ndarray, n_sub: int, playback: str = "cubic",
            after=None):
    """The winch command between rows as the drive plays it
    (``robot.winch.playback``, :data:`planner.robot.hardware.PLAYBACKS`).

    ``cubic``: :func:`hermite` through (y, dy); ``linear``: :func:`linear`
    through y (dy unused).  Returns (val, der, jump) at the substeps, jump
    None for ``cubic`` (its rate is continuous); ``after`` as in
    :func:`linear`.
    """
    if playback == "cubic":
        return (*hermite(h, y, dy, n_sub), None)
    if playback == "linear":
        return linear(h, y, n_sub, after)
    raise ValueError(f"playback must be one of {', '.join(PLAYBACKS)}, got {playback!r}")
