"""Plain data for strict JSON: what every JSON the planner writes goes through.

:func:`strict` turns dicts, lists, tuples, numpy arrays and numpy scalars
into plain JSON data and a non-finite float (NaN, infinity) into None,
naming where each one stood, so that ``json.dumps(..., allow_nan=False)``
never fails on a number and never writes ``NaN`` or ``Infinity``: the
``--json`` output of every command (with its ``non_finite`` list) and the
CSV's sidecar (:func:`json_safe`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def strict(obj: object, path: str = "", bad: list | None = None) -> tuple:
    """``obj`` as plain data for strict JSON, and the dotted paths of the
    non-finite floats it held (now None): ``(data, paths)``.

    Raises
    ------
    TypeError
        For a value JSON has no form for (not a dict, list, tuple, array,
        number, text, bool or None).
    """
    bad = [] if bad is None else bad
    if isinstance(obj, dict):
        return {str(k): strict(v, f"{path}.{k}" if path else str(k), bad)[0]
                for k, v in obj.items()}, bad
    if isinstance(obj, np.ndarray):
        obj = obj.tolist()                # a list, or a number for a 0-d array
    if isinstance(obj, (list, tuple)):
        return [strict(v, f"{path}.{i}", bad)[0] for i, v in enumerate(obj)], bad
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        bad.append(path)
        return None, bad
    if obj is None or isinstance(obj, (str, int, float, bool)):
        return obj, bad
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def json_safe(obj: object) -> Any:
    """:func:`strict`'s data alone: non-finite floats become None."""
    return strict(obj)[0]
