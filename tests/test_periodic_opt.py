"""Optimised periodic motions: the optimiser against the closed form, and the
reference curves."""

import numpy as np
import pytest

from planner import InputError, load_problem, solve, verify
from planner.motions import curves
from planner.motions.periodic import Ellipse, frequency_band
from planner.motions.periodic_opt import FourierOrbit, optimise_periodic



def test_reproduces_a_feasible_closed_form_ellipse(sec7):
    c, u, v, w = [0, 0, -1.2], [0.5, 0, 0], [0, 0.5, 0], 2.8
    assert frequency_band(sec7, Ellipse.of(c, u, v)).contains(w)
    sol = optimise_periodic(sec7, curves.ellipse(c, u, v), 2 * np.pi / w, nodes=60)
    assert sol.success, sol.message
    assert sol.deviation_max < 1e-4
    t = np.linspace(0, sol.period, 500, endpoint=False)
    p = sol.orbit(t)[0]
    want = Ellipse.of(c, u, v).derivatives(w * t)[0]
    assert np.max(np.linalg.norm(p - want, axis=1)) < 1e-3


def test_infeasible_reference_is_pulled_to_a_feasible_orbit(sec7):
    # The same circle at 4 rad/s is outside its band: the optimum deviates,
    # stays periodic and passes the verifier on a fine grid.
    c, u, v = [0, 0, -1.2], [0.5, 0, 0], [0, 0.5, 0]
    assert not frequency_band(sec7, Ellipse.of(c, u, v)).contains(4.0)
    sol = optimise_periodic(sec7, curves.ellipse(c, u, v), 2 * np.pi / 4.0, nodes=60)
    assert sol.success, sol.message
    assert sol.deviation_max > 0.01 and sol.binding
    t = np.arange(int(sol.period * 4000)) / 4000
    p, pv, pa, pj = sol.orbit(t)
    assert verify(sec7, t, p, pa, v=pv, jerk=pj, commanded=False).feasible
    ends = sol.trajectory.evaluate(np.array([0.0, sol.period - 1e-12]))
    for x in (ends.p, ends.v, ends.a):
        assert np.allclose(x[0], x[1], atol=1e-6)


@pytest.mark.slow
def test_figure_eight_problem_plans_with_transitions():
    prob = load_problem("problems/figure_eight_sec7.yaml")
    result = solve(prob)
    assert result.success, result.message
    assert "figure-eight" in result.message and "from the reference" in result.message
    traj = result.trajectory
    ends = traj.evaluate([0.0, traj.duration])
    assert np.allclose(np.r_[ends.v.ravel(), ends.a.ravel()], 0, atol=1e-9)
    s = traj.sample(2500.0)
    assert verify(prob.robot, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False).feasible
    # acceleration continuous: no jump bigger than the jerk limit allows
    da = np.abs(np.diff(s.a, axis=0)).max()
    assert da < 1.01 * np.abs(s.j).max() / 2500.0 + 1e-9


def test_fourier_orbit_derivatives():
    orbit = FourierOrbit(curves.figure_eight([0, 0, -1], [0.5, 0, 0], [0, 0.4, 0]), 2.0)
    t = np.linspace(0, 2.0, 20001)
    p, v, a, j = orbit.orbit(t)
    h = t[1] - t[0]
    for f, df in ((p, v), (v, a), (a, j)):
        assert np.max(np.abs(np.gradient(f, h, axis=0)[1:-1] - df[1:-1])) < 1e-4 * np.abs(df).max()


def test_through_points_interpolates_and_closes():
    pts = np.array([[0, 0, -1], [1, 0, -1], [1, 1, -1], [0, 1, -0.5]])
    phases = [0.0, 0.2, 0.5, 0.8]
    curve = curves.through_points(pts, phases)
    assert np.allclose(curve(2 * np.pi * np.array(phases)), pts, atol=1e-12)
    assert np.allclose(curve(np.array([2 * np.pi - 1e-9])), pts[0], atol=1e-6)
    with pytest.raises(ValueError):
        curves.through_points(pts, [0.0, 0.5, 0.4, 0.8])


@pytest.mark.parametrize("change, key", [
    ({"shape": "figure-eight"}, ("motion", "period")),
    ({"period": 2.0}, ("motion", "period")),
    ({"shape": "points", "u": None}, ("motion", "points")),
    ({"shape": "figure-eight", "period": 2.0, "frequency": 2.0}, ("motion", "frequency")),
    ({"shape": "figure-eight", "period": [3.0, 2.0]}, ("motion", "period")),
    ({"shape": "points", "period": 2.0, "points": [[0, 0, -1.2], [0.3, 0, -1.2], [0, 0.3, -1.2]],
      "phases": [0.0, 0.5]}, ("motion", "phases")),
])
def test_shape_keys_are_checked(tmp_path, change, key):
    import yaml
    data = yaml.safe_load(open("problems/circle_sec7.yaml"))
    for k, value in change.items():
        if value is None:
            data["motion"].pop(k, None)
        else:
            data["motion"][k] = value
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(InputError) as info:
        load_problem(path)
    assert info.value.key == key, str(info.value)


def test_the_orbit_wraps_on_the_trajectory_it_repeats():
    """Regression (issue 13): the solver's period exceeded the trajectory's
    duration by a few ulps, so a whole number of periods (5 T, 9 T, 10 T of
    the figure-eight) wrapped just after the end, read at rest: v = 0 there
    and "pieces 1 and 2 do not join" for figure_eight with cycles >= 5."""
    from planner.motions.periodic_opt import PeriodicSolution
    from planner.feasibility.trajectory import Trajectory

    duration = 2.876590165020522              # the figure-eight's measured pair
    period = 2.8765901650205246
    w = 2 * np.pi / duration

    def circle(t):
        c, s = np.cos(w * t)[:, None], np.sin(w * t)[:, None]
        z = np.zeros_like(c)
        return (np.hstack([c, s, z]), w * np.hstack([-s, c, z]),
                w ** 2 * np.hstack([-c, -s, z]), w ** 3 * np.hstack([s, -c, z]))

    sol = PeriodicSolution(True, period, Trajectory(duration, circle), 0.0, 0.0)
    n = np.arange(1, 40)
    assert np.any(np.mod(n * period, period) > duration)   # the case that broke
    p, v, a, _ = sol.orbit(n * period)
    p0, v0, a0, _ = sol.orbit(np.array([0.0]))
    for x, x0 in ((p, p0), (v, v0), (a, a0)):
        assert np.max(np.abs(x - x0)) < 1e-9


def test_a_failed_swing_up_says_on_which_motion_its_times_are(tmp_path):
    """The refusal quotes times of motions the user never sees (the longest
    swing tried, the optimised move from rest): it says which, and how
    that swing's time splits."""
    import yaml
    data = yaml.safe_load(open("problems/figure_eight_sec7.yaml"))
    data["motion"] = {"type": "periodic", "shape": "rounded-square", "center": [0, 0, -1.2],
                      "u": [0.4, 0, 0], "v": [0, 0.4, 0], "period": [2.0, 4.0], "cycles": 2}
    path = tmp_path / "square.yaml"
    path.write_text(yaml.safe_dump(data))
    result = solve(load_problem(path), simulate=False)
    assert not result.success
    assert "(the 24-cycle swing, t from its start: " in result.message
    assert " s up, " in result.message and " s on the orbit, " in result.message
    assert "the optimised move from rest to the orbit failed (t from its start)" \
        in result.message
