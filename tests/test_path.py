"""Paths timed by TOPP-RA: the linear rows against the kinetostatics, plans
re-verified on a finer grid, C2 smoothness, failures that name the place,
and brute-force checks that the timing is close to time-optimal."""

from pathlib import Path

import numpy as np
import pytest

from planner import Robot, Trajectory, verify
from planner.robot.kinetostatics import evaluate
from planner.motions import path as P
from planner.motions.path import plan_path
from planner.problem.problem import load_problem
from planner.solve import check
from planner.robot.winch import cable_rates, motor_scale
from planner.robot.workspace import in_static_workspace

TEMPLATES = Path(__file__).resolve().parent.parent / "planner" / "templates"
SEC7 = TEMPLATES / "robot_sec7.yaml"
GENERAL = TEMPLATES / "robot_general.yaml"
HOME = [0.0, 0.0, -1.2]
# There and back along x; 0.35 m is outside the static workspace (its edge is
# at 0.267 m, 0.19 m with the 1 N minimum tension) but inside the swing's reach.
OUT_AND_BACK = {"waypoints": [HOME, [0.35, 0.0, -1.2], HOME], "stops": [1]}
CURVE = {"waypoints": [HOME, [0.1, 0.1, -1.1], [0.0, 0.15, -1.3], [-0.1, 0.0, -1.2]], "stops": []}


@pytest.fixture(scope="module")
def out_and_back(sec7):
    return plan_path(sec7, OUT_AND_BACK)


def dense(trajectory, rate=10000.0):
    """Samples strictly inside [0, duration] (both ends included)."""
    t = np.linspace(0.0, trajectory.duration, int(np.ceil(trajectory.duration * rate)) + 1)
    return trajectory.evaluate(t)


def faster(trajectory, factor):
    """The same motion played ``factor`` times faster (duration / factor)."""
    def func(t):
        s = trajectory.evaluate(t * factor)
        return s.p, s.v * factor, s.a * factor ** 2, s.j * factor ** 3
    return Trajectory(trajectory.duration / factor, func)


# ----------------------------------------------------------- the linear rows
def test_tension_matrix_is_the_kinetostatics(sec7):
    rng = np.random.default_rng(1)
    p = np.array(HOME) + rng.uniform(-0.3, 0.3, (50, 3))
    pdd = rng.normal(0, 5, (50, 3))
    L = P.tension_matrix(sec7, p)
    g = np.array([0.0, 0.0, -sec7.gravity])
    tau = np.einsum("nij,nj->ni", L, pdd - g)
    np.testing.assert_allclose(tau, evaluate(sec7, p, pdd).tensions, atol=1e-9)


@pytest.mark.parametrize("robot_file", [SEC7, GENERAL])
def test_rows_match_tensions_and_winch_rates(robot_file):
    """a u + b x + c equals the tensions and motor accelerations of the motion
    p(s(t)) with s-ddot = u, s-dot^2 = x."""
    robot = Robot.from_yaml(robot_file)
    seg = P.build_segments(robot, CURVE["waypoints"], [])[0]
    s = np.linspace(0, seg.length, 40)
    p, d1, d2, _ = seg.derivatives(s)
    rows = P.path_rows(robot, p, d1, d2)
    rng = np.random.default_rng(2)
    u, x = rng.normal(0, 3, 40), rng.uniform(0, 2, 40)
    vals = rows.values(u, x)
    v, a = d1 * np.sqrt(x)[:, None], d1 * u[:, None] + d2 * x[:, None]
    np.testing.assert_allclose(vals[:, :6], evaluate(robot, p, a).tensions, atol=1e-9)
    _, rho_d, rho_dd, _ = cable_rates(robot, p, v, a)
    scale = motor_scale(robot.winch)
    np.testing.assert_allclose(vals[:, 6:9], scale * rho_dd, rtol=1e-9, atol=1e-6)
    speed = scale * np.abs(rho_d).max(axis=1)
    # x <= xmax  <=>  every motor speed <= max_speed
    np.testing.assert_allclose(np.sqrt(rows.xmax) * speed / np.sqrt(x), robot.winch.max_speed,
                               rtol=1e-9)


# ----------------------------------------------------------------- geometry
def test_turning_stop_reverses_the_tangent(sec7):
    segs = P.build_segments(sec7, OUT_AND_BACK["waypoints"], [1])
    assert [s.end_turn for s in segs] == [True, False]
    assert segs[1].start_turn
    np.testing.assert_allclose(segs[1].spline(0.0, 1), -segs[0].spline(segs[0].length, 1),
                               atol=1e-12)


def test_stop_inside_the_workspace_is_a_rest(sec7):
    segs = P.build_segments(sec7, [HOME, [0.1, 0.0, -1.2], [0.0, 0.1, -1.2]], [1])
    assert not segs[0].end_turn and not segs[1].start_turn


# ------------------------------------------------------------------- plans
def test_out_and_back_plans_and_verifies(sec7, out_and_back):
    res = out_and_back
    assert res.success, res.message
    assert res.report.feasible
    traj = res.trajectory
    # Independent re-check on a grid ten times finer than the output rate.
    s = dense(traj, 10000.0)
    rep = verify(sec7, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False)
    assert rep.feasible, rep.summary()
    # At rest at both ends, at the first and last waypoints.
    ends = traj.evaluate([0.0, traj.duration])
    np.testing.assert_allclose(ends.p, [HOME, HOME], atol=1e-12)
    np.testing.assert_allclose(ends.v, 0.0, atol=1e-12)
    np.testing.assert_allclose(ends.a, 0.0, atol=1e-12)
    assert np.all(in_static_workspace(sec7, ends.p, sec7.limits.tension[0]))
    # The stop outside the workspace is reached exactly with zero velocity and
    # a non-zero acceleration pointing back (the pendulum's turn).
    turn = traj.evaluate([traj.knots[1]])
    np.testing.assert_allclose(turn.p[0], [0.35, 0.0, -1.2], atol=1e-9)
    np.testing.assert_allclose(turn.v[0], 0.0, atol=1e-9)
    assert turn.a[0, 0] < -1.0
    assert s.p[:, 0].max() <= 0.35 + 1e-9
    d = res.details.motion
    assert d.type == "path" and d.backoff_fraction is not None and d.tries >= 1
    assert d.smoothing_half_width_s > 0 and len(d.segments) == 2
    assert d.duration_s == pytest.approx(traj.duration)
    assert d.slowdown == pytest.approx(d.duration_s / d.toppra_duration_s)
    assert d.toppra_duration_s == pytest.approx(sum(s.toppra_duration_s for s in d.segments))
    assert res.details.solve.plan_time_s > 0 and res.details.solve.ipopt_iterations is None


def test_timing_is_c2(out_and_back):
    """Finite differences: a is the derivative of v, j of a, and neither
    acceleration nor velocity jumps anywhere (joints, turn, ends)."""
    traj = out_and_back.trajectory
    t = np.linspace(-0.01, traj.duration + 0.01, 400001)
    s = traj.evaluate(t)
    dt = t[1] - t[0]
    for x, dx in ((s.p, s.v), (s.v, s.a)):
        fd = np.diff(x, axis=0) / dt
        assert np.max(np.abs(fd - 0.5 * (dx[1:] + dx[:-1]))) < 1e-4
    jmax = np.abs(s.j).max()
    assert np.max(np.abs(np.diff(s.a, axis=0))) <= 1.01 * jmax * dt
    fd = np.diff(s.a, axis=0) / dt
    assert np.max(np.abs(fd - 0.5 * (s.j[1:] + s.j[:-1]))) < 1e-3 * jmax + 1.0


def test_tension_limits_hold_along_the_path(sec7, out_and_back):
    s = dense(out_and_back.trajectory, 20000.0)
    tau = evaluate(sec7, s.p, s.a).tensions
    lo, hi = sec7.limits.tension
    assert tau.min() >= lo and tau.max() <= hi
    # Outside the static workspace the tensions rely on the acceleration.
    outside = ~in_static_workspace(sec7, s.p, 0.0)
    assert outside.any()
    static = evaluate(sec7, s.p[outside], np.zeros_like(s.p[outside])).tensions
    assert static.min() < 0


def test_time_optimal_ish(sec7, out_and_back):
    """TOPP-RA's timing verifies, 1% faster it does not; the smoothed timing is
    within 3% of it and 5% faster breaks a limit."""
    res = out_and_back
    assert 1.0 < res.details.motion.slowdown < 1.03
    assert not check(sec7, faster(res.trajectory, 1.05), 1000.0).feasible
    for seg in P.build_segments(sec7, OUT_AND_BACK["waypoints"], [1]):
        timing, _ = P.time_segment(sec7, seg, 0.0)
        margins = []
        for speed in (1.0, 1.01, 1.05):
            s = dense(P.ToppraTrajectory(seg, timing, speed), 2000.0)
            margins.append(verify(sec7, s.t, s.p, s.a, v=s.v, jerk=s.j,
                                  commanded=False)["tension"].margin)
        assert margins[0] > -1e-3          # feasible up to the grid's discretisation
        assert margins[1] < -0.05 and margins[2] < margins[1]


def test_curved_path_and_rest_stop(sec7):
    res = plan_path(sec7, CURVE)
    assert res.success, res.message
    res = plan_path(sec7, {"waypoints": [HOME, [0.1, 0.0, -1.2], [0.0, 0.1, -1.2]], "stops": [1]})
    assert res.success, res.message
    traj = res.trajectory
    mid = traj.evaluate([traj.starts[1]])                  # the rest stop between two runs
    np.testing.assert_allclose(mid.p[0], [0.1, 0.0, -1.2], atol=1e-12)
    np.testing.assert_allclose(np.r_[mid.v[0], mid.a[0]], 0.0, atol=1e-12)
    s = dense(traj)
    assert verify(sec7, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False).feasible


def test_two_turns_in_a_row(sec7):
    spec = {"waypoints": [HOME, [0.33, 0, -1.2], [-0.3, 0, -1.2], HOME], "stops": [1, 2]}
    res = plan_path(sec7, spec)
    assert res.success, res.message
    traj = res.trajectory
    turns = traj.evaluate(traj.knots[1:3])
    np.testing.assert_allclose(turns.p, [[0.33, 0, -1.2], [-0.3, 0, -1.2]], atol=1e-9)
    np.testing.assert_allclose(turns.v, 0.0, atol=1e-9)
    assert turns.a[0, 0] < 0 < turns.a[1, 0]


def test_general_layout(sec7):
    robot = Robot.from_yaml(GENERAL)
    res = plan_path(robot, {"waypoints": [HOME, [0.3, 0, -1.2], HOME], "stops": [1]})
    assert res.success, res.message
    s = dense(res.trajectory)
    assert verify(robot, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False).feasible


# ---------------------------------------------------------------- failures
def test_stop_far_outside_fails_naming_the_place(sec7):
    res = plan_path(sec7, {"waypoints": [HOME, [2.0, 0, -1.2], HOME], "stops": [1]})
    assert not res.success and res.trajectory is None
    msg = res.message
    for part in ("segment 1 (waypoints 0 -> 1)", "waypoint 1 [2, 0, -1.2]", "beyond the reach",
                 "no further than p = [0.389", "tension >= 1 N on cables 5 and 6",
                 "speed limit of winch 56"):
        assert part in msg, msg


@pytest.mark.parametrize("layout", ["sec7", "general"])
def test_template_paths_plan(tmp_path, layout):
    """The `planner init --motion path` templates plan as they are."""
    robot = (TEMPLATES / f"robot_{layout}.yaml").read_text()
    text = robot + "\n" + (TEMPLATES / f"motion_path_{layout}.yaml").read_text()
    (tmp_path / "p.yaml").write_text(text)
    prob = load_problem(tmp_path / "p.yaml")
    res = plan_path(prob.robot, prob.motion, prob.output.rate)
    assert res.success, res.message


def test_stop_beyond_the_reach_is_explained(sec7):
    """A straight swing from rest at the centre stops 0.389 m out at most
    (0.53 m = twice the distance to the static workspace's edge with no
    minimum tension): a stop at 0.6 m cannot be timed."""
    res = plan_path(sec7, {"waypoints": [HOME, [0.6, 0.0, -1.2], HOME], "stops": [1]})
    assert not res.success
    assert "waypoint 1 [0.6, 0, -1.2] lies beyond the reach" in res.message
    assert "no further than p = [0.389, 0, -1.2]" in res.message


def test_position_constraint_fails_before_timing(sec7):
    res = plan_path(sec7, {"waypoints": [HOME, [0.0, 0.0, -0.1], HOME], "stops": [1]})
    assert not res.success
    assert "singularity_plane" in res.message and "segment 1" in res.message


def test_rest_pose_outside_the_workspace_fails(sec7):
    res = plan_path(sec7, {"waypoints": [[0.6, 0, -1.2], HOME], "stops": []})
    assert not res.success and "waypoint 0" in res.message
    res = plan_path(sec7, {"waypoints": [HOME, HOME, [0.1, 0, -1.2]], "stops": []})
    assert not res.success and "coincide" in res.message


def test_robust_rows_bound_the_least_and_greatest_tension(sec7):
    """With an uncertainty set the TOPP-RA rows (the CoM cube's corners at the
    extreme masses) are conservative against the exact bounds over the ball:
    their least tension is at most tension_low, their greatest at least
    tension_high, and within sqrt(3) of them in the CoM's share."""
    import copy
    from planner.robot.uncertainty import Uncertainty
    robot = copy.copy(sec7)
    robot.uncertainty = Uncertainty(mass=0.1, com_offset=0.01)
    rng = np.random.default_rng(4)
    p = np.array(HOME) + rng.uniform(-0.2, 0.2, (30, 3))
    pdd = rng.normal(0, 2.0, (30, 3))
    w = pdd - np.array([0.0, 0.0, -robot.gravity])
    sets = P.tension_sets(robot, p)
    assert len(sets) == 16
    low = np.min([np.einsum("nij,nj->ni", L, w) for L, lo, _ in sets if lo], axis=0)
    high = np.max([np.einsum("nij,nj->ni", L, w) for L, _, hi in sets if hi], axis=0)
    st = evaluate(robot, p, pdd)
    ok = st.tension_low > 0
    assert ok.sum() > 60
    assert np.all(low[ok] <= st.tension_low[ok] + 1e-9)
    assert np.all(high[ok] >= st.tension_high[ok] - 1e-9)
    share = 0.9 * st.tensions - st.tension_low               # (1 - a) g
    assert np.all(0.9 * st.tensions[ok] - low[ok] <= np.sqrt(3) * share[ok] + 1e-9)
    nominal = copy.copy(sec7)
    assert len(P.tension_sets(nominal, p)) == 1
