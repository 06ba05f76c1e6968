"""The optimal point-to-point planner: min-time swings beyond the static
workspace, its starts and refinement, the other objectives, and failures
that name their constraint."""

import copy
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from planner import Robot, export_csv, load_problem
from planner.motions.point_to_point import (COARSE_NODES_PER_SEGMENT, NODES_PER_SEGMENT,
                                            WARM_NEAR_OPTIMUM, PointToPointProblem,
                                            plan_point_to_point, swing_guess)
from planner.motions.point_to_point.settings import FAR_START_OPTIONS
from planner.motions.point_to_point.starts import coarse_start
from planner.optimize.transcription import node_times
from planner import InfeasibleError
from planner.solve import check, playable
from planner.robot.uncertainty import Uncertainty
from planner.robot.winch import cable_rates
from planner.robot.workspace import in_static_workspace

from conftest import START, TEMPLATES, assert_c2_and_rest, fine_check, p2p_spec as spec


@pytest.fixture(scope="module")
def single(sec7):
    """The min-time motion to one target outside the SEW and back."""
    problem = PointToPointProblem(sec7, START, [[0.7, 0.0, -1.2]])
    return problem, problem.solve()


# --------------------------------------------------------- point-to-point
def test_single_target_outside_the_sew_plans_and_verifies(sec7, single, tmp_path):
    problem, res = single
    target = np.array([0.7, 0.0, -1.2])
    assert not in_static_workspace(sec7, target)[0]
    assert res.success, res.message
    traj = res.trajectory
    assert check(sec7, traj, 1000.0).feasible
    assert fine_check(sec7, traj).feasible
    t_target = res.details.motion.durations_s[0]
    s = traj.evaluate([t_target])
    assert np.allclose(s.p[0], target, atol=1e-8)
    assert np.abs(s.v).max() < 1e-8                       # zero velocity at the target
    assert np.linalg.norm(s.a) > 1.0                      # ... but it cannot rest there
    assert_c2_and_rest(traj, [t_target])
    assert res.details.solve.ipopt_iterations > 0 and res.details.solve.solve_time_s > 0
    assert len(res.details.motion.durations_s) == 2
    out = tmp_path / "p2p.csv"
    # Its jerk jumps: the stretch-compensated command could not be played.
    with pytest.raises(InfeasibleError, match="winch_jerk"):
        export_csv(sec7, traj, out, rate=1000.0)
    # Smoothed, it plays on a robot whose damping is measured (over the
    # default range the kernel must be wider: planner.solve widens it).
    known = copy.copy(sec7)
    known.uncertainty = Uncertainty(damping=(sec7.elasticity.damping,) * 2)
    export_csv(known, playable(known, res, 1000.0).trajectory, out, rate=1000.0)
    assert out.exists()


def test_each_start_is_solved_on_a_coarse_grid_first(sec7, single):
    problem, res = single
    first, fine = res.details.solve.solves[:2]
    assert first.guess == "swing (coarse)" and first.status == "Solve_Succeeded"
    assert first.nodes_per_segment == COARSE_NODES_PER_SEGMENT
    assert fine.guess == "swing" and fine.nodes_per_segment == NODES_PER_SEGMENT
    assert res.details.motion.nodes_per_segment == NODES_PER_SEGMENT  # the result: the fine one
    # the fine program starts from the coarse motion, not from the guess
    problem = PointToPointProblem(sec7, START, [[0.7, 0.0, -1.2]])
    guess, legs = swing_guess(sec7, problem.plan_stops, 1, not problem.mirrored)
    tr = problem.transcription.with_options(constraints=problem.screen(guess))
    problem.attempts = []
    z0, options, multipliers = coarse_start(problem, tr, guess, legs, "swing")
    coarse = problem.attempts[-1]
    prog = problem.cached_program(tr, "min-time")
    assert options == WARM_NEAR_OPTIMUM and multipliers is not None
    assert np.allclose(z0, prog.guess_from(coarse.program.trajectory(coarse.solution),
                                           coarse.solution.durations))
    # a coarse solve that fails (one iteration allowed) gives no start: the
    # search solves its guess on the fine grid later (far_start), if at all
    problem.max_iter = 1
    assert coarse_start(problem, tr, guess, legs, "swing") is None
    assert not problem.attempts[-1].success
    # and a grid not much finer than the coarse one is solved from the guess directly
    small = tr.with_options(nodes_per_segment=COARSE_NODES_PER_SEGMENT + 4)
    count = len(problem.attempts)
    z0, options, multipliers = coarse_start(problem, small, guess, legs, "swing")
    assert options is None and multipliers is None and len(problem.attempts) == count


def far_calls(monkeypatch, fail):
    """The far starts min_time makes (their labels, in order) when the
    coarse solves of the starts in ``fail`` fail (their coarse attempt
    recorded as failed; the others' as they are)."""
    from planner.motions.point_to_point import search
    calls, real_coarse, real_far = [], search.coarse_start, search.far_start

    def coarse(problem, tr, guess, legs, label):
        if label not in fail:
            return real_coarse(problem, tr, guess, legs, label)
        calls.append(("coarse", label))
        return None

    def far(problem, tr, guess, legs, label):
        calls.append(("far", label))
        return real_far(problem, tr, guess, legs, label)

    monkeypatch.setattr(search, "coarse_start", coarse)
    monkeypatch.setattr(search, "far_start", far)
    return calls


def test_a_start_whose_coarse_solve_fails_waits_for_the_other_starts(sec7, monkeypatch):
    """The swing's coarse solve failing, the first back-swing gives the plan
    and the swing is never solved from its guess (the 8- and 16-target ring
    tours spent 3.5 and 6.3 s there, and failed)."""
    calls = far_calls(monkeypatch, {"swing"})
    res = PointToPointProblem(sec7, START, [[0.7, 0.0, -1.2]]).solve()
    assert res.success and res.details.motion.start == "1 back-swing(s)"
    assert calls == [("coarse", "swing")]
    assert "swing" not in [s.guess for s in res.details.solve.solves]


def test_far_starts_come_before_the_continuation_when_no_coarse_solve_converges(
        sec7, monkeypatch):
    from planner.motions.point_to_point.settings import HALF_SWINGS
    labels = ["swing" if k == 1 else f"{k - 1} back-swing(s)" for k in HALF_SWINGS]
    calls = far_calls(monkeypatch, set(labels))
    res = PointToPointProblem(sec7, START, [[0.7, 0.0, -1.2]]).solve()
    assert calls[:len(labels)] == [("coarse", label) for label in labels]
    assert calls[len(labels)] == ("far", "swing")       # in the order of the starts
    assert res.success and res.details.motion.start == calls[-1][1]
    first = next(s for s in res.details.solve.solves if s.guess == "swing")
    assert first.iterations <= FAR_START_OPTIONS["ipopt.max_iter"]


@pytest.mark.parametrize("factor, enters", [(1.5, True), (3.0, False)])
def test_screen_adds_a_group_the_guess_brings_within_half_its_limit(sec7, factor, enters):
    """winch_jerk and cable_length enter the first program only when the guess
    (numpy's rates and lengths at 2 kHz) comes near them."""
    import copy
    stops = np.array([START, [0.7, 0.0, -1.2], START])
    guess, _ = swing_guess(sec7, stops, 1)
    s = guess.sample(2000.0)
    c = sec7.winch.gear_ratio / sec7.winch.effective_radius
    peak = np.abs(c * cable_rates(sec7, s.p, s.v, s.a, s.j)[3]).max()     # rad/s^3
    rho = sec7.cable_lengths(s.p).max()
    robot = copy.copy(sec7)
    robot.winch = replace(sec7.winch, max_jerk=factor * peak)
    # rho_max - rho within max(0.5 m, 20 % of the range) when factor = 1.5
    robot.limits = replace(sec7.limits, cable_length=(0.01, rho + (0.3 if enters else 5.0)))
    groups = PointToPointProblem(robot, START, [[0.7, 0.0, -1.2]]).screen(guess)
    assert ("winch_jerk" in groups) == enters and ("cable_length" in groups) == enters
    assert set(groups) >= {"tension", "singularity_plane", "winch_speed", "winch_acceleration"}


def test_resample_carries_a_solution_and_its_multipliers_to_another_grid(sec7):
    problem = PointToPointProblem(sec7, START, [[0.45, 0.0, -1.2]], mirror=False)
    guess, legs = swing_guess(sec7, problem.stops, 1)
    tr = problem.transcription.with_options(constraints=problem.screen(guess))
    coarse = problem.program(tr.with_options(nodes_per_segment=10))
    problem.set_objective(coarse, "min-time")
    sol = coarse.solve(coarse.guess_from(guess, legs))
    assert sol.success
    # onto the same grid: the same point and the same multipliers
    z0, mult = coarse.resample(coarse, sol)
    assert np.allclose(z0, sol.z, rtol=0, atol=1e-6)
    assert np.allclose(mult.lam_g, sol.lam_g, rtol=0, atol=1e-12)
    split = coarse._split(sol.lam_x)
    n_x = split["X"].size
    assert np.array_equal(mult.lam_x[:n_x], np.zeros(n_x))         # fixed states: none
    assert np.allclose(mult.lam_x[n_x:], sol.lam_x[n_x:], rtol=0, atol=1e-12)
    # the same with the intervals' ratio measured rather than given
    t = node_times(sol.durations, coarse.n)
    measured = coarse.carried(coarse, sol, t, t)
    assert np.allclose(measured.lam_g, mult.lam_g, rtol=0, atol=1e-12)
    assert np.allclose(measured.lam_x, mult.lam_x, rtol=0, atol=1e-12)
    # onto a grid four times finer: the path multipliers are spread over 4 x the rows
    fine = problem.program(tr.with_options(nodes_per_segment=40))
    problem.set_objective(fine, "min-time")
    z0, mult = fine.resample(coarse, sol)
    rows = slice(fine._gblocks[1][0], fine._gblocks[1][0] + fine._gblocks[1][1])
    coarse_rows = slice(coarse._gblocks[1][0], coarse._gblocks[1][0] + coarse._gblocks[1][1])
    assert np.isclose(mult.lam_g[rows].sum(), sol.lam_g[coarse_rows].sum(), rtol=0.25)
    warm = fine.solve(z0, warm=mult, options=WARM_NEAR_OPTIMUM)
    cold = fine.solve(z0)
    assert warm.success and cold.success
    assert abs(np.sum(warm.durations) - np.sum(cold.durations)) < 1e-6  # the same optimum
    assert warm.iterations < cold.iterations
    # onto a grid whose tensions are checked half-way too: their multipliers
    # are spread over the extra rows, each row's total kept
    half = problem.program(tr.with_options(nodes_per_segment=40, fine_groups=("tension",)))
    problem.set_objective(half, "min-time")
    z_half, mult_half = half.resample(coarse, sol)
    assert np.array_equal(z_half, z0)
    off, size, _ = half._gblocks[1]
    lam = mult_half.lam_g[off:off + size].reshape(half.intervals, -1)
    theirs = sol.lam_g[coarse_rows].reshape(coarse.intervals, -1)
    for row in range(coarse.path.size):
        total = theirs[:, coarse.check_row == row].sum()
        assert np.isclose(lam[:, half.check_row == row].sum(), total, rtol=0.25, atol=1e-9)
    assert (half.check_row == 0).sum() == 2 and (coarse.check_row == 0).sum() == 1
    # another structure of path rows: the motion, but no multipliers
    other = problem.program(tr.with_options(nodes_per_segment=40,
                                            constraints=("tension", "winch_speed")))
    z_other, none = other.resample(coarse, sol)
    assert none is None and np.allclose(z_other, z0)
    with pytest.raises(ValueError, match="segments"):
        PointToPointProblem(sec7, START, [[0.3, 0, -1.2], [0.45, 0, -1.2]]).program(
            tr.with_options(nodes_per_segment=10)).resample(coarse, sol)


def test_target_beyond_one_swing_is_reached_with_a_back_swing(sec7):
    res = PointToPointProblem(sec7, START, [[1.0, 0.0, -1.2]]).solve()
    assert res.success, res.message
    assert fine_check(sec7, res.trajectory).feasible
    t1 = res.details.motion.durations_s[0]
    s = res.trajectory.evaluate(np.linspace(0, t1, 400))
    assert s.p[:, 0].min() < -0.1                         # it swings back first
    assert np.abs(res.trajectory.evaluate([t1]).v).max() < 1e-8


@pytest.mark.slow
def test_the_back_swing_is_needed(sec7):
    """With x >= 0 on the way out (no back-swing) no motion reaches 1 m
    (both legs in one program)."""
    problem = PointToPointProblem(sec7, START, [[1.0, 0.0, -1.2]], mirror=False)
    tr = problem.transcription.with_options(
        constraints=("tension", "singularity_plane", "cable_length", "winch_speed",
                     "winch_acceleration"))
    prog = problem.program(tr)
    problem.set_objective(prog, "min-time")
    prog.subject_to(prog.X[0, :prog.n + 1], -1e-3, np.inf, "no back-swing")
    for k in (1, 2):
        guess, legs = swing_guess(sec7, problem.stops, k)
        # IPOPT may wander long in an infeasible program: cut it (as the planner does)
        sol = prog.solve(prog.guess_from(guess, legs),
                         options={"ipopt.max_iter": 400, "ipopt.max_wall_time": 15.0})
        assert not (sol.success and check(sec7, prog.trajectory(sol), 1000.0).feasible)


def test_tour_of_four_targets_outside_the_sew(sec7):
    targets = [[0.6, 0.0, -1.2], [0.0, 0.6, -1.2], [-0.6, 0.0, -1.2], [0.0, -0.75, -1.2]]
    assert not np.any(in_static_workspace(sec7, targets))
    res = plan_point_to_point(sec7, spec(START, targets))
    assert res.success, res.message
    traj = res.trajectory
    assert fine_check(sec7, traj).feasible
    joints = np.cumsum(res.details.motion.durations_s)[:-1]
    s = traj.evaluate(joints)
    assert np.allclose(s.p, targets, atol=1e-8)
    assert np.abs(s.v).max() < 1e-8
    assert_c2_and_rest(traj, joints)
    assert np.allclose(traj.evaluate([traj.duration]).p, START, atol=1e-9)
    # balanced jerk at every target: the two intervals that meet there have
    # opposite jerks, so the smoothing kernel passes the target at rest
    before, after = traj.evaluate(joints - 1e-7).j, traj.evaluate(joints + 1e-7).j
    top = np.abs(traj.jerks).max()
    assert np.abs(after).max() > 1e-3 * top          # not balanced by being zero
    assert np.abs(before + after).max() < 1e-6 * top


def test_general_layout(sec7):
    robot = Robot.from_yaml(TEMPLATES / "robot_general.yaml")
    start, target = [0.0, 0.0, -1.0], [0.7, 0.0, -1.0]
    assert in_static_workspace(robot, start, 1.0)[0] and not in_static_workspace(robot, target)[0]
    res = plan_point_to_point(robot, spec(start, [target]))
    assert res.success, res.message
    assert fine_check(robot, res.trajectory).feasible


def test_min_jerk_and_max_margin_at_fixed_time(sec7, single):
    problem, fastest = single
    t_min = fastest.trajectory.duration
    jerk = PointToPointProblem(sec7, START, [[0.7, 0.0, -1.2]], objective="min-jerk").solve()
    margin = PointToPointProblem(sec7, START, [[0.7, 0.0, -1.2]], objective="max-margin").solve()
    for res in (jerk, margin):
        assert res.success, res.message
        assert res.trajectory.duration == pytest.approx(1.2 * t_min, rel=2e-3)
        assert fine_check(sec7, res.trajectory).feasible
        # the warm start it passes on is its min-time motion, not the slower one
        assert np.sum(res.warm_start.durations) == pytest.approx(t_min, rel=1e-5)

    def energy(traj):
        t = np.linspace(0, traj.duration, 20001)
        return np.trapezoid(np.sum(traj.evaluate(t).j ** 2, axis=1), t)

    assert energy(jerk.trajectory) < energy(fastest.trajectory)
    assert energy(jerk.trajectory) < energy(margin.trajectory)
    assert margin.report["tension"].margin > fastest.report["tension"].margin + 0.5
    assert margin.report["tension"].margin > jerk.report["tension"].margin


def test_unreachable_target_names_the_constraint(sec7):
    res = plan_point_to_point(sec7, spec(START, [[5.0, 0.0, -1.2]]))
    assert not res.success and res.trajectory is None
    assert "cable_length" in res.message and "pair" in res.message and "target 1" in res.message


def test_start_must_rest_inside_the_sew(sec7):
    res = plan_point_to_point(sec7, spec([0.6, 0.0, -1.2], [[0.0, 0.0, -1.2]]))
    assert not res.success and "static workspace" in res.message and "cable" in res.message


@pytest.mark.slow
def test_dynamically_unreachable_target_names_constraint_cable_and_time(sec7):
    """A winch too slow to swing: the closest attempt is blocked by its speed."""
    slow = Robot(sec7.frame, sec7.platform, sec7.mass, sec7.gravity, sec7.limits,
                 replace(sec7.winch, max_speed=60.0), sec7.home)
    res = PointToPointProblem(slow, START, [[0.7, 0.0, -1.2]], iteration_budget=1000).solve()
    assert not res.success
    assert "winch_speed" in res.message and "winch" in res.message and "t = " in res.message
    assert "Solve_" not in res.message and "Infeasible" not in res.message


@pytest.mark.slow
@pytest.mark.parametrize("path", sorted(Path("problems").glob("p2p_*.yaml")))
def test_example_problem_files_plan(path):
    problem = load_problem(path)
    res = plan_point_to_point(problem.robot, problem.motion, problem.output.rate)
    assert res.success, (path, res.message)
    assert check(problem.robot, res.trajectory, problem.output.rate).feasible


@pytest.mark.parametrize("target", [[0.35, 0.0, -1.2], [0.3, 0.1, -1.2], [0.2, 0.0, -1.0]])
def test_min_time_is_never_slower_than_toppra_on_the_straight_path(target):
    """The free min-time motion to a target and back is at least as fast as
    the time-optimal timing (TOPP-RA) of the straight path there and back,
    under the same cable and winch limits."""
    from planner import Robot
    from planner.motions.path import plan_path
    from planner.motions.point_to_point import plan_point_to_point
    from planner.files.schema import PathSpec, PointToPointSpec
    robot = Robot.from_yaml("planner/templates/robot_sec7.yaml")
    home = [0.0, 0.0, -1.2]
    free = plan_point_to_point(robot, PointToPointSpec(type="point-to-point", start=home,
                                                       targets=[target]))
    straight = plan_path(robot, PathSpec(type="path", waypoints=[home, target, home], stops=[1]))
    assert free.success and straight.success, (free.message, straight.message)
    assert free.trajectory.duration <= straight.trajectory.duration


# --------------------------------------------------------- mirrored swings
def test_a_swing_out_and_back_is_a_half_swing_and_its_reverse(sec7, single):
    """Out to one target and back, min-time: the half swing's program (one
    leg, acceleration free at the target) and its time reverse give the
    optimum of the two-leg program, from a program of half the size."""
    problem, res = single
    assert problem.mirrored and problem.legs == 1
    assert res.details.motion.mirrored and len(res.details.motion.durations_s) == 2
    both = PointToPointProblem(sec7, START, [[0.7, 0.0, -1.2]], mirror=False)
    ref = both.solve()
    assert not both.mirrored and both.legs == 2 and not ref.details.motion.mirrored
    assert ref.success
    assert res.trajectory.duration == pytest.approx(ref.trajectory.duration, rel=1e-5)
    # the two legs of the two-leg optimum are equal too (the split at the target)
    assert ref.details.motion.durations_s[0] == pytest.approx(ref.details.motion.durations_s[1],
                                                          rel=1e-5)
    T = res.trajectory.duration
    t = np.linspace(0.0, T / 2, 301)
    out, back = res.trajectory.evaluate(t), res.trajectory.evaluate(T - t)
    assert np.allclose(back.p, out.p, atol=1e-9) and np.allclose(back.v, -out.v, atol=1e-9)
    assert np.allclose(back.a, out.a, atol=1e-9)
    assert fine_check(sec7, res.trajectory).feasible
    # the warm start it passes on is the whole motion, two legs
    assert len(res.warm_start.durations) == 2
    assert np.array_equal(res.warm_start.stops, problem.stops)


def test_only_a_min_time_swing_to_one_target_and_back_is_mirrored(sec7):
    one = [[0.7, 0.0, -1.2]]
    assert PointToPointProblem(sec7, START, one).mirrored
    assert not PointToPointProblem(sec7, START, one, mirror=False).mirrored
    assert not PointToPointProblem(sec7, START, one, objective="min-jerk").mirrored
    assert not PointToPointProblem(sec7, START, one, end=[0.1, 0.0, -1.2]).mirrored
    assert not PointToPointProblem(sec7, START, one + [[0.0, 0.5, -1.2]]).mirrored


def test_a_hessian_bound_reaches_every_solve_unless_its_options_give_one(sec7):
    from planner.motions.point_to_point.solving import ipopt_options
    key = "ipopt.max_hessian_perturbation"
    bounded = PointToPointProblem(sec7, START, [[0.7, 0.0, -1.2]], hessian_bound=1e8)
    assert ipopt_options(bounded)[key] == 1e8
    assert ipopt_options(bounded, {key: 1e3})[key] == 1e3
    assert key not in ipopt_options(PointToPointProblem(sec7, START, [[0.7, 0.0, -1.2]]))


def test_a_start_whose_solve_lands_on_a_motion_refined_before_returns_its_outcome(sec7):
    """Every round of a refined start keys its outcome (objective, duration
    to 1e-6 s, transcription), not only its first solve: a later start that
    lands on any of them returns that outcome after one solve."""
    from planner.motions.point_to_point.solving import verified
    problem = PointToPointProblem(sec7, START, [[0.6, 0.0, -1.2], [0.0, 0.6, -1.2]])
    res = problem.solve()
    assert res.success, res.message
    rounds = [a for a in problem.attempts if a.guess == "swing" and not a.intermediate]
    assert len(rounds) >= 3 and rounds[-1].verified and not rounds[1].verified
    final = rounds[-1]
    keyed = {k: v for k, v in problem.outcomes.items() if v is final}
    assert len(keyed) == len(rounds) - 1                  # every unverified round
    second = rounds[1]
    count = len(problem.attempts)
    again = verified(problem, second.transcription, second.solution.z, "min-time", None,
                     "again", warm=second.solution, options=WARM_NEAR_OPTIMUM)
    assert again is final and len(problem.attempts) == count + 1
