"""Tilt against a CoM offset and a length mismatch (:func:`tilt_sensitivity`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import time
from dataclasses import dataclass

import numpy as np

from ..plots.simulation import KIND_TEXT
from ..robot.robot import PAIR_NAMES
from .case import Case
from .inmemory import simulate_cases

if TYPE_CHECKING:
    from ..robot.robot import Robot


@dataclass
class Sensitivity:
    """Tilt against a CoM offset and a length mismatch inside a pair.

    Attributes
    ----------
    rows : list of dict
        One per simulated case, in order: ``kind`` (``"com_x"``, ``"com_y"``,
        ``"com_z"`` for an offset along that body axis, ``"mismatch_12"``
        etc. for a mismatch e inside a pair: lengths +e/2 and -e/2),
        ``value`` (m), ``start_tilt``, ``max_tilt``, ``max_rotation``,
        ``max_yaw`` (rad), ``max_error`` (m), ``min_tension`` (N),
        ``slack_events`` (count), ``ok``.
    settings : dict
        The common parameters and the integration settings.
    wall_time : float
        s, for the whole batch.
    """

    rows: list
    settings: dict
    wall_time: float

    def select(self, kind: str) -> list:
        """The rows of one kind (value 0 included in every kind)."""
        zero = [r for r in self.rows if r["value"] == 0.0][:1]
        return zero + [r for r in self.rows if r["kind"] == kind and r["value"] != 0.0]

    def markdown(self) -> str:
        """The table as GitHub markdown (mm, degrees, N)."""
        lines = ["| case | value (mm) | tilt at rest (deg) | max tilt (deg) | max rotation (deg) "
                 "| max \\|yaw\\| (deg) | max \\|dp\\| (mm) | min tension (N) | slack events |",
                 "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r in self.rows:
            lines.append(
                f"| {KIND_TEXT.get(r['kind'], r['kind'])} | {1e3 * r['value']:g} | "
                f"{np.degrees(r['start_tilt']):.3g} | {np.degrees(r['max_tilt']):.3g} | "
                f"{np.degrees(r['max_rotation']):.3g} | {np.degrees(r['max_yaw']):.3g} | "
                f"{1e3 * r['max_error']:.3g} | {r['min_tension']:.3g} | {r['slack_events']} |")
        return "\n".join(lines)


def tilt_sensitivity(robot: Robot, rows: dict,
                     com_offsets: Sequence[float] = (0.005, 0.01, 0.015, 0.02),
                     mismatches: Sequence[float] = (0.001, 0.002, 0.003, 0.004, 0.005),
                     directions: Sequence[str] = ("x", "z"),
                     pair: int = 0, **options) -> Sensitivity:
    """Maximum tilt against a CoM offset and against a length mismatch.

    All cases (the nominal one first) run as one vectorised batch
    (:func:`simulate_cases`).

    Parameters
    ----------
    robot : Robot
    rows : dict of str -> ndarray, shape (N,)
        The CSV's columns (:func:`planner.read_csv`).
    com_offsets : sequence of float
        Offsets of the centre of mass from P, m (> 0), each along every one
        of ``directions``.
    mismatches : sequence of float
        Length mismatches e inside pair ``pair``, m: its first cable gets
        +e/2, its second -e/2 (the pair's mean length is unchanged).
    directions : sequence of {"x", "y", "z"}
        Body axes of the CoM offsets.
    pair : int
        0, 1, 2 for the pairs 12, 34, 56.
    **options
        ``stiffness``, ``damping``, ``lag``, ``inertia`` (shared by every
        case, as in :func:`simulate`); ``tolerance``, ``dt``,
        ``slack_tension`` of :func:`simulate_cases`.

    Returns
    -------
    Sensitivity
    """
    run_keys = ("tolerance", "dt", "slack_tension")
    run = {k: options.pop(k) for k in run_keys if k in options}
    labels, cases = _cases(robot, com_offsets, mismatches, directions, pair, options)
    start = time.perf_counter()
    results = simulate_cases(robot, rows, cases, **run)
    wall = time.perf_counter() - start
    table = []
    for (kind, value), res in zip(labels, results):
        table.append({"kind": kind, "value": value, "start_tilt": res.figures["start_tilt"],
                      "max_tilt": res.max_tilt, "max_rotation": res.max_rotation,
                      "max_yaw": res.figures["max_abs_rpy"][2],
                      "max_error": res.max_error, "min_tension": res.figures["min_tension"],
                      "slack_events": len(res.slack), "ok": res.ok})
    settings = dict(results[0].settings, case=cases[0].describe(), cases=len(cases),
                    duration=float(results[0].t[-1]))
    return Sensitivity(table, settings, wall)


def _cases(robot, com_offsets, mismatches, directions, pair, options) -> tuple:
    """(labels (kind, value), Cases) of :func:`tilt_sensitivity`: the nominal
    case, each CoM offset along each direction, each mismatch in ``pair``."""
    axes = {"x": 0, "y": 1, "z": 2}
    labels, cases = [("none", 0.0)], [Case.of(robot, **options)]
    for d in directions:
        for off in com_offsets:
            delta = np.zeros(3)
            delta[axes[d]] = off
            labels.append((f"com_{d}", float(off)))
            cases.append(Case.of(robot, com_offset=delta, **options))
    for e in mismatches:
        err = np.zeros(6)
        err[2 * pair], err[2 * pair + 1] = 0.5 * e, -0.5 * e
        labels.append((f"mismatch_{PAIR_NAMES[pair]}", float(e)))
        cases.append(Case.of(robot, length_error=err, **options))
    return labels, cases
