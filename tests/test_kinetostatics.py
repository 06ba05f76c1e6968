"""Kinetostatics against independent references: the full 6x6 system of Eq. 4,
closed forms, and the CasADi twin of every formula."""

import casadi as ca
import numpy as np
import pytest

from planner import Robot, triangle_hexagon_layout
from planner.robot.kinetostatics import casadi_function, constraint_index, evaluate

from conftest import below_plane, direct_tensions, general_geometry, general_robot


def random_motion(robot, n, seed):
    rng = np.random.default_rng(seed)
    return below_plane(robot, n, rng), rng.normal(0, 4.0, (n, 3))


@pytest.mark.parametrize("make", ["special", "general", "general_tilted", "general_reversed"])
def test_tensions_match_direct_6x6_solve(make, special):
    robot = {"special": lambda: special,
             "general": lambda: general_robot(1),
             "general_tilted": lambda: general_robot(2, tilt=0.3),
             "general_reversed": lambda: Robot(*[x[[2, 3, 0, 1, 4, 5]]
                                                 for x in general_geometry(3)], 2.5),
             }[make]()
    p, pdd = random_motion(robot, 400, 7)
    got = robot.cable_tensions(p, pdd)
    want = np.array([direct_tensions(robot, p[k], pdd[k]) for k in range(len(p))])
    scale = np.abs(want).max(axis=1, keepdims=True)
    assert np.max(np.abs(got - want) / scale) < 1e-9
    tot = robot.total_tensions(p, pdd)
    assert np.allclose(tot, want[:, 0::2] + want[:, 1::2], rtol=0, atol=1e-9 * scale.max())


def test_general_layout_is_general(general):
    assert not general.special
    # P is off the plane of the B_i: no plane through the origin holds all six b_i.
    assert np.linalg.matrix_rank(general.platform, tol=1e-6) == 3


def test_special_sigma_is_eq18(special):
    assert special.special
    assert np.allclose(special.sigma, 0.5)
    p, pdd = random_motion(special, 50, 1)
    assert np.allclose(special.tension_ratios(p, pdd), 0.5)


def test_eq18_uneven_segments():
    # P on each segment B_iB_j but not at the midpoints: b_j = alpha b_i.
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    alpha = np.array([-0.5, -2.0, -1.0])
    platform[1::2] = alpha[:, None] * platform[0::2]
    astar = frame[0::2] - np.array(triangle_hexagon_layout(1.2, 0.7)[1])[0::2]
    frame = astar[np.arange(6) // 2] + platform
    robot = Robot(frame, platform, 1.5)
    assert robot.special
    assert np.allclose(robot.sigma, alpha / (alpha - 1))
    p, pdd = random_motion(robot, 100, 2)
    want = np.array([direct_tensions(robot, p[k], pdd[k]) for k in range(100)])
    assert np.allclose(robot.cable_tensions(p, pdd), want, rtol=1e-9, atol=1e-9)


def test_static_tensions_under_the_centroid(special):
    # At rest under the centroid of a symmetric layout each pair carries m g / (3 cos phi).
    depth = 0.8
    p = special.plane_point - [0, 0, depth]
    tot = special.total_tensions(p, [0, 0, 0])[0]
    r = np.linalg.norm(special.astar[0] - special.plane_point)
    want = special.mass * special.gravity / 3 * np.hypot(r, depth) / depth
    assert np.allclose(tot, want, rtol=1e-12)


def test_prism_boundary_zero_tension(special):
    # On a side face of the SEW prism (vertical plane through A*_34, A*_56)
    # pair 12 carries nothing at rest; just inside it is positive, outside negative.
    a34, a56 = special.astar[1], special.astar[2]
    mid = 0.5 * (a34 + a56)
    inward = special.astar[0] - mid
    inward[2] = 0
    inward /= np.linalg.norm(inward)
    for eps, sign in ((0.0, 0), (1e-3, 1), (-1e-3, -1)):
        p = mid + eps * inward - [0, 0, 0.7]
        tau = special.total_tensions(p, [0, 0, 0])[0, 0]
        if sign == 0:
            assert abs(tau) < 1e-9
        else:
            assert np.sign(tau) == sign


def test_mu_sign_matches_tension_sign_for_both_numberings():
    a, b = general_geometry(4)
    for perm in ([0, 1, 2, 3, 4, 5], [2, 3, 0, 1, 4, 5]):
        robot = Robot(a[perm], b[perm], 2.0)
        p, pdd = random_motion(robot, 500, 3)
        assert np.all(np.sign(robot.mu(p, pdd)) == np.sign(robot.total_tensions(p, pdd)))
    reversed_pairs = [2, 3, 0, 1, 4, 5]
    assert (Robot(a, b, 2.0).orientation
            == -Robot(a[reversed_pairs], b[reversed_pairs], 2.0).orientation)


def test_mu_is_eq9_for_the_paper_numbering(special):
    # Eq. 9 literally, for pair 12: [p x (a_34 - a_56) + a_34 x a_56] . (pdd - g)
    assert special.orientation == 1
    p, pdd = random_motion(special, 20, 5)
    a12, a34, a56 = special.astar
    w = pdd + [0, 0, special.gravity]
    mu12 = np.einsum("ij,ij->i", np.cross(p, a34 - a56) + np.cross(a34, a56), w)
    assert np.allclose(special.mu(p, pdd)[:, 0], mu12, rtol=1e-12, atol=1e-12)


def test_results_keep_the_user_cable_order():
    a, b = general_geometry(5)
    perm = [4, 5, 0, 1, 2, 3]
    r1, r2 = Robot(a, b, 2.0), Robot(a[perm], b[perm], 2.0)
    p, pdd = random_motion(r1, 30, 6)
    assert np.allclose(r1.cable_tensions(p, pdd)[:, perm], r2.cable_tensions(p, pdd))
    assert np.allclose(r1.cable_lengths(p)[:, perm], r2.cable_lengths(p))


def test_casadi_twin_agrees_with_numpy():
    for robot in (general_robot(6), Robot(*triangle_hexagon_layout(1.2, 0.7), 2.0)):
        f = casadi_function(robot)
        p, pdd = random_motion(robot, 25, 8)
        st = evaluate(robot, p, pdd)
        for k in range(len(p)):
            out = f(p[k], pdd[k])
            assert np.allclose(np.array(out[0]).ravel(), st.tensions[k], rtol=1e-12, atol=1e-9)
            assert np.allclose(np.array(out[1]).ravel(), st.tau_tot[k], rtol=1e-12, atol=1e-9)
            assert np.isclose(float(out[3]), st.h[k])
            assert np.isclose(np.sqrt(float(out[4])), st.kappa[k])


def test_casadi_gradient_matches_finite_differences():
    robot = general_robot(7)
    p_sym, a_sym = ca.SX.sym("p", 3), ca.SX.sym("a", 3)
    f = casadi_function(robot)
    jac = ca.Function("J", [p_sym, a_sym], [ca.jacobian(f(p_sym, a_sym)[0], p_sym)])
    p, pdd = random_motion(robot, 5, 9)
    for k in range(5):
        j = np.array(jac(p[k], pdd[k]))
        fd = np.empty((6, 3))
        for c in range(3):
            dp = np.zeros(3)
            dp[c] = 1e-6
            fd[:, c] = (robot.cable_tensions(p[k] + dp, pdd[k])
                        - robot.cable_tensions(p[k] - dp, pdd[k]))[0] / 2e-6
        assert np.allclose(j, fd, rtol=1e-5, atol=1e-5 * np.abs(fd).max())


def test_constraint_index_range_and_zero_on_the_lines(general):
    rng = np.random.default_rng(10)
    kappa = constraint_index(general, below_plane(general, 1000, rng))
    assert np.all((kappa >= 0) & (kappa <= 1 + 1e-12))
    on_line = general.astar[0] + 0.7 * general.d[0]
    assert constraint_index(general, on_line)[0] < 1e-9


def test_cable_lengths(special):
    p = np.array([[0.1, 0.2, -1.0]])
    want = np.linalg.norm(special.frame - special.platform - p, axis=1)
    assert np.allclose(special.cable_lengths(p), want)
    assert np.allclose(special.cable_lengths(p)[0, 0::2], special.cable_lengths(p)[0, 1::2])


def test_shapes_accept_single_samples(special):
    assert special.cable_tensions([0, 0, -1], [0, 0, 0]).shape == (1, 6)
    assert special.total_tensions(np.zeros((4, 3)) - [0, 0, 1], np.zeros((4, 3))).shape == (4, 3)
    with pytest.raises(ValueError):
        special.cable_tensions(np.zeros((4, 2)), np.zeros((4, 2)))


@pytest.mark.parametrize("make", ["special", "general"])
def test_com_offset_matches_direct_6x6_solve(make, special):
    """A centre of mass off P moves tension inside each pair exactly as the
    full 6x6 system with the moment m c x (pdd - g) says."""
    base = special if make == "special" else general_robot(1)
    com = np.array([0.012, -0.007, 0.02])
    robot = Robot(base.frame, base.platform, base.mass, com_offset=com)
    p, pdd = random_motion(robot, 200, 11)
    got = robot.cable_tensions(p, pdd)
    want = np.array([direct_tensions(robot, p[k], pdd[k], com) for k in range(len(p))])
    assert np.max(np.abs(got - want) / np.abs(want).max(axis=1, keepdims=True)) < 1e-9
    assert np.max(np.abs(got - base.cable_tensions(p, pdd))) > 1e-3      # it did move


@pytest.mark.parametrize("make", ["special", "general"])
def test_tension_bounds_over_the_uncertainty_set(make, special):
    """tension_low / tension_high bound the 6x6 tensions over every mass in
    m (1 +- a) and every CoM in the ball of radius r, and are attained."""
    from planner.robot.uncertainty import Uncertainty
    base = special if make == "special" else general_robot(1)
    c0 = np.array([0.005, 0.0, -0.004])
    robot = Robot(base.frame, base.platform, base.mass, com_offset=c0,
                  uncertainty=Uncertainty(mass=0.1, com_offset=0.02))
    rng = np.random.default_rng(3)
    p, pdd = random_motion(robot, 40, 5)
    st = evaluate(robot, p, pdd)
    # exact where the bound is >= 0 (then tau - g, tau + g keep their sign)
    low_ok, high_ok = st.tension_low >= 0, st.tension_high >= 0
    lo_seen = np.full((len(p), 6), np.inf)
    hi_seen = np.full((len(p), 6), -np.inf)
    for _ in range(120):
        d = rng.normal(size=3)
        d *= 0.02 * rng.uniform() ** (1 / 3) / np.linalg.norm(d)
        m = robot.mass * (1 + rng.uniform(-0.1, 0.1))
        tau = np.array([direct_tensions(robot, p[k], pdd[k], c0 + d, m) for k in range(len(p))])
        lo_seen, hi_seen = np.minimum(lo_seen, tau), np.maximum(hi_seen, tau)
    scale = np.abs(st.tensions).max()
    assert low_ok.sum() >= 40 and high_ok.sum() >= 40
    assert np.all(lo_seen[low_ok] >= st.tension_low[low_ok] - 1e-9 * scale)
    assert np.all(hi_seen[high_ok] <= st.tension_high[high_ok] + 1e-9 * scale)
    # attained: the extreme mass with the CoM on the sphere along the gradient
    k, i = np.argwhere(low_ok)[0]
    eps = 1e-6
    grad = np.array([(direct_tensions(robot, p[k], pdd[k], c0 + eps * e)[i]
                      - direct_tensions(robot, p[k], pdd[k], c0 - eps * e)[i]) / (2 * eps)
                     for e in np.eye(3)])
    worst = direct_tensions(robot, p[k], pdd[k], c0 - 0.02 * grad / np.linalg.norm(grad),
                            robot.mass * 0.9)[i]
    assert worst == pytest.approx(st.tension_low[k, i], rel=1e-7, abs=1e-9 * scale)


def test_tension_bounds_casadi_twin_agrees():
    from planner.robot.uncertainty import Uncertainty
    base = general_robot(1)
    robot = Robot(base.frame, base.platform, base.mass, com_offset=[0.01, 0, 0],
                  uncertainty=Uncertainty(mass=0.05, com_offset=0.01))
    p, pdd = random_motion(robot, 5, 2)
    P, A = ca.SX.sym("p", 3), ca.SX.sym("a", 3)
    from planner.robot.kinetostatics import symbolic
    e = symbolic(robot, P, A)
    f = ca.Function("f", [P, A], [e["tension_low"], e["tension_high"]])
    st = evaluate(robot, p, pdd)
    for k in range(len(p)):
        lo, hi = f(p[k], pdd[k])
        assert np.allclose(np.array(lo).ravel(), st.tension_low[k], rtol=1e-12, atol=1e-12)
        assert np.allclose(np.array(hi).ravel(), st.tension_high[k], rtol=1e-12, atol=1e-12)
