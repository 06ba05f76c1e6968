"""The path of P on the plan figure (:func:`planner.plots.plan.plot_plan`):
the 3D view over plane Pi and the static workspace's prism, and the top view
over the static workspace, the path dark inside it and red outside."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..robot.robot import PAIR_NAMES
from ..robot.workspace import in_static_workspace
from .common import PI_COLOUR, SEW_COLOUR, SEW_EDGE
from .scene import (draw_frame_points, draw_plane_pi, draw_prism, draw_triangle_top, frame_3d,
                    place_labels)

if TYPE_CHECKING:
    from ..robot.robot import Robot
    from matplotlib.axes import Axes
    from mpl_toolkits.mplot3d import Axes3D

#: Most points of the 3D path drawn (every change in or out of the SEW kept).
PATH_POINTS = 4000
INSIDE_COLOUR = "#333333"
OUTSIDE_COLOUR = "#d62728"


def _points_offset(direction, size):
    """An offset of ``size`` typographic points along a 2D ``direction``."""
    norm = np.linalg.norm(direction)
    if norm == 0:
        return (0.0, size)
    return (float(size * direction[0] / norm), float(size * direction[1] / norm))


def draw_path(ax: Axes | Axes3D, p: np.ndarray, outside: np.ndarray, zorder: float,
              dims: int = 3) -> None:
    """The path of P: dark where P is inside the SEW, red and thicker where
    it is outside (on a 3D axes, or its x, y on a 2D one with ``dims=2``).
    Long paths are thinned to :data:`PATH_POINTS`, keeping every switch in
    or out, and a thinned-away stretch with an outside sample stays red."""
    n = len(p)
    step = max(1, n // PATH_POINTS)
    keep = np.zeros(n, dtype=bool)
    keep[::step] = True
    keep[-1] = True
    switch = np.flatnonzero(np.diff(outside.astype(np.int8)))
    keep[switch] = keep[np.minimum(switch + 1, n - 1)] = True
    idx = np.flatnonzero(keep)
    q, out = p[idx], outside[idx]
    # A bin thinned away that held an outside sample marks its segment outside.
    counts = np.add.reduceat(outside.astype(np.int64), idx) if n else np.zeros(0)
    out = out | (counts > 0)
    # A segment with an outside end is red: both ends of it go on the red line.
    red = out | np.r_[False, out[:-1]] | np.r_[out[1:], False]
    inner = np.where((~out)[:, None], q, np.nan)[:, :dims]
    outer = np.where(red[:, None], q, np.nan)[:, :dims]
    ax.plot(*inner.T, color=INSIDE_COLOUR, linewidth=1.8, zorder=zorder)
    ax.plot(*outer.T, color=OUTSIDE_COLOUR, linewidth=2.6, zorder=zorder + 1)


def draw_path_view(ax: Axes3D, robot: Robot, p: np.ndarray, outside: np.ndarray) -> None:
    """The 3D view of the plan figure: plane Pi, the prism, the path's
    shadow, the frame points, the path (red outside the static workspace),
    start and end, and the caption of the path's colours."""
    n, astar, frame = len(p), robot.astar, robot.frame
    c = astar.mean(axis=0)
    extent = max(robot.scale, float(np.ptp(p, axis=0).max()) if n > 1 else 0.0)
    bottom = float(min(p[:, 2].min(), astar[:, 2].min())) - 0.2 * extent
    reach = np.abs(np.vstack([p, frame])[:, :2] - c[:2]).max()
    square = draw_plane_pi(ax, robot, 1.05 * reach, zorder=1)
    draw_prism(ax, robot, bottom, outline=not robot.special, zorder=2)
    shadow = np.c_[p[::max(1, n // PATH_POINTS), :2],
                   np.full(len(p[::max(1, n // PATH_POINTS)]), bottom)]
    ax.plot(*shadow.T, color="#aaaaaa", linewidth=1.0, zorder=3)
    labels3d, _ = draw_frame_points(ax, robot, zorder=4)
    draw_path(ax, p, outside, zorder=8)
    _mark_ends(ax, p, extent)
    ax.text(*square[1], "plane Π ", color=PI_COLOUR, fontsize=10, weight="bold",
            ha="right", va="bottom", zorder=11)
    sew_text = "static workspace\n(prism under A*)" if robot.special else \
        "prism under A*: outer\nbound of the static ws."
    far = astar[np.argmin(astar[:, 1])]
    ax.text(far[0], far[1], bottom, sew_text, color=SEW_EDGE, fontsize=9, ha="center",
            va="top", zorder=11)
    shown = np.vstack([p, frame, astar, square, [[c[0], c[1], bottom]]])
    lo_a, hi_a = shown.min(axis=0), shown.max(axis=0)
    hi_a[2] += 0.12 * extent
    pad = 0.04 * (hi_a - lo_a).max()
    lo_a, hi_a = lo_a - pad, hi_a + pad
    frame_3d(ax, lo_a, hi_a, zoom=1.0, elev=22, azim=-62)
    place_labels(ax, labels3d)
    fig = ax.figure
    fig.text(0.23, 0.885, "path of P", ha="center", fontsize=12, weight="bold")
    fig.text(0.23, 0.862, "— dark: inside the static workspace", ha="center",
             color=INSIDE_COLOUR, fontsize=10)
    frac_out = float(np.mean(outside))
    fig.text(0.23, 0.84, f"— red: outside it ({100 * frac_out:.0f} % of the time)",
             ha="center", color=OUTSIDE_COLOUR, fontsize=10, weight="bold")


def _mark_ends(ax, p, extent):
    """The start (green dot) and the end (white square) of the path on the 3D
    view, each with a raised label ("start = end" when they meet)."""
    ax.scatter(*p[0], s=90, color="#2ca02c", edgecolor="black", zorder=10, depthshade=False)
    ax.scatter(*p[-1], s=90, marker="s", color="white", edgecolor="black", zorder=10,
               depthshade=False)
    same = np.linalg.norm(p[-1] - p[0]) < 0.05 * extent
    lift = np.array([0.0, 0.0, 0.1 * extent])
    ax.plot(*np.array([p[0], p[0] + 0.85 * lift]).T, color="#1a6b1a", linewidth=0.8,
            zorder=10)
    ax.text(*(p[0] + lift), "start" + (" = end" if same else ""), fontsize=10,
            weight="bold", color="#1a6b1a", ha="center", va="bottom", zorder=11)
    if not same:
        if np.linalg.norm(p[-1] - p[0]) < 0.3 * extent:     # keep the labels apart
            lift = 2.2 * lift
        ax.plot(*np.array([p[-1], p[-1] + 0.9 * lift]).T, color="black", linewidth=0.8,
                zorder=10)
        ax.text(*(p[-1] + lift), "end", fontsize=10, weight="bold", ha="center",
                va="bottom", zorder=11)


def draw_top_view(top: Axes, robot: Robot, p: np.ndarray, outside: np.ndarray) -> None:
    """Top view of the path over the static workspace, zoomed on the path
    and the A*: the filled triangle (special layout) or the section of the
    SEW at the path's mean height inside the dotted triangle (general)."""
    astar = robot.astar
    box = np.vstack([p[:, :2], astar[:, :2]])
    lo, hi = box.min(axis=0), box.max(axis=0)
    half = 0.62 * (hi - lo).max() + 1e-9
    mid = 0.5 * (lo + hi)
    if robot.special:
        draw_triangle_top(top, robot)
        caption = "top view: static workspace = triangle"
    else:
        z_cut = float(np.mean(p[:, 2]))
        gx, gy = np.meshgrid(np.linspace(mid[0] - half, mid[0] + half, 160),
                             np.linspace(mid[1] - half, mid[1] + half, 160))
        grid = np.c_[gx.ravel(), gy.ravel(), np.full(gx.size, z_cut)]
        sew = in_static_workspace(robot, grid).reshape(gx.shape).astype(float)
        if sew.any():
            top.contourf(gx, gy, sew, levels=[0.5, 1.5], colors=[SEW_COLOUR], alpha=0.45,
                         zorder=2)
        draw_triangle_top(top, robot, outline=True)
        caption = f"top view: static workspace at z = {z_cut:.2f} m"
    draw_path(top, p, outside, zorder=8, dims=2)
    top.scatter(p[0, 0], p[0, 1], s=60, color="#2ca02c", edgecolor="black", zorder=10)
    top.scatter(p[-1, 0], p[-1, 1], s=60, marker="s", color="white", edgecolor="black",
                zorder=10)
    top.scatter(astar[:, 0], astar[:, 1], color="black", s=35, marker="^", zorder=9)
    c = astar.mean(axis=0)
    for k, name in enumerate(PAIR_NAMES):
        dx, dy = _points_offset((astar[k] - c)[:2], 7)
        top.annotate(f"A*{name}", tuple(astar[k, :2]), xytext=(dx, dy), textcoords="offset points",
                     fontsize=8, weight="bold", zorder=11,
                     ha="left" if dx > 3 else "right" if dx < -3 else "center",
                     va="bottom" if dy > 3 else "top" if dy < -3 else "center")
    top.set_xlim(mid[0] - half, mid[0] + half)
    top.set_ylim(mid[1] - half, mid[1] + half)
    top.set_aspect("equal")
    top.grid(True, alpha=0.3)
    top.tick_params(labelsize=8)
    top.set_xlabel("x [m]", fontsize=9)
    top.set_ylabel("y [m]", fontsize=9)
    top.set_title(caption, fontsize=9, loc="left")
