"""Opening what a user names: regular files only, bounded reads, short echoes.

Every input the planner reads from a path it was given -- a problem or
sweep file, a controller CSV, a CSV's sidecar, a study's cache row -- is
opened by :func:`open_regular`.  It opens without blocking (a FIFO with no
writer, a terminal) and without making a terminal the controlling one, then
refuses anything that is not a regular file: a FIFO, a character or block
device (``/dev/zero``, ``/dev/urandom``), a socket, a folder.  A symbolic
link is followed, and judged by what it points to.  The refusal is an
:class:`OSError` whose ``strerror`` says what the file is, so the callers'
usual "cannot read the file: ..." line names it.

:func:`refuse_to_replace` is the other side, for what the planner writes:
a path that is there must be a regular file, not a link, a folder, a FIFO
or a device.  :func:`read_bounded` reads at most a given number of bytes and refuses a
longer file; :func:`read_line` reads one line of at most
:data:`MAX_LINE_BYTES`.  :func:`shown` cuts echoed input to about
:data:`ECHO_CHARS` characters, so a message stays one readable line
whatever the file holds.
"""

from __future__ import annotations

import errno
import os
import stat
from typing import BinaryIO

#: Longest line of a CSV, bytes: a plan's row is under 400 (a few dozen
#: columns of at most 24 characters each).
MAX_LINE_BYTES = 1 << 16
#: Characters of user input a message echoes, at most (:func:`shown`).
ECHO_CHARS = 200


def kind_of(mode: int) -> str:
    """What a file of ``st_mode`` ``mode`` is, in words ("a FIFO")."""
    return ("a folder" if stat.S_ISDIR(mode) else
            "a character device" if stat.S_ISCHR(mode) else
            "a block device" if stat.S_ISBLK(mode) else
            "a FIFO" if stat.S_ISFIFO(mode) else
            "a socket" if stat.S_ISSOCK(mode) else
            "a regular file" if stat.S_ISREG(mode) else "a special file")


def refuse_to_replace(path) -> None:
    """OSError unless ``path`` is absent or a regular file (not a link): a
    file written there by a rename must not replace a folder
    (``IsADirectoryError``), a symbolic link (the link, not the file it
    points to, would be replaced), a device, a FIFO or a socket.  The
    ``strerror`` says what it is ("is a FIFO, not a regular file"), or why
    the path cannot be used (a name too long, no access); a path below a
    file counts as absent (its folder is refused elsewhere)."""
    name = os.fspath(path)
    try:
        mode = os.lstat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        return
    except OSError as exc:
        raise type(exc)(exc.errno, f"cannot be used: {exc.strerror or exc}", name) from None
    if stat.S_ISLNK(mode):
        raise OSError(errno.ELOOP, f"is a symbolic link (to {os.readlink(path)!r}): writing "
                      "would replace the link; give the file it points to", name)
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", name)
    if not stat.S_ISREG(mode):
        raise OSError(errno.EINVAL, f"is {kind_of(mode)}, not a regular file", name)


def open_regular(path) -> BinaryIO:
    """``path`` opened for binary reads, if it is a regular file.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    file object
        Buffered, blocking reads from the start.

    Raises
    ------
    OSError
        The file cannot be opened, or it is not a regular file (``strerror``
        "it is a FIFO, not a regular file"; ``filename`` the path).
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    fd = os.open(path, flags)
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise OSError(errno.EINVAL, f"it is {kind_of(mode)}, not a regular file",
                          os.fspath(path))
        os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_bounded(path, max_bytes: int) -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes``.

    Raises
    ------
    OSError
        As :func:`open_regular`, and ``EFBIG`` when the file holds more than
        ``max_bytes`` bytes (nothing more than ``max_bytes + 1`` is read).
    """
    with open_regular(path) as fh:
        data = fh.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise OSError(errno.EFBIG, f"it holds more than {max_bytes:,} bytes",
                      os.fspath(path))
    return data


def read_line(fh, path, line=None, max_bytes: int = MAX_LINE_BYTES) -> bytes:
    """One line of ``fh`` (its line feed included; ``b""`` at the end).

    Raises
    ------
    ValueError
        ``"{path}:{line}: a line longer than {max_bytes} bytes"`` (``line``
        left out when None) when no line feed comes within ``max_bytes``
        bytes: a CSV line is never that long.
    """
    data = fh.readline(max_bytes + 1)
    if len(data) > max_bytes:
        raise line_too_long(path, line, max_bytes)
    return data


def line_too_long(path, line=None, max_bytes: int = MAX_LINE_BYTES) -> ValueError:
    """The error of a line longer than ``max_bytes`` (:func:`read_line`)."""
    where = f"{path}:{line}" if line is not None else f"{path}"
    return ValueError(f"{where}: a line longer than {max_bytes:,} bytes: not a row of a CSV")


def shown(text: str, limit: int = ECHO_CHARS) -> str:
    """``text`` cut to ``limit`` characters (an ellipsis and the count of
    the characters left out at the end), for echoing user input."""
    if len(text) <= limit:
        return text
    return f"{text[:limit]}... ({len(text) - limit:,} more characters)"
