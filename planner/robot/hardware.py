"""The robot's parts beyond its geometry: operating limits, winches, cable
elasticity and the platform's inertia.

:class:`planner.robot.robot.Robot` holds one of each; they are plain values,
checked when made (an :class:`~planner.errors.InputError` names the key).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InputError, real_array, real_number
from ..files.bounds import MAX_JOINT_NAME


#: Default axial stiffness EA of every cable, N: a 2 mm braided Dyneema
#: (UHMWPE, SK78-type) line, ~3.5 kN breaking load at ~3.5 % elongation,
#: i.e. an effective modulus of ~32 GPa on its 3.14 mm^2 nominal section.
#: An assumption, not a measurement: give ``robot.elasticity.stiffness`` for
#: your cable.
DEFAULT_STIFFNESS = 1.0e5
#: Default damping ratio of the cable (axial, bounce) mode: a few per cent,
#: typical of synthetic fibre ropes.  An assumption, not a measurement.
DEFAULT_DAMPING = 0.05
#: Relative asymmetry |I - I^T| / max|I| up to which a 3x3 inertia counts as
#: symmetric (numbers typed to 6 significant digits pass).
INERTIA_SYMMETRY_TOL = 1e-6
#: How a drive may interpolate between the rows of the CSV: ``cubic``, the
#: cubic Hermite through (theta, omega) of each row pair; ``linear``, straight
#: lines between the theta of successive rows.
PLAYBACKS = ("cubic", "linear")
#: The CSV's row rate when a problem file gives no ``output.rate``, Hz, by
#: playback: a linear drive steps the drum speed at every row, a tension
#: error that falls with the row interval
#: (:func:`planner.robot.elastic.linear_playback_ripple`), so it gets rows
#: four times as dense.
ROW_RATES = {"cubic": 1000.0, "linear": 4000.0}
#: Default joint names of the three winches (pairs 12, 34, 56) in a ROS
#: ``trajectory_msgs/msg/JointTrajectory`` (:mod:`planner.export.ros2`).
JOINT_NAMES = ("winch_12", "winch_34", "winch_56")


def joint_names_error(names) -> Optional[str]:
    """What is wrong with ``names`` as ``robot.winch.joint_names``, or None:
    three different strings of 1 to :data:`planner.files.bounds.MAX_JOINT_NAME`
    printable characters without whitespace (the schema's rule, for a
    :class:`Winch` made in code)."""
    if isinstance(names, (str, bytes)) or not isinstance(names, (list, tuple)):
        return f"must be a list of three names, not {type(names).__name__}"
    if len(names) != 3:
        return f"must be a list of three names (pairs 12, 34, 56), got {len(names)}"
    for name in names:
        if not isinstance(name, str) or not 1 <= len(name) <= MAX_JOINT_NAME:
            return f"each name must be a string of 1 to {MAX_JOINT_NAME} characters"
        if any(c.isspace() or not c.isprintable() for c in name):
            return "a joint name must be printable without spaces"
    if len(set(names)) != 3:
        return "must be three different names"
    return None


@dataclass(frozen=True)
class Limits:
    """Operating limits checked by the verifier.

    Attributes
    ----------
    tension : (float, float)
        Minimum and maximum cable tension, N.  A minimum above zero is the
        safety margin that keeps every cable taut.
    cable_length : (float, float) or None
        Minimum and maximum cable length, m; None for no limit.
    singularity_margin : float
        Minimum distance of P below plane Pi, m (actuation singularity).
    constraint_margin : float
        Minimum of the constraint-singularity index kappa (dimensionless, in
        [0, 1]; see :func:`planner.robot.kinetostatics.constraint_index`).
    cable_clearance : float
        Minimum distance between cables of different parallelograms, m.

    Raises
    ------
    TypeError
        For a limit that is not of real numbers (complex, object, text...:
        :func:`planner.errors.real_array`).
    """

    tension: tuple[float, float] = (0.0, np.inf)
    cable_length: Optional[tuple[float, float]] = None
    singularity_margin: float = 0.05
    constraint_margin: float = 0.02
    cable_clearance: float = 0.005

    def __post_init__(self):
        real_array(self.tension, "tension", "Limits")
        if self.cable_length is not None:
            real_array(self.cable_length, "cable_length", "Limits")
        for name in ("singularity_margin", "constraint_margin", "cable_clearance"):
            real_number(getattr(self, name), name, "Limits")


@dataclass(frozen=True)
class Winch:
    """One winch type, the same for the three winches.

    Attributes
    ----------
    drum_radius : float
        Drum radius r, m.
    pitch : float
        Groove pitch, m per drum turn (0: plain drum).
    gear_ratio : float
        Motor turns per drum turn.
    max_speed, max_acceleration, max_jerk : float or None
        Limits at the motor, rad/s, rad/s^2, rad/s^3; None for no limit.
    playback : str
        How the drive interpolates between the CSV's rows, one of
        :data:`PLAYBACKS` (default ``cubic``).
    joint_names : tuple of str
        The three winches' joint names (pairs 12, 34, 56) in a ROS joint
        trajectory (:mod:`planner.export.ros2`), default :data:`JOINT_NAMES`;
        a list is stored as a tuple.

    Raises
    ------
    TypeError
        For a number that is not real (complex, text...:
        :func:`planner.errors.real_number`).
    InputError
        For another ``playback``, or ``joint_names`` that are not three
        different non-empty printable names without spaces (key
        ``robot.winch.joint_names``, :func:`joint_names_error`).
    """

    drum_radius: float
    pitch: float = 0.0
    gear_ratio: float = 1.0
    max_speed: Optional[float] = None
    max_acceleration: Optional[float] = None
    max_jerk: Optional[float] = None
    playback: str = "cubic"
    joint_names: tuple = JOINT_NAMES

    def __post_init__(self):
        for name in ("drum_radius", "pitch", "gear_ratio"):
            real_number(getattr(self, name), name, "Winch")
        for name in ("max_speed", "max_acceleration", "max_jerk"):
            if getattr(self, name) is not None:                 # None: no limit
                real_number(getattr(self, name), name, "Winch")
        if self.playback not in PLAYBACKS:
            raise InputError(("robot", "winch", "playback"),
                             f"must be one of {', '.join(PLAYBACKS)}", self.playback)
        problem = joint_names_error(self.joint_names)
        if problem is not None:
            raise InputError(("robot", "winch", "joint_names"), problem, self.joint_names)
        object.__setattr__(self, "joint_names", tuple(self.joint_names))

    @property
    def effective_radius(self) -> float:
        """Cable length per drum radian, r_eff = sqrt(r^2 + (pitch / 2 pi)^2), m."""
        return float(np.hypot(self.drum_radius, self.pitch / (2 * np.pi)))


@dataclass(frozen=True, eq=False)
class Elasticity:
    """Elastic cables: what the elastic simulation and the stretch-compensated
    export use (the planner itself keeps the paper's rigid cables).

    Cable i of unstretched length l0_i is a spring of stiffness EA_i / l0_i
    that only pulls.

    Parameters
    ----------
    stiffness : float or array_like, shape (6,)
        Axial stiffness EA of each cable (cables 1..6), N; one number for all
        six.  Finite and > 0.  Default :data:`DEFAULT_STIFFNESS` for every
        cable.
    damping : float
        Damping ratio zeta (dimensionless, >= 0) of the platform's axial
        (vertical bounce) mode on its cables; 0 for none.  Default
        :data:`DEFAULT_DAMPING`.

    Attributes
    ----------
    stiffness : ndarray, shape (6,)
        EA per cable, N (read-only).
    damping : float
        Damping ratio of the bounce mode.

    Raises
    ------
    InputError
        For a stiffness that is not finite and > 0 (key
        ``robot.elasticity.stiffness``, with the cable's index when six are
        given), a damping that is not finite and >= 0, or a wrong length.
    """

    # Given as one number or six (ArrayLike); a read-only ndarray (6,) after
    # __post_init__.
    stiffness: Any = DEFAULT_STIFFNESS
    damping: float = DEFAULT_DAMPING

    def __post_init__(self):
        key = ("robot", "elasticity", "stiffness")
        raw = self.stiffness
        try:
            ea = np.array(raw, dtype=float)
        except (TypeError, ValueError):
            raise InputError(key, "must be a number > 0 (N) or a list of six", raw) from None
        if ea.ndim == 0:
            ea = np.full(6, float(ea))
            index = lambda i: key                       # noqa: E731 (one value for all)
        elif ea.shape == (6,):
            index = lambda i: key + (int(i),)           # noqa: E731
        else:
            raise InputError(key, f"must be one number or six (one per cable), got shape "
                             f"{ea.shape}", np.asarray(raw).tolist())
        bad = np.flatnonzero(~(np.isfinite(ea) & (ea > 0)))
        if bad.size:
            i = int(bad[0])
            raise InputError(index(i), "must be a finite number > 0 (EA, N)",
                             float(ea[i]))
        ea.flags.writeable = False
        zeta = self.damping
        if isinstance(zeta, bool) or not isinstance(zeta, (int, float, np.floating, np.integer)) \
                or not (np.isfinite(zeta) and zeta >= 0):
            raise InputError(("robot", "elasticity", "damping"),
                             "must be a finite number >= 0 (a damping ratio)", zeta)
        object.__setattr__(self, "stiffness", ea)
        object.__setattr__(self, "damping", float(zeta))

    def __eq__(self, other):
        if not isinstance(other, Elasticity):
            return NotImplemented
        return bool(np.array_equal(self.stiffness, other.stiffness)
                    and self.damping == other.damping)

    def __hash__(self):
        return hash((tuple(self.stiffness.tolist()), self.damping))

    def __repr__(self) -> str:
        ea = self.stiffness
        text = f"{ea[0]:g}" if np.all(ea == ea[0]) else str(ea.tolist())
        return f"Elasticity(stiffness={text}, damping={self.damping:g})"

    def to_dict(self) -> dict:
        """``{"stiffness": [6 floats], "damping": zeta}``, as in a problem file."""
        return {"stiffness": self.stiffness.tolist(), "damping": self.damping}


def plate_inertia(platform: ArrayLike, mass: float) -> np.ndarray:
    """Default inertia tensor: a uniform thin regular hexagonal plate.

    The plate lies in the body xy plane (normal along z, the nominal
    vertical), has the given mass and the platform's size: its circumradius R
    is the largest horizontal distance of a platform point b_i from P.  For a
    thin uniform regular hexagon of circumradius R, I_xx = I_yy = 5 m R^2 / 24
    and I_zz = 5 m R^2 / 12 (a disc of radius R would give m R^2 / 4 and
    m R^2 / 2).

    Parameters
    ----------
    platform : array_like, shape (n, 3)
        Platform points b_i relative to P, m (body frame).
    mass : float
        Platform mass m, kg.

    Returns
    -------
    ndarray, shape (3, 3)
        kg m^2, about the centre of mass, body axes.
    """
    b = np.asarray(platform, dtype=float).reshape(-1, 3)
    m = float(mass)
    radius = float(np.max(np.linalg.norm(b[:, :2], axis=1)))
    return np.diag([5 * m * radius ** 2 / 24, 5 * m * radius ** 2 / 24,
                    5 * m * radius ** 2 / 12])


def inertia_tensor(inertia: ArrayLike, key: tuple = ("robot", "inertia")) -> np.ndarray:
    """An inertia given as 3 principal values or a 3x3 matrix, as a checked
    symmetric positive definite (3, 3) array; InputError under ``key``, or
    TypeError (naming :class:`planner.Robot`) when not of real numbers."""
    try:
        value = np.array(real_array(inertia, key[-1], "Robot"))
    except ValueError:                                  # a ragged list
        raise InputError(key, "must be three principal values or a 3x3 matrix, kg m^2",
                         inertia) from None
    shown = value.tolist()
    if value.shape == (3,):
        bad = np.flatnonzero(~(np.isfinite(value) & (value > 0)))
        if bad.size:
            i = int(bad[0])
            raise InputError(tuple(key) + (i,), "a principal moment of inertia must be a "
                             "finite number > 0 (kg m^2)", float(value[i]))
        return np.diag(value)
    if value.shape != (3, 3):
        raise InputError(key, "must be three principal values or a 3x3 matrix, kg m^2",
                         shown)
    if not np.all(np.isfinite(value)):
        raise InputError(key, "must hold finite numbers", shown)
    scale = np.abs(value).max()
    asym = np.abs(value - value.T).max()
    if asym > INERTIA_SYMMETRY_TOL * scale:
        i, j = map(int, np.unravel_index(np.argmax(np.abs(value - value.T)), (3, 3)))
        raise InputError(key, f"the inertia matrix must be symmetric: I[{i}][{j}] = "
                         f"{value[i, j]:g} but I[{j}][{i}] = {value[j, i]:g}", shown)
    value = np.where(value == value.T, value, 0.5 * value + 0.5 * value.T)
    try:
        np.linalg.cholesky(value)
        positive = True
    except np.linalg.LinAlgError:
        positive = False
    if not positive:
        eig = np.linalg.eigvalsh(value)
        raise InputError(key, "the inertia matrix must be positive definite: its principal "
                         "moments are " + ", ".join(f"{x:.4g}" for x in eig) + " kg m^2",
                         shown)
    return value
