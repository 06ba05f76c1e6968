"""The stops of a point-to-point plan checked before any solve.

Owns :func:`unusable_stop`: the rest ends must be rest poses inside the
static workspace, and no target may violate a position constraint
(:data:`~planner.motions.point_to_point.settings.POSITION_CONSTRAINTS`) by
itself, since no motion could then reach it.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ...feasibility.constraints import limit
from ...feasibility.verify import verify
from ...robot.kinetostatics import evaluate
from ...robot.workspace import in_static_workspace
from ..baseline import pendulum_acceleration
from .settings import POSITION_CONSTRAINTS


def unusable_stop(robot, start, end, targets, start_at_rest: bool = True) -> Optional[str]:
    """None when the stops can be used, else the reason (one line).

    Parameters
    ----------
    robot : Robot
    start, end : ndarray, shape (3,)
        The rest ends, m.
    targets : ndarray, shape (P, 3)
        The zero-velocity targets, m.
    start_at_rest : bool
        False for a start in motion, which need not be a rest pose.

    Returns
    -------
    str or None
    """
    lo = limit(robot, "tension")[0]
    for name, p in (("start", start), ("end", end))[0 if start_at_rest else 1:]:
        if not in_static_workspace(robot, p, lo)[0]:
            worst = evaluate(robot, p, np.zeros(3)).tensions[0]
            i = int(np.nanargmin(worst))
            return (f"the {name} {np.round(p, 4).tolist()} must be a rest pose inside the "
                    f"static workspace with every tension >= {lo:g} N, but at rest cable "
                    f"{i + 1} would carry {worst[i]:.4g} N")
    for k, p in enumerate(targets):
        rep = verify(robot, [0.0], p[None, :], pendulum_acceleration(robot, p)[None, :])
        for name in POSITION_CONSTRAINTS:
            c = rep.constraints.get(name)
            if c is not None and not c.satisfied:
                return (f"target {k + 1} {np.round(p, 4).tolist()} is out of reach: "
                        f"{name} is violated there at {c.where} by {-c.margin:.4g} {c.unit} "
                        f"(a position constraint: no motion can reach it)")
    return None
