"""YAML reading that remembers where every key stands.

PyYAML (maintained, the de-facto parser) builds the node tree; we walk it to
construct plain data and a map from key path to line, so that an error found
later (by the schema or the physics checks) can name the line.  Duplicate
keys, which PyYAML accepts silently, are rejected.

Hostile files are refused with one :class:`InputError` each, never a
traceback: a file that is not a regular file (a FIFO, a device); a file
larger than :data:`MAX_FILE_BYTES`; bytes that are not
UTF-8; an unprintable character anywhere, comments included
(:func:`planner.errors.is_unprintable`); nesting deeper than
:data:`MAX_DEPTH`; more than :data:`MAX_NODES` values; tags other than the
plain ones (``!!str``, ``!!int``, ``!!float``, ``!!bool``, ``!!null``,
``!!seq``, ``!!map``), a tag that contradicts its node (``!!seq`` on a
mapping) or whose constructor fails on the value (``!!float 'abc'``); an
integer literal longer than :data:`MAX_INT_DIGITS` digits.  Mapping keys
are text: ``3:`` or ``yes:`` is the key ``"3"`` or ``"yes"``.
"""

from __future__ import annotations

import errno
import re
from dataclasses import dataclass, field
from typing import Sequence

import yaml

from ..errors import InputError, describe_char, is_unprintable
from .userfile import read_bounded
import os

#: Largest problem file read, bytes (a problem file has a few kB).
MAX_FILE_BYTES = 1 << 20

#: Deepest nesting of lists and mappings (a problem file needs 4).
MAX_DEPTH = 64

#: Largest number of YAML nodes a document may hold or expand to (aliases
#: included): a problem file has a few hundred; this stops alias bombs.
MAX_NODES = 100_000

#: Longest integer literal, digits (Python refuses to read longer ones).
MAX_INT_DIGITS = 4300

_STD = "tag:yaml.org,2002:"
_SCALAR_TAGS = {_STD + t for t in ("str", "int", "float", "bool", "null")}
_KIND = {yaml.ScalarNode: "a single value", yaml.SequenceNode: "a list",
         yaml.MappingNode: "a mapping"}
_TAG_KIND = {_STD + "seq": yaml.SequenceNode, _STD + "map": yaml.MappingNode,
             **{t: yaml.ScalarNode for t in _SCALAR_TAGS}}


def _tag_name(tag: str) -> str:
    """``!!float`` for ``tag:yaml.org,2002:float``; other tags as written."""
    return "!!" + tag[len(_STD):] if tag.startswith(_STD) else tag


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, reading ``1e5`` and ``1.0e5`` as numbers.

    YAML 1.1 (PyYAML's) wants a dot and a signed exponent (``1.0e+5``) and
    takes ``1e5`` for text; YAML 1.2 and every engineer read it as 1e5.
    Dates (``2024-01-31``) stay text: no key takes a date.

    The composer bounds the nesting (:data:`MAX_DEPTH`) and the number of
    nodes (:data:`MAX_NODES`) before it recurses, so that a hostile file
    meets an :class:`InputError` and not Python's recursion limit.
    """

    def __init__(self, stream):
        super().__init__(stream)
        self._path: list = []
        self._nodes = 0

    def compose_node(self, parent, index):
        pushed = parent is not None
        if pushed:
            self._path.append(index if isinstance(index, int)
                              else index.value if isinstance(index, yaml.ScalarNode)
                              else "?")
        try:
            self._nodes += 1
            if len(self._path) > MAX_DEPTH or self._nodes > MAX_NODES:
                line = self.peek_event().start_mark.line + 1
                what = (f"lists and mappings nest more than {MAX_DEPTH} levels deep"
                        if len(self._path) > MAX_DEPTH else
                        f"the document holds more than {MAX_NODES} values")
                raise InputError(_outer(self._path), what, line=line)
            return super().compose_node(parent, index)
        finally:
            if pushed:
                self._path.pop()


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))
_Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != _STD + "timestamp"]
    for first, resolvers in _Loader.yaml_implicit_resolvers.items()}


def _outer(path) -> tuple:
    """The first keys of a deep key path: where a too-deep value starts."""
    path = tuple(path)
    return path[:6]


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

    def line_of(self, key: Sequence) -> int | None:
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


def _walk(loader, node, path, lines, budget=None, active=None):
    """Plain data from a node tree, recording the line of every key path.

    ``budget`` counts the nodes still allowed, ``active`` the ids of the
    collections being built (a recursive alias would re-enter one).
    """
    budget = [MAX_NODES] if budget is None else budget
    active = set() if active is None else active
    budget[0] -= 1
    line = node.start_mark.line + 1
    if budget[0] < 0:
        raise InputError(path, f"the document expands to more than {MAX_NODES} values "
                         "(through aliases?)", line=line)
    if len(path) > MAX_DEPTH:
        raise InputError(_outer(path), f"lists and mappings nest more than {MAX_DEPTH} "
                         "levels deep (through aliases?)", line=lines.get(_outer(path), line))
    lines.setdefault(path, line)
    _validate_tag(node, path)
    if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
        if id(node) in active:
            raise InputError(path, "a recursive alias (an anchor used inside itself)",
                             line=line)
        active.add(id(node))
        try:
            if isinstance(node, yaml.SequenceNode):
                return [_walk(loader, item, path + (i,), lines, budget, active)
                        for i, item in enumerate(node.value)]
            out = {}
            for key_node, value_node in node.value:
                key_line = key_node.start_mark.line + 1
                if not isinstance(key_node, yaml.ScalarNode):
                    raise InputError(path, "mapping keys must be plain names, not "
                                     + _KIND[type(key_node)], line=key_line)
                # Keys are text as written: `3:` and `yes:` are "3" and "yes".
                key = key_node.value
                if key in out:
                    raise InputError(path + (key,), "duplicate key", line=key_line)
                lines[path + (key,)] = key_line
                out[key] = _walk(loader, value_node, path + (key,), lines, budget, active)
            return out
        finally:
            active.discard(id(node))
    return _scalar(loader, node, path)


def _validate_tag(node, path) -> None:
    """Refuse a tag outside the plain ones, or one that contradicts its node."""
    kind = _TAG_KIND.get(node.tag)
    line = node.start_mark.line + 1
    if kind is None:
        if isinstance(node, yaml.ScalarNode) and node.tag in (_STD + "merge", _STD + "value"):
            return                         # `<<` or `=` written as plain text
        raise InputError(path, f"the tag {_tag_name(node.tag)} is not taken here: a problem "
                         "file holds numbers, text, true/false, null, lists and mappings",
                         line=line)
    if kind is not type(node):
        raise InputError(path, f"the tag {_tag_name(node.tag)} marks {_KIND[kind]}, but the "
                         f"value is {_KIND[type(node)]}", line=line)


def _scalar(loader, node, path):
    """The value of a scalar node, as its tag reads it."""
    tag, text = node.tag, node.value
    if tag not in _SCALAR_TAGS:                 # implicit `<<` or `=`: the text itself
        return text
    if tag == _STD + "int":
        digits = sum(c.isdigit() for c in text)
        if digits > MAX_INT_DIGITS:
            raise InputError(path, f"an integer of {digits} digits is too long to read (at "
                             f"most {MAX_INT_DIGITS})", text, line=node.start_mark.line + 1)
    try:
        return loader.construct_object(node, deep=True)
    except (ValueError, TypeError, KeyError, AttributeError, OverflowError,
            yaml.YAMLError):
        raise InputError(path, f"the tag {_tag_name(tag)} cannot read this value",
                         text, line=node.start_mark.line + 1) from None


_SUSPECT = re.compile(r"[^\t\n\r\x20-\x7e]")
_BREAK = re.compile(r"\r\n|\r|\n")


def _unprintable(text: str):
    """(offset, character) of the first unprintable character, or None."""
    for match in _SUSPECT.finditer(text):
        if is_unprintable(match.group()):
            return match.start(), match.group()
    return None


def _refuse_unprintable(text: str, path: str) -> None:
    """An :class:`InputError` at the line and column of the first unprintable
    character, naming the key of that line when the rest of the file parses."""
    found = _unprintable(text)
    if found is None:
        return
    pos, ch = found
    breaks = list(_BREAK.finditer(text, 0, pos))
    line = len(breaks) + 1
    column = pos - (breaks[-1].end() if breaks else 0) + 1
    key = ()
    try:                                       # the key on that line, if any
        clean = "".join(" " if is_unprintable(c) else c for c in text)
        doc = _parse(clean, path)
        on_line = [k for k, n in doc.lines.items() if n == line and k]
        key = min(on_line, key=len) if on_line else ()
    except InputError:
        pass
    raise InputError(key, f"column {column}: the unprintable character {describe_char(ch)} "
                     "is not allowed anywhere in a problem file, comments included; "
                     "delete it", file=path, line=line)


def _parse(text: str, path: str) -> YamlDocument:
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        lines: dict = {}
        data = None if node is None else _walk(loader, node, (), lines)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        column = f" at column {mark.column + 1}" if mark is not None else ""
        problem = exc.problem or exc.context
        if "'\\t'" in str(problem):
            problem += " (a tab: the YAML reader takes spaces, not tabs, to indent and " \
                "between a value and its comment)"
        raise InputError((), f"YAML syntax error{column}: {problem}",
                         file=path, line=line) from None
    except yaml.YAMLError as exc:               # e.g. a reader error without a mark
        raise InputError((), f"YAML error: {exc}", file=path) from None
    except RecursionError:                      # not expected past MAX_DEPTH; kept as a net
        raise InputError((), f"lists and mappings nest too deeply (at most {MAX_DEPTH} "
                         "levels)", file=path) from None
    except InputError as err:
        raise err.located(file=path) from None
    finally:
        loader.dispose()
    return YamlDocument(path, data, lines)


def parse_yaml(text: str, path: str = "<string>") -> YamlDocument:
    """Parse YAML text; every refusal is an :class:`InputError` with the line.

    Unprintable characters are refused before parsing (with their line,
    column and escape, e.g. ``\\x1b (ESC)``), then syntax errors, tags,
    nesting and sizes as the module says.
    """
    _refuse_unprintable(text, path)
    return _parse(text, path)


def read_file(path: str | os.PathLike) -> bytes:
    """The bytes of a file; an unreadable one, one that is not a regular
    file (a FIFO, a device: :func:`planner.files.userfile.open_regular`), or one
    larger than :data:`MAX_FILE_BYTES` is an :class:`InputError` naming it."""
    try:
        return read_bounded(path, MAX_FILE_BYTES)
    except OSError as exc:
        if exc.errno == errno.EFBIG:
            raise InputError((), f"the file is larger than {MAX_FILE_BYTES // 1024} kB: not "
                             "a problem file", file=str(path)) from None
        raise InputError((), f"cannot read the file: {exc.strerror or exc}",
                         file=str(path)) from None
    except ValueError as exc:                   # e.g. a NUL byte in the name
        raise InputError((), f"cannot read the file: {exc}", file=str(path)) from None


def decode(raw: bytes, name: str) -> str:
    """UTF-8 text of a file's bytes (a byte-order mark is tolerated)."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        start = exc.start + (3 if raw.startswith(b"\xef\xbb\xbf") else 0)
        head = raw[:start]
        line = head.count(b"\n") + 1
        column = len(head[head.rfind(b"\n") + 1:].decode("utf-8", "replace")) + 1
        raise InputError((), f"column {column}: the byte 0x{raw[start]:02x} is not UTF-8 "
                         "text; save the file as UTF-8", file=name, line=line) from None


def load_yaml(path: str | os.PathLike) -> YamlDocument:
    """Read and parse a YAML file.

    Raises
    ------
    InputError
        When the file cannot be read or is not valid YAML.
    """
    return parse_yaml(decode(read_file(path), str(path)), str(path))
