"""The drive's playback (``robot.winch.playback``): the simulator plays the
rows as a cubic through (theta, omega) or as straight lines between the
thetas, window by window the same as in one pass."""

import copy
import dataclasses

import numpy as np
import pytest

import planner
from planner.export.export import csv_columns
from planner.motions.transitions import RuckigMove
from planner.simulate import Case, simulate, simulate_cases
from planner.simulate.kernel import RENORM_ROWS
from planner.simulate.rows import command, hermite, linear
from planner.robot.elastic import stiffness
from planner.optimize.smoothing import smooth
from planner.robot.winch import cable_rates

SEC7 = "problems/p2p_single_sec7.yaml"


@pytest.fixture(scope="module")
def move():
    robot = planner.load_problem(SEC7).robot
    traj = smooth(RuckigMove(robot.home, robot.home + np.array([0.25, 0.1, 0.0]), 0.6, 3.0,
                             40.0), 0.03)
    return robot, csv_columns(robot, traj.sample(1000.0))


def test_linear_interpolation_is_the_straight_lines_and_their_rates():
    rng = np.random.default_rng(0)
    y, h, n = rng.normal(size=(5, 3)), 0.01, 4
    val, der, jump = linear(h, y, n)
    t = np.arange(len(val)) * h / n
    for k in range(3):
        assert np.allclose(val[:, k], np.interp(t, np.arange(5) * h, y[:, k]))
    slope = np.diff(y, axis=0) / h
    assert np.allclose(der[1:n], slope[0]) and np.allclose(der[n + 1:2 * n], slope[1])
    assert np.allclose(der[n], 0.5 * (slope[0] + slope[1]))
    assert np.allclose(jump[n], slope[1] - slope[0]) and np.allclose(jump[1:n], 0.0)
    assert np.allclose(der[0], slope[0]) and np.allclose(der[-1], slope[-1])
    after = rng.normal(size=3)
    _, der, jump = linear(h, y, n, after)
    assert np.allclose(der[-1], 0.5 * (slope[-1] + (after - y[-1]) / h))
    with pytest.raises(ValueError, match="cubic, linear"):
        command(h, y, y, n, "spline")


def test_on_straight_rows_both_playbacks_are_the_same_command():
    y = np.outer(np.arange(6) * 0.01, [1.0, -2.0, 0.5]) + 0.3
    dy = np.tile([1.0, -2.0, 0.5], (6, 1))
    cubic = hermite(0.01, y, dy, 3)
    lin = linear(0.01, y, 3)
    assert np.allclose(cubic[0], lin[0]) and np.allclose(cubic[1], lin[1])
    assert np.allclose(lin[2], 0.0)


def test_the_robot_key_and_the_argument_play_the_same(move):
    robot, cols = move
    lin = copy.copy(robot)
    lin.winch = dataclasses.replace(robot.winch, playback="linear")
    a = simulate(lin, cols)
    b = simulate(robot, cols, playback="linear")
    c = simulate(robot, cols)
    assert a.settings["playback"] == b.settings["playback"] == "linear"
    assert c.settings["playback"] == "cubic"
    assert np.array_equal(a.tensions, b.tensions)
    assert not np.allclose(a.tensions, c.tensions, rtol=0, atol=1e-6)


@pytest.mark.parametrize("damping", [0.0, 0.2])
def test_linear_playback_is_the_same_window_by_window(move, damping):
    robot, cols = move
    cases = [Case.of(robot, damping=damping)]
    whole = simulate_cases(robot, cols, cases, playback="linear")[0]
    pieces = simulate_cases(robot, cols, cases, playback="linear", window_rows=RENORM_ROWS)[0]
    assert np.allclose(whole.tensions, pieces.tensions, rtol=0, atol=1e-9)
    assert whole.figures["min_tension"] == pytest.approx(pieces.figures["min_tension"], abs=1e-9)


def test_undamped_cables_lose_at_most_the_sag_of_the_straight_lines(quick_rigid):
    """Between rows a straight line sits off the planned curve by up to
    h^2 |l''| / 8: on undamped cables the smallest tension may drop by k
    times that (k = EA / L of the tauter cable of the pair), and does drop."""
    prob = planner.load_problem(SEC7)
    robot = prob.robot
    rows = quick_rigid.trajectory.sample(prob.output.rate)      # solve(prob, simulate=False)
    cols = csv_columns(robot, rows)
    rho, _, rho_dd, _ = cable_rates(robot, rows.p, rows.v, rows.a, rows.j)
    k = stiffness(robot).reshape(3, 2).max(axis=1)[None] / rho
    h = 1.0 / prob.output.rate
    sag = float(np.max(k * h * h / 8 * np.abs(rho_dd)))
    cubic, lin = (simulate_cases(robot, cols, [Case.of(robot, damping=0.0)], playback=pb)[0]
                  for pb in ("cubic", "linear"))
    loss = cubic.figures["min_tension"] - lin.figures["min_tension"]
    assert 0.05 < loss <= sag
