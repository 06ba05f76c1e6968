"""Mirror symmetry of a robot: the relabelling found, the robots refused, and
the physics checked on the full 6x6 system of paper Eq. 4."""

import copy
from dataclasses import replace

import numpy as np
import pytest

from conftest import direct_tensions, general_robot
from planner.problem.problem import load_problem
from planner.robot.symmetry import (GRID_NORMALS, cable_permutation, mirror_plane, reflect,
                              reflection)

SEW = np.array([0.0, 0.0, -1.2])


@pytest.fixture(scope="module")
def sec7():
    return load_problem("problems/p2p_single_sec7.yaml").robot


def test_reflect_is_an_involution_that_keeps_the_plane():
    rng = np.random.default_rng(1)
    p = rng.normal(size=(20, 3))
    n, c = np.array([0.6, 0.8, 0.0]), np.array([0.3, -0.2, -1.0])
    q = reflect(p, n, c)
    assert np.allclose(reflect(q, n, c), p, atol=1e-15)
    assert np.allclose((q - c) @ n, -(p - c) @ n) and np.allclose(q[:, 2], p[:, 2])
    assert np.allclose(reflect(c, n, c), c)


def test_the_sec7_robot_is_symmetric_about_x_through_its_sew_centre_only(sec7):
    assert np.array_equal(mirror_plane(sec7, SEW), [1.0, 0.0, 0.0])
    pi = cable_permutation(sec7, [1.0, 0.0, 0.0], SEW)
    # Cable 1 <-> 2 (pair 1 onto itself), 3 <-> 6 and 4 <-> 5 (pair 2 onto pair 3).
    assert pi.tolist() == [1, 0, 5, 4, 3, 2]
    for n in GRID_NORMALS[1:]:
        assert cable_permutation(sec7, n, SEW) is None
    assert mirror_plane(sec7, SEW + [0.1, 0.0, 0.0]) is None       # the plane misses the axis
    # The other two planes through the triangle's medians (normals at +-60
    # deg) map it too, though no square grid onto itself.
    for angle in (np.pi / 3, -np.pi / 3):
        assert cable_permutation(sec7, [np.cos(angle), np.sin(angle), 0.0], SEW) is not None


def test_the_tensions_of_a_mirrored_motion_are_the_relabelled_tensions(sec7):
    """Independent of the planner: the 6x6 system at random poses and
    accelerations and at their mirror images."""
    n = np.array([1.0, 0.0, 0.0])
    r = reflection(n)
    pi = cable_permutation(sec7, n, SEW)
    rng = np.random.default_rng(7)
    for _ in range(20):
        p = SEW + rng.uniform(-1.0, 1.0, 3) * [1.0, 1.0, 0.3]
        a = rng.normal(scale=3.0, size=3)
        t = direct_tensions(sec7, p, a)
        t_image = direct_tensions(sec7, reflect(p, n, SEW), r @ a)
        assert np.allclose(t_image[pi], t, rtol=1e-10, atol=1e-9)
        assert np.allclose(sec7.cable_lengths(reflect(p, n, SEW)[None])[0][pi],
                           sec7.cable_lengths(p[None])[0], atol=1e-12)


@pytest.mark.parametrize("change", ["frame", "stiffness", "com", "inertia", "home",
                                    "uncertainty"])
def test_a_robot_changed_on_one_side_is_not_symmetric(sec7, change):
    robot = copy.copy(sec7)
    if change == "frame":
        robot.frame = sec7.frame.copy()
        robot.frame[0, 1] += 1e-6
    elif change == "stiffness":
        k = sec7.elasticity.stiffness.copy()
        k[2] *= 1.01
        robot.elasticity = replace(sec7.elasticity, stiffness=k)
    elif change == "com":
        robot.com_offset = np.array([0.01, 0.0, 0.0])
    elif change == "inertia":
        robot.inertia = sec7.inertia + np.array([[0, 1e-3, 0], [1e-3, 0, 0], [0, 0, 0]])
    elif change == "home":
        robot.home = sec7.home + [0.05, 0.0, 0.0]
    else:
        robot.uncertainty = object()
    assert cable_permutation(robot, [1.0, 0.0, 0.0], SEW) is None


def test_a_general_robot_has_no_plane(sec7):
    robot = general_robot()
    assert mirror_plane(robot, robot.default_home()) is None
    # Not a vertical plane: refused, whatever the robot.
    assert cable_permutation(sec7, [0.0, 0.6, 0.8], SEW) is None


def test_every_margin_of_a_mirrored_plan_is_the_plans(sec7):
    """The verifier (every constraint of the catalogue, the winch rows on the
    geometric rates and on the stretch-compensated command) on a planned
    rigid-cable swing and on its mirror image."""
    from planner.motions.point_to_point import PointToPointProblem
    from planner.feasibility.verify import verify
    result = PointToPointProblem(sec7, SEW, [SEW + [0.5, 0.3, 0.0]]).solve()
    assert result.success
    s = result.trajectory.sample(2000.0)
    n = np.array([1.0, 0.0, 0.0])
    r = reflection(n)
    for commanded in (False, True):
        plan = verify(sec7, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=commanded)
        image = verify(sec7, s.t, reflect(s.p, n, SEW), s.a @ r, v=s.v @ r, jerk=s.j @ r,
                       commanded=commanded)
        assert image.feasible == plan.feasible
        assert set(plan.constraints) == set(image.constraints)
        for name, c in plan.constraints.items():
            assert image.constraints[name].margin == pytest.approx(c.margin, rel=1e-9,
                                                                   abs=1e-9), name
    assert plan.constraints["tension"].margin > 0
