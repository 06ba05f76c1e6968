"""The figures of an elastic simulation (:mod:`planner.simulate`): the
tracking error, attitude and tensions of a run (:func:`plot_simulation`) and
the tilt sensitivity (:func:`plot_sensitivity`).  They read the attributes of
a :class:`planner.simulate.SimResult` or :class:`planner.simulate.Sensitivity`
and import nothing of the simulation."""

from __future__ import annotations

from typing import TYPE_CHECKING, Optional

import numpy as np

from ..robot.robot import PAIR_NAMES
from .common import direct_labels, finish, new_figure

if TYPE_CHECKING:
    from .common import PlotOutput
    from .common import PlotPath

#: What each kind of case of :func:`planner.simulate.tilt_sensitivity` is, in words.
KIND_TEXT = {"none": "nominal", "com_x": "CoM offset along x", "com_y": "CoM offset along y",
             "com_z": "CoM offset along z",
             **{f"mismatch_{k}": f"length mismatch in pair {k}" for k in PAIR_NAMES}}

#: Colour (colour-blind safe) and line style of each cable's simulated
#: tension in :func:`plot_simulation`: six colours, the even cable of each
#: pair dash-dotted, so that cables of equal tension stay apart.
CABLE_COLOURS = ("#d55e00", "#e69f00", "#009e73", "#56b4e9", "#0072b2", "#cc79a7")
CABLE_STYLES = ("-", "-.", "-", "-.", "-", "-.")


def _angle_unit(largest_deg: float):
    """(scale from degrees, label) so that the largest angle reads well."""
    if largest_deg >= 0.1 or largest_deg == 0:
        return 1.0, "deg"
    if largest_deg >= 1e-4:
        return 1e3, "millidegrees"
    return 1e6, "microdegrees"


def plot_simulation(result, path: Optional[PlotPath] = None,
                    title: Optional[str] = None) -> PlotOutput:
    """A figure like the paper's Figs. 8c and 9: tracking error, attitude
    and cable tensions over time.

    Three panels sharing the time axis: |p_sim - p_plan| (mm) with the
    tolerance; roll, pitch, yaw w.r.t. the planned orientation (unit chosen
    to fit, the paper's Fig. 9 in degrees); the six simulated tensions
    (:data:`CABLE_COLOURS`, :data:`CABLE_STYLES`, a label at the end of
    each curve, one for two cables of equal tension) over the planned
    rigid-cable ones (dotted), slack intervals shaded.  Built on an Agg
    canvas, no pyplot.  A long run's series are per-bin min/max envelopes
    (:class:`SimResult`): the curves then draw the band each bin spans, and
    the title says how many rows a bin holds; the figures in the titles are
    exact either way.

    Parameters
    ----------
    result : SimResult
    path : str, os.PathLike, binary file or None
        Where to write the picture (:func:`planner.plots.finish`); None
        returns the Figure.
    title : str, optional
        Default: the verdict and the model parameters.

    Returns
    -------
    matplotlib.figure.Figure, pathlib.Path or file
        The Figure without ``path``, else the file written.
    """
    fig = new_figure((11.0, 8.6))
    axes = fig.subplots(3, 1, sharex=True, gridspec_kw={"height_ratios": [1, 1, 1.25]})
    t = result.t
    legend = dict(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8.5,
                  frameon=False)
    _error_panel(axes[0], result, legend)
    _attitude_panel(axes[1], result, legend)
    _tension_panel(axes[2], result)
    for a in axes:
        a.grid(True, color="0.9", lw=0.6)
        a.set_xlim(t[0], t[-1])
    head = title or (("OK: " if result.ok else "NOT OK: ") + result.case.describe())
    if result.bin_rows > 1:
        head += (f"\n(curves: min/max envelopes of {result.bin_rows} rows a point, "
                 f"{len(t) // 2} bins)")
    fig.suptitle(head, fontsize=11, x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.97 if result.bin_rows == 1 else 0.945))
    direct_labels(axes[2], _tension_labels(result.tensions), fontsize=8.5)
    return finish(fig, path)


def _error_panel(ax, result, legend):
    """|p_sim - p_plan| (mm) over time with the tolerance (a legend entry only
    when the curve stays far below it)."""
    t = result.t
    ax.plot(t, 1e3 * result.error, color="#0072b2", lw=1.2, label="|p_sim - p_plan|")
    top = 1e3 * result.max_error
    if top >= 0.25 * 1e3 * result.tolerance:
        ax.axhline(1e3 * result.tolerance, color="#d55e00", ls="--", lw=1,
                   label=f"tolerance\n{1e3 * result.tolerance:g} mm")
        ax.set_ylim(bottom=0)
    else:                                   # keep the curve readable
        ax.set_ylim(0, 1.15 * top if top > 0 else 1.0)
        ax.plot([], [], " ", label=f"tolerance\n{1e3 * result.tolerance:g} mm\n(off scale)")
    ax.set_ylabel("position error (mm)")
    fig_values = result.figures
    ax.set_title(f"position error |p_sim - p_plan|: max {1e3 * result.max_error:.3g} mm at "
                 f"t = {fig_values['max_error_time']:.2f} s, mean "
                 f"{1e3 * fig_values['mean_error']:.3g} mm", fontsize=10, loc="left")
    ax.legend(**legend)


def _attitude_panel(ax, result, legend):
    """Roll, pitch, yaw w.r.t. the planned orientation, in a unit that fits."""
    t = result.t
    deg = np.degrees(result.rpy)
    scale, unit = _angle_unit(float(np.max(np.abs(deg))))
    for c, name, colour in zip(range(3), ("roll", "pitch", "yaw"),
                               ("#009e73", "#0072b2", "#d55e00")):
        ax.plot(t, scale * deg[:, c], lw=1.1, color=colour,
                label=f"{name}\n(max {np.max(np.abs(deg[:, c])):.3g} deg)")
    ax.axhline(0, color="0.6", lw=0.6)
    ax.set_ylabel(f"angle ({unit})")
    ax.set_title(f"roll, pitch, yaw w.r.t. the planned orientation; max tilt from vertical "
                 f"{np.degrees(result.max_tilt):.3g} deg", fontsize=10, loc="left")
    ax.legend(**legend)


def _tension_panel(ax, result):
    """The six simulated tensions over the planned ones (dotted), slack
    intervals shaded; snap loads off scale when they dwarf the plan."""
    t, colours = result.t, CABLE_COLOURS
    for i in range(6):        # a colour each; the even cable of a pair dash-dotted
        ax.plot(t, result.tensions_plan[:, i], color=colours[i], lw=0.8, ls=":", alpha=0.7)
        ax.plot(t, result.tensions[:, i], color=colours[i], lw=1.2, ls=CABLE_STYLES[i],
                label=f"cable {i + 1} (pair {PAIR_NAMES[i // 2]})")
    for start, end in _union(result.slack):
        ax.axvspan(start, max(end, start + 0.002), color="#d55e00", alpha=0.15, lw=0)
    if result.slack:
        ax.axvline(result.slack[0].start, color="#d55e00", lw=1.0)
    ax.axhline(0, color="0.3", lw=0.6)
    peak, planned = float(result.tensions.max()), float(result.tensions_plan.max())
    note = ""
    if peak > 3 * max(planned, 1e-9):       # snap loads: keep the planned range readable
        ax.set_ylim(min(0.0, float(result.tensions_plan.min())) - 0.05 * planned, 3 * planned)
        note = f"; peaks up to {peak:.4g} N off scale"
    ax.set_ylabel("tension (N)")
    ax.set_xlabel("t (s)")
    slack = (f"{len(result.slack)} slack event(s), the first: {result.slack[0].describe()}"
             if result.slack else "no cable went slack")
    ax.set_title(f"cable tensions: min {result.figures['min_tension']:.3g} N; {slack}{note}"
                 + ("\n(dotted: planned on rigid cables; shaded: a cable slack)"
                    if result.slack else "\n(dotted: planned on rigid cables)"),
                 fontsize=10, loc="left")


def _tension_labels(tensions) -> list:
    """Direct labels of the six tension curves (N, 6) at their last values:
    one label for the two cables of a pair that carry the same tension."""
    items = []
    for k, _name in enumerate(PAIR_NAMES):
        i, j = 2 * k, 2 * k + 1
        a, b = tensions[:, i], tensions[:, j]
        if np.allclose(a, b, rtol=1e-6, atol=1e-6 * max(1.0, float(np.abs(a).max()))):
            items.append((a[-1], f"cables {i + 1} = {j + 1}", CABLE_COLOURS[i]))
        else:
            items += [(a[-1], f"cable {i + 1}", CABLE_COLOURS[i]),
                      (b[-1], f"cable {j + 1}", CABLE_COLOURS[j])]
    return items


def _union(events):
    """Merged (start, end) intervals of slack events, s."""
    spans = sorted((e.start, e.end) for e in events)
    out = []
    for a, b in spans:
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return out


def plot_sensitivity(sensitivity, path: Optional[PlotPath] = None,
                     title: Optional[str] = None) -> PlotOutput:
    """A figure of :func:`tilt_sensitivity`: maximum tilt (and tilt at
    rest) against the CoM offset, and against the length mismatch.

    Parameters
    ----------
    sensitivity : Sensitivity
    path : str, os.PathLike, binary file or None
        Where to write the picture (:func:`planner.plots.finish`); None
        returns the Figure.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure, pathlib.Path or file
        The Figure without ``path``, else the file written.
    """
    fig = new_figure((10.0, 4.2))
    left, right = fig.subplots(1, 2)
    _draw_com_tilts(left, sensitivity)
    _draw_mismatch_tilts(right, sensitivity)
    for a in (left, right):
        a.grid(True, color="0.9", lw=0.6)
        a.set_xlim(left=0)
        a.set_ylim(bottom=0)
    s = sensitivity.settings
    fig.suptitle(title or (f"{s['case']}; {s['duration']:.3g} s simulated, "
                           f"dt = {1e3 * s['dt']:.3g} ms"), fontsize=10, x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    return finish(fig, path)


def _draw_com_tilts(left, sensitivity):
    """The left panel of :func:`plot_sensitivity`: the maximum tilt and the
    tilt at rest against each CoM offset."""
    com_kinds = sorted({r["kind"] for r in sensitivity.rows if r["kind"].startswith("com_")})
    styles = {"com_x": "#0072b2", "com_y": "#009e73", "com_z": "#d55e00"}
    largest = max([np.degrees(r["max_tilt"]) for r in sensitivity.rows
                   if r["kind"] in com_kinds or r["kind"] == "none"] + [0.0])
    scale, unit = _angle_unit(largest)
    for kind in com_kinds:
        rows = sensitivity.select(kind)
        x = [1e3 * r["value"] for r in rows]
        left.plot(x, [scale * np.degrees(r["max_tilt"]) for r in rows], "o-",
                  color=styles.get(kind, "k"), label=f"{KIND_TEXT[kind]}: max tilt")
        left.plot(x, [scale * np.degrees(r["start_tilt"]) for r in rows], "s--",
                  color=styles.get(kind, "k"), alpha=0.6, ms=4,
                  label=f"{KIND_TEXT[kind]}: at rest")
    left.set_xlabel("CoM offset from P (mm)")
    left.set_ylabel(f"tilt ({unit})")
    left.set_title("tilt against a CoM offset", fontsize=10)
    left.legend(fontsize=8, frameon=False)


def _draw_mismatch_tilts(right, sensitivity):
    """The right panel of :func:`plot_sensitivity`: the tilts and the largest
    rotation against the length mismatch."""
    mis_kinds = sorted({r["kind"] for r in sensitivity.rows if r["kind"].startswith("mismatch")})
    largest = max([np.degrees(r["max_rotation"]) for r in sensitivity.rows
                   if r["kind"] in mis_kinds] + [0.0])
    scale, unit = _angle_unit(largest)
    for kind in mis_kinds:
        rows = sensitivity.select(kind)
        x = [1e3 * r["value"] for r in rows]
        right.plot(x, [scale * np.degrees(r["max_tilt"]) for r in rows], "o-", color="#0072b2",
                   label="max tilt")
        right.plot(x, [scale * np.degrees(r["start_tilt"]) for r in rows], "s--",
                   color="#0072b2", alpha=0.6, ms=4, label="tilt at rest")
        right.plot(x, [scale * np.degrees(r["max_rotation"]) for r in rows], "^-",
                   color="#d55e00", label="max rotation (any axis)")
        right.set_title(f"rotation against a {KIND_TEXT[kind]} (+e/2, -e/2)", fontsize=10)
    right.set_xlabel("length mismatch e (mm)")
    right.set_ylabel(f"angle ({unit})")
    right.legend(fontsize=8, frameon=False)
