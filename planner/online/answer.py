"""What the online planner answers: an accepted :class:`Leg` (its rows,
verified) or a :class:`Refusal` (one line; the running leg stands)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Union

import numpy as np

from ..feasibility.stats import GateSummary


@dataclass(frozen=True)
class Leg:
    """An accepted leg.

    Attributes
    ----------
    at : float
        The run time at which it takes over, s (on the row grid).
    reach : float
        When the played motion passes closest to the target, s.
    end : float
        When it has come to rest at the end point, s.
    target : ndarray, shape (3,)
        m.
    miss_m : float
        How far the played motion passes from the target, m: the leg's
        rows hold the smoothed pass on the target at rest
        (:func:`planner.motions.point_to_point.program.smoothed_targets`),
        so this is the solver's tolerance, micrometres.
    rows : dict of str -> ndarray
        The CSV's columns (:func:`planner.export.export.csv_columns`) of the
        rows t = k / rate from ``at`` to ``end``, on the run's clock.
    solve_ms, total_ms : float
        The planner's time (its last plan), and the whole request's (every
        plan and check included), ms.
    gate : GateSummary or None
        The elastic gate's figures of the run from its last checkpoint before
        ``at`` on (None when not simulated).
    kept_miss_m : float or None
        For an append: how far the played run now passes the target of the
        leg it took over from, m.  An append from the pass leaves it as it
        was (the solver's tolerance); one from the planned reach
        (:meth:`~planner.online.planner.OnlinePlanner.append`'s fallback)
        holds it within 20 um, one taking over after the pass (0.05 s
        after it, or where the running leg comes to rest) leaves it as it
        was, and the last fallback says what leaving it free cost (up to
        about 2 mm).  None for a start or a retarget.
    joint : float
        The run time at which its motion joins the run, s: the running
        leg's first node at or after ``at`` (:func:`.leg.node_after`; the
        rows between are the running leg's); 0 for a start.
    """

    at: float
    reach: float
    end: float
    target: np.ndarray
    miss_m: float
    rows: dict = field(repr=False)
    solve_ms: float
    total_ms: float
    gate: Optional[GateSummary] = field(default=None, repr=False)
    kept_miss_m: Optional[float] = None
    joint: float = 0.0
    ok = True


@dataclass(frozen=True)
class Refusal:
    """A refused request: ``error``, one line; the running leg stands."""

    error: str
    ok = False


Answer = Union[Leg, Refusal]
