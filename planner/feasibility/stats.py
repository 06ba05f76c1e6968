"""``planner.feasibility.stats``: the typed records a plan reports.

:class:`PlanDetails` is :attr:`planner.feasibility.result.Result.details`:
what every planner reports about its solve (:class:`SolveStats`, with one
:class:`SolveRecord` per solve of a point-to-point plan), what the planner
of the motion's type found (:class:`PointToPointStats`,
:class:`PeriodicStats`, :class:`PathStats`), what :func:`planner.solve.solve`
adds (:class:`SmoothingStats`, the lead-in moves) and the elastic gate's
summary (:class:`GateSummary`, also the sidecar's ``simulation`` block).

Every record is a frozen dataclass whose :meth:`Record.to_dict` is its JSON
object (the ``--json`` output and the sidecar are made from it): one key a
field, in the order of the fields, nested records as objects, tuples and
numpy arrays as lists, numpy scalars as plain numbers.  One unit
convention: a dimensional field's name ends in its unit (``_s``, ``_m``,
``_N``, ``_rad_s``, ``_deg``); a field without a suffix is a count, a
ratio, a label or a flag.

This module imports nothing of the package: it sits in the contract layer,
under the planners, the gate and the dispatcher that fill it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Optional, Tuple, Union

import numpy as np


def plain(value):
    """A value as JSON-ready Python: a :class:`Record` as its :meth:`~Record.to_dict`,
    mappings with string keys, tuples, lists and arrays as lists, numpy
    scalars as ``int``, ``float`` or ``bool`` (non-finite numbers are kept:
    :func:`planner.files.strictjson.json_safe` nulls them when written)."""
    if isinstance(value, Record):
        return value.to_dict()
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


class Record:
    """The base of the records: :meth:`to_dict` made from the fields."""

    def to_dict(self) -> dict:
        """The record's JSON object: ``{field name: plain value}``, in field order
        (:func:`plain`; None is ``null``)."""
        return {f.name: plain(getattr(self, f.name))
                for f in fields(self)}  # type: ignore[arg-type]  # every Record is a dataclass


def floats(values) -> Tuple[float, ...]:
    """A sequence or array of numbers as a tuple of plain floats."""
    return tuple(float(v) for v in np.ravel(np.asarray(values, dtype=float)))


# ------------------------------------------------------------------ the solve


@dataclass(frozen=True)
class SolveRecord(Record):
    """One IPOPT solve of a point-to-point plan.

    Attributes
    ----------
    guess : str
        Where it started (``"swing"``, ``"swing (coarse)"``, ``"warm start"``, ...).
    status : str
        IPOPT's return status.
    verified : bool
        The verifier passed its motion at the output rate.
    iterations : int
        IPOPT iterations (-1 when unknown).
    solve_time_s : float
        Wall time of the solve, s.
    duration_s : float
        Duration of its motion (the half swing of a mirrored plan), s.
    nodes_per_segment : int
        Transcription nodes per leg.
    constraint_count : int
        Constraint groups in its program.
    """

    guess: str
    status: str
    verified: bool
    iterations: int
    solve_time_s: float
    duration_s: float
    nodes_per_segment: int
    constraint_count: int


@dataclass(frozen=True)
class SolveStats(Record):
    """What every planner reports about its solve.

    Attributes
    ----------
    plan_time_s : float
        Wall time of the planner, s (before smoothing and the gate).
    solve_time_s : float or None
        Time spent in the solvers, s: IPOPT (point-to-point, the optimised
        periodic curves), the TOPP-RA tries (path, from the start of the
        plan); None for the closed-form periodic ellipse.
    ipopt_iterations : int or None
        IPOPT iterations over every solve; None where there is no IPOPT
        (path, periodic ellipse).
    solves : tuple of SolveRecord
        Every solve of a point-to-point plan, in order (empty for the others).
    """

    plan_time_s: float = 0.0
    solve_time_s: Optional[float] = None
    ipopt_iterations: Optional[int] = None
    solves: Tuple[SolveRecord, ...] = ()


# ------------------------------------------------------------------ per motion


@dataclass(frozen=True)
class PointToPointStats(Record):
    """What the point-to-point planner found (:mod:`planner.motions.point_to_point`).

    The fields after ``objective`` describe the final solve (None when the
    plan stopped before one: targets that cannot be reached).

    Attributes
    ----------
    type : str
        ``"point-to-point"``.
    objective : str
        ``min-time``, ``min-jerk`` or ``max-margin``.
    start : str or None
        Where the final solve started (:attr:`SolveRecord.guess`).
    durations_s : tuple of float or None
        The legs' durations, s (both halves of a mirrored plan that succeeded).
    duration_s : float or None
        Their sum, s.
    mirrored : bool
        A successful plan that is a half swing joined to its reverse.
    final_iterations : int or None
        IPOPT iterations of the final solve.
    final_solve_time_s : float or None
        Wall time of the final solve, s.
    nodes_per_segment, samples_per_interval : int or None
        The final transcription's grid.
    fine_groups : tuple of str
        Constraint groups checked between the nodes.
    tension_backoff_N : float or None
        The transcription's tension back-off, N.
    constraints : tuple of str
        Constraint groups of the final program.
    min_time_duration_s : float or None
        Another objective: the min-time motion's duration, s.
    min_time_durations_s : tuple of float or None
        Its legs' durations, s.
    margin_N : float or None
        ``max-margin``: the tension margin reached, N.
    """

    type: str = field(default="point-to-point", init=False)
    objective: str = "min-time"
    start: Optional[str] = None
    durations_s: Optional[Tuple[float, ...]] = None
    duration_s: Optional[float] = None
    mirrored: bool = False
    final_iterations: Optional[int] = None
    final_solve_time_s: Optional[float] = None
    nodes_per_segment: Optional[int] = None
    samples_per_interval: Optional[int] = None
    fine_groups: Tuple[str, ...] = ()
    tension_backoff_N: Optional[float] = None
    constraints: Tuple[str, ...] = ()
    min_time_duration_s: Optional[float] = None
    min_time_durations_s: Optional[Tuple[float, ...]] = None
    margin_N: Optional[float] = None


@dataclass(frozen=True)
class PeriodicStats(Record):
    """What the periodic planner found (:mod:`planner.motions.periodic`).

    Attributes
    ----------
    type : str
        ``"periodic"``.
    shape : str
        ``ellipse``, ``figure-eight``, ``rounded-square``, ``points``.
    frequency_rad_s : float or None
        Ellipse: the angular frequency planned, rad/s.
    band_rad_s : (float, float) or None
        Ellipse: the feasible frequency band [low, high], rad/s.
    natural_frequency_rad_s : float or None
        Ellipse: the special (natural) frequency w*, rad/s.
    binds_low, binds_high : str or None
        Ellipse: what binds at each end of the band.
    period_s : float or None
        The period of the orbit, s.
    deviation_max_m, deviation_rms_m : float or None
        Optimised curves: distance from the reference curve, m.
    binding : tuple of str
        Optimised curves: the constraints that keep it off the reference.
    swing_cycles : int or None
        Cycles of the swing-up (and of the swing-down), when one holds.
    transition_s : (float, float) or None
        Durations of the optimised transitions from rest and back, s.
    """

    type: str = field(default="periodic", init=False)
    shape: str = "ellipse"
    frequency_rad_s: Optional[float] = None
    band_rad_s: Optional[Tuple[float, float]] = None
    natural_frequency_rad_s: Optional[float] = None
    binds_low: Optional[str] = None
    binds_high: Optional[str] = None
    period_s: Optional[float] = None
    deviation_max_m: Optional[float] = None
    deviation_rms_m: Optional[float] = None
    binding: Tuple[str, ...] = ()
    swing_cycles: Optional[int] = None
    transition_s: Optional[Tuple[float, float]] = None


@dataclass(frozen=True)
class PathSegment(Record):
    """One segment of a path between two stops or turns.

    Attributes
    ----------
    waypoints : (int, int)
        Its first and last waypoint.
    length_m : float
        Arc length, m.
    end : str
        ``"turn"`` or ``"rest"``.
    toppra_duration_s : float or None
        TOPP-RA's time-optimal duration with the exact limits, s.
    """

    waypoints: Tuple[int, int]
    length_m: float
    end: str
    toppra_duration_s: Optional[float] = None


@dataclass(frozen=True)
class PathStats(Record):
    """What the path planner found (:mod:`planner.motions.path`).

    Attributes
    ----------
    type : str
        ``"path"``.
    waypoints : int
        Waypoints of the path.
    segments : tuple of PathSegment
    toppra_duration_s : float or None
        TOPP-RA's time-optimal duration with the exact limits, before
        smoothing, s.
    duration_s : float or None
        The last try's smoothed duration, s.
    slowdown : float or None
        ``duration_s / toppra_duration_s``.
    backoff_fraction : float or None
        The last back-off that had a timing: tension limits moved in by that
        fraction of m g / 3, winch limits shrunk by it.
    smoothing_half_width_s : float or None
        The widest smoothing half-width h, s.
    tries : int or None
        Tries of the search (TOPP-RA with a back-off, smoothing, check).
    """

    type: str = field(default="path", init=False)
    waypoints: int = 0
    segments: Tuple[PathSegment, ...] = ()
    toppra_duration_s: Optional[float] = None
    duration_s: Optional[float] = None
    slowdown: Optional[float] = None
    backoff_fraction: Optional[float] = None
    smoothing_half_width_s: Optional[float] = None
    tries: Optional[int] = None


MotionStats = Union[PointToPointStats, PeriodicStats, PathStats]


# ------------------------------------------------------------------ the gate


@dataclass(frozen=True)
class MinTension(Record):
    """The smallest simulated tension of a run.

    Attributes
    ----------
    value_N : float
        N.
    cable : int
        1..6.
    time_s : float
        s.
    """

    value_N: float
    cable: int
    time_s: float


@dataclass(frozen=True)
class TrackingError(Record):
    """The largest simulated |p_sim - p_plan| of a run.

    Attributes
    ----------
    value_m : float
        m.
    time_s : float
        s.
    """

    value_m: float
    time_s: float


@dataclass(frozen=True)
class ScenarioSummary(Record):
    """One worst case the gate plays: a damping ratio of the range or a
    corner of the uncertainty set.

    Attributes
    ----------
    model : str
        The case's parameters in words.
    damping : float
        Its damping ratio.
    ok : bool
        Every tension stayed above the threshold.
    min_tension : MinTension
    max_tracking_error_m : float
        m (reported, not judged).
    max_tilt_deg : float
        deg.
    """

    model: str
    damping: float
    ok: bool
    min_tension: MinTension
    max_tracking_error_m: float
    max_tilt_deg: float


@dataclass(frozen=True)
class GateSummary(Record):
    """The elastic gate's summary (:mod:`planner.simulate.gate`); the
    sidecar's ``simulation`` block is its :meth:`to_dict` and the gate's
    ``message``.

    Attributes
    ----------
    ok : bool
        The nominal run and every worst case held.
    min_tension : MinTension
        The nominal run's smallest tension.
    max_tracking_error : TrackingError
        The nominal run's tracking error.
    max_tilt_deg : float
        deg.
    slack_events : int
        Events with a tension of 0 N.
    low_tension_events : int
        Events below the threshold.
    tension_threshold_N : float
        tau_min / 2, N.
    tracking_tolerance_m : float
        m.
    model : str
        The nominal model's parameters in words.
    dt_s : float
        Integration step, s.
    damping_range : (float, float)
        The damping ratios proven, [lo, hi].
    damping_feedforward : float
        The damping ratio the command feeds forward.
    feedforward_min_tension : MinTension
        The smallest tension of the nominal robot at that ratio.
    playback : str or None
        The drive's interpolation of the rows (``cubic``, ``linear``).
    scenarios : tuple of ScenarioSummary
        The damping range's cases and the uncertainty's worst cases.
    """

    ok: bool
    min_tension: MinTension
    max_tracking_error: TrackingError
    max_tilt_deg: float
    slack_events: int
    low_tension_events: int
    tension_threshold_N: float
    tracking_tolerance_m: float
    model: str
    dt_s: float
    damping_range: Tuple[float, float]
    damping_feedforward: float
    feedforward_min_tension: MinTension
    playback: Optional[str] = None
    scenarios: Tuple[ScenarioSummary, ...] = ()


# ------------------------------------------------------------------ solve()


@dataclass(frozen=True)
class SmoothingBackoff(Record):
    """How much :func:`planner.solve.solve` tightened a re-plan
    (:class:`planner.backoff.Backoff`).

    Attributes
    ----------
    tension_N : float
        tau_min raised (and tau_max lowered) by it, N.
    winch_fraction : float
        Each winch limit scaled by 1 - it.
    smoothing_factor : float
        The smoothing kernel's width over the default one.
    """

    tension_N: float
    winch_fraction: float
    smoothing_factor: float


@dataclass(frozen=True)
class SmoothingStats(Record):
    """What :func:`planner.solve.playable` did to a plan.

    Attributes
    ----------
    width_s : float
        The smoothing kernel's width, s (0 for a motion whose jerk is
        already continuous, only checked).
    shift_m : float or None
        How far smoothing moved the path, m (None when not smoothed).
    unsmoothed_duration_s : float or None
        The plan's duration before smoothing, s (None when not smoothed).
    backoff : SmoothingBackoff or None
        The back-off of a re-plan, when one was needed.
    """

    width_s: float
    shift_m: Optional[float] = None
    unsmoothed_duration_s: Optional[float] = None
    backoff: Optional[SmoothingBackoff] = None


@dataclass(frozen=True)
class PlanDetails(Record):
    """:attr:`planner.feasibility.result.Result.details`: what a plan reports
    beyond its trajectory and report (the ``details`` object of ``planner
    plan --json``).

    Attributes
    ----------
    solve : SolveStats
        The planner's solve.
    motion : PointToPointStats, PeriodicStats, PathStats or None
        The planner's own figures (``motion.type`` names which).
    smoothing : SmoothingStats or None
        Added by :func:`planner.solve.solve` once the plan is smoothed.
    simulation : GateSummary or None
        The elastic gate's summary, added by :func:`planner.solve.solve`.
    lead_in_s : tuple of float or None
        ``output.lead_in``: the durations of the moves from home and back, s.
    """

    solve: SolveStats = field(default_factory=SolveStats)
    motion: Optional[MotionStats] = None
    smoothing: Optional[SmoothingStats] = None
    simulation: Optional[GateSummary] = None
    lead_in_s: Optional[Tuple[float, ...]] = None
