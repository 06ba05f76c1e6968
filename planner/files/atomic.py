"""Files written whole or not at all: the atomic writer under every output.

:func:`atomic_write` writes each file into a temporary file in the target
directory, flushed and synced; only when all are complete are they moved
into place with :func:`os.replace`, in order, under a lock on each target
(:func:`take_lock`: a :class:`filelock.FileLock`) so that two processes
writing the same files leave one of them whole.  An error or a
``KeyboardInterrupt`` while writing leaves the previous files (if any)
untouched and no partial or temporary file behind.  Inside ``with
Outputs():`` the renames wait for the end of the block, so that a run's
CSV, sidecar and picture are put in place together or not at all.
:data:`GUARD` tracks this process's files in flight, so that a signal
handler (the command's) can remove them before the process exits,
staging folders of :func:`staging_folder` included.  An output that is a
folder of files (a rosbag2 bag) is built in such a folder beside its target
and renamed onto it whole (:func:`commit_folder`).
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
import shutil
import signal
import stat
import threading
from pathlib import Path

from .userfile import kind_of, refuse_to_replace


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
            _drop(tmp)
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
        with contextlib.suppress(OSError):
            os.rmdir(folder)


def _drop(tmp) -> None:
    """Remove the temporary file ``tmp`` (if still there; a staging folder
    of :func:`staging_folder` with all it holds) and forget it."""
    if os.path.isdir(tmp) and not os.path.islink(tmp):
        shutil.rmtree(tmp, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
    GUARD.temps.discard(tmp)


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


def _claim(path: Path, make):
    """``make(tmp)`` for a new name ``tmp`` = ``.<name>.<12 hex digits>.tmp``
    beside ``path``, and ``tmp`` registered in ``GUARD.temps``, as one step a
    signal does not cut: (tmp, what ``make`` returned).  A name taken is
    drawn again; other errors of ``make`` propagate."""
    for _ in range(100):
        tmp = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp"
        with GUARD:
            try:
                made = make(tmp)
            except FileExistsError:
                continue
            GUARD.temps.add(tmp)
        return tmp, made
    raise FileExistsError(f"could not create a temporary file next to {path}")


def _open_temp(path: Path, binary: bool = False):
    """A new, empty temporary file next to ``path`` (:func:`_claim`): (file
    object, its path).  Created with mode 0666 less the umask, the
    permissions the final file would get from a plain ``open``; text
    (UTF-8, ``\\n`` line ends) unless ``binary``."""
    try:
        tmp, fd = _claim(path, lambda t: os.open(t, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    except OSError as exc:
        raise _named(exc, path) from None
    if binary:
        return os.fdopen(fd, "wb"), tmp
    return os.fdopen(fd, "w", encoding="utf-8", newline="\n"), tmp


def _write_temp(path: Path, write, binary: bool) -> Path:
    """``write(fh)`` into a new temporary file beside ``path``, flushed and
    synced: its path.  An OSError (ENOSPC, EIO, EDQUOT...) names ``path``;
    on any error the temporary file is removed."""
    fh, tmp = _open_temp(path, binary)
    try:
        with fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        _drop(tmp)
        raise _named(exc, path, unless_named=tmp) from None
    except BaseException:
        _drop(tmp)
        raise
    return tmp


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

    _local = threading.local()

    def __init__(self):
        self.staged = []                # (temporary file, target) in order
        self.dirs = []                  # folders made for the targets, outermost first

    @classmethod
    def active(cls) -> list:
        """The blocks open in this thread, innermost last."""
        return cls._local.__dict__.setdefault("stack", [])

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

    def pending(self, path):
        """The temporary file staged for the target ``path`` (where its new
        content is until the block ends), or None: what a later output of
        the same run reads (``planner plan --format``: the export of the
        CSV not yet in place)."""
        want = os.path.abspath(path)
        for tmp, target in self.staged:
            if os.path.abspath(target) == want:
                return tmp
        return None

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
                    _drop(tmp)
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
    exclusive lock on each target (:func:`take_lock`).  Inside ``with
    Outputs():`` the renames wait for the end of that block.

    Guarantees: no target is ever half-written (a reader sees the old file
    or the new one); on any exception (``KeyboardInterrupt`` included) the
    temporary files are removed and every target not yet replaced is left
    as it was; if a rename fails, the targets already replaced get their
    previous content back (or are removed if they were new); two processes
    writing the same targets leave one process's set whole, never a mix.
    A signal that arrives while the renames run waits for them (:data:`GUARD`).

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
        Before anything is written: a target that is a folder, a symbolic
        link, a device, a FIFO or a socket (:func:`~planner.files.userfile.refuse_to_replace`).
        Then an error while writing (ENOSPC) or renaming, naming the target,
        not the temporary file (one that names another file, say a font, is
        left as it is); ``TimeoutError`` after :data:`LOCK_TIMEOUT` seconds
        of another process's lock on a target.
    Exception
        Whatever ``write`` raises, after the clean-up above.
    """
    items = [(Path(path), write) for path, write in items]
    for path, _ in items:               # a rename onto a folder fails only after the others
        refuse_to_replace(path)
    staged = []
    try:
        for path, write in items:
            staged.append((_write_temp(path, write, binary), path))
        if Outputs.active():
            Outputs.active()[-1].staged.extend(staged)
        else:
            _commit(staged)
    except BaseException:
        for tmp, _ in staged:
            _drop(tmp)
        raise


@contextlib.contextmanager
def staging_folder(path):
    """A new, empty folder ``.<name>.<12 hex digits>.tmp`` beside ``path``
    for the files of an output made of several (a rosbag2 bag), registered
    in :data:`GUARD` so that the command's signal handler removes it with
    all it holds; removed when the block ends, whatever happens.  Yields its
    :class:`~pathlib.Path`; :func:`commit_folder` moves a folder built in
    it onto ``path``."""
    path = Path(path)
    try:
        staging, _ = _claim(path, lambda t: os.mkdir(t, 0o777))
    except OSError as exc:
        raise _named(exc, path) from None
    try:
        yield staging
    finally:
        _drop(staging)


def commit_folder(built, path, staging, replace: bool = False) -> None:
    """Rename the finished folder ``built`` (inside ``staging``, of
    :func:`staging_folder`) onto ``path``, its files synced first, under
    ``path``'s lock (:func:`take_lock`), a signal waiting for it
    (:data:`GUARD`).  Inside ``with Outputs():`` a new ``path`` (nothing
    there yet) waits for the end of the block like the run's other files:
    ``built`` is moved beside ``path`` as ``.<name>.<hex>.tmp`` and renamed
    with them, or removed with them; otherwise the rename is done at once.

    An existing ``path`` is refused (``FileExistsError``) unless
    ``replace``, and then only a folder (not a link): it is moved into
    ``staging`` (removed with it) and put back if the rename fails; in
    between, for the two renames, ``path`` is absent."""
    built, path, staging = Path(built), Path(path), Path(staging)
    _sync_tree(built)
    if Outputs.active() and not os.path.lexists(path):
        try:
            moved, _ = _claim(path, lambda t: os.rename(built, t))
        except OSError as exc:
            raise _named(exc, path) from None
        Outputs.active()[-1].staged.append((moved, path))
        return
    with GUARD:
        if GUARD.pending:               # interrupted just before: commit nothing
            raise KeyboardInterrupt
        with _locked([path]):
            old = None
            if os.path.lexists(path):
                if not replace or os.path.islink(path) or not os.path.isdir(path):
                    raise FileExistsError(errno.EEXIST, "exists already" if not replace
                                          else "is not a folder: not replaced", str(path))
                old = staging / ".replaced"
                os.rename(path, old)
            try:
                os.rename(built, path)
            except OSError as exc:
                if old is not None:
                    os.rename(old, path)
                raise _named(exc, path) from None
        GUARD.commits += 1


def _sync_tree(folder: Path) -> None:
    """fsync every file in ``folder`` and the folder itself."""
    for name in sorted(os.listdir(folder)):
        item = folder / name
        if item.is_file() and not item.is_symlink():
            fd = os.open(item, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _commit(staged) -> None:
    """Rename each (temporary file, target) of ``staged`` into place, all
    under an exclusive lock on every target (:func:`_locked`), so that two
    runs writing the same files leave one run's set, never a mix.  If a
    rename fails, the targets already replaced get their previous content
    back (kept by hard links while the renames run) or are removed if they
    are new.  Signals wait until it is done (``GUARD``).  The caller
    removes the temporary files left when it raises."""
    if not staged:
        return
    with GUARD:
        if GUARD.pending:               # interrupted just before: commit nothing
            raise KeyboardInterrupt
        with _locked([path for _, path in staged]):
            backups = []
            try:
                for _, path in staged:
                    backups.append(_backup(path))
                for k, (tmp, path) in enumerate(staged):
                    try:
                        os.replace(tmp, path)
                    except OSError as exc:
                        _undo([p for _, p in staged[:k]], backups)
                        raise _named(exc, path) from None
                    GUARD.temps.discard(tmp)
            finally:
                for backup in backups:
                    if backup is not None:
                        _drop(backup)
        GUARD.commits += 1


def _backup(path: Path):
    """A hard link to the current ``path`` (None when absent or when links
    are not possible here), registered as a temporary file (:func:`_claim`)."""
    if not path.exists():
        return None
    try:
        return _claim(path, lambda backup: os.link(path, backup))[0]
    except OSError:
        return None


def _undo(done, backups) -> None:
    """Put back the targets in ``done`` (best effort); one that was new is
    removed (a folder of :func:`commit_folder` with what it holds)."""
    for path, backup in reversed(list(zip(done, backups))):
        with contextlib.suppress(OSError):
            if backup is None and os.path.isdir(path) and not os.path.islink(path):
                shutil.rmtree(path)
            elif backup is None:
                os.unlink(path)
            else:
                os.replace(backup, path)
                GUARD.temps.discard(backup)


def _regular(fd: int) -> None:
    """Refuse a lock file that is not a regular file (filelock would lock a FIFO)."""
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        raise OSError(errno.EINVAL, "not a regular file")


def take_lock(lock, path, timeout=None):
    """The exclusive lock file ``lock`` of ``path`` (an output, or a study's
    cache folder), held: a :class:`filelock.FileLock` (``flock``), waiting
    up to ``timeout`` seconds (0: one attempt; None: :data:`LOCK_TIMEOUT`).
    filelock creates the file if need be and never opens it through a
    symbolic link (``O_NOFOLLOW``: a dangling link would have the lock
    create its target outside the folder) nor blocks on opening it;
    :func:`_regular` refuses a FIFO or a device it opened.  A signal ends
    the wait (``KeyboardInterrupt``).

    Raises ``TimeoutError`` when another process holds the lock, and an
    OSError naming ``path`` whose ``strerror`` says what is wrong with the
    lock."""
    from filelock import FileLock, Timeout
    timeout = LOCK_TIMEOUT if timeout is None else timeout
    held = FileLock(lock, timeout=timeout, blocking=timeout > 0, poll_interval=0.005,
                    fallback_to_soft=False, on_acquired=_regular)
    name = os.path.basename(lock)
    try:
        held.acquire(cancel_check=lambda: bool(GUARD.pending))
    except Timeout:
        if GUARD.pending:
            raise KeyboardInterrupt from None
        raise TimeoutError(errno.ETIMEDOUT, f"another process has held its lock {name} for "
                           f"{timeout:g} s", str(path)) from None
    except OSError as exc:
        try:
            mode = os.lstat(lock).st_mode
        except OSError:
            mode = stat.S_IFREG
        if stat.S_ISLNK(mode):
            raise OSError(errno.ELOOP, f"its lock {name} is a symbolic link; remove it",
                          str(path)) from None
        if not stat.S_ISREG(mode):
            raise OSError(errno.EINVAL, f"its lock {name} is {kind_of(mode)}, not a regular "
                          "file; remove it", str(path)) from None
        raise _named(exc, path) from None
    return held


@contextlib.contextmanager
def _locked(paths):
    """:func:`take_lock` on ``.<name>.lock`` beside each target, in a fixed
    order (no deadlock between two runs).  Each lock file is removed while
    still held, then released, so that none is left behind: a process that
    waited on the removed file gets it with no link left (filelock checks
    ``st_nlink`` once it holds a file) and opens the path again."""
    held = []
    try:
        for path in sorted({os.path.realpath(p) for p in paths}):
            lock = os.path.join(os.path.dirname(path), f".{os.path.basename(path)}.lock")
            held.append((lock, take_lock(lock, path)))
        yield
    finally:
        for lock, handle in reversed(held):
            with contextlib.suppress(OSError):
                os.unlink(lock)
            handle.release()
