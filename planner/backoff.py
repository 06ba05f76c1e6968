"""The back-off of a re-plan: how much a plan is tightened so that its
smoothed motion keeps the limits on rigid cables and holds on elastic ones
(:class:`Backoff`, the ladder of :func:`planner.solve.solve`)."""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from .feasibility.constraints import WINCH_ROWS, limit
from .feasibility.stats import SmoothingBackoff
from .robot.elastic import lateral_frequency, smoothing_width
from .simulate.gate import tension_threshold

#: A gate that fails (any run below tau_min / 2) widens the smoothing kernel
#: by this factor...
SMOOTHING_GROWTH = 1.25
#: ... up to this many times :func:`planner.robot.elastic.smoothing_width`.
MAX_SMOOTHING = 8.0

#: A failed gate whose worst run misses the threshold by at most this
#: fraction of it is lifted by the tension back-off instead: a wider kernel
#: costs rigid margin at every stop.
SMALL_DEFICIT = 0.2

#: The tension back-off raises tau_min by this many times what was lost.
TENSION_OVERSHOOT = 1.2


@dataclass
class Backoff:
    """How much a plan is tightened so that its smoothed motion keeps the
    limits: tau_min raised (and tau_max lowered) by ``tension`` N, the winch
    limits scaled by 1 - ``winch``, the smoothing kernel ``smoothing`` times
    as wide as :func:`planner.robot.elastic.smoothing_width`.

    Attributes
    ----------
    tension : float
        N.
    winch : float
        Fraction of each winch limit, in [0, 0.5].
    smoothing : float
        Width of the smoothing kernel over the default one, in [1,
        :data:`MAX_SMOOTHING`]: the answer to a run of the gate (the nominal
        one, a ratio of the damping range, a worst case of the uncertainty)
        that dips below tau_min / 2.  Their tension errors (beta_real -
        beta_ff) tau' and (m'/m - EA'/EA) tau ring the platform's cable
        modes with what the tensions hold at those frequencies; a box of
        width h passes sin(omega h / 2) / (omega h / 2) of it, so a wider
        kernel starves the lower modes too.  Every problem has it, with or
        without winch limits.
    ringing : float
        The least width over the default that the first run that rings
        widens the kernel to (:func:`ringing_kernel`); 1: one growth step,
        as every later one.
    """

    tension: float = 0.0
    winch: float = 0.0
    smoothing: float = 1.0
    ringing: float = 1.0

    def planning(self) -> tuple:
        """What the planner sees of the back-off: (tension, winch)."""
        return (self.tension, self.winch)

    def apply(self, robot):
        """``robot`` itself, or a copy with the narrowed limits."""
        if not (self.tension or self.winch):
            return robot
        out = copy.copy(robot)
        lo, hi = robot.limits.tension
        out.limits = replace(robot.limits, tension=(lo + self.tension, hi - self.tension))
        if robot.winch is not None and self.winch:
            w, f = robot.winch, 1.0 - self.winch
            keep = ("max_speed", "max_acceleration", "max_jerk")
            out.winch = replace(w, **{k: None if getattr(w, k) is None else f * getattr(w, k)
                                      for k in keep})
        return out

    def widen(self, robot, violations, gate=None) -> bool:
        """Tighten the plan after its smoothed motion failed.

        - On rigid cables (the verifier's ``violations``): raise the tension
          back-off by :data:`TENSION_OVERSHOOT` times what was lost (a cable
          that smoothing left near slack breaks its pair's ratio limit too),
          the winch back-off by 1.5 times.
        - On elastic ones (a failed :class:`planner.simulate.gate.GateResult`): a
          run that dips below the threshold rings the cable modes (a damping
          ratio other than the one fed forward, a worst case of the
          uncertainty, a general layout's stretch difference inside a pair
          that no winch can feed forward, the steps of a linear playback):
          widen the kernel by :data:`SMOOTHING_GROWTH` (the first time to
          :attr:`ringing` at least, the slow modes' kernel of a
          point-to-point motion); when the worst run
          misses by at most :data:`SMALL_DEFICIT` of the threshold, or the
          kernel is at its widest, raise the tension back-off by
          :data:`TENSION_OVERSHOOT` times what it lost instead.

        Returns
        -------
        bool
            False when something else failed (the motion strayed from the
            plan, another constraint): re-planning would not help.
        """
        winch_rows = {c.name for c in WINCH_ROWS}
        if not violations and gate is not None and not gate.ok:
            s = gate.summary
            if s.max_tracking_error.value_m > s.tracking_tolerance_m:
                return False                     # it strayed from the plan
            if self.rings(gate) and self._widen_kernel():
                return True                      # a run rang
            deficit = gate_deficit(gate)
            if deficit <= 0.0:
                return False
            self.tension += TENSION_OVERSHOOT * deficit + 0.01
            return True
        # a cable that smoothing left near slack also breaks its pair's ratio
        # limit, which the tension back-off mends with it
        names = {c.name for c in violations}
        allowed = winch_rows | {"tension"} | ({"tension_ratio"} if "tension" in names else set())
        if not violations or not names <= allowed:
            return False
        for c in violations:
            if c.name == "tension":
                self.tension += TENSION_OVERSHOOT * -c.margin + 0.01
            elif c.name in winch_rows:
                excess = -c.margin / limit(robot, c.name)
                self.winch = min(0.5, self.winch + 1.5 * excess + 0.002)
        return True

    def rings(self, gate, lost: float = 0.0) -> bool:
        """The failed ``gate`` asks for a wider kernel (:meth:`widen`): a
        run misses the threshold by more than :data:`SMALL_DEFICIT` of it
        (or not at all: another verdict), and the kernel can still widen.
        ``lost``, N: what the smoothed motion's rigid tensions already lack
        (a plan gated though it fails there a little), not counted: the
        tension back-off mends that part."""
        deficit, small = gate_deficit(gate), SMALL_DEFICIT * gate.summary.tension_threshold_N
        if lost > 0.0:
            return deficit - lost > small and self.smoothing < MAX_SMOOTHING
        return not 0.0 < deficit <= small and self.smoothing < MAX_SMOOTHING

    def stop_below(self, robot) -> Optional[float]:
        """N: the tension below which a gate of this try may stop its runs
        (:func:`planner.simulate.gate.elastic_gate`), None when it must play
        them whole.

        A run that falls below the threshold by more than
        :data:`SMALL_DEFICIT` of it widens the kernel (:meth:`widen`),
        however much lower the rest of the runs would go, so the gate may
        stop there, while the kernel can still widen: at its widest, the
        tension back-off needs the whole deficit.  A failing run is most
        often caught in the first tenth of the motion (the start's ringing),
        so the failing gates of the ladder cost a fraction of a whole one.
        (A run played whole might also stray from the plan later, after its
        cables went slack, which :meth:`widen` would take as beyond help;
        stopped at the slack, the kernel widens instead.)
        """
        if self.smoothing >= MAX_SMOOTHING:
            return None
        return (1.0 - SMALL_DEFICIT) * tension_threshold(robot)

    def _widen_kernel(self) -> bool:
        """The kernel :data:`SMOOTHING_GROWTH` times wider, up to
        :data:`MAX_SMOOTHING`; False when it is at its widest already."""
        if self.smoothing >= MAX_SMOOTHING:
            return False
        self.smoothing = min(MAX_SMOOTHING, max(self.smoothing * SMOOTHING_GROWTH,
                                                self.ringing))
        return True

    def describe(self) -> str:
        text = (f"tau_min raised by {self.tension:.3g} N, winch limits "
                f"{100 * self.winch:.3g} % lower")
        if self.smoothing > 1.0:
            text += f", the smoothing kernel {self.smoothing:.3g} times as wide"
        return text

    def record(self) -> SmoothingBackoff:
        """The back-off as the frozen record a result's details keep."""
        return SmoothingBackoff(float(self.tension), float(self.winch), float(self.smoothing))


def gate_deficit(gate) -> float:
    """N: how far the worst run of a gate (the nominal one, a ratio of the
    damping range, a worst case) falls below its tension threshold."""
    s = gate.summary
    worst = min([c.min_tension.value_N for c in s.scenarios] + [s.min_tension.value_N])
    return s.tension_threshold_N - worst


def stop_kernel(robot, backoff: Backoff) -> float:
    """The half-width (s) of the kernel a try of ``backoff`` smooths over
    (:func:`planner.solve.playable`): a point-to-point plan holds its
    targets where that smoothed motion passes them at rest
    (:func:`planner.motions.point_to_point.program.smoothed_targets`), so
    the stop correction has nothing to put back and costs no tension (the
    correction of a plan held at its targets costs up to 1.9 N of margin
    with a kernel four times the default: docs/theory.md, "Elastic cables").
    A wider kernel is then a new plan."""
    return 0.5 * backoff.smoothing * smoothing_width(robot)


def ringing_kernel(robot, stops) -> float:
    """The kernel's width over the default at which the damping range stops
    ringing the platform's slow modes, to start the back-off there: one
    period of the slowest translational mode at any of the ``stops``
    (:func:`planner.robot.elastic.lateral_frequency`; shape (S, 3), m) over
    :func:`planner.robot.elastic.smoothing_width`, on the back-off's grid
    (the power of :data:`SMOOTHING_GROWTH` nearest it), at most
    :data:`MAX_SMOOTHING`.

    The damper's share the command does not feed forward pushes the
    platform with about (beta - beta_ff) m j, which rings those modes where
    the jerk switches; a triangle one period wide passes sinc^2(pi / 2) =
    0.41 of them.  The final kernels of the examples lie within 0.9 to 1.4
    times this width (docs/theory.md, "Which modes ring").  1 (no jump) when
    the modes are known at no stop (a stop on a frame exit point).
    """
    omega = min(_lateral(robot, p) for p in stops)
    if not np.isfinite(omega):
        return 1.0                               # no stop where the modes are known
    if omega <= 0.0:
        return MAX_SMOOTHING
    period = 2.0 * math.pi / omega / smoothing_width(robot)
    steps = round(math.log(max(period, 1.0)) / math.log(SMOOTHING_GROWTH))
    return min(MAX_SMOOTHING, SMOOTHING_GROWTH ** steps)


def _lateral(robot, p) -> float:
    """:func:`planner.robot.elastic.lateral_frequency` at ``p``, rad/s;
    infinite where it is not defined (a cable of zero length there)."""
    with np.errstate(all="ignore"):
        try:
            omega = lateral_frequency(robot, p)
        except np.linalg.LinAlgError:
            return math.inf
    return omega if np.isfinite(omega) else math.inf
