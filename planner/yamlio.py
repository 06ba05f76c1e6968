"""YAML reading that remembers where every key stands.

PyYAML (maintained, the de-facto parser) builds the node tree; we walk it to
construct plain data and a map from key path to line, so that an error found
later (by the schema or the physics checks) can name the line.  Duplicate
keys, which PyYAML accepts silently, are rejected.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import re

import yaml

from .errors import InputError


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, reading ``1e5`` and ``1.0e5`` as numbers.

    YAML 1.1 (PyYAML's) wants a dot and a signed exponent (``1.0e+5``) and
    takes ``1e5`` for text; YAML 1.2 and every engineer read it as 1e5.
    """


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


@dataclass
class YamlDocument:
    """Parsed YAML data with the line of every key path.

    Attributes
    ----------
    path : str
        The file name, as given.
    data : object
        Plain data: dicts, lists, str, int, float, bool, None.
    lines : dict
        Key path (tuple) -> 1-based line.
    """

    path: str
    data: object
    lines: dict = field(default_factory=dict)

    def line_of(self, key) -> int | None:
        """Line of ``key``, or of its deepest ancestor that has one."""
        key = tuple(key)
        while key:
            if key in self.lines:
                return self.lines[key]
            key = key[:-1]
        return None

    def locate(self, err: InputError) -> InputError:
        """``err`` placed in this file at the line of its key."""
        return err.located(file=self.path, line=err.line or self.line_of(err.key))


#: Largest number of YAML nodes a document may expand to (aliases included):
#: a problem file has a few hundred; this stops alias bombs.
MAX_NODES = 100_000


def _walk(loader, node, path, lines, budget=None, active=None):
    """Plain data from a node tree, recording the line of every key path.

    ``budget`` counts the nodes still allowed, ``active`` the ids of the
    collections being built (a recursive alias would re-enter one).
    """
    budget = [MAX_NODES] if budget is None else budget
    active = set() if active is None else active
    budget[0] -= 1
    if budget[0] < 0:
        raise InputError(path, f"the document expands to more than {MAX_NODES} values "
                         "(through aliases?)", line=node.start_mark.line + 1)
    lines.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
        if id(node) in active:
            raise InputError(path, "a recursive alias (an anchor used inside itself)",
                             line=node.start_mark.line + 1)
        active.add(id(node))
        try:
            if isinstance(node, yaml.SequenceNode):
                return [_walk(loader, item, path + (i,), lines, budget, active)
                        for i, item in enumerate(node.value)]
            out = {}
            for key_node, value_node in node.value:
                key = loader.construct_object(key_node, deep=True)
                if isinstance(key, (list, dict)):
                    raise InputError(path, "mapping keys must be plain names",
                                     line=key_node.start_mark.line + 1)
                if key in out:
                    raise InputError(path + (key,), "duplicate key",
                                     line=key_node.start_mark.line + 1)
                lines[path + (key,)] = key_node.start_mark.line + 1
                out[key] = _walk(loader, value_node, path + (key,), lines, budget, active)
            return out
        finally:
            active.discard(id(node))
    return loader.construct_object(node, deep=True)


def parse_yaml(text: str, path: str = "<string>") -> YamlDocument:
    """Parse YAML text; syntax errors become an :class:`InputError` with the line."""
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        lines: dict = {}
        data = None if node is None else _walk(loader, node, (), lines)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        raise InputError((), f"YAML syntax error: {exc.problem or exc.context}",
                         file=path, line=line) from None
    except InputError as err:
        raise err.located(file=path) from None
    finally:
        loader.dispose()
    return YamlDocument(path, data, lines)


def read_file(path) -> bytes:
    """The bytes of a file; an unreadable one is an :class:`InputError` naming it."""
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise InputError((), f"cannot read the file: {exc.strerror or exc}",
                         file=str(path)) from None


def decode(raw: bytes, name: str) -> str:
    """UTF-8 text of a file's bytes (a byte-order mark is tolerated)."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError((), "the file is not UTF-8 text", file=name) from None


def load_yaml(path) -> YamlDocument:
    """Read and parse a YAML file.

    Raises
    ------
    InputError
        When the file cannot be read or is not valid YAML.
    """
    return parse_yaml(decode(read_file(path), str(path)), str(path))
