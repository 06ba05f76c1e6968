"""Figures (matplotlib, imported only when a plot is asked for).

Every plot function of the package takes ``path=None`` and returns the
matplotlib Figure when no path is given (a notebook shows it), or writes
the picture to ``path`` and returns the file written (:func:`finish`).

- :func:`plot_workspace` (:mod:`~planner.plots.workspace`): the static and
  reachable workspaces, plane Pi, the quadric Sigma, the interference planes.
- :func:`plot_plan` (:mod:`~planner.plots.plan`): a planned motion: its path
  against the static workspace, the cable tensions, the winches and every
  constraint margin (:func:`plan_margins`, :mod:`~planner.plots.margins`,
  gives the margin curves it draws; :mod:`~planner.plots.pathview` draws
  its path of P in 3D and from above).
- :func:`plot_simulation`, :func:`plot_sensitivity`
  (:mod:`~planner.plots.simulation`): an elastic simulation
  (:mod:`planner.simulate`, which re-exports them).
- :mod:`~planner.plots.common` (colours, :func:`new_figure`, :func:`finish`,
  :func:`direct_labels`) and :mod:`~planner.plots.scene` (the 3D scene of the
  robot, :func:`draw_scene`): what the figures share.

No function here touches pyplot or the global backend: figures are built on
an Agg canvas directly, so plotting works headless and never changes the
backend of a caller who uses pyplot interactively.
"""

from __future__ import annotations

from .common import (PAIR_COLOURS, PATH_COLOUR, PI_COLOUR, SEW_COLOUR, SEW_EDGE, direct_labels,
                     finish, new_figure)
from .margins import PLAN_POINTS, MarginCurve, plan_margins
from .plan import (CONSTRAINT_COLOURS, INSIDE_COLOUR, OUTSIDE_COLOUR, PATH_POINTS, SHORT_NAMES,
                   VIOLATION_COLOUR, plot_plan)
from .scene import draw_scene
from .simulation import CABLE_COLOURS, CABLE_STYLES, plot_sensitivity, plot_simulation
from .workspace import INTERFERENCE_COLOUR, SIGMA_COLOUR, plot_workspace

__all__ = ["CABLE_COLOURS", "CABLE_STYLES", "CONSTRAINT_COLOURS", "INSIDE_COLOUR",
           "INTERFERENCE_COLOUR", "MarginCurve", "OUTSIDE_COLOUR", "PAIR_COLOURS", "PATH_COLOUR",
           "PATH_POINTS", "PI_COLOUR", "PLAN_POINTS", "SEW_COLOUR", "SEW_EDGE", "SHORT_NAMES",
           "SIGMA_COLOUR", "VIOLATION_COLOUR", "direct_labels", "draw_scene", "finish",
           "new_figure", "plan_margins", "plot_plan", "plot_sensitivity", "plot_simulation",
           "plot_workspace"]
