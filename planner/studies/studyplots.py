"""Figures of the design studies (matplotlib, on an Agg canvas, no pyplot).

- :func:`plot_reach`: a reach map, top view, over the static workspace's
  section and the frame, in the colours of :func:`planner.plots.plot_workspace`.
- :func:`plot_sweep`: a sweep's durations against each numeric parameter.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, BinaryIO, Sequence

import math

import numpy as np

from ..plots.common import PAIR_COLOURS, SEW_COLOUR, SEW_EDGE
from ..robot.robot import PAIR_NAMES
from ..robot.workspace import in_reachable_workspace, in_static_workspace

if TYPE_CHECKING:
    from ..robot.robot import Robot

#: Colours of the blocking constraints of unreachable points, in turn.
BLOCK_COLOURS = ("#d55e00", "#cc79a7", "#e69f00", "#56b4e9", "#999999", "#000000")


def _figure(size):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=size, dpi=110)
    FigureCanvasAgg(fig)
    return fig


def plot_reach(robot: Robot, columns: dict, start: np.ndarray, fh: BinaryIO) -> None:
    """Write a PNG of a reach map (:func:`planner.studies.reach.reach_table`).

    Reachable points are squares coloured by the swing's duration,
    unreachable ones crosses coloured by what blocks them; the static
    workspace's section at the grid's height (tensions >= tau_min at rest)
    is shaded green, the reachable workspace's (cable lengths within their
    limits) bounded by a dashed line, the A* are black triangles, the frame exit points
    squares in the colour of their parallelogram, the start a star.

    Parameters
    ----------
    robot : Robot
    columns : dict
        ``x, y, z, reachable, duration, blocking`` lists.
    start : array_like, shape (3,), m
    fh : binary file
    """
    x, y = np.asarray(columns["x"], float), np.asarray(columns["y"], float)
    ok = np.asarray(columns["reachable"], bool)
    fig = _figure((8.6, 7.6))
    ax = fig.add_axes([0.09, 0.17, 0.70, 0.76])
    pad = max(0.1, 0.05 * max(np.ptp(x), np.ptp(y), 1e-9))
    lo = np.array([min(x.min(), robot.frame[:, 0].min()), min(y.min(), robot.frame[:, 1].min())])
    hi = np.array([max(x.max(), robot.frame[:, 0].max()), max(y.max(), robot.frame[:, 1].max())])
    lo, hi = lo - pad, hi + pad
    z = float(columns["z"][0]) if len(columns["z"]) else float(start[2])
    _draw_sections(ax, robot, lo, hi, z)
    size = 2200.0 / max(1.0, math.sqrt(len(x)))
    if ok.any():
        dur = np.asarray(columns["duration"], float)[ok]
        art = ax.scatter(x[ok], y[ok], c=dur, cmap="viridis", marker="s", s=size,
                         linewidths=0, zorder=2)
        bar = fig.colorbar(art, cax=fig.add_axes([0.83, 0.17, 0.025, 0.76]))
        bar.set_label("swing out and back (s)")
    blocks = [b for b in dict.fromkeys(np.asarray(columns["blocking"], object)[~ok])]
    for k, name in enumerate(blocks):
        sel = (~ok) & (np.asarray(columns["blocking"], object) == name)
        ax.scatter(x[sel], y[sel], marker="x", s=0.5 * size, linewidths=1.0, zorder=2,
                   color=BLOCK_COLOURS[k % len(BLOCK_COLOURS)],
                   label=f"unreachable: {name} ({int(sel.sum())})")
    _draw_frame_top(ax, robot)
    ax.scatter([start[0]], [start[1]], marker="*", s=160, color="white", edgecolor="black",
               zorder=6, label="start (at rest)")
    ax.set_aspect("equal")
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"reach at z = {z:g} m: {int(ok.sum())} of {len(x)} points by a rest-to-rest "
                 "swing and back\ngreen: static workspace; dashed: cable-length limits",
                 fontsize=9.5, loc="left")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.08), fontsize=8, frameon=False,
              ncol=2)
    ax.grid(True, color="0.92", lw=0.6, zorder=0)
    fig.savefig(fh, format="png")


def _draw_sections(ax, robot, lo, hi, z):
    """The sections at height ``z`` of the static workspace (shaded green,
    tensions >= tau_min at rest) and of the reachable workspace (its bound
    dashed, with cable-length limits) over the box [lo, hi] of x, y, m."""
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 240), np.linspace(lo[1], hi[1], 240))
    pts = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)])
    inside = in_static_workspace(robot, pts, robot.limits.tension[0]).reshape(gx.shape)
    if inside.any():
        ax.contourf(gx, gy, inside.astype(float), levels=[0.5, 1.5], colors=[SEW_COLOUR],
                    alpha=0.35, zorder=1)
        ax.contour(gx, gy, inside.astype(float), levels=[0.5], colors=[SEW_EDGE],
                   linewidths=1.0, zorder=1)
    if robot.limits.cable_length is not None:
        rw = in_reachable_workspace(robot, pts).reshape(gx.shape).astype(float)
        if 0 < rw.mean() < 1:
            ax.contour(gx, gy, rw, levels=[0.5], colors=["0.35"], linestyles="--",
                       linewidths=1.0, zorder=1)


def _draw_frame_top(ax, robot):
    """The frame exit points, in the colour of their parallelogram, and the
    A* (black triangles, labelled), from above."""
    for k, name in enumerate(PAIR_NAMES):
        pair = robot.frame[[2 * k, 2 * k + 1]]
        ax.plot(*pair[:, :2].T, color=PAIR_COLOURS[k], lw=1.5, zorder=4)
        ax.scatter(*pair[:, :2].T, color=PAIR_COLOURS[k], marker="s", s=30, zorder=5)
        ax.scatter(*robot.astar[k, :2], color="black", marker="^", s=45, zorder=5)
        ax.annotate(f"A*{name}", robot.astar[k, :2], xytext=(5, 5),
                    textcoords="offset points", fontsize=9, weight="bold")


def plot_sweep(columns: dict, names: Sequence[str], fh: BinaryIO) -> None:
    """Write a PNG: each feasible case's duration against each numeric
    varied parameter (one panel each, at most four; the other cases as
    crosses on the axis, coloured by status).

    Parameters
    ----------
    columns : dict
        A sweep table (:func:`planner.studies.sweep.table`).
    names : sequence of str
        The varied parameters.
    fh : binary file
    """
    numeric = [n for n in names if columns[n] and isinstance(columns[n][0], float)][:4] \
        or list(names)[:1]
    fig = _figure((4.2 * len(numeric), 3.8))
    axes = fig.subplots(1, len(numeric), squeeze=False)[0]
    status = np.asarray(columns["status"], object)
    dur = np.asarray(columns["duration"], float)
    ok = status == "feasible"
    for ax, name in zip(axes, numeric):
        values = columns[name]
        xs = np.asarray(values, float) if isinstance(values[0], float) \
            else np.unique(values, return_inverse=True)[1].astype(float)
        ax.scatter(xs[ok], dur[ok], color="#0072b2", s=18, label="feasible")
        floor = np.nanmin(dur[ok]) if ok.any() else 0.0
        for other, colour in (("infeasible", "#d55e00"), ("bad input", "#999999"),
                              ("error", "#000000")):
            sel = status == other
            if sel.any():
                ax.scatter(xs[sel], np.full(sel.sum(), floor), marker="x", color=colour,
                           s=22, label=f"{other} ({int(sel.sum())})")
        ax.set_xlabel(name)
        ax.set_ylabel("duration (s)")
        ax.grid(True, color="0.9", lw=0.6)
    axes[0].legend(fontsize=8, frameon=False)
    fig.suptitle(f"{len(status)} cases, {int(ok.sum())} feasible", fontsize=10, x=0.01,
                 ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    fig.savefig(fh, format="png")
