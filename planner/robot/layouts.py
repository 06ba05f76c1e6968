"""The layout of paper Sec. 7 (:func:`triangle_hexagon_layout`): frame and
platform points of the special architecture, also importable from
:mod:`planner.robot.robot`."""

from __future__ import annotations

import numpy as np

from ..errors import real_number


def triangle_hexagon_layout(frame_side: float, platform_radius: float,
                            frame_height: float = 0.0) -> tuple:
    """Frame and platform points of the layout of paper Sec. 7.

    The auxiliary points A*_12, A*_34, A*_56 sit at the midpoints of the sides
    of an equilateral triangle (side ``frame_side``, centred on the z axis at
    height ``frame_height``), numbered as Eq. 9 assumes.  The platform points
    form a regular hexagon of circumradius ``platform_radius`` centred on P,
    each pair a diameter parallel to its triangle side, so P is the midpoint
    of every B_iB_j (special architecture, sigma = 1/2) and each pair's exit
    points A_i, A_j lie on the line of the side, symmetric about A*_ij.

    With ``platform_radius < frame_side / 2`` (exit points inside the sides)
    the cables of neighbouring hexagon vertices belong to different
    parallelograms and satisfy b_i - b_k = lambda (a*_k - a*_i), 0 < lambda < 1:
    they cross at every pose (paper Sec. 6, footnote 5), which :class:`Robot`
    rejects.  A radius above ``frame_side / 2`` puts the exit points on the
    extensions of the sides and the cables clear each other.

    Parameters
    ----------
    frame_side : float
        Side of the frame triangle, m.
    platform_radius : float
        Circumradius of the platform hexagon, m.
    frame_height : float
        z of the frame plane, m.

    Returns
    -------
    frame, platform : ndarray, shape (6, 3)
        a_i and b_i in the cable order 1..6.

    Raises
    ------
    TypeError
        For an argument that is not a real number.
    """
    caller = "triangle_hexagon_layout"
    frame_side = real_number(frame_side, "frame_side", caller)
    platform_radius = real_number(platform_radius, "platform_radius", caller)
    frame_height = real_number(frame_height, "frame_height", caller)
    inradius = frame_side / (2 * np.sqrt(3))
    frame = np.empty((6, 3))
    platform = np.empty((6, 3))
    for k in range(3):
        # Side midpoints at -90, 30, 150 degrees: counter-clockwise from above.
        phi = np.deg2rad(-90 + 120 * k)
        mid = np.array([inradius * np.cos(phi), inradius * np.sin(phi), frame_height])
        along = np.array([-np.sin(phi), np.cos(phi), 0.0])  # side direction
        b = platform_radius * along
        platform[2 * k], platform[2 * k + 1] = b, -b
        frame[2 * k], frame[2 * k + 1] = mid + b, mid - b
    return frame, platform
