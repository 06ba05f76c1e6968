"""Workspaces and singularity loci (paper Secs. 4-6).

Static equilibrium workspace (SEW): the poses where the platform can rest
with every cable tension >= 0, P below plane Pi.

What this module provides, with the paper's equations:

- :func:`in_static_workspace`: SEW membership from the tensions (Eqs. 8, 16).
- :func:`constraint_quadric`, :func:`quadric_value`: the quadric Sigma of
  constraint singularities, p_e^T Q p_e = 0 (Eqs. 21-27).  **Sign**: the
  matrix returned here is the *negative* of the paper's Eqs. 26-27, so that
  p_e^T Q p_e equals the direct determinant det A' = det[c_12 c_34 c_56],
  c_ij = d_ij x (a*_ij - p) (Eq. 21).  With the blocks exactly as printed in
  Eq. 27, p_e^T Q p_e = -det A' (checked numerically; Eq. 28 carries the
  same sign).  The zero set Sigma is the same either way.
- :func:`sew_prism`, :func:`in_prism`, :func:`sew_inradius`,
  :func:`sew_centroid`, :func:`sew_prism_volume`: the analytic SEW of the
  special architecture (Sec. 4), the vertical prism under the triangle
  A*_12 A*_34 A*_56, bounded above by Pi (:mod:`planner.robot.prism`,
  importable from here).
- :func:`static_workspace_volume`: Monte-Carlo volume of the SEW of any
  layout, inside the box of :func:`workspace_box`.
- :func:`in_reachable_workspace`: the RW of Sec. 6 (spheres about the A*).
- :func:`interference_planes`: the planes Omega_ik of Eq. 29
  (:mod:`planner.robot.interference`, importable from here).

Conventions: positions are (N, 3) arrays in metres (a single (3,) point is
accepted and treated as N = 1); pairs k = 0, 1, 2 are the parallelograms
12, 34, 56; cable numbers in results meant for people are 1-based.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional

import numpy as np
from numpy.typing import ArrayLike

from ..errors import real_array, real_number
from .interference import InterferencePlane, interference_planes
from .kinetostatics import as_points as _points, evaluate
from .prism import (in_prism, sew_centroid, sew_incenter, sew_inradius, sew_prism,
                    sew_prism_volume)

if TYPE_CHECKING:
    from .robot import Robot

#: Samples evaluated at once by the Monte-Carlo volume (memory stays flat).
MC_CHUNK = 65536


# ---------------------------------------------------------------------- SEW
def in_static_workspace(robot: Robot, p: ArrayLike, tension_min: float = 0.0) -> np.ndarray:
    """Whether the platform can rest at each position (SEW membership).

    At rest the acceleration is zero, so the test is Eqs. 8 and 16 with
    F_e = m g: every cable tension >= ``tension_min`` and P strictly below Pi.
    For a special layout this is the vertical prism under A*_12 A*_34 A*_56.

    Parameters
    ----------
    robot : Robot
    p : array_like, shape (N, 3) or (3,)
        Positions, m.
    tension_min : float
        Tension every cable must reach, N (0 for the plain SEW).

    Returns
    -------
    ndarray of bool, shape (N,)

    Raises
    ------
    TypeError
        When ``p`` or ``tension_min`` is not of real numbers (complex,
        object, text...: :func:`planner.errors.real_array`).
    """
    p = np.atleast_2d(real_array(p, "p", "in_static_workspace"))
    tension_min = real_number(tension_min, "tension_min", "in_static_workspace")
    state = evaluate(robot, p, np.zeros_like(p), caller="in_static_workspace")
    ok = (state.h > 0) & np.all(state.tensions >= tension_min, axis=1)
    return ok & np.all(np.isfinite(state.tensions), axis=1)


# ------------------------------------------------------- quadric Sigma (Sec. 5)
def constraint_quadric(robot: Robot) -> np.ndarray:
    """The 4x4 matrix Q of the constraint-singularity quadric Sigma.

    Built from Eqs. 22-27: lambda_{ij,kl} = d_ij x d_kl (22a),
    lambda_{a,ij} = d_ij x a*_ij (22b), lambda_{a,ij,kl} =
    lambda_{a,ij} x lambda_{a,kl} (23), Lambda = [lambda_{34,56}
    lambda_{56,12} lambda_{12,34}] (24a), Lambda_a = [lambda_{a,12}
    lambda_{a,34} lambda_{a,56}] (24b), and

    - Q33 = 1/2 (Lambda_a Lambda^T + Lambda Lambda_a^T)
    - t   = 1/2 [d_12 x lambda_{a,34,56} + d_34 x lambda_{a,56,12}
      + d_56 x lambda_{a,12,34}]
    - k_Q = lambda_{a,12,34} . lambda_{a,56}

    i.e. **minus** the blocks printed in Eq. 27, so that, with
    p_e = [x, y, z, 1]^T (Eq. 25),

        p_e^T Q p_e = det A' = [c_12 x c_34] . c_56,
        c_ij = d_ij x (a*_ij - p)                              (Eq. 21)

    exactly (the paper's sign gives -det A'; the locus Sigma is the same).
    Derivation: with c_k = lambda_{a,k} - d_k x p the cubic terms of the
    triple product cancel, the quadratic ones sum to
    p^T Lambda_a Lambda^T p, the linear ones to
    p . sum_k d_k x lambda_{a,k+1,k+2} and the constant is
    lambda_{a,12} . lambda_{a,34,56}.

    Parameters
    ----------
    robot : Robot

    Returns
    -------
    ndarray, shape (4, 4)
        Symmetric; entries in m^4 (Q33), m^5 (t) and m^6 (k_Q) for d and
        a* in metres, so p_e^T Q p_e is in m^6.
    """
    d, astar = robot.d, robot.astar
    lam_a = np.cross(d, astar)                                  # (22b), rows k
    lam = np.array([np.cross(d[1], d[2]),                       # lambda_{34,56}  (22a)
                    np.cross(d[2], d[0]),                       # lambda_{56,12}
                    np.cross(d[0], d[1])])                      # lambda_{12,34}
    Lam, Lam_a = lam.T, lam_a.T                                 # (24a), (24b): columns
    lam_a_34_56 = np.cross(lam_a[1], lam_a[2])                  # (23)
    lam_a_56_12 = np.cross(lam_a[2], lam_a[0])
    lam_a_12_34 = np.cross(lam_a[0], lam_a[1])
    q33 = 0.5 * (Lam_a @ Lam.T + Lam @ Lam_a.T)                 # -(27a)
    t = 0.5 * (np.cross(d[0], lam_a_34_56) + np.cross(d[1], lam_a_56_12)
               + np.cross(d[2], lam_a_12_34))                   # -(27b)
    k_q = float(np.dot(lam_a_12_34, lam_a[2]))                  # -(27c)
    q = np.empty((4, 4))
    q[:3, :3] = q33
    q[:3, 3] = q[3, :3] = t
    q[3, 3] = k_q
    return q                                                    # (26), sign of det A'


def quadric_value(robot: Robot, p: np.ndarray) -> np.ndarray:
    """p_e^T Q p_e at N positions: det A' of Eq. 21 (Sigma is its zero set).

    Parameters
    ----------
    robot : Robot
    p : array_like, shape (N, 3) or (3,)
        Positions, m.

    Returns
    -------
    ndarray, shape (N,)
        det[d_k x (a*_k - p)], m^6 (sign as the direct determinant, see
        :func:`constraint_quadric`).
    """
    p = _points(p, "p", "quadric_value")
    q = constraint_quadric(robot)
    return (np.einsum("ni,ij,nj->n", p, q[:3, :3], p)           # Eq. 25
            + 2.0 * p @ q[:3, 3] + q[3, 3])


def quadric_scale(robot: Robot) -> float:
    """A magnitude of det A' for points at robot scale, m^6.

    |d_12| |d_34| |d_56| L^3 with L = ``robot.scale`` (the size of the
    A* triangle): divide :func:`quadric_value` by it for a dimensionless
    measure, e.g. to test "on Sigma" with a relative tolerance.
    """
    return float(np.prod(np.linalg.norm(robot.d, axis=1)) * robot.scale ** 3)


# ---------------------------------------------------- Monte-Carlo SEW volume
def default_bottom(robot: Robot) -> float:
    """Default floor z for volumes and plots, m.

    With a maximum cable length rho_max: max_k z(a*_k) - rho_max, below
    which no point is within rho_max of every A* (nothing lower is
    reachable).  Without cable-length limits: min_k z(a*_k) - 2 L, with
    L = ``robot.scale`` (the size of the A* triangle).
    """
    lengths = robot.limits.cable_length
    if lengths is not None and np.isfinite(lengths[1]):
        return float(robot.astar[:, 2].max() - lengths[1])
    return float(robot.astar[:, 2].min() - 2.0 * robot.scale)


def workspace_box(robot: Robot, bottom: Optional[float] = None) -> tuple:
    """The sampling box of :func:`static_workspace_volume`.

    x and y span the horizontal bounding box of triangle A*_12 A*_34 A*_56;
    z runs from ``bottom`` up to the highest A*.  It contains the whole SEW
    above ``bottom``: every cable tension >= 0 implies every tau_tot >= 0,
    i.e. P in the prism of :func:`in_prism`, which is under the triangle
    and below Pi.

    Parameters
    ----------
    robot : Robot
    bottom : float, optional
        Floor z, m; default :func:`default_bottom`.

    Returns
    -------
    lo, hi : ndarray, shape (3,)
        Opposite corners, m.
    """
    bottom = default_bottom(robot) if bottom is None else float(bottom)
    lo = np.append(robot.astar[:, :2].min(axis=0), bottom)
    hi = np.append(robot.astar[:, :2].max(axis=0), robot.astar[:, 2].max())
    if hi[2] <= lo[2]:
        raise ValueError(f"bottom = {bottom:g} m is not below the highest A* "
                         f"(z = {hi[2]:g} m): the box is empty")
    return lo, hi


def static_workspace_volume(robot: Robot, n: int = 200_000, seed: int = 0,
                            bottom: Optional[float] = None,
                            tension_min: float = 0.0) -> tuple:
    """Monte-Carlo volume of the SEW above z = ``bottom``, for any layout.

    ``n`` uniform samples in the box of :func:`workspace_box` are tested
    with :func:`in_static_workspace`; the volume is the box volume times
    the hit fraction q, its standard error V_box sqrt(q (1 - q) / n).

    Parameters
    ----------
    robot : Robot
    n : int
        Number of samples.
    seed : int
        Seed of ``numpy.random.default_rng``.
    bottom : float, optional
        Floor z, m; default :func:`default_bottom` (the lowest reachable z
        with the robot's maximum cable length, when it has one).
    tension_min : float
        Passed to :func:`in_static_workspace`, N (>= 0).

    Returns
    -------
    volume, stderr : float
        m^3.  For a special layout compare :func:`sew_prism_volume`.
    """
    if tension_min < 0:
        raise ValueError("tension_min must be >= 0 (the box holds only tau_tot >= 0)")
    lo, hi = workspace_box(robot, bottom)
    rng = np.random.default_rng(seed)
    hits = 0
    for start in range(0, n, MC_CHUNK):
        m = min(MC_CHUNK, n - start)
        pts = lo + rng.random((m, 3)) * (hi - lo)
        hits += int(np.count_nonzero(in_static_workspace(robot, pts, tension_min)))
    box = float(np.prod(hi - lo))
    q = hits / n
    return box * q, box * np.sqrt(q * (1.0 - q) / n)


# --------------------------------------------------- reachable workspace (Sec. 6)
def in_reachable_workspace(robot: Robot, p: np.ndarray,
                           cable_length: Optional[tuple[float, float]] = None) -> np.ndarray:
    """Reachable-workspace membership (Sec. 6).

    Both cables of pair k have length |a*_k - p|, so rho_min <= rho_i <=
    rho_max for all six cables means P lies between the spheres of radii
    rho_min and rho_max about each A*_12, A*_34, A*_56; P must also be
    strictly below Pi.

    Parameters
    ----------
    robot : Robot
    p : array_like, shape (N, 3) or (3,)
        Positions, m.
    cable_length : (float, float), optional
        (rho_min, rho_max), m; default ``robot.limits.cable_length``, and
        (0, inf) when the robot has none (then only "below Pi" remains).

    Returns
    -------
    ndarray of bool, shape (N,)
    """
    p = _points(p, "p", "in_reachable_workspace")
    if cable_length is None:
        cable_length = robot.limits.cable_length
    lo, hi = (0.0, np.inf) if cable_length is None else cable_length
    rho = np.linalg.norm(robot.astar[None, :, :] - p[:, None, :], axis=2)   # (N, 3)
    ok = np.all((rho >= lo) & (rho <= hi), axis=1)
    return ok & (robot.height_below_plane(p) > 0)


__all__ = ["in_static_workspace", "constraint_quadric", "quadric_value", "quadric_scale",
           "sew_prism", "in_prism", "sew_inradius", "sew_incenter", "sew_centroid",
           "sew_prism_volume", "default_bottom", "workspace_box",
           "static_workspace_volume", "in_reachable_workspace", "InterferencePlane",
           "interference_planes"]


# ------------------------------------------------------------- a summary
def describe(robot: Robot, samples: int = 200_000) -> dict:
    """The workspaces and loci of a robot as plain data (``planner workspace``).

    Returns
    -------
    dict
        ``special``, ``plane_pi`` (point, upward normal), ``astar`` (3, 3),
        ``home``, ``sew`` (kind, inradius and prism vertices for a special
        layout, sampled volume and its standard error with the floor used),
        ``quadric_q`` (4, 4), ``interference`` (the Omega_ik kinds).
    """
    bottom = default_bottom(robot)
    volume, stderr = static_workspace_volume(robot, n=samples, bottom=bottom)
    sew = {"volume_m3": volume, "volume_stderr_m3": stderr, "floor_z_m": bottom,
           "samples": samples}
    if robot.special:
        sew.update(kind="vertical prism under A*_12 A*_34 A*_56 (Sec. 4)",
                   inradius_m=sew_inradius(robot),
                   prism_volume_m3=sew_prism_volume(robot, bottom))
    else:
        sew["kind"] = "general: sampled (tensions and tension ratios at rest)"
    planes = interference_planes(robot)
    return {"special": robot.special,
            "sigma": None if robot.sigma is None else robot.sigma.tolist(),
            "plane_pi": {"point": robot.plane_point.tolist(),
                         "normal": robot.plane_normal.tolist()},
            "astar": robot.astar.tolist(), "home": robot.home.tolist(), "sew": sew,
            "quadric_q": constraint_quadric(robot).tolist(),
            "interference": [{"cables": list(pl.cables), "kind": pl.kind} for pl in planes]}


def _r(x, digits):
    """Rounded for display, without negative zeros."""
    return np.round(np.asarray(x, dtype=float), digits) + 0.0


def describe_lines(info: dict) -> list:
    """Human-readable lines for the dict of :func:`describe`."""
    n = info["plane_pi"]["normal"]
    sigma = str(_r(info['sigma'], 4).tolist()) if info['special'] else ""
    layout = (f"special (P on every segment B_iB_j; sigma = {sigma})" if info['special']
              else "general")
    lines = [f"layout: {layout}",
             "A*_12, A*_34, A*_56: " + "; ".join(str(_r(a, 4).tolist()) for a in info["astar"]),
             f"plane Pi: through {_r(info['plane_pi']['point'], 4).tolist()}, "
             f"upward normal {_r(n, 4).tolist()}",
             f"home (encoders zero): {_r(info['home'], 4).tolist()}"]
    sew = info["sew"]
    text = f"static workspace: {sew['kind']}; volume above z = {sew['floor_z_m']:.3f} m: "
    if "prism_volume_m3" in sew:
        text += f"{sew['prism_volume_m3']:.4g} m^3 (exact), inradius {sew['inradius_m']:.4g} m"
    else:
        text += f"{sew['volume_m3']:.4g} +- {sew['volume_stderr_m3']:.2g} m^3 (Monte Carlo)"
    lines.append(text)
    kinds: dict[str, list[str]] = {}
    for pl in info["interference"]:
        kinds.setdefault(pl["kind"], []).append(f"{pl['cables'][0]}-{pl['cables'][1]}")
    lines.append("cable interference (Eq. 29): " + "; ".join(
        f"{kind}: {', '.join(pairs)}" for kind, pairs in kinds.items()))
    lines.append("quadric Sigma: p_e^T Q p_e = det A' = 0, Q = "
                 + str(_r(np.array(info["quadric_q"]), 5).tolist()))
    return lines
