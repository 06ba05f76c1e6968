"""Dynamic reach maps: where a rest-to-rest swing can take the platform.

For every point of a horizontal grid, :func:`reach_cases` makes the
point-to-point problem "from the start (at rest) to the point (zero
velocity there) and back to the start (at rest), in minimum time" on the
problem's robot; the cases run like a sweep's (:func:`planner.studies.sweep.run_cases`:
on Dask, cached, resumable), nearest the start first.  A point is reachable
when ``planner.solve`` finds that motion feasible (verified at 2 kHz,
smoothed for elastic cables and gated on the elastic simulation).

The table (:func:`reach_table`): ``x, y, z`` (m), ``reachable`` (0/1),
``duration`` (s, of the whole swing out and back; empty when unreachable),
``binding`` (the tightest constraint of a reachable point's plan, by its
margin over the constraint's scale) and ``blocking`` (what stops an
unreachable point: the verifier's first violation of the closest attempt,
the position constraint that refuses the target, ``elastic gate`` or
``bad input``).

A robot symmetric about a vertical plane through the start (the Sec. 7
robot is, about x = 0) has a symmetric map: the points on one side whose
mirror images are grid points take their images' rows and are not planned
(:class:`ReachGrid`, :mod:`planner.robot.symmetry`).

Neighbouring points warm start each other: a point's search starts from the
min-time motion of its neighbour one step nearer the start
(:func:`grid_parents`, :mod:`planner.motions.warmstart`), so the points run as a
tree of Dask tasks growing outward from the start, each after its parent;
each worker keeps its compiled programs between points.  The planner's
budgets count IPOPT iterations, so a map is the same on a busy machine.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from .casecache import case_key
from ..errors import InputError
from ..problem.problem import problem_from_dict
from ..files.bounds import MAX_LENGTH
from ..robot.symmetry import mirror_plane, reflect
from .sweep import BAD_INPUT, FEASIBLE, MAX_CASES, Case, resolve_case

#: Columns of a reach table.
COLUMNS = ("x", "y", "z", "reachable", "duration", "binding", "blocking")


def parse_plane(text: str) -> float:
    """The height of ``z=H`` (m), |H| <= :data:`planner.files.bounds.MAX_LENGTH`."""
    name, _, value = str(text).partition("=")
    try:
        z = float(value)
    except ValueError:
        z = math.nan
    if name.strip() != "z" or not abs(z) <= MAX_LENGTH:
        raise InputError(("--plane",), "must be z=HEIGHT in m, e.g. z=-1.2, with |HEIGHT| <= "
                         f"{MAX_LENGTH:g}", text)
    return z


def parse_extent(text: str, start) -> tuple:
    """``X0,X1,Y0,Y1`` (m), or ``R`` for start +- R in x and y."""
    try:
        values = [float(v) for v in str(text).split(",")]
    except ValueError:
        values = []
    if len(values) == 1 and values[0] > 0:
        r = values[0]
        values = [start[0] - r, start[0] + r, start[1] - r, start[1] + r]
    if len(values) != 4 or not all(abs(v) <= MAX_LENGTH for v in values) \
            or not (values[0] <= values[1] and values[2] <= values[3]):
        raise InputError(("--extent",), "must be X0,X1,Y0,Y1 in m with X0 <= X1 and "
                         "Y0 <= Y1, or one half-width R > 0 around the start, every "
                         f"bound within +-{MAX_LENGTH:g} m", text)
    return tuple(values)


def grid_points(extent, step: float, z: float) -> np.ndarray:
    """Grid points, y slowest then x, rounded to 1e-9 m: shape (N, 3)."""
    x0, x1, y0, y1 = extent
    if not (math.isfinite(step) and step > 0):
        raise InputError(("--step",), "must be a length > 0 in m", step)
    nx, ny = (float(np.floor((b - a) / step + 1e-9)) + 1.0 for a, b in ((x0, x1), (y0, y1)))
    if not nx * ny <= MAX_CASES:                    # also an overflow to inf
        raise InputError(("--step",), f"the grid has {nx:.3g} x {ny:.3g} = {nx * ny:.3g} "
                         f"points, over the limit of {MAX_CASES}: a larger step or a "
                         "smaller extent", step)
    nx, ny = int(nx), int(ny)
    xs, ys = x0 + step * np.arange(nx), y0 + step * np.arange(ny)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, float(z))])
    return np.round(pts, 9) + 0.0                             # no -0.0


def reach_start(problem) -> np.ndarray:
    """Where the swings start: a point-to-point motion's start, else home."""
    motion = problem.motion
    start = getattr(motion, "start", None) if motion.type == "point-to-point" else None
    return np.asarray(problem.robot.home if start is None else start, dtype=float)


def grid_cells(points, low, step: float) -> tuple:
    """The grid cells of points (x, y) on a grid of spacing ``step`` from
    ``low`` (the grid's smallest x and y, m): (cells, index), a list of
    (i, j) per point and a dict cell -> the index of its point."""
    cells = [tuple(c) for c in np.rint((np.asarray(points)[:, :2] - low) / step)
             .astype(int).tolist()]
    return cells, {c: k for k, c in enumerate(cells)}


def grid_parents(points, start, step: float) -> list:
    """The neighbour one step nearer the start of each grid point.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        A grid of spacing ``step`` (:func:`grid_points`).
    start : array_like, shape (3,)
    step : float
        m.

    Returns
    -------
    list of int or None
        For each point, the index of the one of its eight grid neighbours
        nearest the start if that one is nearer than the point itself (the
        first such in grid order on a tie), else None.
    """
    points = np.asarray(points, dtype=float)
    low = points[:, :2].min(axis=0)
    cells, index = grid_cells(points, low, step)
    dist = np.linalg.norm(points - np.asarray(start, dtype=float), axis=1)
    out = []
    for k, (i, j) in enumerate(cells):
        near = [index[c] for c in ((i + a, j + b) for b in (-1, 0, 1) for a in (-1, 0, 1))
                if c in index and index[c] != k]
        best = min(near, key=lambda n: (dist[n], n), default=None)
        out.append(best if best is not None and dist[best] < dist[k] - 1e-12 else None)
    return out


@dataclass(frozen=True)
class ReachGrid:
    """The cases of a reach map (:func:`reach_cases`).

    Attributes
    ----------
    cases : list of planner.studies.sweep.Case
        One per point, in the points' order.
    mirrors : dict
        Key of a mirrored point's case -> key of the case across the robot's
        plane of symmetry whose row it takes (:mod:`planner.robot.symmetry`); such
        a case is never run.
    normal : ndarray, shape (3,), or None
        The unit normal of that plane (through the start), None when the
        robot has none that maps the grid onto itself.
    """

    cases: list
    mirrors: dict
    normal: Optional[np.ndarray] = None

    def to_run(self, start) -> list:
        """The cases that are planned (not mirrored), nearest the start first."""
        return outward([c for c in self.cases if c.key not in self.mirrors], start)


def mirrored_points(points, normal, start, step: float) -> dict:
    """Which grid points are the mirror images of others.

    Parameters
    ----------
    points : ndarray, shape (N, 3)
        A grid of spacing ``step`` (:func:`grid_points`).
    normal : array_like, shape (3,)
        Unit normal of a vertical plane through ``start``.
    start : array_like, shape (3,)
    step : float
        m.

    Returns
    -------
    dict
        Index of a point on the negative side of the plane whose mirror image
        is a grid point -> the index of that point (on the positive side).
    """
    points = np.asarray(points, dtype=float)
    low = points[:, :2].min(axis=0)
    index = grid_cells(points, low, step)[1]
    images = reflect(points, normal, start)
    side = (points - np.asarray(start, dtype=float)) @ np.asarray(normal, dtype=float)
    out = {}
    for k, c in enumerate(grid_cells(images, low, step)[0]):
        j = index.get(c)
        if side[k] < -1e-9 * step and j is not None \
                and np.abs(points[j] - images[k]).max() <= 1e-6 * step:
            out[k] = j
    return out


def reach_cases(data: dict, start, points, step: float, symmetry: bool = True) -> ReachGrid:
    """The cases of a reach map, one per point (in the points' order).

    Each planned point is warm-started by the plan of its :func:`grid_parents`
    neighbour among the planned points (that neighbour's min-time motion
    carried onto it, or, when the neighbour is unreachable, the warm start the
    neighbour was given); its key is that of its problem and of its
    parent's key, so a map on another grid never reuses a row warm-started
    otherwise.  When the robot is symmetric about a vertical plane through
    the start that maps grid points onto grid points
    (:func:`planner.robot.symmetry.mirror_plane`), the points on one side of it
    whose images are on the grid are not planned: each takes its image's
    row (the same duration, binding and blocking constraint; the module
    docstring of :mod:`planner.robot.symmetry` gives the argument).

    Parameters
    ----------
    data : dict
        The problem mapping (its robot and output are kept, its motion
        replaced, its uncertainty set dropped).
    start : array_like, shape (3,)
    points : ndarray, shape (N, 3)
        A grid of spacing ``step`` (:func:`grid_points`).
    step : float
        m.
    symmetry : bool
        Use the robot's plane of symmetry (False: plan every point).

    Returns
    -------
    ReachGrid
        Each case's ``values`` is its point (x, y, z); ``parent`` the key of
        the case that warm-starts it, or None.
    """
    start = [float(v) for v in start]
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    base = json.loads(json.dumps({k: v for k, v in data.items() if k != "uncertainty"}))
    base["motion"] = {"type": "point-to-point", "start": start, "targets": [start],
                      "end": start, "objective": "min-time"}
    normal = mirror_plane(problem_from_dict(base).robot, start) if symmetry else None
    images = {} if normal is None else mirrored_points(points, normal, start, step)
    planned = [k for k in range(len(points)) if k not in images]
    parents = dict(zip(planned, [None if p is None else planned[p]
                                 for p in grid_parents(points[planned], start, step)]))
    out: list[Any] = [None] * len(points)          # the Case of each point, in turn
    for k in np.argsort(np.linalg.norm(points - start, axis=1), kind="stable"):
        if k in images:
            continue
        case = resolve_case(base, {"motion.targets.0": [float(v) for v in points[k]]})
        up = parents[k]
        parent = None if up is None else out[up].key
        out[k] = Case(case_key({"reach": case.data, "parent": parent}),
                      tuple(float(v) for v in points[k]), case.data, parent)
    mirrors = {}
    for k, j in images.items():
        case = resolve_case(base, {"motion.targets.0": [float(v) for v in points[k]]})
        out[k] = Case(case_key({"reach": case.data, "mirror": out[j].key}),
                      tuple(float(v) for v in points[k]), case.data)
        mirrors[out[k].key] = out[j].key
    return ReachGrid(out, mirrors, normal)


def outward(cases, start) -> list:
    """The cases sorted by the distance of their point from ``start``."""
    d = [math.dist(c.values, start) for c in cases]
    return [cases[k] for k in np.argsort(d, kind="stable")]


def reach_table(cases, rows: dict, mirrors: Optional[dict] = None) -> dict:
    """The reach table: :data:`COLUMNS` -> list, one entry per case (a
    mirrored case, a key of ``mirrors``, takes its image's row)."""
    mirrors = mirrors or {}
    picked = [rows[mirrors.get(c.key, c.key)] for c in cases]
    return {"x": [c.values[0] for c in cases], "y": [c.values[1] for c in cases],
            "z": [c.values[2] for c in cases],
            "reachable": [int(r["status"] == FEASIBLE) for r in picked],
            "duration": [r["duration"] for r in picked],
            "binding": [r["binding"] if r["status"] == FEASIBLE else "" for r in picked],
            "blocking": ["" if r["status"] == FEASIBLE else
                         BAD_INPUT if r["status"] == BAD_INPUT else r["blocking"] or r["status"]
                         for r in picked]}
