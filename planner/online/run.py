"""The run of an online session: its legs' motions joined in time.

A leg's motion (:class:`~planner.optimize.transcription.JerkTrajectory`)
starts at the run time where it takes over; the run is each leg up to the
next one's start, and the last one whole (:class:`RunMotion`).  The drive
plays the run smoothed for elastic cables (:func:`smoothed_run`): the
convolution of :mod:`planner.optimize.smoothing`, whose value at t depends
on the run before t only, so a leg that takes over at ``at`` leaves every
row before ``at`` as it was, and the rows after it join them with a
continuous jerk.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..feasibility.trajectory import Trajectory, played_in_turn, times
from ..optimize.smoothing import Smoothed, smooth


class RunMotion(Trajectory):
    """Motions played one after another, each from its start time on.

    Parameters
    ----------
    starts : sequence of float
        The run time at which each motion takes over, s, increasing from 0.
    motions : sequence of Trajectory
        Each starts from the state of the one before at its start time
        (the caller ensures it); the last one ends at rest.

    Raises
    ------
    ValueError
        When the starts do not increase from 0 or do not match the motions.
    """

    def __init__(self, starts: ArrayLike, motions: Sequence[Trajectory]):
        self.starts = np.asarray(starts, dtype=float).reshape(-1)
        self.motions = list(motions)
        if len(self.starts) != len(self.motions) or not self.motions or self.starts[0] != 0.0 \
                or np.any(np.diff(self.starts) <= 0):
            raise ValueError(f"the starts {self.starts.tolist()} must increase from 0, one a "
                             f"motion ({len(self.motions)})")
        super().__init__(float(self.starts[-1] + self.motions[-1].duration), self._evaluate_run)
        #: Every motion's antiderivatives are in closed form (:meth:`integrals`).
        self.has_integrals = all(m.has_integrals for m in self.motions)

    def _evaluate_run(self, t):
        return played_in_turn(self.motions, self.starts, t)

    def integrals(self, t) -> tuple:
        """:meth:`~planner.feasibility.trajectory.Trajectory.integrals` of the
        run, from its motions': motion i (from s_i, its own start at c_i, up
        to the next start e_i) adds A_i(u) = P1_i(u) + (c_i - p(0)) u to P1
        and B_i(u) = P2_i(u) + (c_i - p(0)) u^2 / 2 to P2, u = min(t, e_i) -
        s_i, and past e_i A_i(e_i - s_i) (t - e_i) to P2."""
        t = times(t)
        p0 = self.positions(np.zeros(1))[0]
        out1, out2 = np.zeros((len(t), 3)), np.zeros((len(t), 3))
        ends = np.append(self.starts[1:], np.inf)
        for s, e, motion in zip(self.starts, ends, self.motions):
            here = np.flatnonzero(t > s)
            if not len(here):
                break                              # the later motions start later still
            x = t[here]
            c = motion.positions(np.zeros(1))[0] - p0
            if e <= x.min():                       # played whole before every time
                i1, i2 = motion.integrals([e - s])
                a, b = i1[0] + c * (e - s), i2[0] + c * ((e - s) ** 2 / 2)
                out1[here] += a
                out2[here] += b + a * (x - e)[:, None]
                continue
            u = np.minimum(x, e) - s
            i1, i2 = motion.integrals(u)
            out1[here] += i1 + c * u[:, None]
            out2[here] += i2 + c * (u * u / 2)[:, None]
            past = x > e
            if past.any():
                a = motion.integrals([e - s])[0][0] + c * (e - s)
                out2[here[past]] += a * (x[past] - e)[:, None]
        return out1, out2

    def positions(self, t) -> np.ndarray:
        """The positions alone, m, shape (N, 3)."""
        t = np.clip(times(t), 0.0, self.duration)
        k = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.motions) - 1)
        out = np.empty((len(t), 3))
        for i in np.unique(k):
            sel = k == i
            out[sel] = self.motions[i].positions(t[sel] - self.starts[i])
        return out

    def taken_over(self, at: float, motion: Trajectory) -> "RunMotion":
        """This run with ``motion`` taking over at ``at`` (s): the legs that
        start at or after ``at`` are dropped."""
        keep = self.starts < at
        return RunMotion(np.append(self.starts[keep], at),
                         [m for m, k in zip(self.motions, keep) if k] + [motion])


def smoothed_run(run: RunMotion, width: float) -> Smoothed:
    """The run convolved with the triangular kernel of width ``width`` (s),
    with no stop correction: it passes each target a h^2 / 12 away (a the
    acceleration there, h = width / 2), nearly at rest."""
    run.stop_times = ()
    return smooth(run, width)


def joined_rows(run_rows: Optional[dict], leg_rows: dict, at: float) -> dict:
    """The rows the drive plays with a leg taking over at ``at`` (s): the
    run's rows before ``at``, then the leg's (its rows from ``at`` on).

    Parameters
    ----------
    run_rows : dict of str -> ndarray, shape (N,), or None
        The rows so far, on the run's clock (None before the first leg).
    leg_rows : dict of str -> ndarray, shape (M,)
        The accepted leg's (:attr:`planner.online.answer.Leg.rows`), the
        same columns.
    at : float
        The leg's ``at``, s.

    Returns
    -------
    dict of str -> ndarray
        New arrays; ``run_rows`` is left as it was.
    """
    if run_rows is None:
        return {c: np.array(v) for c, v in leg_rows.items()}
    keep = run_rows["t"] < at
    return {c: np.concatenate([run_rows[c][keep], leg_rows[c]]) for c in leg_rows}
