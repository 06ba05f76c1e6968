"""Figures (matplotlib, imported only when a plot is asked for).

Every plot function of the package takes ``path=None`` and returns the
matplotlib Figure when no path is given (a notebook shows it), or writes
the picture to ``path`` and returns the file written (:func:`finish`).

- :func:`plot_workspace`: the static and reachable workspaces, plane Pi.
- :func:`plot_plan`: a planned motion: its path against the static
  workspace, the cable tensions, the winches and every constraint margin
  (:func:`plan_margins` gives the margin curves it draws).

No function here touches pyplot or the global backend: figures are built on
an Agg canvas directly, so plotting works headless and never changes the
backend of a caller who uses pyplot interactively.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .constraints import CATALOGUE, CONSTRAINTS, limit
from .robot import PAIR_NAMES

#: Colours of the three pairs 12, 34, 56 (colour-blind safe).
PAIR_COLOURS = ("#d55e00", "#009e73", "#0072b2")
SEW_COLOUR = "#2ca02c"
SEW_EDGE = "#1b6e1b"
PI_COLOUR = "#9467bd"
PATH_COLOUR = "#e377c2"


def _frame_3d(ax, lo, hi, zoom, elev, azim):
    """Limits, true aspect ratio, axis labels and view of a 3D axes; lo, hi (3,) m."""
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(np.maximum(hi - lo, 1e-9), zoom=zoom)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=elev, azim=azim)


def new_figure(size, dpi: float = 110):
    """A matplotlib Figure on its own Agg canvas: never registered with
    pyplot, so a script's pyplot state and backend are left alone; a
    notebook shows it when it is the value of a cell.

    Parameters
    ----------
    size : (float, float)
        Width and height, inches.
    dpi : float
        Dots per inch of the canvas (and of a PNG written from it).
    """
    from matplotlib.figure import Figure
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    import mpl_toolkits.mplot3d  # noqa: F401  (registers the 3d projection)
    fig = Figure(figsize=size, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def finish(fig, path=None):
    """What every plot function of the package returns.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str, path-like, binary file or None
        None: ``fig`` is returned (to show in a notebook, or to change and
        save).  A file name: the figure is written there, its folder made
        and the format taken from the suffix (``.png``, ``.pdf``, ``.svg``,
        ...).  A binary file object: a PNG is written into it.

    Returns
    -------
    Figure, pathlib.Path or file
        ``fig`` without a path, else the file written (``path`` itself for
        a file object).
    """
    if path is None:
        return fig
    if hasattr(path, "write"):
        fig.savefig(path, format="png")
        return path
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    return out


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
    :func:`planner.workspace.default_bottom` without cable limits; lowered
    to include the path."""
    from .workspace import default_bottom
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


def _label_offsets(robot):
    """Offsets of the a_i labels: outward from the A* centre and apart along
    each pair, so exit points of different pairs that sit close together
    stay legible.  Shape (6, 3), m."""
    c = robot.astar.mean(axis=0)
    off = np.zeros((6, 3))
    for m in range(6):
        other = m + 1 if m % 2 == 0 else m - 1
        out = robot.frame[m] - c
        along = robot.frame[m] - robot.frame[other]
        out[2] = along[2] = 0.0
        off[m] = (0.10 * out / max(np.linalg.norm(out), 1e-12)
                  + 0.10 * along / max(np.linalg.norm(along), 1e-12))
    return off * max(robot.scale, np.ptp(robot.frame[:, :2], axis=0).max() / 2)


def _points_offset(direction, size):
    """An offset of ``size`` typographic points along a 2D ``direction``."""
    norm = np.linalg.norm(direction)
    if norm == 0:
        return (0.0, size)
    return (float(size * direction[0] / norm), float(size * direction[1] / norm))


# ------------------------------------------- pieces shared by the 3D figures
def _draw_prism(ax, robot, bottom, outline=False, zorder=None):
    """The prism under triangle A*_12 A*_34 A*_56 down to z = ``bottom``.

    Filled translucent green (the SEW of a special layout), or with
    ``outline`` only its dotted edges (the outer bound of a general SEW).
    ``zorder`` matters only on axes with ``computed_zorder`` off.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    astar = robot.astar
    base = astar.copy()
    base[:, 2] = bottom
    z = {} if zorder is None else {"zorder": zorder}
    if not outline:
        faces = [astar, base] + [np.array([astar[k], astar[(k + 1) % 3],
                                           base[(k + 1) % 3], base[k]]) for k in range(3)]
        ax.add_collection3d(Poly3DCollection(faces, facecolor=SEW_COLOUR, alpha=0.30,
                                             edgecolor=SEW_EDGE, linewidth=1.0, **z))
        return
    for ring in (astar, base):
        ax.plot(*np.vstack([ring, ring[:1]]).T, color=SEW_EDGE, linestyle=":",
                linewidth=1.3, **z)
    for k in range(3):
        ax.plot(*np.array([astar[k], base[k]]).T, color=SEW_EDGE, linestyle=":",
                linewidth=1.3, **z)


def _draw_triangle_top(top, robot, outline=False):
    """Triangle A*_12 A*_34 A*_56 on a top view: filled (special SEW) or dotted."""
    from matplotlib.patches import Polygon
    if outline:
        top.add_patch(Polygon(robot.astar[:, :2], closed=True, fill=False,
                              edgecolor=SEW_EDGE, linestyle=":", zorder=3))
    else:
        top.add_patch(Polygon(robot.astar[:, :2], closed=True, facecolor=SEW_COLOUR,
                              alpha=0.45, edgecolor=SEW_EDGE, zorder=3))


def _draw_plane_pi(ax, robot, span, zorder=None):
    """Plane Pi as a translucent square of half-side ``span`` (m) about the A*
    centroid, and the triangle A*_12 A*_34 A*_56 on it.

    Returns
    -------
    ndarray, shape (4, 3)
        The corners of the square drawn, m.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection
    c = robot.astar.mean(axis=0)
    e1 = np.cross(robot.plane_normal, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(robot.plane_normal, e1)
    square = np.array([c + span * (sx * e1 + sy * e2)
                       for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    z = {} if zorder is None else {"zorder": zorder}
    ax.add_collection3d(Poly3DCollection([square], facecolor=PI_COLOUR, alpha=0.10,
                                         edgecolor=PI_COLOUR, linewidth=0.8,
                                         linestyle="--", **z))
    ax.plot(*np.vstack([robot.astar, robot.astar[:1]]).T, color=PI_COLOUR, linewidth=1.5,
            **z)
    return square


def _draw_frame_points(ax, robot, top=None, zorder=4):
    """Frame exit points a_i (squares, one colour per parallelogram, the two
    of a pair joined) and the A* (black triangles) on a 3D axes and
    optionally on a top view.

    Returns
    -------
    list
        Their labels, for :func:`_place_labels` once the view is final:
        (point (3,), preferred direction (3,), text, colour).
    """
    astar, frame = robot.astar, robot.frame
    labels = []
    c = astar.mean(axis=0)
    offs = _label_offsets(robot)
    views = ((ax, 3),) if top is None else ((ax, 3), (top, 2))
    for k, name in enumerate(PAIR_NAMES):
        i, j = 2 * k, 2 * k + 1
        col = PAIR_COLOURS[k]
        for axis, dims in views:
            axis.plot(*np.array([frame[i], frame[j]])[:, :dims].T, color=col, linewidth=1.5,
                      zorder=zorder)
            axis.scatter(*frame[[i, j]][:, :dims].T, color=col, s=30, marker="s",
                         zorder=zorder + 1, **({"depthshade": False} if dims == 3 else {}))
            axis.scatter(*astar[k][:dims], color="black", s=45, marker="^", zorder=zorder + 2,
                         **({"depthshade": False} if dims == 3 else {}))
        labels += [(frame[m], offs[m], f"a{m + 1}", col) for m in (i, j)]
        # The A*: above them in 3D; outward from their centroid on a top view.
        labels.append((astar[k], np.array([0.0, 0.0, 1.0]), f"A*{name}", "black"))
    return labels, [(p[:2], d[:2] if d[2] == 0 else (p - c)[:2], text, col)
                    for p, d, text, col in labels]


def _place_labels(ax, labels, fontsize=10, radius=10.0):
    """Label points of a 2D or 3D axes so that no two labels (nor a label
    and another labelled point, nor a text already on the axes) overlap on
    the picture.  Call once the limits and the view are final.

    Each label goes ``radius`` points from its point, in the first of 16
    directions around it (tried from the one closest to its preferred
    direction on the screen) where its box is free; when none is, where it
    overlaps least.  On a 3D axes the labels are 2D annotations at the
    points' projections: right for this view (a figure that is rotated
    interactively keeps them where they were drawn).

    Parameters
    ----------
    labels : list of (point (3,) or (2,), direction (3,) or (2,), text, colour)
    """
    from matplotlib.text import Text
    if not labels:
        return
    fig = ax.figure
    renderer = fig.canvas.get_renderer()
    pts = np.array([lab[0] for lab in labels], dtype=float)
    dirs = np.array([lab[1] for lab in labels], dtype=float)
    dirs /= np.maximum(np.linalg.norm(dirs, axis=1, keepdims=True), 1e-12)
    ends = pts + 1e-3 * max(float(np.ptp(pts, axis=0).max()), 1e-9) * dirs
    xy, xy_end = _screen(ax, pts), _screen(ax, ends)
    anchor = ax.transData.transform(xy)
    toward = ax.transData.transform(xy_end) - anchor
    px = fig.dpi / 72.0
    taken = [np.r_[a - 4 * px, a + 4 * px] for a in anchor]            # the markers
    for t in ax.texts:
        box = _text_box(t, renderer)
        taken.append(np.array([box.x0, box.y0, box.x1, box.y1]))
    angles = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
    for k, (_, _, text, colour) in enumerate(labels):
        box = Text(0, 0, text, fontsize=fontsize, weight="bold",
                   figure=fig).get_window_extent(renderer)
        half = np.array([box.width, box.height]) / 2
        start = np.arctan2(toward[k, 1], toward[k, 0]) if np.any(toward[k]) else np.pi / 2
        order = np.argsort(np.abs(np.angle(np.exp(1j * (angles - start)))))
        best, best_cost = None, np.inf
        for a in angles[order]:
            d = np.array([np.cos(a), np.sin(a)])
            # the box's centre far enough out along d that its edge is radius away
            reach = radius * px + min(half[0] / max(abs(d[0]), 1e-9),
                                      half[1] / max(abs(d[1]), 1e-9))
            centre = anchor[k] + reach * d
            rect = np.r_[centre - half, centre + half]
            cost = sum(_overlap(rect, other) for j, other in enumerate(taken) if j != k)
            if cost < best_cost:
                best, best_cost = (centre, rect), cost
            if cost == 0:
                break
        centre, rect = best
        taken.append(rect)
        ax.annotate(text, tuple(xy[k]), xytext=tuple((centre - anchor[k]) / px),
                    textcoords="offset points", ha="center", va="center", fontsize=fontsize,
                    weight="bold", color=colour, annotation_clip=False, zorder=12)


def _screen(ax, points):
    """The data coordinates (N, 2) the points (N, 3) of a 3D axes are drawn
    at (its projection), or the points (N, 2) of a 2D axes."""
    if not hasattr(ax, "get_proj"):
        return points[:, :2]
    from mpl_toolkits.mplot3d import proj3d
    x, y, _ = proj3d.proj_transform(*points.T, ax.get_proj())
    return np.c_[x, y]


def _text_box(t, renderer):
    """The box of a text's words, pixels (a 3D text where the view puts it;
    an annotation without its leader)."""
    from matplotlib.text import Text
    if not hasattr(t, "_z"):
        if hasattr(t, "update_positions"):         # an annotation: where it will be drawn
            t.update_positions(renderer)
        return Text.get_window_extent(t, renderer)
    x, y = _screen(t.axes, np.array([[t._x, t._y, t._z]]))[0]
    saved = (t._x, t._y)
    t._x, t._y = x, y
    try:
        return Text.get_window_extent(t, renderer)
    finally:
        t._x, t._y = saved


def _overlap(a, b) -> float:
    """Area shared by two boxes (x0, y0, x1, y1), pixels^2."""
    dx = min(a[2], b[2]) - max(a[0], b[0])
    dy = min(a[3], b[3]) - max(a[1], b[1])
    return float(dx * dy) if dx > 0 and dy > 0 else 0.0


def draw_scene(ax, robot, points):
    """The static scene of a 3D view of the robot around a set of positions:
    plane Pi, the static workspace (the prism under the A*, dotted for a
    general layout, where it only bounds the static workspace), the frame
    exit points a_i and the A*, labelled, framed and viewed like
    :func:`plot_plan` (the animation draws the moving parts over it).

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.Axes3D
        Made with ``computed_zorder=False``.
    robot : Robot
    points : array_like, shape (N, 3)
        Positions of P the view must hold, m (the platform around them
        is added).

    Returns
    -------
    float
        The floor z of the view, m.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    astar, frame = robot.astar, robot.frame
    c = astar.mean(axis=0)
    extent = max(robot.scale, float(np.ptp(p, axis=0).max()))
    body = (p[:, None, :] + robot.platform[None]).reshape(-1, 3)
    bottom = float(min(body[:, 2].min(), astar[:, 2].min())) - 0.2 * extent
    reach = np.abs(np.vstack([body, frame])[:, :2] - c[:2]).max()
    square = _draw_plane_pi(ax, robot, 1.05 * reach, zorder=1)
    _draw_prism(ax, robot, bottom, outline=not robot.special, zorder=2)
    labels, _ = _draw_frame_points(ax, robot, zorder=4)
    shown = np.vstack([body, frame, astar, square, [[c[0], c[1], bottom]]])
    lo, hi = shown.min(axis=0), shown.max(axis=0)
    pad = 0.04 * (hi - lo).max()
    _frame_3d(ax, lo - pad, hi + pad, zoom=1.0, elev=22, azim=-62)
    _place_labels(ax, labels, fontsize=9)
    return bottom


#: Colour of the constraint-singularity quadric Sigma and of the
#: interference planes on the workspace figure.
SIGMA_COLOUR = "#cc79a7"
INTERFERENCE_COLOUR = "#555555"


def _sigma_is_plane_pi(robot) -> bool:
    """Whether Sigma is plane Pi counted twice: Q of rank one and zero on
    the A* (the special layouts of Sec. 4: det A' = k h^2, h the height
    below Pi)."""
    from .workspace import constraint_quadric, quadric_scale, quadric_value
    eig = np.sort(np.abs(np.linalg.eigvalsh(constraint_quadric(robot))))
    on_pi = np.abs(quadric_value(robot, robot.astar)).max() / quadric_scale(robot)
    return bool(eig[-2] <= 1e-9 * eig[-1] and on_pi <= 1e-9)


def _draw_sigma(ax, top, robot, centre, half, bottom, z_cut, slices=6, n=120):
    """The quadric Sigma (det A' = 0) below plane Pi: on the 3D axes its
    horizontal sections at up to ``slices`` heights, spread over the heights
    between ``bottom`` and the highest A* where it is found (on a coarse
    search of 60 heights), and at ``z_cut`` on the top view.  Returns the
    heights of the sections drawn, in order (the top view's last), m."""
    from .workspace import quadric_value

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


def _plane_trace(plane, z, centre, half):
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
    from .workspace import interference_planes
    planes = interference_planes(robot)
    shown = [pl for pl in planes if pl.is_plane]
    for pl in shown:
        for axis, z, dims in ((ax, bottom, 3), (top, z_cut, 2)):
            seg = _plane_trace(pl, z, centre, half)
            if seg is not None:
                axis.plot(*seg[:, :dims].T, color=INTERFERENCE_COLOUR, linewidth=0.7,
                          linestyle=(0, (5, 3)), alpha=0.8, zorder=5)
    text = f"interference planes Ω_ik (Eq. 29, cables i, k coplanar): {len(shown)} traces"
    other = len(planes) - len(shown)
    if other:
        text += f"; {other} pairs coplanar at every pose (no plane)"
    return text


def plot_workspace(robot, path=None, path_points=None, bottom=None, samples: int = 60_000,
                   seed: int = 0):
    """The robot's workspaces: a 3D view and a top view.

    The 3D view shows the static workspace (the prism under A*_12 A*_34
    A*_56 for a special layout, a sampled point cloud of
    :func:`planner.workspace.in_static_workspace` for a general one), the
    boundary of the reachable workspace (the parts of the spheres
    |p - a*_k| = rho_max and rho_min that bound it, one colour per A*, when
    the robot has cable-length limits), plane Pi as a translucent patch,
    the frame exit points a_i and the A* labelled, and the path.  The top
    view shows the same from above, with the horizontal section of the RW
    at the height of the path (or halfway down to ``bottom``).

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
        :func:`planner.workspace.default_bottom`; lowered to the path's
        lowest point when that is deeper.
    samples : int
        Monte-Carlo samples for the SEW cloud of a general layout.
    seed : int
        Seed of those samples.

    Returns
    -------
    matplotlib.figure.Figure, pathlib.Path or file
        The Figure when ``path`` is None, else the file written (``path``
        itself when it is a file object).
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from .workspace import in_reachable_workspace, in_static_workspace, workspace_box

    astar, frame = robot.astar, robot.frame
    c = astar.mean(axis=0)
    limits = limit(robot, "cable_length")
    has_rw = limits is not None and np.isfinite(limits[1])
    pp = None if path_points is None else np.asarray(path_points, dtype=float).reshape(-1, 3)
    if bottom is None:
        bottom = _plot_bottom(robot, pp)

    fig = new_figure((15.0, 8.0))
    ax = fig.add_axes([0.0, 0.11, 0.58, 0.84], projection="3d")
    top = fig.add_axes([0.655, 0.19, 0.33, 0.70])
    handles = []

    # ----------------------------------------------------- static workspace
    if robot.special:
        _draw_prism(ax, robot, bottom)
        _draw_triangle_top(top, robot)
        handles.append(Patch(facecolor=SEW_COLOUR, alpha=0.45, edgecolor=SEW_EDGE,
                             label="static workspace: vertical prism under the A*"))
    else:
        lo, hi = workspace_box(robot, bottom)
        pts = lo + np.random.default_rng(seed).random((samples, 3)) * (hi - lo)
        pts = pts[in_static_workspace(robot, pts)]
        if len(pts):
            ax.scatter(*pts.T, s=1.5, color=SEW_COLOUR, alpha=0.35, depthshade=False,
                       rasterized=True)
            top.scatter(*pts[:, :2].T, s=1.0, color=SEW_COLOUR, alpha=0.3, zorder=3,
                        rasterized=True)
        _draw_triangle_top(top, robot, outline=True)
        handles.append(Line2D([], [], marker="o", linestyle="", color=SEW_COLOUR,
                              label=f"static workspace (sampled: {len(pts)} points; "
                                    "dotted: prism bound)"))

    # --------------------------------------------------- reachable workspace
    if has_rw:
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
        handles.append(Patch(facecolor="#bbbbbb", edgecolor="#777777", alpha=0.5,
                             label=f"reachable workspace boundary: spheres about each A*, "
                                   f"rho in [{lo_r:g}, {hi_r:g}] m"))

    # --------------------------------------------------------------- plane Pi
    span = (hi_r if has_rw else 1.5 * robot.scale) + np.max(np.linalg.norm(astar - c, axis=1))
    _draw_plane_pi(ax, robot, span)
    handles.append(Patch(facecolor=PI_COLOUR, alpha=0.25, edgecolor=PI_COLOUR,
                         label="plane Pi through the A* (singular: P stays below)"))

    # ------------------------------------------------- frame points and A*
    labels3d, labels_top = _draw_frame_points(ax, robot, top)
    handles.append(Line2D([], [], marker="s", linestyle="-", color="#555555",
                          label="frame exit points a_i (one colour per parallelogram)"))
    handles.append(Line2D([], [], marker="^", linestyle="", color="black",
                          label="auxiliary points A*_ij = a_i - b_i"))

    # ------------------------------------------------------------------ path
    if pp is not None:
        ax.plot(*pp.T, color=PATH_COLOUR, linewidth=2.0, zorder=8)
        top.plot(*pp[:, :2].T, color=PATH_COLOUR, linewidth=2.0, zorder=8)
        handles.append(Line2D([], [], color=PATH_COLOUR, linewidth=2.0, label="path of P"))

    # ------------------------------------------------ top view: RW section
    z_cut = float(np.mean(pp[:, 2])) if pp is not None else 0.5 * (c[2] + bottom)
    half = span
    gx, gy = np.meshgrid(np.linspace(c[0] - half, c[0] + half, 300),
                         np.linspace(c[1] - half, c[1] + half, 300))
    if has_rw:
        grid = np.c_[gx.ravel(), gy.ravel(), np.full(gx.size, z_cut)]
        rw = in_reachable_workspace(robot, grid).reshape(gx.shape)
        if rw.any():
            top.contourf(gx, gy, rw.astype(float), levels=[0.5, 1.5], colors=["#dddddd"],
                         zorder=1)
            top.contour(gx, gy, rw.astype(float), levels=[0.5], colors=["#777777"],
                        linewidths=1.0, zorder=2)
    # ------------------------------- quadric Sigma and interference planes
    if _sigma_is_plane_pi(robot):
        sigma_text = "quadric Σ (constraint singularity): plane Π, counted twice"
    elif _draw_sigma(ax, top, robot, c, half, bottom, z_cut):
        sigma_text = ("quadric Σ (constraint singularity, det A' = 0): horizontal sections "
                      "below Π")
    else:
        sigma_text = "quadric Σ (constraint singularity): no point below Π in view"
    handles.append(Line2D([], [], color=SIGMA_COLOUR, linewidth=1.4, label=sigma_text))
    handles.append(Line2D([], [], color=INTERFERENCE_COLOUR, linewidth=0.7,
                          linestyle=(0, (5, 3)),
                          label=_draw_interference(ax, top, robot, c, half, bottom, z_cut)
                          + " on the floor and the top view"))
    top.set_xlim(c[0] - half, c[0] + half)
    top.set_ylim(c[1] - half, c[1] + half)
    top.set_aspect("equal")
    top.grid(True, alpha=0.3)
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_title(f"top view at z = {z_cut:.2f} m" + ("; grey: reachable section"
                                                       if has_rw else ""), fontsize=11)

    # -------------------------------------------------- 3D framing, labels
    shown = [astar, frame, np.array([[c[0], c[1], bottom]])]
    if has_rw:
        shown.append(np.array([c - [half, half, 0], c + [half, half, 0]]))
    if pp is not None:
        shown.append(pp)
    allp = np.vstack(shown)
    lo_a, hi_a = allp.min(axis=0), allp.max(axis=0)
    lo_a[2] = min(lo_a[2], bottom)
    hi_a[2] += 0.15 * robot.scale
    _frame_3d(ax, lo_a, hi_a, zoom=1.2, elev=20, azim=-60)
    _place_labels(ax, labels3d)
    _place_labels(top, labels_top)
    kind = "special layout" if robot.special else "general layout"
    fig.suptitle(f"Workspaces of the six-cable translational robot ({kind}): "
                 "static equilibrium, reachable, singular plane Pi", fontsize=13)
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=9.5, framealpha=0.9)
    return finish(fig, path)


# ===================================================================== plans
#: Most points drawn per curve of :func:`plot_plan`; longer series are
#: reduced per bin of consecutive samples (minimum and maximum for the
#: signals, minimum for the margins), so no peak and no violation is lost.
PLAN_POINTS = 2000
#: Most points of the 3D path drawn (every change in or out of the SEW kept).
PATH_POINTS = 4000
INSIDE_COLOUR = "#333333"
OUTSIDE_COLOUR = "#d62728"
VIOLATION_COLOUR = "#d62728"
#: One colour per constraint of :mod:`planner.verify` in the margin panel.
CONSTRAINT_COLOURS = {
    "tension": "#d62728", "tension_ratio": "#ff7f0e", "cable_length": "#8c564b",
    "singularity_plane": "#9467bd", "constraint_singularity": "#e377c2",
    "interference": "#7f7f7f", "winch_speed": "#1f77b4", "winch_acceleration": "#17becf",
    "winch_jerk": "#8c8c00"}


@dataclass(frozen=True)
class MarginCurve:
    """One constraint's margin as :func:`plot_plan` draws it.

    Attributes
    ----------
    name : str
        Constraint name, as in :class:`planner.verify.Report`.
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


def _bin_size(n: int, points: int) -> int:
    return max(1, -(-n // max(1, int(points))))


def _bin_argmin(y, size: int) -> np.ndarray:
    """Index of the smallest entry of each bin of ``size`` consecutive
    entries of ``y`` (N,); NaN counts as -inf."""
    y = np.where(np.isnan(y), -np.inf, y)
    if size <= 1:
        return np.arange(len(y))
    nb = -(-len(y) // size)
    padded = np.concatenate([y, np.full(nb * size - len(y), np.inf)]).reshape(nb, size)
    return np.arange(nb) * size + np.argmin(padded, axis=1)


def _envelope(y, size: int) -> np.ndarray:
    """Indices that keep each bin's smallest and largest entry, in order."""
    if size <= 1:
        return np.arange(len(y))
    lo = _bin_argmin(y, size)
    hi = _bin_argmin(-y, size)
    return np.unique(np.concatenate([lo, hi]))


def _margin_scales(robot) -> dict:
    """name -> (scale, text): the divisor of each margin in the margin panel
    (``plot_scale`` of each checked constraint of :mod:`planner.constraints`).

    A two-sided limit is divided by half its range (1 in the middle of
    the range, 0 at a limit); a winch limit by the limit (1 at rest); a
    distance without a natural range by L, the size of the A* triangle.
    """
    return {c.name: c.plot_scale(robot) for c in CATALOGUE if c.limit(robot) is not None}


def _samples_arrays(samples):
    t = np.asarray(samples.t, dtype=float).reshape(-1)
    p = np.asarray(samples.p, dtype=float).reshape(-1, 3)
    v = np.asarray(samples.v, dtype=float).reshape(-1, 3)
    a = np.asarray(samples.a, dtype=float).reshape(-1, 3)
    j = getattr(samples, "j", None)
    j = None if j is None else np.asarray(j, dtype=float).reshape(-1, 3)
    return t, p, v, a, j


def plan_margins(robot, samples, points: int = PLAN_POINTS) -> dict:
    """The normalised margin curves that :func:`plot_plan` draws.

    For every constraint of :func:`planner.verify.margins` (with velocity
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
    samples : planner.trajectory.Samples
        N samples: t (N,) s, p, v, a (and j) (N, 3).
    points : int
        Most values per curve.

    Returns
    -------
    dict of str -> MarginCurve
        In the order of :class:`planner.verify.Report`.
    """
    from .verify import margins
    t, p, v, a, j = _samples_arrays(samples)
    raw = margins(robot, t, p, a, v=v, jerk=j)
    scales = _margin_scales(robot)
    size = _bin_size(len(t), points)
    out = {}
    for name, m in raw.items():
        scale, text = scales.get(name, (1.0, "1 (unscaled)"))
        per_sample = np.min(np.where(np.isnan(m), -np.inf, m), axis=1) / scale
        idx = _bin_argmin(per_sample, size)
        unit = CONSTRAINTS[name].unit if name in CONSTRAINTS else ""
        out[name] = MarginCurve(name, float(scale), text, unit, t[idx],
                                per_sample[idx])
    return out


def _spread(y, gap, lo, hi):
    """Positions near ``y`` (any order) at least ``gap`` apart inside [lo, hi]."""
    y = np.asarray(y, dtype=float)
    order = np.argsort(y)
    s = np.clip(y[order], lo, hi)
    for k in range(1, len(s)):
        s[k] = max(s[k], s[k - 1] + gap)
    if len(s) and s[-1] > hi:
        s[-1] = hi
        for k in range(len(s) - 2, -1, -1):
            s[k] = min(s[k], s[k + 1] - gap)
    out = np.empty_like(s)
    out[order] = s
    return out


def direct_labels(ax, items, fontsize=8.5, x=1.012):
    """Labels in the right margin of ``ax``, one per curve, next to its last
    value and pushed apart so they never overlap, each with a thin leader
    (:func:`plot_plan`'s, and the tension panel of
    :func:`planner.simulate.plot_simulation`).

    ``items``: (y in data units, text, colour[, font weight]).  Call after
    the y limits are final.
    """
    if not items:
        return
    y0, y1 = ax.get_ylim()
    frac = np.array([(it[0] - y0) / (y1 - y0) if np.isfinite(it[0]) else 0.0
                     for it in items])
    frac = np.clip(frac, 0.0, 1.0)
    height = ax.get_window_extent().height or 1.0
    gap = 1.25 * fontsize * ax.figure.dpi / 72.0 / height
    placed = _spread(frac, gap, 0.5 * gap, 1.0 - 0.5 * gap)     # inside the panel's height
    for item, f, g in zip(items, frac, placed):
        text, col = item[1], item[2]
        weight = item[3] if len(item) > 3 else "normal"
        ax.annotate(text, xy=(1.0, f), xycoords="axes fraction", xytext=(x + 0.012, g),
                    textcoords="axes fraction", color=col, fontsize=fontsize, va="center",
                    ha="left", annotation_clip=False, weight=weight,
                    arrowprops=dict(arrowstyle="-", color=col, linewidth=0.6,
                                    shrinkA=0, shrinkB=0, relpos=(0.0, 0.5)))


#: Names of the constraints on the plan figure.
SHORT_NAMES = {"tension": "tension", "tension_ratio": "tension ratio σ",
               "cable_length": "cable length", "singularity_plane": "depth below Π",
               "constraint_singularity": "Σ singularity κ",
               "interference": "cable clearance", "winch_speed": "winch speed",
               "winch_acceleration": "winch accel.", "winch_jerk": "winch jerk"}


def _short_where(where: str) -> str:
    """A verifier's ``where`` label shortened for a plot label."""
    return where.split(" (")[0].replace("quadric Sigma", "quadric Σ").replace(
        "plane Pi", "plane Π").replace(" and ", ", ")


def _report_table(report, curves) -> list:
    """The verifier's worst case of each constraint as fixed-width rows,
    with the scale its margin curve is divided by; violated rows are marked
    with "!".

    Returns
    -------
    list of (str, bool)
        Each row and whether it is a violated constraint (header first).
    """
    rows = [f" {'constraint':<16}{'worst margin':>17}  {'where':<13}{'t [s]':>7}  "
            "plotted ÷"]
    for name, res in report.constraints.items():
        flag = "!" if not res.satisfied else " "
        cv = curves.get(name)
        rows.append(f"{flag}{SHORT_NAMES.get(name, name):<16}{res.margin:>+10.4g} "
                    f"{res.unit.replace('^', ''):<6}  {_short_where(res.where):<13}"
                    f"{res.time:>7.3f}  {'' if cv is None else cv.scale_text}")
    bad = [False] + [not res.satisfied for res in report.constraints.values()]
    return list(zip(rows, bad))


def _draw_top_view(top, robot, p, outside):
    """Top view of the path over the static workspace, zoomed on the path
    and the A*: the filled triangle (special layout) or the section of the
    SEW at the path's mean height inside the dotted triangle (general)."""
    from .workspace import in_static_workspace
    astar = robot.astar
    box = np.vstack([p[:, :2], astar[:, :2]])
    lo, hi = box.min(axis=0), box.max(axis=0)
    half = 0.62 * (hi - lo).max() + 1e-9
    mid = 0.5 * (lo + hi)
    if robot.special:
        _draw_triangle_top(top, robot)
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
        _draw_triangle_top(top, robot, outline=True)
        caption = f"top view: static workspace at z = {z_cut:.2f} m"
    _draw_path(top, p, outside, zorder=8, dims=2)
    top.scatter(*p[0, :2], s=60, color="#2ca02c", edgecolor="black", zorder=10)
    top.scatter(*p[-1, :2], s=60, marker="s", color="white", edgecolor="black", zorder=10)
    top.scatter(*astar[:, :2].T, color="black", s=35, marker="^", zorder=9)
    c = astar.mean(axis=0)
    for k, name in enumerate(PAIR_NAMES):
        dx, dy = _points_offset((astar[k] - c)[:2], 7)
        top.annotate(f"A*{name}", astar[k, :2], xytext=(dx, dy), textcoords="offset points",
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


def _violation_runs(curves, duration):
    """Time spans (t0, t1) where some margin curve is negative, s; a span of
    a single bin is widened to 0.6 % of the duration so that it shows."""
    ts = np.concatenate([c.t[c.minimum < 0] for c in curves.values()] + [np.empty(0)])
    if ts.size == 0:
        return []
    ts = np.unique(ts)
    width = 0.006 * max(duration, 1e-12)
    runs, start, last = [], ts[0], ts[0]
    for x in ts[1:]:
        if x - last > 2 * width:
            runs.append((start, last))
            start = x
        last = x
    runs.append((start, last))
    return [(a - width / 2, b + width / 2) for a, b in runs]


def _draw_path(ax, p, outside, zorder, dims=3):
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


def plot_plan(robot, samples, path=None, title=None):
    """A planned motion: path, tensions, winches, margins.

    One figure meant to be read without a legend: every curve is labelled
    at its end.

    - Left, 3D: the path of P, dark where P is inside the static workspace
      (:func:`planner.workspace.in_static_workspace`) and red where it is
      outside; start and end marked; the SEW prism (special layout) or, for
      a general layout, the dotted prism under the A* triangle that bounds
      the SEW from outside; plane Pi; frame exit points a_i and the A*; the
      path's shadow on the floor of the prism.
    - Below it: a top view zoomed on the path and the A* triangle (for a
      general layout with the SEW section at the path's mean height), and
      the verifier's worst case of every constraint (margin, where, when,
      and the scale of its curve), violated rows in red.
    - Right, over time: the six cable tensions with tau_min and tau_max
      (when finite); the drum angles theta_ij and drum speeds omega_ij of
      the three winches (cable lengths and their rates when the robot has
      no winch); each constraint's margin, normalised as in
      :func:`plan_margins` (the scale is written beside each curve), the
      zero line bold: below zero the constraint is violated, and the times
      of every violation are shaded red in every time panel.

    Curves longer than :data:`PLAN_POINTS` samples are drawn per bin of
    consecutive samples: the signals by their minimum and maximum, the
    margins by their minimum (never hiding a violation).

    Parameters
    ----------
    robot : Robot
    samples : planner.trajectory.Samples
        N samples of the motion: t (N,) s, p, v, a, j (N, 3); ``j`` may be
        absent or None (no winch-jerk margin).
    path : str, path-like, binary file or None
        Where to write the picture (:func:`finish`); None returns the Figure.
    title : str, optional
        Heading of the figure (e.g. the problem file's name); a line with
        the verifier's verdict follows it.

    Returns
    -------
    matplotlib.figure.Figure, pathlib.Path or file
        The Figure when ``path`` is None, else the file written (``path``
        itself when it is a file object).

    Raises
    ------
    ValueError
        For no samples, mismatched shapes or non-finite values (from
        :func:`planner.verify`).
    """
    from .columns import winch_columns
    from .verify import verify
    from .winch import cable_rates
    from .workspace import in_static_workspace

    t, p, v, a, j = _samples_arrays(samples)
    n = len(t)
    if n == 0 or len(p) != n or len(v) != n or len(a) != n:
        raise ValueError("samples must hold N >= 1 times with (N, 3) p, v and a")
    duration = float(t[-1] - t[0])
    size = _bin_size(n, PLAN_POINTS)
    report = verify(robot, t, p, a, v=v, jerk=j)
    curves = plan_margins(robot, samples)
    outside = ~in_static_workspace(robot, p)
    tensions = robot.cable_tensions(p, a)

    lo_t, hi_t = limit(robot, "tension")
    finite = tensions[np.isfinite(tensions)]
    t_lo = min(float(finite.min()) if finite.size else 0.0, lo_t)
    t_hi = float(finite.max()) if finite.size else lo_t + 1.0
    # tau_max far above every tension: draw it on a strip above a broken axis.
    broken = bool(np.isfinite(hi_t) and (t_hi - t_lo) < 0.4 * (hi_t - t_lo))

    fig = new_figure((17.0, 10.5))
    ax = fig.add_axes([0.0, 0.29, 0.47, 0.56], projection="3d", computed_zorder=False)
    ax_top = fig.add_axes([0.03, 0.045, 0.15, 0.225])
    x0, w = 0.54, 0.275
    if broken:
        ax_cap = fig.add_axes([x0, 0.845, w, 0.035])
        ax_tau = fig.add_axes([x0, 0.665, w, 0.172], sharex=ax_cap)
    else:
        ax_cap = None
        ax_tau = fig.add_axes([x0, 0.665, w, 0.215])
    ax_th = fig.add_axes([x0, 0.50, w, 0.125], sharex=ax_tau)
    ax_om = fig.add_axes([x0, 0.355, w, 0.125], sharex=ax_tau)
    ax_m = fig.add_axes([x0, 0.06, w, 0.255], sharex=ax_tau)
    panels = (ax_tau, ax_th, ax_om, ax_m) + ((ax_cap,) if broken else ())

    # ------------------------------------------------------------ 3D view
    astar, frame = robot.astar, robot.frame
    c = astar.mean(axis=0)
    extent = max(robot.scale, float(np.ptp(p, axis=0).max()) if n > 1 else 0.0)
    bottom = float(min(p[:, 2].min(), astar[:, 2].min())) - 0.2 * extent
    reach = np.abs(np.vstack([p, frame])[:, :2] - c[:2]).max()
    square = _draw_plane_pi(ax, robot, 1.05 * reach, zorder=1)
    _draw_prism(ax, robot, bottom, outline=not robot.special, zorder=2)
    shadow = np.c_[p[::max(1, n // PATH_POINTS), :2],
                   np.full(len(p[::max(1, n // PATH_POINTS)]), bottom)]
    ax.plot(*shadow.T, color="#aaaaaa", linewidth=1.0, zorder=3)
    labels3d, _ = _draw_frame_points(ax, robot, zorder=4)
    _draw_path(ax, p, outside, zorder=8)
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
    _frame_3d(ax, lo_a, hi_a, zoom=1.0, elev=22, azim=-62)
    _place_labels(ax, labels3d)
    frac_out = float(np.mean(outside))
    fig.text(0.23, 0.885, "path of P", ha="center", fontsize=12, weight="bold")
    fig.text(0.23, 0.862, "— dark: inside the static workspace", ha="center",
             color=INSIDE_COLOUR, fontsize=10)
    fig.text(0.23, 0.84, f"— red: outside it ({100 * frac_out:.0f} % of the time)",
             ha="center", color=OUTSIDE_COLOUR, fontsize=10, weight="bold")

    # ----------------------------------------------------------- top view
    _draw_top_view(ax_top, robot, p, outside)

    # ------------------------------------------------- verification table
    fig.text(0.195, 0.272, "verifier: worst case of each constraint", ha="left",
             va="bottom", fontsize=9, weight="bold")
    step = 1.3 * 7.5 / 72.0 / fig.get_figheight()          # one row, figure fraction
    for k, (row, bad) in enumerate(_report_table(report, curves)):
        fig.text(0.195, 0.266 - k * step, row, ha="left", va="top", family="monospace",
                 fontsize=7.5, color=VIOLATION_COLOUR if bad else "black",
                 weight="bold" if bad else "normal")
    fig.text(0.195, 0.115, "margin panel: margin ÷ scale, 1 in the middle of a limit\n"
             "range (or at rest, winches), 0 at the limit; L = size of the A* triangle",
             ha="left", va="top", fontsize=8)

    # ---------------------------------------------------------- tensions
    labels = []
    for i in range(6):
        k = i // 2
        idx = _envelope(tensions[:, i], size)
        ax_tau.plot(t[idx], tensions[idx, i], color=PAIR_COLOURS[k],
                    linestyle="-" if i % 2 == 0 else (0, (4, 2)), linewidth=1.3,
                    marker="o" if n == 1 else None)
    for k in range(3):
        i, jj = 2 * k, 2 * k + 1
        ti, tj = tensions[:, i], tensions[:, jj]
        if np.allclose(ti, tj, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(ti).max())):
            labels.append((ti[-1], f"τ{i + 1} = τ{jj + 1}", PAIR_COLOURS[k]))
        else:
            labels += [(ti[-1], f"τ{i + 1}", PAIR_COLOURS[k]),
                       (tj[-1], f"τ{jj + 1}", PAIR_COLOURS[k])]
    for value, name in ((lo_t, "τmin"), (hi_t, "τmax")):
        if np.isfinite(value):
            axis = ax_cap if broken and name == "τmax" else ax_tau
            axis.axhline(value, color="black", linewidth=1.2, linestyle="--")
            under = name == "τmax" and not broken     # the top of the panel: below its line
            axis.annotate(f"{name} = {value:g} N", xy=(0.005, value),
                          xycoords=("axes fraction", "data"), xytext=(0, -2 if under else 2),
                          textcoords="offset points", fontsize=8.5,
                          va="top" if under else "bottom")
    pad = 0.08 * max(t_hi - t_lo, 1e-9)
    if broken:
        ax_tau.set_ylim(t_lo - pad, t_hi + pad)
        strip = 0.22 * (t_hi - t_lo + 2 * pad)
        ax_cap.set_ylim(hi_t - 0.4 * strip, hi_t + 0.6 * strip)
        ax_cap.set_yticks([hi_t])
        ax_cap.tick_params(labelbottom=False, bottom=False)
        ax_cap.spines["bottom"].set_visible(False)
        ax_tau.spines["top"].set_visible(False)
        for axis, y in ((ax_cap, 0.0), (ax_tau, 1.0)):     # the break marks
            dy = 0.008 / axis.get_position().height          # the same slant on both
            for x in (0.0, 1.0):
                axis.plot([x - 0.006, x + 0.006], [y - dy, y + dy], transform=axis.transAxes,
                          color="black", linewidth=1.0, clip_on=False)
    head_ax = ax_cap if broken else ax_tau
    ax_tau.set_ylabel("cable tension [N]")
    head_ax.set_title("cable tensions (colour: parallelogram; dashed: even cable"
                      + ("; axis broken below τmax" if broken else "") + ")",
                      fontsize=10, loc="left")

    # ----------------------------------------------------------- winches
    if robot.winch is not None:
        cols = winch_columns(robot, samples)
        ang = np.column_stack([cols[f"theta_{k}"] for k in PAIR_NAMES])
        spd = np.column_stack([cols[f"omega_{k}"] for k in PAIR_NAMES])
        ax_th.set_ylabel("drum angle\nθ [rad]")
        ax_om.set_ylabel("drum speed\nω [rad/s]")
        ax_th.set_title("winch drums (zero at home; > 0: paying out)", fontsize=10, loc="left")
        winch = robot.winch
        max_speed = CONSTRAINTS["winch_speed"].limit(robot)
        if max_speed is not None:
            lim = max_speed / winch.gear_ratio
            for s in (-1, 1):
                ax_om.axhline(s * lim, color="black", linewidth=1.0, linestyle="--")
            ax_om.annotate(f"± max speed {lim:.3g} rad/s (drum)", xy=(0.005, lim),
                           xycoords=("axes fraction", "data"), xytext=(0, -3),
                           textcoords="offset points", fontsize=8, va="top")
    else:
        ang, spd, _, _ = cable_rates(robot, p, v)
        ax_th.set_ylabel("cable length\nρ [m]")
        ax_om.set_ylabel("length rate\ndρ/dt [m/s]")
        ax_th.set_title("pair cable lengths (no winch given)", fontsize=10, loc="left")
    for axis, data in ((ax_th, ang), (ax_om, spd)):
        for k in range(3):
            idx = _envelope(data[:, k], size)
            axis.plot(t[idx], data[idx, k], color=PAIR_COLOURS[k], linewidth=1.3,
                      marker="o" if n == 1 else None)

    # ----------------------------------------------------------- margins
    worst_lo = min(cv.worst for cv in curves.values())
    best_hi = max(float(np.max(cv.minimum)) for cv in curves.values())
    y_lo = max(worst_lo, -1.0) - 0.08 if worst_lo < 0 else -0.12
    y_hi = min(max(best_hi, 0.5), 1.15) + 0.05
    ax_m.axhspan(y_lo, 0.0, color="#fde0e0", zorder=0)
    ax_m.axhline(0.0, color="black", linewidth=2.4, zorder=5)
    ax_m.text(0.005, 0.0, "below 0: violated", transform=ax_m.get_yaxis_transform(),
              fontsize=8.5, color=VIOLATION_COLOUR, va="top", ha="left", weight="bold")
    m_labels = []
    for name, cv in curves.items():
        col = CONSTRAINT_COLOURS.get(name, "#555555")
        y = np.where(np.isfinite(cv.minimum), cv.minimum, y_lo)
        ax_m.plot(cv.t, y, color=col, linewidth=1.4, zorder=3, marker="o" if n == 1 else None)
        bad = cv.minimum < 0
        if bad.any():
            ax_m.scatter(cv.t[bad], np.maximum(y[bad], y_lo + 0.02), s=14, color=col,
                         marker="v", zorder=6, clip_on=False)
        unit = "" if cv.unit in ("", "-") else " " + cv.unit.replace("^", "")
        state = " VIOLATED" if cv.worst < 0 else ""
        m_labels.append((y[-1], f"{SHORT_NAMES.get(name, name)} ÷ {cv.scale:.3g}{unit}: "
                                f"min {cv.worst:+.2g}{state}", col,
                         "bold" if cv.worst < 0 else "normal"))
    ax_m.set_ylim(y_lo, y_hi)
    ax_m.set_ylabel("margin ÷ scale")
    ax_m.set_xlabel("t [s]")
    ax_m.set_title("constraint margins ÷ scale (worst cable or pair at each sample; "
                   "1: far from the limit, 0: at it)", fontsize=10, loc="left")

    # ------------------------------------------------- shared time axes
    runs = _violation_runs(curves, duration)
    for axis in panels:
        axis.grid(True, alpha=0.3)
        for a0, a1 in runs:
            axis.axvspan(a0, a1, color=VIOLATION_COLOUR, alpha=0.3, zorder=0, linewidth=0)
        if axis is not ax_m:
            axis.tick_params(labelbottom=False)
    ax_m.set_xlim(t[0], t[-1] if n > 1 else t[0] + 1.0)
    # Direct labels once the limits are final.
    direct_labels(ax_tau, labels)
    for axis, data in ((ax_th, ang), (ax_om, spd)):
        direct_labels(axis, [(data[-1, k], f"pair {name}", PAIR_COLOURS[k])
                              for k, name in enumerate(PAIR_NAMES)])
    direct_labels(ax_m, m_labels, fontsize=8)

    # ------------------------------------------------------------- title
    kind = "special layout" if robot.special else "general layout"
    head = title if title else f"Planned motion of the six-cable translational robot ({kind})"
    if report.feasible:
        verdict = (f"feasible: every constraint holds at all {n} sample{'s' * (n != 1)} "
                   f"({duration:.3g} s)")
        colour = "#1a6b1a"
    else:
        bad = report.violations
        verdict = (f"INFEASIBLE: {bad[0].name.replace('_', ' ')} first violated at "
                   f"t = {bad[0].first_violation:.4g} s (worst at {bad[0].where})"
                   + (f"; also {', '.join(b.name for b in bad[1:])}" if len(bad) > 1 else "")
                   + f" — {n} sample{'s' * (n != 1)}, {duration:.3g} s")
        colour = VIOLATION_COLOUR
    fig.text(0.5, 0.975, head, ha="center", va="top", fontsize=14, weight="bold")
    fig.text(0.5, 0.945, verdict, ha="center", va="top", fontsize=11.5, color=colour,
             weight="bold")

    return finish(fig, path)
