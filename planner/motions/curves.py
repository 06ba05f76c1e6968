"""Reference closed curves for optimised periodic motions.

Each curve is a function of the phase phi in [0, 2 pi) returning points of
shape (N, 3), m.  The optimiser of :mod:`planner.motions.periodic_opt` looks
for the feasible periodic trajectory closest to it; the curve itself need not
be feasible, nor smooth.
"""

from __future__ import annotations
from typing import Callable, Optional

import numpy as np
from numpy.typing import ArrayLike


def ellipse(center: ArrayLike, u: ArrayLike, v: ArrayLike) -> Callable:
    """p = c + u cos(phi) + v sin(phi)."""
    c, u, v = (np.asarray(x, dtype=float) for x in (center, u, v))
    return lambda phi: c + np.outer(np.cos(phi), u) + np.outer(np.sin(phi), v)


def figure_eight(center: ArrayLike, u: ArrayLike, v: ArrayLike) -> Callable:
    """Lemniscate of Gerono: p = c + u sin(phi) + v sin(phi) cos(phi).

    ``u`` spans the two lobes (half-width), ``v`` their height (twice the
    half-height).  The crossing is at c, passed at phi = 0 and pi.
    """
    c, u, v = (np.asarray(x, dtype=float) for x in (center, u, v))
    return lambda phi: c + np.outer(np.sin(phi), u) + np.outer(np.sin(phi) * np.cos(phi), v)


def rounded_square(center: ArrayLike, u: ArrayLike, v: ArrayLike,
                   exponent: float = 4.0) -> Callable:
    """A superellipse |x|^n + |y|^n = 1 in the frame (u, v): a square with
    rounded corners for n = 4 (a circle for n = 2)."""
    c, u, v = (np.asarray(x, dtype=float) for x in (center, u, v))
    e = 2.0 / exponent

    def curve(phi):
        cos, sin = np.cos(phi), np.sin(phi)
        return (c + np.outer(np.sign(cos) * np.abs(cos) ** e, u)
                + np.outer(np.sign(sin) * np.abs(sin) ** e, v))

    return curve


def through_points(points: ArrayLike, phases: Optional[ArrayLike] = None) -> Callable:
    """A closed C2 curve through ``points`` (K, 3) at ``phases`` (fractions of
    the period in [0, 1), increasing; default evenly spaced): the periodic
    cubic spline, coordinate by coordinate."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    k = len(pts)
    if k < 3:
        raise ValueError("a closed curve through points needs at least 3 points")
    s = np.arange(k) / k if phases is None else np.asarray(phases, dtype=float)
    if s.shape != (k,) or np.any(np.diff(s) <= 0) or s[0] < 0 or s[-1] >= 1:
        raise ValueError("phases must be increasing fractions in [0, 1), one per point")
    h = np.diff(np.append(s, s[0] + 1.0))                 # spacing, wrapping around
    # Periodic cubic spline: solve for the second derivatives m (K, 3).
    a = np.zeros((k, k))
    rhs = np.zeros((k, 3))
    for i in range(k):
        prev, nxt = (i - 1) % k, (i + 1) % k
        a[i, prev] += h[prev] / 6
        a[i, i] += (h[prev] + h[i]) / 3
        a[i, nxt] += h[i] / 6
        rhs[i] = (pts[nxt] - pts[i]) / h[i] - (pts[i] - pts[prev]) / h[prev]
    m = np.linalg.solve(a, rhs)

    def curve(phi):
        x = np.mod(np.asarray(phi, dtype=float) / (2 * np.pi), 1.0)
        i = (np.searchsorted(s, x, side="right") - 1) % k
        dx = np.mod(x - s[i], 1.0)
        hi = h[i][:, None]
        j = (i + 1) % k
        t0, t1 = (hi - dx[:, None]) / hi, dx[:, None] / hi
        return (t0 * pts[i] + t1 * pts[j]
                + ((t0 ** 3 - t0) * m[i] + (t1 ** 3 - t1) * m[j]) * hi ** 2 / 6)

    return curve
