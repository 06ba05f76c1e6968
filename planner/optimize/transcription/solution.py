"""What one IPOPT solve of a jerk program returns, the multipliers that
warm-start the next, and the layout the program's parts share."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Optional

import numpy as np

if TYPE_CHECKING:
    from .rows import PathRows


@dataclass
class Solution:
    """One IPOPT solve of a :class:`JerkProgram`.

    Attributes
    ----------
    success : bool
        IPOPT converged (``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``).
    status : str
        IPOPT's return status.
    x : ndarray, shape (K + 1, 9)
        Node states (p, v, a): m, m/s, m/s^2.
    jerk : ndarray, shape (K, 3)
        Jerk of each interval, m/s^3.
    durations : ndarray, shape (S,)
        Segment durations, s.
    extras : dict of str -> ndarray
        Values of the variables a planner added (:meth:`JerkProgram.add_variable`).
    objective : float
    iterations : int
        IPOPT iterations.
    solve_time : float
        Wall time of the IPOPT call, s.
    max_violation : float
        Violation of the most violated constraint at the returned point, as
        IPOPT sees the rows (a winch row as a fraction of its limit), given
        in the constraint's unit (dynamics defects in scaled units).
    worst : str
        That constraint, where and when (empty if none is violated).
    z, lam_x, lam_g : ndarray
        Scaled primal vector and multipliers (for warm starts).
    """

    success: bool
    status: str
    x: np.ndarray
    jerk: np.ndarray
    durations: np.ndarray
    extras: dict
    objective: float
    iterations: int
    solve_time: float
    max_violation: float
    worst: str
    z: Optional[np.ndarray] = field(repr=False, default=None)
    lam_x: Optional[np.ndarray] = field(repr=False, default=None)
    lam_g: Optional[np.ndarray] = field(repr=False, default=None)


@dataclass
class Multipliers:
    """Multipliers to warm-start a solve (:meth:`JerkProgram.resample`).

    Attributes
    ----------
    lam_g : ndarray, shape (rows,)
        Of the constraint rows.
    lam_x : ndarray, shape (variables,)
        Of the (scaled) variable bounds.
    """

    lam_g: np.ndarray
    lam_x: np.ndarray


class ProgramLayout:
    """The layout of a :class:`~planner.optimize.transcription.program.JerkProgram`
    that its parts (its solving and its starting points) read: set by
    ``JerkProgram.__init__``, declared here for the type checker only."""

    n: int
    segments: int
    intervals: int
    path: PathRows
    check_row: np.ndarray
    check_at: np.ndarray
    check_share: np.ndarray
    _vars: list[tuple[str, Any, tuple[int, int], np.ndarray]]   # name, MX, shape, scale
    _z0: list[np.ndarray]
    _gblocks: list[tuple[int, int, tuple]]      # offset, size, (kind, ...)
