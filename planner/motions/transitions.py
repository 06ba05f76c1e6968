"""Transitions from rest into a periodic motion and back (Ruckig + swing-up).

Pieces, each checked by the verifier by the caller:

- :class:`RuckigMove` and :func:`verified_rest_move`: a jerk-limited straight
  move between two rest poses inside the static workspace, by Ruckig
  (time-optimal under Cartesian velocity, acceleration and jerk limits).
  Ruckig knows nothing of cables, so the move is verified and, where needed,
  its limits lowered.
- :class:`Swing` (and :class:`SwingEllipse`): a periodic orbit q(t) grown
  from rest at c, p = c + lambda(t) (q(t) - c), lambda a C3 smoothstep from 0
  to 1 over whole cycles, then steady cycles, then the mirror image back to 0.
  It starts and ends at rest at c with zero jerk; for an ellipse at the
  special frequency every amplitude on the way is feasible when the growth is
  slow.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..files import bounds
from ..feasibility.result import check, check_rate
from ..feasibility.retry import retry
from ..feasibility.trajectory import Trajectory

if TYPE_CHECKING:
    from ..robot.robot import Robot


def smoothstep7(x: ArrayLike) -> tuple:
    """The C3 smoothstep 35x^4 - 84x^5 + 70x^6 - 20x^7 and its first three
    derivatives, for x in [0, 1]; each shape of x."""
    x = np.clip(x, 0.0, 1.0)
    s = x ** 4 * (35 - 84 * x + 70 * x ** 2 - 20 * x ** 3)
    d1 = 140 * x ** 3 * (1 - x) ** 3
    d2 = 420 * x ** 2 * (1 - x) ** 2 * (1 - 2 * x)
    d3 = 840 * x * (1 - x) * (1 - 5 * x + 5 * x ** 2)
    return s, d1, d2, d3


class Swing(Trajectory):
    """Swing up into a periodic orbit, follow it, swing back down to rest.

    p(t) = c + lambda(t) (q(t) - c), with q the periodic orbit and lambda the
    C3 smoothstep from 0 to 1 over the first ``up_cycles`` periods, 1 for
    ``cycles`` periods, then back to 0 over ``down_cycles`` periods.  The
    motion starts and ends at rest at c with zero jerk, and follows q exactly
    in between.

    Parameters
    ----------
    orbit : callable
        ``orbit(t) -> (q, dq, ddq, dddq)``: the periodic orbit and its first
        three time derivatives, each (N, 3), in m, m/s, m/s^2, m/s^3.
    center : array_like, shape (3,)
        c, m: the rest pose the swing grows from (inside the static workspace).
    period : float
        Period of the orbit, s.
    cycles, up_cycles, down_cycles : int
        Full-amplitude periods; periods of growth and of decay.
    """

    #: lambda is C3 and the orbit smooth: the jerk is continuous, the snap bounded.
    jerk_continuous = True

    def __init__(self, orbit, center: ArrayLike, period: float, cycles: int, up_cycles: int,
                 down_cycles: int):
        self.orbit, self.center, self.period = orbit, np.asarray(center, dtype=float), float(period)
        self.t_up = up_cycles * self.period
        self.t_steady = cycles * self.period
        self.t_down = down_cycles * self.period
        self.cycles, self.up_cycles, self.down_cycles = cycles, up_cycles, down_cycles
        super().__init__(self.t_up + self.t_steady + self.t_down, self._eval)

    def amplitude(self, t: ArrayLike):
        """lambda(t) and its first three time derivatives, each (N,)."""
        t = np.asarray(t, dtype=float)
        up = smoothstep7(t / self.t_up)
        down = smoothstep7((self.duration - t) / self.t_down)
        in_up = t < self.t_up
        in_down = t > self.t_up + self.t_steady
        out = []
        for k in range(4):
            value = np.where(in_up, up[k] / self.t_up ** k,
                             np.where(in_down, (-1) ** k * down[k] / self.t_down ** k,
                                      1.0 if k == 0 else 0.0))
            out.append(value)
        return out

    def _eval(self, t):
        lam = self.amplitude(t)
        q = self.orbit(t)
        r = [q[0] - self.center, q[1], q[2], q[3]]      # the orbit relative to c
        binom = [[1], [1, 1], [1, 2, 1], [1, 3, 3, 1]]  # Leibniz rule for lambda * r
        out = [sum(binom[n][k] * lam[k][:, None] * r[n - k] for k in range(n + 1))
               for n in range(4)]
        out[0] = out[0] + self.center
        return tuple(out)


class SwingEllipse(Swing):
    """:class:`Swing` on the ellipse p = c + u cos(wt) + v sin(wt), grown from c.

    Parameters
    ----------
    ellipse : planner.motions.periodic.Ellipse
    w : float
        Frequency, rad/s.
    cycles, up_cycles, down_cycles : int
        As for :class:`Swing`.
    """

    def __init__(self, ellipse, w: float, cycles: int, up_cycles: int, down_cycles: int):
        self.ellipse, self.w = ellipse, float(w)
        super().__init__(ellipse.orbit(self.w), ellipse.center, 2 * np.pi / self.w, cycles,
                         up_cycles, down_cycles)


class RuckigMove(Trajectory):
    """A jerk-limited rest-to-rest straight move computed by Ruckig.

    Parameters
    ----------
    start, end : array_like, shape (3,)
        Rest poses, m.
    max_velocity, max_acceleration, max_jerk : float
        Cartesian limits per axis, m/s, m/s^2, m/s^3.  The three axes are
        synchronised, so the path is the straight segment.
    """

    def __init__(self, start: ArrayLike, end: ArrayLike, max_velocity: float,
                 max_acceleration: float,
                 max_jerk: float):
        from ruckig import InputParameter, Result, Ruckig, Synchronization
        from ruckig import Trajectory as RTrajectory
        self.start = np.asarray(start, dtype=float)
        self.end = np.asarray(end, dtype=float)
        inp = InputParameter(3)
        inp.current_position = self.start.tolist()
        inp.target_position = self.end.tolist()
        inp.current_velocity = inp.current_acceleration = [0.0] * 3
        inp.target_velocity = inp.target_acceleration = [0.0] * 3
        inp.max_velocity = [max_velocity] * 3
        inp.max_acceleration = [max_acceleration] * 3
        inp.max_jerk = [max_jerk] * 3
        inp.synchronization = Synchronization.Phase    # straight line between rests
        self._traj = RTrajectory(3)
        result = Ruckig(3).calculate(inp, self._traj)
        if result not in (Result.Working, Result.Finished):
            raise ValueError(f"Ruckig could not compute the move: {result}")
        self.limits = (max_velocity, max_acceleration, max_jerk)
        super().__init__(max(self._traj.duration, 1e-9), self._eval)

    def _eval(self, t):
        n = len(t)
        p, v, a, j = (np.empty((n, 3)) for _ in range(4))
        # Jerk is piecewise constant in Ruckig's profiles: a centred difference
        # of the acceleration with a tiny step recovers it away from switches.
        dt = 1e-7
        for k, tk in enumerate(t):
            p[k], v[k], a[k] = self._traj.at_time(float(tk))
            lo, hi = max(tk - dt, 0.0), min(tk + dt, self.duration)
            if hi > lo:
                j[k] = ((np.array(self._traj.at_time(hi)[2])
                         - np.array(self._traj.at_time(lo)[2])) / (hi - lo))
            else:
                j[k] = 0.0
        return p, v, a, j


def verified_rest_move(robot: Robot, start: ArrayLike, end: ArrayLike, rate: float) -> tuple:
    """A Ruckig rest-to-rest move that the verifier passes, or (None, report).

    Starts from gentle Cartesian limits (0.5 m/s, g/4, 2.5 g/s per axis) and
    halves them, up to eight times, until :func:`planner.solve.check` passes
    the move at ``rate``.

    Returns
    -------
    move : RuckigMove or None
    report : planner.feasibility.verify.Report
        The report of the returned move, or of the last (slowest) try.  The
        halving stops early when the next move's check would pass
        :data:`planner.files.bounds.MAX_SAMPLES` (:func:`planner.feasibility.result.check_samples`).

    Raises
    ------
    InputError
        When even the first (fastest) move is too long to verify within
        :data:`planner.files.bounds.MAX_SAMPLES`, before its samples are made.
    """
    def attempt(limits, last):
        move = RuckigMove(start, end, *limits)
        if last is not None and move.duration * check_rate(rate) >= bounds.MAX_SAMPLES:
            return None, None              # slower still is past the work bound
        report = check(robot, move, rate)
        return (move, report), (None if report.feasible else report)

    def halved(limits, report):
        return tuple(x / 2 for x in limits)

    first = (0.5, robot.gravity / 4, 2.5 * robot.gravity)      # m/s, m/s^2, m/s^3
    tried, _ = retry(attempt, halved, first, 8)
    assert tried is not None                 # the first try always gives a move
    move, report = tried
    return (move if report.feasible else None), report
