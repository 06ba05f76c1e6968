"""Point-to-point motions: the C2 jerk transcription, the optimal planner, the
polynomial baseline, and the symbolic winch rates."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from planner import Robot, export_csv, load_problem, verify
from planner.kinetostatics import evaluate
from planner.motions.baseline import Quintic, baseline_with_backswing, polynomial_point_to_point
from planner.motions.point_to_point import (COARSE_NODES_PER_SEGMENT, NODES_PER_SEGMENT,
                                            WARM_NEAR_OPTIMUM, PointToPointProblem,
                                            plan_point_to_point, swing_guess)
from planner.schema import PointToPointSpec
from planner.export import InfeasibleError
from planner.solve import check, playable
from planner.transcription import JerkTrajectory, JerkTranscription, flow, node_times
from planner.winch import cable_rates, symbolic_rates
from planner.workspace import in_static_workspace

from conftest import general_robot

TEMPLATES = Path(__file__).resolve().parent.parent / "planner" / "templates"
START = [0.0, 0.0, -1.2]


@pytest.fixture(scope="module")
def sec7():
    return Robot.from_yaml(TEMPLATES / "robot_sec7.yaml")


@pytest.fixture(scope="module")
def single(sec7):
    """The min-time motion to one target outside the SEW and back."""
    problem = PointToPointProblem(sec7, START, [[0.7, 0.0, -1.2]])
    return problem, problem.solve()


def spec(start, targets, objective="min-time", end=None):
    return PointToPointSpec(type="point-to-point", start=list(start),
                            targets=[list(t) for t in targets], end=end, objective=objective)


def fine_check(robot, traj, rate=4000.0):
    """Verify a planner's rigid-cable motion (winch rows on the geometric
    rates: it is smoothed for elastic cables in planner.solve) on a grid of
    its own, offset half a step from every k / rate."""
    t = (np.arange(int(traj.duration * rate)) + 0.5) / rate
    s = traj.evaluate(t)
    return verify(robot, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False)


def assert_c2_and_rest(traj, joints, tol=1e-7):
    """p, v, a continuous (finite differences through every joint), rest at the ends."""
    ends = traj.evaluate([0.0, traj.duration])
    assert np.abs(ends.v).max() < 1e-9 and np.abs(ends.a).max() < 1e-9
    d = 1e-6
    for tj in list(joints) + list(np.linspace(0.01, traj.duration - 0.01, 37)):
        s = traj.evaluate([tj - d, tj, tj + d])
        jmax = np.abs(s.j).max() + 1.0
        assert np.abs(s.a[2] - s.a[0]).max() < 2 * d * jmax + tol           # a continuous
        assert np.allclose((s.v[2] - s.v[0]) / (2 * d), s.a[1], rtol=0, atol=2 * d * jmax + 1e-6)
        assert np.allclose((s.p[2] - s.p[0]) / (2 * d), s.v[1], rtol=0, atol=1e-6)


# ------------------------------------------------------------- winch rates
@pytest.mark.parametrize("layout", ["special", "general"])
def test_symbolic_winch_rates_agree_with_numpy(layout, sec7):
    import casadi as ca
    robot = sec7 if layout == "special" else general_robot(3)
    rng = np.random.default_rng(11)
    n = 200
    p = robot.plane_point + rng.uniform(-1, 1, (n, 3)) - [0, 0, 1.5]
    v, a, j = (rng.normal(0, s, (n, 3)) for s in (1.0, 5.0, 50.0))
    syms = [ca.SX.sym(c, 3) for c in "pvaj"]
    e = symbolic_rates(robot, *syms)
    f = ca.Function("rates", syms, [e["rho"], e["rho_d"], e["rho_dd"], e["rho_ddd"]])
    got = [np.array(x).T for x in f.map(n)(p.T, v.T, a.T, j.T)]
    want = cable_rates(robot, p, v, a, j)
    for g, w in zip(got, want):
        assert np.allclose(g, w, rtol=1e-12, atol=1e-12)
    assert set(symbolic_rates(robot, syms[0], syms[1])) == {"rho", "rho_d"}


# ------------------------------------------------------------ transcription
def test_flow_is_the_exact_triple_integrator():
    rng = np.random.default_rng(2)
    x, j = rng.normal(size=9), rng.normal(size=3)
    p1, v1, a1 = flow(x, j, 0.3)
    p2, v2, a2 = flow(np.concatenate([p1, v1, a1]), j, 0.2)
    p, v, a = flow(x, j, 0.5)
    assert np.allclose(p2, p) and np.allclose(v2, v) and np.allclose(a2, a)


def test_jerk_trajectory_is_exact_and_c2():
    rng = np.random.default_rng(4)
    times = node_times([0.4, 0.6], 5)
    jerks = rng.normal(0, 10, (10, 3))
    states = [np.concatenate([[0.1, 0.2, -1.0], np.zeros(6)])]
    for k, jk in enumerate(jerks):
        states.append(np.concatenate(flow(states[-1], jk, times[k + 1] - times[k])))
    traj = JerkTrajectory(times, np.array(states), jerks)
    s = traj.evaluate(times)
    assert np.allclose(np.hstack([s.p, s.v, s.a]), np.array(states), atol=1e-14)
    t = np.linspace(0, traj.duration, 4001)
    s = traj.evaluate(t)
    h = t[1] - t[0]
    assert np.allclose(np.gradient(s.p, h, axis=0)[1:-1], s.v[1:-1], atol=1e-4)
    assert np.allclose(np.gradient(s.v, h, axis=0)[1:-1], s.a[1:-1], atol=5e-3)


def test_program_leaves_boundary_conditions_to_the_planner(sec7):
    """Dynamics and path rows only: a periodic planner adds its own closure."""
    tr = JerkTranscription(nodes_per_segment=8, constraints=("tension", "singularity_plane"))
    prog = tr.transcribe(sec7, 2)
    assert prog.X.shape == (9, 17) and prog.J.shape == (3, 16) and prog.T.shape == (2, 1)
    lo, hi = prog.variable_bounds()["X"]
    assert np.all(np.isinf(lo)) and np.all(np.isinf(hi))  # no state fixed by the transcription
    prog.subject_to(prog.X[:, -1] - prog.X[:, 0], 0.0, 0.0, "periodicity")
    prog.fix(0, "p", START)
    assert np.allclose(prog.variable_bounds()["X"][0][0:3, 0], START)
    prog.minimize(prog.jerk_energy())
    prog.bound_durations(0.5, 0.5)
    guess, legs = swing_guess(sec7, np.array([START, [0.1, 0, -1.2], START]), 1)
    sol = prog.solve(prog.guess_from(guess, [0.5, 0.5]))
    assert sol.success
    assert np.allclose(sol.x[-1], sol.x[0], atol=1e-8)   # closed orbit (here: rest)


@pytest.mark.parametrize("m", [1, 2])
def test_winch_rows_are_over_their_limits_and_violations_in_motor_units(sec7, m):
    """The rows IPOPT sees are |c rho^(i)| / limit; violations() reports them at
    the motor (rad/s, rad/s^2, rad/s^3) and the tension rows in N, against
    numpy's cable rates and tensions at every check point (the flow of each
    interval's jerk), at each interval's end (winch jerk) and at the last node.
    One leg from rest to a target outside the SEW, which it reaches moving."""
    import copy
    robot = copy.copy(sec7)
    limits = np.array([40.0, 200.0, 300.0])
    robot.winch = replace(sec7.winch, max_speed=limits[0], max_acceleration=limits[1],
                          max_jerk=limits[2])
    robot.limits = replace(sec7.limits, tension=(20.0, sec7.limits.tension[1]))
    K = 10
    tr = JerkTranscription(nodes_per_segment=K, samples_per_interval=m,
                           constraints=("tension", "winch_speed", "winch_acceleration",
                                        "winch_jerk"))
    prog = tr.transcribe(robot, 1)
    size = prog.path.size                               # 3 tension rows, then 9 winch rows
    assert np.array_equal(prog.path.scale, np.r_[np.ones(3), np.repeat(limits, 3)])
    assert np.allclose(prog.path.upper[3:], 1.0 - tr.winch_backoff)
    guess, legs = swing_guess(robot, np.array([START, [0.5, 0, -1.2]]), 1)
    viol = prog.violations(prog.guess_from(guess, legs))

    t = node_times(legs, K)
    s = guess.evaluate(t)
    x = np.hstack([s.p, s.v, s.a])
    jerk = np.diff(s.a, axis=0) / np.diff(t)[:, None]        # the program's j_k
    c = robot.winch.gear_ratio / robot.winch.effective_radius
    lo, hi = robot.limits.tension[0] + tr.tension_backoff, robot.limits.tension[1]
    keep = (1.0 - tr.winch_backoff) * limits

    def excess(x, j):
        """(N, 12): violations of the tension rows (N), then the winch rows."""
        p, v, a = x[:, 0:3], x[:, 3:6], x[:, 6:9]
        tau = evaluate(robot, p, a).tensions[:, ::2]             # sigma = 1/2: a pair's
        rates = cable_rates(robot, p, v, a, j)[1:]
        return np.hstack([np.maximum(0.0, np.maximum(lo - tau, tau - hi))]
                         + [np.maximum(0.0, np.abs(c * r) - k) for r, k in zip(rates, keep)])

    points = np.stack([excess(np.vstack(flow(x[:-1].T, jerk.T, q * np.diff(t) / m)).T, jerk)
                       for q in range(m)], axis=1)               # (K, m, 12)
    ends = excess(x[1:], jerk)[:, 9:]                            # winch jerk, (K, 3)
    last = excess(x[-1:], jerk[-1:])[0]
    h = np.diff(t)
    defects = (np.vstack(flow(x[:-1].T, jerk.T, h)).T - x[1:]) / np.repeat([1, 1, robot.gravity], 3)
    assert np.abs(defects).max() > 1e-6                        # in scaled units, as IPOPT's
    assert np.allclose(viol[:9 * K], np.abs(defects).ravel(), rtol=1e-9, atol=1e-12)
    path = viol[9 * K:9 * K + (size * m + 3) * K].reshape(K, size * m + 3)
    assert all(points[..., g].max() > 1.0 for g in (slice(0, 3), slice(3, 6), slice(6, 9),
                                                     slice(9, 12)))   # each group binds
    assert last[6:9].max() > 1.0                                 # reached moving
    assert np.allclose(path[:, :size * m].reshape(K, m, size), points, rtol=1e-9, atol=1e-9)
    assert np.allclose(path[:, size * m:], ends, rtol=1e-9, atol=1e-9)
    assert np.allclose(viol[9 * K + (size * m + 3) * K:], last, rtol=1e-9, atol=1e-9)
    # a solution names the row most violated as IPOPT sees it (winch rows over their limits)
    per = np.r_[np.tile(prog.path.scale, m), np.full(3, limits[2])]
    units = np.r_[np.ones(9 * K), np.tile(per, K), prog.path.scale]
    worst = int(np.argmax(viol / units))
    assert worst != int(np.argmax(viol))                      # not the same as in motor units
    sol = prog.solve(prog.guess_from(guess, legs), options={"ipopt.max_iter": 0})
    assert sol.max_violation == pytest.approx(viol[worst], rel=1e-9)
    assert sol.worst == prog.describe_row(worst, legs)


# --------------------------------------------------------- point-to-point
def test_single_target_outside_the_sew_plans_and_verifies(sec7, single, tmp_path):
    problem, res = single
    target = np.array([0.7, 0.0, -1.2])
    assert not in_static_workspace(sec7, target)[0]
    assert res.success, res.message
    traj = res.trajectory
    assert check(sec7, traj, 1000.0).feasible
    assert fine_check(sec7, traj).feasible
    t_target = res.details["durations_s"][0]
    s = traj.evaluate([t_target])
    assert np.allclose(s.p[0], target, atol=1e-8)
    assert np.abs(s.v).max() < 1e-8                       # zero velocity at the target
    assert np.linalg.norm(s.a) > 1.0                      # ... but it cannot rest there
    assert_c2_and_rest(traj, [t_target])
    assert res.details["ipopt_iterations"] > 0 and res.details["solve_time_s"] > 0
    assert len(res.details["durations_s"]) == 2
    out = tmp_path / "p2p.csv"
    # Its jerk jumps: the stretch-compensated command could not be played.
    with pytest.raises(InfeasibleError, match="winch_jerk"):
        export_csv(sec7, traj, out, rate=1000.0)
    export_csv(sec7, playable(sec7, res, 1000.0).trajectory, out, rate=1000.0)
    assert out.exists()


def test_each_start_is_solved_on_a_coarse_grid_first(sec7, single):
    problem, res = single
    first, fine = res.details["solves"][:2]
    assert first["guess"] == "swing (coarse)" and first["status"] == "Solve_Succeeded"
    assert first["nodes_per_segment"] == COARSE_NODES_PER_SEGMENT
    assert fine["guess"] == "swing" and fine["nodes_per_segment"] == NODES_PER_SEGMENT
    assert res.details["nodes_per_segment"] == NODES_PER_SEGMENT  # the result is the fine one
    # the fine program starts from the coarse motion, not from the guess
    problem = PointToPointProblem(sec7, START, [[0.7, 0.0, -1.2]])
    guess, legs = swing_guess(sec7, problem.stops, 1)
    tr = problem.transcription.with_options(constraints=problem.screen(guess))
    problem.attempts = []
    z0, options, multipliers = problem._seed(tr, guess, legs, "swing")
    coarse = problem.attempts[-1]
    prog = problem.cached_program(tr, "min-time")
    assert options == WARM_NEAR_OPTIMUM and multipliers is not None
    assert np.allclose(z0, prog.guess_from(coarse.program.trajectory(coarse.solution),
                                           coarse.solution.durations))
    # a coarse solve that fails (one iteration allowed) leaves the guess as the start
    problem.max_iter = 1
    z0, options, multipliers = problem._seed(tr, guess, legs, "swing")
    assert options is None and multipliers is None and not problem.attempts[-1].success
    assert np.allclose(z0, prog.guess_from(guess, legs))
    # and a grid not much finer than the coarse one is solved from the guess directly
    small = tr.with_options(nodes_per_segment=COARSE_NODES_PER_SEGMENT + 4)
    count = len(problem.attempts)
    z0, options, multipliers = problem._seed(small, guess, legs, "swing")
    assert options is None and multipliers is None and len(problem.attempts) == count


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
    problem = PointToPointProblem(sec7, START, [[0.45, 0.0, -1.2]])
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
    t1 = res.details["durations_s"][0]
    s = res.trajectory.evaluate(np.linspace(0, t1, 400))
    assert s.p[:, 0].min() < -0.1                         # it swings back first
    assert np.abs(res.trajectory.evaluate([t1]).v).max() < 1e-8


@pytest.mark.slow
def test_the_back_swing_is_needed(sec7):
    """With x >= 0 on the way out (no back-swing) no motion reaches 1 m."""
    problem = PointToPointProblem(sec7, START, [[1.0, 0.0, -1.2]])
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
    joints = np.cumsum(res.details["durations_s"])[:-1]
    s = traj.evaluate(joints)
    assert np.allclose(s.p, targets, atol=1e-8)
    assert np.abs(s.v).max() < 1e-8
    assert_c2_and_rest(traj, joints)
    assert np.allclose(traj.evaluate([traj.duration]).p, START, atol=1e-9)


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


# --------------------------------------------------------------- baseline
def test_quintic_leg_meets_its_boundary_states():
    leg = Quintic([0, 0, -1], [0.5, 0.1, -1.1], [0, 0, 0], [-3.0, 0.5, 0.2], 1.3)
    s = leg.evaluate([0.0, 1.3])
    assert np.allclose(s.p, [[0, 0, -1], [0.5, 0.1, -1.1]])
    assert np.allclose(s.v, 0, atol=1e-12)
    assert np.allclose(s.a, [[0, 0, 0], [-3.0, 0.5, 0.2]])


def test_baseline_and_optimum_both_verify_and_the_optimum_is_faster(sec7):
    target = [0.45, 0.0, -1.2]
    assert not in_static_workspace(sec7, target)[0]
    base = polynomial_point_to_point(sec7, [START, target, START], anchor_shift=-0.6)
    assert base.success
    assert fine_check(sec7, base.trajectory).feasible
    assert_c2_and_rest(base.trajectory, [base.durations[0]])
    # the target is held by the pendulum acceleration: cables taut, no rest
    st = evaluate(sec7, target, base.accelerations[1])
    assert st.tensions.min() > sec7.limits.tension[0]
    opt = plan_point_to_point(sec7, spec(START, [target]))
    assert opt.success
    assert opt.trajectory.duration < 0.8 * base.trajectory.duration


def test_baseline_reports_a_leg_it_cannot_time(sec7):
    base = baseline_with_backswing(sec7, START, [[0.9, 0.0, -1.2]], amounts=(0.0,),
                                   target_shifts=(-0.6,), via_shifts=())
    assert not base.success and base.trajectory is None
    assert not base.report.feasible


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
    from planner.schema import PathSpec, PointToPointSpec
    robot = Robot.from_yaml("planner/templates/robot_sec7.yaml")
    home = [0.0, 0.0, -1.2]
    free = plan_point_to_point(robot, PointToPointSpec(type="point-to-point", start=home,
                                                       targets=[target]))
    straight = plan_path(robot, PathSpec(type="path", waypoints=[home, target, home], stops=[1]))
    assert free.success and straight.success, (free.message, straight.message)
    assert free.trajectory.duration <= straight.trajectory.duration
