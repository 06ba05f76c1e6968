"""The geometric path between stops: one quintic spline per segment.

The stops (first and last waypoint always) split the waypoints into
segments; each is a quintic interpolating spline p(s) in the chord-length
parameter s, with p'' = p''' = 0 at its ends, except where it leaves a
turning point (a stop outside the static workspace): there it leaves along
minus the arrival tangent (:mod:`planner.motions.path`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional, Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline, make_interp_spline

from ...feasibility.constraints import limit
from ...robot.workspace import in_static_workspace

if TYPE_CHECKING:
    from ...robot.robot import Robot


@dataclass
class Segment:
    """The geometric path between two consecutive stops.

    Attributes
    ----------
    index : int
        0-based segment number (segment k runs from stop k to stop k + 1).
    first, last : int
        Waypoint indices at its ends.
    spline : scipy.interpolate.BSpline
        p(s), quintic, s in [0, length], values (3,) in m; ``spline(s, k)``
        is the k-th derivative.
    length : float
        Parameter range S, m (the chord length through the waypoints).
    start_turn, end_turn : bool
        Whether the segment starts / ends at a turning point (a stop outside
        the static workspace); otherwise at a rest.
    """

    index: int
    first: int
    last: int
    spline: BSpline
    length: float
    start_turn: bool = False
    end_turn: bool = False

    def derivatives(self, s: ArrayLike) -> tuple:
        """p(s) and its first three s-derivatives.

        Parameters
        ----------
        s : array_like, shape (N,)
            Path parameter, m; clipped to [0, length].

        Returns
        -------
        p, d1, d2, d3 : ndarray, shape (N, 3)
            m, dimensionless, 1/m, 1/m^2.
        """
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        return tuple(self.spline(s, k) for k in range(4))

    def label(self) -> str:
        """E.g. ``"segment 1 (waypoints 0 -> 1)"``, numbered from 1 for people."""
        return f"segment {self.index + 1} (waypoints {self.first} -> {self.last})"


def build_segments(robot: Robot, waypoints: ArrayLike, stops: Sequence[int]) -> list:
    """Split the waypoints at the stops and fit one quintic spline per segment.

    Each spline has p'' = p''' = 0 at both ends, except at the start of a
    segment that leaves a turning point: there p' is minus the previous
    segment's end tangent and p'' = 0.

    Parameters
    ----------
    robot : Robot
    waypoints : array_like, shape (n, 3)
        m; n >= 2.
    stops : sequence of int
        Waypoint indices reached with zero velocity (0 and n - 1 are added).

    Returns
    -------
    list of Segment

    Raises
    ------
    ValueError
        When two consecutive waypoints coincide or a stop index is out of
        range.
    """

    pts = np.asarray(waypoints, dtype=float).reshape(-1, 3)
    n = len(pts)
    if n < 2:
        raise ValueError("a path needs at least two waypoints")
    bad = [k for k in stops if not 0 <= int(k) < n]
    if bad:
        raise ValueError(f"stop index {bad[0]} is not a waypoint (there are {n}, from 0)")
    marks = sorted(set(int(k) for k in stops) | {0, n - 1})
    chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    for k, c in enumerate(chords):
        if c <= 1e-9:
            raise ValueError(f"waypoints {k} and {k + 1} coincide: a path cannot pass the "
                             "same point twice in a row")
    turning = {k: not bool(in_static_workspace(robot, pts[k], limit(robot, "tension")[0])[0])
               for k in marks[1:-1]}
    segments = []
    tangent: Optional[np.ndarray] = None    # the end tangent of the segment before
    zero = np.zeros(3)
    for j, (a, b) in enumerate(zip(marks, marks[1:])):
        s = np.concatenate([[0.0], np.cumsum(chords[a:b])])
        start_turn = turning.get(a, False)
        if start_turn:
            assert tangent is not None      # the first mark is never a turn
            start_bc = [(1, -tangent), (2, zero)]
        else:
            start_bc = [(2, zero), (3, zero)]
        spline = make_interp_spline(s, pts[a:b + 1], k=5,
                                    bc_type=(start_bc, [(2, zero), (3, zero)]), axis=0)
        seg = Segment(j, a, b, spline, float(s[-1]), start_turn, turning.get(b, False))
        tangent = spline(seg.length, 1)
        segments.append(seg)
    return segments


def point_text(p: ArrayLike) -> str:
    """A point for a message, e.g. ``"[0.7, 0, -1.2]"`` (4 significant digits)."""
    return "[" + ", ".join(f"{x:.4g}" for x in np.asarray(p, dtype=float)) + "]"
