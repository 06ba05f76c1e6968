"""The winch columns of a sampled motion: what the controller plays.

Cable lengths, drum and motor angles and their rates, and the tensions, for
each sample; :mod:`planner.export.export` writes them to the CSV, the plan figure
draws them and :mod:`planner.simulate.csvcheck` recomputes them to check a CSV.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .elastic import command, home_command
from ..errors import InputError
from .robot import PAIR_NAMES

if TYPE_CHECKING:
    from .robot import Robot
    from ..feasibility.trajectory import Samples
    from .hardware import Winch

#: The columns the controller relies on, in this order (DESIGN.md); the CSV
#: (:mod:`planner.export.export`) writes them, the checker and the simulation read them.
COLUMNS = ("t", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az",
           *(f"rho_{k}" for k in PAIR_NAMES),
           *(f"theta_{k}" for k in PAIR_NAMES),
           *(f"omega_{k}" for k in PAIR_NAMES),
           *(f"tau_{i}" for i in range(1, 7)))


def require_winch(robot: Robot) -> Winch:
    """The robot's :class:`~planner.robot.robot.Winch`.

    An InputError at ``robot.winch`` without one."""
    if robot.winch is None:
        raise InputError(("robot", "winch"),
                         "is required to compute winch angles: give at least drum_radius "
                         "(and pitch, gear_ratio when they are not 0 and 1)")
    return robot.winch


def _sample_arrays(samples) -> tuple:
    """(t (N,), p, v, a, j (N, 3)) of the samples as float arrays."""
    t = np.asarray(samples.t, dtype=float).reshape(-1)
    p = np.asarray(samples.p, dtype=float).reshape(-1, 3)
    v = np.asarray(samples.v, dtype=float).reshape(-1, 3)
    a = np.asarray(samples.a, dtype=float).reshape(-1, 3)
    j = np.asarray(samples.j, dtype=float).reshape(-1, 3)
    return t, p, v, a, j


def winch_columns(robot: Robot, samples: Samples) -> dict:
    """Cable lengths, drum and motor angles, their rates, and the six tensions.

    The drum columns command the unstretched length (:mod:`planner.robot.elastic`):
    drum k pays out l_k = rho_k - s_k, the pair's geometric length less its
    mean fed-forward stretch s_k = e_k - beta e_k', e_k = (e_i + e_j) / 2,
    e_i = rho_k tau_i / (EA_i + tau_i) (:func:`planner.robot.elastic.command`).

    Parameters
    ----------
    robot : Robot
        Must have a :class:`~planner.robot.robot.Winch` (``robot.winch``).
    samples : planner.feasibility.trajectory.Samples
        N samples: ``t`` (N,) s, ``p`` (N, 3) m, ``v`` (N, 3) m/s, ``a``
        (N, 3) m/s^2, ``j`` (N, 3) m/s^3.

    Returns
    -------
    dict of str -> ndarray, shape (N,)
        In this order, for the pairs ij = 12, 34, 56:

        - ``rho_ij``: pair cable length |a*_ij - p|, m (geometric);
        - ``theta_ij``: drum angle (l_ij - l_ij,home) / r_eff, rad (zero at
          ``robot.home``, positive when the cable pays out);
        - ``omega_ij``: drum speed d theta_ij / dt, rad/s;
        - ``tau_1`` .. ``tau_6``: cable tensions (``robot.cable_tensions``), N;
        - ``motor_angle_ij`` = gear_ratio * theta_ij, rad;
        - ``motor_speed_ij`` = gear_ratio * omega_ij, rad/s;
        - ``motor_acceleration_ij`` = gear_ratio * d omega_ij / dt, rad/s^2
          (the stretch's part by centred differences over the samples).

    Raises
    ------
    InputError
        When the robot has no winch (key ``robot.winch``).
    """
    winch = require_winch(robot)
    t, p, v, a, j = _sample_arrays(samples)
    cmd = command(robot, p, v, a, j, t)
    rho = cmd["geometric"]
    r_eff = winch.effective_radius
    theta = (cmd["length"] - home_command(robot)) / r_eff
    omega = cmd["rate"] / r_eff
    alpha = cmd["acceleration"] / r_eff
    tau = cmd["tensions"]
    g = winch.gear_ratio
    out = {}
    for name, block in (("rho", rho), ("theta", theta), ("omega", omega)):
        for k, pair in enumerate(PAIR_NAMES):
            out[f"{name}_{pair}"] = block[:, k]
    for i in range(6):
        out[f"tau_{i + 1}"] = tau[:, i]
    for name, block in (("motor_angle", g * theta), ("motor_speed", g * omega),
                        ("motor_acceleration", g * alpha)):
        for k, pair in enumerate(PAIR_NAMES):
            out[f"{name}_{pair}"] = block[:, k]
    return out
