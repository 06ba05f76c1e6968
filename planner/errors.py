"""Errors the toolkit raises for bad input.

One class, :class:`InputError`, carries everything a one-line message needs:
the file, the key path inside it, the offending value, and (when the YAML
parser knows it) the line.  The CLI prints ``str(error)`` and exits with 2.

:func:`real_array` and :func:`real_number` are the library's guard on the
kind of numbers an argument holds (a TypeError naming the argument).
"""

from __future__ import annotations

import math
import numbers
import unicodedata
from typing import Any, Sequence

import numpy as np

#: The dtype kinds of arrays of real numbers: booleans, signed and unsigned
#: integers, floats.  Not complex, object, text, bytes, dates or times.
REAL_KINDS = "biuf"

_MAX_VALUE_CHARS = 60
_MAX_JSON_TEXT = 1000

#: Names of the C0 controls people meet (the others are shown by code only).
_CONTROL_NAMES = {0x00: "NUL", 0x07: "BEL", 0x08: "BS", 0x09: "TAB", 0x0A: "LF", 0x0B: "VT",
                  0x0C: "FF", 0x0D: "CR", 0x1B: "ESC", 0x7F: "DEL", 0x85: "NEL"}


def is_unprintable(ch: str) -> bool:
    """Whether ``ch`` is a character a problem file must not hold anywhere.

    Refused: the C0 controls but tab, newline and carriage return; DEL and
    the C1 controls (U+0080..U+009F); surrogates; the noncharacters
    (U+FDD0..U+FDEF and U+xxFFFE/U+xxFFFF, e.g. U+FFFE); invisible format
    characters (zero-width spaces, bidirectional overrides, a byte-order
    mark inside the text) and the Unicode line and paragraph separators.
    """
    o = ord(ch)
    if o < 0x20:
        return ch not in "\t\n\r"
    if o < 0x7F:
        return False
    if o <= 0x9F or 0xD800 <= o <= 0xDFFF or 0xFDD0 <= o <= 0xFDEF or (o & 0xFFFE) == 0xFFFE:
        return True
    return unicodedata.category(ch) in ("Cf", "Zl", "Zp")


_SHORT_ESCAPES = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def escape_char(ch: str) -> str:
    """``ch`` as an escape, e.g. ``\\x1b``, ``\\ufffe``."""
    o = ord(ch)
    if ch in _SHORT_ESCAPES:
        return _SHORT_ESCAPES[ch]
    if o < 0x100:
        return f"\\x{o:02x}"
    return f"\\u{o:04x}" if o < 0x10000 else f"\\U{o:08x}"


def describe_char(ch: str) -> str:
    """``\\x1b (ESC)``: the escape of a character and its name."""
    name = _CONTROL_NAMES.get(ord(ch)) or unicodedata.name(ch, "")
    return escape_char(ch) + (f" ({name})" if name else "")


def one_line(text: str) -> str:
    """``text`` with newlines and other unprintable characters escaped."""
    if text.isprintable():
        return text
    return "".join(escape_char(c) if c != "\t" and (is_unprintable(c) or c in "\n\r")
                   else c for c in text)


def format_key(path: Sequence[Any]) -> str:
    """Render a key path such as ``("robot", "cables", 2, "frame")``.

    Returns ``robot.cables[2].frame``; the empty path renders as ``<top>``.
    A key that is empty, has spaces at either end or holds a control
    character (a newline...) is quoted with its characters escaped, so that
    the path stays on one line.
    """
    out = ""
    for part in path:
        if isinstance(part, int) and not isinstance(part, bool):
            out += f"[{part}]"
        else:
            text = str(part)
            if not text or text != text.strip() or not text.isprintable():
                text = repr(text)
            out += ("." if out else "") + text
    return out or "<top>"


def format_value(value: Any) -> str:
    """A short ``repr`` of a value, cut to fit on one line."""
    try:
        text = repr(value)
    except (RecursionError, ValueError):     # e.g. an int too long to print
        text = f"<{type(value).__name__}>"
    if len(text) > _MAX_VALUE_CHARS:
        text = text[: _MAX_VALUE_CHARS - 3] + "..."
    return text.replace("\n", " ")


def plain_value(value: Any) -> Any:
    """``value`` as JSON can hold it (:meth:`InputError.to_dict`).

    Text (cut to 1000 characters), booleans, None, integers below 2**53 in
    size, finite floats and lists of up to 20 of these (two levels deep)
    are kept; anything else (a mapping, NaN, a huge integer, an object)
    becomes its short ``repr`` (:func:`format_value`).
    """
    def plain(x, depth):
        if x is None or isinstance(x, bool):
            return x
        if isinstance(x, str):
            return x if len(x) <= _MAX_JSON_TEXT else x[: _MAX_JSON_TEXT - 3] + "..."
        if isinstance(x, numbers.Integral):
            if abs(x) < 2 ** 53:
                return int(x)
            raise TypeError
        if isinstance(x, numbers.Real) and math.isfinite(x):
            return float(x)
        if isinstance(x, (list, tuple)) and depth < 2 and len(x) <= 20:
            return [plain(v, depth + 1) for v in x]
        raise TypeError
    try:
        return plain(value, 0)
    except (TypeError, ValueError):
        return format_value(value)


class InputError(ValueError):
    """Bad input: a malformed robot, motion or file.

    Parameters
    ----------
    key : sequence of str or int
        Key path of the offending entry, e.g. ``("robot", "cables", 2)``.
    message : str
        What is wrong, in words.
    value : object, optional
        The offending value; left out of the message when not given.
    file : str, optional
        The file the entry came from.
    line : int, optional
        1-based line in that file.
    """

    _UNSET = object()

    def __init__(self, key: Sequence[Any], message: str, value: Any = _UNSET,
                 file: str | None = None, line: int | None = None):
        self.key = tuple(key)
        self.message = message
        self.value = value
        self.file = file
        self.line = line
        super().__init__(str(self))

    def located(self, file: str | None = None, line: int | None = None,
                prefix: Sequence[Any] = ()) -> "InputError":
        """A copy placed in ``file`` at ``line``, its key under ``prefix``."""
        return InputError(tuple(prefix) + self.key, self.message, self.value,
                          file if file is not None else self.file,
                          line if line is not None else self.line)

    def to_dict(self) -> dict:
        """The error as the JSON output's ``error`` object (docs/json.md).

        Returns
        -------
        dict
            ``file``, ``line``, ``key`` (rendered by :func:`format_key`),
            ``value`` (:func:`plain_value`), ``message`` (what is wrong)
            and ``text`` (``str(self)``, the one line printed); None where
            unknown (``value`` also when the value was null).
        """
        return {"file": None if self.file is None else str(self.file), "line": self.line,
                "key": format_key(self.key) if self.key else None,
                "value": None if self.value is self._UNSET else plain_value(self.value),
                "message": one_line(self.message), "text": str(self)}

    def __str__(self) -> str:
        where = ""
        if self.file:
            where = self.file + (f":{self.line}" if self.line else "") + ": "
        value = "" if self.value is self._UNSET else f" = {format_value(self.value)}"
        key = format_key(self.key) if self.key else ("<document>" if value else "")
        text = f"{where}{key}{value}: {self.message}" if key else f"{where}{self.message}"
        return one_line(text)


class InfeasibleError(Exception):
    """A well-formed input whose motion is infeasible: nothing was written.

    The package's one infeasibility error.  Not a ``ValueError``: the input
    was well formed (the command's exit code 1; bad input is
    :class:`InputError`, exit code 2).  Raised by :func:`planner.export_csv`
    when the verifier or the elastic gate refuses a motion, by
    :func:`planner.plan_to_files` when there is no feasible plan to write,
    and by the commands to exit with code 1.

    Parameters
    ----------
    message : str
        Which constraint, cable and time, or why the motion was refused.
    report : planner.feasibility.verify.Report, optional
        The verifier's report, when the verifier refused the motion.
    gate : planner.simulate.gate.GateResult, optional
        The elastic gate's result, when the simulation refused it.
    result : planner.feasibility.result.Result, optional
        The planner's result, when a plan was made.
    payload : dict, optional
        What a command adds to its ``--json`` output.

    Attributes
    ----------
    report, gate, result : as given, or None
    payload : dict
    """

    def __init__(self, message: str, *, report: Any = None, gate: Any = None,
                 result: Any = None, payload: dict | None = None):
        super().__init__(message)
        self.report, self.gate, self.result = report, gate, result
        self.payload = payload or {}

    @classmethod
    def of_report(cls, report: Any) -> "InfeasibleError":
        """The error for a verifier's infeasible ``report``: its first
        violation (and how many more) in the message."""
        bad = report.violations
        first = bad[0].describe() if bad else "no constraint named"
        more = f" (and {len(bad) - 1} more violated constraint(s))" if len(bad) > 1 else ""
        return cls(f"the trajectory is infeasible, not written: {first}{more}", report=report)

    @classmethod
    def of_gate(cls, gate: Any) -> "InfeasibleError":
        """The error for an elastic gate that failed (``gate.ok`` False)."""
        return cls(f"the plan does not hold on elastic cables, not written: {gate.message}",
                   gate=gate)


def real_array(x, name: str, caller: str, what: str = "an array of real numbers") -> np.ndarray:
    """``x`` as a float array, refused unless it holds real numbers.

    The guard of the public functions that take arrays: numpy casts complex
    numbers to their real part with only a ``ComplexWarning``, and converts
    text and Python objects one by one; this refuses them on the dtype of
    ``np.asarray(x)`` alone (:data:`REAL_KINDS`), with no loop over the
    elements.  Lists and tuples of floats, integers and booleans are
    accepted; an object array is refused even when it holds floats.

    Parameters
    ----------
    x : array_like
        The argument.
    name : str
        Its name, e.g. ``"p"``.
    caller : str
        The function or class refusing it, e.g. ``"cable_tensions"``.
    what : str
        What ``x`` must be, in the message.

    Returns
    -------
    ndarray of float
        ``x`` itself when it is a float64 array already (no copy).

    Raises
    ------
    TypeError
        For an array that is not of real numbers, e.g.
        ``cable_tensions: p must be an array of real numbers, got complex128``
        (the dtype, or ``str``, ``bytes``, ``None`` for those).
    ValueError
        From numpy, for a ragged list that makes no array.
    """
    arr = np.asarray(x)
    if arr.dtype.kind not in REAL_KINDS:
        got = "None" if x is None else (type(x).__name__ if isinstance(x, (str, bytes))
                                        else str(arr.dtype))
        raise TypeError(f"{caller}: {name} must be {what}, got {got}")
    return arr.astype(float, copy=False)


def real_number(x, name: str, caller: str) -> float:
    """``x`` as a float, refused unless it is one real number.

    A :class:`numbers.Real` (int, float, bool, numpy's real scalars,
    :class:`fractions.Fraction`) is taken as it is; anything else must make
    a 0-d array of real numbers (:func:`real_array`).

    Parameters
    ----------
    x : object
        The argument.
    name, caller : str
        As for :func:`real_array`.

    Returns
    -------
    float

    Raises
    ------
    TypeError
        ``Robot: mass must be a real number, got complex128``, or ``got a
        list of shape (1,)`` for an array.
    OverflowError
        For an integer too large for a float.
    """
    if isinstance(x, numbers.Real):
        return float(x)
    arr = real_array(x, name, caller, "a real number")
    if arr.ndim:
        raise TypeError(f"{caller}: {name} must be a real number, got a {type(x).__name__} "
                        f"of shape {arr.shape}")
    return float(arr)
