"""Gates that stop early: ``stop_below`` of the streamed simulation and of
the elastic gate, and the back-off's use of it (the ladder's failing gates
stop at the first run that falls far enough for the kernel to widen)."""

import copy

import numpy as np
import pytest

import planner
from planner.export.export import csv_columns
from planner.motions.transitions import RuckigMove
from planner.optimize.smoothing import smooth
from planner.simulate import Case, array_source, simulate_stream
from planner.simulate.gate import (TENSION_FRACTION, _CACHE, corners, damping_cases,
                                   elastic_gate)
from planner.simulate.stream import STOP_WINDOW_ROWS
from planner.solve import MAX_SMOOTHING, SMALL_DEFICIT, Backoff, _planner, playable

SEC7 = "problems/p2p_single_sec7.yaml"


@pytest.fixture(scope="module")
def ringing():
    """The robot and the CSV columns of p2p_single_sec7's min-time plan
    smoothed over the default kernel only: a gate the damping range fails
    within its first 0.2 s."""
    problem = planner.load_problem(SEC7)
    robot, rate = problem.robot, problem.output.rate
    result = _planner(problem, None)(robot, problem.motion, rate, False)
    smoothed = playable(robot, result, rate)
    assert smoothed.success, smoothed.message
    return robot, csv_columns(robot, smoothed.trajectory.sample(rate))


def test_a_run_asked_to_stop_ends_after_the_window_where_a_tension_fell_below(ringing):
    robot, rows = ringing
    threshold = TENSION_FRACTION * robot.limits.tension[0]
    stop = (1.0 - SMALL_DEFICIT) * threshold
    cases = [Case.of(robot)] + damping_cases(robot) + corners(robot)
    whole = simulate_stream(robot, array_source(rows), cases, tolerance=0.002,
                            slack_tension=threshold)
    cut = simulate_stream(robot, array_source(rows), cases, tolerance=0.002,
                          slack_tension=threshold, stop_below=stop)
    assert all("stopped_at" not in r.settings for r in whole)
    when = cut[0].settings["stopped_at"]
    n = len(cut[0].t)
    assert cut[0].t[-1] == when and n < len(whole[0].t) // 4
    # the first row any run had below the stop, and at most a window past it
    below = [np.flatnonzero(r.tensions.min(axis=1) < stop) for r in whole]
    first = min(int(b[0]) for b in below if len(b))
    assert first < n <= first + STOP_WINDOW_ROWS + 1
    for a, b in zip(whole, cut):             # the same rows, to the bit
        assert np.array_equal(a.tensions[:n], b.tensions) and np.array_equal(a.p[:n], b.p)
        assert b.settings["stopped_at"] == when
    assert min(r.figures["min_tension"] for r in cut) < stop


def test_the_ladder_takes_the_same_step_from_a_stopped_gate_as_from_a_whole_one(ringing):
    robot, rows = ringing
    _CACHE.clear()
    backoff = Backoff()
    cut = elastic_gate(robot, rows, stop_below=backoff.stop_below(robot))
    whole = elastic_gate(robot, rows)                 # a stopped run answers only its own
    assert not whole.ok and not cut.ok
    assert whole.stopped is None and cut.stopped == pytest.approx(STOP_WINDOW_ROWS / 1000.0)
    assert f"stopped at t = {cut.stopped:.4f} s" in cut.message
    after_whole, after_cut = copy.copy(backoff), copy.copy(backoff)
    assert after_whole.widen(robot, [], whole) and after_cut.widen(robot, [], cut)
    assert after_whole == after_cut and after_cut.smoothing > 1.0


def test_a_gate_that_holds_is_not_stopped_and_answers_the_whole_question():
    robot = planner.load_problem(SEC7).robot
    move = smooth(RuckigMove(robot.home, robot.home + np.array([0.15, 0.0, 0.0]), 0.4, 2.0, 20.0),
                  0.05)
    rows = csv_columns(robot, move.sample(1000.0))
    _CACHE.clear()
    held = elastic_gate(robot, rows, stop_below=0.3)
    assert held.ok and held.stopped is None, held.message
    assert elastic_gate(robot, rows) is held             # remembered as a whole run
    assert elastic_gate(robot, rows, stop_below=0.2) is held


def test_the_backoff_stops_gates_only_while_the_kernel_can_widen():
    robot = planner.load_problem(SEC7).robot
    threshold = TENSION_FRACTION * robot.limits.tension[0]
    assert Backoff().stop_below(robot) == pytest.approx((1.0 - SMALL_DEFICIT) * threshold)
    assert Backoff(smoothing=MAX_SMOOTHING).stop_below(robot) is None


def test_a_stop_at_or_above_the_threshold_is_refused(ringing):
    robot, rows = ringing
    with pytest.raises(ValueError, match="stop_below"):
        elastic_gate(robot, rows, stop_below=TENSION_FRACTION * robot.limits.tension[0])
