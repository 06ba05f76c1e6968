"""The CSV rows a simulation reads: the sources (columns in memory, a file
read in chunks), the first pass that checks them (:class:`Overview`), the
windows of the second, and the winch command between rows (cubic Hermite,
first-order lag)."""

from __future__ import annotations

import math

import numpy as np

from ..columns import COLUMNS
from ..csvread import READ_CHUNK, iter_csv
from ..elastic import home_command
from ..robot import PAIR_NAMES

#: Largest mismatch between a CSV's rho columns and |a*_k - p|, m.
GEOMETRY_TOL = 1e-6


def stack_columns(cols, names) -> np.ndarray:
    """The columns ``names`` of a window side by side, (R, len(names))."""
    return np.column_stack([np.asarray(cols[c], dtype=float) for c in names])


class Overview:
    """The first pass over a CSV's rows: what the simulation must know before
    its first step (the rows, the row interval, the first row, the shortest
    commanded length of each pair, which sets the step) and the checks of the
    columns against the robot, fed window by window (:meth:`feed`)."""

    def __init__(self, robot):
        self.robot, self.rows, self.first = robot, 0, None
        self.t0 = self.t_last = None
        self.step_lo, self.step_hi, self.gap = math.inf, -math.inf, 0.0
        self.cmd_min = np.full(3, np.inf)

    def feed(self, cols) -> None:
        """The next rows: a dict of columns, each (R,)."""
        if self.first is None:
            missing = [c for c in COLUMNS if c not in cols]
            if missing:
                raise ValueError(f"the CSV lacks the column(s) {', '.join(missing)}")
        t = np.asarray(cols["t"], dtype=float)
        if not len(t):
            return
        step = np.diff(t if self.t_last is None else np.r_[self.t_last, t])
        if len(step):
            self.step_lo = min(self.step_lo, float(step.min()))
            self.step_hi = max(self.step_hi, float(step.max()))
        p = stack_columns(cols, ("x", "y", "z"))
        rho = stack_columns(cols, [f"rho_{k}" for k in PAIR_NAMES])
        gap = np.abs(np.linalg.norm(self.robot.astar[None] - p[:, None], axis=2) - rho).max()
        self.gap = max(self.gap, float(gap))
        cmd = None
        if self.robot.winch is not None:
            cmd = home_command(self.robot) + self.robot.winch.effective_radius * stack_columns(
                cols, [f"theta_{k}" for k in PAIR_NAMES])
            self.cmd_min = np.minimum(self.cmd_min, cmd.min(axis=0))
        if self.first is None:
            self.t0 = float(t[0])
            self.first = {"p": p[0], "v": stack_columns(cols, ("vx", "vy", "vz"))[0],
                          "a": stack_columns(cols, ("ax", "ay", "az"))[0],
                          "cmd": None if cmd is None else cmd[0]}
        self.rows += len(t)
        self.t_last = float(t[-1])

    def finish(self) -> float:
        """The row interval h, s, once every row was fed.

        Raises
        ------
        ValueError
            Fewer than two rows, rows off t_k = k h from t = 0, rho columns
            of another robot, or a robot without a winch.
        """
        if self.rows < 2:
            raise ValueError("the CSV needs at least two rows")
        h = (self.t_last - self.t0) / (self.rows - 1)
        tol = 1e-9 + 1e-6 * abs(h)
        if not (h > 0 and abs(self.step_lo - h) <= tol and abs(self.step_hi - h) <= tol
                and abs(self.t0) < 1e-12):
            raise ValueError("the CSV's rows must be at t_k = k / rate from t = 0 "
                             "(uniform steps)")
        if self.gap > GEOMETRY_TOL:
            raise ValueError(f"the CSV's rho columns differ from |a*_k - p| of the problem's "
                             f"robot by up to {self.gap:.3g} m: the CSV was planned for "
                             "another robot")
        if self.robot.winch is None:
            raise ValueError("the robot has no winch (robot.winch): the drum columns theta_* "
                             "and omega_* cannot be turned into cable lengths")
        return h


def windows(chunks, size: int):
    """Windows of ``size`` + 1 rows from consecutive chunks of rows (dicts of
    columns): rows [0, size], [size, 2 size], ... -- each starts at the row
    the one before ended at -- the last one shorter.  Only the columns the
    simulation reads are kept."""
    buf = None
    for cols in chunks:
        cols = {c: np.asarray(cols[c], dtype=float) for c in COLUMNS}
        buf = cols if buf is None else {c: np.concatenate([buf[c], cols[c]]) for c in buf}
        start, n = 0, len(buf["t"])
        while n - start > size:
            yield {c: v[start:start + size + 1] for c, v in buf.items()}
            start += size
        buf = {c: v[start:] for c, v in buf.items()}
    if buf is not None and len(buf["t"]) > 1:
        yield buf


def array_source(rows):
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
#: :data:`~planner.csvread.READ_CHUNK`, whose text buffers (about 2 kB a row
#: while a chunk is parsed) would otherwise set the peak memory.
STREAM_CHUNK = READ_CHUNK // 4


def csv_source(path, chunk_rows: int = STREAM_CHUNK):
    """A source of :func:`simulate_stream` that reads a CSV file in chunks.

    Each pass reads the file again through :func:`planner.csvread.iter_csv`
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
        Each call gives an iterator of dicts of columns (R,).
    """
    def chunks():
        reader = iter_csv(path, COLUMNS, chunk_rows)
        names = next(reader)
        for data, _ in reader:
            yield {name: data[:, c] for c, name in enumerate(names)}
    return chunks


def hermite(h, y, dy, n_sub):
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


class Lag:
    """First-order lag T y' = u - y of a command u sampled every dt (piecewise
    linear between samples, integrated exactly), starting at rest (y_0 =
    u_0), fed window by window: the filter's state carries over, so the
    output is that of one pass over all samples."""

    def __init__(self, dt: float, lag: float):
        a = math.exp(-dt / lag)
        c = lag / dt * (1 - a)
        self.b, self.a, self.lag = [1 - c, c - a], [1.0, -a], lag
        self.u0 = self.zi = None

    def __call__(self, cmd):
        """y and y' = (u - y) / T of the next samples ``cmd`` (M, k)."""
        from scipy.signal import lfilter
        if self.u0 is None:                 # offset by u_0 so the filter starts at rest
            self.u0, self.zi = cmd[0].copy(), np.zeros((1, cmd.shape[1]))
        y, self.zi = lfilter(self.b, self.a, cmd - self.u0, axis=0, zi=self.zi)
        y += self.u0
        return y, (cmd - y) / self.lag
