"""The elastic 6-DOF model in numpy: the platform on its six Kelvin-Voigt
cables (:class:`Model`, B cases at once), the exponential-map attitude
step, the static equilibrium the platform starts from and its modes."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .case import Case
from .rotation import quat_exp, quat_mul, quat_to_matrix

if TYPE_CHECKING:
    from ..robot.robot import Robot


def _quat_matrix_tensor() -> np.ndarray:
    """C (16, 9) with R(q).ravel() = (q q^T).ravel() @ C for unit q."""
    c = np.zeros((4, 4, 3, 3))
    eye = np.eye(4)
    for a in range(4):
        for b in range(4):
            qq = np.outer(eye[a], eye[b])
            qq = 0.5 * (qq + qq.T)
            c[a, b] = [[qq[0, 0] + qq[1, 1] - qq[2, 2] - qq[3, 3],
                        2 * (qq[1, 2] - qq[0, 3]), 2 * (qq[1, 3] + qq[0, 2])],
                       [2 * (qq[1, 2] + qq[0, 3]), qq[0, 0] - qq[1, 1] + qq[2, 2] - qq[3, 3],
                        2 * (qq[2, 3] - qq[0, 1])],
                       [2 * (qq[1, 3] - qq[0, 2]), 2 * (qq[2, 3] + qq[0, 1]),
                        qq[0, 0] - qq[1, 1] - qq[2, 2] + qq[3, 3]]]
    return c.reshape(16, 9)


def _quat_product_tensor() -> np.ndarray:
    """E (4, 12) with q (x) (0, phi) = phi @ (q @ E).reshape(3, 4)."""
    e = np.zeros((4, 3, 4))
    for a in range(4):
        for k in range(3):
            qa = np.zeros(4)
            qa[a] = 1.0
            ph = np.zeros(4)
            ph[k + 1] = 1.0
            e[a, k] = quat_mul(qa, ph)
    return e.reshape(4, 12)


_QUAT_R = _quat_matrix_tensor()
_QUAT_E = _quat_product_tensor()
_P1, _P2 = np.array([1, 2, 0]), np.array([2, 0, 1])     # cross-product index cycles


def _skew(v) -> np.ndarray:
    """Cross-product matrices [v]x, shape (..., 3, 3), of vectors (..., 3)."""
    out = np.zeros(v.shape + (3,))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


class Model:
    """Everything the integrator needs for B cases, as arrays with a leading
    batch axis (B, ...).  The force law is evaluated in the body frame,
    where the attachment points are constant."""

    def __init__(self, robot: Robot, cases: Sequence[Case]):
        self.robot = robot
        self.cases = list(cases)
        b = len(self.cases)
        # Each case's mass (a Case made without one has the robot's).
        self.masses = np.array([c.mass or robot.mass for c in self.cases])   # (B,)
        self.gravity = np.zeros((b, 3))
        self.gravity[:, 2] = -self.masses * robot.gravity                     # (B, 3)
        self.frame = robot.frame.copy()                                  # (6, 3)
        self.delta = np.array([c.com_offset for c in self.cases])        # (B, 3)
        # Attachment points relative to the real centre of mass, body frame.
        self.bc = robot.platform[None, :, :] - self.delta[:, None, :]    # (B, 6, 3)
        self.bc_skew = _skew(self.bc)                                    # (B, 6, 3, 3)
        self.ea = np.array([c.stiffness for c in self.cases])            # (B, 6)
        self.inertia = np.array([c.inertia for c in self.cases])         # (B, 3, 3)
        self.mass_inv = np.zeros((b, 6, 6))
        self.mass_inv[:, :3, :3] = np.eye(3) / self.masses[:, None, None]
        self.mass_inv[:, 3:, 3:] = np.linalg.inv(self.inertia)
        self.beta = np.zeros((b, 1))
        self.shape = b

    def _sub(self, k) -> "Model":
        """A one-case model with case k's parameters."""
        return Model(self.robot, [self.cases[k]])._with_beta(self.beta[k:k + 1])

    def _with_beta(self, beta):
        self.beta = np.array(beta, dtype=float).reshape(-1, 1)
        return self

    def coefficients(self, l0: ArrayLike, l0_dot: ArrayLike) -> tuple:
        """Per-step constants of the tension law T = k L + kb L' + c0 (while
        L > l0): k = EA / l0, kb = beta k, c0 = -k l0 - kb l0'.  Shapes of
        ``l0`` (..., B, 6)."""
        k = self.ea / l0
        kb = self.beta * k
        return k, kb, -k * l0 - kb * l0_dot

    def forces(self, x: np.ndarray, q: np.ndarray, nu: np.ndarray, l0: ArrayLike, k: np.ndarray,
               kb: np.ndarray, c0: np.ndarray) -> tuple:
        """Cable wrench at one instant for all cases.

        Parameters
        ----------
        x : (B, 3) position of G, world, m
        q : (B, 4) attitude
        nu : (B, 6) velocity of G (m/s, world) and body angular velocity
            (rad/s)
        l0 : (B, 6) unstretched lengths, m
        k, kb, c0 : (B, 6) from :meth:`coefficients`

        Returns
        -------
        wrench : (B, 6) force on G (N, world, gravity included) and torque
            about G (N m, body frame)
        tension : (B, 6) N
        """
        b = len(x)
        rot = ((q[:, :, None] * q[:, None, :]).reshape(b, 16) @ _QUAT_R).reshape(b, 3, 3)
        # Body-frame vectors from each attachment point B_i to its exit point A_i.
        u = (self.frame - x[:, None, :]) @ rot - self.bc                 # (B, 6, 3)
        length = np.sqrt((u * u).sum(axis=2))
        u /= length[..., None]
        # Each cable's unit wrench in the body frame: (u_i, b_i x u_i).
        jac = np.concatenate([u, (self.bc_skew @ u[..., None])[..., 0]], axis=2)
        nub = nu.copy()
        nub[:, :3] = (nu[:, None, :3] @ rot)[:, 0]                      # R^T v
        ldot = -(jac @ nub[:, :, None])[..., 0]                          # L' = -u.(v + w x b)
        tension = k * length + kb * ldot + c0
        np.maximum(tension, 0.0, out=tension)
        tension *= length > l0
        wrench = (tension[:, None, :] @ jac)[:, 0]
        wrench[:, :3] = (rot @ wrench[:, :3, None])[..., 0] + self.gravity
        return wrench, tension

    def acceleration(self, wrench: np.ndarray, nu: np.ndarray) -> np.ndarray:
        """Newton-Euler: (G'' world, omega' body), (B, 6), from the wrench of
        :meth:`forces` and the velocities (the gyroscopic term w x I w)."""
        w = nu[:, 3:]
        iw = (self.inertia @ w[..., None])[..., 0]
        gen = wrench.copy()
        gen[:, 3:] -= w[:, _P1] * iw[:, _P2] - w[:, _P2] * iw[:, _P1]
        return (self.mass_inv @ gen[..., None])[..., 0]

    def energy(self, x: np.ndarray, q: np.ndarray, v: np.ndarray, w: np.ndarray, l0: np.ndarray):
        """Kinetic + gravitational + elastic energy, J, states with leading
        axes (..., B)."""
        rot = quat_to_matrix(q)
        r = self.bc @ np.swapaxes(rot, -1, -2)                          # R b_i, (..., B, 6, 3)
        u = self.frame - x[..., None, :] - r
        stretch = np.maximum(np.sqrt(_dot(u, u)) - l0, 0.0)
        elastic = 0.5 * _dot((self.ea / l0) * stretch, stretch)
        iw = (self.inertia @ w[..., None])[..., 0]
        kinetic = 0.5 * self.masses * _dot(v, v) + 0.5 * _dot(w, iw)
        return kinetic + self.masses * self.robot.gravity * x[..., 2] + elastic


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """sum(a * b) over the last axis (einsum: no temporary of the product)."""
    return np.einsum("...i,...i->...", a, b)


def advance(q: np.ndarray, w: np.ndarray, dt: float) -> np.ndarray:
    """q (x) exp(w dt): the attitude after a step at constant body rate w
    (B, 3), rad/s; exact for that rate, so |q| stays 1 to rounding."""
    phi = w * dt
    half = 0.5 * np.sqrt((phi * phi).sum(axis=1))
    scale = np.sin(half) / np.maximum(2.0 * half, 1e-300)           # sin(a/2) / a
    g = (q @ _QUAT_E).reshape(len(q), 3, 4)                          # q (x) (0, e_k)
    return np.cos(half)[:, None] * q + scale[:, None] * (phi[:, None, :] @ g)[:, 0]


def equilibrium(model: Model, k: int, x0, l0: np.ndarray):
    """Static equilibrium of case k: (G, q) with zero force and torque, the
    unstretched lengths l0 (6,) fixed.  Returns x (3,), q (4,) and the
    residual norm (N)."""
    from scipy.optimize import least_squares
    scale = model.masses[k] * model.robot.gravity
    lever = max(model.robot.scale, 1e-3)
    one = model._sub(k)
    coef = one.coefficients(l0[None], np.zeros((1, 6)))

    def residual(z):
        x, q = z[None, :3], quat_exp(z[None, 3:])
        zero = np.zeros((1, 6))
        wrench, _ = one.forces(x, q, zero, l0[None], *coef)
        return np.concatenate([wrench[0, :3] / scale, wrench[0, 3:] / (scale * lever)])

    z0 = np.concatenate([x0, np.zeros(3)])
    if np.max(np.abs(residual(z0))) < 1e-12:
        return x0.copy(), np.array([1.0, 0, 0, 0]), 0.0
    # Cables longer than their distance at the guess hold nothing there (and
    # give LM no gradient): lower the guess until every cable is stretched.
    u = model.frame - (x0 + one.bc[0])
    length = np.linalg.norm(u, axis=1)
    slack = l0 - length
    if np.any(slack > 0):
        z0[2] -= float(np.max(np.maximum(slack, 0.0) * length / np.maximum(u[:, 2], 1e-9)))
        z0[2] -= 1e-6
    sol = least_squares(residual, z0, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15,
                        max_nfev=2000, x_scale=np.r_[np.full(3, 1e-3), np.full(3, 1e-3)])
    res = float(np.linalg.norm(residual(sol.x)) * scale)
    if res > 1e-6 * scale:
        raise ValueError(f"no static equilibrium near the CSV's first pose for "
                         f"{model.cases[k].describe()} (force and torque residual {res:.3g}): "
                         "too few cables hold the platform at rest")
    return sol.x[:3], quat_exp(sol.x[3:]), res


def modes(model: Model, k: int, x: np.ndarray, q: np.ndarray, l0: np.ndarray):
    """Frequencies (rad/s, ascending, (6,)) of the six platform modes of
    case k linearised at rest at (x, q), and the axial one sqrt(K_zz / m)."""
    one = model._sub(k)
    coef = one.coefficients(l0[None], np.zeros((1, 6)))
    zero = np.zeros((1, 6))

    def gen(z):
        xx = (x + z[:3])[None]
        qq = quat_mul(q[None], quat_exp(z[None, 3:]))
        wrench, _ = one.forces(xx, qq, zero, l0[None], *coef)
        return wrench[0]

    eps = 1e-7
    stiff = np.empty((6, 6))
    for j in range(6):
        dz = np.zeros(6)
        dz[j] = eps
        stiff[:, j] = -(gen(dz) - gen(-dz)) / (2 * eps)
    mass = np.zeros((6, 6))
    mass[:3, :3] = model.masses[k] * np.eye(3)
    mass[3:, 3:] = model.inertia[k]
    lam = np.linalg.eigvals(np.linalg.solve(mass, stiff))
    freq = np.sort(np.sqrt(np.maximum(lam.real, 0.0)))
    return freq, math.sqrt(max(stiff[2, 2], 0.0) / model.masses[k])
