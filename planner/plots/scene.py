"""The static 3D scene of the robot that the workspace, plan and animation
figures draw: plane Pi, the prism under the A*, the frame exit points and
the A*, labelled so that no two labels overlap (:func:`draw_scene`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional

import numpy as np
from numpy.typing import ArrayLike

from ..robot.robot import PAIR_NAMES
from .common import PAIR_COLOURS, PI_COLOUR, SEW_COLOUR, SEW_EDGE

if TYPE_CHECKING:
    from ..robot.robot import Robot
    from matplotlib.axes import Axes
    from mpl_toolkits.mplot3d import Axes3D


def frame_3d(ax: Axes3D, lo: np.ndarray, hi: np.ndarray, zoom: float, elev: float,
             azim: float) -> None:
    """Limits, true aspect ratio, axis labels and view of a 3D axes; lo, hi (3,) m."""
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(np.maximum(hi - lo, 1e-9), zoom=zoom)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=elev, azim=azim)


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


def draw_prism(ax: Axes3D, robot: Robot, bottom: float, outline: bool = False,
               zorder: Optional[float] = None) -> None:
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


def draw_triangle_top(top: Axes, robot: Robot, outline: bool = False) -> None:
    """Triangle A*_12 A*_34 A*_56 on a top view: filled (special SEW) or dotted."""
    from matplotlib.patches import Polygon
    if outline:
        top.add_patch(Polygon(robot.astar[:, :2], closed=True, fill=False,
                              edgecolor=SEW_EDGE, linestyle=":", zorder=3))
    else:
        top.add_patch(Polygon(robot.astar[:, :2], closed=True, facecolor=SEW_COLOUR,
                              alpha=0.45, edgecolor=SEW_EDGE, zorder=3))


def draw_plane_pi(ax: Axes3D, robot: Robot, span: float,
                  zorder: Optional[float] = None) -> np.ndarray:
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


def draw_frame_points(ax: Axes3D, robot: Robot, top: Optional[Axes] = None,
                      zorder: int = 4) -> tuple:
    """Frame exit points a_i (squares, one colour per parallelogram, the two
    of a pair joined) and the A* (black triangles) on a 3D axes and
    optionally on a top view.

    Returns
    -------
    list
        Their labels, for :func:`place_labels` once the view is final:
        (point (3,), preferred direction (3,), text, colour).
    """
    astar, frame = robot.astar, robot.frame
    labels = []
    c = astar.mean(axis=0)
    offs = _label_offsets(robot)
    # 3-D and 2-D axes alike (their plot and scatter take the same keywords)
    views: tuple[tuple[Any, int], ...] = ((ax, 3),) if top is None else ((ax, 3), (top, 2))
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


def place_labels(ax: Axes, labels: list, fontsize: int = 10, radius: float = 10.0) -> None:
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
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]  # the Agg canvas of new_figure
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
        best: Optional[tuple[np.ndarray, np.ndarray]] = None
        best_cost = np.inf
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
        assert best is not None                 # the first angle always improves on inf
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


def draw_scene(ax: Axes3D, robot: Robot, points: ArrayLike) -> float:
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
    square = draw_plane_pi(ax, robot, 1.05 * reach, zorder=1)
    draw_prism(ax, robot, bottom, outline=not robot.special, zorder=2)
    labels, _ = draw_frame_points(ax, robot, zorder=4)
    shown = np.vstack([body, frame, astar, square, [[c[0], c[1], bottom]]])
    lo, hi = shown.min(axis=0), shown.max(axis=0)
    pad = 0.04 * (hi - lo).max()
    frame_3d(ax, lo - pad, hi + pad, zoom=1.0, elev=22, azim=-62)
    place_labels(ax, labels, fontsize=9)
    return bottom
