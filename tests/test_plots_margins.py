"""The plan figure's margin curves (planner.plots.margins): per-bin minima of
the verifier's margins that never hide a violation, each with its scale."""

import numpy as np
import pytest

from planner.feasibility.verify import margins, verify

from test_plots import circle, sec7, with_spike


def test_margin_curves_are_per_bin_minima_of_the_verifier_margins():
    """Against a plain reduction of planner.feasibility.verify.margins."""
    from planner.plots import plan_margins
    robot, s = sec7(), circle(periods=3.0, rate=1000.0)
    n, points = len(s.t), 500
    curves = plan_margins(robot, s, points=points)
    raw = margins(robot, s.t, s.p, s.a, v=s.v, jerk=s.j)
    assert list(curves) == list(raw)
    size = -(-n // points)
    for name, m in raw.items():
        cv = curves[name]
        worst = m.min(axis=1) / cv.scale
        expect = [worst[k:k + size].min() for k in range(0, n, size)]
        assert len(cv.minimum) == len(expect) <= points
        np.testing.assert_allclose(cv.minimum, expect, rtol=0, atol=1e-12)
        assert np.all(np.diff(cv.t) > 0)
    report = verify(robot, s.t, s.p, s.a, v=s.v, jerk=s.j)
    for name, res in report.constraints.items():
        assert curves[name].worst * curves[name].scale == pytest.approx(res.margin, abs=1e-9)
        assert curves[name].worst >= 0                 # the circle is feasible


def test_a_single_bad_sample_shows_as_a_negative_minimum():
    """One sample of 20 000 with a huge acceleration: the drawn curve dips
    below zero there, although the curve has only 2000 points."""
    from planner.plots import plan_margins
    robot = sec7()
    s = circle(periods=20_000 / 1000.0 / (2 * np.pi / np.sqrt(9.81 / 1.2)))
    assert len(s.t) >= 20_000
    k = 12_345
    curves = plan_margins(robot, with_spike(s, k), points=2000)
    tension = curves["tension"]
    assert len(tension.minimum) <= 2000
    assert tension.worst < 0
    bad = tension.minimum < 0
    assert bad.sum() == 1 and tension.t[bad][0] == s.t[k]
    assert curves["winch_acceleration"].worst < 0
    # Everything else is untouched by an acceleration spike.
    for name in ("cable_length", "singularity_plane", "interference"):
        assert curves[name].worst > 0
    clean = plan_margins(robot, s, points=2000)
    assert min(c.worst for c in clean.values()) > 0


def test_nan_margins_count_as_violated():
    from planner.plots.margins import bin_argmin
    y = np.array([1.0, 2.0, np.nan, 3.0, 0.5, 4.0])
    assert list(bin_argmin(y, 3)) == [2, 4]


def test_margin_scales_are_stated():
    from planner.plots import plan_margins
    robot = sec7()
    curves = plan_margins(robot, circle(periods=0.2, rate=200.0))
    lo, hi = robot.limits.tension
    assert curves["tension"].scale == pytest.approx((hi - lo) / 2)
    assert curves["winch_speed"].scale == robot.winch.max_speed
    assert curves["singularity_plane"].scale == robot.scale
    assert all(c.scale > 0 and c.scale_text for c in curves.values())
