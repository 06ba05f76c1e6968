"""The export formats of a checked CSV (``planner export``): a registry by name.

:data:`FORMATS` maps a name to its :class:`Exporter`, a callable
``(robot, columns, out, **options) -> dict`` that writes ``out`` (and its
sidecar) atomically and returns the summary the command prints and puts in
its ``--json``.  ``columns`` are the CSV's (:func:`planner.export.export.read_csv`),
checked against the robot beforehand; ``options`` are those the exporter
names in :attr:`Exporter.options` (``csv``, the CSV file, is given to all).

- ``csv``: the CSV itself, byte for byte, and its sidecar (its ``csv`` key
  renamed to the new file).
- ``pvt``: the PVT table of the drum (or motor) angles (:mod:`.pvt`),
  played on the elastic gate before it is written.

- ``ros2-mcap``, ``ros2-bag``: one ROS 2 ``trajectory_msgs/JointTrajectory``
  (:mod:`.ros2`), in an MCAP file or a rosbag2 SQLite3 bag (a folder).

:func:`exporter` refuses an unknown name.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import InfeasibleError, InputError
from ..feasibility.retry import retry
from ..files.atomic import atomic_write
from ..files.strictjson import json_safe
from ..files.userfile import open_regular, read_bounded
from ..robot.robot import PAIR_NAMES
from ..simulate.gate import elastic_gate
from ..simulate.rows import RowError
from ..version import __version__
from .export import file_hash
from .pvt import DEFAULT_TOLERANCE, NUMBER_FORMAT, PvtTable, fit_pvt, pvt_rows

#: Format tag of a PVT table's sidecar.
PVT_FORMAT = "planner-pvt/1"

#: Fits a PVT export tries: the tolerance asked, then halved each time the
#: elastic gate refuses the table's playback (its acceleration steps at the
#: knots ring the cables' bounce mode, worst without damping), at most this
#: many times in all.
PVT_TRIES = 4

#: Largest sidecar read to copy, bytes (``planner certify``'s bound).
MAX_SIDECAR_BYTES = 16 << 20

#: The sides a PVT table is written for.
SIDES = ("drum", "motor")


@dataclass(frozen=True)
class Exporter:
    """An export format: ``write(robot, columns, out, **options) -> dict``,
    the options it takes (besides ``csv``) and one line about it."""

    name: str
    write: Callable[..., dict]
    options: tuple
    about: str

    def __call__(self, robot, columns: dict, out, **options) -> dict:
        return self.write(robot, columns, out, **options)


#: Export formats by name (:func:`register`).
FORMATS: dict[str, Exporter] = {}


def register(exporter: Exporter) -> Exporter:
    """Add ``exporter`` to :data:`FORMATS`; ValueError for a name taken."""
    if exporter.name in FORMATS:
        raise ValueError(f"the export format {exporter.name!r} is registered already")
    FORMATS[exporter.name] = exporter
    return exporter


def exporter(name) -> Exporter:
    """The exporter of ``name``; InputError at ``--format`` naming the valid ones."""
    if name not in FORMATS:
        raise InputError(("--format",), f"is not an export format: one of "
                         f"{', '.join(sorted(FORMATS))}", name)
    return FORMATS[name]


def _sidecar_of(path) -> Path:
    return Path(str(path) + ".json")


# ------------------------------------------------------------------ csv
def write_csv_copy(robot, columns: dict, out, *, csv) -> dict:
    """The CSV ``csv`` copied to ``out`` byte for byte, and its sidecar (when
    there is one) to ``out.json`` with its ``csv`` key naming ``out``; both
    at once (:func:`planner.files.atomic.atomic_write`)."""
    def copy(fh):
        with open_regular(csv) as source:
            shutil.copyfileobj(source, fh, 1 << 20)

    items: list = [(Path(out), copy)]
    side = _sidecar_of(csv)
    sidecar = None
    if side.is_file():
        record = json.loads(read_bounded(side, MAX_SIDECAR_BYTES).decode("utf-8"))
        if isinstance(record, dict) and "csv" in record:
            record["csv"] = Path(out).name
        text = (json.dumps(record, indent=2, allow_nan=False) + "\n").encode("utf-8")
        items.append((_sidecar_of(out), lambda fh: fh.write(text)))
        sidecar = str(_sidecar_of(out))
    atomic_write(items, binary=True)
    return {"format": "csv", "output": str(out), "sidecar": sidecar,
            "rows": int(len(columns["t"]))}


# ------------------------------------------------------------------ pvt
def pvt_names(side: str) -> tuple:
    """The PVT file's header: t, then angle and speed of each winch."""
    angle, speed = ("theta", "omega") if side == "drum" else ("motor_angle", "motor_speed")
    return ("t", *(f"{name}_{k}" for k in PAIR_NAMES for name in (angle, speed)))


def _gate(robot, columns: dict, table: PvtTable) -> tuple:
    """(ok, message, the gate's summary dict or None) of the table's playback
    on the elastic robot, played ``cubic`` as a PVT drive plays it.  A
    playback that the simulation refuses to read as a command of the plan
    (a drum angle that leaves the cable length by more than its tolerance)
    fails too."""
    try:
        gate = elastic_gate(robot, pvt_rows(columns, table), playback="cubic")
    except RowError as err:
        if not err.key or not str(err.key[0]).startswith(("theta_", "omega_")):
            raise
        return False, f"its playback leaves the plan's cable lengths: {err.message}", None
    return gate.ok, gate.message, dict(gate.summary.to_dict(), message=gate.message)


def _fit_gated(robot, columns, tolerance, scale) -> tuple:
    """(table, gate) of the first fit whose playback holds in the elastic gate,
    the tolerance halved after each refusal (:data:`PVT_TRIES` fits), or of
    the last fit; and the fits made."""
    def attempt(tol, last):
        table = fit_pvt(columns, tol, scale)
        gate = _gate(robot, columns, table)
        return (table, gate), (None if gate[0] else gate[1])

    outcome, made = retry(attempt, lambda tol, why: tol / 2, tolerance, PVT_TRIES)
    assert outcome is not None
    return outcome[0], outcome[1], made


def _pvt_text(table: PvtTable, side: str) -> str:
    """The PVT file: its header and one line a point (t exact, the rest
    :data:`NUMBER_FORMAT`)."""
    block = np.empty((table.points, 6))
    block[:, 0::2], block[:, 1::2] = table.angles, table.speeds
    fmt = ",".join([NUMBER_FORMAT] * 6)
    lines = [f"{float(t)!r},{fmt % tuple(row)}" for t, row in zip(table.times, block + 0.0)]
    return ",".join(pvt_names(side)) + "\n" + "\n".join(lines) + "\n"


def _pvt_sidecar(robot, table, side, tolerance, tries, simulation, out, csv) -> str:
    """The PVT file's JSON sidecar."""
    unit = {"t": "s"}
    for name in pvt_names(side)[1:]:
        unit[name] = "rad/s" if ("omega" in name or "speed" in name) else "rad"
    record = {
        "format": PVT_FORMAT, "pvt": Path(out).name, "columns": list(pvt_names(side)),
        "units": unit, "side": side, "gear_ratio": robot.winch.gear_ratio,
        "playback": "cubic Hermite of each segment through (t, angle, speed) at its ends",
        "tolerance_rad": tolerance, **table.summary(), "fits": tries,
        "csv": None if csv is None else str(csv),
        "csv_hash": None if csv is None else file_hash(csv), "planner_version": __version__,
        "simulation": simulation}
    return json.dumps(json_safe(record), indent=2, allow_nan=False) + "\n"


def write_pvt(robot, columns: dict, out, *, tolerance: float = DEFAULT_TOLERANCE,
              side: str = "drum", csv=None) -> dict:
    """The PVT table of the CSV's columns to ``out`` (and its sidecar
    ``out.json``), written only when its playback holds on the elastic gate.

    The table reproduces every row's drum angle within ``tolerance`` (rad
    of drum, on either side); when the gate refuses its playback, the fit is
    made again at half the tolerance, :data:`PVT_TRIES` fits in all: the
    table written is within the tolerance asked, its sidecar gives the one
    fitted (``fitted_tolerance_rad``).  ``side`` ``motor`` writes gear_ratio
    times the drum's angles and speeds (``motor_angle_ij``, ``motor_speed_ij``).

    Raises
    ------
    ValueError
        For a tolerance not positive and finite, a side not in :data:`SIDES`.
    planner.InfeasibleError
        When no fit's playback holds on the elastic gate; nothing written.
    """
    if side not in SIDES:
        raise ValueError(f"side must be one of {', '.join(SIDES)}, got {side!r}")
    scale = robot.winch.gear_ratio if side == "motor" else 1.0
    table, (ok, message, simulation), fits = _fit_gated(robot, columns, tolerance, scale)
    summary = {"format": "pvt", "output": str(out), "sidecar": str(_sidecar_of(out)),
               "side": side, "tolerance_rad": float(tolerance), **table.summary(),
               "fits": fits, "simulation": simulation}
    if not ok:
        summary.update(output=None, sidecar=None)
        raise InfeasibleError(f"the PVT table does not hold on elastic cables, not written "
                              f"(tolerance {tolerance:g} rad, then down to {table.tolerance:g}"
                              f" rad, {table.points} points): {message}", payload=summary)
    text = _pvt_text(table, side)
    sidecar = _pvt_sidecar(robot, table, side, float(tolerance), fits, simulation, out, csv)
    atomic_write([(Path(out), lambda fh: fh.write(text)),
                  (_sidecar_of(out), lambda fh: fh.write(sidecar))])
    summary["message"] = (f"{table.points} points for {table.rows} rows, largest drum-angle "
                          f"error {table.max_error:.3g} rad (tolerance {table.tolerance:g} rad"
                          + (f", halved {fits - 1} time(s) from {tolerance:g}" if fits > 1
                             else "") + f"); {message}")
    return summary


# ------------------------------------------------------------------ ROS 2
def _ros2(container: str) -> Callable[..., dict]:
    """The exporter of one ROS 2 JointTrajectory in ``container`` (``mcap``,
    ``bag``): :func:`planner.export.ros2.write_ros2`, replacing a file there."""
    def write(robot, columns: dict, out, *, side: str = "drum", topic: str | None = None,
              frame_id: str = "", csv=None) -> dict:
        from .ros2 import DEFAULT_TOPIC, write_ros2
        summary = write_ros2(robot, columns, out, container=container, side=side,
                             topic=DEFAULT_TOPIC if topic is None else topic,
                             frame_id=frame_id, replace=container == "mcap")
        return dict(summary, format=f"ros2-{container}", output=str(out), sidecar=None)
    return write


register(Exporter("csv", write_csv_copy, (), "the CSV and its sidecar, unchanged"))
register(Exporter("pvt", write_pvt, ("tolerance", "side"),
                  "a (t, angle, speed) table per winch at adaptive segment times"))
register(Exporter("ros2-mcap", _ros2("mcap"), ("side", "topic", "frame_id"),
                  "one ROS 2 trajectory_msgs/JointTrajectory in an MCAP file"))
register(Exporter("ros2-bag", _ros2("bag"), ("side", "topic", "frame_id"),
                  "one ROS 2 trajectory_msgs/JointTrajectory in a rosbag2 SQLite3 bag "
                  "(a folder)"))
