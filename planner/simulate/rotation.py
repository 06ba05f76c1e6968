"""Unit quaternions (scalar first, body to world) of the simulated platform:
rotation matrices, the Hamilton product, the exponential map, roll, pitch, yaw."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def quat_to_matrix(q: ArrayLike) -> np.ndarray:
    """Rotation matrices of unit quaternions.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        (w, x, y, z), scalar first, body to world.

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1 - 2 * (yy + zz)
    out[..., 0, 1] = 2 * (xy - wz)
    out[..., 0, 2] = 2 * (xz + wy)
    out[..., 1, 0] = 2 * (xy + wz)
    out[..., 1, 1] = 1 - 2 * (xx + zz)
    out[..., 1, 2] = 2 * (yz - wx)
    out[..., 2, 0] = 2 * (xz - wy)
    out[..., 2, 1] = 2 * (yz + wx)
    out[..., 2, 2] = 1 - 2 * (xx + yy)
    return out


def quat_mul(a: np.ndarray, b: np.ndarray, out=None) -> np.ndarray:
    """Hamilton product a (x) b of (..., 4) quaternions."""
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape)) if out is None else out
    w = aw * bw - ax * bx - ay * by - az * bz
    x = aw * bx + ax * bw + ay * bz - az * by
    y = aw * by - ax * bz + ay * bw + az * bx
    z = aw * bz + ax * by - ay * bx + az * bw
    out[..., 0], out[..., 1], out[..., 2], out[..., 3] = w, x, y, z
    return out


def quat_exp(phi: np.ndarray) -> np.ndarray:
    """Unit quaternion of the rotation vector phi (..., 3), rad."""
    angle = np.sqrt(np.sum(phi * phi, axis=-1))
    half = 0.5 * angle
    # sin(half) / angle, with its series below 1e-4 rad (error < 1e-18).
    scale = np.where(angle > 1e-4, np.sin(half) / np.where(angle > 1e-4, angle, 1.0),
                     0.5 - angle * angle / 48.0)
    out = np.empty(phi.shape[:-1] + (4,))
    out[..., 0] = np.cos(half)
    out[..., 1:] = phi * scale[..., None]
    return out


def roll_pitch_yaw(q: ArrayLike) -> np.ndarray:
    """Roll, pitch, yaw (ZYX Euler angles: R = Rz(yaw) Ry(pitch) Rx(roll)), rad.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Unit quaternions (w, x, y, z), body to world; the platform's nominal
        (planned) orientation is the identity.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    r = quat_to_matrix(q)
    roll = np.arctan2(r[..., 2, 1], r[..., 2, 2])
    pitch = -np.arcsin(np.clip(r[..., 2, 0], -1.0, 1.0))
    yaw = np.arctan2(r[..., 1, 0], r[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)
