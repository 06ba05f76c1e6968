"""Forward simulation on elastic cables: tracking, slack, energy, equilibrium,
the rigid-body limit, and closed-form checks of the model.

Whole file: ~20 s on a 2-core x86_64 machine (the plan below is 15 s of
motion, simulated once for six parameter sets in one vectorised batch).
"""

import copy

import numpy as np
import pytest

import planner
from planner import Trajectory, export_csv, load_problem, read_csv
from planner.export.export import csv_columns
from planner.motions.periodic import Ellipse
from planner.motions.transitions import SwingEllipse
from planner.problem.problem import problem_from_dict
from planner.robot.robot import DEFAULT_STIFFNESS as DEFAULT_EA, plate_inertia
from planner.simulate import (Case, SimResult, plot_sensitivity,
                              plot_simulation, quat_to_matrix, roll_pitch_yaw, simulate,
                              simulate_cases, simulate_csv, tilt_sensitivity)
from planner.simulate.kernel import integrate
from planner.simulate.model import Model
from planner.simulate.rotation import quat_exp
from planner.files.yamlio import load_yaml

PROBLEM = "problems/circle_sec7.yaml"

#: Tilt bound of the nominal robot (zero CoM offset, no length error), rad:
#: the layout is symmetric, so only rounding can rotate it.
NOMINAL_TILT = 1e-12
#: Tilt bound with a 20 mm CoM offset and 100 kN cables, rad (measured
#: 3.5e-6 on the paper's experiment; the rigid-cable robot cannot rotate).
OFFSET_TILT = 1e-5


@pytest.fixture(scope="module")
def robot():
    return load_problem(PROBLEM).robot


@pytest.fixture(scope="module")
def plan_csv(tmp_path_factory):
    """The paper's experiment with one full cycle (15.4 s), planned and
    exported by the toolkit: feasible with rigid cables."""
    import os
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    data = copy.deepcopy(load_yaml(os.path.join(root, PROBLEM)).data)
    data["motion"]["cycles"] = 1
    problem = problem_from_dict(data)
    result = planner.solve(problem)
    assert result.success, result.message
    path = tmp_path_factory.mktemp("sim") / "circle_1cycle.csv"
    report = export_csv(problem.robot, result.trajectory, path, rate=1000.0)
    assert report.feasible
    return path


LAG = 0.02


@pytest.fixture(scope="module")
def batch(robot, plan_csv):
    """One vectorised run of the plan for several parameter sets."""
    rows = read_csv(plan_csv)
    cases = {"nominal": Case.of(robot),
             "x5": Case.of(robot, com_offset=(0.005, 0, 0)),
             "x10": Case.of(robot, com_offset=(0.010, 0, 0)),
             "x20": Case.of(robot, com_offset=(0.020, 0, 0)),
             "z10": Case.of(robot, com_offset=(0, 0, 0.010)),
             "lag": Case.of(robot, lag=LAG)}
    results = simulate_cases(robot, rows, list(cases.values()))
    return rows, dict(zip(cases, results))


def rest_rows(robot, duration, p0=(0.0, 0.0, -1.2), rate=1000.0):
    """CSV columns of the platform held still at p0."""
    p0 = np.asarray(p0, dtype=float)

    def hold(t):
        z = np.zeros((len(t), 3))
        return np.tile(p0, (len(t), 1)), z, z, z

    return csv_columns(robot, Trajectory(duration, hold).sample(rate))


# ------------------------------------------------------------ tracking
def test_feasible_plan_tracks_within_tolerance(batch):
    rows, res = batch
    r = res["nominal"]
    assert isinstance(r, SimResult)
    assert r.ok, r.message
    assert r.slack == []
    assert "tracked the plan" in r.message
    # Cable stretch changes with tension (tens of N over ~80 kN/m): 0.1 mm.
    assert r.max_error < 1e-3 < r.tolerance
    assert r.max_tilt < NOMINAL_TILT
    # The elastic tensions follow the rigid-cable ones the planner computed.
    assert np.max(np.abs(r.tensions - r.tensions_plan)) < 0.05
    assert r.min_tension.min() > 0
    np.testing.assert_allclose(r.p_plan[:, 0], rows["x"])


def test_simulate_csv_is_the_same_run(robot, plan_csv, batch):
    """The file entry point agrees with the batch (first 3 s, via dt)."""
    rows, res = batch
    short = {k: v[:3001] for k, v in rows.items()}
    one = simulate(robot, short, com_offset=(0.01, 0, 0))
    np.testing.assert_allclose(one.p, res["x10"].p[:3001], atol=1e-12)
    np.testing.assert_allclose(one.tensions, res["x10"].tensions[:3001], atol=1e-9)
    whole = simulate_csv(PROBLEM, plan_csv, tolerance=0.005, dt=1e-3)
    assert whole.ok and whole.tolerance == 0.005 and whole.settings["dt"] == 1e-3


def test_step_convergence(robot, batch):
    """Halving and thirding the default step (0.5 ms here) moves the
    result by less than a micrometre and a millinewton."""
    rows, res = batch
    short = {k: v[:3001] for k, v in rows.items()}
    coarse = simulate(robot, short, com_offset=(0.01, 0, 0.01),
                      length_error=(0.001, -0.001, 0, 0, 0, 0))
    fine = simulate(robot, short, com_offset=(0.01, 0, 0.01),
                    length_error=(0.001, -0.001, 0, 0, 0, 0), dt=coarse.settings["dt"] / 3)
    assert coarse.settings["omega_bound"] * coarse.settings["dt"] <= 0.5 + 1e-12
    assert np.max(np.abs(coarse.p - fine.p)) < 1e-6
    assert np.max(np.abs(coarse.tensions - fine.tensions)) < 1e-3
    assert np.max(np.abs(coarse.tilt - fine.tilt)) < 1e-7


@pytest.mark.parametrize("zeta", [1.0, 2.0])
def test_the_step_follows_the_damping(robot, batch, zeta):
    """A heavily damped robot: the default step keeps 2 zeta_max omega_max dt
    <= 0.5 (before, at zeta 1 the 0.5 ms step reported a slack cable that a
    step four times shorter does not see) and agrees with dt / 4 to 2 mN."""
    from planner.simulate.stream import DAMPING_STEP_FACTOR
    rows, _ = batch
    short = {k: v[:1501] for k, v in rows.items()}
    coarse = simulate(robot, short, damping=zeta)
    st = coarse.settings
    assert st["beta"] * st["omega_bound"] ** 2 * st["dt"] <= DAMPING_STEP_FACTOR + 1e-12
    fine = simulate(robot, short, damping=zeta, dt=st["dt"] / 4)
    assert abs(coarse.summary()["min_tension"] - fine.summary()["min_tension"]) < 2e-3
    assert np.max(np.abs(coarse.tensions - fine.tensions)) < 2e-2


def test_winch_lag_makes_the_platform_trail_the_plan(batch):
    """A first-order lag T of the winches is a delay T at these slow
    frequencies (w T = 0.06): the platform trails by ~T |v|."""
    rows, res = batch
    r = res["lag"]
    assert not r.ok and "left the plan" in r.message
    speed = np.linalg.norm(np.column_stack([rows["vx"], rows["vy"], rows["vz"]]), axis=1)
    steady = speed > 0.9 * speed.max()
    ratio = r.error[steady] / (LAG * speed[steady])
    assert 0.9 < ratio.min() and ratio.max() < 1.1
    assert r.slack == []


# ------------------------------------------------------------ slack
def test_a_motion_whose_cables_go_slack_is_caught(robot, tmp_path):
    """The circle at 4 rad/s (feasible band 2.40 .. 3.22 rad/s) with a
    one-cycle swing-up: the rigid-cable tensions go negative, so a cable
    must go slack, at about the time the rigid model says."""
    swing = SwingEllipse(Ellipse.of((0, 0, -1.2), (0.6, 0, 0), (0, 0.6, 0)), 4.0, 1, 1, 1)
    path = tmp_path / "fast.csv"
    report = export_csv(robot, swing, path, rate=1000.0, force=True)
    assert not report.feasible
    rows = read_csv(path)
    tau = np.column_stack([rows[f"tau_{i}"] for i in range(1, 7)])
    first = np.flatnonzero(tau.min(axis=1) < 0)[0]
    r = simulate_csv(PROBLEM, path)
    assert not r.ok
    assert r.slack and r.message.startswith(f"cable {r.slack[0].cable} went slack at t = ")
    assert abs(r.slack[0].start - rows["t"][first]) < 0.05
    assert r.slack[0].cable in set(np.flatnonzero(tau[first] < 0.05) + 1)
    assert r.min_tension.min() == 0.0


# ------------------------------------------------------------ energy, equilibrium
def test_energy_is_conserved_without_damping(robot):
    """Fixed winches, damping off, the hanging platform oscillating in all
    six modes (cables stay taut) for 10 s: the energy error oscillates
    within 3 % of the oscillation energy and does not drift (< 0.1 %)."""
    rows = rest_rows(robot, 10.0)
    v0, w0 = np.array([0.002, 0.0015, 0.004]), np.array([0.002, 0.0015, 0.003])
    r = simulate(robot, rows, damping=0.0, initial_velocity=v0, initial_angular_velocity=w0)
    assert r.slack == [] and r.min_tension.min() > 0.5
    inertia = plate_inertia(robot.platform, robot.mass)
    e_osc = 0.5 * robot.mass * v0 @ v0 + 0.5 * w0 @ inertia @ w0
    assert np.max(np.abs(r.energy - r.energy[0])) < 0.03 * e_osc
    drift = r.energy[-1000:].mean() - r.energy[:1000].mean()
    assert abs(drift) < 1e-3 * e_osc
    # Damping on: the same oscillation loses most of its energy in 10 s.
    damped = simulate(robot, rows, initial_velocity=v0, initial_angular_velocity=w0)
    assert damped.energy[0] - damped.energy[-1] > 0.5 * e_osc


def test_rest_is_a_static_equilibrium(robot):
    """Nothing moves: the platform stays put at the CSV's tensions."""
    r = simulate(robot, rest_rows(robot, 2.0))
    assert r.ok
    assert r.max_error < 1e-9
    assert r.max_rotation < 1e-12
    assert np.max(np.abs(r.tensions - r.tensions_plan)) < 1e-6
    assert np.max(np.abs(r.angular_velocity)) < 1e-9
    assert r.settings["start_residual"] < 1e-9


def test_bounce_frequency_matches_the_cable_stiffness(robot):
    """Vertical free oscillation at sqrt(K_zz / m), K_zz from the cable law
    (each cable (EA + T) / L along itself, T / L across), up to the
    integrator's known phase error."""
    p0 = np.array([0.0, 0.0, -1.2])
    rows = rest_rows(robot, 1.0, p0)
    r = simulate(robot, rows, damping=0.0, initial_velocity=(0, 0, 0.005))
    z = r.p[:, 2] - p0[2]
    up = np.flatnonzero((z[:-1] < 0) & (z[1:] >= 0))
    crossings = r.t[up] - z[up] * (r.t[up + 1] - r.t[up]) / (z[up + 1] - z[up])
    measured = 2 * np.pi * (len(crossings) - 1) / (crossings[-1] - crossings[0])
    u = robot.astar[np.arange(6) // 2] - p0
    length = np.linalg.norm(u, axis=1)
    cz2 = (u[:, 2] / length) ** 2
    tau = np.array([rows[f"tau_{i}"][0] for i in range(1, 7)])
    k_zz = np.sum((DEFAULT_EA + tau) / length * cz2 + tau / length * (1 - cz2))
    expected = np.sqrt(k_zz / robot.mass)
    # Velocity Verlet runs a mode of frequency w at (2 / dt) asin(w dt / 2):
    # +0.2 % at the default step here (w dt = 0.23).
    dt = r.settings["dt"]
    assert measured == pytest.approx(2 / dt * np.arcsin(expected * dt / 2), rel=1e-4)
    assert measured == pytest.approx(expected, rel=3e-3)
    assert r.settings["omega_axial"] == pytest.approx(expected, rel=1e-4)


# ------------------------------------------------------------ attitude
def test_translational_without_errors_and_tilt_grows_with_the_offset(batch):
    rows, res = batch
    assert res["nominal"].max_tilt < NOMINAL_TILT
    assert np.max(np.abs(res["nominal"].rpy)) < NOMINAL_TILT
    tilts = [res[k].max_tilt for k in ("x5", "x10", "x20")]
    assert 1e-8 < tilts[0] < tilts[1] < tilts[2] < OFFSET_TILT
    # Elastic and small: the tilt is linear in the offset.
    assert tilts[2] / tilts[1] == pytest.approx(2.0, rel=0.05)
    assert tilts[1] / tilts[0] == pytest.approx(2.0, rel=0.05)
    assert 1e-8 < res["z10"].max_tilt < OFFSET_TILT
    # An offset along x moves tension between the cables of pairs 34, 56.
    assert res["x20"].min_tension.min() < res["nominal"].min_tension.min()
    # The reported P is the point the b_i hang from, not the CoM.
    assert res["x20"].max_error < 1e-3


def test_length_mismatch_tilt_matches_rigid_forward_kinematics(robot):
    """At rest with a mismatch e in pair 12, the pose is where the six
    (nearly rigid) cables have their lengths: an independent 6-length
    forward-kinematics solve gives the same rotation."""
    from scipy.optimize import least_squares
    e = 0.004
    error = np.array([e / 2, -e / 2, 0, 0, 0, 0])
    rows = rest_rows(robot, 0.05)
    r = simulate(robot, rows, length_error=error)
    p0 = np.array([rows["x"][0], rows["y"][0], rows["z"][0]])
    tau = np.array([rows[f"tau_{i}"][0] for i in range(1, 7)])
    rho = np.linalg.norm(robot.astar - p0, axis=1)[np.arange(6) // 2]
    # Loaded lengths: the nominal ones plus the error, stretched about equally.
    target = rho + error * (1 + tau / DEFAULT_EA)

    def lengths(z):
        rot = quat_to_matrix(quat_exp(z[3:]))
        return np.linalg.norm(robot.frame - z[:3] - robot.platform @ rot.T, axis=1) - target

    z = least_squares(lengths, np.r_[p0, 0, 0, 0], xtol=1e-15, ftol=1e-15).x
    angle_fk = 2 * np.arccos(min(1.0, abs(quat_exp(z[3:])[0])))
    angle_sim = 2 * np.arccos(min(1.0, abs(r.quaternion[0, 0])))
    assert angle_sim == pytest.approx(angle_fk, rel=0.02)
    assert np.degrees(angle_sim) > 0.05          # ~e / platform size: visible


def test_free_tumbling_body_conserves_momentum(robot):
    """All cables slack (unstretched lengths far too long): free fall with an
    asymmetric inertia spinning near its intermediate axis.  Verlet is exact
    for constant gravity; the world angular momentum R I w and the rotational
    energy stay constant to the integrator's accuracy (the gyroscopic term
    w x I w and the body-rate attitude update are both needed for that)."""
    inertia = np.diag([0.3, 0.5, 0.7])
    model = Model(robot, [Case.of(robot, inertia=inertia)])
    dt, n = 5e-4, 4000
    l0 = np.full((n + 1, 1, 6), 100.0)
    w0 = np.array([0.5, 3.0, 0.5])
    x, q, nu, tension = integrate(model, np.array([[0, 0, -1.2]]), np.array([[1.0, 0, 0, 0]]),
                                   np.r_[0, 0, 0, w0][None], l0, np.zeros_like(l0), dt, 1)
    assert np.all(tension == 0)
    t = np.arange(n + 1) * dt
    np.testing.assert_allclose(x[:, 0, 2], -1.2 - 0.5 * robot.gravity * t ** 2, atol=1e-12)
    w = nu[:, 0, 3:]
    momentum = np.einsum("nij,jk,nk->ni", quat_to_matrix(q[:, 0]), inertia, w)
    drift = np.linalg.norm(momentum - momentum[0], axis=1)
    assert np.max(drift) < 1e-6 * np.linalg.norm(momentum[0])
    energy = 0.5 * np.einsum("ni,ij,nj->n", w, inertia, w)
    assert np.max(np.abs(energy - energy[0])) < 1e-5 * energy[0]
    # Near the unstable intermediate axis the body rates really change.
    assert np.min(w[:, 1]) < 2.7


def test_roll_pitch_yaw_convention():
    for roll, pitch, yaw in ((0.1, -0.2, 0.3), (-0.4, 0.05, -2.0)):
        cr, sr, cp, sp, cy, sy = (np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch),
                                  np.cos(yaw), np.sin(yaw))
        rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
        ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
        rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
        from scipy.spatial.transform import Rotation
        q_xyzw = Rotation.from_matrix(rz @ ry @ rx).as_quat()
        q = np.r_[q_xyzw[3], q_xyzw[:3]]
        np.testing.assert_allclose(quat_to_matrix(q), rz @ ry @ rx, atol=1e-12)
        np.testing.assert_allclose(roll_pitch_yaw(q), [roll, pitch, yaw], atol=1e-12)


# ------------------------------------------------------------ inputs, outputs
def test_bad_inputs_are_refused(robot, batch):
    rows, _ = batch
    other = planner.Robot(*planner.triangle_hexagon_layout(1.2, 0.7), mass=2.0)
    with pytest.raises(ValueError, match="another robot"):
        simulate(other, {k: v[:100] for k, v in rows.items()})
    short = {k: v[:100] for k, v in rows.items()}
    with pytest.raises(ValueError, match="stiffness"):
        simulate(robot, short, stiffness=-1.0)
    with pytest.raises(ValueError, match="length_error"):
        simulate(robot, short, length_error=(0.001, 0.0))
    # Every cable 50 mm too long: the platform hangs lower (and off the plan).
    low = simulate(robot, short, length_error=np.full(6, 0.05))
    assert low.p[0, 2] < rows["z"][0] - 0.04 and not low.ok
    with pytest.raises(ValueError, match="too long"):
        simulate(robot, short, stiffness=1e8, dt=1e-3)
    np.testing.assert_allclose(np.diag(plate_inertia(robot.platform, robot.mass)),
                               [5 * 2.0 * 0.81 / 24, 5 * 2.0 * 0.81 / 24, 5 * 2.0 * 0.81 / 12])


def test_plots_and_sensitivity(robot, batch, tmp_path):
    rows, res = batch
    path = tmp_path / "sim.png"
    plot_simulation(res["x20"], path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    short = {k: v[:4001] for k, v in rows.items()}
    sens = tilt_sensitivity(robot, short, com_offsets=(0.01, 0.02), mismatches=(0.002, 0.004))
    kinds = [(r["kind"], r["value"]) for r in sens.rows]
    assert kinds == [("none", 0.0), ("com_x", 0.01), ("com_x", 0.02), ("com_z", 0.01),
                     ("com_z", 0.02), ("mismatch_12", 0.002), ("mismatch_12", 0.004)]
    mis = [r["max_tilt"] for r in sens.select("mismatch_12")]
    assert mis[0] < NOMINAL_TILT < mis[1] < mis[2]
    assert "| length mismatch in pair 12 | 4 |" in sens.markdown()
    plot_sensitivity(sens, tmp_path / "sens.png")
    assert (tmp_path / "sens.png").stat().st_size > 10_000
