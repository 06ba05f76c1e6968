"""The workspace figure's singular sets (planner.plots.workspace): the quadric
Sigma drawn where det A' vanishes, plane Pi for a special layout, and the
traces of the interference planes on their planes."""

import numpy as np

from planner.robot.workspace import interference_planes

from test_plots import general, sec7


def _det_a_prime(robot, p):
    """det[d_k x (a*_k - p)] straight from Eq. 21 (not the quadric's matrix)."""
    c = np.cross(robot.d[None], robot.astar[None] - p[:, None, :])
    return np.linalg.det(c)


def test_the_workspace_figure_draws_sigma_where_det_a_prime_vanishes():
    from planner.plots import SIGMA_COLOUR, new_figure
    from planner.plots.workspace import draw_sigma
    robot = general()
    # every vertex of the sections drawn within one grid step of a sign change
    # of det A' computed straight from Eq. 21
    fig = new_figure((4, 4))
    ax, top = fig.add_subplot(1, 2, 1, projection="3d"), fig.add_subplot(1, 2, 2)
    centre, half = robot.astar.mean(axis=0), 2.0
    heights = draw_sigma(ax, top, robot, centre, half, -3.0, -1.0)
    sections = [c for c in ax.collections if c.get_paths()]
    assert len(heights) >= 3 and len(sections) == len(heights)
    step = 2 * half / 119
    for z, c in zip(heights, sections):
        assert np.allclose(c.get_edgecolor()[0][:3], tuple(int(SIGMA_COLOUR[k:k + 2], 16) / 255
                                                           for k in (1, 3, 5)))
        xy = np.vstack([path.vertices for path in c.get_paths()])
        assert len(xy) > 10
        p = np.c_[xy, np.full(len(xy), z)]
        assert np.all(robot.height_below_plane(p) > 0)              # below Pi only
        around = np.stack([_det_a_prime(robot, p + step * np.r_[dx, dy, 0.0])
                           for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (0, 0))])
        assert np.all((around.min(axis=0) <= 0) & (around.max(axis=0) >= 0))


def test_sigma_of_a_special_layout_is_plane_pi():
    """What the workspace figure says of a special layout: det A' = k h^2."""
    from planner.plots.workspace import sigma_is_plane_pi
    robot = sec7()
    assert sigma_is_plane_pi(robot) and not sigma_is_plane_pi(general())
    p = np.array([[0.1, 0.2, -0.7], [0.0, 0.0, -2.0], [0.3, -0.2, -0.1]])
    h = robot.height_below_plane(p)
    det = _det_a_prime(robot, p)
    assert np.allclose(det / h ** 2, det[0] / h[0] ** 2)      # k h^2: zero only on Pi
    assert abs(_det_a_prime(robot, robot.astar.mean(axis=0)[None])[0]) < 1e-12


def test_interference_traces_lie_on_their_planes():
    from planner.plots.workspace import plane_trace
    robot = general()
    centre, half = robot.astar.mean(axis=0), 3.0
    n = 0
    for plane in interference_planes(robot):
        if not plane.is_plane:
            continue
        seg = plane_trace(plane, -1.7, centre, half)
        if seg is None:
            continue
        n += 1
        assert np.allclose(plane.signed_distance(seg), 0.0, atol=1e-12)
        assert np.allclose(seg[:, 2], -1.7)
        assert np.all(np.abs(seg[:, :2] - centre[:2]) <= half + 1e-12)
        # cables i and k are coplanar at the trace's points: Eq. 29 independently
        i, k = plane.cables[0] - 1, plane.cables[1] - 1
        for p in seg:
            u = robot.frame[i] - (p + robot.platform[i])          # along cable i
            w = robot.frame[k] - (p + robot.platform[k])          # along cable k
            gap = robot.frame[k] - robot.frame[i]
            size = np.linalg.norm(u) * np.linalg.norm(w) * np.linalg.norm(gap)
            assert abs(np.dot(np.cross(u, w), gap)) <= 1e-9 * size
    assert n >= 6
