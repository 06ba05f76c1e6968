"""Workspaces and singularity loci (paper Secs. 4-6) against direct
computations: the determinant of A', the tensions, cable lengths and the
coplanarity of cable lines."""

from types import SimpleNamespace

import numpy as np
import pytest

from planner import Limits, Robot, triangle_hexagon_layout
from planner.robot.kinetostatics import constraint_index
from planner.robot.workspace import (constraint_quadric, default_bottom, in_prism,
                               in_reachable_workspace, in_static_workspace,
                               interference_planes, quadric_scale, quadric_value,
                               sew_centroid, sew_incenter, sew_inradius, sew_prism,
                               sew_prism_volume, static_workspace_volume, workspace_box)

PAIR = np.arange(6) // 2


# ------------------------------------------------------------------ layouts
def rotation(rng, angle):
    """A rotation by ``angle`` about a random horizontal axis."""
    phi = rng.uniform(0, 2 * np.pi)
    k = np.array([np.cos(phi), np.sin(phi), 0.0])
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def random_astar(rng, tilt=0.3):
    """Three A* roughly on a tilted triangle of size ~1 m around the origin."""
    ang = np.deg2rad([-90, 30, 150]) + rng.uniform(-0.3, 0.3, 3)
    rad = rng.uniform(0.4, 0.7, 3)
    pts = np.c_[rad * np.cos(ang), rad * np.sin(ang), np.zeros(3)]
    return pts @ rotation(rng, rng.uniform(0, tilt)).T


def robot_from(astar, b, **kw):
    """a_i = a*_k + b_i keeps every pair a parallelogram."""
    return Robot(astar[PAIR] + b, b, kw.pop("mass", 2.0), **kw)


def general_layout(seed, **kw):
    rng = np.random.default_rng(seed)
    b = rng.uniform(-0.25, 0.25, (6, 3))
    return robot_from(random_astar(rng), b, **kw)


def special_layout(seed, **kw):
    """P on every segment B_iB_j, at random ratios, tilted Pi."""
    rng = np.random.default_rng(seed)
    b = np.empty((6, 3))
    for k in range(3):
        u = rng.normal(size=3)
        b[2 * k] = rng.uniform(0.1, 0.3) * u / np.linalg.norm(u)
        b[2 * k + 1] = -rng.uniform(0.3, 2.0) * b[2 * k]
    return robot_from(random_astar(rng), b, **kw)


def hexagon(**kw):
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    return Robot(frame, platform, 2.0, **kw)


def direct_det(robot, p):
    """det[c_12 c_34 c_56], c_k = d_k x (a*_k - p), by numpy (Eq. 21)."""
    c = np.cross(robot.d[None], robot.astar[None] - p[:, None])       # (N, 3 pairs, 3)
    return np.linalg.det(c)


def random_points(rng, n, size=2.0):
    return rng.uniform(-size, size, (n, 3))


# ---------------------------------------------------------------- quadric Q
@pytest.mark.parametrize("seed", range(5))
def test_quadric_is_the_direct_determinant(seed):
    robot = general_layout(seed)
    p = random_points(np.random.default_rng(seed), 500)
    want = direct_det(robot, p)
    got = quadric_value(robot, p)
    assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want))
    q = constraint_quadric(robot)
    assert q.shape == (4, 4) and np.allclose(q, q.T, rtol=0, atol=0)


def test_quadric_matches_the_kinetostatic_index():
    robot = general_layout(11)
    p = random_points(np.random.default_rng(3), 300)
    rho = np.linalg.norm(robot.astar[None] - p[:, None], axis=2)
    norm = np.prod(np.linalg.norm(robot.d, axis=1)) * np.prod(rho, axis=1)
    assert np.allclose(np.abs(quadric_value(robot, p)) / norm, constraint_index(robot, p),
                       rtol=1e-9, atol=1e-12)


def test_paper_eq27_has_the_opposite_sign():
    """Eqs. 22-27 as printed give p_e^T Q p_e = -det A'."""
    robot = general_layout(2)
    d, a = robot.d, robot.astar
    lam_a = np.cross(d, a)
    Lam = np.column_stack([np.cross(d[1], d[2]), np.cross(d[2], d[0]), np.cross(d[0], d[1])])
    Lam_a = lam_a.T

    def la(i, j):
        return np.cross(lam_a[i], lam_a[j])

    q33 = -0.5 * (Lam_a @ Lam.T + Lam @ Lam_a.T)
    t = -0.5 * (np.cross(d[0], la(1, 2)) + np.cross(d[1], la(2, 0)) + np.cross(d[2], la(0, 1)))
    kq = [-la(0, 1) @ lam_a[2], -la(1, 2) @ lam_a[0], -la(2, 0) @ lam_a[1]]
    assert np.allclose(kq, kq[0], rtol=1e-12, atol=0)       # the three k_Q of Eq. 27c agree
    paper = np.block([[q33, t[:, None]], [t[None, :], np.array([[kq[0]]])]])
    assert np.allclose(paper, -constraint_quadric(robot), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("seed", range(4))
def test_astar_and_lines_r_ij_lie_on_sigma(seed):
    robot = general_layout(seed)
    rng = np.random.default_rng(seed)
    scale = quadric_scale(robot)
    assert np.max(np.abs(quadric_value(robot, robot.astar))) <= 1e-12 * scale
    for k in range(3):
        beta = rng.uniform(-10, 10, 200)
        line = robot.astar[k] + beta[:, None] * robot.d[k]
        rel = np.abs(quadric_value(robot, line)) / (scale * (1 + beta ** 2))
        assert np.max(rel) < 1e-11
    # ... and generic points do not (the test can fail).
    off = np.abs(quadric_value(robot, random_points(rng, 200, 1.0))) / scale
    assert np.median(off) > 1e-4


def _plane(point, normal):
    n = normal / np.linalg.norm(normal)
    return np.append(n, -n @ point)


def _points_on_plane(rng, point, normal, n, size=2.0):
    u = np.cross(normal, rng.normal(size=3))
    u /= np.linalg.norm(u)
    v = np.cross(normal, u) / np.linalg.norm(normal)
    s = rng.uniform(-size, size, (n, 2))
    return point + s[:, :1] * u + s[:, 1:] * v


@pytest.mark.parametrize("seed", range(4))
def test_two_parallel_spools_split_sigma_into_two_planes(seed):
    """Sec. 5.1, d_12 = f d_34: Sigma = Pi_alpha (through A*_12, A*_34, normal
    f lambda_a,34 - lambda_a,12) U Pi_beta (through A*_56, normal lambda_12,56)."""
    rng = np.random.default_rng(100 + seed)
    b = rng.uniform(-0.25, 0.25, (6, 3))
    f = rng.choice([-1, 1]) * rng.uniform(0.5, 2.0)
    b[1] = b[0] - f * (b[2] - b[3])                      # d_12 = f d_34
    robot = robot_from(random_astar(rng), b)
    d, a = robot.d, robot.astar
    assert np.allclose(np.cross(d[0], d[1]), 0, atol=1e-12)
    q = constraint_quadric(robot)
    sv = np.linalg.svd(q, compute_uv=False)
    assert sv[2] <= 1e-10 * sv[0]                        # rank <= 2
    n_alpha = f * np.cross(d[1], a[1]) - np.cross(d[0], a[0])
    n_beta = np.cross(d[0], d[2])
    scale = quadric_scale(robot)
    for point, normal in ((a[0], n_alpha), (a[1], n_alpha), (a[2], n_beta)):
        on = _points_on_plane(rng, point, normal, 300)
        assert np.max(np.abs(quadric_value(robot, on))) < 1e-10 * scale
    # Q is the symmetric product of the two plane vectors, nothing else.
    pa, pb = _plane(a[0], n_alpha), _plane(a[2], n_beta)
    assert abs(pa @ np.append(a[1], 1.0)) < 1e-12       # Pi_alpha holds A*_34 too
    sym = 0.5 * (np.outer(pa, pb) + np.outer(pb, pa))
    c = np.sum(q * sym) / np.sum(sym * sym)
    assert np.linalg.norm(q - c * sym) <= 1e-10 * np.linalg.norm(q)
    off = random_points(rng, 300)
    want = c * (np.c_[off, np.ones(300)] @ pa) * (np.c_[off, np.ones(300)] @ pb)
    assert np.allclose(quadric_value(robot, off), want, rtol=1e-9, atol=1e-12 * scale)


def _check_sigma_is_pi(robot, rng):
    scale = quadric_scale(robot)
    q = constraint_quadric(robot)
    sv = np.linalg.svd(q, compute_uv=False)
    assert sv[1] <= 1e-10 * sv[0]                        # rank 1: Q = c n_e n_e^T
    n_e = np.append(robot.plane_normal, -robot.plane_normal @ robot.plane_point)
    c = n_e @ q @ n_e
    assert np.allclose(q, c * np.outer(n_e, n_e), rtol=0, atol=1e-10 * sv[0])
    on = _points_on_plane(rng, robot.plane_point, robot.plane_normal, 300)
    assert np.max(np.abs(quadric_value(robot, on))) < 1e-10 * scale
    off = random_points(rng, 2000)
    off = off[np.abs(robot.height_below_plane(off)) > 1e-3]
    val = quadric_value(robot, off)
    assert np.all(np.sign(val) == np.sign(c)) and abs(c) > 0
    assert np.allclose(val, c * robot.height_below_plane(off) ** 2, rtol=1e-9)


def test_d_parallel_to_pi_gives_sigma_equal_pi_hexagon():
    """Sec. 5.2 with the Sec. 7 layout: Sigma = Pi (Eq. 28)."""
    robot = hexagon()
    _check_sigma_is_pi(robot, np.random.default_rng(5))
    # Eq. 28 as printed: det A' = -(Lambda Lambda_a^T)_33 z^2 -- opposite sign.
    d, a = robot.d, robot.astar
    Lam = np.column_stack([np.cross(d[1], d[2]), np.cross(d[2], d[0]), np.cross(d[0], d[1])])
    eq28 = -(Lam @ np.cross(d, a))[2, 2]
    assert np.isclose(constraint_quadric(robot)[2, 2], -eq28, rtol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_d_parallel_to_tilted_pi_gives_sigma_equal_pi(seed):
    rng = np.random.default_rng(200 + seed)
    astar = random_astar(rng, tilt=0.5)
    n = np.cross(astar[1] - astar[0], astar[2] - astar[0])
    b = np.empty((6, 3))
    offset = rng.uniform(-0.1, 0.1, 3)                   # B_i need not be coplanar with P
    for k in range(3):
        dk = np.cross(n, rng.normal(size=3))
        dk *= rng.uniform(0.2, 0.5) / np.linalg.norm(dk)
        base = rng.uniform(-0.1, 0.1, 3) + offset
        b[2 * k], b[2 * k + 1] = base + dk / 2, base - dk / 2
    robot = robot_from(astar, b)
    assert np.allclose(robot.d @ robot.plane_normal, 0, atol=1e-12)
    _check_sigma_is_pi(robot, rng)


# ------------------------------------------------------------------ SEW prism
def test_prism_of_the_hexagon_layout():
    robot = hexagon()
    top = sew_prism(robot)
    assert np.allclose(top, robot.astar)
    # A* are the side midpoints of the frame triangle (side 1.2): medial
    # triangle of side 0.6, inradius 0.6 / (2 sqrt 3), centroid on the axis.
    assert np.isclose(sew_inradius(robot), 0.6 / (2 * np.sqrt(3)))
    assert np.allclose(sew_centroid(robot), 0, atol=1e-15)
    assert np.allclose(sew_incenter(robot), 0, atol=1e-15)


def test_prism_refuses_a_general_layout():
    with pytest.raises(ValueError, match="special"):
        sew_prism(general_layout(0))


@pytest.mark.parametrize("make", ["hexagon", "special0", "special1", "special2"])
def test_prism_membership_is_the_static_workspace(make):
    robot = hexagon() if make == "hexagon" else special_layout(int(make[-1]))
    assert robot.special
    rng = np.random.default_rng(7)
    lo, hi = workspace_box(robot, bottom=robot.astar[:, 2].min() - 1.5)
    pad = 0.2 * (hi - lo)
    p = rng.uniform(lo - pad, hi + pad, (20000, 3))
    want = in_static_workspace(robot, p)
    got = in_prism(robot, p)
    assert 0.15 < want.mean() < 0.85                     # both classes well represented
    assert np.array_equal(got, want)


def test_prism_tolerance_grows_and_shrinks():
    robot = hexagon()
    r = sew_inradius(robot)
    # The top edge of the medial triangle is the line y = r.
    p = np.array([[0.0, 0.0, -0.5], [0.0, r + 0.01, -0.5], [0.0, r - 0.01, -0.5]])
    assert in_prism(robot, p).tolist() == [True, False, True]
    assert in_prism(robot, p, tol=0.02).tolist() == [True, True, True]
    assert in_prism(robot, p, tol=-0.02).tolist() == [True, False, False]


def test_incenter_circle_touches_the_edges():
    robot = special_layout(3)
    c, r = sew_incenter(robot), sew_inradius(robot)
    ang = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    ring = np.c_[c[0] + r * np.cos(ang), c[1] + r * np.sin(ang),
                 np.full(ang.size, robot.astar[:, 2].min() - 1.0)]
    assert np.all(in_prism(robot, ring, tol=1e-12))
    assert not np.all(in_prism(robot, ring, tol=-1e-4))


# ------------------------------------------------------------------ volumes
@pytest.mark.parametrize("make, depth", [("hexagon", None), ("hexagon", 1.0),
                                         ("special1", 1.2), ("special2", None)])
def test_monte_carlo_volume_matches_the_prism(make, depth):
    robot = (hexagon(limits=Limits(cable_length=(0.2, 5.0))) if make == "hexagon"
             else special_layout(int(make[-1])))
    bottom = None if depth is None else robot.astar[:, 2].min() - depth
    vol, err = static_workspace_volume(robot, n=400_000, seed=1, bottom=bottom)
    want = sew_prism_volume(robot, default_bottom(robot) if bottom is None else bottom)
    assert 0 < err < 0.004 * want
    assert abs(vol - want) < 4 * err


def test_default_bottom_uses_the_maximum_cable_length():
    robot = hexagon(limits=Limits(cable_length=(0.2, 3.0)))
    assert default_bottom(robot) == pytest.approx(-3.0)
    lo, hi = workspace_box(robot)
    assert lo[2] == pytest.approx(-3.0) and hi[2] == pytest.approx(0.0)
    # Above it nothing is reachable: the floor is below every reachable point.
    p = np.array([[0.0, 0.0, -3.0 - 1e-9]])
    assert not in_reachable_workspace(robot, p)[0]


def test_prism_volume_closed_form_and_clipping():
    robot = special_layout(1)
    a = robot.astar
    v = a[:, :2]
    e1, e2 = v[1] - v[0], v[2] - v[0]
    area = 0.5 * abs(e1[0] * e2[1] - e1[1] * e2[0])
    bottom = a[:, 2].min() - 0.7
    assert sew_prism_volume(robot, bottom) == pytest.approx(area * (a[:, 2].mean() - bottom))
    assert sew_prism_volume(robot, a[:, 2].max() + 0.1) == 0.0
    # A floor between the A*: compare with a fine midpoint quadrature.
    mid = np.sort(a[:, 2])[1]
    n = 1500
    lo, hi = v.min(axis=0), v.max(axis=0)
    gx, gy = np.meshgrid(*[np.linspace(low, h, n, endpoint=False) + (h - low) / (2 * n)
                           for low, h in zip(lo, hi)])
    xy = np.c_[gx.ravel(), gy.ravel()]
    inside = in_prism(robot, np.c_[xy, np.full(len(xy), a[:, 2].min() - 10)])
    n_, c = robot.plane_normal, robot.plane_point
    ztop = c[2] - ((xy[:, 0] - c[0]) * n_[0] + (xy[:, 1] - c[1]) * n_[1]) / n_[2]
    cell = np.prod((hi - lo) / n)
    quad = np.sum(np.clip(ztop - mid, 0, None) * inside) * cell
    assert sew_prism_volume(robot, mid) == pytest.approx(quad, rel=2e-3)
    vol, err = static_workspace_volume(robot, n=100_000, seed=4, bottom=mid)
    assert abs(vol - quad) < 4 * err


def test_general_sew_is_inside_the_prism():
    robot = general_layout(0)
    lo, hi = workspace_box(robot, bottom=-1.5)
    p = np.random.default_rng(9).uniform(lo - 0.3, hi + 0.3, (20000, 3))
    sew = in_static_workspace(robot, p)
    assert sew.any() and np.all(in_prism(robot, p)[sew])
    vol, err = static_workspace_volume(robot, n=50_000, bottom=-1.5)
    assert 0 < vol < sew_prism_volume(robot, -1.5)


# ------------------------------------------------------------------ RW
@pytest.mark.parametrize("make", ["hexagon", "general"])
def test_reachable_workspace_matches_cable_lengths(make):
    limits = Limits(cable_length=(0.6, 1.4))
    robot = hexagon(limits=limits) if make == "hexagon" else general_layout(5, limits=limits)
    p = np.random.default_rng(8).uniform([-1.5, -1.5, -1.6], [1.5, 1.5, 0.4], (20000, 3))
    rho = robot.cable_lengths(p)
    want = np.all((rho >= 0.6) & (rho <= 1.4), axis=1) & (robot.height_below_plane(p) > 0)
    got = in_reachable_workspace(robot, p)
    assert 0.05 < want.mean() < 0.95
    assert np.array_equal(got, want)
    # Explicit limits override the robot's; none at all leaves "below Pi".
    assert np.array_equal(in_reachable_workspace(robot, p, (0.0, np.inf)),
                          robot.height_below_plane(p) > 0)
    bare = Robot(robot.frame, robot.platform, 2.0)
    assert np.array_equal(in_reachable_workspace(bare, p), robot.height_below_plane(p) > 0)


# ------------------------------------------------------------------ Omega
def _coplanarity(robot, i, k, p):
    """(a_k - a_i) . (u_i x u_k) for the lines of cables i, k (0-based),
    u = a* - p their directions: zero iff the lines are coplanar."""
    ui = robot.astar[i // 2] - p
    uk = robot.astar[k // 2] - p
    return np.cross(ui, uk) @ (robot.frame[k] - robot.frame[i])


@pytest.mark.parametrize("seed", range(5))
def test_omega_planes_are_where_cables_are_coplanar(seed):
    robot = general_layout(seed)
    planes = interference_planes(robot)
    assert len(planes) == 12
    assert [pl.cables for pl in planes] == [(i + 1, k + 1) for i in range(6)
                                            for k in range(i + 1, 6) if i // 2 != k // 2]
    rng = np.random.default_rng(seed)
    for pl in planes:
        assert pl.is_plane
        i, k = pl.cables[0] - 1, pl.cables[1] - 1
        assert np.isclose(np.linalg.norm(pl.normal), 1.0)
        # Both a*_i and a*_k are on Omega_ik (zero-length cable, case c).
        assert abs(pl.signed_distance(robot.astar[i // 2])[0]) < 1e-12
        assert abs(pl.signed_distance(robot.astar[k // 2])[0]) < 1e-12
        on = _points_on_plane(rng, pl.point, pl.normal, 200)
        size = np.linalg.norm(robot.frame[k] - robot.frame[i]) * \
            np.linalg.norm(robot.astar[i // 2] - on, axis=1) * \
            np.linalg.norm(robot.astar[k // 2] - on, axis=1)
        assert np.max(np.abs(_coplanarity(robot, i, k, on)) / size) < 1e-10
        # Off the plane the triple product is |Delta a x d| times the distance.
        off = on + rng.uniform(0.05, 0.5, (200, 1)) * rng.choice([-1, 1], (200, 1)) * pl.normal
        trip = _coplanarity(robot, i, k, off)
        gain = np.linalg.norm(np.cross(robot.frame[k] - robot.frame[i],
                                       robot.platform[k] - robot.platform[i]))
        assert np.allclose(np.abs(trip), gain * np.abs(pl.signed_distance(off)), rtol=1e-9)
        assert np.min(np.abs(trip) / size) > 1e-6


def test_omega_for_the_hexagon_layout_is_pi_or_always_coplanar():
    """Sec. 6: with all A_i on a plane and all B_i on a parallel one, every
    Omega_ik is Pi; the hexagon's neighbouring cables are parallel to the
    A* side (case b) and never cross for platform_radius > frame_side / 2."""
    robot = hexagon()
    planes = interference_planes(robot)
    kinds = {pl.cables: pl.kind for pl in planes}
    assert sorted(c for c, kd in kinds.items() if kd == "always_coplanar") == \
        [(1, 4), (1, 6), (2, 3), (2, 5), (3, 6), (4, 5)]
    for pl in planes:
        if pl.is_plane:
            assert np.allclose(pl.normal, robot.plane_normal)
            assert abs(pl.signed_distance(robot.plane_point)[0]) < 1e-12
        else:
            assert pl.always_cross is False
            with pytest.raises(ValueError):
                pl.signed_distance(np.zeros(3))
            # Case b: the cable lines are coplanar at every pose.
            i, k = pl.cables[0] - 1, pl.cables[1] - 1
            p = np.random.default_rng(0).uniform(-2, 2, (50, 3))
            assert np.allclose(_coplanarity(robot, i, k, p), 0, atol=1e-12)


def test_omega_markers_for_coincident_points():
    """Case a of Sec. 6 on raw geometry (a Robot rejects these designs)."""
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    astar = frame[0::2] - platform[0::2]
    b = np.random.default_rng(1).uniform(-0.2, 0.2, (6, 3))
    b[2] = b[0]                                          # B_1 = B_3
    a = astar[PAIR] + b
    a[5] = a[0].copy()                                   # A_1 = A_6 (b_6 follows)
    b[5] = a[5] - astar[2]
    fake = SimpleNamespace(frame=a, platform=b, plane_normal=np.array([0, 0, 1.0]))
    kinds = {pl.cables: pl.kind for pl in interference_planes(fake)}
    assert kinds[(1, 3)] == "coincident_attachment"
    assert kinds[(1, 6)] == "coincident_exit"
    assert kinds[(2, 4)] == "plane"


# ------------------------------------------------------------------ plot
@pytest.mark.parametrize("make", ["hexagon", "general"])
def test_plot_workspace_writes_a_png(make, tmp_path):
    import matplotlib
    from planner.plots import plot_workspace
    backend = matplotlib.get_backend()
    limits = Limits(cable_length=(0.3, 1.6))
    robot = hexagon(limits=limits) if make == "hexagon" else general_layout(0, limits=limits)
    t = np.linspace(0, 2 * np.pi, 50)
    path = np.c_[0.5 * np.cos(t), 0.5 * np.sin(t), np.full(50, -0.9)]
    out = plot_workspace(robot, tmp_path / "sub" / "ws.png", path_points=path, samples=5000)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 50_000
    assert matplotlib.get_backend() == backend
