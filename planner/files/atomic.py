"""Files written whole or not at all: the atomic writer under every output.

:func:`atomic_write` writes each file into a temporary file in the target
directory, flushed and synced; only when all are complete are they moved
into place with :func:`os.replace`, in order, under a lock on each target so
that two processes writing the same files leave one of them whole.  An
error or a ``KeyboardInterrupt`` while writing leaves the previous files
(if any) untouched and no partial or temporary file behind.  Inside
``with Outputs():`` the renames wait for the end of the block, so that a
run's CSV, sidecar and picture are put in place together or not at all.
:data:`GUARD` tracks this process's files in flight, so that a signal
handler (the command's) can remove them before the process exits.
"""

from __future__ import annotations

import errno
import os
import secrets
import signal
import stat
import threading
import time
from pathlib import Path

from .userfile import kind_of


class _Guard:
    """This process's files in flight, and the sections a signal must not cut.

    ``temps`` holds the temporary files (:func:`_open_temp`) not yet renamed
    into place or removed; ``dirs`` the folders a command created for its
    outputs and will remove again if it fails.  Inside ``with GUARD:`` (the
    creation and registration of a temporary file, the lock and the renames
    of :func:`_commit`) a signal handler that knows this guard (the CLI's)
    only appends the signal to ``pending`` and returns; the signal is raised
    again when the outermost section ends.  :meth:`discard` removes every
    file in flight: what such a handler calls before the process exits.
    """

    def __init__(self):
        self.depth = 0
        self.pending = []
        self.temps = set()
        self.dirs = []
        self.commits = 0
        self._lock = threading.Lock()

    def __enter__(self):
        with self._lock:
            self.depth += 1
        return self

    def __exit__(self, *exc):
        with self._lock:
            self.depth -= 1
        if self.depth == 0 and self.pending:
            signum = self.pending[-1]
            self.pending.clear()
            signal.raise_signal(signum)
        return False

    def discard(self) -> None:
        """Remove every temporary file in flight, then the folders made for them."""
        for tmp in list(self.temps):
            _unlink(tmp)
            self.temps.discard(tmp)
        _remove_folders(self.dirs)
        self.dirs.clear()


#: This process's files in flight and the sections a signal must not cut.
GUARD = _Guard()

#: Seconds a commit waits for another process's lock on one of its targets.
LOCK_TIMEOUT = 60.0


def _remove_folders(folders) -> None:
    """Remove the folders a run made, innermost first; one that is not
    empty (or already gone) stays as it is."""
    for folder in reversed(list(folders)):
        try:
            os.rmdir(folder)
        except OSError:
            pass


def _unlink(path) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


def _named(exc: OSError, path, unless_named=None) -> OSError:
    """``exc`` about ``path`` (the file the user named, not a temporary one):
    "[Errno 28] No space left on device: 'out/x.csv'".  With
    ``unless_named``, an error that names another file than that one (say a
    font a plot could not read) is left as it is."""
    if exc.errno is None or (exc.filename == str(path) and exc.filename2 is None):
        return exc
    if unless_named is not None and exc.filename not in (None, str(unless_named)):
        return exc
    new = type(exc)(exc.errno, exc.strerror or os.strerror(exc.errno), str(path))
    new.__cause__ = exc
    return new


def _open_temp(path: Path, binary: bool = False):
    """A new, empty temporary file next to ``path``: (file object, its path).

    Named ``.<name>.<12 hex digits>.tmp``, registered in ``GUARD.temps``
    (created and registered as one step a signal does not cut).  Created
    with mode 0666 less the umask, the permissions the final file would get
    from a plain ``open``; text (UTF-8, ``\\n`` line ends) unless
    ``binary``."""
    for _ in range(100):
        tmp = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp"
        with GUARD:
            try:
                fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            except FileExistsError:
                continue
            except OSError as exc:
                raise _named(exc, path) from None
            GUARD.temps.add(tmp)
        if binary:
            return os.fdopen(fd, "wb"), tmp
        return os.fdopen(fd, "w", encoding="utf-8", newline="\n"), tmp
    raise FileExistsError(f"could not create a temporary file next to {path}")


def _refuse_target(path: Path) -> None:
    """OSError unless ``path`` is absent or a regular file (not a link): a
    rename onto it must not replace a folder, a device, a FIFO, a socket or
    a symbolic link (the link, not its target, would be replaced)."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    if stat.S_ISDIR(st.st_mode):
        raise IsADirectoryError(21, "is a folder, not a file", str(path))
    if stat.S_ISLNK(st.st_mode):
        raise OSError(errno.ELOOP, "is a symbolic link: refusing to replace the link "
                          "(give the file it points to)", str(path))
    if not stat.S_ISREG(st.st_mode):
        raise OSError(errno.EINVAL, f"is {kind_of(st.st_mode)}, not a regular file: refusing to "
                      "replace it", str(path))


class Outputs:
    """The files of one run, renamed into place together or not at all.

    Inside ``with Outputs():`` every :func:`atomic_write` writes its
    temporary files but leaves the renames to the end of the block: when the
    block ends normally they are all done (:func:`_commit`), when it raises
    (KeyboardInterrupt included) the temporary files are removed and no
    target is touched::

        with Outputs():
            export_csv(robot, trajectory, "x.csv")      # CSV and sidecar
            atomic_write([("x.png", draw)], binary=True)
    """

    _local = None

    def __init__(self):
        self.staged = []                # (temporary file, target) in order
        self.dirs = []                  # folders made for the targets, outermost first

    @classmethod
    def active(cls) -> list:
        """The blocks open in this thread, innermost last."""
        if cls._local is None:
            cls._local = threading.local()
        if not hasattr(cls._local, "stack"):
            cls._local.stack = []
        return cls._local.stack

    def folder(self, path) -> None:
        """Make the missing folders above ``path`` (removed again, if still
        empty, when the block fails)."""
        missing = []
        parent = Path(os.path.abspath(path)).parent
        while not parent.exists() and parent != parent.parent:
            missing.append(parent)
            parent = parent.parent
        for folder in reversed(missing):
            with GUARD:
                try:
                    os.mkdir(folder)
                except FileExistsError:
                    continue
                except OSError as exc:
                    raise _named(exc, folder) from None
                self.dirs.append(folder)
                GUARD.dirs.append(folder)

    def __enter__(self):
        Outputs.active().append(self)
        return self

    def __exit__(self, exc_type, *exc):
        Outputs.active().remove(self)
        staged, self.staged = self.staged, []
        try:
            if exc_type is None:
                _commit(staged)
        except BaseException:
            exc_type = True
            raise
        finally:
            if exc_type is not None:
                for tmp, _ in staged:
                    _unlink(tmp)
                    GUARD.temps.discard(tmp)
                _remove_folders(self.dirs)
            for folder in self.dirs:
                if folder in GUARD.dirs:
                    GUARD.dirs.remove(folder)
        return False


def atomic_write(items, binary: bool = False) -> None:
    """Write several files so that all of them are replaced, or none.

    Each ``write(fh)`` of ``items`` fills a new temporary file beside its
    target (``.<name>.<12 hex digits>.tmp``, mode 0666 less the umask);
    only when every one is written, flushed and synced are they renamed
    onto their targets with :func:`os.replace`, in order, under an
    exclusive lock on each target.  Inside ``with Outputs():`` the renames
    wait for the end of that block, together with the run's other files.

    Guarantees: no target is ever half-written (a reader sees the old file
    or the new one); on any exception (``KeyboardInterrupt`` included) the
    temporary files are removed and every target not yet replaced is left
    as it was; if a rename fails, the targets already replaced get their
    previous content back (or are removed if they were new), so the files
    are all replaced or none; two processes writing the same targets leave
    one process's set whole, never a mix.  A signal that arrives while the
    renames run waits until they are done (:data:`GUARD`).

    Parameters
    ----------
    items : sequence of (str or os.PathLike, callable)
        ``(path, write)`` pairs: ``write(fh)`` writes the whole content of
        ``path`` into the open file object ``fh``.
    binary : bool
        Open the temporary files for bytes; otherwise for text (UTF-8,
        ``\\n`` line ends).

    Raises
    ------
    IsADirectoryError, OSError
        Refusals before anything is written: a target that exists and is a
        folder, a symbolic link (the link, not its target, would be
        replaced), a device, a FIFO or a socket.
    OSError
        An error while writing (a full disk: ENOSPC) or renaming, naming
        the target (not the temporary file); an error that names another
        file (a font a plot could not read) is left as it is.
    TimeoutError
        Another process has held the lock on a target for
        :data:`LOCK_TIMEOUT` seconds.
    Exception
        Whatever ``write`` raises, after the clean-up above.
    """
    items = [(Path(path), write) for path, write in items]
    for path, _ in items:               # a rename onto a folder fails only after the others
        _refuse_target(path)
    temps = []
    try:
        for path, write in items:
            fh, tmp = _open_temp(path, binary)
            temps.append(tmp)
            try:
                with fh:
                    write(fh)
                    fh.flush()
                    os.fsync(fh.fileno())
            except OSError as exc:      # ENOSPC, EIO, EDQUOT...: about the target
                raise _named(exc, path, unless_named=tmp) from None
        staged = list(zip(temps, (path for path, _ in items)))
        active = Outputs.active()
        if active:
            active[-1].staged.extend(staged)
            return
        _commit(staged)
    except BaseException:
        for tmp in temps:
            _unlink(tmp)
            GUARD.temps.discard(tmp)
        raise


def _commit(staged) -> None:
    """Rename each (temporary file, target) of ``staged`` into place, all
    under an exclusive lock on every target (:func:`_locked`), so that two
    runs writing the same files leave one run's set, never a mix.  If a
    rename fails, the targets already replaced get their previous content
    back (kept by hard links while the renames run) or are removed if they
    are new.  Signals wait until it is done (``GUARD``)."""
    if not staged:
        return
    with GUARD:
        try:
            if GUARD.pending:          # interrupted just before: commit nothing
                raise KeyboardInterrupt
            with _locked([path for _, path in staged]):
                backups = []
                try:
                    for tmp, path in staged:
                        backups.append(_backup(path))
                    done = []
                    for tmp, path in staged:
                        try:
                            os.replace(tmp, path)
                        except OSError as exc:
                            _undo(done, backups)
                            raise _named(exc, path) from None
                        GUARD.temps.discard(tmp)
                        done.append(path)
                finally:
                    for backup in backups:
                        if backup is not None:
                            _unlink(backup)
                            GUARD.temps.discard(backup)
        except BaseException:
            for tmp, _ in staged:       # the ones not renamed (the others are gone)
                if tmp in GUARD.temps:
                    _unlink(tmp)
                    GUARD.temps.discard(tmp)
            raise
        GUARD.commits += 1


def _backup(path: Path):
    """A hard link to the current ``path`` (None when absent or when links
    are not possible here), registered as a temporary file."""
    if not path.exists():
        return None
    for _ in range(100):
        backup = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp"
        with GUARD:
            try:
                os.link(path, backup)
            except FileExistsError:
                continue
            except OSError:
                return None
            GUARD.temps.add(backup)
        return backup
    return None


def _undo(done, backups) -> None:
    """Put back the targets in ``done`` (best effort)."""
    for path, backup in reversed(list(zip(done, backups))):
        try:
            if backup is None:
                os.unlink(path)
            else:
                os.replace(backup, path)
                GUARD.temps.discard(backup)
        except OSError:
            pass


def open_lock(lock, path) -> int:
    """A descriptor of the lock file ``lock`` of ``path`` (an output, or a
    study's cache folder), created if need be; never through a symbolic
    link (``O_NOFOLLOW``: a dangling link would have the lock create its
    target, a file outside the folder) and never a FIFO or a device (opened
    without blocking, then refused).  An OSError names ``path``; its
    ``strerror`` says what is wrong with the lock."""
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(lock, flags, 0o666)
    except OSError as exc:
        if exc.errno == errno.ELOOP or os.path.islink(lock):
            raise OSError(errno.ELOOP, f"its lock {os.path.basename(lock)} is a symbolic link; "
                          "remove it", str(path)) from None
        raise _named(exc, path) from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise OSError(errno.EINVAL, f"its lock {os.path.basename(lock)} is not a regular file; "
                      "remove it", str(path))
    return fd


class _locked:
    """Exclusive :func:`fcntl.flock` locks on ``.<name>.lock`` beside each
    target, taken in a fixed order (no deadlock between two runs), removed
    when released.  A lock file another process removed while this one
    waited is opened again.  A target held longer than
    :data:`LOCK_TIMEOUT` by another process is an error (``TimeoutError``
    naming it); a signal that arrives while waiting ends the wait
    (``KeyboardInterrupt``)."""

    def __init__(self, paths):
        self.paths = sorted({os.path.realpath(p) for p in paths})
        self.held = []

    def __enter__(self):
        try:
            import fcntl
        except ImportError:             # pragma: no cover (not POSIX)
            return self
        try:
            for path in self.paths:
                self.held.append(self._lock(fcntl, Path(path)))
        except BaseException:
            self.__exit__()
            raise
        return self

    @staticmethod
    def _lock(fcntl, path: Path):
        lock = path.parent / f".{path.name}.lock"
        deadline = time.monotonic() + LOCK_TIMEOUT
        while True:
            fd = open_lock(lock, path)
            try:
                while True:
                    try:
                        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                        break
                    except BlockingIOError:
                        if GUARD.pending:
                            raise KeyboardInterrupt from None
                        if time.monotonic() > deadline:
                            raise TimeoutError(
                                errno.ETIMEDOUT, f"another process has held its lock {lock.name} for "
                                    f"{LOCK_TIMEOUT:g} s", str(path)) from None
                        time.sleep(0.005)
                mine = os.fstat(fd)
                try:
                    now = os.stat(lock)
                except FileNotFoundError:
                    now = None
            except BaseException:
                os.close(fd)
                raise
            if now is not None and (now.st_dev, now.st_ino) == (mine.st_dev, mine.st_ino):
                return fd, lock
            os.close(fd)                # removed by its last holder: take the new one

    def __exit__(self, *exc):
        while self.held:
            fd, lock = self.held.pop()
            _unlink(lock)
            os.close(fd)
        return False
