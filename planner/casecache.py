"""One small JSON file per finished case: what makes a study resumable.

A study (:mod:`planner.sweep`, :mod:`planner.reach`) keys each case by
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
``flock`` on ``<folder>/.lock`` while it is open.
"""

from __future__ import annotations

import hashlib
import json
import os
from typing import Optional

from .errors import InputError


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

    def __enter__(self):
        import fcntl
        try:
            os.makedirs(self.folder, exist_ok=True)
            self._lock = open(os.path.join(self.folder, ".lock"), "a")
        except OSError as exc:
            raise InputError(self.key, f"the cache folder cannot be used: "
                             f"{exc.strerror or exc}", self.folder) from None
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock.close()
            self._lock = None
            raise InputError(self.key, "another study is writing this cache folder now",
                             self.folder) from None
        for name in os.listdir(self.folder):
            if name.startswith(".tmp-"):
                os.unlink(os.path.join(self.folder, name))
        return self

    def __exit__(self, *exc):
        if self._lock is not None:
            self._lock.close()            # releases the flock
            self._lock = None
        return False

    def path(self, key: str) -> str:
        return os.path.join(self.folder, key + ".json")

    def get(self, key: str) -> Optional[dict]:
        """The stored row of case ``key``, or None (also for a file that is
        not a row of that case: it is run again and replaced)."""
        try:
            with open(self.path(key), encoding="utf-8") as fh:
                row = json.load(fh)
        except (OSError, ValueError):
            return None
        return row if isinstance(row, dict) and row.get("case") == key else None

    def put(self, row: dict) -> None:
        """Store a row (it names its case in ``row["case"]``), atomically."""
        tmp = os.path.join(self.folder, f".tmp-{row['case']}-{os.getpid()}")
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(row, fh, sort_keys=True)
        os.replace(tmp, self.path(row["case"]))

    def keys(self) -> set:
        """Keys of the stored rows (by file name)."""
        return {n[:-5] for n in os.listdir(self.folder)
                if n.endswith(".json") and not n.startswith(".")}
