"""A CSV played on the robot's MJCF model in MuJoCo: a second, independent
judge beside the project's simulator (``planner simulate --engine mujoco``).

What MuJoCo does: the kinematics of the free platform and of the six spatial
tendons (their lengths L_i, rates L_i' and Jacobians dL_i/dq), the
Newton-Euler dynamics with gravity, and the time integration (its
semi-implicit Euler, at the step of :mod:`planner.export.mjcf`).

What is applied by hand, every step: the cable law of the project's model,
T_i = max(0, (EA_i / l0_i)(s_i + beta s_i')) for a stretch s_i = L_i - l0_i
> 0, else 0 (docs/simulation.md, "The model").  MuJoCo's own tendon springs
and dampers are bilateral in their damping, and their stiffness cannot
follow EA / l0 as the winch changes l0, nor their damper the winch's rate
l0': so the model's native tendon stiffness, damping and actuators are
switched off, and the tensions enter as the generalised force
``qfrc_applied`` = -J^T T, J = ``ten_J``, computed between ``mj_step1`` (the
state's L and L') and ``mj_step2``.  The constants EA_i, L0_i(home) and beta
are read from the compiled model's tendons (stiffness x spring length,
damping / stiffness), so the run plays that model.

What is shared with the project's simulator (so that both judge the same
question): the CSV's reading and checks (:func:`planner.simulate.stream._first_pass`),
the assembly and the start, at rest in the static equilibrium of the
commanded lengths (:func:`planner.simulate.stream._start_states`), the
winch command between rows (:func:`planner.simulate.rows.command`: the
cubic Hermite through (theta, omega), or straight lines, at every MuJoCo
step) and the records, figures and verdict of a run
(:class:`planner.simulate.stream._Records`), hence the same
:meth:`SimResult.summary` keys.  With ``linear`` playback the rate at a row
is the mean of the two intervals' (the project's simulator reports the two
one-sided tensions there instead).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Optional

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError
from .case import Case
from .model import Model
from .outcome import SimResult
from .rotation import quat_to_matrix
from .lag import Lag
from .rows import array_source, commanded_windows
from .stream import DEFAULT_TOLERANCE, _first_pass, _Records, _start_states, _step_size, \
    resolve_playback

if TYPE_CHECKING:
    from ..robot.robot import Robot

#: What to install for ``--engine mujoco``.
INSTALL_HINT = 'pip install "cspr-planner[mujoco]"'

#: Rows integrated per window (the records are fed a window at a time).
WINDOW_ROWS = 4096

_PAIR_OF = np.arange(6) // 2


def require_mujoco() -> Any:
    """The ``mujoco`` module, or an :class:`~planner.errors.InputError` (exit
    2) saying how to install it."""
    try:
        import mujoco
    except ImportError:
        raise InputError(("--engine",), f"mujoco is not installed: {INSTALL_HINT}",
                         "mujoco") from None
    return mujoco


def mujoco_substeps(h: float, omega_bound: float, beta: float, omega_max: float,
                    shrink: float = 1.0) -> int:
    """MuJoCo steps per row interval h: omega_bound dt <= MUJOCO_STEP_FACTOR
    and beta omega_max^2 shrink dt <= the same (the damped highest mode)."""
    from ..export.mjcf import MUJOCO_STEP_FACTOR
    rate = max(omega_bound, beta * omega_max ** 2 * shrink)
    return max(1, int(math.ceil(h * rate / MUJOCO_STEP_FACTOR - 1e-9)))


class _Player:
    """The compiled model, its data and the cable constants read from it."""

    def __init__(self, mujoco, xml: str, case: Case):
        self.mj = mujoco
        self.m = mujoco.MjModel.from_xml_string(xml)
        self.d = mujoco.MjData(self.m)
        k_home = self.m.tendon_stiffness.copy()
        self.l0_home = self.m.tendon_lengthspring[:, 1].copy()
        self.ea = k_home * self.l0_home
        self.beta = float(self.m.tendon_damping[0] / k_home[0])
        self.delta = np.asarray(case.com_offset, dtype=float)
        # The law is applied by hand (module docstring): no native cable forces.
        self.m.tendon_stiffness[:] = 0.0
        self.m.tendon_damping[:] = 0.0
        self.m.actuator_gainprm[:] = 0.0
        self.jac = self.d.ten_J.reshape(6, self.m.nv)

    def set_state(self, x_g, q, nu) -> None:
        """qpos, qvel from G's position, the attitude and (v_G, body omega)."""
        rot = quat_to_matrix(q)
        arm = rot @ self.delta
        self.d.qpos[:3], self.d.qpos[3:7] = x_g - arm, q
        self.d.qvel[:3] = nu[:3] - np.cross(rot @ nu[3:], arm)
        self.d.qvel[3:] = nu[3:]

    def states(self, qpos, qvel) -> tuple:
        """(x_G (R, 3), q (R, 4), nu (R, 6)), as the project's records take
        them, of R recorded MuJoCo states ``qpos`` (R, 7) and ``qvel`` (R, 6)."""
        q = qpos[:, 3:7]
        rot = quat_to_matrix(q)
        w = qvel[:, 3:]
        arm = rot @ self.delta                                          # (R, 3)
        v_g = qvel[:, :3] + np.cross(np.einsum("rij,rj->ri", rot, w), arm)
        return qpos[:, :3] + arm, q, np.hstack([v_g, w])

    def tension(self, l0, l0_dot) -> np.ndarray:
        """The cable law at the state of the last ``mj_step1``."""
        length, rate = self.d.ten_length, self.d.ten_velocity
        k = self.ea / l0
        t = k * (length - l0) + self.beta * k * (rate - l0_dot)
        return np.where(length > l0, np.maximum(t, 0.0), 0.0)


def _run_window(player, l0, l0_dot, n_sub) -> tuple:
    """Steps over one window's command samples l0 (M + 1, 6): the state and
    tensions at every sample but the last (the next window's first), the
    tensions at every step.

    The cable law of :meth:`_Player.tension`, its coefficients taken out of
    the loop: T = k L + beta k L' - k (l0 + beta l0'), k = EA / l0, then 0
    where L <= l0 and clipped at 0; the state kept raw at every row and
    converted after it (:meth:`_Player.states`)."""
    mj, m, d = player.mj, player.m, player.d
    step1, step2 = mj.mj_step1, mj.mj_step2
    steps = len(l0) - 1
    k = player.ea / l0[:steps]                                         # (M, 6)
    kb = player.beta * k
    c = k * (l0[:steps] + player.beta * l0_dot[:steps])
    tension = np.empty((steps, 6))
    rows = steps // n_sub
    qpos, qvel = np.empty((rows, m.nq)), np.empty((rows, m.nv))
    length, rate, jac, force = d.ten_length, d.ten_velocity, player.jac, d.qfrc_applied
    for j in range(steps):
        step1(m, d)
        t = k[j] * length
        t += kb[j] * rate
        t -= c[j]
        np.maximum(t, 0.0, out=t)
        t *= length > l0[j]
        tension[j] = t
        if j % n_sub == 0:
            qpos[j // n_sub], qvel[j // n_sub] = d.qpos, d.qvel
        np.negative(t @ jac, out=force)
        step2(m, d)
    return (*player.states(qpos, qvel), tension)


def _play(robot, player, source, start, records, playback) -> None:
    """Every window of the CSV through MuJoCo, into ``records``, read as the
    builtin engine reads them (:func:`planner.simulate.rows.commanded_windows`)."""
    offset, h, n_sub, lag, dt = start
    step0, last = 0, (np.zeros(3), np.zeros(3))
    for cols, (val, der, _) in commanded_windows(robot, source(), WINDOW_ROWS, h, n_sub,
                                                 playback):
        if lag is not None:
            val, der = lag(val if step0 == 0 else val[1:])
            if step0:
                val, der = np.r_[last[0][None], val], np.r_[last[1][None], der]
        elif step0:                    # the row this window starts at, as the last one ended
            der[0] = last[1]
        l0, l0_dot = val[:, _PAIR_OF] + offset, der[:, _PAIR_OF]
        if np.any(l0 <= 0):
            raise ValueError("an unstretched cable length reaches zero: check length_error")
        last = (val[-1], der[-1])
        xs, qs, nus, tension = _run_window(player, l0, l0_dot, n_sub)
        records.add_steps((step0 + np.arange(len(tension))) * dt, tension[:, None])
        head = {c: v[:-1] for c, v in cols.items()}
        records.add_rows(head, xs[:, None], qs[:, None], nus[:, None],
                         tension[::n_sub, None], l0[:-1:n_sub, None])
        step0 += len(tension)
    player.mj.mj_forward(player.m, player.d)
    t_end = player.tension(l0[-1], l0_dot[-1])
    x, q, nu = (a[0] for a in player.states(player.d.qpos[None], player.d.qvel[None]))
    records.add_steps(np.array([step0 * dt]), t_end[None, None])
    records.add_rows({c: v[-1:] for c, v in cols.items()}, x[None, None], q[None, None],
                     nu[None, None], t_end[None, None], l0[-1:, None])


def simulate_mujoco(robot: Robot, rows, com_offset: Optional[ArrayLike] = None,
                    stiffness: Optional[ArrayLike] = None,
                    length_error: Optional[ArrayLike] = None, damping: Optional[float] = None,
                    lag: Optional[float] = None, tolerance: float = DEFAULT_TOLERANCE,
                    inertia: Optional[ArrayLike] = None, substeps: Optional[int] = None,
                    slack_tension: float = 0.0, mass: Optional[float] = None,
                    playback: Optional[str] = None) -> SimResult:
    """Play CSV rows on the robot's MJCF model in MuJoCo (module docstring).

    Parameters as :func:`planner.simulate.simulate` (``rows``: the columns
    of :func:`planner.read_csv` or a source such as :func:`csv_source`);
    ``substeps``, MuJoCo steps per row, default :func:`mujoco_substeps`.

    Returns
    -------
    SimResult
        Its ``settings`` name the engine (``mujoco`` and its version), the
        step and the integrator.

    Raises
    ------
    planner.InputError
        Without the ``mujoco`` package (:data:`INSTALL_HINT`).
    ValueError
        As :func:`planner.simulate.simulate`.
    """
    mujoco = require_mujoco()
    from ..export.mjcf import mjcf_model
    case = Case.of(robot, com_offset, stiffness, length_error, damping, lag, inertia,
                   mass=mass)
    source = rows if callable(rows) else array_source(rows)
    playback = resolve_playback(robot, playback)
    overview, h = _first_pass(robot, source, playback)
    model = Model(robot, [case])
    x0, q0, nu0, offset, residuals, omega_max, omega_ax = \
        _start_states(robot, model, overview.first)
    _, _, omega_bound = _step_size(overview, h, omega_max, None, model.beta[:, 0])
    shrink = float(np.max(overview.first["cmd"] / overview.cmd_min))
    n_sub = substeps or mujoco_substeps(h, omega_bound, float(model.beta[0, 0]),
                                        float(omega_max[0]), shrink)
    dt = h / n_sub
    player = _Player(mujoco, mjcf_model(robot, case, timestep=dt), case)
    player.set_state(x0[0], q0[0], nu0[0])
    settings = {"engine": "mujoco", "mujoco_version": mujoco.__version__, "dt": dt,
                "substeps": n_sub, "steps": (overview.rows - 1) * n_sub, "row_interval": h,
                "omega_bound": omega_bound, "step_factor": omega_bound * dt,
                "integrator": "MuJoCo semi-implicit Euler, cable law applied as qfrc_applied",
                "playback": playback, "omega_axial": float(omega_ax[0]),
                "omega_max": float(omega_max[0]), "beta": player.beta,
                "start_residual": residuals[0], "slack_tension": slack_tension}
    records = _Records(model, overview.rows, tolerance, slack_tension)
    lag_filter = None if case.lag is None else Lag(dt, case.lag)
    _play(robot, player, source, (offset[0], h, n_sub, lag_filter, dt), records, playback)
    return records.results(robot, [settings], tolerance)[0]
