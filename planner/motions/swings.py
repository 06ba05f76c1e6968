"""Initial guesses of the point-to-point planner: chains of linear-pendulum
half-swings through the stops, and a motion stretched in time (the start
of the fixed-time objectives)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..feasibility.trajectory import Trajectory

if TYPE_CHECKING:
    from ..robot.robot import Robot


class SwingGuess(Trajectory):
    """Chains of linear-pendulum half-swings through given turning points.

    Each half-swing from q_0 to q_1 (both at zero velocity) is
    p = c + (q_0 - c) cos(pi tau / D), c = (q_0 + q_1) / 2, over D seconds.
    Used as an initial guess only: the acceleration jumps where two
    half-swings meet, and is not zero at the rest ends.

    Parameters
    ----------
    turns : list of ndarray, shape (3,)
        Turning points, m.
    durations : list of float
        Duration of each half-swing, s (one fewer than ``turns``).
    """

    def __init__(self, turns, durations: ArrayLike):
        self.turns = np.asarray(turns, dtype=float).reshape(-1, 3)
        self.half = np.asarray(durations, dtype=float)
        self.starts = np.concatenate([[0.0], np.cumsum(self.half)])
        super().__init__(self.starts[-1], self._eval)

    def _eval(self, t):
        k = np.clip(np.searchsorted(self.starts, t, side="right") - 1, 0, len(self.half) - 1)
        q0, q1 = self.turns[k], self.turns[k + 1]
        w = (np.pi / self.half[k])[:, None]
        tau = (t - self.starts[k])[:, None]
        amp = q0 - 0.5 * (q0 + q1)
        cos, sin = np.cos(w * tau), np.sin(w * tau)
        return (0.5 * (q0 + q1) + amp * cos, -amp * w * sin, -amp * w ** 2 * cos,
                amp * w ** 3 * sin)


def half_swing_time(robot: Robot, p0: ArrayLike, p1: ArrayLike) -> float:
    """Half a period pi / omega of the linear pendulum hinged on Pi above the
    midpoint of p0 and p1 (omega^2 = g / depth), s."""
    mid = 0.5 * (np.asarray(p0, float) + np.asarray(p1, float))
    depth = max(float(robot.height_below_plane(mid)[0]), 1e-3)
    return float(np.pi * np.sqrt(depth / robot.gravity))


def swing_guess(robot: Robot, stops, half_swings: int, rest_end: bool = True) -> tuple:
    """Pendulum-swing guess through the stops: (trajectory, leg durations).

    Leg i from stop a to stop b makes ``k`` half-swings (``k`` =
    ``half_swings`` on legs towards a target, 1 on the last leg back to
    rest; with ``rest_end`` False the last stop is a target too) with
    turning points a + f_m (b - a), f_m = (-1)^(k - m) m / k:
    k = 1 swings straight over, k = 2 swings back by half the distance
    first, k = 3 pumps twice.
    """
    turns, halves, legs = [np.asarray(stops[0], float)], [], []
    for i in range(len(stops) - 1):
        a, b = np.asarray(stops[i], float), np.asarray(stops[i + 1], float)
        k = 1 if rest_end and i == len(stops) - 2 else int(half_swings)
        leg = 0.0
        for m in range(1, k + 1):
            q = a + (-1) ** (k - m) * (m / k) * (b - a)
            halves.append(half_swing_time(robot, turns[-1], q))
            turns.append(q)
            leg += halves[-1]
        legs.append(leg)
    return SwingGuess(turns, halves), np.array(legs)


def stretched(trajectory: Trajectory, factor: float) -> Trajectory:
    """The same path ``factor`` times slower: p(t / f), v / f, a / f^2, j / f^3."""
    def func(t):
        s = trajectory.evaluate(t / factor)
        return s.p, s.v / factor, s.a / factor ** 2, s.j / factor ** 3
    return Trajectory(trajectory.duration * factor, func)
