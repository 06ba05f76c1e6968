"""The state a case of a run starts from, and its modes, remembered.

A run starts each case hanging still in its own static equilibrium (a
least-squares solve, :func:`.model.equilibrium`) or moving as the CSV's
first row says, and sizes its step from the case's modes there
(:func:`.model.modes`).  Neither depends on the damping (the platform is at
rest, every rate zero), and the runs a plan is gated with start from the
same row: the damping range's cases share one solve, and the gates of a
back-off ladder (:func:`planner.solve.solve`) solve it once.  Each result
is kept under the exact bytes of what it depends on, so a remembered one
is the same to the bit as a new one.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from .model import Model, equilibrium, modes

#: Start states kept (the last ones used).
CACHE_SIZE = 64

_CACHE: "OrderedDict[bytes, tuple]" = OrderedDict()


def case_start(model: Model, k: int, p: np.ndarray, l0: np.ndarray, at_rest: bool) -> tuple:
    """Where case k of ``model`` starts and its modes there.

    Parameters
    ----------
    model : Model
    k : int
        The case.
    p : ndarray, shape (3,)
        The CSV's first position, m.
    l0 : ndarray, shape (6,)
        The case's unstretched lengths there, m.
    at_rest : bool
        In static equilibrium near ``p`` (else at ``p`` with the plan's
        attitude, moving).

    Returns
    -------
    x : ndarray, shape (3,)
        G, m.
    q : ndarray, shape (4,)
        Attitude.
    residual : float
        The equilibrium's force and torque residual, N (0 when moving).
    omega_max, omega_axial : float
        The highest mode and the axial one, rad/s.

    Raises
    ------
    ValueError
        When there is no static equilibrium near ``p``
        (:func:`.model.equilibrium`).
    """
    robot = model.robot
    key = np.concatenate([model.frame.ravel(), model.bc[k].ravel(), model.ea[k],
                          model.inertia[k].ravel(), model.delta[k], p, l0,
                          [model.masses[k], robot.gravity, robot.scale, float(at_rest)]]).tobytes()
    if key in _CACHE:
        _CACHE.move_to_end(key)
    else:
        if at_rest:
            x, q, res = equilibrium(model, k, p + model.delta[k], l0)
        else:
            x, q, res = p + model.delta[k], np.array([1.0, 0, 0, 0]), 0.0
        freq, axial = modes(model, k, x, q, l0)
        _CACHE[key] = (np.array(x), np.array(q), float(res), float(freq[-1]), float(axial))
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    x, q, res, omega_max, axial = _CACHE[key]
    return x.copy(), q.copy(), res, omega_max, axial
