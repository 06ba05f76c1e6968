"""Periodic ellipses: closed forms against dense sampling through the verifier,
and the swing-up / rest-move pieces."""

import numpy as np
import pytest

from planner import Limits, Robot, Winch, load_problem, triangle_hexagon_layout, verify
from planner.motions.periodic import (Ellipse, frequency_band, max_amplitude, plan_periodic,
                                      special_frequency)
from planner.motions.transitions import RuckigMove, SwingEllipse, smoothstep7
from planner.files.schema import PeriodicSpec
from planner.solve import solve
from planner.robot.workspace import in_static_workspace


SEC7 = "planner/templates/robot_sec7.yaml"
GENERAL = "planner/templates/robot_general.yaml"


def sampled_feasible(robot, ellipse, w, phases=20000):
    """The verifier on the steady ellipse at w, winch limits included."""
    th = np.linspace(0, 2 * np.pi, phases, endpoint=False)
    p, d1, d2, d3 = ellipse.derivatives(th)
    return verify(robot, th / w, p, w ** 2 * d2, v=w * d1, jerk=w ** 3 * d3).feasible


CASES = [
    (SEC7, [0, 0, -1.2], [0.6, 0, 0], [0, 0.6, 0]),
    (SEC7, [0.1, 0.0, -1.0], [0.5, 0, 0.1], [0, 0.3, 0]),        # tilted ellipse, off-centre
    (SEC7, [0, 0, -1.2], [0.3, 0, 0], [0, 0, 0]),                  # a line
    (GENERAL, [0, 0, -1.2], [0.5, 0, 0], [0, 0.4, 0]),             # general layout, tilted Pi
    (GENERAL, [0.05, 0, -1.3], [0.0, 0.3, 0.15], [0.2, 0, 0]),     # vertical-ish ellipse
]


@pytest.mark.parametrize("robot_file, c, u, v", CASES)
def test_band_ends_agree_with_sampling(robot_file, c, u, v):
    robot = Robot.from_yaml(robot_file)
    e = Ellipse.of(c, u, v)
    band = frequency_band(robot, e)
    assert not band.empty, band.describe()
    eps = 1e-3
    if band.low > eps:
        assert not sampled_feasible(robot, e, band.low - eps)
    assert sampled_feasible(robot, e, band.low + eps)
    assert sampled_feasible(robot, e, band.high - eps)
    assert not sampled_feasible(robot, e, band.high + eps)


def test_band_ends_named_by_their_binding_constraint():
    robot = Robot.from_yaml(SEC7)
    band = frequency_band(robot, Ellipse.of([0, 0, -1.2], [0.6, 0, 0], [0, 0.6, 0]))
    assert band.binds_low.startswith("tension >= 1 N, cable")
    assert "phase" in band.binds_high


def test_winch_speed_limit_sets_the_band_top():
    base = Robot.from_yaml(SEC7)
    slow = Robot(base.frame, base.platform, base.mass, limits=base.limits,
                 winch=Winch(0.05, gear_ratio=10.0, max_speed=115.0))
    e = Ellipse.of([0, 0, -1.2], [0.6, 0, 0], [0, 0.6, 0])
    band = frequency_band(slow, e)
    assert band.binds_high.startswith("winch speed")
    assert sampled_feasible(slow, e, band.high - 1e-3)
    assert not sampled_feasible(slow, e, band.high + 1e-3)


def test_position_constraints_block_every_frequency():
    robot = Robot.from_yaml(SEC7)
    band = frequency_band(robot, Ellipse.of([0, 0, -1.2], [1.5, 0, 1.0], [0, 1.5, 0]))
    assert band.empty and band.blocked_by
    assert "no frequency is feasible" in band.describe()


def test_special_frequency_puts_p_star_on_a_tilted_plane():
    robot = Robot.from_yaml(GENERAL)
    assert abs(robot.plane_normal[2]) < 0.999               # Pi is tilted
    c = np.array([0.1, -0.05, -1.1])
    w = special_frequency(robot, c)
    p_star = c + [0, 0, robot.gravity / w ** 2]
    assert abs(robot.height_below_plane(p_star)[0]) < 1e-12
    # not the depth below the frame points' mean height
    assert not np.isclose(w, np.sqrt(robot.gravity / (robot.frame[:, 2].mean() - c[2])), rtol=1e-3)


def test_any_amplitude_is_feasible_at_the_special_frequency():
    # Paper Sec. 4 / [9]: with P* on Pi the tensions stay positive for any
    # amplitude that keeps P below Pi, when c is under the A* triangle.
    frame, platform = triangle_hexagon_layout(1.6, 0.9)
    robot = Robot(frame, platform, 2.0, limits=Limits(tension=(0.0, np.inf),
                                                       singularity_margin=0.01,
                                                       constraint_margin=0.0))
    c = [0.05, -0.03, -1.0]
    w = special_frequency(robot, c)
    for radius in (0.5, 1.5, 3.0):
        e = Ellipse.of(c, [radius, 0, 0], [0, radius, 0.2])
        th = np.linspace(0, 2 * np.pi, 5000, endpoint=False)
        p = e.derivatives(th)[0]
        assert np.all(robot.total_tensions(p, -w ** 2 * (p - e.center)) >= -1e-9)
        band = frequency_band(robot, e)
        assert band.low - 1e-9 <= w <= band.high + 1e-9


def test_max_amplitude_is_the_edge():
    robot = Robot.from_yaml(SEC7)
    e = Ellipse.of([0, 0, -1.2], [0.3, 0, 0], [0, 0.3, 0])
    w = 2.5
    s = max_amplitude(robot, e, w)
    assert s > 0
    assert frequency_band(robot, e.scaled(s * (1 - 1e-3))).contains(w)
    assert not frequency_band(robot, e.scaled(s * (1 + 1e-3))).contains(w)


def test_smoothstep7_derivatives():
    x = np.linspace(0, 1, 20001)
    s, d1, d2, d3 = smoothstep7(x)
    h = x[1] - x[0]
    for f, df in ((s, d1), (d1, d2), (d2, d3)):
        assert np.allclose(np.gradient(f, h)[1:-1], df[1:-1], atol=1e-5)
    assert np.allclose([s[0], s[-1]], [0, 1])
    assert np.allclose([d1[0], d2[0], d3[0], d1[-1], d2[-1], d3[-1]], 0)


def test_swing_is_c3_and_rests_at_both_ends():
    e = Ellipse.of([0, 0, -1.2], [0.6, 0, 0], [0, 0.6, 0])
    swing = SwingEllipse(e, 2.8, cycles=2, up_cycles=2, down_cycles=3)
    t = np.linspace(0, swing.duration, 200001)
    s = swing.evaluate(t)
    h = t[1] - t[0]
    for f, df in ((s.p, s.v), (s.v, s.a), (s.a, s.j)):
        assert np.max(np.abs(np.gradient(f, h, axis=0)[1:-1] - df[1:-1])) < 1e-4 * np.abs(df).max()
    for k in (0, -1):
        assert np.allclose(s.p[k], e.center, atol=1e-12)
        assert np.allclose(np.r_[s.v[k], s.a[k], s.j[k]], 0, atol=1e-9)
    steady = (t > swing.t_up) & (t < swing.t_up + swing.t_steady)
    assert np.allclose(np.linalg.norm(s.p[steady] - e.center, axis=1), 0.6)


def test_ruckig_move_is_straight_rest_to_rest_and_within_limits():
    move = RuckigMove([0, 0, -0.6], [0.1, -0.05, -1.2], 0.5, 2.0, 20.0)
    s = move.sample(2000)
    assert np.allclose(s.p[0], [0, 0, -0.6]) and np.allclose(s.p[-1], [0.1, -0.05, -1.2])
    for x in (s.v, s.a):
        assert np.allclose(x[[0, -1]], 0, atol=1e-9)
    d = np.array([0.1, -0.05, -0.6]) / np.linalg.norm([0.1, -0.05, -0.6])
    off = (s.p - s.p[0]) - np.outer((s.p - s.p[0]) @ d, d)
    assert np.abs(off).max() < 1e-9
    assert np.abs(s.v).max() <= 0.5 + 1e-9 and np.abs(s.a).max() <= 2.0 + 1e-9
    assert np.abs(s.j).max() <= 20.0 * (1 + 1e-6)


@pytest.mark.parametrize("problem", ["problems/circle_sec7.yaml",
                                     "problems/circle_sec7_in_band.yaml",
                                     "problems/ellipse_general_tilted.yaml"])
def test_plans_rest_at_both_ends_and_reverify(problem):
    prob = load_problem(problem)
    result = solve(prob)
    assert result.success, result.message
    traj = result.trajectory
    ends = traj.evaluate([0.0, traj.duration])
    assert np.allclose(np.r_[ends.v.ravel(), ends.a.ravel()], 0, atol=1e-9)
    assert np.all(in_static_workspace(prob.robot, ends.p, prob.robot.limits.tension[0]))
    # independent re-check on a finer grid than the export rate
    s = traj.sample(3000.0)
    assert verify(prob.robot, s.t, s.p, s.a, v=s.v, jerk=s.j).feasible


def test_the_paper_experiment_leaves_the_sew_far():
    prob = load_problem("problems/circle_sec7.yaml")
    from planner.robot.workspace import sew_inradius
    assert np.linalg.norm(prob.motion.u) >= 2.5 * sew_inradius(prob.robot)
    result = solve(prob)
    s = result.trajectory.sample(100.0)
    outside = ~in_static_workspace(prob.robot, s.p)
    assert outside.mean() > 0.3
    assert result.details.motion.frequency_rad_s == pytest.approx(
        special_frequency(prob.robot, prob.motion.center))


def test_frequency_outside_the_band_is_refused_with_the_band():
    robot = Robot.from_yaml(SEC7)
    spec = PeriodicSpec(type="periodic", center=[0, 0, -1.2], u=[0.6, 0, 0], v=[0, 0.6, 0],
                        frequency=4.0)
    result = plan_periodic(robot, spec)
    assert not result.success and result.trajectory is None
    assert "4 rad/s is infeasible" in result.message and "feasible band" in result.message


def test_centre_outside_the_sew_is_refused():
    robot = Robot.from_yaml(SEC7)
    spec = PeriodicSpec(type="periodic", center=[0.5, 0, -1.2], u=[0.2, 0, 0], v=[0, 0.2, 0],
                        frequency=3.0)
    result = plan_periodic(robot, spec)
    assert not result.success
    assert "static workspace" in result.message or "infeasible" in result.message


def test_lead_in_from_home_and_back(tmp_path):
    text = open("problems/circle_sec7.yaml").read().replace("  # rate: 1000 ",
                                                            "  lead_in: true\n  rate: 1000 ")
    path = tmp_path / "lead.yaml"
    path.write_text(text)
    prob = load_problem(path)
    assert prob.output.lead_in
    result = solve(prob)
    assert result.success, result.message
    ends = result.trajectory.evaluate([0.0, result.trajectory.duration])
    assert np.allclose(ends.p, prob.robot.home, atol=1e-9)
    assert len(result.details.lead_in_s) == 2
