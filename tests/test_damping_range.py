"""The damping range: ``uncertainty.damping`` (default 0 to 4 x the nominal
ratio), checked by the schema, fed forward at its least ratio, played by the
gate at five ratios, drawn by ``certify`` and recorded in the sidecar; and
the drive's playback, ``winch.playback``."""

import copy
import math

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings, strategies as st

import planner
from planner.robot import elastic
from planner.cli import main
from planner.export.export import csv_columns
from planner.simulate.gate import DAMPING_POINTS, damping_cases, elastic_gate
from planner.motions.transitions import RuckigMove
from planner.optimize.smoothing import smooth
from planner.files.bounds import MAX_DAMPING_RATIO
from planner.robot.uncertainty import (DEFAULT_DAMPING_FACTOR, DEFAULT_DAMPING_FLOOR,
                                      Uncertainty, damping_range, default_damping_range)

SEC7 = "problems/p2p_single_sec7.yaml"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def with_block(tmp_path, block, old=None, new=None):
    text = open(SEC7).read()
    if old is not None:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / "p.yaml"
    path.write_text(text + block)
    return path


@pytest.mark.parametrize("value, rule", [
    ("[0.2, 0.1]", "lo <= hi"), ("[-0.01, 0.1]", "greater than or equal to 0"),
    ("[0.0, .nan]", "finite"), ("[0.0, .inf]", "finite"), ("[0.0, 1.5]", "less than or equal to 1"),
    ("[0.1]", "at least 2"), ("0.1", "list")])
def test_a_bad_range_exits_2_with_one_line_naming_the_key_and_writes_nothing(tmp_path, value,
                                                                             rule):
    path = with_block(tmp_path, f"\nuncertainty:\n  damping: {value}\n")
    csv = tmp_path / "p.csv"
    res = run("plan", path, "-o", csv)
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert res.exit_code == 2 and len(lines) == 1, res.output
    assert "uncertainty.damping" in lines[0] and "p.yaml:" in lines[0]
    assert rule in lines[0], lines[0]
    assert not csv.exists() and not (tmp_path / "p.csv.json").exists()


def test_an_unknown_playback_exits_2_with_the_valid_names(tmp_path):
    path = with_block(tmp_path, "", "    max_jerk: 2000000.0", "    max_jerk: 2000000.0\n"
                      "    playback: spline")
    res = run("validate", path)
    assert res.exit_code == 2
    assert "robot.winch.playback" in res.output and "'cubic'" in res.output \
        and "'linear'" in res.output


def test_without_the_key_the_range_is_zero_to_four_times_the_nominal_ratio_or_more(tmp_path):
    robot = planner.load_problem(SEC7).robot
    zeta = robot.elasticity.damping
    assert robot.uncertainty is None
    assert damping_range(robot) == (0.0, DEFAULT_DAMPING_FACTOR * zeta)
    # a block without the key: the same default
    robot = planner.load_problem(with_block(tmp_path, "\nuncertainty:\n  mass: 0.05\n")).robot
    assert damping_range(robot) == (0.0, DEFAULT_DAMPING_FACTOR * zeta)
    narrowed = with_block(tmp_path, "\nuncertainty:\n  damping: [0.04, 0.06]\n")
    robot = planner.load_problem(narrowed).robot
    assert damping_range(robot) == (0.04, 0.06)
    # capped at critical damping, never below the nominal ratio
    assert default_damping_range(0.4) == (0.0, MAX_DAMPING_RATIO)
    assert default_damping_range(3.0) == (0.0, 3.0)
    # and reaching at least DEFAULT_DAMPING_FLOOR: a low nominal ratio is a guess
    assert default_damping_range(0.0) == (0.0, DEFAULT_DAMPING_FLOOR)
    assert default_damping_range(0.02) == (0.0, DEFAULT_DAMPING_FLOOR)
    assert default_damping_range(0.1) == (0.0, pytest.approx(0.4))
    assert DEFAULT_DAMPING_FLOOR == DEFAULT_DAMPING_FACTOR * 0.05


def test_the_command_feeds_forward_the_least_ratio_of_the_range():
    robot = planner.load_problem(SEC7).robot
    assert elastic.feedforward_damping(robot) == 0.0
    narrowed = copy.copy(robot)
    narrowed.uncertainty = Uncertainty(damping=(0.03, 0.07))
    assert elastic.feedforward_damping(narrowed) == 0.03
    move = smooth(RuckigMove(robot.home, robot.home + np.array([0.2, 0.0, 0.0]), 0.5, 2.5, 25.0),
                  0.03)
    s = move.sample(1000.0)
    fed = elastic.command(narrowed, s.p, s.v, s.a, s.j, s.t)
    # the same robot with nominal ratio 0.03 and no range: the same command
    plain = copy.copy(robot)
    plain.elasticity = type(robot.elasticity)(**{**vars(robot.elasticity), "damping": 0.03})
    plain.uncertainty = Uncertainty(damping=(0.03, 0.03))
    same = elastic.command(plain, s.p, s.v, s.a, s.j, s.t)
    for key in fed:
        assert np.allclose(fed[key], same[key], rtol=0, atol=1e-12), key
    unfed = elastic.command(robot, s.p, s.v, s.a, s.j, s.t)          # fed for 0
    assert not np.allclose(fed["length"], unfed["length"], rtol=0, atol=1e-9)


def test_the_gate_plays_five_ratios_spread_over_the_range():
    robot = planner.load_problem(SEC7).robot
    zetas = [c.damping for c in damping_cases(robot)]
    nominal = robot.elasticity.damping
    assert sorted(zetas + [nominal]) == pytest.approx(np.linspace(0.0, 4 * nominal, DAMPING_POINTS))
    robot.uncertainty = Uncertainty(damping=(0.04, 0.04))
    assert [c.damping for c in damping_cases(robot)] == [0.04]
    robot.uncertainty = Uncertainty(damping=(0.05, 0.05))
    assert damping_cases(robot) == []                     # the nominal run is the range


def test_the_sidecar_records_the_range_the_gate_proved():
    robot = planner.load_problem(SEC7).robot
    robot.uncertainty = Uncertainty(damping=(0.03, 0.08))
    move = smooth(RuckigMove(robot.home, robot.home + np.array([0.15, 0.0, 0.0]), 0.4, 2.0, 20.0),
                  0.05)
    gate = elastic_gate(robot, csv_columns(robot, move.sample(1000.0)))
    s = gate.summary
    assert gate.ok, gate.message
    assert s.damping_range == (0.03, 0.08) and s.damping_feedforward == 0.03
    assert s.playback == "cubic"
    # the nominal 0.05 lies off the five points: all five are played
    assert sorted(c.damping for c in s.scenarios) == pytest.approx(
        [0.03, 0.0425, 0.055, 0.0675, 0.08])
    assert s.feedforward_min_tension.value_N >= s.tension_threshold_N
    assert "damping ratio 0.03 to 0.08" in gate.message


@settings(max_examples=50, deadline=None)
@given(lo=st.floats(0, 1), width=st.floats(0, 1), run=st.integers(0, 10**6),
       seed=st.integers(0, 2**31))
def test_certify_draws_the_damping_from_the_range(lo, width, run, seed):
    hi = min(1.0, lo + width)
    robot = planner.load_problem(SEC7).robot
    u = Uncertainty(damping=(lo, hi))
    d = u.draw(robot, run, seed)
    assert lo <= d["damping"] <= hi and d == u.draw(robot, run, seed)
    assert Uncertainty(**{k: v for k, v in u.to_dict().items()}) == u
    assert "damping ratio in" in u.describe()
    # the default range when the set has none
    d = Uncertainty(mass=0.1).draw(robot, run, seed)
    assert 0.0 <= d["damping"] <= 4 * robot.elasticity.damping
    assert "(default)" in Uncertainty(mass=0.1).describe(robot)


def test_bad_ranges_are_refused_by_the_library_too():
    for bad in ((0.2, 0.1), (-0.1, 0.1), (0.0, math.nan), (0.0, 2.0), (0.1,), "ab"):
        with pytest.raises(ValueError, match="uncertainty.damping"):
            Uncertainty(damping=bad)
