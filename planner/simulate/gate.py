"""The elastic gate: a plan is played on the elastic simulation before export.

Rigid-cable feasibility (:func:`planner.verify`) is necessary, not enough: a
plan whose cables ring slack on the real, elastic robot is infeasible.
:func:`elastic_gate` plays the columns a CSV would hold on the nominal
elastic model of :mod:`planner.simulate` (the robot's stiffness, damping,
inertia and CoM offset) and refuses them when

- a cable's simulated tension drops below half of tau_min
  (:data:`TENSION_FRACTION`), at any integration step, or
- the platform strays from the plan by more than :data:`TRACKING_TOLERANCE`.

The damping ratio of a real cable is known only to lie in a range
(:func:`planner.robot.uncertainty.damping_range`: ``uncertainty.damping``, by
default 0 to 4 times the nominal ratio), so the columns are also played at
:data:`DAMPING_POINTS` ratios spread over it (:func:`damping_cases`), and
every one must keep every tension above the same threshold.

With an uncertainty set on the robot (:attr:`planner.Robot.uncertainty`)
whose errors the rigid bounds cannot see (stiffness, cable lengths, winch
lag; the mass too, which detunes the stretch compensation), the columns
are also played on its worst-case corners (:func:`scenarios`), at the
nominal damping ratio and at both ends of the range (:func:`corners`), in
the same vectorised run, and each must keep every tension above the same threshold
(their tracking is reported, not judged: a winch lag shifts the platform
along the path by design).  With an uncertain winch lag the nominal run lags
by :func:`planner.robot.elastic.winch_lead`, the lag the command is fed for.

``planner plan`` runs it before writing (``--no-simulate`` skips it, and
the sidecar says so); ``planner check`` runs it on the CSV.
"""

from __future__ import annotations

import hashlib
import json
from collections import OrderedDict
from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..feasibility.stats import GateSummary, MinTension, ScenarioSummary, TrackingError
from ..robot.elastic import feedforward_damping, linear_playback_ripple, winch_lead
from ..robot.robot import PAIR_NAMES
from ..simulate import Case, array_source, csv_source, simulate_stream
from .kernel import RENORM_ROWS
from ..robot.uncertainty import damping_range

#: Smallest simulated tension accepted, as a fraction of tau_min.
TENSION_FRACTION = 0.5

#: Largest simulated |p_sim - p_plan| accepted, m.
TRACKING_TOLERANCE = 0.002

#: Damping ratios played over the range, evenly spaced, ends included.
DAMPING_POINTS = 5


@dataclass
class GateResult:
    """What the elastic gate found.

    Attributes
    ----------
    ok : bool
    message : str
        One line: what failed (cable, time, simulated tension or tracking
        error), or how well the plan held.
    summary : planner.feasibility.stats.GateSummary
        The figures of the runs (its ``to_dict()`` and ``message`` are the
        sidecar's ``simulation`` block): the nominal run's smallest tension,
        tracking error and tilt, its events, the threshold and tolerance,
        the model, the step, the damping range proven and the ratio fed
        forward, the playback; ``scenarios``, the damping range's cases
        (:func:`damping_cases`) and the worst cases of an uncertainty set
        (:func:`scenarios`).
    stopped : float or None
        s: the time the runs were stopped at, a run's tension having gone
        below ``stop_below`` (:func:`elastic_gate`); the figures are those
        of the rows up to there.  None for runs played whole.
    """

    ok: bool
    message: str
    summary: GateSummary
    stopped: Optional[float] = None


#: Verdicts kept, keyed by a digest of the robot and the columns:
#: :func:`planner.solve` gates a plan that the exporter then gates again.
_CACHE: "OrderedDict[str, GateResult]" = OrderedDict()
_CACHE_SIZE = 4


def _digest(robot, rows) -> str:
    h = hashlib.sha256(json.dumps(robot.to_dict(), sort_keys=True, default=str).encode())
    for name in sorted(rows):
        h.update(name.encode())
        h.update(np.ascontiguousarray(rows[name], dtype=float).tobytes())
    return h.hexdigest()


def elastic_gate(robot, rows, playback=None, stop_below=None) -> GateResult:
    """Play CSV columns on the elastic robot and judge them: the nominal one,
    the damping range (:func:`damping_cases`) and the uncertainty's worst
    cases (:func:`scenarios`).

    The verdict of the same robot and columns is remembered (the last
    :data:`_CACHE_SIZE`), so a plan gated by :func:`planner.solve` is not
    simulated again when it is exported (runs asked to stop that did not
    stop are remembered as whole ones).

    Parameters
    ----------
    robot : Robot
        With a winch and its ``elasticity``, ``inertia``, ``com_offset``.
    rows : dict of str -> ndarray, shape (N,)
        The CSV's columns (:func:`planner.export.export.csv_columns` or
        :func:`planner.export.export.read_csv`).
    playback : str, optional
        How the drive plays the rows (:data:`planner.robot.hardware.PLAYBACKS`);
        default the robot's ``winch.playback``.  A PVT table
        (:mod:`planner.export.pvt`) sampled at the rows is played ``cubic``.
    stop_below : float, optional
        N, below the threshold: stop the runs once one of them has a row
        tension below it (:func:`planner.simulate.simulate_stream`), for a
        caller whose next step only asks whether some run fell that low
        (:func:`planner.solve.solve`, whose back-off widens the kernel
        for every such run).  The verdict then fails, with the figures of
        the rows up to the stop and ``stopped`` set.

    Returns
    -------
    GateResult

    Raises
    ------
    ValueError
        For columns that do not fit the robot (see :func:`planner.simulate`).
    """
    key = _digest(robot, rows) + f":{playback}"
    for known in (key, f"{key}:{stop_below}"):       # a whole run answers both
        if known in _CACHE:
            _CACHE.move_to_end(known)
            return _CACHE[known]
    result = _judge(robot, rows, playback, stop_below=stop_below)
    # runs that did not stop are the whole runs' (the same figures)
    key = key if result.stopped is None else f"{key}:{stop_below}"
    _CACHE[key] = result
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return result


def tension_threshold(robot) -> float:
    """The smallest simulated tension the gate accepts, N:
    :data:`TENSION_FRACTION` of the robot's tau_min."""
    return TENSION_FRACTION * float(robot.limits.tension[0])


def damping_cases(robot) -> list:
    """The nominal robot at :data:`DAMPING_POINTS` damping ratios evenly
    spread over :func:`planner.robot.uncertainty.damping_range` (ends included),
    less the nominal ratio, which the nominal run plays.

    Returns
    -------
    list of planner.simulate.Case
    """
    lo, hi = damping_range(robot)
    nominal = float(robot.elasticity.damping)
    lead = winch_lead(robot) or None
    zetas = sorted({float(z) for z in np.linspace(lo, hi, DAMPING_POINTS)} - {nominal})
    return [Case.of(robot, damping=z, lag=lead) for z in zetas]


def scenarios(robot, damping=None) -> list:
    """The worst-case corners of the robot's elastic uncertainty.

    A stretch compensation computed for mass m and stiffness EA, played on
    mass m' and stiffness EA', drives each cable's bounce mode with a force
    (m'/m - EA'/EA) tau(t) (one cable, quasi-static: a tension error of
    that factor times tau'' / omega'^2), largest at m (1 + a), EA (1 - s) and
    at m (1 - a), EA (1 + s).  Each is taken with the longest winch lag and
    a length mismatch of +-length_error inside every pair (which tilts the
    platform), and without them.

    Parameters
    ----------
    robot : Robot
    damping : float, optional
        The damping ratio of the corners; default the robot's nominal one.

    Returns
    -------
    list of planner.simulate.Case
        Empty without an uncertainty set or without elastic errors in it.
    """
    unc = robot.uncertainty
    if unc is None or not unc.elastic:
        return []
    ea = np.broadcast_to(np.asarray(robot.elasticity.stiffness, dtype=float), (6,))
    mismatch = unc.length_error * np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
    out, seen = [], set()
    for sign in (1.0, -1.0):
        for worst in (True, False):
            case = Case.of(robot, mass=robot.mass * (1.0 + sign * unc.mass),
                           stiffness=ea * (1.0 - sign * unc.stiffness),
                           lag=unc.winch_lag if worst else None,
                           length_error=sign * mismatch if worst else None, damping=damping)
            if case.describe() not in seen:
                seen.add(case.describe())
                out.append(case)
    return out


def corners(robot) -> list:
    """The uncertainty's worst corners (:func:`scenarios`) at the nominal
    damping ratio and at both ends of the damping range.

    The errors of a corner ring the cable modes, and what keeps that
    ringing down is the damping: a corner that holds at the nominal ratio
    may go slack on a robot with the same errors and less damping, and the
    robot may have both.  So the gate plays every corner at the ends of
    :func:`planner.robot.uncertainty.damping_range` too (each tension error
    grows as the damping falls; the feed-forward's error grows towards the
    other end).

    Returns
    -------
    list of planner.simulate.Case
        Empty without elastic errors in the uncertainty set.
    """
    nominal = float(robot.elasticity.damping)
    zetas = [None] + sorted({float(z) for z in damping_range(robot)} - {nominal})
    return [case for z in zetas for case in scenarios(robot, z)]


def _lowest(res) -> MinTension:
    """Smallest simulated tension of a run at a row: value N, cable (1..6), time s."""
    return MinTension(float(res.figures["min_tension"]), int(res.figures["min_tension_cable"]),
                      float(res.figures["min_tension_time"]))


def elastic_gate_csv(robot, path) -> GateResult:
    """:func:`elastic_gate` of a CSV file, read in chunks and simulated
    window by window (:func:`planner.simulate.csv_source`): flat memory in
    its rows, not remembered.

    Raises
    ------
    ValueError
        For a malformed file (one line naming it and the line) or columns
        that do not fit the robot.
    """
    return _judge(robot, csv_source(path))


def elastic_gate_since(robot, rows, since=None, keep=None) -> GateResult:
    """:func:`elastic_gate` of a run's rows from a checkpoint on, not
    remembered (:mod:`planner.simulate.checkpoint`): what an online session
    plays when a leg takes over, the rows before it having been played.

    Parameters
    ----------
    robot : Robot
    rows : dict of str -> ndarray, shape (N,)
        The run's columns, from t = 0 or, with ``since``, from its row on.
    since : Checkpoint, optional
        Of an earlier gate of the same robot's run (``keep``): the rows go on
        from its state; the verdict and figures are those of the rows after it.
    keep : list, optional
        Appended the run's checkpoints, one every
        :data:`~planner.simulate.kernel.RENORM_ROWS` rows.

    Raises
    ------
    planner.simulate.checkpoint.StepChanged
        When the rows after ``since`` need another step: gate the run from
        its start.
    """
    return _judge(robot, rows, since=since, keep=keep)


def _judge(robot, rows, playback=None, since=None, keep=None, stop_below=None) -> GateResult:
    """:func:`elastic_gate` without the memory; ``rows`` columns or a source
    of :func:`planner.simulate.simulate_stream`; ``playback``, ``since``,
    ``keep`` and ``stop_below`` as there (``keep`` with windows of
    :data:`~planner.simulate.kernel.RENORM_ROWS` rows)."""
    threshold = tension_threshold(robot)
    if stop_below is not None and not stop_below < threshold:
        raise ValueError(f"stop_below must be below the gate's threshold, got {stop_below!r}")
    # the nominal winch lags by the lead the command is fed for (none without
    # an uncertain lag); the worst corners, if any, run in the same batch
    nominal = Case.of(robot, lag=winch_lead(robot) or None)
    source = rows if callable(rows) else array_source(rows)
    ranged, worst_cases = damping_cases(robot), corners(robot)
    res, *worst = simulate_stream(robot, source, [nominal] + ranged + worst_cases,
                                  tolerance=TRACKING_TOLERANCE, slack_tension=threshold,
                                  playback=playback, keep=keep, since=since,
                                  window_rows=None if keep is None else RENORM_ROWS,
                                  stop_below=stop_below)
    # the run whose damping the command feeds forward exactly: what it
    # loses is the smoothing's and the playback's, not the damping's
    fed = feedforward_damping(robot)
    exact = next((r for r in [res] + worst[:len(ranged)] if r.case.damping == fed), res)
    failed = [r for r in worst if r.slack]
    summary = _summary(robot, res, worst, failed, exact, fed, threshold)
    message = _message(robot, res, worst, failed, bool(worst_cases), threshold)
    stopped = res.settings.get("stopped_at")
    if stopped is not None:
        message += (f"; the runs were stopped at t = {stopped:.4f} s, a tension having "
                    f"fallen below {stop_below:g} N")
    elif not summary.ok and summary.playback == "linear" and not callable(rows):
        message += _linear_hint(robot, rows)
    return GateResult(summary.ok, message, summary, stopped)


def _linear_hint(robot, rows) -> str:
    """What a linear playback adds to a failed verdict: its largest tension
    error at the top of the damping range
    (:func:`planner.robot.elastic.linear_playback_ripple`) and the row rate
    that quarters it."""
    t = np.asarray(rows["t"], dtype=float)
    if len(t) < 3:
        return ""
    rho = np.column_stack([rows[f"rho_{k}"] for k in PAIR_NAMES])
    ripple = linear_playback_ripple(robot, t, rho)
    row, cable = np.unravel_index(int(np.argmax(ripple)), ripple.shape)
    rate = 1.0 / float(t[1] - t[0])
    return (f"; the drive plays the rows linearly at {rate:g} Hz, which moves cable "
            f"{cable + 1}'s tension by up to {ripple[row, cable]:.2g} N at t = {t[row]:.3f} s "
            f"(damping ratio {damping_range(robot)[1]:g}); rows at {4 * rate:g} Hz "
            f"(output.rate) move it a quarter as much")


def _summary(robot, res, worst, failed, exact, fed, threshold) -> GateSummary:
    """The gate's summary (the sidecar's ``simulation`` block) of the nominal
    run ``res``, its ``worst`` cases (``failed`` those with a slack cable)
    and the ``exact`` run at the fed-forward damping ratio ``fed``."""
    lo, hi = damping_range(robot)
    return GateSummary(
        ok=bool(res.ok) and not failed, min_tension=_lowest(res),
        max_tracking_error=TrackingError(float(res.max_error),
                                         float(res.figures["max_error_time"])),
        max_tilt_deg=float(np.degrees(res.max_tilt)), slack_events=_count_slack(res),
        low_tension_events=len(res.slack), tension_threshold_N=threshold,
        tracking_tolerance_m=TRACKING_TOLERANCE, model=res.case.describe(),
        dt_s=float(res.settings["dt"]), damping_range=(float(lo), float(hi)),
        damping_feedforward=float(fed), feedforward_min_tension=_lowest(exact),
        playback=res.settings["playback"],
        scenarios=tuple(ScenarioSummary(r.case.describe(), float(r.case.damping), not r.slack,
                                        _lowest(r), float(r.max_error),
                                        float(np.degrees(r.max_tilt))) for r in worst))


def _message(robot, res, worst, failed, corners, threshold) -> str:
    """The gate's one-line verdict: the first low tension of the nominal run,
    its tracking error, the worst failed case, or the margins it kept."""
    lowest = _lowest(res)
    error_time = res.figures["max_error_time"]
    low = res.slack
    if low:
        first = low[0]
        tens = _tension_at(res, first.cable, first.start)
        message = (f"elastic simulation: cable {first.cable}'s tension drops to {tens:.3g} N "
                   f"at t = {first.start:.4f} s, below half of tau_min ({threshold:g} N) "
                   f"({len(low)} such event(s))")
    elif not res.ok:
        message = (f"elastic simulation: the platform leaves the plan by "
                   f"{1e3 * res.max_error:.3g} mm at t = {error_time:.4f} s "
                   f"(tolerance {1e3 * TRACKING_TOLERANCE:g} mm)")
    elif failed:
        r = min(failed, key=lambda r: r.figures["min_tension"])
        first = r.slack[0]
        tens = _tension_at(r, first.cable, first.start)
        message = (f"elastic simulation, worst case of the damping range"
                   f"{' and the uncertainty' if corners else ''} ({r.case.describe()}): "
                   f"cable {first.cable}'s tension drops to {tens:.3g} N "
                   f"at t = {first.start:.4f} s, below half of tau_min ({threshold:g} N) "
                   f"({len(failed)} of {len(worst)} worst cases fail)")
    else:
        message = (f"elastic simulation ({res.case.describe()}): smallest tension "
                   f"{lowest.value_N:.3g} N on cable {lowest.cable} at t = "
                   f"{lowest.time_s:.3f} s (threshold {threshold:g} N), tracking within "
                   f"{1e3 * res.max_error:.3g} mm, "
                   f"tilt at most {np.degrees(res.max_tilt):.3g} deg")
        if worst:
            low_w = min(_lowest(r).value_N for r in worst)
            lo, hi = damping_range(robot)
            message += (f"; its {len(worst)} worst cases (damping ratio {lo:g} to {hi:g}"
                        f"{', and the uncertainty set' if corners else ''}) keep every tension "
                        f"above {low_w:.3g} N")
    return message


def _tension_at(res, cable, time) -> float:
    """Smallest simulated tension of ``cable`` (1..6) at the rows within one
    row of ``time``, N."""
    k = int(np.searchsorted(res.t, time))
    lo, hi = max(0, k - 1), min(len(res.t), k + 2)
    return float(res.tensions[lo:hi, cable - 1].min())


def _count_slack(res) -> int:
    """Events with no tension at all among the low-tension ones: a row of the
    recorded tensions at 0 N starts one (a point of the min/max envelopes of
    a long run, :class:`planner.simulate.SimResult`: there a count of the
    bins that start such a stretch)."""
    zero = (res.tensions <= 0.0).any(axis=1).astype(np.int8)
    return int(np.sum(np.diff(np.concatenate([[0], zero])) == 1))
