"""One small JSON file per finished case: what makes a study resumable.

A study (:mod:`planner.studies.sweep`, :mod:`planner.studies.reach`) keys each case by
:func:`case_key`, the SHA-256 of its resolved problem as canonical JSON, and
keeps each finished case's row in ``<folder>/<key>.json``.  A row is
written to a temporary file in the same folder and renamed onto its name
(:func:`os.replace`, atomic on POSIX), so a process killed at any moment
(``kill -9`` included) leaves every file either whole or absent: a rerun
finds the finished cases and runs only the others, and no row is ever
half-written or twice present.  Floats are stored as JSON numbers (the
shortest repr that reads back to the same double; NaN as ``NaN``), so a
row read back is bit-identical to the row computed.

One study at a time writes a folder: :class:`CaseCache` holds an exclusive
lock on ``<folder>/.lock`` while it is open, a :class:`filelock.FileLock`
taken without waiting (:func:`planner.files.atomic.take_lock`: a regular
file, never opened through a link, never a FIFO).

A row on disk is untrusted input: :meth:`CaseCache.get` reads only a
regular file of at most :data:`MAX_ROW_BYTES`, and only a row whose every
field has its type (:func:`validate_row`) counts; anything else is a miss --
the case runs again and its row replaces the file -- and is counted in
:attr:`CaseCache.rejected`, so the command says so once.  The cache
removes only what it wrote: its own temporary files, by their exact name.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
from typing import Optional

from ..files.atomic import GUARD, take_lock
from ..errors import InputError
from ..files.userfile import read_bounded

#: Largest row file read, bytes (a reach row with its warm start is under 64 kB).
MAX_ROW_BYTES = 4 << 20
#: The statuses a stored row may have (rows of status ``error`` are never stored).
STORED_STATUSES = ("feasible", "infeasible", "bad input")
#: Names of the temporary files :meth:`CaseCache.put` writes.
_TEMP = re.compile(r"\.tmp-[0-9a-f]{64}-[0-9]+")


def canonical_json(data) -> str:
    """``data`` as canonical JSON: sorted keys, no spaces, floats by repr."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                      allow_nan=False)


def case_key(data) -> str:
    """The key of a resolved problem mapping: 64 hex digits of SHA-256 of
    :func:`canonical_json`."""
    return hashlib.sha256(canonical_json(data).encode("ascii")).hexdigest()


class CaseCache:
    """The finished cases of a study, in a folder (made if missing).

    Use as a context manager: entering takes the folder's lock (a second
    study on the same folder is bad input) and removes temporary files
    that a killed run left behind.

    Parameters
    ----------
    folder : str or os.PathLike
    key : tuple
        The option that named the folder, for errors (e.g. ``("--output",)``).
    """

    def __init__(self, folder, key=("cache",)):
        self.folder = os.fspath(folder)
        self.key = tuple(key)
        self._lock = None
        self._made = False
        #: (key, reason) of every stored file :meth:`get` did not accept.
        self.rejected = []

    def rejected_text(self) -> str:
        """One line on the rows :meth:`get` refused ("" when none): how
        many, and the first one's reason."""
        if not self.rejected:
            return ""
        key, reason = self.rejected[0]
        count = len(self.rejected)
        return (f"{self.folder}: {count} stored row{'s' if count > 1 else ''} not valid, run "
                f"again (the first, {key[:12]}...: {reason})")

    def __enter__(self):
        lock = os.path.join(self.folder, ".lock")
        try:
            os.makedirs(os.path.dirname(os.path.abspath(self.folder)), exist_ok=True)
            with GUARD:                   # made, locked and registered as one step
                try:
                    os.mkdir(self.folder)
                    self._made = True     # removed again if no row is stored (a signal too)
                    GUARD.dirs.append(self.folder)
                except FileExistsError:
                    self._made = False
                self._lock = take_lock(lock, self.folder, timeout=0)
                if self._made:
                    GUARD.temps.add(lock)     # a signal before the first row removes it
        except TimeoutError:
            self._forget(remove=False)    # the other study's folder and lock stay
            raise InputError(self.key, "another study is writing this cache folder now",
                             self.folder) from None
        except OSError as exc:
            self._forget(remove=True)
            raise InputError(self.key, f"the cache folder cannot be used: "
                             f"{exc.strerror or exc}", self.folder) from None
        for name in os.listdir(self.folder):
            if _TEMP.fullmatch(name):
                path = os.path.join(self.folder, name)
                if os.path.isfile(path) and not os.path.islink(path):
                    os.unlink(path)
        return self

    def __exit__(self, *exc):
        self._forget(remove=self._lock is not None and not self.keys())
        if self._lock is not None:
            self._lock.release()          # after any removal
            self._lock = None
        return False

    def _forget(self, remove: bool) -> None:
        """Drop this cache's folder from the signal guard; with ``remove``,
        first remove it and its lock if this cache made it and holds its
        lock (a study that failed before its first row leaves nothing
        behind; another study's folder is never touched)."""
        if not self._made:
            return
        lock = os.path.join(self.folder, ".lock")
        with GUARD:
            if remove:
                with contextlib.suppress(OSError):
                    os.unlink(lock)
                with contextlib.suppress(OSError):
                    os.rmdir(self.folder)
            GUARD.temps.discard(lock)
            if self.folder in GUARD.dirs:
                GUARD.dirs.remove(self.folder)
        self._made = False

    def path(self, key: str) -> str:
        return os.path.join(self.folder, key + ".json")

    def get(self, key: str) -> Optional[dict]:
        """The stored row of case ``key``, or None: none stored, or a file
        that is not a valid row of that case (:func:`validate_row`; counted in
        :attr:`rejected`, then run again and replaced)."""
        path = self.path(key)
        if not os.path.lexists(path):
            return None
        try:
            row = json.loads(read_bounded(path, MAX_ROW_BYTES).decode("utf-8"))
            validate_row(row, key)
        except (OSError, ValueError, RecursionError) as exc:
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else \
                "too deeply nested" if isinstance(exc, RecursionError) else str(exc)
            self.rejected.append((key, " ".join(reason.split())[:200]))
            return None
        return row

    def put(self, row: dict) -> None:
        """Store a row (it names its case in ``row["case"]``), atomically;
        a file (or link, FIFO...) of that name is replaced, never written
        through."""
        tmp = os.path.join(self.folder, f".tmp-{row['case']}-{os.getpid()}")
        with GUARD:                       # a signal removes it, whatever it holds
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC
                         | getattr(os, "O_NOFOLLOW", 0), 0o666)
            GUARD.temps.add(tmp)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(row, fh, sort_keys=True)
        with GUARD:
            os.replace(tmp, self.path(row["case"]))
            GUARD.temps.discard(tmp)
        self._forget(remove=False)        # a row stored: the folder stays, signal or not

    def keys(self) -> set:
        """Keys of the stored rows (by file name)."""
        return {n[:-5] for n in os.listdir(self.folder)
                if n.endswith(".json") and not n.startswith(".")}


def _number(value, name: str, finite: bool = False, infinite: bool = False) -> None:
    """ValueError unless ``value`` is a JSON number that is a double: finite
    if ``finite``; else NaN (no value) too, and infinite if ``infinite``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} is {json.dumps(value)[:60]}, not a number")
    try:
        number = float(value)             # an integer of 400 digits overflows
    except OverflowError:
        raise ValueError(f"{name} is an integer too large for a double") from None
    if (math.isinf(number) and not infinite) or (finite and not math.isfinite(number)):
        raise ValueError(f"{name} is {number!r}, not a finite number")


def validate_row(row, key: str) -> None:
    """ValueError unless ``row`` is a stored row of case ``key``: the
    fields of :func:`planner.studies.sweep.run_case` with their types (``status``
    one of :data:`STORED_STATUSES`, ``duration`` finite for a feasible row,
    ``margins`` constraint -> number, a reach row's ``warm_start`` None or a
    stored warm start)."""
    if not isinstance(row, dict):
        raise ValueError(f"a {type(row).__name__}, not a row")
    if row.get("case") != key:
        raise ValueError("the row names another case")
    if row.get("status") not in STORED_STATUSES:
        raise ValueError(f"status is {json.dumps(row.get('status'))[:60]}")
    for name in ("reason", "binding", "blocking"):
        if not isinstance(row.get(name), str):
            raise ValueError(f"{name} is {json.dumps(row.get(name))[:60]}, not text")
    _number(row.get("duration"), "duration", finite=row["status"] == "feasible")
    _number(row.get("solve_time"), "solve_time")
    margins = row.get("margins")
    if not isinstance(margins, dict):
        raise ValueError("margins is not a mapping of constraints to numbers")
    for name, value in margins.items():
        _number(value, f"margins.{name}"[:60], infinite=True)   # -inf: a hopeless case
    if "seed" in row:          # a row of an older version: its children would start cold
        raise ValueError("the row is of an older version (its warm start is named seed)")
    if row.get("warm_start") is not None:
        from ..motions.warmstart import WarmStart
        if not isinstance(row["warm_start"], dict):
            raise ValueError("warm_start is not a stored warm start")
        try:
            WarmStart.from_dict(row["warm_start"])
        except ValueError as exc:
            raise ValueError(f"warm_start: {exc}") from None
