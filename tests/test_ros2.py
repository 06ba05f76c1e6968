"""planner.export.ros2: the CSV's winch columns as one JointTrajectory, read
back with rosbags (and mcap-ros2-support for MCAP), point by point within
1e-9 of the CSV; bad arguments named; nothing written on an error."""

import os
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from rosbags.highlevel import AnyReader  # noqa: E402
from rosbags.rosbag2 import Reader, Writer  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from planner import InputError  # noqa: E402
from planner.export.export import read_csv  # noqa: E402
from planner.export.ros2 import DEFAULT_TOPIC, MSGTYPE, write_ros2  # noqa: E402
from planner.files.atomic import GUARD  # noqa: E402
from planner.problem.problem import load_problem  # noqa: E402

PAIRS = ("12", "34", "56")
PROBLEM = Path("problems/p2p_single_sec7.yaml")
STORE = get_typestore(Stores.ROS2_HUMBLE)


@pytest.fixture(scope="module")
def planned(quick_files):
    """(robot, the CSV's columns) of p2p_single_sec7 (planned once for the
    run: conftest)."""
    return load_problem(PROBLEM).robot, read_csv(quick_files)


def messages_of(path):
    """[(topic, msgtype, bag time ns, message)] of a bag or MCAP file, by rosbags."""
    with AnyReader([Path(path)], default_typestore=STORE) as reader:
        return [(c.topic, c.msgtype, t, reader.deserialize(raw, c.msgtype))
                for c, t, raw in reader.messages()]


def point_arrays(msg):
    """positions, velocities, accelerations (N, 3) and time_from_start (N,) s."""
    pts = msg.points
    def field(name):
        return np.array([np.asarray(getattr(p, name), dtype=float) for p in pts])
    tfs = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in pts])
    return field("positions"), field("velocities"), field("accelerations"), tfs


def csv_block(cols, prefix, scale=1.0):
    return np.column_stack([cols[f"{prefix}_{k}"] for k in PAIRS]) * scale


def assert_matches_drum(msg, robot, cols):
    pos, vel, acc, tfs = point_arrays(msg)
    g = robot.winch.gear_ratio
    assert len(msg.points) == len(cols["t"])
    np.testing.assert_allclose(pos, csv_block(cols, "theta"), rtol=0, atol=1e-9)
    np.testing.assert_allclose(vel, csv_block(cols, "omega"), rtol=0, atol=1e-9)
    np.testing.assert_allclose(acc, csv_block(cols, "motor_acceleration") / g, rtol=0, atol=1e-9)
    np.testing.assert_allclose(tfs, cols["t"], rtol=0, atol=1e-9)


def test_mcap_reads_back_with_rosbags_and_mcap_ros2(planned, tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    robot, cols = planned
    path = tmp_path / "p2p.mcap"
    summary = write_ros2(robot, cols, path)
    assert summary["points"] == len(cols["t"]) > 2000 and summary["container"] == "mcap"
    assert summary["side"] == "drum" and summary["accelerations"] is True
    assert summary["joint_names"] == ["winch_12", "winch_34", "winch_56"]
    (topic, msgtype, stamp, msg), = messages_of(path)
    assert (topic, msgtype, stamp) == (DEFAULT_TOPIC, MSGTYPE, 0)
    assert list(msg.joint_names) == ["winch_12", "winch_34", "winch_56"]
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id) == (0, 0, "")
    assert_matches_drum(msg, robot, cols)
    # The same file through mcap and mcap-ros2-support, which decode with the
    # file's own schema (mcap_ros2.reader.read_ros2_messages is deprecated in
    # 0.6 for this, the reader with the ROS 2 decoder factory).
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        (schema, channel, record, decoded), = list(reader.iter_decoded_messages())
    assert channel.topic == DEFAULT_TOPIC and schema.name == MSGTYPE
    assert channel.message_encoding == "cdr" and record.log_time == 0
    assert list(decoded.joint_names) == list(msg.joint_names)
    assert_matches_drum(decoded, robot, cols)
    # Nothing else is left beside it.
    assert sorted(os.listdir(tmp_path)) == ["p2p.mcap"]


def test_bag_of_the_motor_side_is_gear_ratio_times_the_drum(planned, tmp_path):
    robot, cols = planned
    path = tmp_path / "bag"
    summary = write_ros2(robot, cols, path, container="bag", side="motor")
    assert summary["container"] == "bag" and summary["side"] == "motor"
    assert sorted(os.listdir(path)) == ["bag.db3", "metadata.yaml"]
    assert sorted(os.listdir(tmp_path)) == ["bag"]
    (topic, msgtype, stamp, msg), = messages_of(path)
    assert (topic, msgtype, stamp) == (DEFAULT_TOPIC, MSGTYPE, 0)
    pos, vel, acc, tfs = point_arrays(msg)
    np.testing.assert_allclose(pos, csv_block(cols, "motor_angle"), rtol=0, atol=1e-9)
    np.testing.assert_allclose(vel, csv_block(cols, "motor_speed"), rtol=0, atol=1e-9)
    np.testing.assert_allclose(acc, csv_block(cols, "motor_acceleration"), rtol=0, atol=1e-9)
    np.testing.assert_allclose(tfs, cols["t"], rtol=0, atol=1e-9)
    # docs/csv-format.md: the motor columns are the gear ratio times the drum's
    # (to the CSV's 12 significant digits).
    g = robot.winch.gear_ratio
    assert g == 10.0
    np.testing.assert_allclose(pos, csv_block(cols, "theta", g), rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(vel, csv_block(cols, "omega", g), rtol=1e-10, atol=1e-9)
    # The bag's database alone, with the plain Reader.
    with Reader(path / "bag.db3") as reader:
        (conn, _, raw), = list(reader.messages())
        again = STORE.deserialize_cdr(raw, conn.msgtype)
    np.testing.assert_array_equal(point_arrays(again)[0], pos)


def test_names_topic_and_frame_come_through(planned, tmp_path):
    robot, cols = planned
    named = load_problem(edited(tmp_path, "    joint_names: [left, right, back]\n")).robot
    path = tmp_path / "named"
    write_ros2(named, cols, path, container="bag", topic="/cspr/trajectory", frame_id="frame")
    (topic, _, _, msg), = messages_of(path)
    assert topic == "/cspr/trajectory" and msg.header.frame_id == "frame"
    assert list(msg.joint_names) == ["left", "right", "back"]


def test_without_accelerations_the_points_have_none(planned, tmp_path):
    robot, cols = planned
    bare = {k: v for k, v in cols.items() if not k.startswith("motor_")}
    summary = write_ros2(robot, bare, tmp_path / "a.mcap")
    assert summary["accelerations"] is False
    (_, _, _, msg), = messages_of(tmp_path / "a.mcap")
    assert all(len(p.accelerations) == 0 and len(p.effort) == 0 for p in msg.points)
    with pytest.raises(InputError, match=r"^columns: lacks motor_angle_12"):
        write_ros2(robot, bare, tmp_path / "b.mcap", side="motor")
    assert not (tmp_path / "b.mcap").exists()


def edited(tmp_path, line):
    text = PROBLEM.read_text()
    old = "    gear_ratio: 10.0           # motor turns per drum turn\n"
    assert old in text
    path = tmp_path / "edited.yaml"
    path.write_text(text.replace(old, old + line))
    return path


@pytest.mark.parametrize("line, key", [
    ("    joint_names: [a, b]\n", "robot.winch.joint_names"),
    ("    joint_names: [a, b, c, d]\n", "robot.winch.joint_names"),
    ("    joint_names: [a, b, a]\n", "robot.winch.joint_names"),
    ("    joint_names: [a, '', c]\n", "robot.winch.joint_names[1]"),
])
def test_bad_joint_names_in_a_problem_file_name_the_key(tmp_path, line, key):
    with pytest.raises(InputError) as info:
        load_problem(edited(tmp_path, line))
    assert info.value.file is not None and str(info.value.file).endswith("edited.yaml")
    assert str(info.value).split(": ", 1)[1].startswith(key + " ")


def small_columns(n=50):
    t = np.arange(n) / 1000.0
    cols = {"t": t}
    for k, pair in enumerate(PAIRS):
        cols[f"theta_{pair}"] = np.sin(t + k)
        cols[f"omega_{pair}"] = np.cos(t + k)
        cols[f"motor_acceleration_{pair}"] = -10 * np.sin(t + k)
    return cols


def with_column(name, value):
    cols = small_columns()
    if value is None:
        del cols[name]
    else:
        cols[name] = value
    return cols


@pytest.mark.parametrize("kwargs, key", [
    ({"container": "zip"}, "container"), ({"container": None}, "container"),
    ({"side": "gear"}, "side"), ({"topic": "no_slash"}, "topic"),
    ({"topic": "/a//b"}, "topic"), ({"topic": "/1a"}, "topic"), ({"topic": "/a/"}, "topic"),
    ({"topic": "/" + "a" * 255}, "topic"), ({"topic": 3}, "topic"),
    ({"frame_id": "a b"}, "frame_id"), ({"frame_id": "a\x1b"}, "frame_id"),
    ({"replace": "yes"}, "replace"),
    ({"columns": with_column("theta_34", None)}, "columns"),
    ({"columns": with_column("t", None)}, "columns.t"),
    ({"columns": with_column("t", np.zeros(50))}, "columns.t"),
    ({"columns": with_column("t", np.arange(50) / 1000.0 - 1.0)}, "columns.t"),
    ({"columns": with_column("omega_56", np.zeros(49))}, "columns.omega_56"),
    ({"columns": with_column("omega_56", np.full(50, np.nan))}, "columns.omega_56"),
    ({"columns": with_column("theta_12", ["x"] * 50)}, "columns.theta_12"),
    ({"columns": [1, 2]}, "columns"),
    ({"path": "missing/folder/a.mcap"}, "path"), ({"path": ""}, "path"),
    ({"path": 3}, "path"),
])
def test_bad_arguments_are_named_and_nothing_is_written(planned, tmp_path, monkeypatch,
                                                        kwargs, key):
    robot, _ = planned
    monkeypatch.chdir(tmp_path)
    args = {"columns": small_columns(), "path": "out.mcap", **kwargs}
    with pytest.raises(InputError) as info:
        write_ros2(robot, args.pop("columns"), args.pop("path"), **args)
    text = str(info.value)
    assert text.split(" ", 1)[0].rstrip(":") == key, text
    assert "\n" not in text
    assert os.listdir(tmp_path) == []


def test_a_robot_without_a_winch(planned, tmp_path):
    robot, _ = planned
    bare = type(robot).__new__(type(robot))
    bare.__dict__.update(robot.__dict__, winch=None)
    with pytest.raises(InputError, match=r"^robot\.winch"):
        write_ros2(bare, small_columns(), tmp_path / "a.mcap")
    with pytest.raises(InputError, match=r"^robot: must be a planner.Robot"):
        write_ros2("robot", small_columns(), tmp_path / "a.mcap")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("container", ["mcap", "bag"])
def test_an_existing_target_is_refused_unless_replaced(planned, tmp_path, container):
    robot, _ = planned
    path = tmp_path / ("old.mcap" if container == "mcap" else "old")
    write_ros2(robot, small_columns(10), path, container=container)
    before = messages_of(path)[0][3]
    with pytest.raises(InputError, match=r"^path = .*exists already"):
        write_ros2(robot, small_columns(20), path, container=container)
    assert len(messages_of(path)[0][3].points) == len(before.points) == 10
    write_ros2(robot, small_columns(20), path, container=container, replace=True)
    assert len(messages_of(path)[0][3].points) == 20
    assert sorted(os.listdir(tmp_path)) == [path.name]
    # A file is not replaced by a bag, nor a folder by an MCAP file.
    other = "bag" if container == "mcap" else "mcap"
    with pytest.raises(InputError, match=r"^path = .*exists and is not"):
        write_ros2(robot, small_columns(5), path, container=other, replace=True)
    assert len(messages_of(path)[0][3].points) == 20


def fail_on_write(monkeypatch, error=None):
    def broken(self, connection, timestamp, data):
        raise error or OSError(28, "No space left on device")
    monkeypatch.setattr(Writer, "write", broken)


@pytest.mark.parametrize("container", ["mcap", "bag"])
def test_a_failure_mid_write_leaves_nothing(planned, tmp_path, monkeypatch, container):
    robot, _ = planned
    fail_on_write(monkeypatch)
    with pytest.raises(OSError, match="No space"):
        write_ros2(robot, small_columns(), tmp_path / "new", container=container)
    assert os.listdir(tmp_path) == []
    assert not GUARD.temps


@pytest.mark.parametrize("container", ["mcap", "bag"])
def test_a_failure_while_replacing_keeps_the_old_output(planned, tmp_path, monkeypatch,
                                                        container):
    robot, _ = planned
    path = tmp_path / ("kept.mcap" if container == "mcap" else "kept")
    write_ros2(robot, small_columns(10), path, container=container)
    fail_on_write(monkeypatch, KeyboardInterrupt())
    with pytest.raises(KeyboardInterrupt):
        write_ros2(robot, small_columns(20), path, container=container, replace=True)
    assert os.listdir(tmp_path) == [path.name]
    assert len(messages_of(path)[0][3].points) == 10


def test_a_failed_rename_puts_the_old_bag_back(planned, tmp_path, monkeypatch):
    robot, _ = planned
    path = tmp_path / "kept"
    write_ros2(robot, small_columns(10), path, container="bag")
    real = os.rename

    def rename(src, dst):
        if Path(dst) == path and "replaced" not in str(src):
            raise OSError(5, "Input/output error")
        return real(src, dst)

    monkeypatch.setattr(os, "rename", rename)
    with pytest.raises(OSError, match="Input/output error"):
        write_ros2(robot, small_columns(20), path, container="bag", replace=True)
    monkeypatch.undo()
    assert os.listdir(tmp_path) == ["kept"]
    assert len(messages_of(path)[0][3].points) == 10


def test_a_signal_handler_removes_the_staging_folder(planned, tmp_path, monkeypatch):
    """What the command's handler does on SIGTERM (GUARD.discard) removes the
    half-written bag with its files, before the process exits."""
    robot, _ = planned
    seen = []

    def interrupted(self, connection, timestamp, data):
        seen.extend(os.listdir(tmp_path))
        assert GUARD.temps
        GUARD.discard()
        raise SystemExit(143)

    monkeypatch.setattr(Writer, "write", interrupted)
    with pytest.raises(SystemExit):
        write_ros2(robot, small_columns(), tmp_path / "bag", container="bag")
    assert len(seen) == 1 and seen[0].startswith(".bag.") and seen[0].endswith(".tmp")
    assert os.listdir(tmp_path) == [] and not GUARD.temps


@pytest.fixture(scope="module")
def planned_csv(quick_csv):
    """The CSV of p2p_single_sec7 (planned once for the run: conftest)."""
    return quick_csv


@pytest.mark.parametrize("fmt, name", [("ros2-mcap", "p2p.mcap"), ("ros2-bag", "p2p_bag")])
def test_planner_export_writes_the_trajectory(planned_csv, tmp_path, fmt, name):
    import json
    from click.testing import CliRunner
    from planner.cli import main
    out = tmp_path / name
    res = CliRunner().invoke(main, ["export", str(PROBLEM), str(planned_csv), "--format", fmt,
                                    "-o", str(out), "--side", "motor", "--topic", "/t",
                                    "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.output)
    assert summary["format"] == fmt and summary["topic"] == "/t" and summary["side"] == "motor"
    ((topic, _, _, msg),) = messages_of(out)
    robot, cols = load_problem(PROBLEM).robot, read_csv(planned_csv)
    pos = point_arrays(msg)[0]
    assert topic == "/t" and len(msg.points) == len(cols["t"])
    np.testing.assert_allclose(pos, csv_block(cols, "theta", robot.winch.gear_ratio),
                               rtol=0, atol=1e-9)


@pytest.mark.parametrize("args", [("--format", "ros2-mcap", "--tolerance", "1e-4"),
                                  ("--format", "pvt", "--topic", "/t"),
                                  ("--format", "csv", "--frame-id", "base")])
def test_an_option_of_another_format_is_exit_2(planned_csv, tmp_path, args):
    from click.testing import CliRunner
    from planner.cli import main
    out = tmp_path / "x.out"
    res = CliRunner().invoke(main, ["export", str(PROBLEM), str(planned_csv), *args,
                                    "-o", str(out)])
    assert res.exit_code == 2 and "is not an option of --format" in res.output
    assert not out.exists()
