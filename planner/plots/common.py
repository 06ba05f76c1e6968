"""What every figure of the package shares: its colours, its own Agg
canvas (:func:`new_figure`), how it is returned or written (:func:`finish`)
and the direct labels at the right of a panel (:func:`direct_labels`)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, IO, Optional, Union, cast

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
from numpy.typing import ArrayLike

#: Colours of the three pairs 12, 34, 56 (colour-blind safe).
PAIR_COLOURS = ("#d55e00", "#009e73", "#0072b2")
SEW_COLOUR = "#2ca02c"
SEW_EDGE = "#1b6e1b"
PI_COLOUR = "#9467bd"
PATH_COLOUR = "#e377c2"


#: Where a plot function writes its figure (:func:`finish`): a file name or
#: a binary file object.
PlotPath = Union[str, "os.PathLike[str]", IO[bytes]]
#: What a plot function returns (:func:`finish`): the figure, the file
#: written, or the file object given.
PlotOutput = Union["Figure", Path, IO[bytes]]

def new_figure(size: tuple[float, float], dpi: float = 110) -> Figure:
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


def finish(fig: Figure, path: Optional[PlotPath] = None) -> PlotOutput:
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
        return cast(IO[bytes], path)            # a binary file object
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    return out


def spread(y: ArrayLike, gap: float, lo: float, hi: float) -> np.ndarray:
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


def direct_labels(ax: Axes, items: list, fontsize: float = 8.5, x: float = 1.012) -> None:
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
    placed = spread(frac, gap, 0.5 * gap, 1.0 - 0.5 * gap)     # inside the panel's height
    for item, f, g in zip(items, frac, placed):
        text, col = item[1], item[2]
        weight = item[3] if len(item) > 3 else "normal"
        ax.annotate(text, xy=(1.0, f), xycoords="axes fraction", xytext=(x + 0.012, g),
                    textcoords="axes fraction", color=col, fontsize=fontsize, va="center",
                    ha="left", annotation_clip=False, weight=weight,
                    arrowprops=dict(arrowstyle="-", color=col, linewidth=0.6,
                                    shrinkA=0, shrinkB=0, relpos=(0.0, 0.5)))
