"""The constraint catalogue: one record per constraint that the verifier checks.

Every other module reads a constraint's name, unit, limit and typical sizes
here: the verifier (:mod:`planner.feasibility.verify`), the transcription's rows and
back-offs (:mod:`planner.optimize.transcription`), the TOPP-RA rows
(:mod:`planner.motions.path`), the planners' refinement and ranking of
violations, and the plots.  Adding a constraint starts with a record here.

=========================  ======  ==========================================
name                       unit    limit(robot)
=========================  ======  ==========================================
``tension``                N       ``robot.limits.tension`` (min, max)
``tension_ratio``          -       (0, 1): sigma_k in [0, 1] (Eq. 16)
``cable_length``           m       ``robot.limits.cable_length`` or None
``singularity_plane``      m       ``robot.limits.singularity_margin``
``constraint_singularity`` -       ``robot.limits.constraint_margin``
``interference``           m       ``robot.limits.cable_clearance``
``winch_speed``            rad/s   ``robot.winch.max_speed`` (at the motor)
``winch_acceleration``     rad/s^2 ``robot.winch.max_acceleration``
``winch_jerk``             rad/s^3 ``robot.winch.max_jerk``
=========================  ======  ==========================================

A constraint whose limit is None (no cable-length range, no winch or a
winch without that limit) is not checked.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from ..robot.robot import PAIRS, PAIR_NAMES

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


def _fixed(value: float) -> Callable:
    return lambda robot: value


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
    backoff : str or None
        The :class:`planner.optimize.transcription.JerkTranscription` field that
        tightens its rows between check points (None: not a program row).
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
    position_only: bool = False
    backoff: Optional[str] = None
    order: Optional[int] = None

    @property
    def labels(self) -> tuple:
        """The verifier's ``where`` label of each column."""
        return WHERE[self.where]

    def applies(self, robot, velocity: bool = True, jerk: bool = True) -> bool:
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

    return Constraint(name, unit, name.replace("_", " "), "winches", limit, scale, scale,
                      near, plot_scale, backoff="winch_backoff", order=order)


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
    Constraint("tension", "N", "tension", "cables", lambda r: r.limits.tension,
               _tension_scale, _tension_scale, _tension_near, _tension_plot_scale,
               backoff="tension_backoff"),
    Constraint("tension_ratio", "-", "tension ratio", "pairs", _fixed((0.0, 1.0)),
               _fixed(0.01), _fixed(0.01), _fixed(0.02), _fixed((0.5, "½ (σ in [0, 1])"))),
    Constraint("cable_length", "m", "cable length", "pairs", lambda r: r.limits.cable_length,
               _fixed(0.01), _fixed(0.01), _fixed(0.02), _length_plot_scale,
               position_only=True, backoff="length_backoff"),
    Constraint("singularity_plane", "m", "singularity plane", "plane",
               lambda r: r.limits.singularity_margin, _fixed(0.01), _fixed(0.01), _fixed(0.02),
               _size_l, position_only=True, backoff="length_backoff"),
    Constraint("constraint_singularity", "-", "constraint singularity", "quadric",
               lambda r: r.limits.constraint_margin, _fixed(0.01), _fixed(0.01), _fixed(0.02),
               _kappa_plot_scale, position_only=True, backoff="kappa_backoff"),
    Constraint("interference", "m", "interference", "cable pairs",
               lambda r: r.limits.cable_clearance, _fixed(0.001), _fixed(0.01), _fixed(0.02),
               _size_l, position_only=True),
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


def limit(robot, name: str):
    """``CONSTRAINTS[name].limit(robot)``."""
    return CONSTRAINTS[name].limit(robot)


def checked(robot, velocity: bool = True, jerk: bool = True) -> tuple:
    """The constraints the verifier checks on ``robot``, in report order."""
    return tuple(c for c in CATALOGUE if c.applies(robot, velocity, jerk))
