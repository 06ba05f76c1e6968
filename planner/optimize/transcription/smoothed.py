"""Tension rows of the smoothed motion: the tensions the drive plays, at every node.

A point-to-point plan is played smoothed by a triangular kernel of
half-width h (:mod:`planner.optimize.smoothing`).  For a piecewise-constant
jerk the smoothed motion at a node is exact in the node's state and the
jerks of the intervals within h of it (docs/theory.md, "Elastic cables"):

    a_bar = a + (R3 - L3) / (6 h^2),
    p_bar = p + (h^2 / 12) a + (R5 - L5) / (120 h^2),

R_q and L_q the moments q int_0^h (h - u)^(q - 1) j(t +- u) du of the jerk
after and before it (:func:`moment`; :func:`smoothed_state` leaves out the
position's jerk term).  These rows hold the tension rows of
:class:`~planner.optimize.transcription.rows.PathRows` (one definition) at
(p_bar, a_bar): the played motion's tensions at the nodes, which lose up to
a newton against the planned motion's where the jerk changes within the
kernel (a pull that rides tau_min on one cable while the others pull hard;
measured on p2p_general, docs/simulation.md).  The velocity and jerk do not
enter the tension rows.

Each node's rows are a stage (:mod:`planner.optimize.stagewise`) of its
state, the jerks of the ``reach`` intervals on either side (those inside
the motion: it rests before and after), the durations of the segments they
lie in and h; the nodes fall into a few patterns of which segment each of
those intervals lies in, one stage function each.  Every segment lasts at
least ``n h / reach`` (a row), so the kernel never reaches past them; the
planner chooses the reach (:func:`reach`) for the shortest segment it
expects, since each interval more on either side adds to every node's
rows and to the factorisation's fill.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..stagewise import Stage

#: The program variable of the kernel's half-width h, s (shared with the
#: smoothed targets of :mod:`planner.motions.point_to_point.program`).
KERNEL = "kernel_half"


def reach(n: int, half: float, shortest: float) -> int:
    """Intervals on either side of a node that its rows read, n per segment:
    enough for the kernel's half-width ``half`` (s) on a segment as short as
    ``shortest`` (s; the rows then hold every segment at least n ``half`` /
    reach long, which is no longer than that)."""
    return max(1, int(math.ceil(n * half / shortest - 1e-9)))


def moment(jerks, durations, half: Any, power: int, fmax) -> Any:
    """power int_0^h (h - u)^(power - 1) j(u) du for jerk pieces ``jerks``
    (in order away from the node) lasting ``durations`` (s), 0 past them:
    sum_m j_m ((h - c_m)+^power - (h - c_m+1)+^power), c_m where piece m begins."""
    total, start = 0.0, 0.0
    for j, d in zip(jerks, durations):
        total = total + j * (fmax(0.0, half - start) ** power
                             - fmax(0.0, half - start - d) ** power)
        start = start + d
    return total


def smoothed_state(p, a, before, after, before_durations, after_durations, half, fmax):
    """(p_bar, a_bar) of the module docstring at a node: state p (m) and a
    (m/s^2), the jerk pieces before and after it (away from it) and their
    durations, s; h = ``half``, s.  a_bar is exact; p_bar leaves out the
    jerk's moments (R5 - L5) / (120 h^2), millimetres at most, which moved
    the smallest smoothed tension of the examples by 2 mN at most, and
    whose terms would couple every jerk of the window in the rows' Hessian
    (with them, p2p_general's plan took 12.8 s against 5.5 s, the same
    3.3655 s long, both with rows reading n / 8 intervals on either side
    and its re-plans on 80 intervals a leg)."""
    r3 = moment(after, after_durations, half, 3, fmax)
    l3 = moment(before, before_durations, half, 3, fmax)
    return p + (half * half / 12.0) * a, a + (r3 - l3) / (6.0 * half * half)


def _pattern(n: int, K: int, r: int, k: int) -> tuple:
    """Node k's pattern: the intervals before and after it (inside 0 .. K - 1,
    away from the node), and the segments those lie in."""
    before = [m for m in range(k - 1, k - 1 - r, -1) if m >= 0]
    after = [m for m in range(k, k + r) if m < K]
    segments = sorted({m // n for m in before + after})
    return before, after, segments


def _function(rows, n: int, g: float, before: list, after: list, segments: list):
    """The stage function of one pattern on the scaled variables (p, a / g,
    the jerks / 10 g before and after, the segments' durations, h)."""
    import casadi as ca
    nb, na, ns = len(before), len(after), len(segments)
    w = ca.SX.sym("w", 6 + 3 * (nb + na) + ns + 1)
    p, a = w[0:3], g * w[3:6]
    jerks = [10.0 * g * w[6 + 3 * i:9 + 3 * i] for i in range(nb + na)]
    span = w[6 + 3 * (nb + na):6 + 3 * (nb + na) + ns]
    half = w[-1]
    seg = {s: i for i, s in enumerate(segments)}
    d_before = [span[seg[m // n]] / n for m in before]
    d_after = [span[seg[m // n]] / n for m in after]
    p_bar, a_bar = smoothed_state(p, a, jerks[:nb], jerks[nb:], d_before, d_after, half,
                                  ca.fmax)
    zero = ca.SX.zeros(3)
    return ca.Function("smoothed_tension", [w], [rows.point(p_bar, zero, a_bar, zero)])


def stages(rows, n: int, K: int, r: int, g: float, at: dict, first_row: int) -> tuple:
    """The stages of the rows at the K + 1 nodes, each reading r intervals on
    either side: (list of Stage, rows in all).  ``rows`` are the tension
    rows alone (a PathRows of the ``tension`` group, R of them a node),
    ``at`` the offsets in z of X, J, T and :data:`KERNEL`, ``first_row`` the
    stage row the first one takes; node k's rows are ``first_row + R k`` on."""
    size = rows.size
    groups: dict = {}
    for k in range(K + 1):
        before, after, segments = _pattern(n, K, r, k)
        key = (tuple(m - k for m in before), tuple(m - k for m in after),
               tuple(m // n - segments[0] for m in before + after))
        inputs = np.concatenate([at["X"] + 9 * k + np.r_[0:3, 6:9],
                                 *[at["J"] + 3 * m + np.arange(3) for m in before + after],
                                 at["T"] + np.asarray(segments), [at[KERNEL]]])
        out = first_row + size * k + np.arange(size)
        groups.setdefault(key, (before, after, segments, [], []))
        groups[key][3].append(inputs)
        groups[key][4].append(out)
    built = []
    for before, after, segments, inputs, out in groups.values():
        f = _function(rows, n, g, before, after, segments)
        built.append(Stage(f, np.column_stack(inputs), np.column_stack(out)))
    return built, size * (K + 1)
