"""The constraint margins of a plan as the plan figure draws them: each
normalised by its scale and reduced per bin without losing a violation
(:func:`plan_margins`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from dataclasses import dataclass

import numpy as np

from ..feasibility.constraints import CATALOGUE, CONSTRAINTS
from ..feasibility.verify import margins

if TYPE_CHECKING:
    from ..robot.robot import Robot
    from ..feasibility.trajectory import Samples

#: Most points drawn per curve of :func:`plot_plan`; longer series are
#: reduced per bin of consecutive samples (minimum and maximum for the
#: signals, minimum for the margins), so no peak and no violation is lost.
PLAN_POINTS = 2000


@dataclass(frozen=True)
class MarginCurve:
    """One constraint's margin as :func:`plot_plan` draws it.

    Attributes
    ----------
    name : str
        Constraint name, as in :class:`planner.feasibility.verify.Report`.
    scale : float
        The margin (in ``unit``) is divided by this to be drawn.
    scale_text : str
        What the scale is, for the plot, e.g. ``"(tau_max - tau_min)/2 = 74.5 N"``.
    unit : str
        Unit of the raw margin.
    t : ndarray, shape (M,)
        Time of each bin's worst sample, s (increasing).
    minimum : ndarray, shape (M,)
        Per bin of consecutive samples, the smallest margin over every
        column (cable, pair, ...) and every sample of the bin, divided by
        ``scale``; < 0 where the constraint is violated.  NaN margins count
        as -inf (violated).  M = N when N <= ``points``.
    """

    name: str
    scale: float
    scale_text: str
    unit: str
    t: np.ndarray
    minimum: np.ndarray

    @property
    def worst(self) -> float:
        """Smallest normalised margin over the whole motion."""
        return float(np.min(self.minimum))


def bin_size(n: int, points: int) -> int:
    """Samples a bin holds so that ``n`` samples make at most ``points`` bins."""
    return max(1, -(-n // max(1, int(points))))


def bin_argmin(y: np.ndarray, size: int) -> np.ndarray:
    """Index of the smallest entry of each bin of ``size`` consecutive
    entries of ``y`` (N,); NaN counts as -inf."""
    y = np.where(np.isnan(y), -np.inf, y)
    if size <= 1:
        return np.arange(len(y))
    nb = -(-len(y) // size)
    padded = np.concatenate([y, np.full(nb * size - len(y), np.inf)]).reshape(nb, size)
    return np.arange(nb) * size + np.argmin(padded, axis=1)


def envelope(y: np.ndarray, size: int) -> np.ndarray:
    """Indices that keep each bin's smallest and largest entry, in order."""
    if size <= 1:
        return np.arange(len(y))
    lo = bin_argmin(y, size)
    hi = bin_argmin(-y, size)
    return np.unique(np.concatenate([lo, hi]))


def _margin_scales(robot) -> dict:
    """name -> (scale, text): the divisor of each margin in the margin panel
    (``plot_scale`` of each checked constraint of :mod:`planner.feasibility.constraints`).

    A two-sided limit is divided by half its range (1 in the middle of
    the range, 0 at a limit); a winch limit by the limit (1 at rest); a
    distance without a natural range by L, the size of the A* triangle.
    """
    return {c.name: c.plot_scale(robot) for c in CATALOGUE if c.limit(robot) is not None}


def samples_arrays(samples: Samples) -> tuple:
    """t (N,), p, v, a (N, 3) and j (N, 3) or None of ``samples``, as float arrays."""
    t = np.asarray(samples.t, dtype=float).reshape(-1)
    p = np.asarray(samples.p, dtype=float).reshape(-1, 3)
    v = np.asarray(samples.v, dtype=float).reshape(-1, 3)
    a = np.asarray(samples.a, dtype=float).reshape(-1, 3)
    j = getattr(samples, "j", None)
    j = None if j is None else np.asarray(j, dtype=float).reshape(-1, 3)
    return t, p, v, a, j


def plan_margins(robot: Robot, samples: Samples, points: int = PLAN_POINTS) -> dict:
    """The normalised margin curves that :func:`plot_plan` draws.

    For every constraint of :func:`planner.feasibility.verify.margins` (with velocity
    and, when the samples have it, jerk: the winch checks included), the
    smallest margin over its columns at each sample, divided by the scale of
    the constraint, then reduced to at most ``points`` values by taking the
    minimum of each bin of consecutive samples: a violation at a single
    sample stays a negative value.

    Scales: a two-sided limit by half its range (tension: (tau_max -
    tau_min) / 2, or m g without tau_max; tension ratio: 0.5; cable length:
    (rho_max - rho_min) / 2), so 1 is the middle of the range and 0 a
    limit; the constraint-singularity index by 1 - kappa_min; the depth
    below Pi and the cable-to-cable distance by L (``robot.scale``, the
    size of the A* triangle); the winch speed, acceleration and jerk
    margins by their limits (1 at rest, 0 at the limit).

    Parameters
    ----------
    robot : Robot
    samples : planner.feasibility.trajectory.Samples
        N samples: t (N,) s, p, v, a (and j) (N, 3).
    points : int
        Most values per curve.

    Returns
    -------
    dict of str -> MarginCurve
        In the order of :class:`planner.feasibility.verify.Report`.
    """
    t, p, v, a, j = samples_arrays(samples)
    raw = margins(robot, t, p, a, v=v, jerk=j)
    scales = _margin_scales(robot)
    size = bin_size(len(t), points)
    out = {}
    for name, m in raw.items():
        scale, text = scales.get(name, (1.0, "1 (unscaled)"))
        per_sample = np.min(np.where(np.isnan(m), -np.inf, m), axis=1) / scale
        idx = bin_argmin(per_sample, size)
        unit = CONSTRAINTS[name].unit if name in CONSTRAINTS else ""
        out[name] = MarginCurve(name, float(scale), text, unit, t[idx],
                                per_sample[idx])
    return out
