"""Exact stops: the smoothing kernel moves a stop by a h^2 / 12 (a the
acceleration there); the C4 stop correction puts every target of a
point-to-point problem and every stop of a path back, at rest."""

import numpy as np
import pytest

import planner
from planner.motions.transitions import RuckigMove
from planner.optimize.smoothing import SLOPE, STEP, StopCorrection, smooth
from planner.solve import solve
from planner.feasibility.trajectory import Piecewise

SEC7 = "problems/p2p_single_sec7.yaml"


def test_the_hermite_pieces_have_the_values_slopes_and_flat_ends_they_claim():
    for poly, value, slope in ((STEP, (0.0, 1.0), (0.0, 0.0)), (SLOPE, (0.0, 0.0), (1.0, 0.0))):
        assert poly(0.0) == pytest.approx(value[0], abs=1e-12)
        assert poly(1.0) == pytest.approx(value[1], abs=1e-12)
        assert poly.deriv(1)(0.0) == pytest.approx(slope[0], abs=1e-12)
        assert poly.deriv(1)(1.0) == pytest.approx(slope[1], abs=1e-12)
        for order in (2, 3, 4):
            assert abs(poly.deriv(order)(0.0)) < 1e-9 and abs(poly.deriv(order)(1.0)) < 1e-9


def test_the_correction_takes_its_values_at_the_stops_and_is_zero_at_the_ends():
    rng = np.random.default_rng(3)
    times, values, slopes = [0.7, 1.9], rng.normal(size=(2, 3)) * 1e-3, rng.normal(size=(2, 3))
    c = StopCorrection(times, values, slopes, 2.5)
    p, v, a, j = c(np.array([0.0, 0.7, 1.9, 2.5, -1.0, 3.0]))
    assert np.allclose(p[1:3], values) and np.allclose(v[1:3], slopes)
    assert np.allclose(p[[0, 3, 4, 5]], 0.0) and np.allclose(v[[0, 3, 4, 5]], 0.0)
    # its derivatives are those of its values (central differences)
    t, e = np.linspace(0.05, 2.45, 97), 1e-6
    for lo, hi in ((0, 1), (1, 2), (2, 3)):
        fd = (c(t + e)[lo] - c(t - e)[lo]) / (2 * e)
        assert np.allclose(fd, c(t)[hi], rtol=1e-5, atol=1e-6 * np.abs(c(t)[hi]).max())
    with pytest.raises(ValueError, match="increase"):
        StopCorrection([1.0, 0.5], values, slopes, 2.5)


def test_a_smoothed_rest_to_rest_tour_stops_where_its_legs_do():
    """Two jerk-limited legs meeting at rest: the plain convolution passes
    the meeting point off it; the corrected one passes it exactly, at rest."""
    a, b, c = np.array([0.0, 0.0, -1.2]), np.array([0.3, 0.1, -1.2]), np.array([0.0, 0.2, -1.1])
    tour = Piecewise([RuckigMove(a, b, 1.0, 5.0, 100.0), RuckigMove(b, c, 1.0, 5.0, 100.0)])
    assert len(tour.stop_times) == 1
    smoothed = smooth(tour, 0.05)
    assert np.abs(smoothed.correction.values).max() > 1e-5        # the kernel moved it
    there = smoothed.evaluate(smoothed.stop_times)
    assert np.abs(there.p[0] - b).max() < 1e-9 and np.abs(there.v).max() < 1e-9
    ends = smoothed.evaluate([0.0, smoothed.duration])
    assert np.allclose(ends.p, [a, c], atol=1e-12) and np.allclose(ends.v, 0.0, atol=1e-12)


@pytest.mark.parametrize("balanced", [False, True])
def test_the_kernel_passes_a_stop_at_rest_when_its_jerk_is_balanced(balanced):
    """About a stop at t0 with p = p0 + a u^2 / 2 + j_+- u^3 / 6 on either side
    (each interval longer than the kernel), the convolution is slowest at
    t0 + h with speed (j_+ + j_-) h^2 / 24 and passes p0 + a h^2 / 12 +
    (j_+ - j_-) h^3 / 120 there (the kernel's moments: h^2 / 6 and
    E|s|^3 = h^3 / 10): zero speed exactly when j_- = -j_+, what the
    point-to-point program asks at its targets."""
    from planner.optimize.transcription.jerk_flow import JerkTrajectory, flow
    a, jm, h = np.array([3.0, -1.0, 2.0]), np.array([40.0, 10.0, -25.0]), 0.02
    jp = -jm if balanced else np.array([15.0, -30.0, 5.0])
    # the state 0.3 s before the stop under jm: the motion starts there
    # (not at rest: the kernel never reaches the ends here)
    p0 = np.array([0.1, 0.2, -1.0])
    x_stop = np.concatenate([p0, np.zeros(3), a])
    back = np.concatenate(flow(x_stop, jm, -0.3))
    states = [back, x_stop, np.concatenate(flow(x_stop, jp, 0.3))]
    base = JerkTrajectory([0.0, 0.3, 0.6], states, [jm, jp])
    base.stop_times = np.array([0.3])
    s = smooth(base, 2 * h)
    p, v, _, _ = s._convolved(np.array([0.3 + h]))
    assert np.allclose(v[0], (jp + jm) * h * h / 24, atol=1e-9)
    assert np.allclose(p[0], p0 + a * h * h / 12 + (jp - jm) * h ** 3 / 120, atol=1e-10)
    if balanced:
        assert np.abs(s.correction.slopes).max() < 1e-9


def test_the_exported_rows_reach_the_target_within_a_tenth_of_a_millimetre():
    prob = planner.load_problem(SEC7)
    res = solve(prob, simulate=False)
    rows = res.trajectory.sample(prob.output.rate)
    target = np.asarray(prob.motion.targets[0])
    d = np.linalg.norm(rows.p - target, axis=1)
    k = int(np.argmin(d))
    assert d[k] < 1e-4
    # at rest between its rows: the speed there is what the acceleration
    # makes in half a row interval at most
    a = np.linalg.norm(rows.a[k])
    assert np.linalg.norm(rows.v[k]) <= 0.5 * a / prob.output.rate + 1e-6


def test_the_smoothed_velocity_and_acceleration_are_those_of_its_positions():
    """p_s and v_s are quadratures, a_s and j_s exact second differences:
    they must agree (the platform follows p_s, the stretch fed forward is
    that of a_s), even with a wide kernel over jerk jumps."""
    a, b = np.array([0.0, 0.0, -1.2]), np.array([0.4, 0.1, -1.1])
    base = RuckigMove(a, b, 1.0, 6.0, 400.0)
    smoothed = smooth(base, 0.12)
    t, e = np.linspace(0.01, smoothed.duration - 0.01, 401), 1e-4
    at, up, down = (smoothed.evaluate(t + d) for d in (0.0, e, -e))
    v_fd = (up.p - down.p) / (2 * e)
    a_fd = (up.p - 2 * at.p + down.p) / e ** 2
    assert np.abs(v_fd - at.v).max() < 1e-6 * np.abs(at.v).max()
    assert np.abs(a_fd - at.a).max() < 1e-3 * np.abs(at.a).max()
