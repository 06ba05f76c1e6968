"""Files that ship inside the package: the example problem files.

The examples are the top-level ``problems/`` folder of the repository,
installed as the package ``planner.examples`` (pyproject.toml maps it onto
that folder, so there is one copy of each file).  From a source checkout put
on ``PYTHONPATH`` without installing, ``planner.examples`` is not importable
and the folder beside the package is read instead.
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

from ..errors import InputError


def _folder():
    """The examples' folder, a :class:`importlib.resources.abc.Traversable`."""
    try:
        return resources.files("planner.examples")
    except ModuleNotFoundError:          # a source checkout, not installed
        return Path(__file__).resolve().parents[2] / "problems"


def example_names() -> list[str]:
    """Names of the example problem files, sorted, without ``.yaml``."""
    return sorted(entry.name[: -len(".yaml")] for entry in _folder().iterdir()
                  if entry.name.endswith(".yaml"))


def example_summary(name: str, width: int = 70) -> str:
    """The first sentence of an example's leading comment, cut to ``width``
    characters."""
    words = []
    for line in example_text(name).splitlines():
        if not line.startswith("#"):
            break
        words.append(line.lstrip("#").strip())
    text = " ".join(w for w in words if w)
    text = re.split(r"\. (?=[A-Z])|: ", text, maxsplit=1)[0].rstrip(".:")
    return text if len(text) <= width else text[: width - 3].rstrip() + "..."


def example_text(name: str, key=("--example",)) -> str:
    """The text of the example problem file ``name`` (``name.yaml`` also
    accepted).

    Raises
    ------
    InputError
        When there is no such example, naming ``key``, the value and the
        valid names.
    """
    names = example_names()
    stem = name[: -len(".yaml")] if name.endswith(".yaml") else name
    if stem not in names:
        raise InputError(key, "is not an example; the examples: " + ", ".join(names), name)
    return (_folder() / f"{stem}.yaml").read_text(encoding="utf-8")
