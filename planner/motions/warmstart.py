"""Warm starts: a solved point-to-point motion that starts a neighbouring search.

A :class:`WarmStart` is the min-time motion a point-to-point plan found (its
stops, leg durations, node states and jerks, and the grid and constraint
groups it needed).  :meth:`WarmStart.moved` carries it onto other stops by the
map p' = s' + M (p - s), v' = M v, a' = M a, j' = M j, with s, s' the two
starts and M a rotation about the vertical and a scaling of the horizontal
components (and a scaling of the vertical one): a linear map of a motion
of piecewise-constant jerk is one again, so the carried motion obeys the
triple integrator exactly, starts and ends at rest and stops at the new
stops with zero velocity.  The planner
(:class:`planner.motions.point_to_point.PointToPointProblem`) solves from
it first, before its own pendulum-swing guesses, and, when its program is
the warm start's, from the warm start's multipliers too.

A :class:`Restart` is the in-process counterpart for a re-plan of the same
stops (:func:`planner.solve.solve` plans again with narrowed limits when the
smoothed motion loses a margin): the last plan's final solution with its
multipliers and its transcription, from which the re-plan's first solve
starts, without a coarse solve.

A reach map (:mod:`planner.studies.reach`) warm-starts each point by the plan of the
neighbour one step nearer the start: a swing 0.1 m further is a slightly
larger swing of the same shape.
"""

from __future__ import annotations

import base64
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..optimize.transcription.solution import Multipliers

#: Distance below which two stop displacements count as equal, m.
SAME = 1e-9


@dataclass(frozen=True, eq=False)
class WarmStart:
    """A min-time point-to-point motion of piecewise-constant jerk.

    Attributes
    ----------
    stops : ndarray, shape (S + 1, 3)
        Start, targets and end, m.
    durations : ndarray, shape (S,)
        Leg durations, s.
    states : ndarray, shape (S n + 1, 9)
        Node states (p, v, a), m, m/s, m/s^2, on n intervals per leg.
    jerks : ndarray, shape (S n, 3)
        Interval jerks, m/s^3.
    constraints : tuple of str
        The constraint groups of the program that found it.
    fine_groups : tuple of str
        The groups its program also checked half-way between the nodes
        (:class:`planner.optimize.transcription.JerkTranscription`).
    multipliers : planner.optimize.transcription.Multipliers or None
        The multipliers of the solve that found it: of a program of
        ``solved_legs`` segments (the first leg of a mirrored plan) on its
        grid with its groups.  A neighbouring plan of that structure starts
        from them and from the motion carried over, without a coarse solve
        (they are not moved: a warm start, not a solution).
    solved_legs : int
        The segments of that program (0 without multipliers).
    """

    stops: np.ndarray
    durations: np.ndarray
    states: np.ndarray
    jerks: np.ndarray
    constraints: tuple
    fine_groups: tuple = ()
    multipliers: Optional[Multipliers] = None
    solved_legs: int = 0

    def __post_init__(self):
        stops = np.asarray(self.stops, dtype=float).reshape(-1, 3)
        durations = np.asarray(self.durations, dtype=float).reshape(-1)
        states = np.asarray(self.states, dtype=float).reshape(-1, 9)
        jerks = np.asarray(self.jerks, dtype=float).reshape(-1, 3)
        legs = len(stops) - 1
        if legs < 1 or len(durations) != legs or len(jerks) % legs \
                or len(states) != len(jerks) + 1 or not len(jerks):
            raise ValueError(f"a warm start of {legs} legs needs {legs} durations and "
                             "a multiple of them of intervals, with one more node state")
        for name, value in (("stops", stops), ("durations", durations), ("states", states),
                            ("jerks", jerks)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "constraints", tuple(str(c) for c in self.constraints))
        object.__setattr__(self, "fine_groups", tuple(str(c) for c in self.fine_groups))
        if (self.multipliers is None) != (int(self.solved_legs) == 0) \
                or not 0 <= int(self.solved_legs) <= legs:
            raise ValueError(f"a warm start's multipliers need the legs of their program "
                             f"(1 .. {legs}), and those legs the multipliers")
        object.__setattr__(self, "solved_legs", int(self.solved_legs))

    @property
    def nodes_per_segment(self) -> int:
        """Intervals per leg."""
        return len(self.jerks) // len(self.durations)

    def mapping(self, stops) -> Optional[np.ndarray]:
        """The map M (3, 3) that carries this warm start's stops onto ``stops``
        (shape (S + 1, 3), m) about the starts, or None when there is none
        (another leg count, or stops that no such M relates)."""
        stops = np.asarray(stops, dtype=float).reshape(-1, 3)
        if stops.shape != self.stops.shape:
            return None
        d, e = self.stops[1] - self.stops[0], stops[1] - stops[0]
        m = np.eye(3)
        rd, re = np.hypot(d[0], d[1]), np.hypot(e[0], e[1])
        if rd > SAME:
            turn = np.arctan2(e[1], e[0]) - np.arctan2(d[1], d[0])
            c, s = np.cos(turn), np.sin(turn)
            m[:2, :2] = re / rd * np.array([[c, -s], [s, c]])
        elif re > SAME:
            return None
        if abs(d[2]) > SAME:
            m[2, 2] = e[2] / d[2]
        elif abs(e[2]) > SAME:
            return None
        carried = stops[0] + (self.stops - self.stops[0]) @ m.T
        scale = max(1.0, float(np.abs(stops).max()))
        return m if np.abs(carried - stops).max() <= SAME * scale else None

    def leading(self, legs: int) -> "WarmStart":
        """The motion's first ``legs`` legs (up to the stop they end at)."""
        n = self.nodes_per_segment
        keep = self.solved_legs == legs
        return WarmStart(self.stops[:legs + 1], self.durations[:legs], self.states[:legs * n + 1],
                         self.jerks[:legs * n], self.constraints, self.fine_groups,
                         self.multipliers if keep else None, self.solved_legs if keep else 0)

    def moved(self, stops) -> Optional["WarmStart"]:
        """This motion carried onto ``stops`` (:meth:`mapping`), or None."""
        m = self.mapping(stops)
        if m is None:
            return None
        stops = np.asarray(stops, dtype=float).reshape(-1, 3)
        states = self.states.reshape(-1, 3, 3) @ m.T                 # p, v, a rows by M
        states[:, 0] += stops[0] - self.stops[0] @ m.T
        return WarmStart(stops, self.durations, states.reshape(-1, 9), self.jerks @ m.T,
                         self.constraints, self.fine_groups, self.multipliers, self.solved_legs)

    # ------------------------------------------------------------ storage
    def to_dict(self) -> dict:
        """JSON-ready and exact: each array as base64 of its little-endian doubles."""
        def pack(a):
            return base64.b64encode(np.ascontiguousarray(a, dtype="<f8").tobytes()).decode()
        return {"legs": len(self.durations), "nodes_per_segment": self.nodes_per_segment,
                "stops": pack(self.stops), "durations": pack(self.durations),
                "states": pack(self.states), "jerks": pack(self.jerks),
                "constraints": list(self.constraints),
                "fine_groups": list(self.fine_groups), "solved_legs": self.solved_legs,
                **({} if self.multipliers is None else
                   {"lam_g": pack(self.multipliers.lam_g), "lam_x": pack(self.multipliers.lam_x)})}

    @classmethod
    def from_dict(cls, data: dict) -> "WarmStart":
        """The warm start of :meth:`to_dict` (ValueError for anything else; a dict
        stored before ``fine_groups`` and the multipliers were kept has none)."""
        try:
            def unpack(name):
                return np.frombuffer(base64.b64decode(data[name], validate=True), dtype="<f8")
            multipliers = Multipliers(unpack("lam_g"), unpack("lam_x")) \
                if "lam_g" in data else None
            return cls(unpack("stops"), unpack("durations"), unpack("states"),
                       unpack("jerks"), tuple(data["constraints"]),
                       tuple(data.get("fine_groups", ())), multipliers,
                       int(data.get("solved_legs", 0)))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"not a stored warm start: {exc}") from None


@dataclass(frozen=True, eq=False)
class Restart:
    """The final min-time solve of a point-to-point plan, to start a re-plan
    of the same stops with narrowed limits from (kept within one
    :func:`planner.solve.solve` call, never stored).

    Attributes
    ----------
    stops : ndarray, shape (S + 1, 3)
        The stops of the program (start and target of a mirrored plan), m.
    transcription : planner.optimize.transcription.JerkTranscription
        The transcription of the final solve (grid, groups, back-offs).
    solution : planner.optimize.transcription.Solution
        Its solution: scaled vector ``z`` and multipliers.
    program : planner.optimize.transcription.JerkProgram, optional
        The program it solves: a re-plan whose program has other rows (the
        targets of a smoothed motion,
        :func:`planner.motions.point_to_point.program.smoothed_targets`) starts
        from it carried over
        (:meth:`~planner.optimize.transcription.JerkProgram.resample`).
    """

    stops: np.ndarray
    transcription: object
    solution: object
    program: object = None

    def fits(self, stops) -> bool:
        """True when ``stops`` (shape (S + 1, 3), m) are this plan's stops."""
        stops = np.asarray(stops, dtype=float).reshape(-1, 3)
        return stops.shape == self.stops.shape and bool(np.array_equal(stops, self.stops))
