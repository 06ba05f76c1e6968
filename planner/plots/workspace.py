"""The workspace figure (:func:`plot_workspace`): the static and reachable
workspaces, plane Pi, the quadric Sigma and the interference planes."""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional

import numpy as np
from numpy.typing import ArrayLike

from ..feasibility.constraints import limit
from ..robot.interference import interference_planes
from ..robot.workspace import (constraint_quadric, default_bottom, in_reachable_workspace,
                               in_static_workspace, quadric_scale, quadric_value, workspace_box)
from .common import PAIR_COLOURS, PATH_COLOUR, PI_COLOUR, SEW_COLOUR, SEW_EDGE, finish, new_figure
from .scene import (draw_frame_points, draw_plane_pi, draw_prism, draw_triangle_top, frame_3d,
                    place_labels)

if TYPE_CHECKING:
    from ..robot.robot import Robot
    from .common import PlotOutput
    from .common import PlotPath

#: Colour of the constraint-singularity quadric Sigma and of the
#: interference planes on the workspace figure.
SIGMA_COLOUR = "#cc79a7"
INTERFERENCE_COLOUR = "#555555"


def _sphere_patch(centre, radius, keep, n=90):
    """Grid of a sphere with the points where ``keep`` is False set to NaN.

    Returns x, y, z arrays of shape (n, 2n) for ``plot_surface`` and whether
    any point was kept.
    """
    theta = np.linspace(0, np.pi, n)
    phi = np.linspace(0, 2 * np.pi, 2 * n)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    pts = centre + radius * np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph),
                                      np.cos(th)], axis=-1)
    mask = keep(pts.reshape(-1, 3)).reshape(th.shape)
    pts = np.where(mask[..., None], pts, np.nan)
    return pts[..., 0], pts[..., 1], pts[..., 2], bool(mask.any())


def _plot_bottom(robot, path_points=None) -> float:
    """Lowest z drawn: where the vertical through the A* centroid leaves
    the rho_max balls (the floor of the RW there), or
    :func:`planner.robot.workspace.default_bottom` without cable limits; lowered
    to include the path."""
    c = robot.astar.mean(axis=0)
    limits = limit(robot, "cable_length")
    if limits is not None and np.isfinite(limits[1]):
        reach = np.linalg.norm((robot.astar - c)[:, :2], axis=1)
        dz = c[2] - robot.astar[:, 2]
        depth = np.sqrt(np.clip(limits[1] ** 2 - reach ** 2, 0, None)) - dz
        bottom = c[2] - float(np.min(depth))
    else:
        bottom = default_bottom(robot)
    if path_points is not None:
        bottom = min(bottom, float(np.min(np.asarray(path_points)[:, 2])))
    return bottom


def sigma_is_plane_pi(robot: Robot) -> bool:
    """Whether Sigma is plane Pi counted twice: Q of rank one and zero on
    the A* (the special layouts of Sec. 4: det A' = k h^2, h the height
    below Pi)."""
    eig = np.sort(np.abs(np.linalg.eigvalsh(constraint_quadric(robot))))
    on_pi = np.abs(quadric_value(robot, robot.astar)).max() / quadric_scale(robot)
    return bool(eig[-2] <= 1e-9 * eig[-1] and on_pi <= 1e-9)


def draw_sigma(ax, top, robot: Robot, centre, half, bottom, z_cut, slices: int = 6, n: int = 120):
    """The quadric Sigma (det A' = 0) below plane Pi: on the 3D axes its
    horizontal sections at up to ``slices`` heights, spread over the heights
    between ``bottom`` and the highest A* where it is found (on a coarse
    search of 60 heights), and at ``z_cut`` on the top view.  Returns the
    heights of the sections drawn, in order (the top view's last), m."""

    def section(z, n=n):
        gx, gy = np.meshgrid(np.linspace(centre[0] - half, centre[0] + half, n),
                             np.linspace(centre[1] - half, centre[1] + half, n))
        q = np.c_[gx.ravel(), gy.ravel(), np.full(gx.size, z)]
        v = quadric_value(robot, q)
        v[robot.height_below_plane(q) <= 0] = np.nan             # P stays below Pi
        v = v.reshape(gx.shape)
        crosses = np.nanmin(v) < 0 < np.nanmax(v) if np.isfinite(v).any() else False
        return gx, gy, v, crosses

    heights = np.linspace(bottom, robot.astar[:, 2].max(), 60)
    found = [z for z in heights if section(z, n=40)[3]]
    picks = [found[k] for k in np.unique(np.linspace(0, len(found) - 1, slices).round()
                                         .astype(int))] if found else []
    drawn = []
    for z in picks:
        gx, gy, v, crosses = section(z)
        if crosses:
            ax.contour(gx, gy, v, levels=[0.0], zdir="z", offset=z, colors=[SIGMA_COLOUR],
                       linewidths=1.4)
            drawn.append(float(z))
    gx, gy, v, crosses = section(z_cut)
    if crosses:
        top.contour(gx, gy, v, levels=[0.0], colors=[SIGMA_COLOUR], linewidths=1.4, zorder=6)
        drawn.append(float(z_cut))
    return drawn


def plane_trace(plane, z, centre, half):
    """The segment where an interference plane cuts the horizontal plane at
    height z inside the square of half-side ``half`` about ``centre`` (x, y),
    shape (2, 3), or None."""
    normal, point = plane.normal, plane.point
    direction = np.array([-normal[1], normal[0], 0.0])
    if np.linalg.norm(direction) <= 1e-9:
        return None                                          # a horizontal plane
    direction /= np.linalg.norm(direction)
    # the point of the line nearest the centre: n . (x - point) = 0 with x_z = z
    nxy = normal[:2]
    offset = (normal @ point - normal[2] * z - nxy @ centre[:2]) / (nxy @ nxy)
    base = np.r_[centre[:2] + offset * nxy, z]
    lo, hi = -np.inf, np.inf
    for k in range(2):                                       # clip to the square
        if abs(direction[k]) > 1e-12:
            a = (centre[k] - half - base[k]) / direction[k]
            b = (centre[k] + half - base[k]) / direction[k]
            lo, hi = max(lo, min(a, b)), min(hi, max(a, b))
        elif abs(base[k] - centre[k]) > half:
            return None
    if not lo < hi:
        return None
    return np.array([base + lo * direction, base + hi * direction])


def _draw_interference(ax, top, robot, centre, half, bottom, z_cut):
    """The interference planes Omega_ik of Eq. 29 (cables i and k coplanar):
    their traces on the floor of the 3D view and on the top view's
    section.  Returns the legend text."""
    planes = interference_planes(robot)
    shown = [pl for pl in planes if pl.is_plane]
    for pl in shown:
        for axis, z, dims in ((ax, bottom, 3), (top, z_cut, 2)):
            seg = plane_trace(pl, z, centre, half)
            if seg is not None:
                axis.plot(*seg[:, :dims].T, color=INTERFERENCE_COLOUR, linewidth=0.7,
                          linestyle=(0, (5, 3)), alpha=0.8, zorder=5)
    text = f"interference planes Ω_ik (Eq. 29, cables i, k coplanar): {len(shown)} traces"
    other = len(planes) - len(shown)
    if other:
        text += f"; {other} pairs coplanar at every pose (no plane)"
    return text


def plot_workspace(robot: Robot, path: Optional[PlotPath] = None,
                   path_points: Optional[ArrayLike] = None, bottom: Optional[float] = None,
                   samples: int = 60_000, seed: int = 0) -> PlotOutput:
    """The robot's workspaces: a 3D view and a top view.

    The 3D view shows the static workspace (the prism under the A* for a
    special layout, a sampled cloud of
    :func:`planner.robot.workspace.in_static_workspace` for a general one),
    the reachable workspace's bounding spheres |p - a*_k| = rho_max, rho_min
    (one colour per A*, with cable-length limits), plane Pi, the frame exit
    points a_i, the A* and the path.  The top view shows the same from above,
    with the RW's section at the height of the path (or halfway to ``bottom``).

    Parameters
    ----------
    robot : Robot
    path : str, path-like, binary file or None
        Where to write the picture (:func:`finish`); None returns the Figure.
    path_points : array_like, shape (N, 3), optional
        A trajectory of P to draw, m.
    bottom : float, optional
        Lowest z drawn, m; default: the floor of the reachable workspace
        below the centroid of the A* (with cable-length limits), else
        :func:`planner.robot.workspace.default_bottom`; lowered to the path's
        lowest point when that is deeper.
    samples, seed : int
        Monte-Carlo samples for the SEW cloud of a general layout, their seed.

    Returns
    -------
    matplotlib.figure.Figure, pathlib.Path or file
        The Figure when ``path`` is None, else the file written (``path``
        itself when it is a file object).
    """
    astar = robot.astar
    c = astar.mean(axis=0)
    limits = limit(robot, "cable_length")
    has_rw = limits is not None and np.isfinite(limits[1])
    pp = None if path_points is None else np.asarray(path_points, dtype=float).reshape(-1, 3)
    if bottom is None:
        bottom = _plot_bottom(robot, pp)

    fig, ax, top = _workspace_axes()
    handles = [_draw_static_workspace(ax, top, robot, bottom, samples, seed)]
    if has_rw:
        handles.append(_draw_reachable_workspace(ax, robot, limits))

    span = (limits[1] if has_rw else 1.5 * robot.scale) \
        + np.max(np.linalg.norm(astar - c, axis=1))
    labels3d, labels_top = _draw_plane_points_path(ax, top, robot, span, pp, handles)
    z_cut = float(np.mean(pp[:, 2])) if pp is not None else 0.5 * (c[2] + bottom)
    if has_rw:
        _draw_reachable_section(top, robot, c, span, z_cut)
    handles += _draw_singular_sets(ax, top, robot, c, span, bottom, z_cut)
    _frame_top_view(top, c, span, z_cut, has_rw)
    _frame_workspace_view(ax, robot, bottom, span if has_rw else None, pp)
    _label_views(fig, ax, top, robot, labels3d, labels_top, handles)
    return finish(fig, path)


def _workspace_axes():
    """(the figure, its 3D view, its top view)."""
    fig = new_figure((15.0, 8.0))
    ax = fig.add_axes([0.0, 0.11, 0.58, 0.84], projection="3d")
    top = fig.add_axes([0.655, 0.19, 0.33, 0.70])
    return fig, ax, top


def _label_views(fig, ax, top, robot, labels3d, labels_top, handles):
    """The point labels placed on both views, the title and the legend."""
    place_labels(ax, labels3d)
    place_labels(top, labels_top)
    kind = "special layout" if robot.special else "general layout"
    fig.suptitle(f"Workspaces of the six-cable translational robot ({kind}): "
                 "static equilibrium, reachable, singular plane Pi", fontsize=13)
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=9.5, framealpha=0.9)


def _draw_static_workspace(ax, top, robot, bottom, samples, seed):
    """The static workspace on the 3D view and the top view: the prism under
    the A* (special layout), else a cloud of ``samples`` Monte-Carlo points
    of it inside the dotted prism.  Returns its legend handle."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    if robot.special:
        draw_prism(ax, robot, bottom)
        draw_triangle_top(top, robot)
        return Patch(facecolor=SEW_COLOUR, alpha=0.45, edgecolor=SEW_EDGE,
                     label="static workspace: vertical prism under the A*")
    lo, hi = workspace_box(robot, bottom)
    pts = lo + np.random.default_rng(seed).random((samples, 3)) * (hi - lo)
    pts = pts[in_static_workspace(robot, pts)]
    if len(pts):
        ax.scatter(*pts.T, s=1.5, color=SEW_COLOUR, alpha=0.35, depthshade=False,
                   rasterized=True)
        top.scatter(*pts[:, :2].T, s=1.0, color=SEW_COLOUR, alpha=0.3, zorder=3,
                    rasterized=True)
    draw_triangle_top(top, robot, outline=True)
    return Line2D([], [], marker="o", linestyle="", color=SEW_COLOUR,
                  label=f"static workspace (sampled: {len(pts)} points; "
                        "dotted: prism bound)")


def _draw_plane_points_path(ax, top, robot, span, pp, handles):
    """Plane Pi (a square of half-side ``span``), the frame exit points and
    the A*, and the path ``pp`` (or None) on both views, their legend
    handles appended to ``handles``.  Returns the labels of the points (3D,
    top view) for :func:`planner.plots.scene.place_labels`."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    draw_plane_pi(ax, robot, span)
    handles.append(Patch(facecolor=PI_COLOUR, alpha=0.25, edgecolor=PI_COLOUR,
                         label="plane Pi through the A* (singular: P stays below)"))
    labels = draw_frame_points(ax, robot, top)
    handles.append(Line2D([], [], marker="s", linestyle="-", color="#555555",
                          label="frame exit points a_i (one colour per parallelogram)"))
    handles.append(Line2D([], [], marker="^", linestyle="", color="black",
                          label="auxiliary points A*_ij = a_i - b_i"))
    if pp is not None:
        ax.plot(*pp.T, color=PATH_COLOUR, linewidth=2.0, zorder=8)
        top.plot(*pp[:, :2].T, color=PATH_COLOUR, linewidth=2.0, zorder=8)
        handles.append(Line2D([], [], color=PATH_COLOUR, linewidth=2.0, label="path of P"))
    return labels


def _draw_reachable_workspace(ax, robot, limits):
    """The boundary of the reachable workspace on the 3D view: the parts of
    the spheres rho = rho_max (and rho_min) about each A* that bound it.
    Returns its legend handle."""
    from matplotlib.patches import Patch
    astar = robot.astar
    lo_r, hi_r = limits
    eps = 1e-9 * hi_r

    def inside_others(q, k):
        r = np.linalg.norm(q[:, None, :] - np.delete(astar, k, axis=0)[None], axis=2)
        return (np.all((r <= hi_r + eps) & (r >= lo_r - eps), axis=1)
                & (robot.height_below_plane(q) > 0))

    for k in range(3):
        x, y, z, any_ = _sphere_patch(astar[k], hi_r, lambda q, k=k: inside_others(q, k))
        if any_:
            ax.plot_surface(x, y, z, color=PAIR_COLOURS[k], alpha=0.08, linewidth=0,
                            shade=False)
            ax.plot_wireframe(x, y, z, color=PAIR_COLOURS[k], alpha=0.30,
                              linewidth=0.4, rstride=9, cstride=9)
        if lo_r > 0:
            x, y, z, any_ = _sphere_patch(astar[k], lo_r,
                                          lambda q, k=k: inside_others(q, k), n=40)
            if any_:
                ax.plot_wireframe(x, y, z, color=PAIR_COLOURS[k], alpha=0.6,
                                  linewidth=0.5, rstride=4, cstride=4)
    return Patch(facecolor="#bbbbbb", edgecolor="#777777", alpha=0.5,
                 label=f"reachable workspace boundary: spheres about each A*, "
                       f"rho in [{lo_r:g}, {hi_r:g}] m")


def _draw_reachable_section(top, robot, c, half, z_cut):
    """The section of the reachable workspace at height ``z_cut`` on the top
    view (grey), over the square of half-side ``half`` about ``c``."""
    gx, gy = np.meshgrid(np.linspace(c[0] - half, c[0] + half, 300),
                         np.linspace(c[1] - half, c[1] + half, 300))
    grid = np.c_[gx.ravel(), gy.ravel(), np.full(gx.size, z_cut)]
    rw = in_reachable_workspace(robot, grid).reshape(gx.shape)
    if rw.any():
        top.contourf(gx, gy, rw.astype(float), levels=[0.5, 1.5], colors=["#dddddd"],
                     zorder=1)
        top.contour(gx, gy, rw.astype(float), levels=[0.5], colors=["#777777"],
                    linewidths=1.0, zorder=2)


def _draw_singular_sets(ax, top, robot, c, half, bottom, z_cut) -> list:
    """The quadric Sigma and the interference planes on both views; their
    legend handles."""
    from matplotlib.lines import Line2D
    if sigma_is_plane_pi(robot):
        sigma_text = "quadric Σ (constraint singularity): plane Π, counted twice"
    elif draw_sigma(ax, top, robot, c, half, bottom, z_cut):
        sigma_text = ("quadric Σ (constraint singularity, det A' = 0): horizontal sections "
                      "below Π")
    else:
        sigma_text = "quadric Σ (constraint singularity): no point below Π in view"
    return [Line2D([], [], color=SIGMA_COLOUR, linewidth=1.4, label=sigma_text),
            Line2D([], [], color=INTERFERENCE_COLOUR, linewidth=0.7, linestyle=(0, (5, 3)),
                   label=_draw_interference(ax, top, robot, c, half, bottom, z_cut)
                   + " on the floor and the top view")]


def _frame_top_view(top, c, half, z_cut, has_rw):
    """Limits, grid, labels and title of the workspace figure's top view."""
    top.set_xlim(c[0] - half, c[0] + half)
    top.set_ylim(c[1] - half, c[1] + half)
    top.set_aspect("equal")
    top.grid(True, alpha=0.3)
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_title(f"top view at z = {z_cut:.2f} m" + ("; grey: reachable section"
                                                       if has_rw else ""), fontsize=11)


def _frame_workspace_view(ax, robot, bottom, half, pp):
    """Limits and view of the workspace figure's 3D axes: the A*, the frame
    points, the floor, the reachable square of half-side ``half`` (None
    without one) and the path ``pp`` (or None)."""
    c = robot.astar.mean(axis=0)
    shown = [robot.astar, robot.frame, np.array([[c[0], c[1], bottom]])]
    if half is not None:
        shown.append(np.array([c - [half, half, 0], c + [half, half, 0]]))
    if pp is not None:
        shown.append(pp)
    allp = np.vstack(shown)
    lo_a, hi_a = allp.min(axis=0), allp.max(axis=0)
    lo_a[2] = min(lo_a[2], bottom)
    hi_a[2] += 0.15 * robot.scale
    frame_3d(ax, lo_a, hi_a, zoom=1.2, elev=20, azim=-60)
