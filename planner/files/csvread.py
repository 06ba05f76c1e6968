"""Reading a controller CSV in chunks of rows, in flat memory.

:func:`iter_csv` reads a CSV with a header row chunk by chunk
(:data:`READ_CHUNK` rows) and refuses, with a :class:`ValueError` of one
line naming the file and the line, anything that is not a well-formed table
of finite numbers on the time grid of the format (``docs/csv-format.md``):

- bytes that are not UTF-8, control characters (NUL, ESC, a lone carriage
  return...), an empty file, a header without data rows, a missing, empty or
  repeated column name;
- a row with the wrong number of fields, a field that is not a number, a
  value that is not finite (``nan``, ``inf``, or one that overflows, such as
  ``1e400``);
- with a ``t`` column required: a first row not at t = 0, a t that repeats
  or goes backwards, and a t off the grid t_k = k h of the first step h.

:func:`windows` gives the chunks with the rows around them that
centred differences need; :func:`read_columns` the whole table at once.
Blank lines are skipped (and counted in the line numbers).
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from ..errors import describe_char
from .userfile import MAX_LINE_BYTES, line_too_long, open_regular, read_line, shown
import os

#: Rows read and parsed at a time.
READ_CHUNK = 65536

#: A row's t may differ from k h (h the first step) by this fraction of h...
GRID_STEP_TOL = 1e-6
#: ... plus this fraction of |t| (a t written with 9 significant digits).
GRID_TIME_TOL = 1e-8
#: Largest |t| of the first row, s.
FIRST_TIME_TOL = 1e-12

#: Characters no row may hold: the C0 controls but tab and line feed (a
#: carriage return only before the line feed), and DEL.
_CONTROL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f]|\r(?!\n|\\Z)")

#: Every byte but those of :data:`_CONTROL` and the carriage return: what
#: :meth:`bytes.translate` deletes to find the others fast.
_PLAIN = bytes(b for b in range(256) if b == 0x09 or b == 0x0A or 0x20 <= b < 0x7F or b > 0x7F)

_BOM = b"\xef\xbb\xbf"


class _TimeGrid:
    """The checks of the t column, row after row across chunks."""

    def __init__(self, path):
        self.path = path
        self.count = 0            # rows seen
        self.step = None          # h, the first step
        self.last = None          # t of the previous row

    def feed(self, t, lines) -> None:
        """Check the next rows' t (finite values) at file lines ``lines``."""
        if len(t) == 0:
            return
        if self.count == 0 and abs(t[0]) > FIRST_TIME_TOL:
            self._fail(lines[0], t[0], "the first row must be at t = 0 (rows at t_k = k / rate)")
        prev = np.concatenate([[-np.inf if self.last is None else self.last], t[:-1]])
        back = np.flatnonzero(t <= prev)
        second = 1 - self.count                # where row 1 (t = h) is in this chunk
        if self.step is None and 0 <= second < len(t) and t[second] > prev[second]:
            self.step = float(t[second] - t[0]) if second else float(t[second] - self.last)
        k = self.count + np.arange(len(t))
        with np.errstate(over="ignore", invalid="ignore"):     # a step near 1e308
            off: np.ndarray | list[int] = np.flatnonzero(
                np.abs(t - k * self.step) > GRID_STEP_TOL * self.step
                + GRID_TIME_TOL * np.abs(t)) if self.step else []
        first = min([len(t), *back[:1], *off[:1]])
        if len(back) and back[0] == first:
            what = ("repeats the previous row's t" if t[first] == prev[first] else
                    f"goes back from the previous row's t = {prev[first]!r}")
            self._fail(lines[first], t[first], f"t must increase row by row: it {what}")
        if first < len(t):
            self._fail(lines[first], t[first],
                       f"off the time grid t_k = k h (h = {self.step!r} s, the first step): "
                       f"t_{k[first]} = {float(k[first] * self.step)!r}")
        self.count += len(t)
        self.last = float(t[-1])

    def _fail(self, line, value, message):
        raise ValueError(f"{self.path}:{line}: column t = {float(value)!r}: {message}")


def _lines(fh, count: int, path, first_line: int) -> list:
    """Up to ``count`` byte lines of ``fh``, each at most
    :data:`planner.files.userfile.MAX_LINE_BYTES` long (else ValueError
    naming its line): a file without line feeds is never read whole."""
    lines: list[bytes] = []
    readline, limit = fh.readline, MAX_LINE_BYTES + 1
    for _ in range(count):
        line = readline(limit)
        if not line:
            break
        if len(line) == limit:
            raise line_too_long(path, first_line + len(lines))
        lines.append(line)
    return lines


def _header(path, fh, required) -> list:
    """The column names of the header line, checked."""
    raw = read_line(fh, path, 1)
    if raw.startswith(_BOM):                 # a byte-order mark is tolerated
        raw = raw[len(_BOM):]
    text = _decode(path, raw, [raw], 1)
    _refuse_controls(path, text, 1)
    text = text.rstrip("\r\n")
    names = [h.strip() for h in text.split(",")] if text.strip() else []
    if not names:
        raise ValueError(f"{path}: empty file, expected a header row")
    seen = set()
    for name in names:
        if name in seen or not name:
            raise ValueError(f"{path}:1: {'repeated' if name else 'empty'} column name "
                             f"{shown(repr(name))} in the header")
        seen.add(name)
    missing = [c for c in required if c not in seen]
    if missing:
        raise ValueError(f"{path}:1: missing column(s) {', '.join(missing)} "
                         f"(the header has {shown(', '.join(names))})")
    return names


def _decode(path, blob, raw_lines, first_line) -> str:
    """UTF-8 text of ``blob``, the byte lines ``raw_lines`` joined, or
    ValueError naming the line and byte."""
    try:
        return blob.decode("utf-8")
    except UnicodeDecodeError as exc:
        ends = np.cumsum([len(raw) for raw in raw_lines])
        n = int(np.searchsorted(ends, exc.start, side="right"))
        column = exc.start - (int(ends[n - 1]) if n else 0)
        raise ValueError(f"{path}:{first_line + n}: not UTF-8 text (byte "
                         f"0x{blob[exc.start]:02x} at byte {column + 1} of the line)") from None


def _refuse_controls(path, text, first_line, blob=None) -> None:
    """ValueError when ``text`` (lines from ``first_line`` on; ``blob``, its
    bytes, to look fast) holds a control."""
    if blob is not None:
        rest = blob.translate(None, _PLAIN)
        if not rest or (rest.count(b"\r") == len(rest) and len(rest) ==
                        blob.count(b"\r\n") + blob.endswith(b"\r")):
            return                          # nothing, or line ends CR LF
    bad = _CONTROL.search(text)
    if bad:
        line_start = text.rfind("\n", 0, bad.start()) + 1
        raise ValueError(f"{path}:{first_line + text.count(chr(10), 0, bad.start())}: control "
                         f"character {describe_char(bad.group())} at character "
                         f"{bad.start() - line_start + 1} of the line")


def _blame(path, names, rows) -> tuple:
    """(index, message) of the first (line, text) row numpy cannot parse."""
    lo, hi = 0, len(rows)                  # the first bad row lies in [lo, hi)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        try:
            _parse([text for _, text in rows[lo:mid]], len(names))
            lo = mid
        except ValueError:
            hi = mid
    lineno, text = rows[lo]
    fields = text.split(",")
    if len(fields) != len(names):
        return lo, f"{path}:{lineno}: {len(fields)} fields, the header has {len(names)}"
    for name, f in zip(names, fields):
        try:
            _parse([f], 1)
        except ValueError:
            return lo, (f"{path}:{lineno}: column {shown(name, 60)}: non-numeric value "
                        f"{shown(repr(f.strip()))}")
    return lo, f"{path}:{lineno}: not a row of numbers"


def _parse(texts, width) -> np.ndarray:
    """numpy's C parser on rows of text, shape (rows, width); ValueError if not."""
    with warnings.catch_warnings():         # "input contained no data": a blank field
        warnings.simplefilter("ignore")
        data = np.loadtxt(texts, delimiter=",", dtype=float, comments=None, ndmin=2)
    if data.shape != (len(texts), width):
        raise ValueError("wrong number of fields")
    return data


def _chunk(path, names, raw_lines, first_line, grid):
    """Parse one chunk of byte lines: (data (n, columns), file line of each row)."""
    blob = b"".join(raw_lines)
    text = _decode(path, blob, raw_lines, first_line)
    _refuse_controls(path, text, first_line, blob)
    texts = text.split("\n")[:len(raw_lines)]
    if all(x and not x.isspace() for x in texts):        # no blank line: the fast way
        rows = None
        lines = first_line + np.arange(len(texts), dtype=np.int64)
    else:
        rows = [(first_line + n, x) for n, x in enumerate(texts) if x.strip()]
        texts = [x for _, x in rows]
        lines = np.array([n for n, _ in rows], dtype=np.int64)
        if not rows:
            return np.empty((0, len(names))), lines
    try:
        data = _parse(texts, len(names))
    except ValueError:
        rows = rows or list(zip(lines.tolist(), texts))
        r, message = _blame(path, names, rows)
        if r:                               # the rows before it may be wrong already
            _validate_values(path, names, _parse([x for _, x in rows[:r]], len(names)),
                          lines[:r], grid)
        raise ValueError(message) from None
    _validate_values(path, names, data, lines, grid)
    return data, lines


def _validate_values(path, names, data, lines, grid) -> None:
    """ValueError at the first row with a value that is not finite or a t
    off the grid (``grid`` None: no time grid)."""
    finite = np.isfinite(data)
    bad_rows = np.flatnonzero(~finite.all(axis=1))
    r = int(bad_rows[0]) if len(bad_rows) else len(data)
    if grid is not None:                    # an earlier bad t is blamed first
        grid.feed(data[:r, names.index("t")], lines[:r])
    if r < len(data):
        c = int(np.flatnonzero(~finite[r])[0])
        raise ValueError(f"{path}:{lines[r]}: column {shown(names[c], 60)}: non-finite value "
                         f"{float(data[r, c])!r}")


def iter_csv(path: str | os.PathLike, required: Sequence[str] = ("t",),
             chunk_rows: int = READ_CHUNK):
    """Read a CSV with a header row in chunks, checking it as it goes.

    Parameters
    ----------
    path : str or os.PathLike
    required : sequence of str
        Columns that must be present; with ``t`` among them the time grid
        is checked (module docstring).
    chunk_rows : int
        Lines read at a time.

    Yields
    ------
    names : list of str
        The header's column names, the first item only.
    (data, lines) : ndarray, shape (n, columns), and ndarray of int, shape (n,)
        Then, per chunk: the values (columns in file order) and the file line
        of every row.

    Raises
    ------
    ValueError
        One line naming the file and the line (module docstring), when the
        file is read that far.
    """
    path = Path(path)
    try:
        fh = open_regular(path)
    except OSError as exc:
        raise ValueError(f"{path}: cannot read the file: {exc.strerror or exc}") from None
    with fh:
        try:
            names = _header(path, fh, required)
            yield names
            grid = _TimeGrid(path) if "t" in required else None
            first_line, rows = 2, 0
            while True:
                raw = _lines(fh, chunk_rows, path, first_line)
                if not raw:
                    break
                data, lines = _chunk(path, names, raw, first_line, grid)
                first_line += len(raw)
                rows += len(data)
                if len(data):
                    yield data, lines
        except OSError as exc:
            raise ValueError(f"{path}: cannot read the file: {exc.strerror or exc}") from None
    if not rows:
        raise ValueError(f"{path}: no data rows after the header")


def windows(chunks: Iterable[tuple[np.ndarray, np.ndarray]], overlap: int):
    """Chunks of rows with up to ``overlap`` rows of each neighbour around them.

    Parameters
    ----------
    chunks : iterable of (ndarray (n, columns), ndarray (n,))
        The chunks of :func:`iter_csv` (after its first item, the names).
    overlap : int
        Rows borrowed on each side (fewer at the ends of the file).

    Yields
    ------
    data : ndarray, shape (m, columns)
    lines : ndarray of int, shape (m,)
    keep : slice
        The rows of ``data`` this window stands for: every row of the file
        is in exactly one window's ``keep``, in order; the rows around it
        (``overlap`` on each side, unless at an end of the file) are context.
    last : bool
        Whether this window holds the last row of the file.
    """
    buf, buf_lines, start = None, None, 0
    for data, lines in chunks:
        buf = data if buf is None else np.concatenate([buf, data])
        buf_lines = lines if buf_lines is None else np.concatenate([buf_lines, lines])
        stop = len(buf) - overlap
        if stop > start:
            yield buf, buf_lines, slice(start, stop), False
            cut = stop - overlap if stop > overlap else 0
            buf, buf_lines, start = buf[cut:], buf_lines[cut:], stop - cut
    if buf is not None:
        yield buf, buf_lines, slice(start, len(buf)), True


def read_columns(path: str | os.PathLike, required: Sequence[str] = ("t",)) -> dict:
    """Every column of a CSV, whole (see :func:`iter_csv`).

    Returns
    -------
    dict of str -> ndarray, shape (N,)
        Every column of the file, in file order.
    """
    reader = iter_csv(path, required)
    names = next(reader)
    data = np.concatenate([d for d, _ in reader])
    return {name: np.ascontiguousarray(data[:, c]) for c, name in enumerate(names)}
