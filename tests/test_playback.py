"""The drive's playback (``robot.winch.playback``): the simulator plays the
rows as a cubic through (theta, omega) or as straight lines between the
thetas, window by window the same as in one pass."""

import copy
import dataclasses
import subprocess
import sys

import numpy as np
import pytest
import yaml

from conftest import PROBLEMS, plan_all

import planner
from planner.export.export import csv_columns, read_csv
from planner.motions.transitions import RuckigMove
from planner.simulate import Case, simulate, simulate_cases
from planner.simulate.gate import elastic_gate
from planner.simulate.kernel import RENORM_ROWS
from planner.simulate.rows import command, hermite, linear
from planner.robot.elastic import linear_playback_ripple, stiffness, winch_lead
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


@pytest.mark.parametrize("damping", [0.05, 0.2])
def test_the_linear_ripple_bounds_what_linear_playback_loses(quick_solved, damping):
    """The damper meets the speed steps of straight lines: each tension moves
    by up to beta (EA / L) h |l''| / 2 + (EA / L) h^2 |l''| / 8
    (``linear_playback_ripple``), and at the largest loss it moves by most
    of that."""
    robot = planner.load_problem(SEC7).robot
    cols = csv_columns(robot, quick_solved.trajectory.sample(1000.0))
    rho = np.column_stack([cols[f"rho_{k}"] for k in ("12", "34", "56")])
    ripple = linear_playback_ripple(robot, cols["t"], rho, damping=damping)
    cubic, lin = (simulate_cases(robot, cols, [Case.of(robot, damping=damping)],
                                 playback=pb)[0] for pb in ("cubic", "linear"))
    n = min(len(cubic.t), len(lin.t))
    assert np.allclose(cubic.t[:n], lin.t[:n])
    loss = cubic.tensions[:n] - lin.tensions[:n]
    bound = np.column_stack([np.interp(lin.t[:n], cols["t"], ripple[:, i]) for i in range(6)])
    assert np.all(loss <= bound + 0.03)
    k = np.unravel_index(int(np.argmax(loss)), loss.shape)
    assert loss[k] >= 0.75 * bound[k] and loss[k] > 1.0


def test_a_linear_drive_gets_rows_four_times_as_dense(tmp_path):
    """Without output.rate, a linear playback's rows come at 4 kHz (lowered
    1 kHz at a time while the work budget refuses it), a cubic one's at 1 kHz;
    a rate the file gives stands."""
    def rate(edit_robot, edit_output="", name="p2p_single_sec7"):
        text = open(f"problems/{name}.yaml").read()
        text = text.replace("  winch:                       # the same for the three winches\n",
                            "  winch:\n" + edit_robot)
        text = text.replace("  # rate: 1000 ", edit_output + "  # rate: 1000 ")
        path = tmp_path / f"{name}.yaml"
        path.write_text(text)
        return planner.load_problem(path).output.rate

    linear = "    playback: linear\n"
    assert rate("") == rate("    playback: cubic\n") == 1000.0
    assert rate(linear) == 4000.0
    assert rate(linear, "  rate: 1000\n") == 1000.0
    assert rate(linear, "", "figure_eight_sec7") == 3000.0     # 44 s of motion
    assert rate(linear, "  rate: 4000\n", "circle_sec7") == 4000.0


def test_a_linear_refusal_says_what_the_rows_steps_cost(quick_solved):
    """At 1 kHz the straight lines' speed steps sink p2p_single at zeta 0.2:
    the gate's verdict names the ripple and the rate that quarters it."""
    robot = planner.load_problem(SEC7).robot
    gate = elastic_gate(robot, csv_columns(robot, quick_solved.trajectory.sample(1000.0)),
                        playback="linear")
    assert not gate.ok
    assert "the drive plays the rows linearly at 1000 Hz" in gate.message, gate.message
    assert "rows at 4000 Hz (output.rate) move it a quarter as much" in gate.message
    assert "\n" not in gate.message


@pytest.mark.slow
def test_every_example_and_template_holds_on_a_linear_drive(tmp_path):
    """Each problems/ file and ``planner init`` template, its robot's
    playback set to linear and nothing else, planned as a user plans it
    (whose gate plays the five ratios of the default range), read back from
    its CSV and played linearly at both ends of the range: every tension >=
    tau_min / 2, tracking within 2 mm.  (Played cubic: tests/test_cli.py.)"""
    playback = "linear"
    files = []
    for problem in PROBLEMS:
        files.append((problem.stem, yaml.safe_load(problem.read_text())))
    for layout in ("sec7", "general"):
        for motion in ("periodic", "point-to-point", "path"):
            text = subprocess.run([sys.executable, "-m", "planner", "init", "--layout", layout,
                                   "--motion", motion], capture_output=True, text=True,
                                  check=True).stdout
            files.append((f"init_{layout}_{motion}", yaml.safe_load(text)))
    # the longest plans first: the two workers of plan_all then finish together
    files.sort(key=lambda f: ("point-to-point" not in f[0] and "p2p" not in f[0],
                              "general" not in f[0]))
    paths = []
    for name, data in files:
        data["robot"]["winch"]["playback"] = playback
        paths.append(tmp_path / f"{name}.yaml")
        paths[-1].write_text(yaml.safe_dump(data))
    planned = plan_all(paths, tmp_path)
    for path in paths:
        assert planned[path].returncode == 0, (path.name, planned[path].stderr)
        robot = planner.load_problem(path).robot
        cols = read_csv(tmp_path / (path.stem + ".csv"))
        lag = winch_lead(robot) or None
        runs = simulate_cases(robot, cols, [Case.of(robot, damping=z, lag=lag)
                                            for z in (0.0, 0.2)])
        tau_min = robot.limits.tension[0]
        for run in runs:
            assert run.settings["playback"] == playback
            assert run.ok and not run.slack, (path.name, run.case.describe(), run.message)
            assert run.min_tension.min() >= 0.5 * tau_min
            assert run.max_error <= 2e-3, (path.name, run.case.describe())
