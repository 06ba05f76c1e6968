"""Mirror symmetry of a robot: a vertical plane that maps it onto itself.

The reflection across a vertical plane with unit normal n through a point c,

    p' = c + R (p - c),   R = I - 2 n n^T,

maps a robot onto itself when it carries every cable (frame point A and
platform point B, a vector from P) onto a cable of the same parallelogram
pair as the image of its own pair's partner, with the same stiffness, and
leaves the inertia, the centre-of-mass offset and the home pose unchanged
(every other property of a robot is one number for all cables).  Gravity is
vertical, so R commutes with it: if p(t) is a motion of such a robot, so is
c + R (p(t) - c), with the tension of each cable i equal to that of its
image pi(i) in the original motion (paper Eq. 4 is covariant under R and
the relabelling pi).  Every limit, margin and simulated tension of the
mirrored motion is the original's on the relabelled cables: a rest-to-rest
swing from c to a point and back has the duration, the binding and the
blocking constraint of the swing to the point's mirror image.

The Sec. 7 robot (a triangle-hexagon layout) is symmetric about the three
vertical planes through the frame triangle's medians; its reach map about
one of them (:mod:`planner.studies.reach`) is computed for one half only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional

import numpy as np

if TYPE_CHECKING:
    from .robot import Robot
from numpy.typing import ArrayLike

#: Relative tolerance of the symmetry test (of the robot's largest length).
TOLERANCE = 1e-9

#: The candidate normals: the planes that map a square grid onto itself,
#: x = c_x, y = c_y and the two diagonals.
GRID_NORMALS = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0),
                (1.0 / np.sqrt(2.0), -1.0 / np.sqrt(2.0), 0.0),
                (1.0 / np.sqrt(2.0), 1.0 / np.sqrt(2.0), 0.0))


def reflection(normal: ArrayLike) -> np.ndarray:
    """R = I - 2 n n^T of a plane of unit normal ``normal`` (shape (3,)):
    the map of vectors (velocities, accelerations, jerks, platform points),
    shape (3, 3), symmetric."""
    n = np.asarray(normal, dtype=float)
    return np.eye(3) - 2.0 * np.outer(n, n)


def reflect(points: ArrayLike, normal: ArrayLike, through: ArrayLike) -> np.ndarray:
    """Mirror images of points across the plane of ``normal`` through ``through``.

    Parameters
    ----------
    points : array_like, shape (N, 3) or (3,)
        m.
    normal : array_like, shape (3,)
        Unit normal of the plane.
    through : array_like, shape (3,)
        A point of the plane, m.

    Returns
    -------
    ndarray, the shape of ``points``
    """
    p = np.asarray(points, dtype=float)
    n = np.asarray(normal, dtype=float)
    d = (p - np.asarray(through, dtype=float)) @ n
    return p - 2.0 * d[..., None] * n


def cable_permutation(robot: Robot, normal: ArrayLike, through: ArrayLike) -> Optional[np.ndarray]:
    """The relabelling pi of the cables by the reflection, or None when the
    reflection does not map the robot onto itself (module docstring).

    Parameters
    ----------
    robot : Robot
    normal : array_like, shape (3,)
        Unit normal of a vertical plane.
    through : array_like, shape (3,)
        A point of the plane, m.

    Returns
    -------
    ndarray of int, shape (6,), or None
        pi[i]: the cable that cable i's mirror image is.
    """
    n = np.asarray(normal, dtype=float)
    if abs(n[2]) > TOLERANCE or robot.uncertainty is not None:
        return None
    r = reflection(n)
    scale = max(1.0, float(np.abs(robot.frame).max()), float(np.abs(robot.platform).max()))
    tol = TOLERANCE * scale
    frame = reflect(robot.frame, n, through)
    platform = robot.platform @ r.T
    gap = (np.abs(frame[:, None, :] - robot.frame[None, :, :]).max(axis=2)
           + np.abs(platform[:, None, :] - robot.platform[None, :, :]).max(axis=2))
    pi = np.argmin(gap, axis=1)
    if gap[np.arange(6), pi].max() > tol or len(set(pi.tolist())) != 6:
        return None
    if any(pi[2 * k] // 2 != pi[2 * k + 1] // 2 for k in range(3)):
        return None                              # a pair must map onto a pair
    stiffness = np.asarray(robot.elasticity.stiffness, dtype=float)
    if not np.allclose(stiffness[pi], stiffness, rtol=TOLERANCE, atol=0.0):
        return None
    inertia = np.asarray(robot.inertia, dtype=float)
    if np.abs(r @ inertia @ r.T - inertia).max() > TOLERANCE * max(1.0, np.abs(inertia).max()):
        return None
    if np.abs(r @ robot.com_offset - robot.com_offset).max() > tol:
        return None
    if np.abs(reflect(robot.home, n, through) - robot.home).max() > tol:
        return None
    return pi


def mirror_plane(robot: Robot, through: ArrayLike) -> Optional[np.ndarray]:
    """The first of :data:`GRID_NORMALS` whose vertical plane through
    ``through`` maps the robot onto itself (:func:`cable_permutation`), or None.

    Returns
    -------
    ndarray, shape (3,), or None
        The plane's unit normal.
    """
    for normal in GRID_NORMALS:
        if cable_permutation(robot, normal, through) is not None:
            return np.array(normal)
    return None
