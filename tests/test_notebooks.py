"""The library in a notebook (issue 13): figures returned, Result.plot,
callable trajectories, motions from numpy arrays, CSVs read back."""

import io

import numpy as np
import pytest
from matplotlib.figure import Figure

import planner
from planner.errors import InputError
from planner.feasibility.result import Result
from planner.feasibility.trajectory import Sampled

from test_plots import PNG, general

PROBLEM = "problems/circle_sec7.yaml"


def rest_to_rest(duration=0.6, d=(0.08, 0.04, -0.03), home=(0.0, 0.0, -0.6)):
    """p = home + d (s - sin(2 pi s) / (2 pi)), s = t / duration: at rest at
    both ends (v = a = 0), not a polynomial, with exact v, a, j."""
    d, home = np.asarray(d, dtype=float), np.asarray(home, dtype=float)
    w = 2 * np.pi / duration

    def f(t):
        s = t / duration
        pos = s - np.sin(2 * np.pi * s) / (2 * np.pi)
        vel = (1 - np.cos(w * t)) / duration
        acc = w * np.sin(w * t) / duration
        jer = w * w * np.cos(w * t) / duration
        return (home + pos[:, None] * d, vel[:, None] * d, acc[:, None] * d,
                jer[:, None] * d)

    return planner.Trajectory(duration, f)


# ------------------------------------------------------------ figures
def test_every_plot_function_returns_its_figure_without_a_path(tmp_path):
    from planner.simulate.robust import Certificate, plot_certificate
    from planner.simulate import Sensitivity, plot_sensitivity
    cert = Certificate(3, 0, 0.6, 0, {}, {}, {}, {}, {},
                       [{"min_tension": 2.0 + k, "max_tracking_error": 1e-4 * k,
                         "max_tilt_deg": 0.1 * k} for k in range(3)])
    rows = [{"kind": kind, "value": value, "start_tilt": 0.001 * value,
             "max_tilt": 0.002 * value, "max_rotation": 0.003 * value}
            for kind, value in (("none", 0.0), ("com_x", 0.01), ("mismatch_12", 0.002))]
    sens = Sensitivity(rows, {"case": "test", "duration": 1.0, "dt": 5e-4}, 0.0)
    # (plot_plan and plot_workspace without a path: tests/test_pictures.py)
    for fig in (plot_certificate(cert), plot_sensitivity(sens)):
        assert isinstance(fig, Figure)
        assert fig.canvas.__class__.__name__ == "FigureCanvasAgg"     # not pyplot's
    # with a path they write it (plot_plan's and plot_workspace's own tests too)
    out = tmp_path / "sub" / "x.png"
    assert plot_certificate(cert, out) == out and out.read_bytes().startswith(PNG)
    fh = io.BytesIO()
    assert plot_sensitivity(sens, fh) is fh and fh.getvalue().startswith(PNG)


def test_plot_simulation_returns_its_figure_and_tells_the_six_cables_apart(tmp_path):
    from planner.simulate import CABLE_COLOURS, CABLE_STYLES, plot_simulation, simulate
    robot = planner.load_problem(PROBLEM).robot
    out = tmp_path / "m.csv"
    planner.export_csv(robot, rest_to_rest(), out, rate=100.0, simulate=False)
    result = simulate(robot, planner.read_csv(out))
    fig = plot_simulation(result)
    assert isinstance(fig, Figure)
    lines = [ln for ln in fig.axes[2].get_lines() if ln.get_label().startswith("cable ")]
    assert len(lines) == 6
    looks = {(ln.get_color(), ln.get_linestyle()) for ln in lines}
    assert len(looks) == 6 and len(set(CABLE_COLOURS)) == 6 and set(CABLE_STYLES) == {"-", "-."}
    # Sec. 7 layout: the two cables of a pair carry the same tension, one label says so.
    words = [t.get_text() for t in fig.axes[2].texts]
    assert sorted(words) == ["cables 1 = 2", "cables 3 = 4", "cables 5 = 6"]


def test_result_plot_draws_the_plan_of_a_problem():
    problem = planner.load_problem(PROBLEM)
    traj = rest_to_rest()
    result = Result(True, traj, None, "test")
    fig = result.plot(problem, rate=50.0)
    assert isinstance(fig, Figure)
    assert any(t.get_text() == "circle_sec7.yaml" for t in fig.texts)     # the file's name
    assert "all 31 samples" in " ".join(t.get_text() for t in fig.texts)  # 0.6 s at 50 Hz
    with pytest.raises(InputError, match="no trajectory to plot: nothing found"):
        Result(False, None, None, "nothing found").plot(problem)


# --------------------------------------------------------- trajectories
def test_a_trajectory_is_callable():
    traj = rest_to_rest()
    t = np.linspace(-0.1, 0.7, 9)
    a, b = traj(t), traj.evaluate(t)
    for name in ("t", "p", "v", "a", "j"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert traj(0.3).p.shape == (1, 3)


def _samples(traj, h):
    return traj.evaluate(np.arange(0.0, traj.duration + h / 2, h))


@pytest.mark.parametrize("with_a, order", [(True, 6), (False, 4)])
def test_sampled_gives_the_samples_back_and_converges_at_its_order(with_a, order):
    """Quintic Hermite on p, v, a (cubic on p, v): the samples exactly, and
    between them an error that falls as h^6 (h^4) for a smooth motion."""
    ref = rest_to_rest()
    errors = []
    for h in (0.02, 0.01):
        s = _samples(ref, h)
        traj = Sampled(s.t, s.p, s.v, s.a if with_a else None)
        back = traj(s.t)
        assert np.allclose(back.p, s.p, rtol=0, atol=1e-15)
        assert np.allclose(back.v, s.v, rtol=0, atol=1e-13)
        if with_a:
            assert np.allclose(back.a, s.a, rtol=0, atol=1e-11)
        mid = (s.t[:-1] + s.t[1:]) / 2
        errors.append(np.abs(traj(mid).p - ref(mid).p).max())
    assert errors[0] / errors[1] > 0.8 * 2 ** order


def test_sampled_refuses_bad_arrays_naming_the_argument():
    t = np.linspace(0, 1, 5)
    p = np.zeros((5, 3))
    with pytest.raises(InputError, match=r"^p = 'shape \(3, 5\)': must have shape \(N, 3\)"):
        Sampled(t, p.T, p)
    with pytest.raises(InputError, match=r"^v .*is required"):
        Sampled(t, p, None)
    with pytest.raises(InputError, match=r"^t: must increase strictly: t\[3\]"):
        Sampled([0, 0.1, 0.2, 0.2, 0.3], p, p)
    with pytest.raises(InputError, match=r"^a: must hold finite numbers"):
        Sampled(t, p, p, np.full((5, 3), np.nan))
    with pytest.raises(InputError, match="at least two samples"):
        Sampled([0.0], p[:1], p[:1])


def test_read_trajectory_reproduces_the_csv_and_the_motion_between_rows(tmp_path):
    robot = planner.load_problem(PROBLEM).robot
    ref = rest_to_rest()
    out = tmp_path / "m.csv"
    planner.export_csv(robot, ref, out, rate=200.0, simulate=False)
    rows = planner.read_csv(out)
    traj = planner.read_trajectory(out)
    assert traj.duration == pytest.approx(rows["t"][-1])
    back = traj(rows["t"])
    for k, axis in enumerate("xyz"):
        assert np.array_equal(back.p[:, k], rows[axis])
        assert np.allclose(back.v[:, k], rows["v" + axis], rtol=0, atol=1e-14)
        assert np.allclose(back.a[:, k], rows["a" + axis], rtol=0, atol=1e-12)
    t = np.linspace(0, ref.duration, 1001)
    assert np.abs(traj(t).p - ref(t).p).max() < 1e-9      # 12 digits, h = 5 ms
    # a motion built from numpy arrays exports like any other
    again = tmp_path / "again.csv"
    planner.export_csv(robot, traj, again, rate=200.0, simulate=False)
    assert np.allclose(planner.read_csv(again)["theta_12"], rows["theta_12"], atol=1e-9)


def test_read_trajectory_names_the_file_of_a_bad_csv(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x,y,z,vx,vy,vz,ax,ay,az\n0,0,0,-1,0,0,0,0,0,0\n0,0,0,-1,0,0,0,0,0,0\n")
    with pytest.raises(ValueError, match=rf"^{bad}:3: column t = 0.0: t must increase"):
        planner.read_trajectory(bad)
    bad.write_text("t,x,y,z\n0,0,0,-1\n")
    with pytest.raises(ValueError, match=rf"^{bad}:1: missing column\(s\) vx"):
        planner.read_trajectory(bad)


def test_a_path_from_an_array_of_waypoints_plans_in_code():
    """The documented way to give a path as an (N, 3) array: plan_path with
    the waypoints as a numpy array (no problem file)."""
    from planner.motions.path import plan_path
    robot = general()
    waypoints = np.array([[0.0, 0.0, -1.2], [0.3, 0.0, -1.2], [0.0, 0.0, -1.2]])
    result = plan_path(robot, {"waypoints": waypoints, "stops": [1]}, rate=200.0)
    assert result.success, result.message
    s = result.trajectory([0.0, result.trajectory.duration])
    assert np.allclose(s.p, waypoints[[0, -1]], atol=1e-9)
