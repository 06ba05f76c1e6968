"""The files a run will write: checked before any work, pictures written whole.

:func:`validate_outputs` refuses (:class:`planner.errors.InputError`, exit 2
in the command) every output path that cannot be written as a new regular
file without harm -- before any planning, so that nothing is half-done
afterwards.  :func:`write_figure` draws a PNG into a temporary file and
renames it when done (:func:`planner.files.atomic.atomic_write`).  A
:class:`Target` carries the path and the key that names it in an error:
an option of the command (``--output``, ``--plot``) or a key of the
problem file (``output.csv``).
"""

from __future__ import annotations

import os

from .atomic import Outputs, atomic_write
from .userfile import refuse_to_replace
from ..errors import InputError, format_key


class Target:
    """A file a command will write, and how to name it in an error.

    ``key`` is the option (``--output``) or the problem file's key
    (``output.csv``, with ``file``); ``explicit`` paths (given on the
    command line) may lack one folder level, which is then made (``-o
    out/x.csv``), defaults from the problem file or the command any
    number; ``label`` names a file derived from the path (the sidecar)."""

    def __init__(self, path, key, file=None, explicit=False, note=None, label=None):
        self.path, self.key, self.file = path, tuple(key), file
        self.explicit, self.note, self.label = explicit, note, label
        self.value = path

    def sidecar(self) -> "Target":
        side = Target(self.path + ".json", self.key, self.file, self.explicit, self.note,
                      label=f"its sidecar {self.path + '.json'!r}")
        side.value = self.path
        return side

    def error(self, message: str) -> InputError:
        if self.label:
            message = f"{self.label} {message}"
        if self.note:
            message += f" ({self.note})"
        return PathError(self.key, message, self.value, file=self.file)


class PathError(InputError):
    """An :class:`InputError` about a path, printed whole (not cut at 60
    characters like other values), escaped onto one line by ``repr``."""

    def __str__(self) -> str:
        where = f"{self.file}: " if self.file else ""
        return f"{where}{format_key(self.key)} = {self.value!r}: {self.message}"


def validate_outputs(targets, inputs=None) -> None:
    """Bad input (:class:`InputError`, exit 2) unless every target can be
    written as a new regular file without harm, checked before any work
    so that nothing is half-done afterwards.

    Refused: an empty name, a NUL byte, a name that ends in ``/`` (or is
    ``.`` / ``..``), ``-`` for a picture, a path that exists and is a
    folder, a device, a FIFO, a socket or a symbolic link (a rename would
    replace the link itself), a folder above it that is a file, missing
    (beyond the one level an explicit path may lack) or not writable, and a
    path that is one of ``inputs`` (a mapping from words such as "the
    problem file" to paths; the same file also through symbolic or hard
    links), lies inside one of them that is a folder (a study's cache), or
    is another target.  :func:`csv_inputs` gives the inputs of a command
    that reads a problem and a CSV: the CSV's sidecar among them."""
    for target in targets:
        _validate_output(target)
    inputs = inputs or {}
    for k, target in enumerate(targets):
        for words, path in inputs.items():
            if path is not None and _same_file(target.path, path):
                raise target.error(f"is {words}: it would be overwritten")
            if path is not None and _inside(target.path, path):
                raise target.error(f"lies inside {words} {path!r}: it would overwrite it")
        for other in targets[:k]:
            if _same_file(target.path, other.path):
                what = "the sidecar of" if other.label else "the same file as"
                raise target.error(f"is {what} {_key_text(other)} = {other.value!r}")


def csv_inputs(problem, csv, sidecar: bool = True) -> dict:
    """The inputs of a command that reads ``problem`` and ``csv``, for
    :func:`validate_outputs`: the CSV's sidecar (``CSV.json``, its plan's
    record and certificate) too, unless ``sidecar`` is False."""
    inputs = {"the problem file": problem, "the CSV file": csv}
    if sidecar:
        inputs["the CSV's sidecar"] = csv + ".json"
    return inputs


def _inside(path, folder) -> bool:
    """Whether ``path`` lies below the existing folder ``folder`` (through
    links too)."""
    try:
        if not os.path.isdir(folder):
            return False
        top = os.path.realpath(folder)
        here = os.path.realpath(os.path.dirname(os.path.abspath(path)))
    except (OSError, ValueError):
        return False
    return here == top or here.startswith(top.rstrip(os.sep) + os.sep)


def _key_text(target) -> str:
    return format_key(target.key)


def _validate_output(target) -> None:
    path = target.path
    if path == "":
        raise target.error("is an empty file name")
    if "\0" in path:
        raise target.error("contains a NUL byte")
    try:
        os.fsencode(path)
    except UnicodeError:
        raise target.error("cannot be a file name here: it holds a character the file "
                           "system cannot store (an unpaired surrogate)") from None
    if target.key == ("--plot",) and path == "-":
        raise target.error("a picture cannot go to stdout: give a file name "
                           "(./- for a file named -)")
    if path.endswith(("/", os.sep)) or os.path.basename(path) in (".", ".."):
        raise target.error("names a folder, not a file")
    try:
        refuse_to_replace(path)
    except OSError as exc:               # a link, a FIFO...; or too long, no access
        raise target.error(exc.strerror) from None
    parent = os.path.dirname(os.path.abspath(path))
    missing = []
    while not os.path.lexists(parent) and parent != os.path.dirname(parent):
        missing.append(parent)
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent):
        raise target.error(f"{_shown(parent)!r} is a file, not a folder")
    if target.explicit and len(missing) > 1:
        raise target.error(f"the folder {_shown(missing[-1])!r} does not exist (only a "
                           "missing last folder, such as out/, is made)")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise target.error(f"the folder {_shown(parent)!r} is not writable")


def _shown(path) -> str:
    """``path`` relative to the working folder when it lies below it."""
    rel = os.path.relpath(path)
    return path if rel.startswith("..") else rel


def _same_file(a, b) -> bool:
    """Whether paths ``a`` and ``b`` are one file: the same inode when both
    exist (symbolic and hard links included), else the same resolved path."""
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        pass
    try:
        return os.path.normcase(os.path.realpath(a)) == os.path.normcase(os.path.realpath(b))
    except (OSError, ValueError):
        return False


def write_figure(path, draw) -> None:
    """Write a PNG all at once (:func:`planner.files.atomic.atomic_write`):
    ``draw(fh)`` draws into a binary file beside ``path``, renamed when done
    (inside ``with Outputs():``, when the block ends).  A drawing that
    fails (not for want of disk or rights: that OSError names the file) is
    bad input naming ``--plot``, and writes nothing."""
    if not os.path.isdir(os.path.dirname(os.path.abspath(path))):
        raise InputError(("--plot",), "the folder does not exist", path)

    def guarded(fh):
        try:
            draw(fh)
        except (OSError, InputError):
            raise
        except Exception as exc:         # noqa: BLE001 -- matplotlib's many errors
            text = str(exc).strip().splitlines()
            raise InputError(("--plot",), f"the picture could not be drawn: "
                             f"{type(exc).__name__}" + (f": {text[0]}" if text else "")
                             + "; nothing written", path) from None

    atomic_write([(path, guarded)], binary=True)


def write_plot(path, draw) -> None:
    """:func:`write_figure` for a command whose only output is the picture:
    its missing last folder made (and removed again if the drawing fails)."""
    with Outputs() as outputs:
        outputs.folder(path)
        write_figure(path, draw)
