"""Cable interference (paper Sec. 6): the planes Omega_ik of Eq. 29.

Cables i and k of different parallelograms can touch only where they are
coplanar: for P on the plane Omega_ik through a*_i = a_i - b_i with normal
(a_k - a_i) x (b_k - b_i).  :func:`interference_planes` lists the twelve
loci, with the degenerate cases of Sec. 6 (coincident exit or attachment
points, cables coplanar at every pose) as markers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

import numpy as np
from numpy.typing import ArrayLike

from .kinetostatics import as_points

if TYPE_CHECKING:
    from .robot import Robot

#: Relative size below which a cross product of two vectors counts as zero
#: (the vectors are parallel), |u x v| <= PARALLEL_RTOL |u| |v|.
PARALLEL_RTOL = 1e-9
#: Distance below which two frame or platform points coincide, m.
COINCIDENT_TOL = 1e-9


@dataclass(frozen=True)
class InterferencePlane:
    """The locus Omega_ik of P where cables i and k are coplanar (Eq. 29).

    Attributes
    ----------
    cables : (int, int)
        The two cable numbers, 1-based, i < k, from different parallelograms.
    kind : str
        ``"plane"``: the general case, Omega_ik is the plane below.
        ``"coincident_exit"``: A_i = A_k (case a): the cables meet there.
        ``"coincident_attachment"``: B_i = B_k (case a): they meet there.
        ``"always_coplanar"``: Delta a_ki parallel to d_ki (case b): the
        cables are coplanar at every pose; they then either always or never
        cross (footnote 5), see ``always_cross``.
        (Case c, zero length of cable i at P = a*_i, is a point on every
        plane Omega_ik, not a separate kind.)
    point : ndarray, shape (3,) or None
        A point of the plane, a*_i = a_i - b_i, m (a*_k is on it too).
    normal : ndarray, shape (3,) or None
        Unit normal (Delta a_ki x d_ki) / |.|, oriented so that its
        component along the upward normal of Pi is >= 0.
    always_cross : bool or None
        For ``"always_coplanar"``: whether the cable segments cross at every
        pose (a valid :class:`Robot` rejects that); None otherwise.
    """

    cables: tuple
    kind: str
    point: Optional[np.ndarray] = None
    normal: Optional[np.ndarray] = None
    always_cross: Optional[bool] = None

    @property
    def is_plane(self) -> bool:
        return self.kind == "plane"

    def signed_distance(self, p: ArrayLike) -> np.ndarray:
        """Signed distance of P from Omega_ik, m, shape (N,).

        Raises
        ------
        ValueError
            When Omega_ik is not a plane (``kind != "plane"``).
        """
        if not self.is_plane:
            raise ValueError(f"cables {self.cables}: Omega is not a plane ({self.kind})")
        return (as_points(p) - self.point) @ self.normal


def interference_planes(robot: Robot) -> list:
    """The 12 loci Omega_ik of Eq. 29, one per pair of cables of different
    parallelograms.

    Cables i and k (lines through A_i and A_k with directions a*_i - p and
    a*_k - p) are coplanar iff (Delta a_ki x d_ki) . (p - a_i + b_i) = 0
    (Eq. 29), with Delta a_ki = a_k - a_i and d_ki = b_k - b_i.  In the
    general case this is the plane through a*_i (and a*_k) with normal
    Delta a_ki x d_ki; cases (a)-(b) of Sec. 6 are returned as markers.
    Coplanarity is necessary for contact, not sufficient: the verifier's
    segment distance is the real check.

    Parameters
    ----------
    robot : Robot
        Uses ``frame`` (6, 3), ``platform`` (6, 3) and ``plane_normal``.

    Returns
    -------
    list of InterferencePlane
        12 entries, in the order (1,3), (1,4), (1,5), (1,6), (2,3), ...,
        (4,6), cable numbers 1-based.
    """
    a = np.asarray(robot.frame, dtype=float)
    b = np.asarray(robot.platform, dtype=float)
    up = np.asarray(robot.plane_normal, dtype=float)
    out = []
    for i in range(6):
        for k in range(i + 1, 6):
            if i // 2 == k // 2:
                continue
            cables = (i + 1, k + 1)
            da = a[k] - a[i]                                   # Delta a_ki
            db = b[k] - b[i]                                   # d_ki
            if np.linalg.norm(da) <= COINCIDENT_TOL:
                out.append(InterferencePlane(cables, "coincident_exit"))
                continue
            if np.linalg.norm(db) <= COINCIDENT_TOL:
                out.append(InterferencePlane(cables, "coincident_attachment"))
                continue
            normal = np.cross(da, db)                          # Eq. 29
            size = np.linalg.norm(normal)
            if size <= PARALLEL_RTOL * np.linalg.norm(da) * np.linalg.norm(db):
                # Footnote 5: same s on both cables where
                # (1 - s)(a*_i - a*_k) + (b_i - b_k) = 0, whatever p is.
                dstar = (a[k] - b[k]) - (a[i] - b[i])          # a*_k - a*_i
                dd = -db                                       # b_i - b_k
                nn = float(np.dot(dstar, dstar))
                cross = (nn > 0 and np.linalg.norm(np.cross(dstar, dd)) <= 1e-9 * nn
                         and -1e-12 <= np.dot(dd, dstar) / nn <= 1 + 1e-12)
                out.append(InterferencePlane(cables, "always_coplanar",
                                             always_cross=bool(cross)))
                continue
            normal = normal / size
            if normal @ up < 0:
                normal = -normal
            out.append(InterferencePlane(cables, "plane", point=a[i] - b[i], normal=normal))
    return out
