"""Checkpoints of a streamed simulation: a run resumed from a state it passed.

A run of :func:`planner.simulate.simulate_stream` is integrated window by
window, its state carried from one to the next.  Given ``keep=[]`` it
appends a :class:`Checkpoint` at the end of every window: the integrator's
state there, its step count, the winch lags' filter states, the shortest
commanded lengths so far, and what the run's set-up computed (the step,
the assembly, the cable modes).  Given ``since=`` one of them and the rows
from its row on, it goes on from there instead of from rest: the same
windows (they start at multiples of the window's rows), the same step,
the same renormalisations, so the rows after the checkpoint are
integrated exactly as a run over every row would integrate them.

:mod:`planner.online` plays each new leg so: the rows before a leg's
``at`` are the run's as they were played, and so is their simulation, so
only the rows from the last checkpoint before ``at`` are played again.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, fields
from types import SimpleNamespace

import numpy as np


class StepChanged(ValueError):
    """The rows after a checkpoint need another integration step than the
    rows before it were run at (shorter cables: stiffer modes); the run must
    be played again from its start."""


@dataclass(frozen=True, eq=False)
class Checkpoint:
    """The state of a streamed run at a window's last row.

    Attributes
    ----------
    row : int
        The row's index in the run (its first row 0).
    time : float
        Its t, s.
    state : ndarray, shape (B, 19)
        The integrator's state of every case (:class:`planner.simulate.kernel.Integrator`).
    step : int
        Integration steps run so far.
    lags : tuple
        Each case's winch-lag filter (:class:`planner.simulate.lag.Lag`) or None, copied.
    cmd_min : ndarray, shape (3,)
        The shortest length each pair was commanded up to here, m.
    setup : types.SimpleNamespace
        The run's set-up: ``cases``, ``dt``, ``n_sub``, ``window_rows``,
        ``playback``, ``first_cmd`` (the first row's commanded lengths, m),
        ``offset`` (B, 6), ``beta`` (B,), ``omega_max`` and ``omega_axial``
        (B,), ``residuals`` (the start's equilibrium residuals).
    """

    row: int
    time: float
    state: np.ndarray
    step: int
    lags: tuple
    cmd_min: np.ndarray
    setup: SimpleNamespace

    def resumed(self) -> tuple:
        """(state, step, lags, cmd_min) to go on from: copies, so that this
        checkpoint serves again."""
        return self.state.copy(), self.step, copy.deepcopy(list(self.lags)), self.cmd_min.copy()

    def fits(self, cases, playback: str) -> bool:
        """True when a run of ``cases`` (Case) played ``playback`` may go on
        from here: the same cases (every parameter), the same playback."""
        return self.setup.playback == playback and \
            [_key(c) for c in cases] == [_key(c) for c in self.setup.cases]


def _key(case) -> tuple:
    """Every parameter of a :class:`planner.simulate.Case`, comparable."""
    return tuple((f.name, np.asarray(getattr(case, f.name), dtype=float).tobytes())
                 if getattr(case, f.name) is not None else (f.name, None)
                 for f in fields(case))


def last_before(checkpoints, row: int):
    """The last of ``checkpoints`` (in run order) at or before ``row``, or None."""
    best = None
    for c in checkpoints:
        if c.row <= row:
            best = c
    return best
