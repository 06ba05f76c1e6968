"""One set of model parameters of an elastic simulation (:class:`Case`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

import numpy as np

if TYPE_CHECKING:
    from ..robot.robot import Robot


@dataclass
class Case:
    """One set of model parameters (see :func:`planner.simulate.simulate` for the meaning).

    Attributes
    ----------
    com_offset : (3,) m, body frame
    stiffness : (6,) EA per cable, N
    length_error : (6,) m
    damping : float, damping ratio of the axial mode
    lag : float or None, s
    inertia : (3, 3) kg m^2
    initial_velocity : (3,) m/s, added to the rest state (of G)
    initial_angular_velocity : (3,) rad/s, body frame
    mass : float, kg (the real payload; the plan was made for robot.mass)
    """

    com_offset: np.ndarray
    stiffness: np.ndarray
    length_error: np.ndarray
    damping: float
    lag: Optional[float]
    inertia: np.ndarray
    initial_velocity: np.ndarray
    initial_angular_velocity: np.ndarray
    mass: float = 0.0

    @classmethod
    def of(cls, robot: Robot, com_offset=None, stiffness=None, length_error=None,
           damping=None, lag=None, inertia=None, initial_velocity=(0.0, 0.0, 0.0),
           initial_angular_velocity=(0.0, 0.0, 0.0), mass=None) -> "Case":
        """Check and complete the parameters (defaults as in :func:`~planner.simulate.simulate`:
        the robot's ``elasticity``, ``inertia``, ``com_offset`` and ``mass``;
        an inertia left at None is scaled with a mass given here).

        Raises
        ------
        ValueError
            For a wrong shape or a non-physical value, naming the parameter.
        """
        def vec(x, n, name):
            a = np.array(x, dtype=float)
            if a.ndim == 0:
                a = np.full(n, float(a))
            if a.shape != (n,) or not np.all(np.isfinite(a)):
                raise ValueError(f"{name} must be {n} finite numbers, got {x!r}")
            return a

        ea = vec(robot.elasticity.stiffness if stiffness is None else stiffness, 6, "stiffness")
        if np.any(ea <= 0):
            raise ValueError(f"stiffness (EA, N) must be > 0, got {stiffness!r}")
        zeta = float(robot.elasticity.damping if damping is None else damping)
        if not (np.isfinite(zeta) and zeta >= 0):
            raise ValueError(f"damping (a damping ratio) must be >= 0, got {damping!r}")
        if lag is not None:
            lag = float(lag)
            if not (np.isfinite(lag) and lag >= 0):
                raise ValueError(f"lag (a time constant, s) must be >= 0 or None, got {lag!r}")
            lag = lag if lag > 0 else None
        m = float(robot.mass if mass is None else mass)
        if not (np.isfinite(m) and m > 0):
            raise ValueError(f"mass (kg) must be > 0, got {mass!r}")
        inertia = np.array(robot.inertia * (m / robot.mass) if inertia is None else inertia,
                           dtype=float)
        if inertia.shape != (3, 3) or not np.allclose(inertia, inertia.T) or \
                np.any(np.linalg.eigvalsh(0.5 * (inertia + inertia.T)) <= 0):
            raise ValueError("inertia must be a symmetric positive-definite (3, 3) tensor, kg m^2")
        return cls(vec(robot.com_offset if com_offset is None else com_offset, 3, "com_offset"),
                   ea,
                   vec(0.0 if length_error is None else length_error, 6, "length_error"),
                   zeta, lag, inertia, vec(initial_velocity, 3, "initial_velocity"),
                   vec(initial_angular_velocity, 3, "initial_angular_velocity"), m)

    def describe(self) -> str:
        """One line: the parameters that differ from the nominal robot."""
        parts = [f"EA {_fmt_list(self.stiffness / 1e3)} kN", f"damping {self.damping:g}"]
        if self.mass:
            parts.append(f"mass {self.mass:.4g} kg")
        if np.any(self.com_offset):
            parts.append(f"CoM offset {_fmt_list(self.com_offset * 1e3)} mm")
        if np.any(self.length_error):
            parts.append(f"length error {_fmt_list(self.length_error * 1e3)} mm")
        if self.lag:
            parts.append(f"winch lag {self.lag * 1e3:g} ms")
        return ", ".join(parts)


def _fmt_list(x) -> str:
    x = np.asarray(x, dtype=float)
    if np.all(x == x[0]) and len(x) > 3:
        return f"{x[0]:g}"
    return "(" + ", ".join(f"{v:g}" for v in x) + ")"
