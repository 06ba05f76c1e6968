"""Point-to-point plans whose targets hold the smoothed motion: the rows of
``program.smoothed_targets`` for the ladder's kernel, the ``stop_points``
the stop correction then aims at, one program for every kernel, and the
ladder that tries a wider kernel on the last plan before re-planning."""

import importlib

import numpy as np
import pytest

import planner
from planner.backoff import MAX_SMOOTHING, SMOOTHING_GROWTH, Backoff, ringing_kernel
from planner.feasibility.trajectory import Piecewise, stop_positions
from planner.motions.point_to_point import PointToPointProblem
from planner.motions.point_to_point.program import REACH, pass_moments, window_reach
from planner.motions.transitions import RuckigMove
from planner.optimize.smoothing import smooth
from planner.optimize.transcription.cache import clear_programs
from planner.robot.elastic import lateral_frequency, smoothing_width
from planner.solve import PLANNERS, solve

solve_module = importlib.import_module("planner.solve")

SEC7 = "problems/p2p_single_sec7.yaml"
GENERAL = "problems/p2p_general.yaml"


def _plan(path, factor):
    """The min-time plan of a problem file whose targets hold the motion
    smoothed over ``factor`` times the default kernel, and that half-width."""
    prob = planner.load_problem(path)
    half = 0.5 * factor * smoothing_width(prob.robot)
    m = prob.motion
    out = PointToPointProblem(prob.robot, m.start, m.targets, m.end, rate=prob.output.rate,
                              stop_kernel=half).solve()
    assert out.success, out.message
    return prob, out, half


@pytest.mark.parametrize("path", [SEC7, GENERAL])
def test_the_smoothed_plan_passes_its_targets_at_rest_with_nothing_to_correct(path):
    """The plan's own nodes are off the targets by the kernel's shift; the
    plain convolution (no correction) passes each target within 1e-6 m at a
    speed under 1e-5 m/s, so the correction aimed at the targets
    (``stop_points``) is of that size, where the same kernel on a plan held
    at p = target has millimetres to put back."""
    prob, out, half = _plan(path, 3.0)
    traj = out.trajectory
    assert np.allclose(traj.stop_points, prob.motion.targets)
    own = traj.positions(np.asarray(traj.stop_times))
    assert np.abs(own - prob.motion.targets).max() > 1e-4          # held off the target
    smoothed = smooth(traj, 2 * half)
    assert np.abs(smoothed.correction.values).max() < 1e-6
    assert np.abs(smoothed.correction.slopes).max() < 1e-5
    there = smoothed.evaluate(smoothed.stop_times)
    assert np.abs(there.p - prob.motion.targets).max() < 1e-9
    assert np.abs(there.v).max() < 1e-9
    held = planner.load_problem(path)
    m = held.motion
    plain = PointToPointProblem(held.robot, m.start, m.targets, m.end,
                                rate=held.output.rate).solve()
    assert np.abs(smooth(plain.trajectory, 2 * half).correction.values).max() > 1e-3


def test_one_program_serves_every_kernel():
    """The kernel is a fixed variable of the program: a plan after a plan
    for another kernel (the program reused, its variable's bounds moved) is
    the plan of a program built for it."""
    clear_programs()
    _, fresh, _ = _plan(SEC7, 2.0)
    clear_programs()
    _plan(SEC7, 3.5)
    _, reused, _ = _plan(SEC7, 2.0)
    assert reused.trajectory.duration == pytest.approx(fresh.trajectory.duration, rel=1e-9)
    t = np.linspace(0.0, fresh.trajectory.duration, 301)
    assert np.allclose(reused.trajectory.positions(t), fresh.trajectory.positions(t), atol=1e-8)


def test_a_plan_for_a_kernel_restarts_from_a_plan_without_its_rows():
    """The ladder's first plan has no smoothed-target rows; the plan for a
    wider kernel restarts from it, its solution carried onto the program with
    the rows (JerkProgram.resample: another layout), and lands no slower
    than a plan from the swings (2.365 against 2.368 s), its smoothed motion
    on the target at rest."""
    prob = planner.load_problem(SEC7)
    m, rate = prob.motion, prob.output.rate
    half = 0.5 * 3.05 * smoothing_width(prob.robot)
    first = PointToPointProblem(prob.robot, m.start, m.targets, m.end, rate=rate).solve()
    restarted = PointToPointProblem(prob.robot, m.start, m.targets, m.end, rate=rate,
                                    restart=first.restart, stop_kernel=half)
    out = restarted.solve()
    assert out.success and restarted.attempts[0].guess == "restart"
    assert not restarted.attempts[0].program.same_layout(first.restart.program)
    clear_programs()
    _, cold, _ = _plan(SEC7, 3.05)
    assert cold.restart.program is not out.restart.program       # built anew, same layout
    assert cold.restart.program.same_layout(out.restart.program)
    assert out.trajectory.duration <= 1.001 * cold.trajectory.duration
    smoothed = smooth(out.trajectory, 2 * half)
    there = smoothed.evaluate(smoothed.stop_times)
    assert np.abs(there.p - m.targets).max() < 1e-9 and np.abs(there.v).max() < 1e-9
    assert np.abs(smoothed.correction.values).max() < 1e-6


def test_the_rows_read_a_quarter_of_each_leg_and_miss_nothing_beyond():
    """From rest the rows read n / REACH intervals on either side of a
    target, and each leg there lasts 4 h at least: the jerk's moments over
    the window from every interval equal those from the ones read."""
    _, out, half = _plan(GENERAL, 3.0)
    prob = out.details.motion
    n = prob.nodes_per_segment
    traj = out.trajectory
    assert window_reach(type("P", (), {"moving": False, "stop_kernel": half})(), n) == n // REACH
    assert window_reach(type("P", (), {"moving": True, "stop_kernel": half})(), n) is None
    durations = np.asarray(prob.durations_s)
    assert durations.min() * (n // REACH) / n >= half * (1 - 1e-9)
    starts = np.concatenate([[0.0], np.cumsum(durations)])
    jerks = traj.evaluate(starts[1] + (np.arange(n) + 0.5) * durations[1] / n).j
    offsets = np.arange(n) * durations[1] / n
    whole = pass_moments(list(jerks), list(offsets), half)
    read = pass_moments(list(jerks[:n // REACH]), list(offsets[:n // REACH]), half)
    assert np.allclose(whole[0], read[0], atol=1e-15) and np.allclose(whole[1], read[1],
                                                                       atol=1e-15)


def test_a_piecewise_motion_keeps_its_pieces_stop_points_and_its_joints_own():
    a, b, c = np.array([0.0, 0.0, -1.2]), np.array([0.3, 0.1, -1.2]), np.array([0.0, 0.2, -1.1])
    first, second = RuckigMove(a, b, 1.0, 5.0, 100.0), RuckigMove(b, c, 1.0, 5.0, 100.0)
    assert Piecewise([first, second]).stop_points is None
    first.stop_times, first.stop_points = np.array([0.2]), np.array([[9.0, 9.0, 9.0]])
    tour = Piecewise([first, second])
    assert np.allclose(tour.stop_times, [0.2, first.duration])
    assert np.allclose(tour.stop_points, [[9.0, 9.0, 9.0], b])
    assert np.allclose(stop_positions(second), np.zeros((0, 3)))


def test_the_ladder_jumps_to_the_slow_modes_kernel_and_plans_each_kernel_once(monkeypatch):
    """The single swing's first plan (no rows of the smoothed pass: the
    default kernel's stop correction puts back a millimetre or two) rings at
    the default kernel; the kernel then jumps to one period of the slowest
    sideways mode (ringing_kernel), which is tried on that plan before it is
    planned for: three plans in all (the first, the kernel's, the tension's),
    the last holding the final kernel's pass."""
    plans, widths = [], []
    plan = PLANNERS["point-to-point"]
    gated = solve_module._playable_and_gated

    def counted(*args, **kwargs):
        plans.append(kwargs.get("stop_kernel"))
        return plan(*args, **kwargs)

    def gates(robot, result, rate, simulate, width, stop_below=None):
        widths.append(width)
        return gated(robot, result, rate, simulate, width, stop_below)

    monkeypatch.setitem(PLANNERS, "point-to-point", counted)
    monkeypatch.setattr(solve_module, "_playable_and_gated", gates)
    prob = planner.load_problem(SEC7)
    out = solve(prob)
    assert out.success
    m, default = prob.motion, smoothing_width(prob.robot)
    jump = ringing_kernel(prob.robot, [m.start, *m.targets, m.start])
    factor = out.details.smoothing.backoff.smoothing_factor
    assert widths[0] == pytest.approx(default) and widths[1] == pytest.approx(jump * default)
    assert len(plans) <= 3 and plans[0] is None
    assert plans[-1] == pytest.approx(0.5 * default * factor)


def test_a_plan_whose_pass_rows_find_no_motion_is_made_again_without_them(monkeypatch):
    """Every plan asked to hold a wide kernel's pass fails here (as a
    20-target ring tour's re-plan did): the ladder plans again without the
    rows, and so on, the stop correction putting the pass back; the plan
    holds, its stops on the targets at rest."""
    plans = []
    plan = PLANNERS["point-to-point"]

    def no_pass(robot, spec, rate, progress, **kwargs):
        plans.append(kwargs.get("stop_kernel"))
        if kwargs.get("stop_kernel"):
            failed = plan(robot, spec, rate, progress, **kwargs)
            return planner.Result(False, None, None, "no motion was found (test)",
                                  failed.details)
        return plan(robot, spec, rate, progress, **kwargs)

    monkeypatch.setitem(PLANNERS, "point-to-point", no_pass)
    prob = planner.load_problem(SEC7)
    out = solve(prob)
    assert out.success, out.message
    assert out.details.smoothing.backoff.smoothing_factor > 1.0
    assert sum(1 for k in plans if k) == 1 and plans[-1] is None
    stops = np.asarray(out.trajectory.stop_times)
    there = out.trajectory.evaluate(stops)
    assert np.abs(there.p - np.asarray(prob.motion.targets)).max() < 1e-7
    assert np.abs(there.v).max() < 1e-7


def test_the_ringing_kernel_is_the_backoff_step_nearest_the_slow_modes_period():
    """One period of the slowest sideways mode over the stops (2 pi /
    lateral_frequency) over the default kernel, snapped to the nearest power
    of SMOOTHING_GROWTH: 2.97 for the single swing, whose target lies beyond
    the SEW, 3.05 on the grid; at home alone, the mode is faster."""
    prob = planner.load_problem(SEC7)
    robot, m = prob.robot, prob.motion
    stops = [m.start, *m.targets, m.start]
    assert m.stops() == stops                            # the spec's stops: out and back
    back = type(m)(type="point-to-point", start=m.start, targets=[[0.5, 0.1, -1.2]])
    assert back.stops() == [m.start, [0.5, 0.1, -1.2], m.start]      # no end: the start
    period = 2 * np.pi / min(lateral_frequency(robot, p) for p in stops) / smoothing_width(robot)
    out = ringing_kernel(robot, stops)
    steps = np.log(out) / np.log(SMOOTHING_GROWTH)
    assert steps == pytest.approx(round(steps), abs=1e-9)
    assert abs(np.log(out / period)) <= 0.5 * np.log(SMOOTHING_GROWTH) + 1e-12
    assert period == pytest.approx(2.97, abs=0.01) and out == pytest.approx(1.25 ** 5)
    assert ringing_kernel(robot, [m.start]) < out <= MAX_SMOOTHING


def test_the_ringing_kernel_skips_a_stop_where_the_modes_are_not_defined():
    """A stop on a frame exit point (a cable of zero length) has no modes:
    it is left out, without a warning; with no other stop there is no jump."""
    import warnings
    robot = planner.load_problem(SEC7).robot
    exit_point = robot.astar[0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert ringing_kernel(robot, [exit_point]) == 1.0
        assert ringing_kernel(robot, [exit_point, [0.7, 0.0, -1.2]]) == \
            ringing_kernel(robot, [[0.7, 0.0, -1.2]])


def test_rings_discounts_what_the_rigid_tensions_already_lack():
    """A gate 0.3 N short of its 0.5 N threshold rings, unless the smoothed
    motion's rigid tensions already lack 0.25 N of it: the rest (0.05 N) is
    within SMALL_DEFICIT, which the tension back-off mends."""
    summary = type("S", (), {"tension_threshold_N": 0.5, "scenarios": [],
                             "min_tension": type("M", (), {"value_N": 0.2})()})()
    gate = type("G", (), {"summary": summary, "ok": False})()
    assert Backoff().rings(gate)
    assert not Backoff().rings(gate, lost=0.25)
    assert Backoff().rings(gate, lost=0.15)
    assert not Backoff(smoothing=8.0).rings(gate)
