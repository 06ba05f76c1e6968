"""Elastic cables: tension rates, the stretch fed forward, smoothing, the gate."""

import copy
import dataclasses
import json

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import planner
from planner.robot.elastic import (axial_frequency, command, damping_time, home_command, home_state,
                             smoothing_width, stretch, tension_rates)
from planner import InfeasibleError
from planner.export.export import csv_columns, export_csv
from planner.simulate.gate import elastic_gate
from planner.motions.transitions import RuckigMove
from planner.robot.robot import PAIR_NAMES
from planner.simulate import simulate
from planner.optimize.smoothing import NODES, PANELS, smooth
from planner.optimize.transcription import JerkTrajectory, flow, node_times
from planner.solve import playable, solve
from planner.feasibility.trajectory import Trajectory
from planner.robot.uncertainty import Uncertainty
from planner.robot.winch import cable_rates, home_lengths

SEC7 = "problems/p2p_single_sec7.yaml"
GENERAL = "problems/p2p_general.yaml"


@pytest.fixture(scope="module")
def single(quick_solved):
    """The p2p_single plan: the problem, the rigid plan and the smoothed one
    (planned once for the run: conftest)."""
    prob = planner.load_problem(SEC7)
    from planner.motions.point_to_point import plan_point_to_point
    rigid = plan_point_to_point(prob.robot, prob.motion, prob.output.rate)
    return prob, rigid, quick_solved


def _geometric(robot, samples):
    """Columns whose drums follow the geometric lengths (no stretch fed forward)."""
    return _geometric_drums(robot, csv_columns(robot, samples))


def _geometric_drums(robot, cols):
    """``cols`` with the drum and motor columns on the geometric lengths."""
    p = np.column_stack([cols[c] for c in ("x", "y", "z")])
    v = np.column_stack([cols[c] for c in ("vx", "vy", "vz")])
    rho, rho_d, _, _ = cable_rates(robot, p, v)
    r_eff, gear = robot.winch.effective_radius, robot.winch.gear_ratio
    for k, name in enumerate(PAIR_NAMES):
        cols[f"theta_{name}"] = (rho[:, k] - home_lengths(robot)[k]) / r_eff
        cols[f"omega_{name}"] = rho_d[:, k] / r_eff
        cols[f"motor_angle_{name}"] = gear * cols[f"theta_{name}"]
        cols[f"motor_speed_{name}"] = gear * cols[f"omega_{name}"]
    return cols


@pytest.mark.parametrize("path", [SEC7, GENERAL])
def test_tension_rates_match_finite_differences(path):
    robot = planner.load_problem(path).robot
    move = RuckigMove(robot.home, robot.home + np.array([0.1, -0.05, 0.02]), 0.5, 2.5, 25.0)
    traj = smooth(move, 0.02)
    t = np.linspace(0.01, traj.duration - 0.01, 40)
    s = traj.evaluate(t)
    rate = tension_rates(robot, s.p, s.v, s.a, s.j)
    h = 1e-5
    hi, lo = traj.evaluate(t + h), traj.evaluate(t - h)
    fd = (robot.cable_tensions(hi.p, hi.a) - robot.cable_tensions(lo.p, lo.a)) / (2 * h)
    assert np.abs(rate).max() > 1.0
    np.testing.assert_allclose(rate, fd, atol=1e-4 * np.abs(rate).max())


def test_home_assembly_is_a_static_equilibrium():
    robot = planner.load_problem(GENERAL).robot
    rho, tau, l0 = home_state(robot)
    ea = robot.elasticity.stiffness
    # EA (L - L0) / L0 gives back the static tensions at home.
    np.testing.assert_allclose(ea * (np.repeat(rho, 2) - l0) / l0, tau, rtol=1e-9)
    np.testing.assert_allclose(home_command(robot),
                               rho - 0.5 * (stretch(robot, rho[None], tau[None])[0, 0::2]
                                            + stretch(robot, rho[None], tau[None])[0, 1::2]))


def test_axial_frequency_and_smoothing_width():
    robot = planner.load_problem(SEC7).robot
    w = axial_frequency(robot)
    # k_zz = sum EA / L0 uz^2 computed directly from the cables.
    p = robot.home
    u = robot.frame - (p + robot.platform)
    length = np.linalg.norm(u, axis=1)
    l0 = home_state(robot)[2]
    kzz = np.sum(robot.elasticity.stiffness / l0 * (u[:, 2] / length) ** 2)
    assert w == pytest.approx(np.sqrt(kzz / robot.mass), rel=1e-12)
    assert smoothing_width(robot) == pytest.approx(4 * np.pi / w)
    assert damping_time(robot) == pytest.approx(2 * robot.elasticity.damping / w)


def test_lateral_frequency_is_the_simulators_slowest_sideways_mode():
    """At the SEW centre of the Sec. 7 robot, the 6-DOF linearisation of the
    simulator (rotations and the tensions' stiffness included) has the two
    sideways modes at the frequency of the axial stiffness's smallest
    eigenvalue; beyond the SEW that stiffness is far softer sideways."""
    from planner.robot.elastic import lateral_frequency, stiffness
    from planner.simulate.case import Case
    from planner.simulate.model import Model, equilibrium, modes
    robot = planner.load_problem(SEC7).robot
    p = np.array([0.0, 0.0, -1.2])
    rho = np.linalg.norm(robot.astar - p, axis=1)
    tau = robot.cable_tensions(p[None], np.zeros((1, 3)))[0]
    l0 = np.repeat(rho, 2) / (1.0 + tau / stiffness(robot))
    model = Model(robot, [Case.of(robot)])
    x, q, _ = equilibrium(model, 0, p, l0)
    freq, _ = modes(model, 0, x, q, l0)
    assert np.allclose(x, p, atol=1e-9)
    assert freq[:2] == pytest.approx([lateral_frequency(robot, p)] * 2, rel=1e-3)
    out = lateral_frequency(robot, [0.7, 0.0, -1.2])
    assert out < 0.7 * lateral_frequency(robot, p) and out < 0.2 * axial_frequency(robot)


def test_smoothing_keeps_rest_ends_and_makes_jerk_continuous():
    robot = planner.load_problem(SEC7).robot
    move = RuckigMove(robot.home, robot.home + np.array([0.2, 0.1, 0.0]), 0.5, 2.5, 25.0)
    width = 0.03
    traj = smooth(move, width)
    assert traj.duration == pytest.approx(move.duration + width)
    ends = traj.evaluate([0.0, traj.duration])
    assert np.abs(ends.v).max() < 1e-12 and np.abs(ends.a).max() < 1e-9
    np.testing.assert_allclose(ends.p, move.evaluate([0.0, move.duration]).p, atol=1e-12)
    # Consistent derivatives: finite differences of p, v, a give v, a, j.
    t = np.linspace(0.0, traj.duration, 301)
    h = 1e-5
    s, hi, lo = traj.evaluate(t), traj.evaluate(t + h), traj.evaluate(t - h)
    for f, d, scale in (("p", "v", 1.0), ("v", "a", 1.0), ("a", "j", 1.0)):
        fd = (getattr(hi, f) - getattr(lo, f)) / (2 * h)
        err = np.abs(fd - getattr(s, d)).max()
        assert err < 1e-4 * max(scale, np.abs(getattr(s, d)).max()), (f, d, err)
    # The jerk of the Ruckig move jumps; the smoothed one moves by at most
    # max snap * dt between samples, max snap <= 2 max|jerk| / h.
    dt = 1e-4
    j = traj.evaluate(np.arange(0.0, traj.duration, dt)).j
    jmax = np.abs(move.evaluate(np.arange(0.0, move.duration, dt)).j).max()
    assert np.abs(np.diff(j, axis=0)).max() <= 2 * jmax / (width / 2) * dt * 1.01
    assert np.abs(np.diff(move.evaluate(np.arange(0.0, move.duration, dt)).j, axis=0)).max() \
        > 10 * np.abs(np.diff(j, axis=0)).max()


def test_a_long_smoothed_evaluation_runs_in_chunks_with_the_same_numbers(monkeypatch):
    """Many samples are evaluated CHUNK at a time (flat memory): the same
    numbers as one evaluation of them all."""
    import planner.optimize.smoothing as smoothing
    robot = planner.load_problem(SEC7).robot
    move = RuckigMove(robot.home, robot.home + np.array([0.2, 0.1, 0.0]), 0.5, 2.5, 25.0)
    traj = smooth(move, 0.03)
    t = np.linspace(0.0, traj.duration, 1001)
    whole = traj.evaluate(t)
    monkeypatch.setattr(smoothing, "CHUNK", 64)
    parts = traj.evaluate(t)
    for name in "pvaj":
        assert np.array_equal(getattr(parts, name), getattr(whole, name))


def _random_jerk_motion(seed=5):
    """A motion of 80 random jerks (std 20 m/s^3) over 1.5 s, from rest at (0.1, 0, -1.2)."""
    rng = np.random.default_rng(seed)
    times = node_times([0.6, 0.9], 40)
    states = [np.concatenate([[0.1, 0.0, -1.2], np.zeros(6)])]
    jerks = rng.normal(0.0, 20.0, (80, 3))
    for k, jk in enumerate(jerks):
        states.append(np.concatenate(flow(states[-1], jk, times[k + 1] - times[k])))
    return JerkTrajectory(times, np.array(states), jerks)


def _assert_antiderivatives(motion, t, first, second, past, samples, whole):
    """``motion.integrals`` at ``t``: zero at 0 and before; central
    differences give p - p(0) (to ``first``, m) and P1 (to ``second``, m s);
    P1 ``past`` s after the end is a trapezoid rule of ``samples`` points
    (to ``whole``, m s)."""
    p0 = motion.positions(np.zeros(1))[0]
    p1, p2 = motion.integrals(t)
    assert np.all(p1[t <= 0] == 0.0) and np.all(p2[t <= 0] == 0.0)
    d = 1e-5
    hi, lo = motion.integrals(t + d), motion.integrals(t - d)
    assert np.abs((hi[0] - lo[0]) / (2 * d) - (motion.positions(t) - p0)).max() < first
    assert np.abs((hi[1] - lo[1]) / (2 * d) - p1).max() < second
    fine = np.linspace(0.0, motion.duration + past, samples)
    q = motion.positions(fine) - p0
    trapz = np.sum(0.5 * (q[1:] + q[:-1]) * np.diff(fine)[:, None], axis=0)
    assert np.abs(motion.integrals([motion.duration + past])[0][0] - trapz).max() < whole


def test_the_antiderivatives_of_a_jerk_motion_match_its_quadrature():
    """JerkTrajectory.integrals: zero at 0 and before, derivatives p - p(0)
    and P1 (central differences), and the integral of p - p(0) over the
    motion and past its end against a fine trapezoid rule."""
    base = _random_jerk_motion()
    _assert_antiderivatives(base, np.linspace(-0.2, base.duration + 0.3, 777), 1e-8, 1e-9,
                            0.3, 400001, 1e-8)


def test_a_smoothed_jerk_motion_is_its_exact_convolution():
    """Of a piecewise-constant-jerk base, the smoothed p and v come from its
    antiderivatives in closed form: the limit of the Gauss-Legendre
    quadrature that any other base gets (the 8 panels off by up to 1e-6 m
    and 1e-4 m/s on this motion, 256 panels by less than 1e-9 m and 1e-7
    m/s); a and j are the same second differences either way; the smoothed
    p, v, a are the integrals of v, a, j."""
    import planner.optimize.smoothing as smoothing
    base = _random_jerk_motion()
    traj = smooth(base, 0.025)
    t = np.linspace(-0.01, traj.duration + 0.01, 1501)
    exact = traj.evaluate(t)

    class Opaque(Trajectory):
        """The same motion, not known to be of piecewise-constant jerk."""
        def __init__(self):
            super().__init__(base.duration, base._eval)

    for panels, (pos, vel) in ((PANELS, (1e-5, 1e-3)), (256, (1e-9, 1e-6))):
        smoothing.PANELS = panels
        try:
            quad = smooth(Opaque(), 0.025).evaluate(t)
        finally:
            smoothing.PANELS = PANELS
        assert np.abs(quad.p - exact.p).max() < pos
        assert np.abs(quad.v - exact.v).max() < vel
        assert np.abs(quad.a - exact.a).max() < 1e-9
        assert np.abs(quad.j - exact.j).max() < 1e-9
    assert np.abs(smooth(Opaque(), 0.025).evaluate(t).p - exact.p).max() > 1e-8  # not the same
    d = 1e-6
    hi, lo = traj.evaluate(t + d), traj.evaluate(t - d)
    for f, g in (("p", "v"), ("v", "a"), ("a", "j")):
        fd = (getattr(hi, f) - getattr(lo, f)) / (2 * d)
        scale = max(1.0, np.abs(getattr(exact, g)).max())
        assert np.abs(fd - getattr(exact, g)).max() < 1e-5 * scale


def test_an_online_run_of_jerk_motions_is_convolved_exactly():
    """A RunMotion of three legs of random jerks, each taking over the one
    before at a time inside it: its antiderivatives (sums of the legs')
    differentiate to p - p(0) and P1 and match a fine trapezoid rule, and
    its smoothed p and v are the limit of the quadrature (the error falls
    as the panels squared); a run with a leg of another kind is not closed
    form and gets the quadrature."""
    import planner.optimize.smoothing as smoothing
    from planner.online.run import RunMotion
    legs = [_random_jerk_motion(1)]
    for seed, at in ((2, 0.7), (3, 0.5)):
        s = legs[-1].evaluate([at])
        nxt = _random_jerk_motion(seed)
        states = nxt.states.copy()
        states[0] = np.concatenate([s.p[0], s.v[0], s.a[0]])
        for k, jk in enumerate(nxt.jerks):
            states[k + 1] = np.concatenate(flow(states[k], jk, nxt.times[k + 1] - nxt.times[k]))
        legs.append(JerkTrajectory(nxt.times, states, nxt.jerks))
    run = RunMotion([0.0, 0.7, 1.2], legs)
    assert run.has_integrals
    t = np.linspace(-0.3, run.duration + 0.5, 1001)
    _assert_antiderivatives(run, t, 1e-8, 1e-8, 0.5, 1_000_001, 1e-9)
    exact = smooth(run, 0.08).evaluate(t)
    errors = []
    for panels in (32, 512):
        smoothing.PANELS = panels
        try:
            plain = RunMotion([0.0, 0.7, 1.2], legs)
            plain.has_integrals = False
            quad = smooth(plain, 0.08).evaluate(t)
        finally:
            smoothing.PANELS = PANELS
        errors.append((np.abs(quad.p - exact.p).max(), np.abs(quad.v - exact.v).max()))
        assert np.abs(quad.a - exact.a).max() < 1e-9 and np.abs(quad.j - exact.j).max() < 1e-9
    assert errors[1][0] < 1e-8 and errors[1][1] < 2e-7
    assert errors[1][0] < errors[0][0] / 100 and errors[1][1] < errors[0][1] / 100
    mixed = RunMotion([0.0, 0.7], [legs[0], RuckigMove(legs[0].evaluate([0.7]).p[0],
                                                        legs[0].evaluate([0.7]).p[0], 0.5,
                                                        2.5, 25.0)])
    assert not mixed.has_integrals


def test_rows_of_the_kept_check_sample_are_not_evaluated_again():
    """After the check's 2 kHz sample, the export's 1 kHz rows come from it
    (at most the row past the end is evaluated anew), with the numbers of
    a fresh evaluation; times off the sample, and outside the motion, too."""
    robot = planner.load_problem(SEC7).robot
    move = RuckigMove(robot.home, robot.home + np.array([0.2, 0.1, 0.0]), 0.5, 2.5, 25.0)
    traj, fresh = smooth(move, 0.0301), smooth(move, 0.0301)
    traj.sample(2000.0)
    evaluated = []
    base = traj.base.evaluate
    traj.base.evaluate = lambda t: evaluated.append(len(t)) or base(t)
    rows = traj.sample(1000.0)
    assert sum(evaluated) <= 2 * PANELS * NODES + 3
    t = np.concatenate([np.linspace(-0.1, traj.duration + 0.1, 333), rows.t[::7]])
    for got, want in ((rows, fresh.sample(1000.0)), (traj.evaluate(t), fresh.evaluate(t))):
        for name in "tpvaj":
            assert np.array_equal(getattr(got, name), getattr(want, name))


def test_the_plan_is_an_exact_motion_of_the_undamped_elastic_robot(single):
    prob, _, res = single
    undamped = copy.copy(prob.robot)
    undamped.elasticity = dataclasses.replace(prob.robot.elasticity, damping=0.0)
    samples = res.trajectory.sample(prob.output.rate)
    sim = simulate(undamped, csv_columns(undamped, samples))
    assert sim.max_error < 1e-5
    assert np.abs(sim.tensions - sim.tensions_plan).max() < 0.02
    # A robot whose damping is known (a range of one ratio) is fed its
    # damper's share: it tracks as well.
    known = copy.copy(prob.robot)
    known.uncertainty = Uncertainty(damping=(prob.robot.elasticity.damping,) * 2)
    damped = simulate(known, csv_columns(known, samples))
    assert damped.max_error < 1e-5
    assert np.abs(damped.tensions - damped.tensions_plan).max() < 0.02
    # Fed for the least of the default range (0), the same cables are off
    # by beta tau'.
    unfed = simulate(prob.robot, csv_columns(prob.robot, samples))
    assert np.abs(unfed.tensions - unfed.tensions_plan).max() > \
        3 * np.abs(damped.tensions - damped.tensions_plan).max()


def test_geometric_drums_go_slack_and_the_gate_says_where(single):
    prob, rigid, _ = single
    robot = prob.robot
    gate = elastic_gate(robot, _geometric(robot, rigid.trajectory.sample(1000.0)))
    assert not gate.ok
    assert "cable" in gate.message and "below half of tau_min" in gate.message
    assert gate.summary.low_tension_events > 0
    assert gate.summary.min_tension.value_N < 0.5 * robot.limits.tension[0]


def test_smoothed_plan_passes_the_gate_and_the_sidecar_says_so(single, tmp_path):
    prob, rigid, res = single
    assert res.success
    width = res.details.smoothing.width_s
    assert width >= smoothing_width(prob.robot)       # widened over the damping range
    unsmoothed = res.details.smoothing.unsmoothed_duration_s
    assert res.trajectory.duration == pytest.approx(unsmoothed + width)
    # the convolution moves the path by about a w^2 / 48 (the kernel's second
    # moment; a of the plan before smoothing, larger than that after)
    a = np.abs(res.trajectory.sample(prob.output.rate).a).max()
    assert res.details.smoothing.shift_m < 1.5 * a * width ** 2 / 48
    path = tmp_path / "p.csv"
    report = export_csv(prob.robot, res.trajectory, path, rate=prob.output.rate)
    side = json.loads((tmp_path / "p.csv.json").read_text())
    sim = side["simulation"]
    assert sim["ok"] and report.simulation["ok"]
    assert sim["min_tension"]["value_N"] >= 0.5 * prob.robot.limits.tension[0]
    assert sim["max_tracking_error"]["value_m"] <= 2e-3
    assert side["elasticity"]["stiffness"] == prob.robot.elasticity.stiffness.tolist()
    np.testing.assert_allclose(side["elasticity"]["home_unstretched_lengths"],
                               home_state(prob.robot)[2])


def test_export_refuses_what_the_gate_rejects_and_writes_nothing(single, tmp_path,
                                                                 monkeypatch):
    prob, _, res = single
    import planner.export.export as export
    monkeypatch.setattr(export, "csv_columns", lambda robot, samples:
                        _geometric(robot, samples))
    path = tmp_path / "p.csv"
    with pytest.raises(InfeasibleError, match="cable") as err:
        export_csv(prob.robot, res.trajectory, path, rate=prob.output.rate)
    assert err.value.gate is not None and not err.value.gate.ok and err.value.report is None
    assert list(tmp_path.iterdir()) == []
    export_csv(prob.robot, res.trajectory, path, rate=prob.output.rate, simulate=False)
    side = json.loads((tmp_path / "p.csv.json").read_text())
    assert side["simulation"]["skipped"] is True


def test_command_rates_are_the_derivatives_of_the_command(single):
    prob, _, res = single
    t = np.arange(0.0, res.trajectory.duration, 2e-4)
    s = res.trajectory.evaluate(t)
    cmd = command(prob.robot, s.p, s.v, s.a, s.j, t)
    for f, d in (("length", "rate"), ("rate", "acceleration")):
        fd = np.gradient(cmd[f], t, axis=0)
        err = np.abs(fd - cmd[d])[5:-5].max()
        assert err < 2e-3 * np.abs(cmd[d]).max(), (f, d, err)


def test_simulate_starts_from_a_moving_first_row(single):
    prob, _, res = single
    cols = csv_columns(prob.robot, res.trajectory.sample(prob.output.rate))
    k = 1200                                       # mid-swing
    moving = {name: col[k:] - (col[k] if name == "t" else 0.0) for name, col in cols.items()}
    assert np.abs(moving["vx"][0]) + np.abs(moving["vy"][0]) > 0.1
    sim = simulate(prob.robot, moving)
    assert sim.ok and sim.max_error < 1e-4
    assert sim.min_tension.min() > 0.5 * prob.robot.limits.tension[0]


@settings(max_examples=25, deadline=None)
@given(ea=st.floats(1e3, 1e7), tau=st.floats(0.0, 1e4), rho=st.floats(0.1, 10.0))
def test_unstretched_length_gives_back_the_tension(ea, tau, rho):
    robot = planner.load_problem(SEC7).robot
    object.__setattr__(robot.elasticity, "stiffness", np.full(6, ea))
    e = stretch(robot, np.full((1, 3), rho), np.full((1, 6), tau))[0]
    l0 = rho - e
    np.testing.assert_allclose(ea * (rho - l0) / l0, tau, rtol=1e-9, atol=1e-9)


def test_cli_plan_without_the_gate_says_so_and_check_refuses_geometric_drums(tmp_path):
    from click.testing import CliRunner
    from planner.cli import main
    from planner.export.export import ALL_COLUMNS, _write_table, read_csv
    # a robot whose damping is measured (the default range would reject the
    # unwidened plan that --no-simulate keeps)
    problem = tmp_path / "p.yaml"
    problem.write_text(open(SEC7).read() + "\nuncertainty:\n  damping: [0.05, 0.05]\n")
    csv = tmp_path / "p.csv"
    res = CliRunner().invoke(main, ["plan", str(problem), "-o", str(csv), "--no-simulate"])
    assert res.exit_code == 0, res.output
    assert "not simulated on elastic cables" in res.output
    side = json.loads((tmp_path / "p.csv.json").read_text())
    assert side["simulation"]["skipped"] is True
    res = CliRunner().invoke(main, ["check", str(problem), str(csv)])
    assert res.exit_code == 0, res.output
    assert "elastic simulation" in res.output
    # The same motion with drums on the geometric lengths: check rejects it.
    cols = _geometric_drums(planner.load_problem(SEC7).robot, read_csv(csv))
    bad = tmp_path / "geometric.csv"
    with open(bad, "w") as fh:
        _write_table(fh, ALL_COLUMNS, np.column_stack([cols[c] for c in ALL_COLUMNS]))
    res = CliRunner().invoke(main, ["check", str(problem), str(bad)])
    assert res.exit_code == 1
    assert "theta (drum) vs cable lengths" in res.output


def test_jerk_continuous_motions_are_not_smoothed_again(single):
    prob, _, res = single
    assert res.trajectory.jerk_continuous
    again = playable(prob.robot, res, prob.output.rate)
    assert again.trajectory is res.trajectory and again.success
    circle = solve(planner.load_problem("problems/circle_sec7.yaml"), simulate=False)
    assert circle.trajectory.jerk_continuous and circle.details.smoothing.width_s == 0.0
