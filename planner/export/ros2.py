"""The CSV's winch columns as one ROS 2 ``trajectory_msgs/msg/JointTrajectory``.

:func:`write_ros2` builds one message from the columns of a controller CSV
(:func:`planner.export.export.csv_columns` or
:func:`planner.export.export.read_csv`) and writes it with ``rosbags``
(pure Python, no ROS install: the optional extra ``ros2``) as one MCAP
file or as a rosbag2 bag (a folder holding an SQLite3 database and
``metadata.yaml``).  The message:

- ``header.stamp`` 0 (a JointTrajectoryController starts a trajectory
  stamped 0 when it receives it), ``header.frame_id`` as given;
- ``joint_names``: ``robot.winch.joint_names`` (pairs 12, 34, 56);
- one point per CSV row, in order: ``positions``, ``velocities``,
  ``accelerations`` of the three winches, drum side (``theta_ij`` rad,
  ``omega_ij`` rad/s, ``motor_acceleration_ij / gear_ratio`` rad/s^2: the
  CSV holds the drum's acceleration only as the motor's) or motor side
  (``motor_angle_ij``, ``motor_speed_ij``, ``motor_acceleration_ij``);
  ``effort`` empty; ``time_from_start`` the row's ``t``, rounded to the
  nanosecond.  Without the ``motor_acceleration_ij`` columns (a CSV of
  another tool) ``accelerations`` is empty in every point: nothing is
  estimated by differences.

The message is written once, at bag time 0 ns, on one topic.  Every output
is written whole or not at all: the bag is built in a staging folder beside
its target and renamed onto it (:func:`planner.files.atomic.commit_folder`),
the MCAP file is copied from there through
:func:`planner.files.atomic.atomic_write`.
"""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Literal

import numpy as np

from ..errors import InputError
from ..files.atomic import atomic_write, commit_folder, staging_folder
from ..files.userfile import refuse_to_replace
from ..robot.columns import require_winch
from ..robot.robot import PAIR_NAMES, Robot

#: The containers :func:`write_ros2` writes: one MCAP file, or a rosbag2
#: folder with an SQLite3 database.
CONTAINERS = ("mcap", "bag")
#: The sides of the winch a trajectory may command.
SIDES = ("drum", "motor")
#: The topic of ros2_control's JointTrajectoryController named
#: ``winch_trajectory_controller`` (docs/controllers.md).
DEFAULT_TOPIC = "/winch_trajectory_controller/joint_trajectory"
#: The message type written.
MSGTYPE = "trajectory_msgs/msg/JointTrajectory"
#: The rosbag2 metadata version of the bags (rosbags writes 8 or 9; 9, of
#: Jazzy, changed how the QoS profiles are written).
BAG_VERSION: Literal[8] = 8
#: Longest topic or frame id, characters.
MAX_NAME = 255
#: A fully qualified ROS 2 topic name: ``/`` then tokens of letters, digits
#: and underscores, none starting with a digit, separated by single ``/``.
TOPIC_PATTERN = re.compile(r"(/[A-Za-z_][A-Za-z0-9_]*)+")

#: The CSV columns of each side: (positions, velocities, accelerations).
_SIDE_COLUMNS = {"drum": ("theta", "omega", "motor_acceleration"),
                 "motor": ("motor_angle", "motor_speed", "motor_acceleration")}


def write_ros2(robot, columns, path, *, container: str = "mcap", side: str = "drum",
               topic: str = DEFAULT_TOPIC, frame_id: str = "",
               replace: bool = False) -> dict:
    """Write the winch columns as one JointTrajectory, to MCAP or a rosbag2 bag.

    Parameters
    ----------
    robot : Robot
        With a winch: its ``joint_names`` name the joints, its
        ``gear_ratio`` turns the motor acceleration into the drum's.
    columns : mapping of str -> array_like, shape (N,)
        The CSV's columns (:func:`planner.export.export.read_csv`), finite,
        N >= 1: ``t`` (s, from >= 0, rising by >= 1 ns a row) and per pair
        ij = 12, 34, 56 ``theta_ij`` (rad), ``omega_ij`` (rad/s) for the
        drum, ``motor_angle_ij`` (rad), ``motor_speed_ij`` (rad/s) for the
        motor side; ``motor_acceleration_ij`` (rad/s^2) if there.
    path : str or os.PathLike
        The MCAP file, or the bag's folder (holding ``<name>.db3`` and
        ``metadata.yaml``), in an existing folder.
    container : {"mcap", "bag"}
        One MCAP file (ROS 2 profile, CDR), or a rosbag2 bag (format
        :data:`BAG_VERSION`, SQLite3 storage).
    side : {"drum", "motor"}
        Drum angles (rad, rad/s, rad/s^2; zero at the home pose) or motor
        angles (gear_ratio times the drum's).
    topic : str
        A fully qualified topic (:data:`TOPIC_PATTERN`, <= :data:`MAX_NAME`
        characters).
    frame_id : str
        ``header.frame_id``: printable, no whitespace, <= :data:`MAX_NAME`
        characters, may be empty.
    replace : bool
        Replace an existing ``path`` (a regular file for MCAP, a folder for
        a bag); else an existing ``path`` is refused.

    Returns
    -------
    dict
        For ``--json``: ``path``, ``container``, ``side``, ``topic``,
        ``frame_id``, ``msgtype``, ``joint_names``, ``points`` (N),
        ``duration`` (s), ``accelerations`` (whether the points have them),
        ``stamp`` (0, ns), ``units``.

    Raises
    ------
    InputError
        Naming the bad argument (``robot.winch``, ``container``, ``side``,
        ``topic``, ``frame_id``, ``replace``, ``columns.<name>``,
        ``path``: existing without ``replace``, or in a missing folder);
        nothing is written.
    ModuleNotFoundError
        Without ``rosbags`` (``pip install 'cspr-planner[ros2]'``).
    OSError
        Writing failed (ENOSPC...): nothing is left, an old ``path`` stays.
    """
    settings = _arguments(robot, path, container, side, topic, frame_id, replace)
    winch = require_winch(robot)
    data = _points(columns, side, winch.gear_ratio)
    _write(settings, _message(settings, winch.joint_names, data))
    return _summary(settings, side, winch.joint_names, data)


def _summary(settings: dict, side: str, joint_names, data: dict) -> dict:
    """:func:`write_ros2`'s summary of what it wrote."""
    where = "the drum" if side == "drum" else "the motor"
    return {"path": str(settings["path"]), "container": settings["container"], "side": side,
            "topic": settings["topic"], "frame_id": settings["frame_id"], "msgtype": MSGTYPE,
            "joint_names": list(joint_names), "points": len(data["ns"]),
            "duration": int(data["ns"][-1]) * 1e-9,
            "accelerations": data["acc"] is not None, "stamp": 0,
            "units": {"positions": f"rad ({where})", "velocities": f"rad/s ({where})",
                      "accelerations": f"rad/s^2 ({where})", "time_from_start": "s"}}


def _arguments(robot, path, container, side, topic, frame_id, replace) -> dict:
    """The checked arguments (InputError naming the first bad one)."""
    if not isinstance(robot, Robot):
        raise InputError(("robot",), f"must be a planner.Robot, not {type(robot).__name__}")
    for name, value, allowed in (("container", container, CONTAINERS), ("side", side, SIDES)):
        if not isinstance(value, str) or value not in allowed:
            raise InputError((name,), f"must be one of {', '.join(allowed)}", value)
    if not isinstance(topic, str) or len(topic) > MAX_NAME \
            or TOPIC_PATTERN.fullmatch(topic) is None:
        raise InputError(("topic",), f"must be a fully qualified ROS 2 topic name of at most "
                         f"{MAX_NAME} characters: '/' then names of letters, digits and '_' "
                         "(not starting with a digit) joined by '/'", topic)
    if not isinstance(frame_id, str) or len(frame_id) > MAX_NAME \
            or any(c.isspace() or not c.isprintable() for c in frame_id):
        raise InputError(("frame_id",), f"must be a string of at most {MAX_NAME} printable "
                         "characters without whitespace (may be empty)", frame_id)
    if not isinstance(replace, bool):
        raise InputError(("replace",), "must be True or False", replace)
    return {"path": _target(path, container, replace), "container": container,
            "topic": topic, "frame_id": frame_id, "replace": replace}


def _target(path, container: str, replace: bool) -> Path:
    """``path`` as a Path, if it can be written (InputError at ``path``)."""
    try:
        name = os.fspath(path)
    except TypeError:
        raise InputError(("path",), "must be a str or os.PathLike",
                         type(path).__name__) from None
    if not isinstance(name, str) or name == "" or "\0" in name:
        raise InputError(("path",), "must be a non-empty file name without NUL bytes", name)
    target = Path(name)
    if target.name in ("", ".", ".."):
        raise InputError(("path",), "must name a file or folder, not '.' or '..'", name)
    parent = target.parent
    if not parent.is_dir():
        raise InputError(("path",), f"lies in {str(parent)!r}, which is not a folder", name)
    if os.path.lexists(target):
        if not replace:
            raise InputError(("path",), "exists already: give replace=True to replace it",
                             name)
        if os.path.islink(target) or (container == "bag") != target.is_dir():
            want = "a folder (a bag)" if container == "bag" else "a regular file"
            raise InputError(("path",), f"exists and is not {want}: not replaced", name)
        if container == "mcap":
            try:
                refuse_to_replace(target)
            except OSError as exc:
                raise InputError(("path",), exc.strerror or str(exc), name) from None
    return target


def _column(columns, name: str, n=None):
    """Column ``name`` as a float array (N,), or None when absent."""
    if name not in columns:
        return None
    try:
        value = np.asarray(columns[name], dtype=float)
    except (TypeError, ValueError):
        raise InputError(("columns", name), "must be an array of real numbers") from None
    if value.ndim != 1 or value.size == 0 or (n is not None and value.size != n):
        raise InputError(("columns", name), f"must be a 1-D array of {n or 'N >= 1'} values, "
                         f"got shape {value.shape}")
    bad = np.flatnonzero(~np.isfinite(value))
    if bad.size:
        raise InputError(("columns", name), f"must be finite, but row {int(bad[0])} is "
                         f"{value[bad[0]]!r}")
    return value


def _points(columns, side: str, gear_ratio: float) -> dict:
    """``ns`` (N,) int time_from_start, ``pos``, ``vel`` (N, 3) and ``acc``
    (N, 3) or None, in the side's units."""
    if not isinstance(columns, Mapping):
        raise InputError(("columns",), "must be a mapping of column names to arrays",
                         type(columns).__name__)
    t = _column(columns, "t")
    if t is None:
        raise InputError(("columns", "t"), "is missing")
    ns = np.array([round(x * 1e9) for x in t.tolist()], dtype=np.int64)
    if ns[0] < 0 or np.any(np.diff(ns) <= 0):
        k = 0 if ns[0] < 0 else int(np.flatnonzero(np.diff(ns) <= 0)[0]) + 1
        raise InputError(("columns", "t"), f"must start at >= 0 s and increase by at least "
                         f"1 ns row by row, but row {k} is t = {t[k]!r} s")
    blocks = []
    for prefix in _SIDE_COLUMNS[side]:
        cols = [_column(columns, f"{prefix}_{pair}", len(t)) for pair in PAIR_NAMES]
        missing = [f"{prefix}_{pair}" for pair, c in zip(PAIR_NAMES, cols) if c is None]
        if missing and prefix != "motor_acceleration":
            raise InputError(("columns",), f"lacks {', '.join(missing)} (side={side!r})")
        blocks.append(None if missing else np.column_stack(cols))
    acc = blocks[2]
    if acc is not None and side == "drum":
        acc = acc / gear_ratio
    return {"ns": ns, "pos": blocks[0], "vel": blocks[1], "acc": acc}


def _message(settings: dict, joint_names, data: dict):
    """The JointTrajectory message (a rosbags dataclass) and its typestore."""
    store = _typestore()
    types = store.types
    duration, point = types["builtin_interfaces/msg/Duration"], \
        types["trajectory_msgs/msg/JointTrajectoryPoint"]
    empty = np.zeros(0)
    acc = data["acc"]
    points = [point(positions=data["pos"][k].copy(), velocities=data["vel"][k].copy(),
                    accelerations=empty if acc is None else acc[k].copy(), effort=empty,
                    time_from_start=duration(sec=int(s), nanosec=int(n)))
              for k, (s, n) in enumerate(zip(*np.divmod(data["ns"], 1_000_000_000)))]
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=0),
        frame_id=settings["frame_id"])
    return store, types[MSGTYPE](header=header, joint_names=list(joint_names), points=points)


def _typestore():
    """The typestore of ROS 2 Humble's messages (JointTrajectory is the same
    in every ROS 2 distribution since)."""
    try:
        from rosbags.typesys import Stores, get_typestore
    except ModuleNotFoundError as exc:
        raise ModuleNotFoundError(
            f"writing ROS 2 trajectories needs the package rosbags ({exc}): "
            "pip install 'cspr-planner[ros2]'", name=exc.name) from None
    return get_typestore(Stores.ROS2_HUMBLE)


def _write(settings: dict, built) -> None:
    """Serialise the message and write it to ``settings["path"]``, whole or
    not at all."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    store, message = built
    data = store.serialize_cdr(message, MSGTYPE)
    path = settings["path"]
    bag = settings["container"] == "bag"
    with staging_folder(path) as staging:
        inner = staging / (path.name if bag else path.stem or "trajectory")
        plugin = StoragePlugin.SQLITE3 if bag else StoragePlugin.MCAP
        with Writer(inner, version=BAG_VERSION, storage_plugin=plugin) as writer:
            connection = writer.add_connection(settings["topic"], MSGTYPE, typestore=store)
            writer.write(connection, 0, data)
        if bag:
            commit_folder(inner, path, staging, replace=settings["replace"])
            return
        mcap = inner / f"{inner.name}.mcap"

        def copy(fh):
            with open(mcap, "rb") as src:
                shutil.copyfileobj(src, fh)

        atomic_write([(path, copy)], binary=True)

