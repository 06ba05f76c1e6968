"""The timing constraints along a path, linear in (u, x) = (s-ddot, s-dot^2).

Along p(s), pdd = p' u + p'' x, so each cable tension tau_i = L_i(p) (pdd -
g) and each winch acceleration rho'' = (|p'_perp|^2 / rho - e.p'') x -
(e.p') u are linear in (u, x); the winch speed |rho'| = |e.p'| sqrt(x)
bounds x.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

import numpy as np
from numpy.typing import ArrayLike

from ...feasibility.constraints import CONSTRAINTS
from ...robot.kinetostatics import evaluate_rows
from ...robot.robot import PAIR_NAMES
from ...robot.winch import motor_scale

if TYPE_CHECKING:
    from ...robot.robot import Robot


@dataclass
class Rows:
    """The timing constraints at N path points, linear in (u, x).

    Row r at point n reads lo[r] <= A[n, r] u + B[n, r] x + C[n, r] <= hi[r],
    with u = s-ddot (m/s^2) and x = s-dot^2 (m^2/s^2).

    Attributes
    ----------
    A, B, C : ndarray, shape (N, R)
        Tension rows in N, winch-acceleration rows in rad/s^2 at the motor.
    lo, hi : ndarray, shape (R,)
        Bounds (+-inf where there is none).
    labels : list of str
        What each row is, e.g. ``"tension of cable 3"``.
    units : list of str
    xmax : ndarray, shape (N,)
        Winch-speed bound on x, m^2/s^2 (inf without a speed limit).
    xmax_winch : ndarray of int, shape (N,)
        Pair (0, 1, 2) whose speed sets ``xmax``.
    speed_limit : float or None
        The motor speed limit used, rad/s.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    labels: list
    units: list
    xmax: np.ndarray
    xmax_winch: np.ndarray
    speed_limit: Optional[float] = None

    def values(self, u, x):
        """Row values at every point for (u, x) of shape (N,): (N, R)."""
        return self.A * np.asarray(u)[:, None] + self.B * np.asarray(x)[:, None] + self.C


def tension_matrix(robot: Robot, p: ArrayLike) -> np.ndarray:
    """L(p): cable tensions per unit of pdd - g, so tau = L (pdd - g).

    Parameters
    ----------
    robot : Robot
    p : array_like, shape (N, 3)
        Positions, m.

    Returns
    -------
    ndarray, shape (N, 6, 3)
        kg (N per m/s^2).
    """
    p = np.atleast_2d(np.asarray(p, dtype=float))
    g = np.array([0.0, 0.0, -robot.gravity])
    cols = [evaluate_rows(robot, p, np.broadcast_to(g + e, p.shape)).tensions.T
            for e in np.eye(3)]
    return np.stack(cols, axis=2)


def tension_sets(robot: Robot, p: ArrayLike) -> list:
    """The tension matrices the timing must keep within the limits:
    [(L (N, 6, 3), bounds tau_min, bounds tau_max)].

    Without an uncertainty set, L(p) itself.  With one, its mass and CoM
    errors in linear rows (TOPP-RA's constraints are linear in the timing):
    the CoM at the eight corners c0 + r (+-1, +-1, +-1) of the cube around
    the ball |c - c0| <= r, the least mass m (1 - a) against tau_min and the
    greatest m (1 + a) against tau_max.  Every tension is linear in the CoM,
    so the cube's corners bound it over the cube: conservative by at most
    sqrt(3) in the CoM's share, exact in the mass.
    """
    unc = robot.uncertainty
    if unc is None or not (unc.mass or unc.com_offset):
        return [(tension_matrix(robot, p), True, True)]
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) \
        if unc.com_offset else np.zeros((1, 3))
    out = []
    for c in corners:
        shifted = copy.copy(robot)
        shifted.com_offset = robot.com_offset + unc.com_offset * c
        shifted.uncertainty = None
        L = tension_matrix(shifted, p)
        out += [((1.0 - unc.mass) * L, True, False), ((1.0 + unc.mass) * L, False, True)]
    return out


def path_rows(robot: Robot, p: np.ndarray, d1: np.ndarray, d2: np.ndarray,
              backoff: float = 0.0) -> Rows:
    """The tension and winch rows along a path, limits tightened by ``backoff``.

    Parameters
    ----------
    robot : Robot
    p, d1, d2 : ndarray, shape (N, 3)
        p(s), p'(s), p''(s) at N path points (m, -, 1/m).
    backoff : float
        The back-off, a fraction: tension bounds move inwards by backoff m g / 3 (N), the winch
        speed and acceleration limits shrink by the factor 1 - backoff.

    Returns
    -------
    Rows
    """
    g = np.array([0.0, 0.0, -robot.gravity])
    delta = backoff * robot.mass * robot.gravity / 3
    tension, speed, accel = (CONSTRAINTS[k] for k in
                             ("tension", "winch_speed", "winch_acceleration"))
    t_lo, t_hi = tension.bounds(robot, delta)
    A, B, C, lo, hi = [], [], [], [], []
    for L, low, high in tension_sets(robot, p):
        A.append(np.einsum("nij,nj->ni", L, d1))
        B.append(np.einsum("nij,nj->ni", L, d2))
        C.append(np.einsum("nij,j->ni", L, -g))
        lo.append(np.full(6, t_lo if low else -np.inf))
        hi.append(np.full(6, t_hi if high else np.inf))
    labels = [f"tension of cable {i + 1}" for i in range(6)] * len(A)
    units = [tension.unit] * len(labels)
    n = len(p)
    xmax, xarg, vlim = np.full(n, np.inf), np.zeros(n, dtype=int), None
    max_speed, max_acceleration = speed.limit(robot), accel.limit(robot)
    if max_speed is not None or max_acceleration is not None:
        assert robot.winch is not None          # the winch limits apply with a winch only
        scale = motor_scale(robot.winch)
        u = robot.astar[None, :, :] - p[:, None, :]
        rho = np.linalg.norm(u, axis=2)
        e = u / rho[..., None]
        ep = np.einsum("nkc,nc->nk", e, d1)
        if max_acceleration is not None:
            epp = np.einsum("nkc,nc->nk", e, d2)
            perp2 = np.einsum("nc,nc->n", d1, d1)[:, None] - ep ** 2
            amax = accel.bounds(robot, backoff)[1]
            A.append(-scale * ep)
            B.append(scale * (perp2 / rho - epp))
            C.append(np.zeros_like(ep))
            lo.append(np.full(3, -amax))
            hi.append(np.full(3, amax))
            labels += [f"acceleration of winch {nm}" for nm in PAIR_NAMES]
            units += [accel.unit] * 3
        if max_speed is not None:
            vlim = speed.bounds(robot, backoff)[1]
            with np.errstate(divide="ignore"):
                per = (vlim / (scale * np.abs(ep))) ** 2
            xarg = np.argmin(per, axis=1)
            xmax = per[np.arange(n), xarg]
    return Rows(np.hstack(A), np.hstack(B), np.hstack(C), np.concatenate(lo),
                np.concatenate(hi), labels, units, xmax, xarg, vlim)
