"""A varied key of a study checked against its base problem: its dotted
path into the problem (:func:`key_parts`, :func:`validate_kind`), the kind of
each value (:func:`same_kind`), no value twice (:func:`refuse_repeats`), no
two paths on one key (:func:`refuse_overlaps`).  Each refusal is an
:class:`~planner.errors.InputError` naming ``vary.<path>``."""

from __future__ import annotations

import json
import re
from typing import Any, Iterable, Sequence

from ..errors import InputError


def refuse_overlaps(names: Iterable[str]) -> None:
    """Bad input when two varied paths name one key (``motion.targets.0``
    and ``motion.targets.00``) or one lies inside the other
    (``motion.targets`` and ``motion.targets.0``): the later value would
    overwrite the earlier, and a row would be labelled with values it was
    not planned with.  Linear in the paths (a set of them and of their
    prefixes)."""
    seen: dict[tuple[str | int, ...], str] = {}
    inner: dict[tuple[str | int, ...], str] = {}
    for name in names:
        parts = tuple(key_parts(name))
        if parts in seen:
            raise InputError(("vary", name), f"names the same key as `{seen[parts]}`: vary "
                             "each key once")
        for k in range(1, len(parts)):
            if parts[:k] in seen:
                raise InputError(("vary", name), f"`{name}` lies inside `{seen[parts[:k]]}`, "
                                 "which is varied too: vary one of them")
        if parts in inner:
            raise InputError(("vary", name), f"`{inner[parts]}` lies inside `{name}`, which "
                             "is varied too: vary one of them")
        seen[parts] = name
        for k in range(1, len(parts)):
            inner.setdefault(parts[:k], name)


def canonical(value: object) -> tuple:
    """A hashable form of a value in which ``1`` and ``1.0`` are one value
    and ``True`` is not ``1``."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return (type(value).__name__, value)
    if isinstance(value, (int, float)):
        try:
            return ("number", float(value))
        except OverflowError:
            return ("number", value)
    if isinstance(value, list):
        return ("list", tuple(map(canonical, value)))
    if isinstance(value, dict):
        return ("dict", tuple(sorted((str(k), canonical(v)) for k, v in value.items())))
    return ("other", repr(value))


def refuse_repeats(key: tuple, grid: Sequence) -> None:
    """Bad input when a list of values holds one value twice (``1`` and
    ``1.0`` are one value): the table would hold that case twice."""
    first: dict[Any, int] = {}
    for i, value in enumerate(grid):
        j = first.setdefault(canonical(value), i)
        if j != i:
            raise InputError(key, f"entry {i} repeats entry {j}: each value once", value)


def is_number(x: object) -> bool:
    """Whether ``x`` is an int or a float, not a bool."""
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def key_parts(path: str) -> list:
    """A dotted key path's parts, integer parts as int (list indices)."""
    return [int(p) if re.fullmatch(r"\d+", p) else p for p in path.split(".")]


def validate_kind(problem: dict, path: str, value: object) -> bool:
    """Bad input unless ``path`` leads into ``problem`` and ``value`` has the
    kind of the value there; False when the last key of a mapping is absent
    (a key the base leaves out: the schema judges it), else True."""
    key = ("vary", path)
    node, parts = problem, key_parts(path)
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        if isinstance(node, dict) and not isinstance(part, int):
            if part not in node:
                if last:
                    return False
                raise InputError(key, f"unknown path: there is no key `{part}` under "
                                 f"`{'.'.join(map(str, parts[:depth])) or 'the top'}` "
                                 "of the base problem")
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int):
            if part >= len(node):
                raise InputError(key, f"unknown path: the list at "
                                 f"`{'.'.join(map(str, parts[:depth]))}` has {len(node)} "
                                 f"entries (from 0)")
            node = node[part]
        else:
            raise InputError(key, f"unknown path: `{'.'.join(map(str, parts[:depth + 1]))}` "
                             f"does not lead into the base problem")
    if not same_kind(node, value):
        raise InputError(key, f"has the wrong type for this key: the base problem has "
                         f"{json.dumps(node)} there", value)
    return True


def same_kind(old: object, new: object) -> bool:
    """Whether ``new`` has the kind of ``old``: a number for a number, a list of
    as many entries of the same kinds for a list, a mapping for a mapping,
    else the same type."""
    if is_number(old):
        return is_number(new)
    if isinstance(old, list):
        return isinstance(new, list) and len(new) == len(old) \
            and all(same_kind(a, b) for a, b in zip(old, new))
    if isinstance(old, dict):
        return isinstance(new, dict)
    return type(old) is type(new)
