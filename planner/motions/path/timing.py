"""TOPP-RA (:mod:`toppra`, the seidel solver, interpolation discretisation)
on one segment, from zero to zero path speed, and its unsmoothed timing as a
trajectory.  toppra is imported when a segment is timed (it pulls in
matplotlib)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Iterator

import contextlib
import logging
import warnings
from dataclasses import dataclass

import numpy as np

from ...feasibility.trajectory import Trajectory
from .rows import path_rows

if TYPE_CHECKING:
    from ...robot.robot import Robot
    from .geometry import Segment

#: Grid spacing of TOPP-RA along a segment, m, and the bounds on its points.
GRID_STEP = 5e-4
GRID_MIN, GRID_MAX = 400, 4000


@contextlib.contextmanager
def quiet_toppra() -> Iterator[None]:
    """Silence toppra's warnings for the duration (failures are diagnosed here)."""
    log = logging.getLogger("toppra")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            # toppra 0.6 calls the deprecated Logger.warn when a set is empty.
            warnings.simplefilter("ignore", DeprecationWarning)
            yield
    finally:
        log.setLevel(level)


def _toppra_classes():
    """Import toppra lazily (it pulls in matplotlib) and build the adapters."""
    from toppra.constraint import (DiscretizationType, LinearConstraint,
                                   canlinear_colloc_to_interpolate)
    from toppra.interpolator import AbstractGeometricPath

    class ToppraPath(AbstractGeometricPath):
        """A :class:`Segment` as toppra's geometric path (dof 3)."""

        def __init__(self, segment):
            self.segment = segment

        def __call__(self, s, order=0):
            scalar = np.ndim(s) == 0
            out = self.segment.spline(np.clip(s, 0.0, self.segment.length), order)
            return out.reshape(3) if scalar else out

        @property
        def dof(self):
            return 3

        @property
        def path_interval(self):
            return np.array([0.0, self.segment.length])

        def get_duration(self):          # older solver wrappers ask for it
            return self.segment.length

    class CableConstraint(LinearConstraint):
        """Tension and winch-acceleration rows (canonical a u + b x + c = v,
        F v <= g, F constant) and the winch-speed bound on x."""

        def __init__(self, robot, backoff):
            super().__init__()
            self.robot, self.backoff, self.dof = robot, backoff, 3
            self.identical = True
            self.set_discretization_type(DiscretizationType.Interpolation)
            self._format_string = f"    cable tensions and winch limits, margin {backoff:g}\n"

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            s = np.asarray(gridpoints, dtype=float)
            a, b, c, F, g, xbound = _canonical_rows(self.robot, self.backoff, path, s)
            # NB: toppra's solvers read (a, b, c, F, g, ubound, xbound);
            # canlinear_colloc_to_interpolate names its 6th and 7th
            # arguments the other way round but passes them through in order.
            return canlinear_colloc_to_interpolate(a, b, c, F, g, None, xbound, s,
                                                   identical=True)

    return ToppraPath, CableConstraint


def _canonical_rows(robot, backoff, path, s) -> tuple:
    """The path rows (:func:`path_rows`, margin ``backoff``) at the grid ``s`` of
    ``path`` in toppra's canonical form: (a, b, c, F, g, xbound), the rows
    scaled to order one, infinite bounds dropped, x = s-dot^2 in [0, xmax]."""
    p, d1, d2 = path(s, 0), path(s, 1), path(s, 2)
    rows = path_rows(robot, p, d1, d2, backoff)
    # Rows scaled to order one; infinite bounds dropped.
    scale = np.maximum(np.maximum(np.abs(np.where(np.isfinite(rows.hi), rows.hi, 0)),
                                  np.abs(np.where(np.isfinite(rows.lo), rows.lo, 0))),
                       1e-3)
    a, b, c = rows.A / scale, rows.B / scale, rows.C / scale
    m = a.shape[1]
    up, down = np.isfinite(rows.hi), np.isfinite(rows.lo)
    F = np.vstack([np.eye(m)[up], -np.eye(m)[down]])
    g = np.concatenate([rows.hi[up] / scale[up], -rows.lo[down] / scale[down]])
    xmax = np.minimum(rows.xmax, 1e8)
    return a, b, c, F, g, np.column_stack([np.zeros_like(xmax), xmax])


def _grid(segment) -> np.ndarray:
    n = int(np.clip(np.ceil(segment.length / GRID_STEP), GRID_MIN, GRID_MAX))
    return np.linspace(0.0, segment.length, n + 1)


@dataclass
class SegmentTiming:
    """TOPP-RA's timing of one segment: s-dot on a grid of s.

    Attributes
    ----------
    grid : ndarray, shape (M,)
        s, m.
    sd : ndarray, shape (M,)
        s-dot, m/s; zero at both ends.
    duration : float
        s.
    """

    grid: np.ndarray
    sd: np.ndarray
    duration: float

    @property
    def dt(self) -> np.ndarray:
        """Time of each grid interval, s, shape (M - 1,)."""
        return 2 * np.diff(self.grid) / (self.sd[1:] + self.sd[:-1])

    @property
    def u(self) -> np.ndarray:
        """s-ddot on each grid interval (constant there), m/s^2, shape (M - 1,)."""
        return np.diff(self.sd ** 2) / (2 * np.diff(self.grid))


def time_segment(robot: Robot, segment: Segment, backoff: float = 0.0) -> tuple:
    """Time one segment from rest (zero path speed) to zero path speed.

    Parameters
    ----------
    robot : Robot
    segment : Segment
    backoff : float
        Margin on the limits (see :func:`path_rows`).

    Returns
    -------
    SegmentTiming or None
        None when TOPP-RA finds no timing.
    toppra.algorithm.TOPPRA
        The instance (its sets serve the diagnosis).
    """
    import toppra.algorithm as algo
    ToppraPath, CableConstraint = _toppra_classes()
    grid = _grid(segment)
    with quiet_toppra():
        inst = algo.TOPPRA([CableConstraint(robot, backoff)], ToppraPath(segment), gridpoints=grid,
                           solver_wrapper="seidel")
        _, sd, _ = inst.compute_parameterization(0.0, 0.0)
    if sd is None or not np.all(np.isfinite(sd)):
        return None, inst
    sd = np.asarray(sd, dtype=float).copy()
    sd[0] = sd[-1] = 0.0
    if np.any(sd[1:-1] <= 0):
        return None, inst
    timing = SegmentTiming(grid, sd, 0.0)
    timing.duration = float(np.sum(timing.dt))
    return timing, inst


class ToppraTrajectory(Trajectory):
    """TOPP-RA's own timing of one segment, unsmoothed (for comparison).

    s(t) is piecewise quadratic (s-ddot piecewise constant), so the
    acceleration, and with it every tension, jumps at the grid points.

    Parameters
    ----------
    segment : Segment
    timing : SegmentTiming
    speed : float
        Play it ``speed`` times faster (duration / speed), for the brute-force
        optimality checks; 1 for TOPP-RA's timing itself.
    """

    def __init__(self, segment: Segment, timing, speed: float = 1.0):
        self.segment, self.timing, self.speed = segment, timing, float(speed)
        self._t = np.concatenate([[0.0], np.cumsum(timing.dt)]) / self.speed
        super().__init__(self._t[-1], self._eval)

    def _eval(self, t):
        tm, c = self.timing, self.speed
        k = np.clip(np.searchsorted(self._t, t, side="right") - 1, 0, len(tm.u) - 1)
        tau = (t - self._t[k]) * c
        u, sd0 = tm.u[k], tm.sd[k]
        s = tm.grid[k] + sd0 * tau + 0.5 * u * tau ** 2
        sd, sdd = (sd0 + u * tau) * c, u * c ** 2
        p, d1, d2, d3 = self.segment.derivatives(s)
        v = d1 * sd[:, None]
        a = d1 * sdd[:, None] + d2 * (sd ** 2)[:, None]
        j = 3 * d2 * (sd * sdd)[:, None] + d3 * (sd ** 3)[:, None]
        return p, v, a, j
