"""The winch's first-order lag T y' = u - y, as the simulation plays it.

A command u sampled every dt, piecewise linear between its samples and
integrated exactly over each step, obeys the recursion

    y[n] = a y[n-1] + (1 - c) x[n] + (c - a) x[n-1],   a = exp(-dt / T),
    c = (T / dt)(1 - a),

with x = u - u[0] (the lag starts at rest, y[0] = u[0]).  :class:`Lag`
runs it window by window in numpy (SciPy's filters cost a second of import),
in blocks of :data:`BLOCK` samples, each a prefix scan (:func:`recurrence`)
from the carry of the block before.  The blocks are fixed on the run's
samples, not on the windows: the first sample alone, then every
:data:`BLOCK` from sample 1.  So windows that end on a block's end give
the same doubles however the run is split; the simulation's do (the first
sample and whole multiples of 256 rows, then whole multiples of 256 rows).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

#: Samples of one scan (:func:`recurrence`), counted from the run's second
#: sample whatever the windows.
BLOCK = 256


def recurrence(e: np.ndarray, a: float) -> np.ndarray:
    """y[n] = a y[n-1] + e[n] along axis 0, y[-1] = 0.

    A Hillis-Steele prefix scan: pass k adds a^(2^k) times the partial sums
    2^k samples back, so after ceil(log2 M) passes y[n] = sum_i a^(n-i)
    e[i].  Every term is e times a power of a <= 1, so rounding does not
    grow with n (a sequential loop's would as n eps at worst).

    Parameters
    ----------
    e : ndarray, shape (M, k)
    a : float
        In [0, 1].

    Returns
    -------
    ndarray, shape (M, k)
    """
    y = np.array(e, dtype=float)
    shift, weight = 1, a
    while shift < len(y) and weight > 0.0:
        y[shift:] += weight * y[:-shift]          # the right side is read first
        shift, weight = 2 * shift, weight * weight
    return y


class Lag:
    """First-order lag T y' = u - y of a command u sampled every dt
    (piecewise linear between samples, integrated exactly), starting at
    rest (y_0 = u_0), fed window by window: its state carries over, so the
    output is that of one pass over all samples, to the last bit, when the
    windows end on blocks' ends (module docstring).  The
    ``linear`` playback's command is piecewise linear between its samples
    (the rows are samples), so its lag is exact; the ``cubic`` one's is
    exact for the Hermite sampled at the step (an error O(dt^2) between the
    samples).

    Parameters
    ----------
    dt : float
        Sample interval, s.
    lag : float
        T, s, > 0.
    """

    def __init__(self, dt: float, lag: float):
        self.a = math.exp(-dt / lag)
        self.c = lag / dt * (1 - self.a)
        self.lag = lag
        self.u0: Optional[np.ndarray] = None      # the first sample, (k,)
        self.carry = np.zeros(0)                   # a y + (c - a) x at the last sample, (k,)
        self.count = 0                   # samples filtered so far

    def __call__(self, cmd: np.ndarray) -> tuple:
        """y and y' = (u - y) / T at the next samples ``cmd`` (M, k)."""
        cmd = np.asarray(cmd, dtype=float)
        if self.u0 is None:
            self.u0, self.carry = cmd[0].copy(), np.zeros(cmd.shape[1])
        u0 = self.u0
        x = cmd - u0
        y = np.empty_like(x)
        start = 0
        while start < len(x):                     # blocks fixed on the run's samples
            done = self.count + start
            stop = min(len(x), start + (1 if done == 0 else BLOCK - (done - 1) % BLOCK))
            y[start:stop] = self._block(x[start:stop])
            start = stop
        self.count += len(x)
        y += u0
        return y, (cmd - y) / self.lag

    def _block(self, x: np.ndarray) -> np.ndarray:
        """y - u_0 over one block of x (B, k), the carry updated."""
        e = (1 - self.c) * x
        e[1:] += (self.c - self.a) * x[:-1]
        e[0] += self.carry
        y = recurrence(e, self.a)
        self.carry = self.a * y[-1] + (self.c - self.a) * x[-1]
        return y
