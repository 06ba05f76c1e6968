"""What one IPOPT solve of a jerk program returns, and the multipliers
that warm-start the next."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np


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
