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
   the plan (:func:`planner.gate.elastic_gate`)?
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .gate import GateResult, elastic_gate
from .export import (COLUMNS, REST_ACCELERATION_TOL, REST_VELOCITY_TOL, forward_kinematics,
                     read_csv, winch_columns)
from .robot import PAIR_NAMES
from .winch import cable_rates, home_lengths
from .trajectory import Samples
from .verify import Report, verify
from .workspace import in_static_workspace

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


def _centred(x, t):
    """Centred difference dx/dt at the interior samples, shape (N - 2, ...)."""
    dt = (t[2:] - t[:-2]).reshape((-1,) + (1,) * (x.ndim - 1))
    return (x[2:] - x[:-2]) / dt


def _compare(name, got, want, tol, t, out):
    """Append a line to ``out`` when |got - want| exceeds ``tol`` anywhere."""
    err = np.abs(np.asarray(got) - np.asarray(want))
    if err.ndim > 1:
        err = err.max(axis=1)
    k = int(np.argmax(err))
    if err[k] > tol:
        out.append(f"{name}: off by {err[k]:.3g} (tolerance {tol:.3g}) at t = {t[k]:.6g} s")


def check_csv(robot, path, simulate: bool = True) -> CsvCheck:
    """Check that a CSV's columns agree and that its motion is feasible.

    Parameters
    ----------
    robot : Robot
        With a winch (the drum columns need it).
    path : str or Path
    simulate : bool
        Run the elastic gate when the columns agree and the verifier passes.

    Returns
    -------
    CsvCheck

    Raises
    ------
    ValueError
        When the file is not a CSV with the agreed columns (see
        :func:`planner.export.read_csv`), or has fewer than three rows.
    """
    cols = read_csv(path, required=COLUMNS)
    t = cols["t"]
    if len(t) < 3:
        raise ValueError(f"{path}: needs at least 3 rows to check derivatives, has {len(t)}")
    out: list = []
    if not np.all(np.diff(t) > 0):
        k = int(np.argmin(np.diff(t)))
        out.append(f"t: not strictly increasing at row {k + 2} (t = {t[k + 1]:.6g} s)")
        return CsvCheck(out, None)
    p = np.column_stack([cols["x"], cols["y"], cols["z"]])
    v = np.column_stack([cols["vx"], cols["vy"], cols["vz"]])
    a = np.column_stack([cols["ax"], cols["ay"], cols["az"]])
    jerk = np.gradient(a, t, axis=0, edge_order=2)

    # Centred differences are exact for quadratics: the error is at most
    # dt^2 / 6 times the next derivative, which we bound from the data itself.
    dt = float(np.max(np.diff(t)))
    inner = t[1:-1]
    j_peak = float(np.abs(jerk).max())
    _compare("velocity vs d(position)/dt", _centred(p, t), v[1:-1],
             1e-6 + dt ** 2 * j_peak + 1e-4 * dt * np.abs(a).max(), inner, out)
    snap = np.abs(_centred(jerk, t)).max() if len(t) > 4 else 0.0
    _compare("acceleration vs d(velocity)/dt", _centred(v, t), a[1:-1],
             1e-6 + dt ** 2 * snap + dt * j_peak, inner, out)

    samples = Samples(t, p, v, a, jerk)
    want = winch_columns(robot, samples)
    rho = np.column_stack([cols[f"rho_{k}"] for k in PAIR_NAMES])
    _compare("cable lengths vs positions", rho,
             np.column_stack([want[f"rho_{k}"] for k in PAIR_NAMES]), LENGTH_TOL, t, out)
    with np.errstate(invalid="ignore"):
        p_fk = forward_kinematics(robot, rho)
    _compare("positions vs forward kinematics of the cable lengths",
             np.nan_to_num(p_fk, nan=np.inf), p, LENGTH_TOL, t, out)
    # The drum columns command the length less the fed-forward stretch, whose
    # rates follow the tension rates, which need the jerk: here a centred
    # difference of the acceleration column.  The stretch part is compared
    # to STRETCH_TOL of its largest value; the geometric part exactly.
    rates = cable_rates(robot, p, v, a)
    r_eff, gear = robot.winch.effective_radius, robot.winch.gear_ratio
    geometric = {"theta": (rates[0] - home_lengths(robot)) / r_eff, "omega": rates[1] / r_eff,
                 "motor_acceleration": gear * rates[2] / r_eff}
    geometric["motor_angle"], geometric["motor_speed"] = (gear * geometric["theta"],
                                                          gear * geometric["omega"])
    for group in ("theta", "omega", "motor_angle", "motor_speed", "motor_acceleration"):
        names = [f"{group}_{k}" for k in PAIR_NAMES]
        if not all(n in cols for n in names):
            continue
        ref = np.column_stack([want[n] for n in names])
        exact = ANGLE_TOL * (gear if group == "motor_angle" else 1.0) \
            if group in ("theta", "motor_angle") else 1e-6 * max(1.0, np.abs(ref).max())
        tol = exact + STRETCH_TOL * np.abs(ref - geometric[group]).max()
        what = "(drum) vs cable lengths" if group in ("theta", "omega") else "vs gear ratio x drum"
        _compare(f"{group} {what}", np.column_stack([cols[n] for n in names]), ref, tol, t,
                 out)
    ends_v = np.abs(v[[0, -1]]).max(axis=1)
    ends_a = np.abs(a[[0, -1]]).max(axis=1)
    rest_ok = (ends_v <= REST_VELOCITY_TOL) & (ends_a <= REST_ACCELERATION_TOL)
    inside = in_static_workspace(robot, p[[0, -1]])
    for k, when in enumerate(("first", "last")):
        if not rest_ok[k]:
            out.append(f"the {when} row is not at rest (|v| = {ends_v[k]:.3g} m/s, "
                       f"|a| = {ends_a[k]:.3g} m/s^2): a controller holds the platform still "
                       "before the first and after the last row")
        elif not inside[k]:
            out.append(f"the {when} row rests outside the static workspace at "
                       f"{np.round(p[[0, -1]][k], 6).tolist()} m")
    tau = np.column_stack([cols[f"tau_{i}"] for i in range(1, 7)])
    tau_ref = np.column_stack([want[f"tau_{i}"] for i in range(1, 7)])
    _compare("tensions vs position and acceleration", tau, tau_ref,
             1e-6 * max(1.0, np.abs(tau_ref).max()), t, out)
    report = verify(robot, t, p, a, v=v, jerk=jerk)
    gate = elastic_gate(robot, cols) if simulate and not out and report.feasible else None
    return CsvCheck(out, report, gate)
