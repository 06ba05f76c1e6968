"""Forward simulation: the rigid platform on six elastic, unilateral cables.

The planner (paper Secs. 3-4) assumes rigid cables and a centre of mass
exactly at P; the paper leaves their effect as future work (Sec. 8) and its
prototype tilted by up to 3 degrees (Sec. 7, Fig. 9).  This module plays an
exported CSV on a model without those two assumptions and reports how far
the platform leaves the plan, how much it rotates and whether a cable goes
slack.

The model
---------
- **Platform**: a rigid body of mass m (``robot.mass``) and inertia tensor I
  about its real centre of mass G (body frame; default
  :func:`planner.robot.plate_inertia`).  G may sit off P: ``com_offset`` delta (body frame,
  m) puts it at G = P + R delta, R the platform's rotation; the attachment
  points stay at P + R b_i.  State: G (world), its velocity, the attitude as
  a unit quaternion q (scalar first, body to world) and the body angular
  velocity omega.
- **Cables**: straight, massless Kelvin-Voigt springs, stiffness
  k_i = EA / l0_i (l0_i the unstretched length), pulling only when
  stretched:

      T_i = max(0, k_i (s_i + beta s_i'))  if s_i = L_i - l0_i > 0,  else 0,

  with L_i = |a_i - B_i| the geometric length.  ``damping`` zeta is the
  damping ratio of the platform's axial (vertical bounce) mode at home,
  omega_ax = sqrt(k_z / m): beta = 2 zeta / omega_ax
  (:func:`planner.elastic.damping_time`, the beta the exporter feeds
  forward; stiffness-proportional damping, so a mode of frequency omega gets
  zeta omega / omega_ax).
- **Winches**: each winch pays out its pair's commanded length
  l_k = l_k(home) + r_eff theta_k from the CSV's drum columns (cubic
  Hermite between rows, with l' = r_eff omega_k from the omega columns),
  both cables of a pair by the same amount, optionally through a
  first-order lag T_lag l_w' = l_cmd - l_w (integrated exactly for the
  Hermite command sampled at the integration step).  A CSV of
  ``planner plan`` has the stretch fed forward (:mod:`planner.elastic`);
  one whose drum columns follow the geometric lengths plays them as they
  are.
- **Assembly**: the robot is assembled at its static equilibrium at home
  with the robot's (planned) stiffness: cable i's unstretched length there
  is L0_i(home) = rho_i(home) / (1 + tau_i(home) / EA_i); then
  L0_i(t) = L0_i(home) + (l_k(t) - l_k(home)) + e_i, e_i the per-cable
  ``length_error``.
- **Start**: when the CSV's first row is at rest, the platform starts at
  rest in its own static equilibrium under those lengths (found by
  Levenberg-Marquardt; with a CoM offset, a length error or another
  stiffness it is not exactly the planned pose), as a real platform hangs
  before the motion starts.  A moving first row starts the platform at
  that row's position and velocity, at the planned attitude, its cables
  stretched by the lengths the CSV commands there (which match its
  acceleration when the stretch was fed forward).

The integrator
--------------
Velocity Verlet (kick-drift-kick, symplectic for the conservative part):
half-step velocity kicks with the forces, a drift of G, the attitude
advanced by the exact exponential map of the half-step body rate w,
q <- q (x) [cos(|w| dt / 2), sin(|w| dt / 2) w / |w|] (so |q| = 1 to
rounding), the gyroscopic term w x I w explicit.  One force evaluation per step; no secular energy
drift with damping off (the energy error oscillates with an amplitude
~ (omega dt)^2 / 8 of the mode energy instead of growing, unlike explicit
RK4 which bleeds (omega dt)^6 / 72 of it per step); stable for
omega_max dt < 2.  The damping term uses the velocity predicted at the
new step (second order).

The step: the six rigid-body modes of the platform on its cables are found
at the start pose (linearised stiffness K by central differences,
eigenvalues of M^-1 K, M = diag(m, m, m, I)); omega_max, the highest, is
raised by sqrt(max l0(0) / l0(t)) for the stiffening of the shortest cable
along the motion, and dt is the largest step with omega_max dt <=
:data:`STEP_FACTOR` (= 0.5: 12.6 steps or more per period of the highest
mode, phase error (omega dt)^2 / 24 <= 1 %) that divides the CSV's row
interval.  The axial (vertical bounce) mode omega_ax = sqrt(K_zz / m) sets
the damping.  For the paper's experiment (EA = 100 kN, 2 kg, 1 kHz rows):
omega_ax = 450.8 rad/s (71.7 Hz), omega_max = 698.4 rad/s, bound 722.9 rad/s,
dt = 0.5 ms (omega dt = 0.36); a step four times shorter changes the
positions by < 1e-9 m and the tensions by < 1e-5 N.

Streaming
---------
Every run streams (:func:`simulate_stream`): a first pass over the rows
checks them and finds the step; the second integrates them a window of
rows at a time (:data:`WINDOW_STEPS` steps over the cases; a multiple of
:data:`_RENORM_ROWS` rows, so the renormalisations fall where they would
in one pass), carrying the integrator's state, the winch lag filters and
the open slack runs over, so that any window gives the same run, bit for
bit (up to the order of one sum, the mean error).  The figures of the
verdict and the summary are taken while it streams
(:mod:`planner.simrecord`); the per-row series are kept whole up to
:data:`planner.simrecord.SERIES_ROWS` rows, as min/max envelopes beyond.
:func:`simulate_csv` reads the file in chunks (:func:`csv_source`), so its
memory does not grow with the rows; the work is bounded by
:data:`planner.schema.MAX_SIMULATION_STEPS` (:func:`refuse_long_csv`).

Main entries: :func:`simulate_csv` (problem file + CSV), :func:`simulate`
(a robot and CSV columns), :func:`simulate_cases` (several parameter sets
at once, vectorised), :func:`simulate_stream` (the same from a source of
row chunks), :func:`tilt_sensitivity`, :func:`plot_simulation`.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

from . import schema
from .csvread import READ_CHUNK, iter_csv
from .elastic import damping_time, home_command, home_state, winch_lead
from .errors import InputError
from .plots import direct_labels, finish, new_figure
from .robot import PAIR_NAMES
from .simrecord import Figures, Series, SlackRuns

#: Default tracking tolerance |p_sim - p_plan|, m: 10 mm, the size of the
#: largest tracking error the paper's prototype showed (12 mm, Sec. 7).
DEFAULT_TOLERANCE = 0.01

#: omega_max * dt of the default step (see the module docstring).
STEP_FACTOR = 0.5

#: The step is refused above this omega_max * dt (velocity Verlet is stable
#: below 2).
STABILITY_LIMIT = 1.8

#: Largest |v| (m/s) and |a| (m/s^2) component of the CSV's first row.
REST_TOL = 1e-6

#: Largest mismatch between a CSV's rho columns and |a*_k - p|, m.
GEOMETRY_TOL = 1e-6

#: Steps whose tension-law constants are computed at once (numpy reference
#: integrator).
_CHUNK = 2048

#: Rows between two renormalisations of the quaternions, which are also the
#: points where a diverged simulation is caught.
_RENORM_ROWS = 256

#: Steps unrolled into one call of the compiled step map (:func:`_step_block`):
#: long enough to hide the call (~1 us), short enough to build in ~30 ms and
#: stay in cache (128 and more run slower); divides ``_RENORM_ROWS``, so a
#: block never straddles a renormalisation.
_BLOCK = 32

#: Private switch: True runs the numpy reference integrator
#: (:func:`_reference_steps`) instead of the compiled CasADi step map
#: (:func:`_kernel_steps`); the tests compare the two.
_REFERENCE = False

_COLUMNS = ("t", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az",
            *(f"rho_{k}" for k in PAIR_NAMES), *(f"theta_{k}" for k in PAIR_NAMES),
            *(f"omega_{k}" for k in PAIR_NAMES),
            *(f"tau_{i}" for i in range(1, 7)))


# ---------------------------------------------------------------- rotations
def quat_to_matrix(q) -> np.ndarray:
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


def _quat_mul(a, b, out=None):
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


def _quat_exp(phi):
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


def roll_pitch_yaw(q) -> np.ndarray:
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


# ---------------------------------------------------------------- parameters
@dataclass
class Case:
    """One set of model parameters (see :func:`simulate` for the meaning).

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
    def of(cls, robot, com_offset=None, stiffness=None, length_error=None,
           damping=None, lag=None, inertia=None, initial_velocity=(0.0, 0.0, 0.0),
           initial_angular_velocity=(0.0, 0.0, 0.0), mass=None) -> "Case":
        """Check and complete the parameters (defaults as in :func:`simulate`:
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


# ---------------------------------------------------------------- results
def _duration(seconds: float) -> str:
    return f"{1e3 * seconds:.3g} ms" if seconds < 1 else f"{seconds:.3g} s"


@dataclass
class SlackEvent:
    """A cable without tension from ``start`` to ``end``.

    Attributes
    ----------
    cable : int
        1..6, the user's cable numbering.
    start, end : float
        s; ``end`` is the first step with tension again (or the end of the
        simulation).
    """

    cable: int
    start: float
    end: float

    @property
    def duration(self) -> float:
        """s."""
        return self.end - self.start

    def describe(self) -> str:
        return (f"cable {self.cable} went slack at t = {self.start:.4f} s "
                f"for {_duration(self.duration)}")


@dataclass
class SimResult:
    """What :func:`simulate` found, sampled at the CSV's rows.

    The series (``t`` to ``energy``) hold every row of a run of up to
    :data:`planner.simrecord.SERIES_ROWS` rows; a longer run keeps per-bin
    min/max envelopes of them instead (``bin_rows`` rows a bin, two points
    a bin: each column's minimum at the bin's first row time, its maximum at
    its last, :class:`planner.simrecord.Series`), so N is then about
    2 x :data:`~planner.simrecord.SERIES_BINS`.  ``figures``, the
    verdict and :meth:`summary` are exact either way (computed while the
    run streams).

    Attributes
    ----------
    t : (N,) s
    p : (N, 3) m, simulated position of P (the point the plan moves)
    p_plan : (N, 3) m, the CSV's positions
    error : (N,) m, |p - p_plan|
    quaternion : (N, 4) attitude (w, x, y, z), body to world; the plan's is
        the identity
    rpy : (N, 3) rad, roll, pitch, yaw (ZYX) w.r.t. the planned orientation
    tilt : (N,) rad, angle between the platform's z axis and the vertical
    angular_velocity : (N, 3) rad/s, body frame
    tensions : (N, 6) N, simulated cable tensions
    tensions_plan : (N, 6) N, the CSV's (rigid-cable) tensions
    min_tension : (N,) N, smallest simulated tension at each row
    energy : (N,) J, kinetic + gravitational + elastic energy (conserved
        only with damping 0 and fixed winches)
    slack : list of SlackEvent, found at every integration step
    tolerance : float, m
    ok : bool, no slack event and ``error`` <= ``tolerance`` throughout
    message : str, one paragraph: when and which cable went slack, when the
        platform left the plan, or how well it tracked
    case : Case, the model parameters
    settings : dict, the integration settings: ``dt`` (s), ``substeps``
        (steps per row), ``omega_axial``, ``omega_max`` (rad/s, at the start),
        ``omega_bound`` (rad/s, used for dt), ``beta`` (s), ``steps``
    figures : dict, exact over every row: ``max_error`` (m) and
        ``max_error_time`` (s), ``mean_error``, ``max_tilt``, ``start_tilt``,
        ``max_rotation`` (rad), ``max_abs_rpy`` (3, rad), ``min_tension``
        (N, the smallest at a row), ``min_tension_time``,
        ``min_tension_cable`` (1..6), ``max_tension``,
        ``max_tension_deviation`` (N, from the planned tensions)
    bin_rows : int, rows per point of the series (1: every row)
    """

    t: np.ndarray
    p: np.ndarray
    p_plan: np.ndarray
    error: np.ndarray
    quaternion: np.ndarray
    rpy: np.ndarray
    tilt: np.ndarray
    angular_velocity: np.ndarray
    tensions: np.ndarray
    tensions_plan: np.ndarray
    min_tension: np.ndarray
    energy: np.ndarray
    slack: list
    tolerance: float
    ok: bool
    message: str
    case: Case
    settings: dict = field(default_factory=dict)
    figures: dict = field(default_factory=dict)
    bin_rows: int = 1

    @property
    def max_error(self) -> float:
        """Largest |p - p_plan|, m."""
        return self.figures["max_error"]

    @property
    def max_tilt(self) -> float:
        """Largest tilt from the vertical, rad."""
        return self.figures["max_tilt"]

    @property
    def max_rotation(self) -> float:
        """Largest rotation angle from the planned orientation, rad."""
        return self.figures["max_rotation"]

    def summary(self) -> dict:
        """The headline figures, JSON-ready (SI units, rad): ``figures``
        less ``min_tension_cable``, with ``ok``, ``message``, the slack
        events, the case, the settings and ``bin_rows``."""
        figures = {k: v for k, v in self.figures.items() if k != "min_tension_cable"}
        return {"ok": self.ok, "message": self.message, **figures,
                "slack_events": [{"cable": e.cable, "start": e.start, "end": e.end}
                                 for e in self.slack],
                "case": self.case.describe(), "settings": dict(self.settings),
                "bin_rows": self.bin_rows}


# ---------------------------------------------------------------- the model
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
            e[a, k] = _quat_mul(qa, ph)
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


class _Model:
    """Everything the integrator needs for B cases, as arrays with a leading
    batch axis (B, ...).  The force law is evaluated in the body frame,
    where the attachment points are constant."""

    def __init__(self, robot, cases: Sequence[Case]):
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

    def kernel_parameters(self, dt) -> np.ndarray:
        """The (B, :data:`_N_PARAM`) parameter vectors of the compiled step
        map (layout :data:`_PARAM`), one row per case, with the step dt (s)."""
        out = np.empty((self.shape, _N_PARAM))
        out[:, _PARAM["frame"]] = self.frame.ravel()
        out[:, _PARAM["bc"]] = self.bc.reshape(self.shape, 18)
        out[:, _PARAM["ea"]] = self.ea
        out[:, _PARAM["beta"]] = self.beta[:, 0]
        # Column-major, as casadi.reshape reads them.
        out[:, _PARAM["inertia"]] = self.inertia.transpose(0, 2, 1).reshape(self.shape, 9)
        out[:, _PARAM["inertia_inv"]] = \
            self.mass_inv[:, 3:, 3:].transpose(0, 2, 1).reshape(self.shape, 9)
        out[:, _PARAM["mass_inv"]] = self.mass_inv[:, 0, 0]
        out[:, _PARAM["weight"]] = self.gravity[:, 2]
        out[:, _PARAM["dt"]] = dt
        return out

    def _sub(self, k) -> "_Model":
        """A one-case model with case k's parameters."""
        return _Model(self.robot, [self.cases[k]])._with_beta(self.beta[k:k + 1])

    def _with_beta(self, beta):
        self.beta = np.array(beta, dtype=float).reshape(-1, 1)
        return self

    def coefficients(self, l0, l0_dot):
        """Per-step constants of the tension law T = k L + kb L' + c0 (while
        L > l0): k = EA / l0, kb = beta k, c0 = -k l0 - kb l0'.  Shapes of
        ``l0`` (..., B, 6)."""
        k = self.ea / l0
        kb = self.beta * k
        return k, kb, -k * l0 - kb * l0_dot

    def forces(self, x, q, nu, l0, k, kb, c0):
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

    def acceleration(self, wrench, nu):
        """Newton-Euler: (G'' world, omega' body), (B, 6), from the wrench of
        :meth:`forces` and the velocities (the gyroscopic term w x I w)."""
        w = nu[:, 3:]
        iw = (self.inertia @ w[..., None])[..., 0]
        gen = wrench.copy()
        gen[:, 3:] -= w[:, _P1] * iw[:, _P2] - w[:, _P2] * iw[:, _P1]
        return (self.mass_inv @ gen[..., None])[..., 0]

    def energy(self, x, q, v, w, l0):
        """Kinetic + gravitational + elastic energy, J, states with leading
        axes (..., B)."""
        rot = quat_to_matrix(q)
        r = self.bc @ np.swapaxes(rot, -1, -2)                          # R b_i, (..., B, 6, 3)
        u = self.frame - x[..., None, :] - r
        stretch = np.linalg.norm(u, axis=-1) - l0
        elastic = 0.5 * np.sum((self.ea / l0) * np.maximum(stretch, 0.0) ** 2, axis=-1)
        iw = np.einsum("bij,...bj->...bi", self.inertia, w)
        kinetic = 0.5 * self.masses * np.sum(v * v, axis=-1) + 0.5 * np.sum(w * iw, axis=-1)
        return kinetic + self.masses * self.robot.gravity * x[..., 2] + elastic


def _advance(q, w, dt):
    """q (x) exp(w dt): the attitude after a step at constant body rate w
    (B, 3), rad/s; exact for that rate, so |q| stays 1 to rounding."""
    phi = w * dt
    half = 0.5 * np.sqrt((phi * phi).sum(axis=1))
    scale = np.sin(half) / np.maximum(2.0 * half, 1e-300)           # sin(a/2) / a
    g = (q @ _QUAT_E).reshape(len(q), 3, 4)                          # q (x) (0, e_k)
    return np.cos(half)[:, None] * q + scale[:, None] * (phi[:, None, :] @ g)[:, 0]


# ---------------------------------------------------------------- commands
def _stack(cols, names) -> np.ndarray:
    """The columns ``names`` of a window side by side, (R, len(names))."""
    return np.column_stack([np.asarray(cols[c], dtype=float) for c in names])


class _Overview:
    """The first pass over a CSV's rows: what the simulation must know before
    its first step (the rows, the row interval, the first row, the shortest
    commanded length of each pair, which sets the step) and the checks of the
    columns against the robot, fed window by window (:meth:`feed`)."""

    def __init__(self, robot):
        self.robot, self.rows, self.first = robot, 0, None
        self.t0 = self.t_last = None
        self.step_lo, self.step_hi, self.gap = math.inf, -math.inf, 0.0
        self.cmd_min = np.full(3, np.inf)

    def feed(self, cols) -> None:
        """The next rows: a dict of columns, each (R,)."""
        if self.first is None:
            missing = [c for c in _COLUMNS if c not in cols]
            if missing:
                raise ValueError(f"the CSV lacks the column(s) {', '.join(missing)}")
        t = np.asarray(cols["t"], dtype=float)
        if not len(t):
            return
        step = np.diff(t if self.t_last is None else np.r_[self.t_last, t])
        if len(step):
            self.step_lo = min(self.step_lo, float(step.min()))
            self.step_hi = max(self.step_hi, float(step.max()))
        p = _stack(cols, ("x", "y", "z"))
        rho = _stack(cols, [f"rho_{k}" for k in PAIR_NAMES])
        gap = np.abs(np.linalg.norm(self.robot.astar[None] - p[:, None], axis=2) - rho).max()
        self.gap = max(self.gap, float(gap))
        cmd = None
        if self.robot.winch is not None:
            cmd = home_command(self.robot) + self.robot.winch.effective_radius * _stack(
                cols, [f"theta_{k}" for k in PAIR_NAMES])
            self.cmd_min = np.minimum(self.cmd_min, cmd.min(axis=0))
        if self.first is None:
            self.t0 = float(t[0])
            self.first = {"p": p[0], "v": _stack(cols, ("vx", "vy", "vz"))[0],
                          "a": _stack(cols, ("ax", "ay", "az"))[0],
                          "cmd": None if cmd is None else cmd[0]}
        self.rows += len(t)
        self.t_last = float(t[-1])

    def finish(self) -> float:
        """The row interval h, s, once every row was fed.

        Raises
        ------
        ValueError
            Fewer than two rows, rows off t_k = k h from t = 0, rho columns
            of another robot, or a robot without a winch.
        """
        if self.rows < 2:
            raise ValueError("the CSV needs at least two rows")
        h = (self.t_last - self.t0) / (self.rows - 1)
        tol = 1e-9 + 1e-6 * abs(h)
        if not (h > 0 and abs(self.step_lo - h) <= tol and abs(self.step_hi - h) <= tol
                and abs(self.t0) < 1e-12):
            raise ValueError("the CSV's rows must be at t_k = k / rate from t = 0 "
                             "(uniform steps)")
        if self.gap > GEOMETRY_TOL:
            raise ValueError(f"the CSV's rho columns differ from |a*_k - p| of the problem's "
                             f"robot by up to {self.gap:.3g} m: the CSV was planned for "
                             "another robot")
        if self.robot.winch is None:
            raise ValueError("the robot has no winch (robot.winch): the drum columns theta_* "
                             "and omega_* cannot be turned into cable lengths")
        return h


def _windows(chunks, size: int):
    """Windows of ``size`` + 1 rows from consecutive chunks of rows (dicts of
    columns): rows [0, size], [size, 2 size], ... -- each starts at the row
    the one before ended at -- the last one shorter.  Only the columns the
    simulation reads are kept."""
    buf = None
    for cols in chunks:
        cols = {c: np.asarray(cols[c], dtype=float) for c in _COLUMNS}
        buf = cols if buf is None else {c: np.concatenate([buf[c], cols[c]]) for c in buf}
        start, n = 0, len(buf["t"])
        while n - start > size:
            yield {c: v[start:start + size + 1] for c, v in buf.items()}
            start += size
        buf = {c: v[start:] for c, v in buf.items()}
    if buf is not None and len(buf["t"]) > 1:
        yield buf


def array_source(rows):
    """A source of :func:`simulate_stream` for CSV columns in memory.

    Parameters
    ----------
    rows : dict of str -> ndarray, shape (N,)

    Returns
    -------
    callable
        Each call gives an iterator of dicts of columns (here one: ``rows``).
    """
    return lambda: iter([rows])


#: Rows :func:`csv_source` reads at a time: a quarter of the checker's
#: :data:`~planner.csvread.READ_CHUNK`, whose text buffers (about 2 kB a row
#: while a chunk is parsed) would otherwise set the peak memory.
STREAM_CHUNK = READ_CHUNK // 4


def csv_source(path, chunk_rows: int = STREAM_CHUNK):
    """A source of :func:`simulate_stream` that reads a CSV file in chunks.

    Each pass reads the file again through :func:`planner.csvread.iter_csv`
    (checked as it goes: a malformed file raises its one-line ValueError
    naming the file and line), ``chunk_rows`` rows at a time, so the
    simulation never holds the whole file.

    Parameters
    ----------
    path : str or os.PathLike
    chunk_rows : int

    Returns
    -------
    callable
        Each call gives an iterator of dicts of columns (R,).
    """
    def chunks():
        reader = iter_csv(path, _COLUMNS, chunk_rows)
        names = next(reader)
        for data, _ in reader:
            yield {name: data[:, c] for c, name in enumerate(names)}
    return chunks


def _hermite(h, y, dy, n_sub):
    """Cubic Hermite interpolation of rows (y, dy at t_k = k h) at the
    n_sub equal substeps of every row interval.  Returns values and
    derivatives at t = j h / n_sub, j = 0 .. (N-1) n_sub, shape (M, ...)."""
    s = np.arange(n_sub) / n_sub                                     # (n_sub,)
    h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
    h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
    d00, d10 = (6 * s ** 2 - 6 * s) / h, 3 * s ** 2 - 4 * s + 1
    d01, d11 = (-6 * s ** 2 + 6 * s) / h, 3 * s ** 2 - 2 * s
    y0, y1, m0, m1 = y[:-1, None], y[1:, None], dy[:-1, None], dy[1:, None]
    ex = (None, slice(None)) + (None,) * (y.ndim - 1)
    val = (h00[ex] * y0 + h10[ex] * h * m0 + h01[ex] * y1 + h11[ex] * h * m1)
    der = (d00[ex] * y0 + d10[ex] * m0 + d01[ex] * y1 + d11[ex] * m1)
    shape = (-1,) + y.shape[1:]
    val = np.concatenate([val.reshape(shape), y[-1:]])
    der = np.concatenate([der.reshape(shape), dy[-1:]])
    return val, der


class _Lag:
    """First-order lag T y' = u - y of a command u sampled every dt (piecewise
    linear between samples, integrated exactly), starting at rest (y_0 =
    u_0), fed window by window: the filter's state carries over, so the
    output is that of one pass over all samples."""

    def __init__(self, dt: float, lag: float):
        a = math.exp(-dt / lag)
        c = lag / dt * (1 - a)
        self.b, self.a, self.lag = [1 - c, c - a], [1.0, -a], lag
        self.u0 = self.zi = None

    def __call__(self, cmd):
        """y and y' = (u - y) / T of the next samples ``cmd`` (M, k)."""
        from scipy.signal import lfilter
        if self.u0 is None:                 # offset by u_0 so the filter starts at rest
            self.u0, self.zi = cmd[0].copy(), np.zeros((1, cmd.shape[1]))
        y, self.zi = lfilter(self.b, self.a, cmd - self.u0, axis=0, zi=self.zi)
        y += self.u0
        return y, (cmd - y) / self.lag

# ---------------------------------------------------------------- start state
def _equilibrium(model, k, x0, l0):
    """Static equilibrium of case k: (G, q) with zero force and torque, the
    unstretched lengths l0 (6,) fixed.  Returns x (3,), q (4,) and the
    residual norm (N)."""
    from scipy.optimize import least_squares
    scale = model.masses[k] * model.robot.gravity
    lever = max(model.robot.scale, 1e-3)
    one = model._sub(k)
    coef = one.coefficients(l0[None], np.zeros((1, 6)))

    def residual(z):
        x, q = z[None, :3], _quat_exp(z[None, 3:])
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
    return sol.x[:3], _quat_exp(sol.x[3:]), res


def _modes(model, k, x, q, l0):
    """Frequencies (rad/s, ascending, (6,)) of the six platform modes of
    case k linearised at rest at (x, q), and the axial one sqrt(K_zz / m)."""
    one = model._sub(k)
    coef = one.coefficients(l0[None], np.zeros((1, 6)))
    zero = np.zeros((1, 6))

    def gen(z):
        xx = (x + z[:3])[None]
        qq = _quat_mul(q[None], _quat_exp(z[None, 3:]))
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




# ---------------------------------------------------------------- integration
#: Layout of one case's parameter vector of the compiled step map: the frame
#: exit points a_i and the attachment points b_i - delta (body frame, about G)
#: as 6 x 3 row-major, EA (N), beta (s), the inertia tensor and its inverse
#: (column-major), 1 / m, the weight -m g (N, along z) and the step dt (s).
_PARAM = {"frame": slice(0, 18), "bc": slice(18, 36), "ea": slice(36, 42), "beta": 42,
          "inertia": slice(43, 52), "inertia_inv": slice(52, 61), "mass_inv": 61,
          "weight": 62, "dt": 63}
_N_PARAM = 64

#: The compiled step's state: x (3), q (4), the half-step velocities nu_half
#: (6) and the accelerations (6) of the step; its output at every step adds
#: the tensions (6) and the velocities at the step nu_half + dt acc / 2 (6).
_N_STATE, _N_OUT = 19, 31


def _step_expressions(s, c, p):
    """One velocity-Verlet step as CasADi SX expressions: the formulas of
    :func:`_reference_steps` (:func:`_advance`, :meth:`_Model.coefficients`,
    :meth:`_Model.forces`, :meth:`_Model.acceleration`) for one case.

    Parameters
    ----------
    s : SX (19,)
        State before the step (:data:`_N_STATE`).
    c : SX (12,)
        The unstretched lengths l0 (m) and their rates (m/s) at the new step.
    p : SX (64,)
        The case's parameters (:data:`_PARAM`).

    Returns
    -------
    SX (31,)
        The state after the step, its tensions (N) and velocities.
    """
    import casadi as ca
    x, q, nu_half, acc = s[0:3], s[3:7], s[7:13], s[13:19]
    l0, l0_dot = c[0:6], c[6:12]
    frame = ca.reshape(p[_PARAM["frame"]], 3, 6)                     # columns a_i
    bc = ca.reshape(p[_PARAM["bc"]], 3, 6)
    ea, beta = p[_PARAM["ea"]], p[_PARAM["beta"]]
    inertia = ca.reshape(p[_PARAM["inertia"]], 3, 3)
    inertia_inv = ca.reshape(p[_PARAM["inertia_inv"]], 3, 3)
    mass_inv, weight, dt = p[_PARAM["mass_inv"]], p[_PARAM["weight"]], p[_PARAM["dt"]]
    half = 0.5 * dt
    # Drift and the exponential-map attitude (_advance).
    x = x + dt * nu_half[0:3]
    phi = nu_half[3:6] * dt
    angle = 0.5 * ca.sqrt(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2])
    scale = ca.sin(angle) / ca.fmax(2.0 * angle, 1e-300)
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    p1, p2, p3 = phi[0], phi[1], phi[2]
    q_phi = ca.vertcat(-qx * p1 - qy * p2 - qz * p3, qw * p1 + qy * p3 - qz * p2,
                       qw * p2 - qx * p3 + qz * p1, qw * p3 + qx * p2 - qy * p1)
    q = ca.cos(angle) * q + scale * q_phi
    nu_pred = nu_half + half * acc
    # Tension-law constants (_Model.coefficients).
    k = ea / l0
    kb = beta * k
    c0 = -k * l0 - kb * l0_dot
    # Cable wrench (_Model.forces): R from q q^T, exact for |q| = 1.
    w, a, b, d = q[0], q[1], q[2], q[3]
    rot = ca.vertcat(
        ca.horzcat(w * w + a * a - b * b - d * d, 2 * (a * b - w * d), 2 * (a * d + w * b)),
        ca.horzcat(2 * (a * b + w * d), w * w - a * a + b * b - d * d, 2 * (b * d - w * a)),
        ca.horzcat(2 * (a * d - w * b), 2 * (b * d + w * a), w * w - a * a - b * b + d * d))
    u = ca.mtimes(rot.T, frame - ca.repmat(x, 1, 6)) - bc           # B_i -> A_i, body
    length = ca.sqrt(ca.sum1(u * u)).T
    u = u / ca.repmat(length.T, 3, 1)
    moment = ca.cross(bc, u, 1)                                       # b_i x u_i
    v_body = ca.mtimes(rot.T, nu_pred[0:3])
    l_dot = -(ca.mtimes(u.T, v_body) + ca.mtimes(moment.T, nu_pred[3:6]))
    tension = ca.fmax(k * length + kb * l_dot + c0, 0.0) * (length > l0)
    force = ca.mtimes(rot, ca.mtimes(u, tension)) + ca.vertcat(0.0, 0.0, weight)
    torque = ca.mtimes(moment, tension)
    # Newton-Euler (_Model.acceleration).
    omega = nu_pred[3:6]
    gyro = ca.cross(omega, ca.mtimes(inertia, omega))
    acc = ca.vertcat(mass_inv * force, ca.mtimes(inertia_inv, torque - gyro))
    nu = nu_half + half * acc
    nu_half = nu_half + dt * acc
    return ca.vertcat(x, q, nu_half, acc, tension, nu)


@functools.lru_cache(maxsize=None)
def _step_block(n: int):
    """The compiled map of n steps (CasADi SX function, unrolled): (state
    (19,), commands (12 n,), parameters (64,)) -> the 31 outputs of every
    step, (31 n,).  Built once per process and n."""
    import casadi as ca
    s = ca.SX.sym("s", _N_STATE)
    c = ca.SX.sym("c", 12 * n)
    p = ca.SX.sym("p", _N_PARAM)
    if n == 1:
        return ca.Function("sim_step", [s, c, p], [_step_expressions(s, c, p)])
    one = _step_block(1)
    out, state = [], s
    for j in range(n):
        y = one(state, c[12 * j:12 * j + 12], p)
        out.append(y)
        state = y[:_N_STATE]
    return ca.Function(f"sim_block_{n}", [s, c, p], [ca.vertcat(*out)])


class _Integrator:
    """Velocity Verlet (leapfrog form) with the exponential-map attitude, run
    window by window: the state (G, q, the half-step velocities and the
    accelerations of every case) carries over from one :meth:`advance` to
    the next, so any split of the steps gives the same run.

    The steps run in the compiled CasADi step map (:func:`_kernel_steps`,
    :data:`_BLOCK` steps a call), or in numpy (:func:`_reference_steps`,
    the reference) when :data:`_REFERENCE` is set; both evaluate the same
    formulas and agree to rounding.  The quaternions are renormalised, and
    a diverged state refused, every :data:`_RENORM_ROWS` rows (counted from
    the start, so a window of a multiple of that many rows does not move
    them).

    Parameters
    ----------
    model : _Model
        B cases.
    dt : float
        s.
    n_sub : int
        Steps per recorded row.
    """

    def __init__(self, model, dt: float, n_sub: int):
        self.model, self.dt, self.n_sub = model, dt, n_sub
        self.state, self.step = None, 0

    def start(self, x0, q0, nu0, l0, l0_dot) -> np.ndarray:
        """Set the state at step 0: G x0 (B, 3) m, attitude q0 (B, 4),
        velocities nu0 (B, 6) (of G, m/s, world; body rate, rad/s) under
        the unstretched lengths l0 (B, 6), m, and their rates l0_dot (m/s).
        Returns the tensions (B, 6), N."""
        model = self.model
        x, q, nu = (np.array(a, dtype=float) for a in (x0, q0, nu0))
        coef = model.coefficients(l0[None], l0_dot[None])
        wrench, tension = model.forces(x, q, nu, l0, *(c[0] for c in coef))
        acc = model.acceleration(wrench, nu)
        self.state = np.concatenate([x, q, nu + 0.5 * self.dt * acc, acc], axis=1)
        self.step = 0
        return tension

    def advance(self, l0, l0_dot) -> tuple:
        """The next M steps (M a multiple of n_sub), under the unstretched
        lengths l0 (M, B, 6), m, and their rates (m/s) at those steps.

        Returns
        -------
        rec_x : (M / n_sub, B, 3); rec_q : (..., B, 4); rec_nu : (..., B, 6)
            The state at every n_sub-th of these steps.
        tension_steps : (M, B, 6)
            N, at every step.

        Raises
        ------
        FloatingPointError
            When the state is not finite at a renormalisation.
        """
        nb, n_steps = self.model.shape, len(l0)
        n_rows = n_steps // self.n_sub
        out = (np.empty((n_rows, nb, 3)), np.empty((n_rows, nb, 4)), np.empty((n_rows, nb, 6)),
               np.empty((n_steps, nb, 6)))
        steps = _reference_steps if _REFERENCE else _kernel_steps
        self.state = steps(self.model, self.state, l0, l0_dot, self.dt, self.n_sub,
                           self.step, out)
        self.step += n_steps
        return out


def _integrate(model, x0, q0, nu0, l0_all, l0_dot_all, dt, n_sub):
    """One :class:`_Integrator` run over every step at once.

    Parameters
    ----------
    model : _Model
        B cases.
    x0 : (B, 3) m; q0 : (B, 4); nu0 : (B, 6) m/s and rad/s (body)
        Start state: G, attitude, velocity of G and body angular velocity.
    l0_all, l0_dot_all : (M + 1, B, 6)
        Unstretched lengths (m) and their rates (m/s) at the M + 1 step
        times j dt.
    dt : float
        s.
    n_sub : int
        Steps per recorded row; M must be a multiple.

    Returns
    -------
    rec_x : (M / n_sub + 1, B, 3); rec_q : (..., B, 4); rec_nu : (..., B, 6)
        The state at every n_sub-th step.
    tension_steps : (M + 1, B, 6)
        N, at every step.
    """
    run = _Integrator(model, dt, n_sub)
    tension = run.start(x0, q0, nu0, l0_all[0], l0_dot_all[0])
    rec = run.advance(l0_all[1:], l0_dot_all[1:])
    return tuple(np.concatenate([np.asarray(a, dtype=float)[None], r])
                 for a, r in zip((x0, q0, nu0, tension), rec))


def _diverged(x, time):
    """Raise FloatingPointError unless every position x is finite."""
    if not np.all(np.isfinite(x)):
        raise FloatingPointError(f"the simulation diverged before t = {time:.4f} s")


def _reference_steps(model, state, l0, l0_dot, dt, n_sub, step0, out):
    """The steps of :meth:`_Integrator.advance` in numpy, all cases at once,
    from ``state`` (B, 19) at step ``step0``, filling ``out`` = (rec_x,
    rec_q, rec_nu, tension_steps); returns the state after them."""
    rec_x, rec_q, rec_nu, tension_steps = out
    x, q, nu_half, acc = state[:, 0:3], state[:, 3:7], state[:, 7:13], state[:, 13:19]
    half = 0.5 * dt
    chunk = _CHUNK
    for n in range(len(l0)):
        if n % chunk == 0:                  # tension-law constants of the next steps
            k_all, kb_all, c0_all = model.coefficients(l0[n:n + chunk], l0_dot[n:n + chunk])
        j = n % chunk
        x = x + dt * nu_half[:, :3]
        q = _advance(q, nu_half[:, 3:], dt)
        # Damping and the gyroscopic term see the velocities predicted at the new step.
        nu_pred = nu_half + half * acc
        wrench, tension = model.forces(x, q, nu_pred, l0[n], k_all[j], kb_all[j], c0_all[j])
        acc = model.acceleration(wrench, nu_pred)
        tension_steps[n] = tension
        if (n + 1) % n_sub == 0:
            r = (n + 1) // n_sub
            rec_x[r - 1], rec_q[r - 1], rec_nu[r - 1] = x, q, nu_half + half * acc
            if (step0 // n_sub + r) % _RENORM_ROWS == 0:
                q /= np.sqrt((q * q).sum(axis=1))[:, None]
                _diverged(x, (step0 + n + 1) * dt)
        nu_half = nu_half + dt * acc
    return np.concatenate([x, q, nu_half, acc], axis=1)


def _kernel_steps(model, state, l0, l0_dot, dt, n_sub, step0, out):
    """The steps of :meth:`_Integrator.advance` in the compiled CasADi step
    map: as :func:`_reference_steps`, a case at a time over each stretch of
    :data:`_RENORM_ROWS` rows (the cases are independent), :data:`_BLOCK`
    steps a call through a :meth:`casadi.Function.buffer` on numpy memory."""
    rec_x, rec_q, rec_nu, tension_steps = out
    nb, n_steps = len(state), len(l0)
    period = _RENORM_ROWS * n_sub           # steps between two renormalisations
    params = model.kernel_parameters(dt)
    state = np.array(state, dtype=float)
    block = _step_block(_BLOCK).buffer()
    single = _step_block(1).buffer()
    # The first stretch ends at the next renormalisation of the whole run.
    first = period - step0 % period
    for start in [0, *range(first, n_steps, period)]:
        size = min(first if start == 0 else period, n_steps - start)
        if size <= 0:
            continue
        steps = slice(start, start + size)
        cmd = np.empty((nb, size, 12))
        cmd[:, :, :6] = l0[steps].transpose(1, 0, 2)
        cmd[:, :, 6:] = l0_dot[steps].transpose(1, 0, 2)
        res = np.empty((nb, size, _N_OUT))
        for k in range(nb):
            _run_case(block, single, state[k], cmd[k].reshape(-1), params[k],
                      res[k].reshape(-1), size)
        tension_steps[steps] = res[:, :, 19:25].transpose(1, 0, 2)
        rows = res[:, n_sub - 1::n_sub].transpose(1, 0, 2)           # (size / n_sub, B, 31)
        r = slice(start // n_sub, start // n_sub + len(rows))
        rec_x[r], rec_q[r], rec_nu[r] = rows[..., 0:3], rows[..., 3:7], rows[..., 25:31]
        state = np.ascontiguousarray(res[:, -1, :_N_STATE])
        if (step0 + start + size) % period == 0:     # at a multiple of _RENORM_ROWS rows
            q = state[:, 3:7]
            q /= np.sqrt((q * q).sum(axis=1))[:, None]
            _diverged(state[:, :3], (step0 + start + size) * dt)
    return state


def _run_case(block, single, state, cmd, param, res, size):
    """``size`` steps of one case from ``state`` (19,) with the commands
    ``cmd`` (12 size,) and parameters ``param`` (64,), the outputs into
    ``res`` (31 size,): blocks of :data:`_BLOCK` steps, then single steps.
    ``block`` and ``single`` are (FunctionBuffer, evaluate) pairs of
    :func:`_step_block`; the buffers point into these arrays, which stay
    alive for the call."""
    src, done = state, 0
    for (buf, run), n in ((block, _BLOCK), (single, 1)):
        if size - done < n:
            continue
        buf.set_arg(2, memoryview(param))
        while size - done >= n:
            buf.set_arg(0, memoryview(src))
            buf.set_arg(1, memoryview(cmd[12 * done:12 * (done + n)]))
            buf.set_res(0, memoryview(res[_N_OUT * done:_N_OUT * (done + n)]))
            run()
            done += n
            src = res[_N_OUT * (done - 1):_N_OUT * (done - 1) + _N_STATE]
        if buf.ret():                       # set by the evaluations above
            raise RuntimeError("the compiled step map failed")


# ---------------------------------------------------------------- the driver
#: Integration steps x cases of one window of a streamed simulation (its
#: rows: a multiple of :data:`_RENORM_ROWS`); about 0.4 kB a step and case
#: while the window is integrated.
WINDOW_STEPS = 1 << 16

#: The pair (0, 1, 2) of each cable.
_PAIR_OF = np.arange(6) // 2


def _window_rows(n_sub: int, cases: int) -> int:
    """Rows of a window: :data:`WINDOW_STEPS` steps over every case, a
    multiple of :data:`_RENORM_ROWS` rows."""
    return _RENORM_ROWS * max(1, WINDOW_STEPS // (_RENORM_ROWS * n_sub * cases))


def _start_states(robot, model, first):
    """Start state of every case from the CSV's first row ``first`` (p, v, a,
    cmd of :class:`_Overview`): (x0 (B, 3), q0 (B, 4), nu0 (B, 6), the
    assembly offsets of the unstretched lengths (B, 6), m, the equilibrium
    residuals, omega_max and omega_axial (B,), rad/s); sets ``model.beta``."""
    # Assembly: cable i is cut so that the robot rests at home in static
    # equilibrium with the planned stiffness, L0_i(home) = rho(home) /
    # (1 + tau_i(home) / EA_i); the drum then moves both cables of its pair
    # by r_eff theta from there (module docstring).
    nb = model.shape
    _, _, l0_home = home_state(robot)
    offset = (l0_home - home_command(robot)[_PAIR_OF])[None, :] \
        + np.array([c.length_error for c in model.cases])               # (B, 6)
    at_rest = max(np.abs(first["v"]).max(), np.abs(first["a"]).max()) <= REST_TOL
    x0, q0 = np.empty((nb, 3)), np.empty((nb, 4))
    residuals, omega_max, omega_ax = [], np.empty(nb), np.empty(nb)
    for k in range(nb):
        l0_start = first["cmd"][_PAIR_OF] + offset[k]
        if at_rest:             # hanging still in its own static equilibrium
            x0[k], q0[k], res = _equilibrium(model, k, first["p"] + model.delta[k], l0_start)
        else:                   # moving as the first row says, the plan's attitude
            x0[k], q0[k], res = first["p"] + model.delta[k], np.array([1.0, 0, 0, 0]), 0.0
        residuals.append(res)
        freq, omega_ax[k] = _modes(model, k, x0[k], q0[k], l0_start)
        omega_max[k] = freq[-1]
        model.beta[k, 0] = damping_time(robot, model.cases[k].stiffness, model.cases[k].damping)
    v_start = np.zeros(3) if at_rest else first["v"]
    nu0 = np.array([np.r_[v_start + c.initial_velocity, c.initial_angular_velocity]
                    for c in model.cases])
    return x0, q0, nu0, offset, residuals, omega_max, omega_ax


def _step_size(overview, h, omega_max, dt):
    """(dt, steps per row, omega_bound): the step from the cable modes
    (module docstring), a divisor of the row interval h; ValueError when the
    run would exceed the step limit or be unstable."""
    shrink = float(np.max(overview.first["cmd"] / overview.cmd_min))
    omega_bound = float(np.max(omega_max) * math.sqrt(shrink))
    if dt is None:
        dt = STEP_FACTOR / omega_bound
    n_sub = max(1, int(math.ceil(h / float(dt) - 1e-9)))
    dt = h / n_sub
    if (overview.rows - 1) * n_sub > schema.MAX_SIMULATION_STEPS:
        raise ValueError(_too_long(overview.rows, n_sub))
    if omega_bound * dt > STABILITY_LIMIT:
        raise ValueError(f"dt = {dt:.3g} s is too long for cable modes up to {omega_bound:.4g} "
                         f"rad/s (omega dt = {omega_bound * dt:.3g} > {STABILITY_LIMIT}); "
                         f"use dt <= {STEP_FACTOR / omega_bound:.3g} s")
    return dt, n_sub, omega_bound



class _Records:
    """What a streamed run keeps of every case (:mod:`planner.simrecord`):
    the plan's and each case's series, figures and slack runs."""

    #: Columns of a case's series: p (3), error, quaternion (4), rpy (3),
    #: tilt, angular velocity (3), tensions (6), min tension, energy.
    LAYOUT = {"p": slice(0, 3), "error": 3, "quaternion": slice(4, 8), "rpy": slice(8, 11),
              "tilt": 11, "angular_velocity": slice(12, 15), "tensions": slice(15, 21),
              "min_tension": 21, "energy": 22}

    def __init__(self, model, rows, tolerance, slack_tension):
        self.model = model
        self.plan = Series(rows, 9)                     # p_plan (3), tau_plan (6)
        self.series = [Series(rows, 23) for _ in model.cases]
        self.figures = [Figures(tolerance) for _ in model.cases]
        self.slack = [SlackRuns(slack_tension) for _ in model.cases]

    def add_steps(self, times, tension) -> None:
        """Tensions (S, B, 6), N, at the steps ``times`` (S,), s."""
        for k in range(self.model.shape):
            self.figures[k].add_steps(times, tension[:, k])
            self.slack[k].add(times, tension[:, k])

    def add_rows(self, cols, x, q, nu, tension, l0) -> None:
        """The next rows: the CSV's columns ``cols`` (R,), the state x (R, B,
        3), q (R, B, 4), nu (R, B, 6), tensions (R, B, 6) N and unstretched
        lengths l0 (R, B, 6) m there."""
        t = cols["t"]
        p_plan = _stack(cols, ("x", "y", "z"))
        tau_plan = _stack(cols, [f"tau_{i}" for i in range(1, 7)])
        self.plan.add(t, np.concatenate([p_plan, tau_plan], axis=1))
        energy = self.model.energy(x, q, nu[..., :3], nu[..., 3:], l0)
        block = np.empty((len(t), 23))
        for k in range(self.model.shape):
            rot = quat_to_matrix(q[:, k])
            block[:, 0:3] = x[:, k] - rot @ self.model.delta[k]
            block[:, 3] = np.linalg.norm(block[:, 0:3] - p_plan, axis=1)
            block[:, 4:8] = q[:, k]
            block[:, 8:11] = roll_pitch_yaw(q[:, k])
            block[:, 11] = np.arccos(np.clip(rot[:, 2, 2], -1, 1))
            block[:, 12:15] = nu[:, k, 3:]
            block[:, 15:21] = tension[:, k]
            block[:, 21] = tension[:, k].min(axis=1)
            block[:, 22] = energy[:, k]
            rotation = 2 * np.arccos(np.clip(np.abs(q[:, k, 0]), 0, 1))
            self.figures[k].add_rows(t, block[:, 3], block[:, 11], rotation, block[:, 8:11],
                                     tension[:, k], tau_plan)
            self.series[k].add(t, block)

    def results(self, robot, settings, tolerance) -> list:
        """One :class:`SimResult` per case."""
        t, plan = self.plan.finish()
        out = []
        for k, case in enumerate(self.model.cases):
            _, s = self.series[k].finish()
            cols = {name: s[:, where] for name, where in self.LAYOUT.items()}
            fig = self.figures[k]
            slack = [SlackEvent(*e) for e in self.slack[k].finish()]
            ok, message = _verdict(fig, slack, robot.limits.tension[1])
            out.append(SimResult(t=t, p_plan=plan[:, 0:3], tensions_plan=plan[:, 3:9],
                                 slack=slack, tolerance=float(tolerance), ok=ok,
                                 message=message, case=case, settings=settings[k],
                                 figures=dict(fig.values), bin_rows=self.plan.bin, **cols))
        return out


def _run_windows(robot, model, source, start, rows_w, records):
    """Integrate the CSV window by window (``rows_w`` rows each) from the
    start state ``start`` = (x0, q0, nu0, offset, dt, n_sub), feeding
    ``records``."""
    x0, q0, nu0, offset, dt, n_sub = start
    h = dt * n_sub
    lags = [None if c.lag is None else _Lag(dt, c.lag) for c in model.cases]
    run = _Integrator(model, dt, n_sub)
    nb = model.shape
    for cols in _windows(source(), rows_w):
        cmd = home_command(robot) + robot.winch.effective_radius * _stack(
            cols, [f"theta_{k}" for k in PAIR_NAMES])
        cmd_dot = robot.winch.effective_radius * _stack(cols, [f"omega_{k}" for k in PAIR_NAMES])
        cmd, cmd_dot = _hermite(h, cmd, cmd_dot, n_sub)                 # (M + 1, 3)
        new = slice(0 if run.state is None else 1, None)                # steps not run yet
        l0, l0_dot = np.empty((len(cmd[new]), nb, 6)), np.empty((len(cmd[new]), nb, 6))
        for k, lag in enumerate(lags):
            lw, lw_dot = (cmd[new], cmd_dot[new]) if lag is None else lag(cmd[new])
            l0[:, k] = lw[:, _PAIR_OF] + offset[k]
            l0_dot[:, k] = lw_dot[:, _PAIR_OF]
        if np.any(l0 <= 0):
            raise ValueError("an unstretched cable length reaches zero: check length_error")
        if run.state is None:
            tension = run.start(x0, q0, nu0, l0[0], l0_dot[0])
            records.add_steps(np.zeros(1), tension[None])
            records.add_rows({c: v[:1] for c, v in cols.items()}, x0[None], q0[None],
                             nu0[None], tension[None], l0[:1])
            l0, l0_dot = l0[1:], l0_dot[1:]
        step0 = run.step
        rec_x, rec_q, rec_nu, tension = run.advance(l0, l0_dot)
        records.add_steps((step0 + 1 + np.arange(len(tension))) * dt, tension)
        records.add_rows({c: v[1:] for c, v in cols.items()}, rec_x, rec_q, rec_nu,
                         tension[n_sub - 1::n_sub], l0[n_sub - 1::n_sub])


def simulate_stream(robot, source, cases: Sequence[Case],
                    tolerance: float = DEFAULT_TOLERANCE, dt: Optional[float] = None,
                    slack_tension: float = 0.0, window_rows: Optional[int] = None) -> list:
    """Simulate a CSV for several parameter sets, window by window.

    Two passes over ``source``: the first reads every row to check the
    columns against the robot and find what the step needs (the row
    interval, the first row, the shortest commanded length); the second
    integrates ``window_rows`` rows at a time, carrying the integrator's
    state (positions, attitudes, velocities, accelerations), the winch
    lag filters and the slack runs from one window to the next, so the
    memory does not grow with the rows (but for the series of a run up to
    :data:`planner.simrecord.SERIES_ROWS` rows, kept row by row) and any
    window gives the same run.  :func:`simulate_cases` is this with the
    columns in memory.

    Parameters
    ----------
    robot : Robot
    source : callable
        Each call returns an iterator of dicts of CSV columns (R,), the rows
        in order (:func:`array_source`, :func:`csv_source`).
    cases : sequence of Case
    tolerance, dt, slack_tension
        As in :func:`simulate_cases`.
    window_rows : int, optional
        Rows integrated at a time, a multiple of :data:`_RENORM_ROWS`;
        default :data:`WINDOW_STEPS` steps over every case.

    Returns
    -------
    list of SimResult
        One per case, in order.  A run longer than
        :data:`~planner.simrecord.SERIES_ROWS` rows keeps min/max envelopes
        of its series (``bin_rows`` > 1); its ``figures`` are exact.

    Raises
    ------
    ValueError
        As :func:`simulate_cases`; from a file source, its reader's errors.
    """
    if window_rows is not None and (window_rows <= 0 or window_rows % _RENORM_ROWS):
        raise ValueError(f"window_rows must be a positive multiple of {_RENORM_ROWS}, "
                         f"got {window_rows!r}")
    overview = _Overview(robot)
    for cols in source():
        overview.feed(cols)
    h = overview.finish()
    model = _Model(robot, cases)
    x0, q0, nu0, offset, residuals, omega_max, omega_ax = \
        _start_states(robot, model, overview.first)
    dt, n_sub, omega_bound = _step_size(overview, h, omega_max, dt)
    if np.any(overview.cmd_min[_PAIR_OF] + offset <= 0):
        raise ValueError("an unstretched cable length reaches zero: check length_error")
    common = {"dt": dt, "substeps": n_sub, "steps": (overview.rows - 1) * n_sub,
              "row_interval": h, "omega_bound": omega_bound,
              "step_factor": omega_bound * dt,
              "integrator": "velocity Verlet, exponential-map attitude"}
    settings = [dict(common, omega_axial=float(omega_ax[k]), omega_max=float(omega_max[k]),
                     beta=float(model.beta[k, 0]), start_residual=residuals[k],
                     slack_tension=slack_tension) for k in range(model.shape)]
    records = _Records(model, overview.rows, tolerance, slack_tension)
    _run_windows(robot, model, source, (x0, q0, nu0, offset, dt, n_sub),
                 window_rows or _window_rows(n_sub, model.shape), records)
    return records.results(robot, settings, tolerance)


def simulate_cases(robot, rows, cases: Sequence[Case], tolerance: float = DEFAULT_TOLERANCE,
                   dt: Optional[float] = None, slack_tension: float = 0.0,
                   window_rows: Optional[int] = None) -> list:
    """Simulate one CSV for several parameter sets at once (vectorised).

    Every case gets the same time step (the smallest any case needs), so a
    batch of B cases costs little more than one.  The run streams
    (:func:`simulate_stream`) over the columns in memory.

    Parameters
    ----------
    robot : Robot
        The robot the CSV was planned for (its geometry and mass).
    rows : dict of str -> ndarray, shape (N,)
        CSV columns (:func:`planner.read_csv`); rows at t_k = k / rate, the
        first at rest.
    cases : sequence of Case
        From :meth:`Case.of`.
    tolerance : float
        Largest |p_sim - p_plan| still called on the plan, m.
    dt : float, optional
        Integration step, s; default from the cable modes (module
        docstring).  Rounded down to divide the row interval.
    slack_tension : float
        A cable counts as slack while its tension is <= this, N (default 0:
        no tension at all).
    window_rows : int, optional
        Rows integrated at a time (:func:`simulate_stream`).

    Returns
    -------
    list of SimResult
        One per case, in order.

    Raises
    ------
    ValueError
        For a CSV that does not fit the robot or does not start at rest,
        or a step at which the integrator would be unstable.
    """
    return simulate_stream(robot, array_source(rows), cases, tolerance, dt, slack_tension,
                           window_rows)


def _verdict(figures, slack, tension_limit=np.inf):
    """(ok, message) of one case from its :class:`~planner.simrecord.Figures`
    and slack events; a peak tension above the robot's limit is reported in
    the message (it does not change ``ok``)."""
    parts = []
    v, tolerance = figures.values, figures.tolerance
    high, low = figures.step_high, figures.step_low
    peak = (f"; peak tension {high[0]:.4g} N on cable {high[1]} at t = {high[2]:.4f} s "
            f"exceeds the limit {tension_limit:g} N" if high[0] > tension_limit else "")
    if slack:
        first = slack[0]
        cables = sorted({e.cable for e in slack})
        total = sum(e.duration for e in slack)
        parts.append(f"{first.describe()} ({len(slack)} slack event(s) on cable(s) "
                     f"{', '.join(map(str, cables))}, {_duration(total)} in all)")
    if figures.first_out is not None:
        t_out, e_out = figures.first_out
        parts.append(f"the platform left the plan at t = {t_out:.4f} s: |p_sim - p_plan| "
                     f"= {1e3 * e_out:.4g} mm > {1e3 * tolerance:g} mm "
                     f"(largest {1e3 * v['max_error']:.3g} mm at t = "
                     f"{v['max_error_time']:.4f} s)")
    if parts:
        return False, "; ".join(parts) + peak
    return True, (f"tracked the plan: largest |p_sim - p_plan| {1e3 * v['max_error']:.3g} mm "
                  f"at t = {v['max_error_time']:.4f} s (tolerance {1e3 * tolerance:g} mm); "
                  f"every cable taut, smallest tension {low[0]:.3g} N on cable {low[1]} at "
                  f"t = {low[2]:.4f} s" + peak)


def simulate(robot, rows, com_offset=None, stiffness=None, length_error=None,
             damping: Optional[float] = None, lag: Optional[float] = None,
             tolerance: float = DEFAULT_TOLERANCE, inertia=None, dt: Optional[float] = None,
             initial_velocity=(0.0, 0.0, 0.0), initial_angular_velocity=(0.0, 0.0, 0.0),
             slack_tension: float = 0.0, mass: Optional[float] = None) -> SimResult:
    """Play CSV rows on the elastic-cable model of the module docstring.

    Parameters
    ----------
    robot : Robot
        The robot the CSV was planned for.
    rows : dict of str -> ndarray, shape (N,), or callable
        The CSV's columns (:func:`planner.read_csv`): rows at t_k = k / rate
        from t = 0; t, x..az, rho_*, theta_*, omega_*, tau_* used.  Or a
        source of :func:`simulate_stream` (:func:`csv_source`: the file
        read in chunks, in flat memory).
    com_offset : array_like, shape (3,), optional
        Real centre of mass minus P, body frame (= world at the planned
        orientation), m.  Default ``robot.com_offset``.
    stiffness : float or array_like, shape (6,), optional
        Axial stiffness EA of each simulated cable, N; a cable of
        unstretched length l0 has stiffness EA / l0.  Default
        ``robot.elasticity.stiffness``.  The cables are assembled (and the
        CSV compensated) for the robot's stiffness: another value here is a
        model error.
    length_error : array_like, shape (6,), optional
        Added to each cable's unstretched length, m (positive: longer, i.e.
        slacker); e.g. ``(+e/2, -e/2, 0, 0, 0, 0)`` for a mismatch e inside
        pair 12.  Default zeros.
    damping : float, optional
        Damping ratio zeta of the axial mode (stiffness-proportional cable
        damping, beta = 2 zeta / omega_ax); 0 for none.  Default
        ``robot.elasticity.damping``.
    lag : float, optional
        Time constant of a first-order winch tracking lag, s; None (or 0)
        for winches that follow the CSV exactly.
    tolerance : float
        Largest |p_sim - p_plan| still on the plan, m.  Default
        :data:`DEFAULT_TOLERANCE`.
    inertia : array_like, shape (3, 3), optional
        About the real centre of mass, body axes, kg m^2; default
        ``robot.inertia``.
    dt : float, optional
        Integration step, s; default from the cable modes (module
        docstring).
    initial_velocity, initial_angular_velocity : array_like, shape (3,)
        Added to the rest start state: velocity of G (m/s, world) and body
        angular velocity (rad/s) -- to excite free vibrations.
    slack_tension : float
        A cable is slack while its tension is <= this, N.
    mass : float, optional
        The real platform mass, kg (the plan was made for ``robot.mass``);
        the default inertia scales with it.

    Returns
    -------
    SimResult
    """
    case = Case.of(robot, com_offset, stiffness, length_error, damping, lag, inertia,
                   initial_velocity, initial_angular_velocity, mass)
    source = rows if callable(rows) else array_source(rows)
    return simulate_stream(robot, source, [case], tolerance, dt, slack_tension)[0]


def simulate_csv(problem_path, csv_path, com_offset=None, stiffness=None,
                 length_error=None, damping: Optional[float] = None,
                 lag: Optional[float] = None, tolerance: float = DEFAULT_TOLERANCE,
                 **options) -> SimResult:
    """Simulate a controller CSV on the robot of a problem file.

    The file is read twice, in chunks (:func:`csv_source`), and simulated
    window by window (:func:`simulate_stream`): the memory stays flat in its
    rows (measured: ``benchmarks/simulate_stream.py``); its work is bounded
    by :data:`~planner.schema.MAX_SIMULATION_STEPS`
    (:func:`refuse_long_csv`).

    Parameters
    ----------
    problem_path : str or os.PathLike
        The problem file (its ``robot:`` is used).
    csv_path : str or os.PathLike
        A CSV written by ``planner plan`` / :func:`planner.export_csv`.
    com_offset, stiffness, length_error, damping, lag, tolerance
        As in :func:`simulate`; for a problem whose ``uncertainty`` has a
        winch lag, ``lag`` defaults to half of it (the lag its CSVs are
        commanded for, :func:`planner.elastic.winch_lead`; 0 for none).
    **options
        ``inertia``, ``dt``, ``initial_velocity``, ``initial_angular_velocity``,
        ``slack_tension`` of :func:`simulate`.

    Returns
    -------
    SimResult
        ``.ok``: every cable stayed taut and the platform stayed within
        ``tolerance`` of the plan; ``.message`` says when and which cable
        went slack, or when the platform left the plan.

    Raises
    ------
    planner.InputError
        For a bad problem file.
    ValueError
        For an unreadable CSV, one planned for another robot, or one that
        does not start at rest; or a bad parameter.
    """
    from .problem import load_problem
    robot = load_problem(problem_path).robot
    if lag is None and winch_lead(robot):
        lag = winch_lead(robot)           # the lag the command was fed forward for
    refuse_long_csv(robot, csv_path)
    try:
        with np.errstate(all="ignore"):     # values far off are judged, not warned about
            return simulate(robot, csv_source(csv_path), com_offset=com_offset,
                            stiffness=stiffness,
                            length_error=length_error, damping=damping, lag=lag,
                            tolerance=tolerance, **options)
    except ValueError as exc:
        if isinstance(exc, InputError) or str(exc).startswith(f"{csv_path}:"):
            raise
        raise ValueError(f"{csv_path}: {exc}") from None


def _too_long(rows, substeps) -> str:
    """The refusal of a CSV whose simulation exceeds the step limit."""
    return (f"{rows} rows x {substeps} integration steps per row: the elastic simulation "
            f"would take {(rows - 1) * substeps:.3g} steps, more than the limit "
            f"{schema.MAX_SIMULATION_STEPS:.0e} (planner.schema.MAX_SIMULATION_STEPS); "
            "shorten the motion or lower output.rate (planner check --no-simulate checks "
            "it without simulating)")


def refuse_long_csv(robot, path, max_rows: Optional[int] = None) -> None:
    """Refuse, before reading it, a CSV too long to simulate.

    The simulation streams (:func:`simulate_csv`), so only its work is
    bounded; ``max_rows`` bounds the rows too, for a caller that holds the
    CSV whole (``planner certify``: its runs share the columns in memory).

    The rows are the file's lines less the header; the steps per row those
    that keep :func:`planner.problem.highest_mode_bound` x step <= 0.5 at the
    step between the first two rows.  A file whose first rows cannot be read
    is left to the reader, which says why.

    Raises
    ------
    ValueError
        ``path: ...`` when rows x steps per row exceeds
        :data:`~planner.schema.MAX_SIMULATION_STEPS` (which also bounds the
        rows: at least one step a row), or the rows ``max_rows``.
    """
    from .problem import highest_mode_bound
    try:
        with open(path, "rb") as fh:
            head = [fh.readline() for _ in range(3)]
            lines = sum(line.endswith(b"\n") for line in head)
            tail = head[-1]
            for block in iter(lambda: fh.read(1 << 20), b""):
                lines += block.count(b"\n")
                tail = block
        names = [n.strip() for n in head[0].decode("utf-8-sig").split(",")]
        k = names.index("t")
        step = float(head[2].split(b",")[k]) - float(head[1].split(b",")[k])
    except (OSError, UnicodeDecodeError, ValueError, IndexError):
        return
    rows = lines + (0 if tail.endswith(b"\n") else 1) - 1     # less the header
    if not (step > 0 and math.isfinite(step)) or rows < 2:
        return
    ratio = highest_mode_bound(robot) * step / schema.SIMULATION_STEP_FACTOR
    substeps = max(1, math.ceil(ratio - 1e-9)) if math.isfinite(ratio) else math.inf
    if (rows - 1) * substeps > schema.MAX_SIMULATION_STEPS:
        raise ValueError(f"{path}: {_too_long(rows, substeps)}")
    if max_rows is not None and rows > max_rows:
        raise ValueError(f"{path}: {rows} rows, more than certify holds in memory for its "
                         f"runs ({max_rows} rows, planner.schema.MAX_SIMULATION_ROWS); "
                         "planner simulate and planner check stream it")


# ---------------------------------------------------------------- sensitivity
@dataclass
class Sensitivity:
    """Tilt against a CoM offset and a length mismatch inside a pair.

    Attributes
    ----------
    rows : list of dict
        One per simulated case, in order: ``kind`` (``"com_x"``, ``"com_y"``,
        ``"com_z"`` for an offset along that body axis, ``"mismatch_12"``
        etc. for a mismatch e inside a pair: lengths +e/2 and -e/2),
        ``value`` (m), ``start_tilt``, ``max_tilt``, ``max_rotation``,
        ``max_yaw`` (rad), ``max_error`` (m), ``min_tension`` (N),
        ``slack_events`` (count), ``ok``.
    settings : dict
        The common parameters and the integration settings.
    wall_time : float
        s, for the whole batch.
    """

    rows: list
    settings: dict
    wall_time: float

    def select(self, kind: str) -> list:
        """The rows of one kind (value 0 included in every kind)."""
        zero = [r for r in self.rows if r["value"] == 0.0][:1]
        return zero + [r for r in self.rows if r["kind"] == kind and r["value"] != 0.0]

    def markdown(self) -> str:
        """The table as GitHub markdown (mm, degrees, N)."""
        lines = ["| case | value (mm) | tilt at rest (deg) | max tilt (deg) | max rotation (deg) "
                 "| max \\|yaw\\| (deg) | max \\|dp\\| (mm) | min tension (N) | slack events |",
                 "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r in self.rows:
            lines.append(
                f"| {_KIND_TEXT.get(r['kind'], r['kind'])} | {1e3 * r['value']:g} | "
                f"{np.degrees(r['start_tilt']):.3g} | {np.degrees(r['max_tilt']):.3g} | "
                f"{np.degrees(r['max_rotation']):.3g} | {np.degrees(r['max_yaw']):.3g} | "
                f"{1e3 * r['max_error']:.3g} | {r['min_tension']:.3g} | {r['slack_events']} |")
        return "\n".join(lines)


_KIND_TEXT = {"none": "nominal", "com_x": "CoM offset along x", "com_y": "CoM offset along y",
              "com_z": "CoM offset along z",
              **{f"mismatch_{k}": f"length mismatch in pair {k}" for k in PAIR_NAMES}}


def tilt_sensitivity(robot, rows, com_offsets=(0.005, 0.01, 0.015, 0.02),
                     mismatches=(0.001, 0.002, 0.003, 0.004, 0.005), directions=("x", "z"),
                     pair: int = 0, **options) -> Sensitivity:
    """Maximum tilt against a CoM offset and against a length mismatch.

    All cases (the nominal one first) run as one vectorised batch
    (:func:`simulate_cases`).

    Parameters
    ----------
    robot : Robot
    rows : dict of str -> ndarray, shape (N,)
        The CSV's columns (:func:`planner.read_csv`).
    com_offsets : sequence of float
        Offsets of the centre of mass from P, m (> 0), each along every one
        of ``directions``.
    mismatches : sequence of float
        Length mismatches e inside pair ``pair``, m: its first cable gets
        +e/2, its second -e/2 (the pair's mean length is unchanged).
    directions : sequence of {"x", "y", "z"}
        Body axes of the CoM offsets.
    pair : int
        0, 1, 2 for the pairs 12, 34, 56.
    **options
        ``stiffness``, ``damping``, ``lag``, ``inertia`` (shared by every
        case, as in :func:`simulate`); ``tolerance``, ``dt``,
        ``slack_tension`` of :func:`simulate_cases`.

    Returns
    -------
    Sensitivity
    """
    import time
    run_keys = ("tolerance", "dt", "slack_tension")
    run = {k: options.pop(k) for k in run_keys if k in options}
    axes = {"x": 0, "y": 1, "z": 2}
    labels, cases = [("none", 0.0)], [Case.of(robot, **options)]
    for d in directions:
        for off in com_offsets:
            delta = np.zeros(3)
            delta[axes[d]] = off
            labels.append((f"com_{d}", float(off)))
            cases.append(Case.of(robot, com_offset=delta, **options))
    for e in mismatches:
        err = np.zeros(6)
        err[2 * pair], err[2 * pair + 1] = 0.5 * e, -0.5 * e
        labels.append((f"mismatch_{PAIR_NAMES[pair]}", float(e)))
        cases.append(Case.of(robot, length_error=err, **options))
    start = time.perf_counter()
    results = simulate_cases(robot, rows, cases, **run)
    wall = time.perf_counter() - start
    table = []
    for (kind, value), res in zip(labels, results):
        table.append({"kind": kind, "value": value, "start_tilt": res.figures["start_tilt"],
                      "max_tilt": res.max_tilt, "max_rotation": res.max_rotation,
                      "max_yaw": res.figures["max_abs_rpy"][2],
                      "max_error": res.max_error, "min_tension": res.figures["min_tension"],
                      "slack_events": len(res.slack), "ok": res.ok})
    settings = dict(results[0].settings, case=cases[0].describe(), cases=len(cases),
                    duration=float(results[0].t[-1]))
    return Sensitivity(table, settings, wall)


# ---------------------------------------------------------------- plots
#: Colour (colour-blind safe) and line style of each cable's simulated
#: tension in :func:`plot_simulation`: six colours, the even cable of each
#: pair dash-dotted, so that cables of equal tension stay apart.
CABLE_COLOURS = ("#d55e00", "#e69f00", "#009e73", "#56b4e9", "#0072b2", "#cc79a7")
CABLE_STYLES = ("-", "-.", "-", "-.", "-", "-.")


def _angle_unit(largest_deg: float):
    """(scale from degrees, label) so that the largest angle reads well."""
    if largest_deg >= 0.1 or largest_deg == 0:
        return 1.0, "deg"
    if largest_deg >= 1e-4:
        return 1e3, "millidegrees"
    return 1e6, "microdegrees"


def plot_simulation(result: SimResult, path=None, title: Optional[str] = None):
    """A figure like the paper's Figs. 8c and 9: tracking error, attitude
    and cable tensions over time.

    Three panels sharing the time axis: |p_sim - p_plan| (mm) with the
    tolerance; roll, pitch, yaw w.r.t. the planned orientation (unit chosen
    to fit, the paper's Fig. 9 in degrees); the six simulated tensions
    (:data:`CABLE_COLOURS`, :data:`CABLE_STYLES`, a label at the end of
    each curve, one for two cables of equal tension) over the planned
    rigid-cable ones (dotted), slack intervals shaded.  Built on an Agg
    canvas, no pyplot.  A long run's series are per-bin min/max envelopes
    (:class:`SimResult`): the curves then draw the band each bin spans, and
    the title says how many rows a bin holds; the figures in the titles are
    exact either way.

    Parameters
    ----------
    result : SimResult
    path : str, os.PathLike, binary file or None
        Where to write the picture (:func:`planner.plots.finish`); None
        returns the Figure.
    title : str, optional
        Default: the verdict and the model parameters.

    Returns
    -------
    matplotlib.figure.Figure, pathlib.Path or file
        The Figure without ``path``, else the file written.
    """
    colours = CABLE_COLOURS
    fig = new_figure((11.0, 8.6))
    axes = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [1, 1, 1.25]})
    t = result.t

    legend = dict(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8.5,
                  frameon=False)
    ax = axes[0]
    ax.plot(t, 1e3 * result.error, color="#0072b2", lw=1.2, label="|p_sim - p_plan|")
    top = 1e3 * result.max_error
    if top >= 0.25 * 1e3 * result.tolerance:
        ax.axhline(1e3 * result.tolerance, color="#d55e00", ls="--", lw=1,
                   label=f"tolerance\n{1e3 * result.tolerance:g} mm")
        ax.set_ylim(bottom=0)
    else:                                   # keep the curve readable
        ax.set_ylim(0, 1.15 * top if top > 0 else 1.0)
        ax.plot([], [], " ", label=f"tolerance\n{1e3 * result.tolerance:g} mm\n(off scale)")
    ax.set_ylabel("position error (mm)")
    fig_values = result.figures
    ax.set_title(f"position error |p_sim - p_plan|: max {1e3 * result.max_error:.3g} mm at "
                 f"t = {fig_values['max_error_time']:.2f} s, mean "
                 f"{1e3 * fig_values['mean_error']:.3g} mm", fontsize=10, loc="left")
    ax.legend(**legend)

    ax = axes[1]
    deg = np.degrees(result.rpy)
    scale, unit = _angle_unit(float(np.max(np.abs(deg))))
    for c, name, colour in zip(range(3), ("roll", "pitch", "yaw"),
                               ("#009e73", "#0072b2", "#d55e00")):
        ax.plot(t, scale * deg[:, c], lw=1.1, color=colour,
                label=f"{name}\n(max {np.max(np.abs(deg[:, c])):.3g} deg)")
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set_ylabel(f"angle ({unit})")
    ax.set_title(f"roll, pitch, yaw w.r.t. the planned orientation; max tilt from vertical "
                 f"{np.degrees(result.max_tilt):.3g} deg", fontsize=10, loc="left")
    ax.legend(**legend)

    ax = axes[2]
    for i in range(6):        # a colour each; the even cable of a pair dash-dotted
        ax.plot(t, result.tensions_plan[:, i], color=colours[i], lw=0.8, ls=":", alpha=0.7)
        ax.plot(t, result.tensions[:, i], color=colours[i], lw=1.2, ls=CABLE_STYLES[i],
                label=f"cable {i + 1} (pair {PAIR_NAMES[i // 2]})")
    for start, end in _union(result.slack):
        ax.axvspan(start, max(end, start + 0.002), color="#d55e00", alpha=0.15, lw=0)
    if result.slack:
        ax.axvline(result.slack[0].start, color="#d55e00", lw=1.0)
    ax.axhline(0, color="0.3", lw=0.6)
    peak, planned = float(result.tensions.max()), float(result.tensions_plan.max())
    note = ""
    if peak > 3 * max(planned, 1e-9):       # snap loads: keep the planned range readable
        ax.set_ylim(min(0.0, float(result.tensions_plan.min())) - 0.05 * planned, 3 * planned)
        note = f"; peaks up to {peak:.4g} N off scale"
    ax.set_ylabel("tension (N)")
    ax.set_xlabel("t (s)")
    slack = (f"{len(result.slack)} slack event(s), the first: {result.slack[0].describe()}"
             if result.slack else "no cable went slack")
    ax.set_title(f"cable tensions: min {fig_values['min_tension']:.3g} N; {slack}{note}"
                 + ("\n(dotted: planned on rigid cables; shaded: a cable slack)"
                    if result.slack else "\n(dotted: planned on rigid cables)"),
                 fontsize=10, loc="left")
    for a in axes:
        a.grid(True, color="0.9", lw=0.6)
        a.set_xlim(t[0], t[-1])
    head = title or (("OK: " if result.ok else "NOT OK: ") + result.case.describe())
    if result.bin_rows > 1:
        head += (f"\n(curves: min/max envelopes of {result.bin_rows} rows a point, "
                 f"{len(t) // 2} bins)")
    fig.suptitle(head, fontsize=11, x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.97 if result.bin_rows == 1 else 0.945))
    direct_labels(axes[2], _tension_labels(result.tensions), fontsize=8.5)
    return finish(fig, path)


def _tension_labels(tensions) -> list:
    """Direct labels of the six tension curves (N, 6) at their last values:
    one label for the two cables of a pair that carry the same tension."""
    items = []
    for k, name in enumerate(PAIR_NAMES):
        i, j = 2 * k, 2 * k + 1
        a, b = tensions[:, i], tensions[:, j]
        if np.allclose(a, b, rtol=1e-6, atol=1e-6 * max(1.0, float(np.abs(a).max()))):
            items.append((a[-1], f"cables {i + 1} = {j + 1}", CABLE_COLOURS[i]))
        else:
            items += [(a[-1], f"cable {i + 1}", CABLE_COLOURS[i]),
                      (b[-1], f"cable {j + 1}", CABLE_COLOURS[j])]
    return items


def _union(events):
    """Merged (start, end) intervals of slack events, s."""
    spans = sorted((e.start, e.end) for e in events)
    out = []
    for a, b in spans:
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return out


def plot_sensitivity(sensitivity: Sensitivity, path=None, title: Optional[str] = None):
    """A figure of :func:`tilt_sensitivity`: maximum tilt (and tilt at
    rest) against the CoM offset, and against the length mismatch.

    Parameters
    ----------
    sensitivity : Sensitivity
    path : str, os.PathLike, binary file or None
        Where to write the picture (:func:`planner.plots.finish`); None
        returns the Figure.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure, pathlib.Path or file
        The Figure without ``path``, else the file written.
    """
    fig = new_figure((10.0, 4.2))
    left, right = fig.subplots(1, 2)
    com_kinds = sorted({r["kind"] for r in sensitivity.rows if r["kind"].startswith("com_")})
    mis_kinds = sorted({r["kind"] for r in sensitivity.rows if r["kind"].startswith("mismatch")})
    styles = {"com_x": "#0072b2", "com_y": "#009e73", "com_z": "#d55e00"}
    largest = max([np.degrees(r["max_tilt"]) for r in sensitivity.rows
                   if r["kind"] in com_kinds or r["kind"] == "none"] + [0.0])
    scale, unit = _angle_unit(largest)
    for kind in com_kinds:
        rows = sensitivity.select(kind)
        x = [1e3 * r["value"] for r in rows]
        left.plot(x, [scale * np.degrees(r["max_tilt"]) for r in rows], "o-",
                  color=styles.get(kind, "k"), label=f"{_KIND_TEXT[kind]}: max tilt")
        left.plot(x, [scale * np.degrees(r["start_tilt"]) for r in rows], "s--",
                  color=styles.get(kind, "k"), alpha=0.6, ms=4,
                  label=f"{_KIND_TEXT[kind]}: at rest")
    left.set_xlabel("CoM offset from P (mm)")
    left.set_ylabel(f"tilt ({unit})")
    left.set_title("tilt against a CoM offset", fontsize=10)
    left.legend(fontsize=8, frameon=False)
    largest = max([np.degrees(r["max_rotation"]) for r in sensitivity.rows
                   if r["kind"] in mis_kinds] + [0.0])
    scale, unit = _angle_unit(largest)
    for kind in mis_kinds:
        rows = sensitivity.select(kind)
        x = [1e3 * r["value"] for r in rows]
        right.plot(x, [scale * np.degrees(r["max_tilt"]) for r in rows], "o-", color="#0072b2",
                   label="max tilt")
        right.plot(x, [scale * np.degrees(r["start_tilt"]) for r in rows], "s--",
                   color="#0072b2", alpha=0.6, ms=4, label="tilt at rest")
        right.plot(x, [scale * np.degrees(r["max_rotation"]) for r in rows], "^-",
                   color="#d55e00", label="max rotation (any axis)")
        right.set_title(f"rotation against a {_KIND_TEXT[kind]} (+e/2, -e/2)", fontsize=10)
    right.set_xlabel("length mismatch e (mm)")
    right.set_ylabel(f"angle ({unit})")
    right.legend(fontsize=8, frameon=False)
    for a in (left, right):
        a.grid(True, color="0.9", lw=0.6)
        a.set_xlim(left=0)
        a.set_ylim(bottom=0)
    s = sensitivity.settings
    fig.suptitle(title or (f"{s['case']}; {s['duration']:.3g} s simulated, "
                           f"dt = {1e3 * s['dt']:.3g} ms"), fontsize=10, x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return finish(fig, path)
