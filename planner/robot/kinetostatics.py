"""Kinetostatics (paper Secs. 3-4): total tensions, mu, tension ratios, cable tensions.

One definition, two evaluations.  Every formula below is written once, in
:func:`state_components`, on vectors represented as 3-tuples of components
(:mod:`planner.robot.vec3`).  Given numpy arrays of shape (N,) as
components it evaluates N samples at once; given CasADi scalars it builds
the symbolic expressions the optimisers use (:func:`symbolic`,
:func:`casadi_function`).  The two cannot drift apart.

The formulas, with u_k = a*_k - p, rho_k = |u_k| (pair k = 0, 1, 2 for the
parallelograms 12, 34, 56) and w = pdd - g:

- mu_12 = s (u_34 x u_56) . w, and cyclically (Eq. 9; s = +1 for the A*
  numbering of Eqs. 9-10, -1 for the opposite one, so mu > 0 <=> tension > 0).
- det[u_12 u_34 u_56] = s |n| h, with h the distance of P below plane Pi and
  n = (a*_34 - a*_12) x (a*_56 - a*_12).  Cramer's rule on Eq. 7 then gives
  tau_tot,k = m rho_k mu_k / (|n| h).
- Eq. 12 multiplied through by the total tensions: with c_k = d_k x u_k
  (the columns of A' in Eq. 21), A' y = -sum_k (tau_tot,k / rho_k) b_j,k x u_k,
  the first cable of pair k carries tau_i = rho_k y_k and the second
  tau_tot,k - tau_i; sigma_k = tau_i / tau_tot,k (Eq. 3).  Solving for the
  tensions rather than sigma avoids dividing by a vanishing total tension.
- For the special architecture (Sec. 4) sigma is the constant of Eq. 18.
- A centre of mass at P + c (``robot.com_offset``; the paper has c = 0) adds
  the moment m c x w to the right-hand side of A' y = ..., which moves
  tension inside each pair; over an uncertainty set of mass and CoM
  (``robot.uncertainty``) ``tension_low`` and ``tension_high`` bound every
  tension (:func:`_tension_bounds`).
- The constraint-singularity index
  kappa = |det[c_0 c_1 c_2]| / (|d_0||d_1||d_2| rho_0 rho_1 rho_2)
  = |det[n_12 n_34 n_56]| * sin(phi_12) sin(phi_34) sin(phi_56),
  with n_ij the unit normals of the parallelogram planes and phi_ij the angle
  between cable and d_ij.  It lies in [0, 1]: 1 for mutually orthogonal
  planes with cables perpendicular to d, 0 on the quadric Sigma (Eq. 21),
  including the lines a*_ij + beta d_ij where a parallelogram flattens.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from . import vec3
from ..errors import real_array

if TYPE_CHECKING:
    from .robot import Robot


# ------------------------------------------------------------ the definition
def state_components(robot: Robot, p: tuple, pdd: tuple, sqrt: Callable) -> dict:
    """All kinetostatic quantities for position p and acceleration pdd.

    ``p`` and ``pdd`` are 3-tuples of components (numpy arrays of one shape,
    or CasADi scalars); ``sqrt`` is the matching square root.  Returns a dict
    of lists (one entry per pair or cable) of components.
    """
    astar = [vec3.const(a) for a in robot.astar]
    w = (pdd[0], pdd[1], pdd[2] + robot.gravity)            # pdd - g, g = (0, 0, -g)
    u = [vec3.sub(a, p) for a in astar]
    rho2 = [vec3.dot(uk, uk) for uk in u]
    rho = [sqrt(r) for r in rho2]
    s = float(robot.orientation)
    mu = [s * vec3.dot(vec3.cross(u[1], u[2]), w),
          s * vec3.dot(vec3.cross(u[2], u[0]), w),
          s * vec3.dot(vec3.cross(u[0], u[1]), w)]
    h = vec3.dot(vec3.const(robot.plane_normal), vec3.sub(vec3.const(robot.plane_point), p))
    scale = robot.mass / (float(np.linalg.norm(
        np.cross(robot.astar[1] - robot.astar[0], robot.astar[2] - robot.astar[0]))) * h)
    tau_tot = [scale * mu[k] * rho[k] for k in range(3)]

    c = [vec3.cross(vec3.const(robot.d[k]), u[k]) for k in range(3)]
    c12, c20, c01 = vec3.cross(c[1], c[2]), vec3.cross(c[2], c[0]), vec3.cross(c[0], c[1])
    det_a = vec3.dot(c[0], c12)                                   # det A' (Eq. 21)
    dd = [float(np.dot(robot.d[k], robot.d[k])) for k in range(3)]
    kappa_sq = det_a * det_a / (dd[0] * dd[1] * dd[2] * rho2[0] * rho2[1] * rho2[2])

    cof = (c12, c20, c01)                                     # Cramer's rule on A'
    if robot.special:
        assert robot.sigma is not None                                # set for a special layout
        first = [float(robot.sigma[k]) * tau_tot[k] for k in range(3)]     # Eq. 18
    else:
        bj = [vec3.const(robot.platform[2 * k + 1]) for k in range(3)]
        rhs = vec3.scale(-scale, vec3.add(*[vec3.scale(mu[k], vec3.cross(bj[k], u[k]))
                                            for k in range(3)]))
        first = [rho[k] * vec3.dot(rhs, ck) / det_a for k, ck in enumerate(cof)]
    if np.any(robot.com_offset):
        # The moment m c x w of a centre of mass at P + c (c = com_offset).
        moment = vec3.scale(robot.mass, vec3.cross(vec3.const(robot.com_offset), w))
        first = [first[k] + rho[k] * vec3.dot(moment, ck) / det_a for k, ck in enumerate(cof)]
    tensions = []
    for k in range(3):
        tensions += [first[k], tau_tot[k] - first[k]]
    low, high = _tension_bounds(robot, tensions, w, rho, cof, det_a, sqrt)
    return dict(rho=rho, mu=mu, h=h, tau_tot=tau_tot, tensions=tensions,
                tension_low=low, tension_high=high,
                first=first, det_a=det_a, kappa_sq=kappa_sq)


def _tension_bounds(robot, tensions, w, rho, cof, det_a, sqrt):
    """The least and the greatest tension of each cable over the robot's
    uncertainty set of mass and centre of mass (:attr:`Robot.uncertainty`).

    A CoM at P + c + delta adds rho_k m delta . (w x C_k) / det A' to the first
    cable of pair k and takes it from the second (C_k the cofactor column
    of Cramer's rule); over the ball |delta| <= r that is at most
    g_k = r rho_k m |w x C_k| / |det A'|.  Every tension is proportional to
    the mass, so over m' in m (1 +- a) the bounds are (1 - a)(tau - g) and
    (1 + a)(tau + g), exact wherever tau - g >= 0 (and tau + g >= 0), which
    holds wherever the lower bound meets tau_min > 0.  Without uncertainty
    both are the tensions themselves.
    """
    unc = robot.uncertainty
    if unc is None or not (unc.mass or unc.com_offset):
        return tensions, tensions
    a, r = float(unc.mass), float(unc.com_offset)
    if r:
        gain = r * robot.mass
        shift = []
        for k, ck in enumerate(cof):
            x = vec3.cross(w, ck)
            g = gain * rho[k] * sqrt(vec3.dot(x, x) + 1e-30) / sqrt(det_a * det_a + 1e-300)
            shift += [g, g]
    else:
        shift = [0.0] * 6
    low = [(1.0 - a) * (t - g) for t, g in zip(tensions, shift)]
    high = [(1.0 + a) * (t + g) for t, g in zip(tensions, shift)]
    return low, high


# ------------------------------------------------------------ numpy evaluation
@dataclass
class State:
    """Kinetostatic quantities at N samples (numpy arrays).

    Attributes
    ----------
    rho : (N, 3)  pair cable lengths |a*_k - p|, m
    mu : (N, 3)   Eq. 9, normalised so mu > 0 <=> tau_tot > 0, m^3/s^2
    h : (N,)      distance of P below plane Pi, m
    tau_tot : (N, 3)  total pair tensions (Eq. 7), N
    tensions : (N, 6) cable tensions tau_1..tau_6, N
    sigma : (N, 3)    tension ratios sigma_1, sigma_3, sigma_5 (Eq. 3)
    kappa : (N,)      constraint-singularity index in [0, 1]
    tension_low, tension_high : (N, 6)
        Least and greatest cable tensions over the robot's uncertainty set
        of mass and centre of mass (the tensions themselves without one), N.
    """

    rho: np.ndarray
    mu: np.ndarray
    h: np.ndarray
    tau_tot: np.ndarray
    tensions: np.ndarray
    sigma: np.ndarray
    kappa: np.ndarray
    tension_low: np.ndarray
    tension_high: np.ndarray


def as_points(x: ArrayLike, name: str = "p", caller: str = "as_points") -> np.ndarray:
    """``x`` as a float array of shape (N, 3); a single (3,) sample becomes N = 1.

    Parameters
    ----------
    x : array_like, shape (N, 3) or (3,)
    name : str
        The argument, named in an error.
    caller : str
        The public function it was given to, named in an error.

    Raises
    ------
    TypeError
        Naming ``caller`` and ``name`` when ``x`` is not of real numbers
        (complex, object, text...: :func:`planner.errors.real_array`).
    ValueError
        Naming ``name`` when the shape is neither (N, 3) nor (3,).
    """
    x = real_array(x, name, caller)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3) or (3,), got {x.shape}")
    return x


def evaluate(robot: Robot, p: ArrayLike, pdd: ArrayLike, *, caller: str = "evaluate") -> State:
    """Evaluate every kinetostatic quantity at N samples.

    Parameters
    ----------
    robot : Robot
    p : array_like, shape (N, 3) or (3,)
        Positions of P, m.
    pdd : array_like, shape (N, 3) or (3,)
        Accelerations of P, m/s^2.
    caller : str
        The public function named when ``p`` or ``pdd`` is refused
        (:func:`as_points`).

    Returns
    -------
    State
    """
    rows = evaluate_rows(robot, p, pdd, caller=caller)
    return State(rho=rows.rho.T, mu=rows.mu.T, h=rows.h, tau_tot=rows.tau_tot.T,
                 tensions=rows.tensions.T, sigma=rows.sigma.T, kappa=rows.kappa,
                 tension_low=rows.tension_low.T, tension_high=rows.tension_high.T)


def evaluate_rows(robot: Robot, p: ArrayLike, pdd: ArrayLike, *,
                  caller: str = "evaluate_rows") -> State:
    """:func:`evaluate` with the per-pair and per-cable arrays transposed.

    Same parameters; ``rho``, ``mu``, ``tau_tot``, ``sigma`` have shape
    (3, N) and ``tensions`` (6, N), each row contiguous (the verifier
    reduces along samples).
    """
    p = as_points(p, "p", caller)
    pdd = np.broadcast_to(as_points(pdd, "pdd", caller), p.shape)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = state_components(robot, tuple(p.T), tuple(pdd.T), np.sqrt)
        tau_tot = np.array(s["tau_tot"])
        sigma = np.array(s["first"]) / tau_tot
        kappa = np.sqrt(np.nan_to_num(s["kappa_sq"], nan=0.0))
    return State(rho=np.array(s["rho"]), mu=np.array(s["mu"]), h=np.asarray(s["h"]),
                 tau_tot=tau_tot, tensions=np.array(s["tensions"]), sigma=sigma, kappa=kappa,
                 tension_low=np.array(s["tension_low"]),
                 tension_high=np.array(s["tension_high"]))


def total_tensions(robot: Robot, p: ArrayLike, pdd: ArrayLike) -> np.ndarray:
    """Total pair tensions tau_tot (Eq. 7), N, shape (N, 3)."""
    return evaluate(robot, p, pdd, caller="total_tensions").tau_tot


def mu(robot: Robot, p: ArrayLike, pdd: ArrayLike) -> np.ndarray:
    """mu_ij of Eq. 9 (normalised to the A* numbering), shape (N, 3)."""
    return evaluate(robot, p, pdd, caller="mu").mu


def cable_tensions(robot: Robot, p: ArrayLike, pdd: ArrayLike) -> np.ndarray:
    """Cable tensions tau_1..tau_6, N, shape (N, 6)."""
    return evaluate(robot, p, pdd, caller="cable_tensions").tensions


def tension_ratios(robot: Robot, p: ArrayLike, pdd: ArrayLike) -> np.ndarray:
    """Tension ratios sigma_1, sigma_3, sigma_5, shape (N, 3)."""
    return evaluate(robot, p, pdd, caller="tension_ratios").sigma


def constraint_index(robot: Robot, p: ArrayLike) -> np.ndarray:
    """Constraint-singularity index kappa at N positions, shape (N,).

    kappa = |det[n_12 n_34 n_56]| prod sin(phi_ij), with n_ij the unit
    normal of parallelogram plane Pi_ij and phi_ij the angle between its
    cables and d_ij (Sec. 5; see the module docstring): 0 on Sigma, at most 1.
    It does not depend on the acceleration.
    """
    p = as_points(p, "p", "constraint_index")
    return evaluate(robot, p, np.zeros_like(p)).kappa


def is_architecturally_singular(robot: Robot, samples: int = 64) -> bool:
    """True when kappa vanishes at every pose (Sigma is all of space).

    Probed at ``samples`` seeded random points below plane Pi, within a few
    frame sizes: a quadric that is not identically zero vanishes only on a
    surface, which random points miss.
    """
    rng = np.random.default_rng(12345)
    size = robot.scale
    pts = (robot.plane_point
           + rng.uniform(-2, 2, (samples, 3)) * size
           - np.outer(rng.uniform(0.2, 3.0, samples) * size, robot.plane_normal))
    return bool(np.max(constraint_index(robot, pts)) < 1e-8)


# ------------------------------------------------------------ CasADi evaluation
def symbolic(robot: Robot, p: Any, pdd: Any) -> dict:
    """The same quantities as CasADi expressions.

    Parameters
    ----------
    robot : Robot
    p, pdd : casadi SX or MX, shape (3, 1)

    Returns
    -------
    dict of casadi expressions
        ``rho`` (3,1), ``mu`` (3,1), ``h`` (1,1), ``tau_tot`` (3,1),
        ``tensions``, ``tension_low``, ``tension_high`` (6,1), ``kappa_sq`` (1,1).
    """
    import casadi as ca
    s = state_components(robot, (p[0], p[1], p[2]), (pdd[0], pdd[1], pdd[2]), ca.sqrt)
    return {k: ca.vertcat(*v) if isinstance(v, list) else v
            for k, v in s.items() if k not in ("first", "det_a")}


def casadi_function(robot: Robot) -> Any:
    """A ``casadi.Function`` ``kinetostatics(p, pdd)`` returning
    ``(tensions (6), tau_tot (3), mu (3), h, kappa_sq, rho (3))``."""
    import casadi as ca
    p, pdd = ca.SX.sym("p", 3), ca.SX.sym("pdd", 3)
    e = symbolic(robot, p, pdd)
    names = ["tensions", "tau_tot", "mu", "h", "kappa_sq", "rho"]
    return ca.Function("kinetostatics", [p, pdd], [e[n] for n in names],
                       ["p", "pdd"], names)
