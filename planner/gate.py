"""The elastic gate: a plan is played on the elastic simulation before export.

Rigid-cable feasibility (:func:`planner.verify`) is necessary, not enough: a
plan whose cables ring slack on the real, elastic robot is infeasible.
:func:`elastic_gate` plays the columns a CSV would hold on the nominal
elastic model of :mod:`planner.simulate` (the robot's stiffness, damping,
inertia and CoM offset) and refuses them when

- a cable's simulated tension drops below half of tau_min
  (:data:`TENSION_FRACTION`), at any integration step, or
- the platform strays from the plan by more than :data:`TRACKING_TOLERANCE`.

``planner plan`` runs it before writing (``--no-simulate`` skips it, and
the sidecar says so); ``planner check`` runs it on the CSV.
"""

from __future__ import annotations

import hashlib
import json
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from .simulate import simulate

#: Smallest simulated tension accepted, as a fraction of tau_min.
TENSION_FRACTION = 0.5

#: Largest simulated |p_sim - p_plan| accepted, m.
TRACKING_TOLERANCE = 0.002


@dataclass
class GateResult:
    """What the elastic gate found.

    Attributes
    ----------
    ok : bool
    message : str
        One line: what failed (cable, time, simulated tension or tracking
        error), or how well the plan held.
    summary : dict
        The sidecar's ``simulation`` block, JSON-ready: ``ok``,
        ``min_tension`` {``value`` N, ``cable``, ``time`` s},
        ``max_tracking_error`` {``value`` m, ``time`` s}, ``max_tilt_deg``,
        ``slack_events`` (tension 0), ``low_tension_events`` (below the
        threshold), ``tension_threshold`` N, ``tracking_tolerance`` m,
        ``model`` (the parameters), ``dt`` s.
    """

    ok: bool
    message: str
    summary: dict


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


def elastic_gate(robot, rows) -> GateResult:
    """Play CSV columns on the nominal elastic robot and judge them.

    The verdict of the same robot and columns is remembered (the last
    :data:`_CACHE_SIZE`), so a plan gated by :func:`planner.solve` is not
    simulated again when it is exported.

    Parameters
    ----------
    robot : Robot
        With a winch and its ``elasticity``, ``inertia``, ``com_offset``.
    rows : dict of str -> ndarray, shape (N,)
        The CSV's columns (:func:`planner.export.csv_columns` or
        :func:`planner.export.read_csv`).

    Returns
    -------
    GateResult

    Raises
    ------
    ValueError
        For columns that do not fit the robot (see :func:`planner.simulate`).
    """
    key = _digest(robot, rows)
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key]
    result = _judge(robot, rows)
    _CACHE[key] = result
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return result


def _judge(robot, rows) -> GateResult:
    """:func:`elastic_gate` without the memory."""
    threshold = TENSION_FRACTION * float(robot.limits.tension[0])
    res = simulate(robot, rows, tolerance=TRACKING_TOLERANCE, slack_tension=threshold)
    i_row = int(np.argmin(res.min_tension))
    cable = int(np.argmin(res.tensions[i_row])) + 1
    k_err = int(np.argmax(res.error))
    low = res.slack
    summary = {
        "ok": res.ok,
        "min_tension": {"value": float(res.min_tension[i_row]), "cable": cable,
                        "time": float(res.t[i_row])},
        "max_tracking_error": {"value": res.max_error, "time": float(res.t[k_err])},
        "max_tilt_deg": float(np.degrees(res.max_tilt)),
        "slack_events": _count_slack(res),
        "low_tension_events": len(low),
        "tension_threshold": threshold,
        "tracking_tolerance": TRACKING_TOLERANCE,
        "model": res.case.describe(),
        "dt": res.settings["dt"],
    }
    if low:
        first = low[0]
        tens = _tension_at(res, first.cable, first.start)
        message = (f"elastic simulation: cable {first.cable}'s tension drops to {tens:.3g} N "
                   f"at t = {first.start:.4f} s, below half of tau_min ({threshold:g} N) "
                   f"({len(low)} such event(s))")
    elif not res.ok:
        message = (f"elastic simulation: the platform leaves the plan by "
                   f"{1e3 * res.max_error:.3g} mm at t = {res.t[k_err]:.4f} s "
                   f"(tolerance {1e3 * TRACKING_TOLERANCE:g} mm)")
    else:
        message = (f"elastic simulation ({res.case.describe()}): smallest tension "
                   f"{res.min_tension[i_row]:.3g} N on cable {cable} at t = {res.t[i_row]:.3f} s "
                   f"(threshold {threshold:g} N), tracking within {1e3 * res.max_error:.3g} mm, "
                   f"tilt at most {np.degrees(res.max_tilt):.3g} deg")
    return GateResult(bool(res.ok), message, summary)


def _tension_at(res, cable, time) -> float:
    """Smallest simulated tension of ``cable`` (1..6) at the rows within one
    row of ``time``, N."""
    k = int(np.searchsorted(res.t, time))
    lo, hi = max(0, k - 1), min(len(res.t), k + 2)
    return float(res.tensions[lo:hi, cable - 1].min())


def _count_slack(res) -> int:
    """Events with no tension at all among the low-tension ones: a row of the
    recorded tensions at 0 N starts one."""
    zero = (res.tensions <= 0.0).any(axis=1).astype(np.int8)
    return int(np.sum(np.diff(np.concatenate([[0], zero])) == 1))
