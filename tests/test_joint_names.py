"""robot.winch.joint_names: the default, the round trip, and one clear error
(key path, value) for each bad list, in code, in a problem file (exit 2, one
line, nothing written)."""

import copy
import dataclasses
from pathlib import Path

import pytest
from click.testing import CliRunner

from planner import InputError, Robot
from planner.cli import main
from planner.files import bounds, schema
from planner.robot.hardware import JOINT_NAMES, Winch

BASE = {"mass": 2.0, "layout": {"frame_side": 1.6, "platform_radius": 0.9},
        "limits": {"tension": [1.0, 150.0]}, "winch": {"drum_radius": 0.05}}


def robot_with(names):
    data = copy.deepcopy(BASE)
    data["winch"]["joint_names"] = names
    return Robot.from_dict(data)


def test_default_names_are_the_pairs():
    robot = Robot.from_dict(copy.deepcopy(BASE))
    assert robot.winch.joint_names == JOINT_NAMES == ("winch_12", "winch_34", "winch_56")
    assert schema.WinchSpec(drum_radius=0.05).joint_names == list(JOINT_NAMES)
    assert Winch(0.05).joint_names == JOINT_NAMES


def test_names_round_trip_through_to_dict():
    robot = robot_with(["left", "right", "back/winch-3"])
    data = robot.to_dict()
    assert data["winch"]["joint_names"] == ["left", "right", "back/winch-3"]
    again = Robot.from_dict(data)
    assert again.winch == robot.winch
    assert again.winch.joint_names == ("left", "right", "back/winch-3")


LONGEST = "j" * bounds.MAX_JOINT_NAME


@pytest.mark.parametrize("names, key, words", [
    (["a", "b"], "robot.winch.joint_names", "at least 3"),
    (["a", "b", "c", "d"], "robot.winch.joint_names", "at most 3"),
    ([], "robot.winch.joint_names", "at least 3"),
    (["a", "a", "b"], "robot.winch.joint_names", "given twice"),
    (["a", "", "b"], "robot.winch.joint_names[1]", "at least 1 character"),
    (["a", "b c", "d"], "robot.winch.joint_names[1]", "without spaces"),
    (["a", "b", "c\n"], "robot.winch.joint_names[2]", "without spaces"),
    (["a", "b", "c\x1b"], "robot.winch.joint_names[2]", "ESC"),
    (["a", "b", LONGEST + "j"], "robot.winch.joint_names[2]", "at most 100"),
    ("abc", "robot.winch.joint_names", "valid list"),
    ([1, 2, 3], "robot.winch.joint_names[0]", "valid string"),
    (None, "robot.winch.joint_names", "valid list"),
])
def test_bad_names_name_the_key(names, key, words):
    with pytest.raises(InputError) as info:
        robot_with(names)
    text = str(info.value)
    assert text.startswith(key + " ") and words in text, text
    assert "\n" not in text


def test_the_longest_name_is_accepted():
    assert robot_with(["a", "b", LONGEST]).winch.joint_names[2] == LONGEST


@pytest.mark.parametrize("names, words", [
    (("a", "b"), "three names"), (("a", "a", "b"), "different"), (("a", "", "b"), "1 to"),
    (("a", "b c", "d"), "without spaces"), ("abc", "not str"), ((1, 2, 3), "a string"),
])
def test_a_winch_made_in_code_is_checked_too(names, words):
    with pytest.raises(InputError) as info:
        Winch(0.05, joint_names=names)
    assert info.value.key == ("robot", "winch", "joint_names") and words in str(info.value)
    with pytest.raises(InputError):
        dataclasses.replace(Winch(0.05), joint_names=names)


def test_a_problem_file_with_two_names_is_exit_2_one_line_nothing_written(tmp_path):
    text = Path("problems/p2p_single_sec7.yaml").read_text()
    old = "    gear_ratio: 10.0           # motor turns per drum turn\n"
    assert old in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace(old, old + "    joint_names: [w1, w2]\n"))
    out = tmp_path / "out.csv"
    res = CliRunner().invoke(main, ["plan", str(bad), "-o", str(out)])
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and "robot.winch.joint_names" in lines[0], res.output
    assert "bad.yaml" in lines[0]
    assert list(tmp_path.iterdir()) == [bad]
