"""Check a controller CSV, from this tool or another (``planner check``).

Two questions, both must be yes:

1. Do the columns agree with each other?  Velocity and acceleration must be
   the time derivatives of position (centred differences, to a tolerance
   scaled by the sampling step), the cable lengths must follow from the
   positions and lead back to them by forward kinematics, the drum angles and
   speeds from the lengths less the stretch fed forward (within
   :data:`STRETCH_TOL` of the stretch part), the motor columns (when present) from the drum
   ones through the gear ratio, the tensions from position and acceleration;
   and the first and last rows must be at rest inside the static workspace.
2. Does the verifier pass the motion, winch limits included (the jerk is the
   centred difference of the acceleration)?
3. Does the motion hold on elastic cables: does the nominal elastic
   simulation of the CSV keep every tension above half of tau_min and track
   the plan (:func:`planner.simulate.gate.elastic_gate_csv`, streamed)?
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dataclasses import dataclass, field

import numpy as np

from ..files.csvread import READ_CHUNK, iter_csv, windows
from .gate import GateResult, elastic_gate_csv
from ..robot.columns import winch_columns
from ..export.export import COLUMNS, REST_ACCELERATION_TOL, REST_VELOCITY_TOL, forward_kinematics
from ..robot.robot import PAIR_NAMES
from ..simulate import refuse_long_csv
from ..robot.winch import cable_rates, home_lengths
from ..feasibility.trajectory import Samples
from ..feasibility.verify import Report, VerifyStream
from ..robot.workspace import in_static_workspace
import os

if TYPE_CHECKING:
    from ..robot.robot import Robot

#: Absolute tolerance on lengths and positions, m.
LENGTH_TOL = 1e-6
#: Absolute tolerance on angles, rad.
ANGLE_TOL = 1e-6
#: Tolerance on the stretch part of the drum and motor columns, as a
#: fraction of its largest value (it is recomputed from a jerk estimated by
#: centred differences; a CSV without the stretch fed forward is off by 100 %).
STRETCH_TOL = 0.05


@dataclass
class CsvCheck:
    """The outcome of :func:`check_csv`.

    Attributes
    ----------
    disagreements : list of str
        One line per column group that disagrees: what, by how much, where.
    report : Report
        The verifier's report on the CSV's motion.
    simulation : GateResult or None
        The elastic gate's verdict; None when not simulated (asked so, or the
        columns disagree or the verifier rejects the motion).
    """

    disagreements: list = field(default_factory=list)
    report: Report | None = None
    simulation: GateResult | None = None

    @property
    def ok(self) -> bool:
        return (not self.disagreements and self.report is not None and self.report.feasible
                and (self.simulation is None or self.simulation.ok))


#: Rows of context a window of the CSV needs on each side: the jerk is a
#: centred difference of the acceleration, and the verifier's command takes
#: :attr:`planner.feasibility.verify.VerifyStream.CONTEXT` more.
CONTEXT = VerifyStream.CONTEXT + 1

#: The jerk put where the centred difference of the acceleration overflows, m/s^3.
_HUGE = float(np.finfo(float).max)

#: The drum and motor column groups, in the order they are reported.
_DRUM_GROUPS = ("theta", "omega", "motor_angle", "motor_speed", "motor_acceleration")


def _centred(x, t):
    """Centred difference dx/dt at the interior samples, shape (N - 2, ...)."""
    dt = (t[2:] - t[:-2]).reshape((-1,) + (1,) * (x.ndim - 1))
    return (x[2:] - x[:-2]) / dt


class _Scan:
    """What the check keeps while it reads the CSV window by window: the
    largest error of every comparison with its time, the peaks its
    tolerances are scaled by, the two end rows, and the verifier's stream."""

    def __init__(self, robot, names):
        self.robot = robot
        self.groups = [g for g in _DRUM_GROUPS if all(f"{g}_{k}" in names for k in PAIR_NAMES)]
        self.worst = {}                 # comparison -> (error, time)
        self.peak = {}                  # quantity -> largest value
        self.ends = []                  # (p, v, a) of the first and the last row
        self.rows = 0
        self.verifier = VerifyStream(robot, True, True)

    def error(self, name, got, want, t) -> None:
        """Keep the largest |got - want| (rows of ``t``) of comparison ``name``."""
        err = np.abs(np.asarray(got) - np.asarray(want))
        err = np.where(np.isnan(err), np.inf, err)       # NaN: no agreement at all
        if err.ndim > 1:
            err = err.max(axis=1)
        if len(err) == 0:
            return
        k = int(np.argmax(err))
        if name not in self.worst or err[k] > self.worst[name][0]:
            self.worst[name] = (float(err[k]), float(t[k]))

    def top(self, name, values) -> None:
        """Keep the largest |value| of ``name``."""
        if np.size(values):
            self.peak[name] = max(self.peak.get(name, 0.0), float(np.abs(values).max()))

    def window(self, cols, keep, last) -> None:
        """Compare the columns at the rows ``keep`` of one window (the
        others are context), and feed them to the verifier."""
        robot, (lo, hi) = self.robot, (keep.start, keep.stop)
        t = cols["t"]
        p = np.column_stack([cols["x"], cols["y"], cols["z"]])
        v = np.column_stack([cols["vx"], cols["vy"], cols["vz"]])
        a = np.column_stack([cols["ax"], cols["ay"], cols["az"]])
        jerk = np.gradient(a, t, axis=0, edge_order=2)
        if not np.isfinite(jerk).all():     # accelerations near 1e308: judged, as huge
            jerk = np.nan_to_num(jerk, nan=_HUGE, posinf=_HUGE, neginf=-_HUGE)
        inner = slice(max(lo, 1) - 1, min(hi, len(t) - 1) - 1)   # of the centred arrays
        tc = t[1:-1][inner]
        self.error("velocity", _centred(p, t)[inner], v[1:-1][inner], tc)
        self.error("acceleration", _centred(v, t)[inner], a[1:-1][inner], tc)
        self.top("snap", _centred(jerk, t)[inner])
        self.top("dt", np.diff(t[max(lo - 1, 0):hi]))
        self.top("jerk", jerk[keep])
        self.top("a", a[keep])
        want = winch_columns(robot, Samples(t, p, v, a, jerk))
        tk = t[keep]
        rho = np.column_stack([cols[f"rho_{k}"] for k in PAIR_NAMES])[keep]
        self.error("rho", rho, np.column_stack([want[f"rho_{k}"] for k in PAIR_NAMES])[keep], tk)
        p_fk = forward_kinematics(robot, rho)
        self.error("fk", np.nan_to_num(p_fk, nan=np.inf), p[keep], tk)
        rates = cable_rates(robot, p[keep], v[keep], a[keep])
        r_eff, gear = robot.winch.effective_radius, robot.winch.gear_ratio
        geometric = {"theta": (rates[0] - home_lengths(robot)) / r_eff,
                     "omega": rates[1] / r_eff, "motor_acceleration": gear * rates[2] / r_eff}
        geometric["motor_angle"], geometric["motor_speed"] = (gear * geometric["theta"],
                                                              gear * geometric["omega"])
        for group in self.groups:
            names = [f"{group}_{k}" for k in PAIR_NAMES]
            ref = np.column_stack([want[n] for n in names])[keep]
            self.top(f"{group} ref", ref)
            self.top(f"{group} stretch", ref - geometric[group])
            self.error(group, np.column_stack([cols[n] for n in names])[keep], ref, tk)
        tau_ref = np.column_stack([want[f"tau_{i}"] for i in range(1, 7)])[keep]
        self.top("tau", tau_ref)
        self.error("tau", np.column_stack([cols[f"tau_{i}"] for i in range(1, 7)])[keep],
                   tau_ref, tk)
        if lo == 0:
            self.ends.append((p[0], v[0], a[0]))
        if last:
            self.ends.append((p[-1], v[-1], a[-1]))
        self.verifier.add(t, p, a, v, jerk, keep)
        self.rows += hi - lo

    def disagreements(self) -> list:
        """One line per comparison whose largest error exceeds its tolerance."""
        peak, out = self.peak, []
        dt, j_peak = peak["dt"], peak["jerk"]
        snap = peak.get("snap", 0.0) if self.rows > 4 else 0.0
        gear = self.robot.winch.gear_ratio
        checks = [("velocity vs d(position)/dt", "velocity",
                   1e-6 + dt ** 2 * j_peak + 1e-4 * dt * peak["a"]),
                  ("acceleration vs d(velocity)/dt", "acceleration",
                   1e-6 + dt ** 2 * snap + dt * j_peak),
                  ("cable lengths vs positions", "rho", LENGTH_TOL),
                  ("positions vs forward kinematics of the cable lengths", "fk", LENGTH_TOL)]
        for group in self.groups:
            exact = ANGLE_TOL * (gear if group == "motor_angle" else 1.0) \
                if group in ("theta", "motor_angle") else 1e-6 * max(1.0, peak[f"{group} ref"])
            what = "(drum) vs cable lengths" if group in ("theta", "omega") \
                else "vs gear ratio x drum"
            checks.append((f"{group} {what}", group,
                           exact + STRETCH_TOL * peak[f"{group} stretch"]))
        checks.append(("tensions vs position and acceleration", "tau",
                       1e-6 * max(1.0, peak["tau"])))
        for label, name, tol in checks:
            if name == "tau":
                out += self._rest()
            err, time = self.worst.get(name, (0.0, 0.0))
            if err > tol:
                out.append(f"{label}: off by {err:.3g} (tolerance {tol:.3g}) at t = {time:.6g} s")
        return out

    def _rest(self) -> list:
        """The first and last rows: at rest, inside the static workspace."""
        out = []
        p = np.array([e[0] for e in self.ends])
        inside = in_static_workspace(self.robot, p)
        for k, when in enumerate(("first", "last")):
            ends_v, ends_a = np.abs(self.ends[k][1]).max(), np.abs(self.ends[k][2]).max()
            if not (ends_v <= REST_VELOCITY_TOL and ends_a <= REST_ACCELERATION_TOL):
                out.append(f"the {when} row is not at rest (|v| = {ends_v:.3g} m/s, "
                           f"|a| = {ends_a:.3g} m/s^2): a controller holds the platform still "
                           "before the first and after the last row")
            elif not inside[k]:
                out.append(f"the {when} row rests outside the static workspace at "
                           f"{np.round(p[k], 6).tolist()} m")
        return out


def check_csv(robot: Robot, path: str | os.PathLike, simulate: bool = True,
              chunk_rows: int = READ_CHUNK) -> CsvCheck:
    """Check that a CSV's columns agree and that its motion is feasible.

    The file is read and checked :data:`~planner.files.csvread.READ_CHUNK` rows at
    a time (with :data:`CONTEXT` rows of each neighbour), so memory stays
    flat in its length; the elastic gate reads it again the same way and
    simulates it window by window (:func:`planner.simulate.gate.elastic_gate_csv`).
    A CSV whose simulation would take more than
    :data:`~planner.files.bounds.MAX_SIMULATION_STEPS` steps is refused before
    (:func:`planner.simulate.refuse_long_csv`).

    Parameters
    ----------
    robot : Robot
        With a winch (the drum columns need it).
    path : str or Path
    simulate : bool
        Run the elastic gate when the columns agree and the verifier passes.
    chunk_rows : int
        Rows read at a time.

    Returns
    -------
    CsvCheck

    Raises
    ------
    ValueError
        One line naming the file and the line, when the file is not a CSV
        with the agreed columns on the time grid (see
        :mod:`planner.files.csvread`), has fewer than three rows, or would take
        too long to simulate.
    """
    if simulate:
        refuse_long_csv(robot, path)
    reader = iter_csv(path, COLUMNS, chunk_rows)
    names = next(reader)
    scan = _Scan(robot, names)
    # Values far off (1e308 m) make infinities and NaN, judged as disagreements
    # or violations: numpy's warnings about them would only be noise.
    with np.errstate(all="ignore"):
        for data, lines, keep, last in windows(reader, CONTEXT):
            if last and len(data) < 3:          # then the whole file is this window
                raise ValueError(f"{path}:{lines[-1]}: needs at least 3 rows to check "
                                 f"derivatives, has {len(data)}")
            scan.window({name: data[:, c] for c, name in enumerate(names)}, keep, last)
        out = scan.disagreements()
        report = scan.verifier.report()
        gate = elastic_gate_csv(robot, path) \
            if simulate and not out and report.feasible else None
    return CsvCheck(out, report, gate)
