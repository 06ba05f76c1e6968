"""Verify and refine: the one loop by which the planners make a solved
motion pass the verifier, and its two presets.

A transcription constrains the motion at its check points; the verifier
samples it at the output rate.  When the verifier rejects a solved motion,
:meth:`Refinement.next` gives the transcription of the next solve:

1. a violated group that the program left out (:data:`GROUPS`) is added;
2. a group that was in the program was violated between its check points:
   its back-off is raised, or the grid is refined (twice the intervals per
   segment);
3. None when nothing the program holds can cure the violation.

:func:`solve_refined` runs solve, verify, :meth:`Refinement.next` for a
number of rounds.  The presets reproduce the planners' two policies:

- :data:`PERIODIC` (periodic orbits and their transitions): left-out
  groups are added alone; otherwise every back-off doubles (plus a step),
  whatever was violated; the grid stays.
- :data:`POINT_TO_POINT`: left-out groups are added, and in the same round
  each violated group of the program gets a back-off 1.5 times its
  violation larger; a large violation (over three back-offs) or a second
  one of the same group refines the grid instead, up to
  ``max_nodes_per_segment``, and then checks the violated groups half-way
  between the check points too (``fine_groups``, when ``fine_last``);
  interference (no group) ends the refinement.

The two back-off rules differ in substance (one is blind to the size of the
violation, the other measures it), so they stay two rules of one mechanism.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Optional, cast

from ...feasibility.constraints import CONSTRAINTS
from ...feasibility.retry import retry
from .rows import GROUPS

if TYPE_CHECKING:
    from .options import JerkTranscription
    from ...robot.robot import Robot
    from ...feasibility.verify import Report

#: The back-off rules of :class:`Refinement`.
BACKOFF_RULES = ("doubled", "measured")


@dataclass(frozen=True)
class Refinement:
    """How a transcription changes after the verifier rejected its motion.

    Parameters
    ----------
    backoffs : str
        ``"doubled"``: the tension, length and winch back-offs become
        2 b + 0.05 N, 2 b + 5 mm and min(2 b + 0.01, 0.2), whatever was
        violated.  ``"measured"``: each violated group's back-off grows by
        1.5 times its violation (a winch row's as a fraction of its limit,
        up to 0.3); a violation over three back-offs, or of a group raised
        before, asks for a finer grid.
    missing_alone : bool
        True: a round that adds left-out groups changes nothing else.
    outside_ends : bool
        True: a violation of no group (cable interference) ends the
        refinement (:meth:`next` returns None).
    max_nodes_per_segment : int or None
        Finest grid, intervals per segment (None: the grid is never refined).
    fine_last : bool
        True: once the grid is the finest, a refinement checks the violated
        groups half-way between the check points too (adds them to
        ``fine_groups``) before it falls back on their back-offs.
    """

    backoffs: str
    missing_alone: bool
    outside_ends: bool
    max_nodes_per_segment: Optional[int] = None
    fine_last: bool = False

    def __post_init__(self):
        if self.backoffs not in BACKOFF_RULES:
            raise ValueError(f"unknown back-off rule {self.backoffs!r}; known: {BACKOFF_RULES}")

    def next(self, tr: JerkTranscription, report: Report, robot: Robot,
             raised: Optional[set] = None) -> Optional[JerkTranscription]:
        """The transcription of the next solve, or None when no change can help.

        Parameters
        ----------
        tr : JerkTranscription
            The transcription of the rejected motion.
        report : planner.feasibility.verify.Report
            The verifier's report on it (infeasible).
        robot : Robot
        raised : set of str, optional
            The groups whose back-off was raised in earlier rounds of the
            same start (updated here; cleared when the grid is refined).
        """
        raised = set() if raised is None else raised
        violated = report.violations
        if self.outside_ends and any(c.name not in GROUPS for c in violated):
            return None
        groups = set(tr.constraints)
        missing = {c.name for c in violated if c.name in GROUPS and c.name not in groups}
        added = {"constraints": tuple(g for g in GROUPS if g in groups | missing)} \
            if missing else {}
        if missing and self.missing_alone:
            return tr.with_options(**added)
        if self.backoffs == "doubled":
            changes, regrid = doubled(tr), False
        else:
            changes, regrid = measured(tr, [c for c in violated if c.name not in missing],
                                       robot, raised)
        if regrid:
            finer = self._finer(tr, {c.name for c in violated if c.name in groups})
            if finer:
                changes = finer
                raised.clear()                   # the finer grid starts afresh
            elif not changes:
                return None
        return tr.with_options(**added, **changes)

    def _finer(self, tr: JerkTranscription, violated: set) -> dict:
        """The options of the next finer grid for the ``violated`` groups of
        the program ({} when there is none): twice the intervals per
        segment, or, on the finest grid, those groups checked half-way too."""
        top = self.max_nodes_per_segment
        if top is None:
            return {}
        if tr.nodes_per_segment * 2 <= top:
            return {"nodes_per_segment": tr.nodes_per_segment * 2}
        fine = set(tr.fine_groups) | violated
        if self.fine_last and fine != set(tr.fine_groups):
            return {"fine_groups": tuple(g for g in GROUPS if g in fine)}
        return {}


def doubled(tr: JerkTranscription) -> dict:
    """The ``"doubled"`` back-offs: tension 2 b + 0.05 N, length 2 b + 0.005 m,
    winch min(2 b + 0.01, 0.2) (the constraint-singularity back-off stays)."""
    return {"tension_backoff": 2 * tr.tension_backoff + 0.05,
            "length_backoff": 2 * tr.length_backoff + 0.005,
            "winch_backoff": min(2 * tr.winch_backoff + 0.01, 0.2)}


#: Smallest raise of a violated group's ``"measured"`` back-off (margins in
#: the row's unit), as a fraction of the back-off.
MIN_RAISE = 0.25


def measured(tr: JerkTranscription, violated: list, robot: Robot, raised: set) -> tuple:
    """The ``"measured"`` back-offs of the violated groups of the program:
    (changes, regrid).

    A group's back-off grows by 1.5 times its violation, and by at least
    :data:`MIN_RAISE` of itself (margins in the row's unit add up over the
    groups that share a back-off; a winch row's, relative to its limit,
    take the largest, at most 0.3).  ``regrid`` when a violation exceeds
    three back-offs or its group is in ``raised`` (updated here).

    The floor matters on the finest grid, where a violation is answered by
    the back-off alone: a motion that rides tau_min dips below it by a few
    micronewtons between its nodes again and again when each round raises
    the back-off by no more than that dip.
    """
    changes: dict[str, Any] = {}
    regrid = False
    for c in violated:
        row = CONSTRAINTS[c.name]
        key = cast(str, row.backoff)                    # the groups of GROUPS have one
        if row.order is None:                            # margin in the row's unit
            current = changes.get(key, getattr(tr, key))
            if -c.margin > 3 * getattr(tr, key) or c.name in raised:
                regrid = True
            changes[key] = current + max(-1.5 * c.margin, MIN_RAISE * getattr(tr, key))
        else:                                            # winch rows: margin in rad/s^k
            excess = -c.margin / row.limit(robot)
            if excess > 3 * getattr(tr, key) or c.name in raised:
                regrid = True
            changes[key] = min(0.3, max(changes.get(key, 0.0), getattr(tr, key) + 1.5 * excess))
        raised.add(c.name)
    return changes, regrid


#: Periodic orbits and transitions (:mod:`planner.motions.periodic_opt`).
PERIODIC = Refinement(backoffs="doubled", missing_alone=True, outside_ends=False)
#: Point-to-point motions (:mod:`planner.motions.point_to_point`): grids up
#: to 80 intervals per leg, then the violated groups checked half-way
#: between the nodes too (see docs/design-studies.md for what it saves).
POINT_TO_POINT = Refinement(backoffs="measured", missing_alone=False, outside_ends=True,
                            max_nodes_per_segment=80, fine_last=True)


def solve_refined(solve: Callable, tr: JerkTranscription, robot: Robot, refinement: Refinement,
                  rounds: int, raised: Optional[set] = None):
    """Solve, verify and refine, up to ``rounds`` solves: the last outcome
    (the planners' one retry policy, :func:`planner.feasibility.retry.retry`).

    Parameters
    ----------
    solve : callable
        ``solve(tr, previous) -> (outcome, rejected)``: solves on ``tr``
        (``previous`` is the last outcome, None at first) and verifies.
        ``outcome`` None: nothing was solved (e.g. out of budget), the last
        outcome stands; ``rejected`` the verifier's report that asks for
        another round, None when this outcome is final (verified, or the
        solver failed).
    tr : JerkTranscription
        The first round's transcription.
    robot : Robot
    refinement : Refinement
        :data:`PERIODIC` or :data:`POINT_TO_POINT`.
    rounds : int
        Solves at most.
    raised : set, optional
        The memory of :meth:`Refinement.next` over the rounds (a new set
        by default).

    Returns
    -------
    object or None
        The last outcome (None when nothing was solved).
    """
    memory: set = set() if raised is None else raised
    last, _ = retry(solve, lambda tried, report: refinement.next(tried, report, robot, memory),
                    tr, rounds)
    return last
