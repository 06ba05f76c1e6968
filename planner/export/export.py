"""Winch angles, the controller CSV and its sidecar, forward kinematics.

The CSV is the interface to the winch controller (see ``DESIGN.md``): one
header row, then one row per sample at t_k = k / rate from t = 0, SI units
(rad for angles), the columns :data:`COLUMNS` in that order, followed by the
motor columns :data:`MOTOR_COLUMNS`.  Next to it, ``<csv>.json`` records the
unit of every column, the resolved robot, the problem file's hash, the toolkit
version, the rate and the verification report.

Per pair k (12, 34, 56) the cable length rho_k = |a*_k - p| is wound by one
winch.  The winch commands the unstretched length (the stretch fed
forward, :mod:`planner.robot.elastic`): l_k = rho_k - s_k, s_k the pair's mean
stretch at the planned tensions (with the damping's share); its drum turns by theta_k = (l_k -
l_k,home) / r_eff (positive when the cable pays out), with r_eff =
sqrt(r^2 + (pitch / 2 pi)^2), and the motor by gear_ratio * theta_k.  The
robot is assembled at its static equilibrium at home: cable i's
unstretched length there is L0_i(home) = rho_i(home) / (1 + tau_i(home) /
EA_i), and L0_i(t) = L0_i(home) + r_eff theta_k(t).

Both files are written atomically (:func:`planner.files.atomic.atomic_write`):
put in place together or not at all, never half-written; inside ``with
planner.files.atomic.Outputs():`` together with the run's other files.  A text
file object instead of a path gets the CSV alone (no sidecar).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from ..files.atomic import atomic_write
from ..files.csvread import read_columns
from ..files.strictjson import json_safe
from ..errors import InfeasibleError, real_array
from ..simulate.gate import elastic_gate
from ..feasibility.result import check
from ..robot.robot import PAIR_NAMES, Robot
from ..feasibility.trajectory import Trajectory, sample_rate
from ..robot.columns import COLUMNS, require_winch, winch_columns
from ..robot.elastic import home_command, home_state, stiffness
from ..robot.winch import home_lengths, motor_scale
from ..robot.workspace import in_static_workspace
from ..version import __version__

#: Extra columns after :data:`COLUMNS`: the motor side of each winch.
MOTOR_COLUMNS = (*(f"motor_angle_{k}" for k in PAIR_NAMES),
                 *(f"motor_speed_{k}" for k in PAIR_NAMES),
                 *(f"motor_acceleration_{k}" for k in PAIR_NAMES))

#: Every column :func:`export_csv` writes, in order.
ALL_COLUMNS = COLUMNS + MOTOR_COLUMNS

_UNIT_OF_PREFIX = {"t": "s", "x": "m", "y": "m", "z": "m",
                   "vx": "m/s", "vy": "m/s", "vz": "m/s",
                   "ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2",
                   "rho": "m", "theta": "rad", "omega": "rad/s", "tau": "N",
                   "motor_angle": "rad", "motor_speed": "rad/s",
                   "motor_acceleration": "rad/s^2"}

#: Unit of every column of :data:`ALL_COLUMNS`.
UNITS = {c: _UNIT_OF_PREFIX[c if c in _UNIT_OF_PREFIX else c.rsplit("_", 1)[0]]
         for c in ALL_COLUMNS}

#: Number format of the CSV (12 significant digits; the interface asks >= 9).
#: The time column is written instead as the shortest text that reads back
#: as the same double, so every row's t is exactly k / rate.
NUMBER_FORMAT = "%.12g"

#: Largest |v| (m/s) and |a| (m/s^2) component accepted as "at rest" at the
#: two ends of an exported trajectory.
REST_VELOCITY_TOL = 1e-6
REST_ACCELERATION_TOL = 1e-6

#: Rows formatted per write call (bounds the memory of the text buffer).
WRITE_CHUNK = 8192

#: Format tag of the sidecar, bumped when its layout changes.
SIDECAR_FORMAT = "planner-winch-csv/2"


# ------------------------------------------------------------------ columns
def csv_columns(robot, samples) -> dict:
    """Every CSV column for the samples, in file order (:data:`ALL_COLUMNS`).

    Parameters
    ----------
    robot : Robot
        With a winch.
    samples : planner.feasibility.trajectory.Samples
        N samples (t (N,) s, p, v, a (N, 3)).

    Returns
    -------
    dict of str -> ndarray, shape (N,)
    """
    p = np.asarray(samples.p, dtype=float).reshape(-1, 3)
    v = np.asarray(samples.v, dtype=float).reshape(-1, 3)
    a = np.asarray(samples.a, dtype=float).reshape(-1, 3)
    out = {"t": np.asarray(samples.t, dtype=float).reshape(-1)}
    for prefix, block in (("", p), ("v", v), ("a", a)):
        for c, axis in enumerate("xyz"):
            out[prefix + axis] = block[:, c]
    out.update(winch_columns(robot, samples))
    return {name: out[name] for name in ALL_COLUMNS}


# ------------------------------------------------------------------ writing
def _write_chunk(fh, rows) -> None:
    """Write rows (n, columns) of numbers as CSV lines: the first column
    (time) exactly (shortest round-trip text), the others with
    :data:`NUMBER_FORMAT`."""
    fmt = ",".join([NUMBER_FORMAT] * (rows.shape[1] - 1))
    fh.write("".join(f"{float(row[0])!r},{fmt % tuple(row[1:])}\n" for row in rows))


def _write_table(fh, names, table) -> None:
    fh.write(",".join(names) + "\n")
    for start in range(0, len(table), WRITE_CHUNK):
        _write_chunk(fh, table[start:start + WRITE_CHUNK])


def write_columns(path, columns) -> int:
    """Write rows given as columns as the controller CSV, atomically, no sidecar.

    Parameters
    ----------
    path : str or os.PathLike
        The CSV file, in an existing folder (:func:`planner.files.atomic.atomic_write`:
        put in place whole or not at all).
    columns : mapping of str -> array_like, shape (N,)
        Every column of :data:`ALL_COLUMNS` (:func:`csv_columns`), ``t`` on
        the grid k / rate (written exactly, the others with :data:`NUMBER_FORMAT`).

    Returns
    -------
    int
        The rows written.

    Raises
    ------
    ValueError
        A column missing, of another length or not finite: nothing written.
    OSError
        From the writer, naming ``path``.
    """
    missing = [c for c in ALL_COLUMNS if c not in columns]
    if missing:
        raise ValueError(f"columns missing: {', '.join(missing)}: not written")
    table = np.column_stack([np.asarray(columns[c], dtype=float).reshape(-1)
                             for c in ALL_COLUMNS]) + 0.0      # no "-0"
    if not np.all(np.isfinite(table)):
        bad = [c for k, c in enumerate(ALL_COLUMNS) if not np.all(np.isfinite(table[:, k]))]
        raise ValueError(f"non-finite values in the columns {', '.join(bad)}: not written")
    atomic_write([(path, lambda fh: _write_table(fh, ALL_COLUMNS, table))])
    return len(table)


def file_hash(path) -> str:
    """SHA-256 of a file's bytes, as ``"sha256:<hex>"``."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 16), b""):
            h.update(block)
    return "sha256:" + h.hexdigest()


def _validate_rest_ends(robot, trajectory) -> None:
    """ValueError unless the motion starts and ends at rest inside the SEW."""
    ends = trajectory.evaluate(np.array([0.0, trajectory.duration]))
    for k, when in enumerate(("starts", "ends")):
        t = ends.t[k]
        v = np.abs(ends.v[k]).max()
        a = np.abs(ends.a[k]).max()
        if not (v <= REST_VELOCITY_TOL and a <= REST_ACCELERATION_TOL):
            raise ValueError(
                f"an exported trajectory must start and end at rest, but it {when} "
                f"moving at t = {t:.6g} s: max |v| = {v:.3g} m/s, max |a| = {a:.3g} m/s^2 "
                f"(tolerances {REST_VELOCITY_TOL:g} m/s, {REST_ACCELERATION_TOL:g} m/s^2)")
    inside = in_static_workspace(robot, ends.p)
    for k, when in enumerate(("starts", "ends")):
        if not inside[k]:
            raise ValueError(
                f"an exported trajectory must start and end inside the static workspace "
                f"(the platform rests there), but it {when} at p = "
                f"{np.round(ends.p[k], 6).tolist()} m, t = {ends.t[k]:.6g} s, outside it")


def _validate_path_name(path) -> None:
    """ValueError for a file name that cannot be a new regular file: empty,
    with a NUL byte, ending in a separator, or an existing folder."""
    name = os.fspath(path)
    if isinstance(name, bytes):
        raise TypeError(f"path must be a str or os.PathLike of str, got bytes {name!r:.40}")
    if name == "" or "\0" in name:
        raise ValueError(f"path {name!r:.60} is " + ("empty" if name == "" else
                                                     "a name with a NUL byte"))
    if name.endswith(("/", os.sep)) or os.path.isdir(name):
        raise ValueError(f"path {name!r:.60} names a folder, not a file")


def export_csv(robot, trajectory, path, rate: float = 1000.0, problem_hash=None,
               force: bool = False, source=None, simulate: bool = True, rows=None):
    """Verify a trajectory and write the controller CSV and its JSON sidecar.

    Parameters
    ----------
    robot : Robot
        Must have a winch (``robot.winch``).
    trajectory : planner.feasibility.trajectory.Trajectory
        Must start and end at rest (|v|, |a| within :data:`REST_VELOCITY_TOL`,
        :data:`REST_ACCELERATION_TOL`) inside the static workspace.
    path : str or os.PathLike or text file object
        The CSV file, in an existing directory; the sidecar is ``<path>.json``.
        A text file object (say ``sys.stdout``) gets the CSV only, not atomic.
    rate : float
        Samples per second, Hz; rows at t_k = k / rate, k = 0 ..
        ceil(duration * rate) (:meth:`Trajectory.sample`).
    problem_hash : str, optional
        Recorded in the sidecar; when None, ``source``'s :func:`file_hash`
        if it names an existing file.
    force : bool
        Write even an infeasible motion: ``"feasible": false, "forced": true``.
    source : str or os.PathLike, optional
        Where the motion came from (the problem file), recorded as a string.
    simulate : bool
        Play the columns on the nominal elastic robot first
        (:func:`planner.simulate.gate.elastic_gate`), refusing them when it
        fails; else the sidecar's ``simulation`` is ``{"skipped": true}``.
    rows : mapping of str -> array_like, optional
        Gated and written instead of the trajectory's rows (an online run's legs joined):
        every column of :data:`ALL_COLUMNS`, its t, positions within 1e-9 m, else ValueError.

    Returns
    -------
    planner.feasibility.verify.Report
        The verification (v, jerk, winch limits on the command) at m x rate >=
        :data:`planner.files.bounds.VERIFY_RATE` (:func:`planner.feasibility.result.check`).

    Raises
    ------
    TypeError
        When ``robot``, ``trajectory``, ``path`` or ``rate`` is not of its type.
    InputError
        When the robot has no winch (key ``robot.winch``).
    ValueError
        For a rate not positive and finite, or a motion not at rest inside
        the static workspace at both ends (also with ``force``).
    planner.InfeasibleError
        When the verifier (``.report``) or the elastic gate (``.gate``)
        refuses the motion and ``force`` is False; nothing is written.
    """
    stream, path, rate = _arguments(robot, trajectory, path, rate, force, simulate)
    report, samples = _verified(robot, trajectory, rate, force)
    columns, table = _table(robot, samples if rows is None else _given(samples, rows))
    simulation = _simulation(robot, columns, simulate, force)
    text = _sidecar_text(robot, trajectory, path.name, rate, len(samples), report, simulation,
                         force, problem_hash, source)
    _write(stream, path, table, text)
    report.simulation = simulation if simulate else None
    return report


def _verified(robot, trajectory, rate, force):
    """(the report, the samples) of a motion at rest at both ends;
    :class:`planner.InfeasibleError` for an infeasible one without ``force``."""
    _validate_rest_ends(robot, trajectory)
    # At VERIFY_RATE or finer, whatever the rate: a violation between the rows
    # counts.  Bounded before any sample is made (then so are the rows).
    report = check(robot, trajectory, rate, commanded=True)
    samples = trajectory.sample(rate)
    if not report.feasible and not force:
        raise InfeasibleError.of_report(report)
    return report, samples


def _arguments(robot, trajectory, path, rate, force, simulate):
    """:func:`export_csv`'s arguments checked: (the text stream or None, the
    CSV's Path (``-`` for a stream), the rate in Hz)."""
    if not isinstance(robot, Robot):
        raise TypeError(f"robot must be a planner.Robot, got {type(robot).__name__}")
    if not isinstance(trajectory, Trajectory):
        raise TypeError(f"trajectory must be a planner.Trajectory, got {type(trajectory).__name__}")
    if not (hasattr(path, "write") or isinstance(path, (str, os.PathLike))):
        raise TypeError(f"path must be a file name or a text file object, got "
                        f"{type(path).__name__}")
    for name, flag in (("force", force), ("simulate", simulate)):
        if not isinstance(flag, (bool, np.bool_)):
            raise TypeError(f"{name} must be True or False, got {type(flag).__name__} "
                            f"{flag!r:.40}")
    if not hasattr(path, "write"):
        _validate_path_name(path)
    require_winch(robot)
    rate = sample_rate(rate)
    stream = path if hasattr(path, "write") else None
    path = Path("-" if stream is not None else path)
    if stream is None and not path.parent.is_dir():
        raise ValueError(f"{path}: the directory {str(path.parent)!r} does not exist")
    return stream, path, rate


def _given(samples, rows) -> dict:
    """``rows`` (name -> (N,)) checked against the trajectory's samples."""
    missing = [c for c in ALL_COLUMNS if c not in rows]
    if missing:
        raise ValueError(f"rows: columns missing: {', '.join(missing)}: not written")
    given = {c: np.asarray(rows[c], dtype=float).reshape(-1) for c in ALL_COLUMNS}
    p = np.column_stack([given[c] for c in "xyz"]) if len(given["t"]) == len(samples.t) else None
    if p is None or not np.array_equal(given["t"], samples.t) or \
            not np.all(np.abs(p - samples.p) <= 1e-9):
        raise ValueError("rows: not the trajectory's rows (their t or positions differ from "
                         "its samples'): not written")
    return given


def _table(robot, samples):
    """The columns (name -> (N,)) and the table (N, columns) of the CSV
    (``samples``: the columns themselves when a dict); ValueError naming the
    columns with a non-finite value."""
    columns = samples if isinstance(samples, dict) else csv_columns(robot, samples)
    table = np.column_stack([columns[c] for c in ALL_COLUMNS]) + 0.0   # no "-0"
    if not np.all(np.isfinite(table)):
        bad = [c for c in ALL_COLUMNS if not np.all(np.isfinite(columns[c]))]
        raise ValueError(f"non-finite values in the columns {', '.join(bad)}: not written")
    return columns, table


def _simulation(robot, columns, simulate: bool, force: bool) -> dict:
    """The sidecar's ``simulation`` block: the elastic gate's summary
    (:meth:`planner.feasibility.stats.GateSummary.to_dict`) and its message
    (:class:`planner.InfeasibleError` with its ``gate`` when it fails without
    ``force``), or skipped."""
    if not simulate:
        return {"skipped": True, "ok": None,
                "reason": "not simulated (--no-simulate): not proven on elastic cables"}
    gate = elastic_gate(robot, columns)
    if not gate.ok and not force:
        raise InfeasibleError.of_gate(gate)
    return dict(gate.summary.to_dict(), message=gate.message)


def _sidecar_text(robot, trajectory, name, rate, samples, report, simulation, force,
                  problem_hash, source) -> str:
    """The JSON sidecar of a CSV named ``name`` with ``samples`` rows (the
    problem's hash ``source``'s when None)."""
    if problem_hash is None and source is not None and Path(source).is_file():
        problem_hash = file_hash(source)
    winch = robot.winch
    feasible = report.feasible and simulation["ok"] is not False
    sidecar = {
        "format": SIDECAR_FORMAT,
        "csv": name,
        "columns": list(ALL_COLUMNS),
        "units": dict(UNITS),
        "rate": rate,
        "samples": samples,
        "duration": trajectory.duration,
        "number_format": NUMBER_FORMAT,
        "time_format": "shortest round-trip (t is exactly k / rate)",
        "feasible": feasible,
        "forced": bool(force and not feasible),
        "problem_hash": problem_hash,
        "source": None if source is None else str(source),
        "planner_version": __version__,
        "robot": robot.to_dict(),
        "winch": {"effective_radius": winch.effective_radius,
                  "motor_radians_per_metre": motor_scale(winch),
                  "home_cable_lengths": home_lengths(robot).tolist(),
                  "home_commanded_lengths": home_command(robot).tolist()},
        "elasticity": {"stiffness": stiffness(robot).tolist(),
                       "damping": robot.elasticity.damping,
                       "stretch_compensated": True,
                       "home_tensions": home_state(robot)[1].tolist(),
                       "home_unstretched_lengths": home_state(robot)[2].tolist()},
        "verification": report.to_dict(),
        "simulation": simulation,
        "summary": report.summary(),
    }
    return json.dumps(json_safe(sidecar), indent=2, allow_nan=False) + "\n"


def _write(stream, path: Path, table, text: str) -> None:
    """The table to ``stream`` (no sidecar), or the CSV and its sidecar
    ``text`` atomically to ``path`` and ``<path>.json``."""
    if stream is not None:
        _write_table(stream, ALL_COLUMNS, table)
        stream.flush()
    else:
        atomic_write([(path, lambda fh: _write_table(fh, ALL_COLUMNS, table)),
                      (Path(str(path) + ".json"), lambda fh: fh.write(text))])


# ------------------------------------------------------------------ reading
def read_csv(path, required=COLUMNS) -> dict:
    """Read a CSV written by :func:`export_csv` (or any numeric CSV with a header).

    Parameters
    ----------
    path : str or os.PathLike
    required : sequence of str
        Columns that must be present (default :data:`COLUMNS`).

    Returns
    -------
    dict of str -> ndarray, shape (N,)
        Every column of the file, in file order, in the units of
        :data:`UNITS`.

    Raises
    ------
    ValueError
        One line naming the file and, where it applies, the line and column:
        a file that cannot be read, bytes that are not UTF-8 or a control
        character, an empty file or one without data rows, a missing or
        repeated column, a row with the wrong number of fields, a
        non-numeric or non-finite value; with ``t`` required, a time column
        off the grid t_k = k h from t = 0 (:mod:`planner.files.csvread`, which
        also reads a file chunk by chunk in flat memory).
    """
    return read_columns(path, required)


# -------------------------------------------------------- forward kinematics
def forward_kinematics(robot, rho) -> np.ndarray:
    """P from the three pair cable lengths: trilateration below plane Pi.

    P lies on the three spheres centred at a*_12, a*_34, a*_56 with radii
    rho_12, rho_34, rho_56 (every cable of pair k has length |a*_k - p|).
    In the orthonormal frame (e_x, e_y) of plane Pi at a*_12, with e_z = -n
    (n the upward normal), the closed form is

        x = (rho_1^2 - rho_2^2 + d^2) / (2 d)
        y = (rho_1^2 - rho_3^2 + i^2 + j^2 - 2 i x) / (2 j)
        z = +sqrt(rho_1^2 - x^2 - y^2)

    with d = |a*_34 - a*_12|, i, j the coordinates of a*_56; the root z > 0
    is the one below Pi.

    Parameters
    ----------
    robot : Robot
    rho : array_like, shape (N, 3) or (N, 6), or (3,) or (6,) for one sample
        Pair lengths rho_12, rho_34, rho_56, m; or the six cable lengths
        (``robot.cable_lengths``), of which each pair's mean is used.

    Returns
    -------
    ndarray, shape (N, 3)
        Positions of P, m.  Rows where the spheres do not meet (no real
        solution) are NaN; a solution that only fails by rounding (within
        1e-12 of the squared lengths) is put on plane Pi.

    Raises
    ------
    TypeError
        For a ``rho`` that is not of real numbers (complex, object, text...:
        :func:`planner.errors.real_array`).
    ValueError
        For a shape other than those above.
    """
    rho = _pair_lengths(rho)
    c0, c1, c2 = robot.astar
    ez = -robot.plane_normal
    ex = (c1 - c0) / np.linalg.norm(c1 - c0)
    ey = np.cross(ez, ex)
    d = float(np.dot(c1 - c0, ex))
    i = float(np.dot(c2 - c0, ex))
    j = float(np.dot(c2 - c0, ey))
    r0, r1, r2 = (rho[:, k] ** 2 for k in range(3))
    x = (r0 - r1 + d * d) / (2 * d)
    y = (r0 - r2 + i * i + j * j - 2 * i * x) / (2 * j)
    z2 = r0 - x * x - y * y
    tol = 1e-12 * np.maximum(r0, robot.scale ** 2)
    z = np.sqrt(np.where((z2 < 0) & (z2 >= -tol), 0.0, z2), where=z2 >= -tol,
                out=np.full_like(z2, np.nan))
    z = np.where(np.isfinite(rho).all(axis=1) & (rho >= 0).all(axis=1), z, np.nan)
    return c0 + x[:, None] * ex + y[:, None] * ey + z[:, None] * ez


def _pair_lengths(rho) -> np.ndarray:
    """:func:`forward_kinematics`'s ``rho`` as pair lengths, shape (N, 3), m:
    one sample made a row, six cable lengths made their pairs' means."""
    rho = real_array(rho, "rho", "forward_kinematics")
    if rho.ndim == 1:
        rho = rho[None, :]
    if rho.ndim != 2 or rho.shape[1] not in (3, 6):
        raise ValueError(f"rho must have shape (N, 3) pair lengths or (N, 6) cable lengths, "
                         f"got {rho.shape}")
    if rho.shape[1] == 6:
        rho = 0.5 * (rho[:, 0::2] + rho[:, 1::2])
    return rho
