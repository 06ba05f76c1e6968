"""3-vectors as tuples of components, for formulas written once.

The kinetostatics and the cable-length rates are written on 3-tuples whose
components are numpy arrays (one entry per sample) or CasADi scalars; these
few operations serve both, so numpy evaluations and CasADi expressions come
from one definition.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np


def sub(a: tuple, b: tuple) -> tuple:
    """a - b."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def dot(a: tuple, b: tuple) -> Any:
    """a . b."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: tuple, b: tuple) -> tuple:
    """a x b."""
    return (a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0])


def scale(s: Any, a: tuple) -> tuple:
    """s a, for a scalar s."""
    return (s * a[0], s * a[1], s * a[2])


def add(*vs) -> tuple:
    """The sum of the vectors."""
    return tuple(sum(v[i] for v in vs) for i in range(3))


def const(v: np.ndarray) -> tuple:
    """A numeric 3-vector (array_like) as a tuple of floats."""
    return tuple(float(x) for x in v)
