"""Stage derivatives compiled to C, for the long runs of a design study.

CasADi evaluates an SX function on its virtual machine, instruction by
instruction: the weighted Hessian of one interval of a point-to-point
program has 5,370 instructions, a large share of an IPOPT iteration.  The
same function generated as C (:class:`casadi.CodeGenerator`) and compiled by
the system's C compiler at ``-O1`` runs several times faster, as does its
Jacobian (the figures: docs/design-studies.md, "Compiled derivatives").
Compiling the two costs about 1 s, so it pays only for a program solved
many times: :class:`planner.optimize.stagewise.Stagewise` compiles when
asked, and :class:`planner.optimize.transcription.JerkProgram` asks
from its :data:`COMPILE_AFTER`-th solve on, inside :func:`compiling` (the
cases of a sweep or a reach map run there), never otherwise.

The compiled code performs the virtual machine's operations in its order,
with no contraction into fused multiply-adds (``-ffp-contract=off``), so
its values are the same doubles: a plan does not depend on whether, or
when, its program was compiled (``tests/test_compiled.py``).

Libraries are kept on disk under :func:`cache_dir`, named by the SHA-256 of
their C source and of the compiler command; each is written to a temporary
name and renamed, so processes that compile the same source at once (two
Dask workers) never load a half-written one.  A library is loaded only from
a folder of this user's that no one else may write in (a library loaded
runs as this process); past :data:`CACHE_BYTES` the libraries used longest
ago are removed.  The cache removes only what it wrote: beside each library
it writes a marker (:data:`MARKER`) holding the library's size and SHA-256,
and it prunes a ``.so`` file only when its marker is there and still
matches, so a user's own files in the folder are never touched.  Without a
working compiler (``$CC``, else ``cc``), or when the cache cannot be
written or is not private, the functions
stay on the virtual machine (logged once per process); ``PLANNER_COMPILE=0``
turns compiling off.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import shutil
import stat
import subprocess
import tempfile
from pathlib import Path
from typing import Iterator, Optional

#: An environment variable: ``0`` never compiles.
SWITCH = "PLANNER_COMPILE"
#: An environment variable: the directory of the compiled libraries.
CACHE = "PLANNER_COMPILE_CACHE"
#: Compiler flags (the compiler is ``$CC``, else ``cc``).
FLAGS = ("-O1", "-ffp-contract=off", "-fPIC", "-shared")
#: A program's stage derivatives are compiled from its solve of this number
#: on (within :func:`compiling`): a program solved once or twice (a re-plan
#: with narrowed limits) never pays for a compilation.
COMPILE_AFTER = 3
#: Seconds a compilation may take.
TIMEOUT = 300.0
#: Bytes the cache may hold (about 3,500 libraries of a point-to-point
#: program); past it the libraries used longest ago are removed.
CACHE_BYTES = 256 * 2**20
#: Suffix of the marker beside each library the cache wrote (``KEY.so`` and
#: ``KEY.so.planner``): one line, ``cspr-planner compiled SIZE SHA256``.
MARKER = ".planner"
#: The marker's first words.
MARKER_TAG = "cspr-planner compiled"
#: Bytes a marker may hold (it is read before it is trusted).
MARKER_BYTES = 256

_log = logging.getLogger(__name__)
_depth = 0
_at_once = 0
_failed: Optional[str] = None


@contextlib.contextmanager
def compiling(at_once: bool = False) -> Iterator[None]:
    """Within this block, programs solved often compile their derivatives
    (:data:`COMPILE_AFTER`), or, with ``at_once``, every program at its
    first solve (:meth:`planner.online.OnlinePlanner.prepare` builds the
    solvers of a session before its requests); blocks may nest and overlap
    across threads."""
    global _depth, _at_once
    _depth += 1
    _at_once += bool(at_once)
    try:
        yield
    finally:
        _depth -= 1
        _at_once -= bool(at_once)


def compile_after() -> int:
    """The solve from which a program compiles its derivatives inside
    :func:`compiling`: :data:`COMPILE_AFTER`, or 1 within a block that
    compiles at once."""
    return 1 if _at_once > 0 else COMPILE_AFTER


def wanted() -> bool:
    """True inside :func:`compiling`, unless ``PLANNER_COMPILE=0`` or a
    compilation failed in this process."""
    return _depth > 0 and available()


def available() -> bool:
    """True unless ``PLANNER_COMPILE=0`` or a compilation failed in this
    process: for a function the same for every robot and problem (the
    simulator's step map, :mod:`planner.simulate.kernel`), compiled once
    and kept under :func:`cache_dir`, so that it pays outside
    :func:`compiling` too."""
    return os.environ.get(SWITCH, "1") != "0" and _failed is None


def cache_dir() -> Path:
    """``$PLANNER_COMPILE_CACHE``, else ``$XDG_CACHE_HOME/cspr-planner/compiled``
    (``~/.cache`` without ``XDG_CACHE_HOME``)."""
    given = os.environ.get(CACHE)
    if given:
        return Path(given)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "cspr-planner" / "compiled"


def compile_functions(functions: dict, what: str = "stage derivatives") -> Optional[dict]:
    """Functions compiled into one shared library and loaded back.

    Parameters
    ----------
    functions : dict
        Name (a C identifier) -> :class:`casadi.Function` (SX, or MX of SX
        functions).
    what : str
        What they are, in the warning when they cannot be compiled.

    Returns
    -------
    dict or None
        Name -> the compiled function (same inputs and outputs), or None when
        they cannot be compiled or loaded (the reason is logged once, and
        :func:`wanted` is False from then on).
    """
    global _failed
    import casadi as ca
    gen = ca.CodeGenerator("stages.c", {"with_header": False})
    for name, f in functions.items():
        given = f.sx_in() if f.is_a("SXFunction") else f.mx_in()
        gen.add(ca.Function(name, given, f.call(given)))
    source = gen.dump()
    compiler = os.environ.get("CC") or "cc"
    command = [compiler, *FLAGS]
    key = hashlib.sha256(repr(command).encode() + source.encode()).hexdigest()
    try:
        library = _built(source, command, cache_dir() / f"{key}.so")
        return {name: ca.external(name, str(library)) for name in functions}
    except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
        _failed = f"{type(exc).__name__}: {exc}".strip().splitlines()[0]
        _log.warning("%s stay uncompiled in this process (%s)", what, _failed)
        return None


def _built(source: str, command: list, library: Path) -> Path:
    """``library``, compiled from ``source`` unless it is there already."""
    library.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
    _private(library.parent)
    if library.is_file():
        with contextlib.suppress(OSError):
            os.utime(library)                       # used now: pruned last
        return library
    if shutil.which(command[0]) is None:
        raise OSError(f"no C compiler {command[0]!r} on PATH")
    with tempfile.TemporaryDirectory(dir=library.parent, prefix=".build-") as tmp:
        c_file, so_file = Path(tmp) / "stages.c", Path(tmp) / "stages.so"
        c_file.write_text(source)
        # the compiler's own temporaries (its .s files) go in the build folder too: a
        # compiler killed by a Ctrl-C to the process group leaves them there (removed
        # with that folder), not in the user's TMPDIR
        run = subprocess.run([*command, str(c_file), "-o", str(so_file)], capture_output=True,
                             text=True, timeout=TIMEOUT, env=dict(os.environ, TMPDIR=tmp))
        if run.returncode != 0:
            raise RuntimeError(f"{command[0]} exited {run.returncode}: "
                               f"{(run.stderr or run.stdout).strip()[:200]}")
        marker = Path(tmp) / "marker"
        marker.write_text(_marker_text(so_file.read_bytes()))
        os.replace(marker, _marker(library))        # the marker first: a library
        os.replace(so_file, library)                # without one is never pruned
    _prune(library.parent, library)
    return library


def _marker(library: Path) -> Path:
    """The marker of ``library``: ``KEY.so.planner`` beside it."""
    return library.with_name(library.name + MARKER)


def _marker_text(data: bytes) -> str:
    """The marker of a library of bytes ``data``."""
    return f"{MARKER_TAG} {len(data)} {hashlib.sha256(data).hexdigest()}\n"


def _marked(path: Path, size: int) -> Optional[str]:
    """The marker of ``path`` (a regular file of ``size`` bytes) when it is a
    regular file naming that size, else None: a cheap first test of whether
    this cache wrote ``path``."""
    marker = _marker(path)
    try:
        if marker.is_symlink() or not marker.is_file():
            return None
        with open(marker, "rb") as fh:
            text = fh.read(MARKER_BYTES).decode("ascii")
    except (OSError, UnicodeDecodeError):
        return None
    words = text.split()
    return text if words[:2] == MARKER_TAG.split() and words[2:3] == [str(size)] else None


def _ours(path: Path, size: int, marker: str) -> bool:
    """True when the bytes of ``path`` still have the SHA-256 its ``marker``
    names: read before the file is removed."""
    try:
        with open(path, "rb") as fh:
            return _marker_text(fh.read(size + 1)) == marker
    except OSError:
        return False


def _prune(folder: Path, keep: Path) -> None:
    """Remove the libraries of ``folder`` used longest ago (by modification
    time) until this cache's libraries hold at most :data:`CACHE_BYTES`,
    ``keep`` aside.  Only files the cache wrote count, and only they are
    removed: a ``.so`` with a marker naming its size (:func:`_marked`),
    whose bytes still match the marker's SHA-256 (:func:`_ours`).  A process
    that has loaded a library removed here keeps running it."""
    files = []
    for path in folder.glob("*.so"):
        with contextlib.suppress(OSError):
            info = path.lstat()
            marker = _marked(path, info.st_size) if stat.S_ISREG(info.st_mode) else None
            if marker is not None:
                files.append((info.st_mtime_ns, info.st_size, path, marker))
    total = sum(size for _, size, _, _ in files)
    for _, size, path, marker in sorted(files):
        if total <= CACHE_BYTES:
            break
        if path != keep and _ours(path, size, marker):
            with contextlib.suppress(OSError):
                path.unlink()
                _marker(path).unlink()
            total -= size


def _private(folder: Path) -> None:
    """Raise OSError unless ``folder`` is this user's and no one else may
    write in it: a library loaded from it runs as this process."""
    info = folder.stat()
    if hasattr(os, "getuid") and info.st_uid != os.getuid():
        raise OSError(f"the cache {folder} belongs to another user")
    if info.st_mode & 0o022:
        raise OSError(f"others may write in the cache {folder} "
                      f"(mode {info.st_mode & 0o777:o})")
