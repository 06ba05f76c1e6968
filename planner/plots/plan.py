"""The plan figure (:func:`plot_plan`): a planned motion's path against the
static workspace, the verifier's table, the tensions, the winches and every
constraint margin."""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional

import numpy as np

from ..robot.columns import winch_columns
from ..feasibility.constraints import CONSTRAINTS, limit
from ..robot.robot import PAIR_NAMES
from ..feasibility.verify import verify
from ..robot.winch import cable_rates
from ..robot.workspace import in_static_workspace
from .common import PAIR_COLOURS, direct_labels, finish, new_figure
from .margins import PLAN_POINTS, bin_size, envelope, plan_margins, samples_arrays
# INSIDE_COLOUR, OUTSIDE_COLOUR, PATH_POINTS and draw_path are imported from here too.
from .pathview import (INSIDE_COLOUR, OUTSIDE_COLOUR, PATH_POINTS, draw_path,  # noqa: F401
                       draw_path_view, draw_top_view)

if TYPE_CHECKING:
    from ..robot.robot import Robot
    from .common import PlotOutput
    from .common import PlotPath
    from ..feasibility.trajectory import Samples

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


def plot_plan(robot: Robot, samples: Samples, path: Optional[PlotPath] = None,
              title: Optional[str] = None) -> PlotOutput:
    """A planned motion: path, tensions, winches, margins.

    One figure meant to be read without a legend, every curve labelled at
    its end (docs/pictures.md, "The plan figure"): the path of P in 3D and
    from above, dark inside the static workspace and red outside; the
    verifier's worst case of every constraint; over time, the tensions, the
    winch drums and every margin (:func:`plan_margins`), every violation
    shaded.  Curves of more than :data:`PLAN_POINTS` samples are drawn per
    bin: the signals by their minimum and maximum, the margins by their
    minimum (never hiding a violation).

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
    t, p, v, a, j = _arrays(samples)
    n = len(t)
    duration = float(t[-1] - t[0])
    size = bin_size(n, PLAN_POINTS)
    report = verify(robot, t, p, a, v=v, jerk=j)
    curves = plan_margins(robot, samples)
    outside = ~in_static_workspace(robot, p)
    tensions = robot.cable_tensions(p, a)
    bounds = _tension_bounds(robot, tensions)
    fig = new_figure((17.0, 10.5))
    ax, ax_top, ax_cap, ax_tau, ax_th, ax_om, ax_m = _plan_axes(fig, bounds[-1])
    draw_path_view(ax, robot, p, outside)
    draw_top_view(ax_top, robot, p, outside)
    _draw_report(fig, report, curves)
    labels = _draw_tensions(ax_tau, ax_cap, t, tensions, size, bounds)
    ang, spd = _draw_winches(ax_th, ax_om, robot, samples, p, v, size)
    m_labels = _draw_margins(ax_m, curves, n)
    panels = (ax_tau, ax_th, ax_om, ax_m) + ((ax_cap,) if ax_cap is not None else ())
    _share_time_axis(panels, ax_m, _violation_runs(curves, duration), t)
    _label_curves(ax_tau, labels, ((ax_th, ang), (ax_om, spd)), ax_m, m_labels)
    _draw_heading(fig, robot, report, n, duration, title)
    return finish(fig, path)


def _arrays(samples) -> tuple:
    """(t, p, v, a, j) of the samples (:func:`samples_arrays`); ValueError
    unless they hold N >= 1 times with (N, 3) p, v and a."""
    t, p, v, a, j = samples_arrays(samples)
    n = len(t)
    if n == 0 or len(p) != n or len(v) != n or len(a) != n:
        raise ValueError("samples must hold N >= 1 times with (N, 3) p, v and a")
    return t, p, v, a, j


def _label_curves(ax_tau, labels, winch_panels, ax_m, m_labels):
    """The direct labels of the tensions, of each winch panel's pairs (the
    panel and its (N, 3) series) and of the margins, once the limits are final."""
    direct_labels(ax_tau, labels)
    for axis, data in winch_panels:
        direct_labels(axis, [(data[-1, k], f"pair {name}", PAIR_COLOURS[k])
                              for k, name in enumerate(PAIR_NAMES)])
    direct_labels(ax_m, m_labels, fontsize=8)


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
