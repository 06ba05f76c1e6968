"""The plan figure (:func:`plot_plan`): a planned motion's path against the
static workspace, the verifier's table, the tensions, the winches and every
constraint margin."""

from __future__ import annotations

import numpy as np

from ..robot.columns import winch_columns
from ..feasibility.constraints import CONSTRAINTS, limit
from ..robot.robot import PAIR_NAMES
from ..feasibility.verify import verify
from ..robot.winch import cable_rates
from ..robot.workspace import in_static_workspace
from .common import PAIR_COLOURS, PI_COLOUR, SEW_COLOUR, SEW_EDGE, direct_labels, finish, new_figure
from .margins import PLAN_POINTS, bin_size, envelope, plan_margins, samples_arrays
from .scene import (draw_frame_points, draw_plane_pi, draw_prism, draw_triangle_top, frame_3d,
                    place_labels)

#: Most points of the 3D path drawn (every change in or out of the SEW kept).
PATH_POINTS = 4000
INSIDE_COLOUR = "#333333"
OUTSIDE_COLOUR = "#d62728"
VIOLATION_COLOUR = "#d62728"
#: One colour per constraint of :mod:`planner.feasibility.verify` in the margin panel.
CONSTRAINT_COLOURS = {
    "tension": "#d62728", "tension_ratio": "#ff7f0e", "cable_length": "#8c564b",
    "singularity_plane": "#9467bd", "constraint_singularity": "#e377c2",
    "interference": "#7f7f7f", "winch_speed": "#1f77b4", "winch_acceleration": "#17becf",
    "winch_jerk": "#8c8c00"}


#: Names of the constraints on the plan figure.
SHORT_NAMES = {"tension": "tension", "tension_ratio": "tension ratio σ",
               "cable_length": "cable length", "singularity_plane": "depth below Π",
               "constraint_singularity": "Σ singularity κ",
               "interference": "cable clearance", "winch_speed": "winch speed",
               "winch_acceleration": "winch accel.", "winch_jerk": "winch jerk"}


def _points_offset(direction, size):
    """An offset of ``size`` typographic points along a 2D ``direction``."""
    norm = np.linalg.norm(direction)
    if norm == 0:
        return (0.0, size)
    return (float(size * direction[0] / norm), float(size * direction[1] / norm))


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


def draw_path(ax, p, outside, zorder, dims=3):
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
      (:func:`planner.robot.workspace.in_static_workspace`) and red where it is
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
    samples : planner.feasibility.trajectory.Samples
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
    t, p, v, a, j = samples_arrays(samples)
    n = len(t)
    if n == 0 or len(p) != n or len(v) != n or len(a) != n:
        raise ValueError("samples must hold N >= 1 times with (N, 3) p, v and a")
    duration = float(t[-1] - t[0])
    size = bin_size(n, PLAN_POINTS)
    report = verify(robot, t, p, a, v=v, jerk=j)
    curves = plan_margins(robot, samples)
    outside = ~in_static_workspace(robot, p)
    tensions = robot.cable_tensions(p, a)
    bounds = _tension_bounds(robot, tensions)
    fig = new_figure((17.0, 10.5))
    ax, ax_top, ax_cap, ax_tau, ax_th, ax_om, ax_m = _plan_axes(fig, bounds[-1])
    _draw_plan_scene(ax, robot, p, outside)
    _draw_top_view(ax_top, robot, p, outside)
    _draw_report(fig, report, curves)
    labels = _draw_tensions(ax_tau, ax_cap, t, tensions, size, bounds)
    ang, spd = _draw_winches(ax_th, ax_om, robot, samples, p, v, size)
    m_labels = _draw_margins(ax_m, curves, n)
    panels = (ax_tau, ax_th, ax_om, ax_m) + ((ax_cap,) if ax_cap is not None else ())
    _share_time_axis(panels, ax_m, _violation_runs(curves, duration), t)
    direct_labels(ax_tau, labels)                   # once the limits are final
    for axis, data in ((ax_th, ang), (ax_om, spd)):
        direct_labels(axis, [(data[-1, k], f"pair {name}", PAIR_COLOURS[k])
                              for k, name in enumerate(PAIR_NAMES)])
    direct_labels(ax_m, m_labels, fontsize=8)
    _draw_heading(fig, robot, report, n, duration, title)
    return finish(fig, path)


def _share_time_axis(panels, ax_m, runs, t):
    """Grid, the violated spans ``runs`` shaded red, and the time axis
    labelled on the margin panel ``ax_m`` only."""
    for axis in panels:
        axis.grid(True, alpha=0.3)
        for a0, a1 in runs:
            axis.axvspan(a0, a1, color=VIOLATION_COLOUR, alpha=0.3, zorder=0, linewidth=0)
        if axis is not ax_m:
            axis.tick_params(labelbottom=False)
    ax_m.set_xlim(t[0], t[-1] if len(t) > 1 else t[0] + 1.0)


def _tension_bounds(robot, tensions):
    """(tau_min, tau_max, lowest and highest value drawn, whether tau_max
    goes on a strip above a broken axis: when it is far above every
    tension), N."""
    lo_t, hi_t = limit(robot, "tension")
    finite = tensions[np.isfinite(tensions)]
    t_lo = min(float(finite.min()) if finite.size else 0.0, lo_t)
    t_hi = float(finite.max()) if finite.size else lo_t + 1.0
    broken = bool(np.isfinite(hi_t) and (t_hi - t_lo) < 0.4 * (hi_t - t_lo))
    return lo_t, hi_t, t_lo, t_hi, broken


def _plan_axes(fig, broken):
    """The axes of the plan figure: (3D view, top view, the tau_max strip or
    None, tensions, drum angles, drum speeds, margins)."""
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
    return ax, ax_top, ax_cap, ax_tau, ax_th, ax_om, ax_m


def _draw_plan_scene(ax, robot, p, outside):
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


def _draw_report(fig, report, curves):
    """The verifier's table (:func:`_report_table`) under the 3D view."""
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


def _draw_tensions(ax_tau, ax_cap, t, tensions, size, bounds) -> list:
    """The six tensions (per-bin envelopes of ``size`` samples) with tau_min
    and tau_max, tau_max on the strip ``ax_cap`` above a broken axis when
    there is one.  Returns the direct labels of the curves."""
    lo_t, hi_t, t_lo, t_hi, broken = bounds
    n = len(t)
    labels = []
    for i in range(6):
        k = i // 2
        idx = envelope(tensions[:, i], size)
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
        _break_axis(ax_cap, ax_tau, hi_t, 0.22 * (t_hi - t_lo + 2 * pad))
    head_ax = ax_cap if broken else ax_tau
    ax_tau.set_ylabel("cable tension [N]")
    head_ax.set_title("cable tensions (colour: parallelogram; dashed: even cable"
                      + ("; axis broken below τmax" if broken else "") + ")",
                      fontsize=10, loc="left")
    return labels


def _break_axis(ax_cap, ax_tau, hi_t, strip):
    """The strip ``ax_cap`` around tau_max (height ``strip``, N) above the
    tension panel, and the slanted marks of the break between them."""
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


def _draw_winches(ax_th, ax_om, robot, samples, p, v, size):
    """The drum angles and speeds of the three winches with the drum speed
    limit (the pair cable lengths and their rates without a winch).
    Returns the two (N, 3) series drawn."""
    t = np.asarray(samples.t, dtype=float).reshape(-1)
    n = len(t)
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
            idx = envelope(data[:, k], size)
            axis.plot(t[idx], data[idx, k], color=PAIR_COLOURS[k], linewidth=1.3,
                      marker="o" if n == 1 else None)
    return ang, spd


def _draw_margins(ax_m, curves, n) -> list:
    """Every constraint's normalised margin (:func:`plan_margins`), below zero
    shaded and marked.  Returns the direct labels of the curves."""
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
    return m_labels


def _draw_heading(fig, robot, report, n, duration, title):
    """The figure's title and the line of the verifier's verdict under it."""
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
