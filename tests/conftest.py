"""Shared robots for the tests."""

import numpy as np
import pytest

from planner import Limits, Robot, Winch, triangle_hexagon_layout


def general_geometry(seed=0, tilt=0.0):
    """A general layout: P off the segments B_iB_j and off the plane of the B_i.

    The A* of the Sec. 7 layout (side 1.2 m), optionally tilted about x, with
    random platform points; a_i = a*_k + b_i keeps every pair a parallelogram.
    """
    rng = np.random.default_rng(seed)
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    astar = frame[0::2] - platform[0::2]
    c, s = np.cos(tilt), np.sin(tilt)
    astar = astar @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]]).T
    b = rng.uniform(-0.25, 0.25, (6, 3)) + [0.0, 0.0, 0.08]
    a = astar[np.arange(6) // 2] + b
    return a, b


def general_robot(seed=0, tilt=0.0, **kw):
    a, b = general_geometry(seed, tilt)
    return Robot(a, b, kw.pop("mass", 3.0), limits=kw.pop("limits", Limits(tension=(0.0, 500.0))), **kw)


@pytest.fixture
def special():
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    return Robot(frame, platform, 2.0,
                 limits=Limits(tension=(0.5, 200.0), cable_length=(0.2, 5.0)),
                 winch=Winch(0.05, gear_ratio=10.0, max_speed=500.0, max_acceleration=1e4))


@pytest.fixture
def general():
    return general_robot()


def direct_tensions(robot, p, pdd, com=(0.0, 0.0, 0.0), mass=None):
    """The six tensions from the full 6x6 system of paper Eq. 4, one sample,
    with the centre of mass at P + ``com`` (the moments about P then equal
    m com x (pdd - g)) and the mass ``mass`` (default the robot's)."""
    u = robot.frame - p - robot.platform
    e = u / np.linalg.norm(u, axis=1)[:, None]
    m = np.vstack([e.T, np.cross(robot.platform, e).T])
    force = (robot.mass if mass is None else mass) * (pdd - np.array([0.0, 0.0, -robot.gravity]))
    rhs = np.concatenate([force, np.cross(com, force)])
    return np.linalg.solve(m, rhs)


def below_plane(robot, n, rng, depth=(0.3, 2.0), spread=1.0):
    """n random points below plane Pi."""
    pts = robot.plane_point + rng.uniform(-spread, spread, (n, 3))
    h = robot.height_below_plane(pts)
    want = rng.uniform(*depth, n)
    return pts - ((want - h) / robot.plane_normal[2])[:, None] * np.array([0, 0, 1.0])
