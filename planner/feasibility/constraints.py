"""The constraint catalogue: one record per constraint that the verifier checks.

A record is the one definition of its constraint: its name, unit, limit,
the bounds its quantity must keep under a back-off, the margin formula that
follows from them, its scales and its description.  Every other module
derives what it needs from it: the verifier's margins
(:mod:`planner.feasibility.verify`, :meth:`Constraint.margin`), the
transcription's rows and their bounds under the back-offs
(:mod:`planner.optimize.transcription.rows`, :meth:`Constraint.bounds`), the
TOPP-RA rows (:mod:`planner.motions.path.rows`), the planners' refinement and
ranking of violations, and the plots.  Adding a constraint starts with a
record here (docs/architecture.md, "Where to add").

=========================  ======  ==========================================  =========
name                       unit    margin                                      back-off
=========================  ======  ==========================================  =========
``tension``                N       min(tau_i - tau_min, tau_max - tau_i)        N
``tension_ratio``          -       min(sigma_k, 1 - sigma_k)  (Eq. 16)          -
``cable_length``           m       min(rho - rho_min, rho_max - rho)            m
``singularity_plane``      m       h - singularity_margin, h = depth below Pi   m
``constraint_singularity`` -       kappa - constraint_margin (Sec. 5)           -
``interference``           m       segment distance - cable_clearance (Sec. 6)  m
``winch_speed``            rad/s   max_speed - |motor speed|                    fraction
``winch_acceleration``     rad/s^2 max_acceleration - |motor acceleration|      fraction
``winch_jerk``             rad/s^3 max_jerk - |motor jerk|                      fraction
=========================  ======  ==========================================  =========

Every margin is min(value - lo, hi - value) over the bounds (lo, hi) of
:meth:`Constraint.bounds` at zero back-off, a side without a bound left out.
A back-off moves both bounds inwards: by that much in the margin's unit, or
for the winch rows by that fraction of the limit.  The limits are
``robot.limits.tension`` (min, max), (0, 1) for sigma,
``robot.limits.cable_length`` (or None), ``singularity_margin``,
``constraint_margin``, ``cable_clearance`` and the winch's ``max_speed``,
``max_acceleration`` and ``max_jerk`` at the motor.  A constraint whose
limit is None (no cable-length range, no winch or a winch without that
limit) is not checked.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Optional

import numpy as np

from ..robot.robot import PAIRS, PAIR_NAMES

if TYPE_CHECKING:
    from ..robot.robot import Robot

# The 12 pairs of cables from different parallelograms (0-based cable
# indices), grouped by the two parallelograms: (12, 34), (12, 56), (34, 56).
PAIR_COMBOS = ((0, 1), (0, 2), (1, 2))
CABLE_PAIRS = tuple((i, k) for k1, k2 in PAIR_COMBOS for i in (2 * k1, 2 * k1 + 1)
                    for k in (2 * k2, 2 * k2 + 1))

#: The verifier's ``where`` labels of each kind of column.
WHERE = {
    "cables": tuple(f"cable {i + 1}" for i in range(6)),
    "pairs": tuple(f"pair {name} (cables {i + 1}, {j + 1})"
                   for name, (i, j) in zip(PAIR_NAMES, PAIRS)),
    "plane": ("plane Pi",),
    "quadric": ("quadric Sigma",),
    "cable pairs": tuple(f"cables {i + 1} and {k + 1}" for i, k in CABLE_PAIRS),
    "winches": tuple(f"winch {name}" for name in PAIR_NAMES),
}


def _winch_limit(field: str) -> Callable:
    def limit(robot):
        return None if robot.winch is None else getattr(robot.winch, field)
    limit.__doc__ = f"``robot.winch.{field}`` (None without a winch)."
    return limit


def _fixed(value: object) -> Callable:
    return lambda robot: value


def _tension_limit(robot) -> tuple:
    return robot.limits.tension


def _length_limit(robot):
    return robot.limits.cable_length


def _plane_limit(robot) -> float:
    return robot.limits.singularity_margin


def _kappa_limit(robot) -> float:
    return robot.limits.constraint_margin


def _clearance_limit(robot) -> float:
    return robot.limits.cable_clearance


def _tension_scale(robot) -> float:
    return max(robot.limits.tension[0], 1.0)


def _tension_near(robot) -> float:
    lo, hi = robot.limits.tension
    return 0.1 + 0.005 * ((hi - lo) if np.isfinite(hi) else 100.0)


def pretty_unit(unit: str) -> str:
    """A unit with superscripts for a figure: ``rad/s^2`` -> ``rad/s²``."""
    return unit.replace("^2", "²").replace("^3", "³")


def _range_plot_scale(symbol: str, unit: str, fallback: Callable) -> Callable:
    def plot_scale(robot, lo, hi):
        if np.isfinite(hi) and hi > lo:
            return (hi - lo) / 2, f"½({symbol}max−{symbol}min) = {(hi - lo) / 2:.3g} {unit}"
        return fallback(robot)
    return plot_scale


def _mg(robot):
    mg = robot.mass * robot.gravity
    return mg, f"m g = {mg:.3g} N"


def _size_l(robot):
    return robot.scale, f"L = {robot.scale:.3g} m"


def _two_sided(limit: Callable) -> Callable:
    """Bounds (lo + b, hi - b) of a limit (lo, hi)."""
    def bounds(robot, backoff: float = 0.0) -> tuple:
        lo, hi = limit(robot)
        return lo + backoff, hi - backoff
    return bounds


def _at_least(limit: Callable) -> Callable:
    """Bounds (limit + b, None) of a one-sided limit."""
    def bounds(robot, backoff: float = 0.0) -> tuple:
        return limit(robot) + backoff, None
    return bounds


def _symmetric(limit: Callable) -> Callable:
    """Bounds (-L (1 - b), L (1 - b)) of a limit L on |value|, b a fraction of L."""
    def bounds(robot, backoff: float = 0.0) -> tuple:
        hi = limit(robot) * (1.0 - backoff)
        return -hi, hi
    return bounds


@dataclass(frozen=True)
class Constraint:
    """One constraint of the verifier.

    Attributes
    ----------
    name : str
        The key in :class:`planner.feasibility.verify.Report`.
    unit : str
        Unit of its margin.
    label : str
        Its name in a sentence, e.g. ``"winch speed"``.
    where : str
        Kind of its columns, a key of :data:`WHERE`: ``cables`` (6),
        ``pairs`` (3), ``plane``, ``quadric`` (1), ``cable pairs`` (12),
        ``winches`` (3).
    limit : callable
        ``limit(robot)``: the robot's limit, None when it is not checked.
    scale : callable
        ``scale(robot)``: the size against which the point-to-point planner
        ranks violations (a winch limit, max(tau_min, 1 N), else a fixed
        size in the unit).
    leg_scale : callable
        ``leg_scale(robot)``: the same for the baseline's search of a leg
        duration (interference at 1 cm, not 1 mm).
    near : callable
        ``near(robot)``: a margin below this counts as binding in a periodic
        solution (half the tension range / 200 + 0.1 N, 2 cm, 0.02, 5 % of
        a winch limit).
    plot_scale : callable
        ``plot_scale(robot)``: (divisor, text) of the margin in the plan
        figure: half a two-sided range, L (the A* triangle's size), 1 -
        kappa_min, a winch limit.
    position_only : bool
        Depends on the position only (no timing can fix a violation).
    bounds : callable
        ``bounds(robot, backoff=0.0) -> (lo, hi)``: the bounds the quantity
        keeps, each a float or None (no bound on that side), moved inwards by
        ``backoff`` (in the unit, or a fraction of the limit when
        ``relative_backoff``).  Only for a robot where the limit is not None.
    formula : str
        The margin in words: the table above (tests/test_constraint_rows.py
        checks that it shows every record's).
    backoff : str or None
        The :class:`planner.optimize.transcription.JerkTranscription` field that
        tightens its rows between check points (None: not a program row).
    relative_backoff : bool
        The back-off is a fraction of the limit (the winch rows), not a size
        in the unit.
    order : int or None
        Derivative order of the winch rows (1 speed, 2 acceleration, 3 jerk).
    """

    name: str
    unit: str
    label: str
    where: str
    limit: Callable
    scale: Callable
    leg_scale: Callable
    near: Callable
    plot_scale: Callable
    bounds: Callable
    formula: str
    position_only: bool = False
    backoff: Optional[str] = None
    relative_backoff: bool = False
    order: Optional[int] = None

    @property
    def labels(self) -> tuple:
        """The verifier's ``where`` label of each column."""
        return WHERE[self.where]

    def margin(self, robot: Robot, value: np.ndarray,
               high: Optional[np.ndarray] = None) -> np.ndarray:
        """The margin min(value - lo, hi - high) over :attr:`bounds` at zero
        back-off, a side without a bound left out.

        Parameters
        ----------
        robot : Robot
            One on which the constraint :meth:`applies`.
        value : ndarray
            The constrained quantity, any shape, in :attr:`unit`.
        high : ndarray, optional
            The quantity held below ``hi`` when it differs from the one held
            above ``lo`` (the greatest and least tensions over an uncertainty
            set); ``value`` by default.

        Returns
        -------
        ndarray, the shape of ``value``
            In :attr:`unit`; NaN where the quantity is NaN.
        """
        lo, hi = self.bounds(robot)
        high = value if high is None else high
        if hi is None:
            return value - lo
        if lo is None:
            return hi - high
        return np.minimum(value - lo, hi - high)

    def applies(self, robot: Robot, velocity: bool = True, jerk: bool = True) -> bool:
        """Whether the verifier checks it on ``robot`` given samples with the
        velocity and the jerk (winch rows need the velocity, the jerk row
        the jerk too)."""
        if self.limit(robot) is None:
            return False
        if self.order is not None:
            return velocity and (self.order < 3 or jerk)
        return True


def _winch(name, order, unit):
    field = {1: "max_speed", 2: "max_acceleration", 3: "max_jerk"}[order]
    limit = _winch_limit(field)

    def scale(robot):
        return limit(robot) or 1.0

    def near(robot):
        value = limit(robot)
        return None if value is None else 0.05 * value

    def plot_scale(robot):
        value = limit(robot)
        return float(value), f"limit {value:.3g} {pretty_unit(unit)}"

    quantity = {1: "speed", 2: "acceleration", 3: "jerk"}[order]
    return Constraint(name, unit, name.replace("_", " "), "winches", limit, scale, scale,
                      near, plot_scale, _symmetric(limit),
                      f"{field} - |motor {quantity}|",
                      backoff="winch_backoff", relative_backoff=True, order=order)


def _length_plot_scale(robot):
    lo, hi = robot.limits.cable_length
    return _range_plot_scale("ρ", "m", _size_l)(robot, lo, hi)


def _tension_plot_scale(robot):
    lo, hi = robot.limits.tension
    return _range_plot_scale("τ", "N", _mg)(robot, lo, hi)


def _kappa_plot_scale(robot):
    k = 1.0 - robot.limits.constraint_margin
    return (k, f"1−κmin = {k:.3g}") if k > 0 else (1.0, "1")


#: Every constraint, in the order of :class:`planner.feasibility.verify.Report`.
CATALOGUE = (
    Constraint("tension", "N", "tension", "cables", _tension_limit,
               _tension_scale, _tension_scale, _tension_near, _tension_plot_scale,
               _two_sided(_tension_limit), "min(tau_i - tau_min, tau_max - tau_i)",
               backoff="tension_backoff"),
    Constraint("tension_ratio", "-", "tension ratio", "pairs", _fixed((0.0, 1.0)),
               _fixed(0.01), _fixed(0.01), _fixed(0.02), _fixed((0.5, "½ (σ in [0, 1])")),
               _two_sided(_fixed((0.0, 1.0))), "min(sigma_k, 1 - sigma_k) (Eq. 16)"),
    Constraint("cable_length", "m", "cable length", "pairs", _length_limit,
               _fixed(0.01), _fixed(0.01), _fixed(0.02), _length_plot_scale,
               _two_sided(_length_limit), "min(rho - rho_min, rho_max - rho)",
               position_only=True, backoff="length_backoff"),
    Constraint("singularity_plane", "m", "singularity plane", "plane", _plane_limit,
               _fixed(0.01), _fixed(0.01), _fixed(0.02), _size_l, _at_least(_plane_limit),
               "h - singularity_margin, h = depth below Pi",
               position_only=True, backoff="length_backoff"),
    Constraint("constraint_singularity", "-", "constraint singularity", "quadric",
               _kappa_limit, _fixed(0.01), _fixed(0.01), _fixed(0.02),
               _kappa_plot_scale, _at_least(_kappa_limit),
               "kappa - constraint_margin (Sec. 5)", position_only=True,
               backoff="kappa_backoff"),
    Constraint("interference", "m", "interference", "cable pairs", _clearance_limit,
               _fixed(0.001), _fixed(0.01), _fixed(0.02), _size_l, _at_least(_clearance_limit),
               "segment distance - cable_clearance (Sec. 6)", position_only=True),
    _winch("winch_speed", 1, "rad/s"),
    _winch("winch_acceleration", 2, "rad/s^2"),
    _winch("winch_jerk", 3, "rad/s^3"),
)

#: name -> Constraint.
CONSTRAINTS = {c.name: c for c in CATALOGUE}
#: The winch rows, by derivative order.
WINCH_ROWS = tuple(c for c in CATALOGUE if c.order is not None)
#: Names of the constraints that depend on the position only.
POSITION_ONLY = tuple(c.name for c in CATALOGUE if c.position_only)


def limit(robot: Robot, name: str):
    """``CONSTRAINTS[name].limit(robot)``."""
    return CONSTRAINTS[name].limit(robot)


def checked(robot: Robot, velocity: bool = True, jerk: bool = True) -> tuple:
    """The constraints the verifier checks on ``robot``, in report order."""
    return tuple(c for c in CATALOGUE if c.applies(robot, velocity, jerk))
