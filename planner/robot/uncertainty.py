"""What is not known exactly about a robot: the ``uncertainty:`` block.

:class:`Uncertainty` is plain data.  The planners read its mass and
centre-of-mass parts exactly (:func:`planner.robot.kinetostatics` bounds every
tension over them), the elastic gate plays its worst-case scenarios
(:mod:`planner.simulate.gate`), and :func:`planner.simulate.robust.certify` draws
Monte-Carlo runs from all of it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Optional

import numpy as np

from ..files.bounds import MAX_DAMPING_RATIO

if TYPE_CHECKING:
    from .robot import Robot

#: Without ``uncertainty.damping``, the damping ratio of a real cable is
#: taken to lie anywhere from 0 to this many times the nominal one...
DEFAULT_DAMPING_FACTOR = 4.0

#: ... and at least to this ratio (4 times the default nominal 0.05): a
#: nominal ratio of 0 or 0.01 is a guess, not a measurement (a measured
#: range is ``uncertainty.damping``).  Without it, a robot file saying
#: ``damping: 0`` was proven undamped only, and went slack at 0.1 and 0.2.
DEFAULT_DAMPING_FLOOR = 0.2


@dataclass(frozen=True)
class Uncertainty:
    """What is not known exactly about the robot (every entry >= 0).

    Attributes
    ----------
    mass : float
        Relative: the real mass lies in m (1 +- mass).
    com_offset : float
        m: the real centre of mass lies in a ball of this radius around P.
    length_error : float
        m: each cable's length error lies in +- this.
    stiffness : float
        Relative: each cable's EA lies in EA (1 +- stiffness).
    winch_lag : float
        s: each winch follows its command through a first-order lag of up
        to this.
    damping : (float, float) or None
        The damping ratio of the cable bounce mode lies in [lo, hi]
        (0 <= lo <= hi <= :data:`planner.files.bounds.MAX_DAMPING_RATIO`); None: from 0 to
        :data:`DEFAULT_DAMPING_FACTOR` times the nominal ratio, and at least
        to :data:`DEFAULT_DAMPING_FLOOR` (:func:`default_damping_range`).
    """

    mass: float = 0.0
    com_offset: float = 0.0
    length_error: float = 0.0
    stiffness: float = 0.0
    winch_lag: float = 0.0
    damping: Optional[tuple] = None

    def __post_init__(self):
        if self.damping is not None:
            lo, hi = _damping_pair(self.damping)
            object.__setattr__(self, "damping", (lo, hi))
        for name, value in asdict(self).items():
            if name == "damping":
                continue
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ValueError(f"uncertainty.{name} must be a finite number >= 0, "
                                 f"got {value!r}")
        if self.mass >= 1 or self.stiffness >= 1:
            raise ValueError("uncertainty.mass and uncertainty.stiffness are relative and "
                             "must be below 1")

    def to_dict(self) -> dict:
        """The set as a problem file's ``uncertainty:`` block."""
        out = asdict(self)
        if self.damping is None:
            out.pop("damping")
        else:
            out["damping"] = list(self.damping)
        return out

    def damping_range(self, nominal: float) -> tuple:
        """[lo, hi] of the damping ratio, given the robot's nominal one."""
        if self.damping is not None:
            return self.damping
        return default_damping_range(nominal)

    @property
    def elastic(self) -> bool:
        """Whether it holds errors that only the elastic simulation sees
        (stiffness, lengths, winch lag) or that it sees beyond the rigid
        bounds (the mass also detunes the stretch compensation)."""
        return bool(self.mass or self.length_error or self.stiffness or self.winch_lag)

    def describe(self, robot: Optional[Robot] = None) -> str:
        """One line, e.g. "mass +-10 %, CoM within 10 mm, EA +-30 %"; with
        ``robot``, the damping range it is given (the default one included)."""
        damping = self.damping if robot is None else \
            self.damping_range(robot.elasticity.damping)
        default = " (default)" if robot is not None and self.damping is None else ""
        parts = [f"mass +-{100 * self.mass:g} %" if self.mass else "",
                 f"CoM within {1e3 * self.com_offset:g} mm" if self.com_offset else "",
                 f"lengths +-{1e3 * self.length_error:g} mm" if self.length_error else "",
                 f"EA +-{100 * self.stiffness:g} %" if self.stiffness else "",
                 f"winch lag up to {1e3 * self.winch_lag:g} ms" if self.winch_lag else "",
                 "damping ratio in [{:g}, {:g}]".format(*damping) + default if damping else ""]
        return ", ".join(p for p in parts if p) or "no uncertainty (the nominal robot)"

    def draw(self, robot: Robot, run: int, seed: int) -> dict:
        """The errors of run ``run``: plain data (mass kg, com_offset (3,) m,
        length_error (6,) m, stiffness (6,) N, lag s, damping: a ratio drawn
        uniformly from :func:`damping_range` of the robot)."""
        rng = np.random.default_rng([int(seed), int(run)])
        u = rng.uniform(-1.0, 1.0, 14)
        direction = rng.normal(size=3)
        direction /= max(float(np.linalg.norm(direction)), 1e-300)
        radius = self.com_offset * rng.uniform() ** (1.0 / 3.0)
        lo, hi = self.damping_range(robot.elasticity.damping)
        zeta = lo + (hi - lo) * rng.uniform()
        return {"run": int(run),
                "mass": float(robot.mass * (1.0 + self.mass * u[0])),
                "com_offset": (np.asarray(robot.com_offset) + radius * direction).tolist(),
                "length_error": (self.length_error * u[1:7]).tolist(),
                "stiffness": (np.asarray(robot.elasticity.stiffness)
                              * (1.0 + self.stiffness * u[7:13])).tolist(),
                "lag": float(self.winch_lag * 0.5 * (u[13] + 1.0)),
                "damping": float(zeta)}


def default_damping_range(nominal: float) -> tuple:
    """(0, :data:`DEFAULT_DAMPING_FACTOR` x ``nominal``), widened to at least
    :data:`DEFAULT_DAMPING_FLOOR`, capped at
    :data:`planner.files.bounds.MAX_DAMPING_RATIO`, critical damping (and never
    below the nominal ratio)."""
    nominal = float(nominal)
    top = max(DEFAULT_DAMPING_FACTOR * nominal, DEFAULT_DAMPING_FLOOR)
    return (0.0, max(nominal, min(MAX_DAMPING_RATIO, top)))


def damping_range(robot: Robot) -> tuple:
    """(lo, hi): the damping ratios a plan for ``robot`` must hold over:
    ``robot.uncertainty.damping`` when the problem gives it, else
    :func:`default_damping_range` of ``robot.elasticity.damping``."""
    unc = robot.uncertainty
    nominal = robot.elasticity.damping
    return default_damping_range(nominal) if unc is None else unc.damping_range(nominal)


def _damping_pair(value) -> tuple:
    """``value`` as (lo, hi) with 0 <= lo <= hi <= MAX_DAMPING_RATIO, else ValueError."""
    try:
        lo, hi = (float(x) for x in value)
    except (TypeError, ValueError):
        raise ValueError(f"uncertainty.damping must be [lo, hi], two damping ratios, got "
                         f"{value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi <= MAX_DAMPING_RATIO):
        raise ValueError(f"uncertainty.damping must be [lo, hi] with 0 <= lo <= hi <= "
                         f"{MAX_DAMPING_RATIO:g}, got {list(value)!r}")
    return lo, hi
