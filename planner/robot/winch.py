"""Cable-length rates and winch angles.

A pair's cables share the length rho_k = |a*_k - p| (Sec. 2), wound by one
winch.  With u = a*_k - p, e = u / rho, v = pd, a = pdd, j = pddd and
v_perp = v - (e.v) e, q = |v_perp|^2:

- rho'   = -e.v
- rho''  = q / rho - e.a
- rho''' = (q' + v_perp.a) / rho + q (e.v) / rho^2 - e.j,
  with q' = 2 v.a + 2 (e.v) (q / rho - e.a)

A drum pays out r_eff = sqrt(r^2 + (pitch / 2 pi)^2) of cable per radian,
the motor turns gear_ratio times the drum; the drum commands the geometric
length less the fed-forward stretch (:mod:`planner.robot.elastic`).

One definition, two evaluations (as in :mod:`planner.robot.kinetostatics`): the
formulas are written once, in :func:`_pair_rates`, on vectors given as
3-tuples of components.  numpy arrays of shape (N,) as components evaluate N
samples at once (:func:`cable_rates`, used by the verifier); CasADi scalars
give the expressions of the winch speed, acceleration and jerk constraints
of the optimisers (:func:`symbolic_rates`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional

import numpy as np
from numpy.typing import ArrayLike

from . import vec3

if TYPE_CHECKING:
    from .robot import Robot
    from .hardware import Winch


def _rows(x):
    return np.atleast_2d(np.asarray(x, dtype=float))


def _pair_rates(astar_k, p, v, a, j, sqrt):
    """rho, rho', rho'', rho''' of one pair; None for the orders not given.

    ``astar_k`` is a 3-tuple of floats, ``p``, ``v``, ``a``, ``j`` are
    3-tuples of components (numpy arrays of one shape or CasADi scalars;
    ``a`` and ``j`` may be None); ``sqrt`` is the matching square root.

    Written through R = rho^2 = u.u, whose derivatives are polynomials
    (u' = -v): R' = -2 u.v, R'' = 2 v.v - 2 u.a, R''' = 6 v.a - 2 u.j; then
    rho' = R' / (2 rho), rho'' = (R'' - 2 rho'^2) / (2 rho) and
    rho''' = (R''' - 6 rho' rho'') / (2 rho): the formulas of the module
    docstring rearranged, short expressions for the optimisers.
    """
    u = vec3.sub(astar_k, p)
    rho = sqrt(vec3.dot(u, u))
    half = 0.5 / rho
    rho_d = -2.0 * vec3.dot(u, v) * half
    if a is None:
        return rho, rho_d, None, None
    rho_dd = (2.0 * vec3.dot(v, v) - 2.0 * vec3.dot(u, a) - 2.0 * rho_d * rho_d) * half
    if j is None:
        return rho, rho_d, rho_dd, None
    rho_ddd = (6.0 * vec3.dot(v, a) - 2.0 * vec3.dot(u, j) - 6.0 * rho_d * rho_dd) * half
    return rho, rho_d, rho_dd, rho_ddd


def cable_rates(robot: Robot, p: np.ndarray, v: np.ndarray, a: Optional[np.ndarray] = None,
                j: Optional[np.ndarray] = None) -> tuple:
    """Pair cable lengths and their time derivatives.

    Parameters
    ----------
    robot : Robot
    p, v : array_like, shape (N, 3)
        Position (m) and velocity (m/s) of P.
    a, j : array_like, shape (N, 3), optional
        Acceleration (m/s^2) and jerk (m/s^3); each derivative that needs
        them is None when they are not given.

    Returns
    -------
    rho, rho_d, rho_dd, rho_ddd : ndarray, shape (N, 3) or None
        m, m/s, m/s^2, m/s^3 for the pairs 12, 34, 56.
    """
    p, v = _rows(p), _rows(v)
    a = None if a is None else _rows(a)
    j = None if j is None or a is None else _rows(j)
    cols = [_pair_rates(vec3.const(ak), tuple(p.T), tuple(v.T),
                        None if a is None else tuple(a.T),
                        None if j is None else tuple(j.T), np.sqrt)
            for ak in robot.astar]
    return tuple(None if cols[0][order] is None
                 else np.column_stack([np.broadcast_to(c[order], (len(p),)) for c in cols])
                 for order in range(4))


def symbolic_rates(robot: Robot, p: ArrayLike, v: ArrayLike, a: Optional[ArrayLike] = None,
                   j: Optional[Any] = None) -> dict:
    """The same rates as CasADi expressions.

    Parameters
    ----------
    robot : Robot
    p, v : casadi SX or MX, shape (3, 1)
        Position (m) and velocity (m/s) of P.
    a, j : casadi SX or MX, shape (3, 1), optional
        Acceleration (m/s^2) and jerk (m/s^3).

    Returns
    -------
    dict of casadi expressions, shape (3, 1) each
        ``rho`` (m), ``rho_d`` (m/s), and, when their inputs are given,
        ``rho_dd`` (m/s^2) and ``rho_ddd`` (m/s^3), pairs 12, 34, 56.
        Multiply by :func:`motor_scale` for the motor's rad/s, rad/s^2,
        rad/s^3.
    """
    import casadi as ca

    def split(x):
        return None if x is None else (x[0], x[1], x[2])

    cols = [_pair_rates(vec3.const(ak), split(p), split(v), split(a),
                        None if a is None else split(j), ca.sqrt) for ak in robot.astar]
    names = ("rho", "rho_d", "rho_dd", "rho_ddd")
    return {name: ca.vertcat(*[c[order] for c in cols])
            for order, name in enumerate(names) if cols[0][order] is not None}


def motor_scale(winch: Winch) -> float:
    """Motor radians per metre of cable: gear_ratio / r_eff."""
    return winch.gear_ratio / winch.effective_radius


def home_lengths(robot: Robot) -> np.ndarray:
    """Pair cable lengths rho_k,home at the home pose (encoders zero), m, shape (3,)."""
    return np.linalg.norm(robot.astar - robot.home, axis=1)
