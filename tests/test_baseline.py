"""The polynomial point-to-point baseline (after Jiang & Gosselin 2016)."""

import numpy as np

from planner.robot.kinetostatics import evaluate
from planner.motions.baseline import Quintic, baseline_with_backswing, polynomial_point_to_point
from planner.motions.point_to_point import plan_point_to_point
from planner.robot.workspace import in_static_workspace

from conftest import START, assert_c2_and_rest, fine_check, p2p_spec as spec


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
