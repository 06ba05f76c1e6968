"""``type: path``: the segments timed by TOPP-RA with a margin, smoothed,
checked at the output rate and at :data:`FINE_FACTOR` times it, and tried
again with a larger margin or a wider smoothing while the check fails
(:mod:`planner.motions.path`)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Optional, cast

import numpy as np

from ...feasibility.constraints import CONSTRAINTS, limit
from ...feasibility.result import Result, check
from ...feasibility.retry import retry
from ...feasibility.stats import PathSegment, PathStats, PlanDetails, SolveStats
from ...feasibility.trajectory import Piecewise
from ...robot.workspace import in_static_workspace
from .diagnosis import diagnose, position_violation
from .geometry import build_segments, point_text
from .smooth import SmoothRun, jerk_bound_h, runs
from .timing import time_segment

if TYPE_CHECKING:
    from ...robot.robot import Robot

#: Margins tried in turn: tension limits move inwards by backoff * m g / 3 (a
#: pair's share of the weight), the winch limits shrink by the factor 1 - backoff.
MARGINS = (0.001, 0.003, 0.01, 0.03, 0.1, 0.3)
#: Smoothing half-width h of the first try, s, and its bounds.
SMOOTH_H = 0.005
SMOOTH_H_MAX = 0.2
#: Tries (TOPP-RA with a margin, smoothing, check) before giving up.
MAX_TRIES = 12
#: The smoothed timing must also pass the check at this multiple of the rate.
FINE_FACTOR = 4


def _field(spec, name, default=None):
    if isinstance(spec, dict):
        return spec.get(name, default)
    return getattr(spec, name, default)


def plan_path(robot: Robot, spec: Any, rate: float = 1000.0, progress: bool = False) -> Result:
    """Plan ``type: path``: the time-optimal timing of a smooth path through
    the waypoints, smoothed to continuous acceleration and verified.

    Parameters
    ----------
    robot : Robot
    spec : planner.files.schema.PathSpec or dict
        ``waypoints`` (n, 3) in m, n >= 2, and ``stops`` (waypoint indices
        reached with zero velocity; the first and last always are).
    rate : float
        Verification rate, Hz (the export rate).
    progress : bool
        Show a progress bar over the tries.

    Returns
    -------
    planner.solve.Result
        ``trajectory`` starts and ends at rest at the first and last
        waypoint and passes every stop with zero velocity (with zero
        acceleration too where the stop is inside the static workspace).
        ``details.motion`` (:class:`~planner.feasibility.stats.PathStats`)
        holds ``duration_s``, ``toppra_duration_s`` (the time-optimal timing
        with the exact limits, before smoothing), ``slowdown``
        (duration_s / toppra_duration_s), ``backoff_fraction``,
        ``smoothing_half_width_s``, ``segments`` and ``tries``;
        ``details.solve`` the plan's time, s.
    """

    clock = time.perf_counter()
    waypoints = np.asarray(_field(spec, "waypoints"), dtype=float).reshape(-1, 3)
    stops = list(_field(spec, "stops", []) or [])
    stats = PathStats(waypoints=len(waypoints))
    segments, exact, failure = _exact_timings(robot, waypoints, stops, stats, clock)
    if failure is not None:
        return failure
    search = _Search(robot, segments, rate, cache={0.0: exact})
    search.run(progress)
    stats = replace(stats, segments=_segment_stats(segments, exact), tries=search.attempt,
                    toppra_duration_s=float(sum(t.duration for t in exact)))
    return _result(search, segments, len(waypoints), _details(stats, clock))


def _details(stats: PathStats, clock: float) -> PlanDetails:
    """The Result's details: ``stats`` and the time since ``clock``, s."""
    elapsed = time.perf_counter() - clock
    return PlanDetails(SolveStats(plan_time_s=elapsed, solve_time_s=elapsed), stats)


def _segment_stats(segments, timings) -> tuple:
    """A :class:`PathSegment` per segment, with the TOPP-RA durations of ``timings``
    (of the first segments only, when a later one had no timing)."""
    durations = [t.duration for t in timings] + [None] * (len(segments) - len(timings))
    return tuple(PathSegment((s.first, s.last), s.length, "turn" if s.end_turn else "rest", d)
                 for s, d in zip(segments, durations))


def _exact_timings(robot, waypoints, stops, stats, clock):
    """The segments and their time-optimal timings with the exact limits
    (the reference duration): (segments, timings, None), or (None, None, a
    failed Result) for a start or end outside the static workspace, a bad
    stop, a position constraint the path breaks or a segment TOPP-RA
    cannot time."""
    n = len(waypoints)
    for k in (0, n - 1):
        if not in_static_workspace(robot, waypoints[k], limit(robot, "tension")[0])[0]:
            return None, None, Result(
                False, None, None,
                f"waypoint {k} {point_text(waypoints[k])} is where the platform "
                f"{'starts' if k == 0 else 'ends'} at rest, so it must lie inside the "
                "static workspace with every tension >= the minimum", _details(stats, clock))
    try:
        segments = build_segments(robot, waypoints, stops)
    except ValueError as exc:
        return None, None, Result(False, None, None, str(exc), _details(stats, clock))
    bad = position_violation(robot, segments)
    if bad is not None:
        stats = replace(stats, segments=_segment_stats(segments, []))
        return None, None, Result(False, None, None, bad, _details(stats, clock))
    exact = []
    for seg in segments:
        timing, inst = time_segment(robot, seg, 0.0)
        if timing is None:
            stats = replace(stats, segments=_segment_stats(segments, exact))
            return None, None, Result(False, None, None, diagnose(robot, seg, inst, 0.0),
                                      _details(stats, clock))
        exact.append(timing)
    return segments, exact, None


@dataclass
class _Search:
    """The tries of :func:`plan_path`: the back-off (the last that had a
    timing, ``backoff_ok``; the last that had none, ``backoff_bad``), the smoothing
    half-width h, and the last try's trajectory, report and violations."""

    robot: Robot
    segments: list
    rate: float
    cache: dict = field(default_factory=dict)
    backoff: float = MARGINS[0]
    backoff_ok: Optional[float] = None
    backoff_bad: Optional[float] = None
    h: Optional[float] = None
    report: object = None
    trajectory: Any = None                  # a SmoothRun or a Piecewise of them
    failed: list = field(default_factory=list)
    between: bool = False
    attempt: int = 0

    def timings_for(self, backoff):
        """TOPP-RA's timings of every segment at this back-off (None if one has none)."""
        if backoff not in self.cache:
            found = [time_segment(self.robot, seg, backoff)[0] for seg in self.segments]
            self.cache[backoff] = None if any(t is None for t in found) else found
        return self.cache[backoff]

    def build(self, timings, h):
        """The smoothed trajectory: one SmoothRun per run between two rests."""
        pieces = []
        for run in runs(self.segments):
            hk = min(h, min(timings[k].duration for k in run) / 4)
            pieces.append(SmoothRun([self.segments[k] for k in run],
                                    [timings[k] for k in run], hk))
        return Piecewise(pieces) if len(pieces) > 1 else pieces[0]

    def run(self, progress: bool) -> None:
        """Try until the smoothed timing passes both checks, nothing is left
        to change, or :data:`MAX_TRIES` tries are spent."""
        bar = None
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=MAX_TRIES, desc="path timing", unit="try", leave=False)
        retry(lambda search, last: search.attempt_once(bar), _Search.tighten, self, MAX_TRIES)
        if bar is not None:
            bar.close()

    def attempt_once(self, bar) -> tuple:
        """One try (:func:`planner.feasibility.retry.retry`): (this search,
        None when the smoothed timing passes both checks, else ``"none"``
        when there is no timing at this back-off or ``"fails"``)."""
        self.attempt += 1
        if bar is not None:
            bar.update(1)
        timings = self.timings_for(self.backoff)
        if timings is None:
            return self, "none"
        self.backoff_ok = self.backoff
        if self.h is None:
            self.h = max(SMOOTH_H, jerk_bound_h(self.robot, timings, self.segments))
        return self, (None if self.passes(self.build(timings, self.h)) else "fails")

    def tighten(self, rejection: str) -> Optional["_Search"]:
        """This search with a smaller back-off (no timing) or a larger one or
        a wider smoothing (a failed check); None when nothing changes."""
        changed = self.back_off() if rejection == "none" else self.adjust()
        return self if changed else None

    def back_off(self) -> bool:
        """No timing with this margin (the path is only just feasible): go
        back towards the last margin that had one (or towards none); False
        when there is nothing left between them."""
        self.backoff_bad = self.backoff
        if self.backoff_ok is None:
            # a back-off of 0: the exact timing
            self.backoff = self.backoff / 3 if self.backoff > 1e-4 else 0.0
            return True
        if self.backoff - self.backoff_ok > 1e-4:
            self.backoff = 0.5 * (self.backoff_ok + self.backoff)
            return True
        return False

    def passes(self, trajectory) -> bool:
        """Check at the rate, then between the output samples (the controller
        interpolates them)."""
        self.trajectory = trajectory
        self.report = check(self.robot, trajectory, self.rate)
        self.failed, self.between = self.report.violations, False
        if not self.failed:
            self.failed, self.between = check(self.robot, trajectory,
                                              FINE_FACTOR * self.rate).violations, True
        return not self.failed

    def adjust(self) -> bool:
        """A wider smoothing for a winch-jerk violation (by the measured
        excess), a larger margin for any other; False when neither changes."""
        changed = False
        h = cast(float, self.h)                 # run() sets it before the first try
        jerk = [c for c in self.failed if c.name == "winch_jerk"]
        if jerk and h < SMOOTH_H_MAX:
            max_jerk = CONSTRAINTS["winch_jerk"].limit(self.robot)
            self.h = min(SMOOTH_H_MAX, h * 1.15 * (max_jerk - jerk[0].margin) / max_jerk)
            changed = True
        if any(c.name != "winch_jerk" for c in self.failed):
            bigger = [m for m in MARGINS if m > self.backoff]
            nxt = bigger[0] if bigger else None
            if self.backoff_bad is not None:
                nxt = 0.5 * (self.backoff + self.backoff_bad) \
                    if self.backoff_bad - self.backoff > 1e-4 else None
            if nxt is not None:
                self.backoff, changed = nxt, True
        return changed


def _result(search, segments, n, details) -> Result:
    """The Result of the last try: its duration, slow-down, back-off and
    smoothing in ``details.motion``; failed if it still breaks a limit."""
    trajectory, toppra_duration = search.trajectory, details.motion.toppra_duration_s
    pieces: list[Any] = (trajectory.pieces if isinstance(trajectory, Piecewise)
                         else [trajectory])        # SmoothRuns
    h = max(piece.h for piece in pieces)
    details = replace(details, motion=replace(
        details.motion, duration_s=trajectory.duration, backoff_fraction=search.backoff_ok,
        slowdown=trajectory.duration / toppra_duration, smoothing_half_width_s=h))
    stop_text = (", ".join(f"{s.last} ({'turn' if s.end_turn else 'rest'})" for s in segments[:-1])
                 or "none between the ends")
    if search.failed:
        where = (f" between the output samples (checked at {FINE_FACTOR * search.rate:g} Hz)"
                 if search.between else "")
        return Result(False, trajectory, search.report,
                      f"after {search.attempt} tries (margin {search.backoff_ok:g}, smoothing "
                      f"half-width {h * 1e3:.1f} ms) the smoothed timing of the path still "
                      f"breaks a limit{where}: {search.failed[0].describe()}", details)
    message = (f"path through {n} waypoints in {len(segments)} segment(s), stops at waypoints "
               f"{stop_text}: duration {trajectory.duration:.4f} s, "
               f"{100 * (details.motion.slowdown - 1):.2f}% over the time-optimal "
               f"{toppra_duration:.4f} s of TOPP-RA (C2 smoothing, half-width {h * 1e3:.1f} ms, "
               f"margin {search.backoff_ok:g})")
    return Result(True, trajectory, search.report, message, details)
