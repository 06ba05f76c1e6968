"""The static workspace's prism (paper Sec. 4): the vertical prism under the
triangle A*_12 A*_34 A*_56, bounded above by plane Pi -- the SEW of a special
layout, an outer bound of a general one's (all importable from
:mod:`planner.robot.workspace`).

Conventions as in :mod:`planner.robot.workspace`: positions (N, 3) in metres.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .kinetostatics import as_points as _points

if TYPE_CHECKING:
    from .robot import Robot


def _triangle_xy(robot) -> np.ndarray:
    return robot.astar[:, :2]


def _plane_z(robot, xy) -> np.ndarray:
    """z of plane Pi above the points xy (Pi is never vertical), shape (N,)."""
    n, c = robot.plane_normal, robot.plane_point
    return c[2] - ((xy[:, 0] - c[0]) * n[0] + (xy[:, 1] - c[1]) * n[1]) / n[2]


def _signed_area2(a, b, c) -> np.ndarray:
    """Twice the signed area of triangles (a, b, c) in the xy plane."""
    return ((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1])
            - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))


def sew_prism(robot: Robot) -> np.ndarray:
    """Top vertices of the SEW prism of a special layout (Sec. 4).

    For the special architecture (P on every segment B_iB_j) the tension
    ratios are constant (Eq. 18) and the SEW is where tau_tot >= 0 (Eq. 8)
    with P below Pi: the vertical prism whose top face is the triangle
    A*_12 A*_34 A*_56 on Pi, unbounded below.  Test membership with
    :func:`in_prism`.

    Parameters
    ----------
    robot : Robot

    Returns
    -------
    ndarray, shape (3, 3)
        A*_12, A*_34, A*_56 (rows), m.

    Raises
    ------
    ValueError
        For a general layout: its SEW is the prism minus the poses where
        some sigma leaves [0, 1] (Eq. 16), not a prism; use
        :func:`in_static_workspace` or :func:`static_workspace_volume`.
    """
    if not robot.special:
        raise ValueError("the SEW is a prism only for the special architecture "
                         "(P on every segment B_iB_j, paper Sec. 4); this layout is "
                         "general: use in_static_workspace")
    return robot.astar.copy()


def in_prism(robot: Robot, p: np.ndarray, tol: float = 0.0) -> np.ndarray:
    """Analytic membership of the prism under triangle A*_12 A*_34 A*_56.

    A point is inside when its horizontal projection lies in the projected
    triangle (closed: edges included) and P is strictly below Pi.  This is
    exactly the set where every total tension tau_tot,ij >= 0 at rest
    (Eq. 8, with Eq. 9: mu_ij is proportional to the signed area of the
    projected triangle P A*_kl A*_mn): the SEW of a special layout, and an
    outer bound of the SEW of a general one.

    Parameters
    ----------
    robot : Robot
    p : array_like, shape (N, 3) or (3,)
        Positions, m.
    tol : float
        Margin, m: > 0 grows the prism by ``tol`` (each edge moved out,
        Pi moved up), < 0 shrinks it.  The test is: horizontal distance
        inside every edge >= -tol and depth below Pi h > -tol.

    Returns
    -------
    ndarray of bool, shape (N,)
    """
    p = _points(p, "p", "in_prism")
    v = _triangle_xy(robot)
    xy = p[:, :2]
    orient = np.sign(_signed_area2(v[0], v[1], v[2]))
    inside = np.ones(len(p), dtype=bool)
    for k in range(3):
        a, b = v[k], v[(k + 1) % 3]
        edge = np.linalg.norm(b - a)
        # Signed distance of P's projection from edge k, > 0 inside.
        dist = orient * _signed_area2(a, b, xy) / edge
        inside &= dist >= -tol
    return inside & (robot.height_below_plane(p) > -tol)


def sew_inradius(robot: Robot) -> float:
    """Inradius of the horizontal projection of triangle A*_12 A*_34 A*_56, m.

    r = 2 S / perimeter, S the projected area.  The largest horizontal
    circle that fits inside the SEW prism of a special layout (for a general
    layout the prism only bounds the SEW from outside).
    """
    v = _triangle_xy(robot)
    area2 = abs(float(_signed_area2(v[0], v[1], v[2])))
    perimeter = sum(np.linalg.norm(v[(k + 1) % 3] - v[k]) for k in range(3))
    return area2 / perimeter


def sew_incenter(robot: Robot) -> np.ndarray:
    """Incentre of the projected triangle, lifted onto Pi, shape (3,), m.

    The centre of the circle of :func:`sew_inradius`; the vertical line
    through it is the axis of the largest vertical cylinder in the prism.
    """
    v = _triangle_xy(robot)
    side = np.array([np.linalg.norm(v[(k + 1) % 3] - v[(k + 2) % 3]) for k in range(3)])
    xy = side @ v / side.sum()
    return np.array([xy[0], xy[1], _plane_z(robot, xy[None])[0]])


def sew_centroid(robot: Robot) -> np.ndarray:
    """Centroid of triangle A*_12 A*_34 A*_56 (top face of the prism), m.

    Returns
    -------
    ndarray, shape (3,)
        (a*_12 + a*_34 + a*_56) / 3; it lies on Pi, and the vertical line
        through it is the prism's centroidal axis.
    """
    return robot.astar.mean(axis=0)


def sew_prism_volume(robot: Robot, bottom: float) -> float:
    """Volume of the prism under A*_12 A*_34 A*_56 between z = bottom and Pi.

    V = integral over the projected triangle T of max(z_Pi(x, y) - bottom, 0)
    dx dy; when ``bottom`` is below every A*, V = S (z_c - bottom) with S
    the projected area and z_c the mean z of the A* (z_Pi is linear, so its
    mean over T is its value at the centroid).  A higher ``bottom`` clips T
    to where Pi is above it.

    Parameters
    ----------
    robot : Robot
    bottom : float
        z of the horizontal floor that truncates the prism, m.

    Returns
    -------
    float
        m^3.  It is the SEW volume above ``bottom`` for a special layout.
    """
    poly = [np.append(a[:2], a[2] - bottom) for a in robot.astar]   # (x, y, height)
    # Clip the triangle to height >= 0 (Sutherland-Hodgman, one half-plane).
    clipped = []
    for k in range(len(poly)):
        cur, nxt = poly[k], poly[(k + 1) % len(poly)]
        if cur[2] >= 0:
            clipped.append(cur)
        if (cur[2] >= 0) != (nxt[2] >= 0):
            s = cur[2] / (cur[2] - nxt[2])
            clipped.append(cur + s * (nxt - cur))
    volume = 0.0
    for k in range(1, len(clipped) - 1):          # fan: area x mean height
        a, b, c = clipped[0], clipped[k], clipped[k + 1]
        area = 0.5 * abs(float(_signed_area2(a, b, c)))
        volume += area * (a[2] + b[2] + c[2]) / 3.0
    return volume
