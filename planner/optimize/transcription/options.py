"""The jerk transcription as a strategy object: its options (grid, check
points, back-offs, constraint groups, bounds) and :meth:`transcribe`."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Optional

from .program import JerkProgram
from .rows import GROUPS

if TYPE_CHECKING:
    from ...robot.robot import Robot


@dataclass(frozen=True)
class JerkTranscription:
    """The C2 transcription: exact triple integrator, piecewise-constant jerk.

    Parameters
    ----------
    nodes_per_segment : int
        Intervals n per segment (a segment's grid has n + 1 nodes).
    samples_per_interval : int
        Path-constraint points per interval, at t_k + i h / m for
        i = 0 .. m - 1 (and the last node): 1 = nodes, 2 = nodes and midpoints.
    fine_groups : tuple of str
        Groups (of ``constraints``) also checked half-way between those
        points, at t_k + (i + 1/2) h / m: the rows a motion dips through
        between the check points (e.g. the tensions of a far swing), without
        the cost of checking every group there.
    tension_backoff : float
        b_tau, N, taken off both tension limits.
    length_backoff : float
        b_len, m, on the depth below Pi and the cable-length limits.
    kappa_backoff : float
        b_kappa, added to the constraint-singularity margin.
    winch_backoff : float
        b_w, fraction of each winch limit held in reserve.
    constraints : tuple of str
        The groups of :data:`GROUPS` to impose (a planner may screen out
        groups that cannot bind and verify the result).
    jerk_limit : float or None
        Optional bound on each Cartesian jerk component, m/s^3.
    duration_bounds : (float, float)
        Bounds on each segment duration T_s, s.
    smoothed_reach : int
        > 0: hold the tension rows on the motion smoothed by a triangular
        kernel too, at every node, from the jerks of this many intervals on
        either side (:mod:`.smoothed`; the kernel's half-width is the
        program's variable ``kernel_half``, which the planner fixes); 0:
        no such rows.

    The back-offs, ``jerk_limit`` and ``duration_bounds`` only set bounds:
    two transcriptions with the same :meth:`structure` give the same
    program, and :meth:`JerkProgram.retune` moves a built one to the other's
    bounds without rebuilding its solver.
    """

    nodes_per_segment: int = 25
    samples_per_interval: int = 2
    fine_groups: tuple = ()
    tension_backoff: float = 0.05
    length_backoff: float = 1e-3
    kappa_backoff: float = 1e-3
    winch_backoff: float = 0.01
    constraints: tuple = GROUPS
    jerk_limit: Optional[float] = None
    duration_bounds: tuple[float, float] = (0.05, 60.0)
    smoothed_reach: int = 0

    def with_options(self, **changes) -> "JerkTranscription":
        """A copy with some options changed (e.g. a larger back-off)."""
        return replace(self, **changes)

    def structure(self) -> tuple:
        """The options that shape the program (the others are bounds only)."""
        return (self.nodes_per_segment, self.samples_per_interval, tuple(self.constraints),
                tuple(self.fine_groups), self.smoothed_reach)

    def transcribe(self, robot: Robot, segments: int) -> "JerkProgram":
        """Build the program of ``segments`` segments for ``robot``.

        Parameters
        ----------
        robot : Robot
        segments : int
            Number S of segments of free duration.

        Returns
        -------
        JerkProgram
            Dynamics and path constraints; no boundary condition and a zero
            objective.
        """
        return JerkProgram(self, robot, int(segments))
