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

:func:`exporter` refuses an unknown name; :func:`export_request` checks a
format, its options and its output before any work (``planner export`` and
``planner plan --format``, which exports the CSV it writes, in the same
files put in place together: :func:`planner.export.planfiles.plan_to_files`).
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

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
    the options it takes (besides ``csv`` and ``csv_file``), one line about
    it, the ending of its default file name beside a CSV (:meth:`beside`),
    the packages it needs (import names, with what to install) and whether
    its output is a new folder (:meth:`check_target`)."""

    name: str
    write: Callable[..., dict]
    options: tuple
    about: str
    suffix: str = ".csv"
    requires: tuple = ()
    install: str = ""
    new_folder: bool = False

    def __call__(self, robot, columns: dict, out, **options) -> dict:
        return self.write(robot, columns, out, **options)

    def beside(self, csv: str) -> str:
        """The default output of this format for the CSV ``csv``: its name
        less ``.csv``, then :attr:`suffix` (``out/p2p.csv`` ->
        ``out/p2p.pvt.csv``, ``out/p2p.mcap``, ``out/p2p_bag``)."""
        stem = csv[:-4] if csv.lower().endswith(".csv") and len(csv) > 4 else csv
        return stem + self.suffix

    def missing(self) -> list:
        """The packages of :attr:`requires` that are not installed."""
        return [name for name in self.requires if not _installed(name)]

    def check_target(self, target) -> None:
        """Bad input, before any work, at the option of ``target`` (a
        :class:`planner.files.targets.Target` that passed
        :func:`~planner.files.targets.validate_outputs`) when this format
        writes a new folder (a rosbag2 bag) and something is there already."""
        if self.new_folder and os.path.lexists(target.path):
            raise target.error("exists already: a rosbag2 bag is written as a new folder, "
                               "never over a file or a folder (remove it, or name another)")


def _installed(name: str) -> bool:
    """Whether the package ``name`` can be imported (not imported here)."""
    if name in sys.modules:
        return sys.modules[name] is not None
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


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


#: The options of an export (:attr:`Exporter.options`) and their command-line names.
OPTION_NAMES = {"tolerance": "--tolerance", "side": "--side", "topic": "--topic",
                "frame_id": "--frame-id"}


@dataclass(frozen=True)
class ExportRequest:
    """An export checked before any work (:func:`export_request`): the
    exporter, its output (None: :meth:`Exporter.beside` the CSV) and the
    options it takes."""

    exporter: Exporter
    output: Optional[str] = None
    options: dict = field(default_factory=dict)

    def path_for(self, csv: str) -> str:
        """The file to write for the CSV ``csv``."""
        return self.output if self.output is not None else self.exporter.beside(csv)

    def write(self, robot, columns: dict, out, csv=None, csv_file=None) -> dict:
        """The export of ``columns`` to ``out`` (its summary); ``csv`` the
        CSV's name, ``csv_file`` where its bytes are now (default ``csv``)."""
        return self.exporter(robot, columns, out, csv=csv, csv_file=csv_file, **self.options)


def export_request(fmt, output: Optional[str] = None, options: Optional[dict] = None,
                   given=(), output_key: str = "--output") -> ExportRequest:
    """A format, its options and its output checked before any work.

    Parameters
    ----------
    fmt : str
        The format's name (:data:`FORMATS`).
    output : str, optional
        The file to write; ``-`` is refused (an export goes to a file).
    options : dict, optional
        Values of :data:`OPTION_NAMES`; those the format does not take are
        dropped, unless named in ``given``.
    given : iterable of str
        The options the user gave: one the format does not take is refused.
    output_key : str
        The option that names ``output`` in an error.

    Raises
    ------
    planner.InputError
        At ``--format`` for an unknown format or one whose packages are
        missing; at the option for one the format does not take, a
        tolerance not positive and finite or a side not in :data:`SIDES`;
        at ``output_key`` for ``-``.
    """
    chosen = exporter(fmt)
    options = dict(options or {})
    for name in given:
        if name not in chosen.options:
            raise InputError((OPTION_NAMES.get(name, name),),
                             f"is not an option of --format {fmt}", options.get(name))
    missing = chosen.missing()
    if missing:
        raise InputError(("--format",), f"needs the package {', '.join(missing)}: "
                         f"{chosen.install}", fmt)
    tolerance = options.get("tolerance")
    if "tolerance" in chosen.options and tolerance is not None and not (
            isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance > 0):
        raise InputError(("--tolerance",), "must be a positive finite number, rad", tolerance)
    side = options.get("side")
    if "side" in chosen.options and side is not None and side not in SIDES:
        raise InputError(("--side",), f"must be one of {', '.join(SIDES)}", side)
    if output == "-":
        raise InputError((output_key,), "an export goes to a file, with its sidecar: give a "
                         "file name (./- for a file named -)", output)
    return ExportRequest(chosen, output, {k: v for k, v in options.items()
                                          if k in chosen.options and v is not None})


def _sidecar_of(path) -> Path:
    return Path(str(path) + ".json")


# ------------------------------------------------------------------ csv
def write_csv_copy(robot, columns: dict, out, *, csv, csv_file=None) -> dict:
    """The CSV ``csv`` copied to ``out`` byte for byte (read from
    ``csv_file``, default ``csv``), and its sidecar (when there is one) to
    ``out.json`` with its ``csv`` key naming ``out``; both at once
    (:func:`planner.files.atomic.atomic_write`)."""
    def copy(fh):
        with open_regular(csv if csv_file is None else csv_file) as source:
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


def _pvt_sidecar(robot, table, side, tolerance, tries, simulation, out, csv,
                 csv_file=None) -> str:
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
        "csv_hash": None if csv is None else file_hash(csv if csv_file is None else csv_file),
        "planner_version": __version__,
        "simulation": simulation}
    return json.dumps(json_safe(record), indent=2, allow_nan=False) + "\n"


def write_pvt(robot, columns: dict, out, *, tolerance: float = DEFAULT_TOLERANCE,
              side: str = "drum", csv=None, csv_file=None) -> dict:
    """The PVT table of the CSV's columns to ``out`` (and its sidecar
    ``out.json``, which names ``csv`` and the hash of its bytes, read from
    ``csv_file``, default ``csv``), written only when its playback holds on
    the elastic gate.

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
    sidecar = _pvt_sidecar(robot, table, side, float(tolerance), fits, simulation, out, csv,
                           csv_file)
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
              frame_id: str = "", csv=None, csv_file=None) -> dict:
        from .ros2 import DEFAULT_TOPIC, write_ros2
        summary = write_ros2(robot, columns, out, container=container, side=side,
                             topic=DEFAULT_TOPIC if topic is None else topic,
                             frame_id=frame_id, replace=container == "mcap")
        return dict(summary, format=f"ros2-{container}", output=str(out), sidecar=None)
    return write


_ROS2_INSTALL = "pip install 'cspr-planner[ros2]'"

register(Exporter("csv", write_csv_copy, (), "the CSV and its sidecar, unchanged"))
register(Exporter("pvt", write_pvt, ("tolerance", "side"),
                  "a (t, angle, speed) table per winch at adaptive segment times",
                  suffix=".pvt.csv"))
register(Exporter("ros2-mcap", _ros2("mcap"), ("side", "topic", "frame_id"),
                  "one ROS 2 trajectory_msgs/JointTrajectory in an MCAP file",
                  suffix=".mcap", requires=("rosbags",), install=_ROS2_INSTALL))
register(Exporter("ros2-bag", _ros2("bag"), ("side", "topic", "frame_id"),
                  "one ROS 2 trajectory_msgs/JointTrajectory in a rosbag2 SQLite3 bag "
                  "(a folder)", suffix="_bag", requires=("rosbags",), install=_ROS2_INSTALL,
                  new_folder=True))
