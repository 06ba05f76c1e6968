"""The ``planner`` group and what every command shares: ``--json`` and
``--quiet`` (:func:`options`), the mapping of errors to exit codes, the
output (:class:`Output`), the signal handling (:class:`Interrupts`) and the
one-line usage errors."""

from __future__ import annotations

import errno
import functools
import json
import math
import os
import re
import signal
import sys
import threading

import click
import numpy as np

from ..version import __version__
from ..files.atomic import GUARD
from ..errors import InfeasibleError, InputError, one_line
from ..files.strictjson import strict

EXIT_INFEASIBLE = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


#: Version of the ``--json`` output's layout (docs/json.md).
JSON_SCHEMA = 2

#: Files a command names in its JSON output whenever it takes them.
_FILE_KEYS = ("problem", "csv", "plot")


def options(func):
    """--quiet and --json for every command, and the error-to-exit-code mapping."""

    @click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors.")
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout "
                  "(docs/json.md).")
    @functools.wraps(func)
    def wrapper(*args, quiet=False, as_json=False, **kwargs):
        ctx = click.get_current_context()
        out = Output(quiet, as_json, json_head(ctx.command, ctx.info_name, kwargs))
        # numpy's overflow and invalid-value warnings say nothing to a user of the
        # command: a bad number is refused at its key, an infeasible motion says why.
        with Interrupts(out) as interrupts, np.errstate(all="ignore"):
            try:
                payload = func(*args, out=out, **kwargs) or {}
            except InputError as err:
                out.fail(str(err), EXIT_BAD_INPUT, {}, err.to_dict())
            except OSError as exc:           # a file we could not read or write
                text = os_error_text(exc)
                out.fail(text, EXIT_BAD_INPUT, {},
                         error_object(text, file=exc.filename,
                                      message=exc.strerror or str(exc)))
            except InfeasibleError as exc:
                out.fail(str(exc), EXIT_INFEASIBLE, exc.payload)
            except MemoryError as exc:       # the machine, or ulimit -v, gives less than asked
                reason = one_line(str(exc).strip().split("\n")[0][:200]) or "MemoryError"
                given = next((out.head[k] for k in ("problem", "csv")
                              if out.head.get(k)), None)
                text = ((f"{given}: " if given else "") + f"out of memory ({reason}): this run "
                        "needs more memory than the process may use; give it more (ulimit -v), "
                        "or ask for less work (a lower output.rate, a shorter motion, fewer "
                        "targets)" + ("; nothing written" if GUARD.commits == interrupts.commits
                                      else ""))
                out.fail(text, EXIT_BAD_INPUT, {}, error_object(text, file=given))
            except KeyboardInterrupt:        # raised by hand, or SIGINT with another handler
                out.fail(interrupts.text("SIGINT"), EXIT_INTERRUPTED, {})
            out.done(payload)

    return wrapper


class Bounded(click.FloatRange):
    """A finite number within [lo, hi]: the bounds of the problem file's
    key that the option stands for (``click.FloatRange`` lets NaN through)."""

    name = "finite float range"

    def convert(self, value, param, ctx):
        number = super().convert(value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number.", param, ctx)
        return number


def cluster_options(func):
    """``--scheduler``, ``--connect-timeout`` and ``--workers``: where a Dask
    command runs (:func:`planner.cluster.dask_client`)."""
    from ..cluster import CONNECT_TIMEOUT, CONNECT_TIMEOUT_RANGE
    func = click.option("--workers", type=click.IntRange(1, 1024), default=None,
                        help="Workers of the local cluster (default: the machine's "
                             "cores).")(func)
    func = click.option("--connect-timeout", type=click.FloatRange(*CONNECT_TIMEOUT_RANGE),
                        default=CONNECT_TIMEOUT, show_default=True, metavar="SECONDS",
                        help="Seconds to wait for the --scheduler to connect and answer "
                             "Dask's handshake; then exit 2.")(func)
    return click.option("--scheduler", default=None, metavar="ADDRESS",
                        help="An existing Dask scheduler, e.g. tcp://host:8786 (default: a "
                             "local cluster of this machine's cores).")(func)


def json_head(command, name, values) -> dict:
    """The keys every JSON output of a command starts with: the schema, the
    command's ``name``, the exit code (set at the end) and the files the
    command takes (an input as given in ``values``, else null; an output
    null until written)."""
    head = {"schema": JSON_SCHEMA, "command": name, "exit": None}
    for param in command.params:
        if param.name in _FILE_KEYS:
            given = values.get(param.name)
            head[param.name] = given if isinstance(param, click.Argument) else None
    return head


def error_object(text: str, file=None, line=None, key=None, value=None, message=None) -> dict:
    """The JSON ``error`` object of a failure that is not an InputError
    (the same keys as :meth:`planner.errors.InputError.to_dict`)."""
    return {"file": None if file is None else str(file), "line": line, "key": key,
            "value": value, "message": message if message is not None else text, "text": text}


def os_error_text(exc: OSError) -> str:
    """One line for an OSError: the file it names, then what went wrong."""
    if exc.errno == errno.EPIPE and not exc.filename:
        quiet_stdout()
        return "stdout was closed before everything was written (broken pipe)"
    name = f"{exc.filename}: " if exc.filename else ""
    return f"{name}{exc.strerror or exc}"


def quiet_stdout() -> None:
    """Point a broken stdout at /dev/null, so that the interpreter's last
    flush does not print a second error."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        return
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, fd)
    os.close(null)


class Output:
    """Where a command's words go: text on stdout (on stderr when stdout
    carries the CSV, ``to_stderr``), JSON, or nothing.  ``head`` starts
    every JSON object (:func:`json_head`)."""

    def __init__(self, quiet: bool, as_json: bool, head: dict | None = None):
        self.quiet, self.as_json = quiet, as_json
        self.head = head or {"schema": JSON_SCHEMA, "command": None, "exit": None}
        self.to_stderr = False

    def say(self, text: str) -> None:
        if not self.quiet and not self.as_json:
            click.echo(text, err=self.to_stderr)

    def json_text(self, code: int, payload: dict, error: dict | None, indent=2) -> str:
        """The JSON object of a run that ends with exit ``code``: strict JSON
        (:func:`strict`), a non-finite number given as null and named under
        ``non_finite``."""
        data, bad = strict({**self.head, **payload, "exit": code})
        data.pop("error", None)
        error, bad = strict(error, "error", bad)
        if bad:
            data["non_finite"] = {
                "message": "these values were not finite numbers (NaN or infinite) and are "
                           "given as null", "keys": bad[:MAX_JSON_LIST], "count": len(bad)}
        data["error"] = error
        return json.dumps(data, indent=indent, allow_nan=False)

    def done(self, payload: dict) -> None:
        if self.as_json:
            click.echo(self.json_text(0, payload, None))

    def fail(self, message: str, code: int, payload: dict, error: dict | None = None) -> None:
        """Exit ``code`` after ``planner: message`` on stderr (and the JSON
        object, its ``error`` built from ``message`` unless given)."""
        if self.as_json:
            click.echo(self.json_text(code, payload, error or error_object(message)))
        click.echo(f"planner: {message}", err=True)
        sys.exit(code)


class Interrupts:
    """SIGINT and SIGTERM while a command runs: exit 130 at once, with one line.

    The handler removes this process's temporary files and the folders it
    made for them (:data:`planner.files.atomic.GUARD`), prints
    ``planner: interrupted (SIGTERM): nothing written`` on stderr (and the
    JSON error with ``--json``) and ends the process with
    :func:`os._exit` -- not through an exception, which a library (CasADi's
    IPOPT loop) may catch and turn into a failed solve.  While the renames
    of a run's files are under way the signal waits until they are done.
    A signal that was ignored when the command started (``nohup``, a
    background job of a non-interactive shell) stays ignored.  Only in the
    main thread; the previous handlers come back afterwards.
    """

    SIGNALS = ("SIGINT", "SIGTERM")

    def __init__(self, out: Output):
        self.out = out
        self.saved: dict = {}
        self.exiting = False

    def __enter__(self):
        self.guard, self.commits = GUARD, GUARD.commits
        if threading.current_thread() is not threading.main_thread():
            return self
        for name in self.SIGNALS:
            sig = getattr(signal, name, None)
            if sig is None:
                continue
            old = signal.getsignal(sig)
            if old == signal.SIG_IGN:
                continue
            self.saved[sig] = signal.SIG_DFL if old is None else old
            signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        for sig, old in self.saved.items():
            # Under ``python -m planner`` the command is over: a signal during
            # the interpreter's teardown must not turn its exit code into 130
            # or a kill (the teardown resets handlers but not SIG_IGN).
            signal.signal(sig, signal.SIG_IGN if getattr(old, "planner_startup", False)
                          else old)
        self.saved.clear()
        return False

    def text(self, name: str) -> str:
        written = self.guard.commits > self.commits
        return f"interrupted ({name})" + ("" if written else ": nothing written")

    def _handle(self, signum, frame):
        if self.guard.depth:             # renames under way: after them
            self.guard.pending.append(signum)
            return
        if self.exiting:
            return
        self.exiting = True
        text = "interrupted"
        try:
            self.guard.discard()
            text = self.text(signal.Signals(signum).name)
            if self.out.as_json:
                sys.stdout.write(self.out.json_text(EXIT_INTERRUPTED, {}, error_object(text),
                                                    indent=None) + "\n")
            sys.stdout.flush()
        except BaseException:            # noqa: BLE001 -- exiting whatever happens
            pass
        try:
            clear = "\r\x1b[K" if sys.stderr.isatty() else ""
            sys.stderr.write(f"{clear}planner: {text}\n")
            sys.stderr.flush()
        except BaseException:            # noqa: BLE001
            pass
        os._exit(EXIT_INTERRUPTED)


#: Most entries of a list a JSON output names (the total is given beside it).
MAX_JSON_LIST = 100


class _UsageError(click.UsageError):
    """A usage error shown as one line, ``planner: plan: Missing argument
    'PROBLEM' (see planner plan --help)``: the contract of exit 2, where
    click prints the usage, a hint and the error on four."""

    def __init__(self, exc: click.UsageError):
        super().__init__(exc.format_message(), exc.ctx)     # exit code 2, as every UsageError

    def show(self, file=None) -> None:
        path = self.ctx.command_path if self.ctx is not None else "planner"
        where = path.split(" ", 1)[1] + ": " if " " in path else ""
        text = one_line(self.format_message()).rstrip(".")
        click.echo(f"planner: {where}{text} (see {path} --help)", err=True)


class _Command(click.Command):
    """A command whose usage errors (a bad option value, a missing argument,
    an unknown option: exit 2 by click) are one line on stderr
    (:class:`_UsageError`), and also print the JSON error object when
    ``--json`` is among its arguments."""

    def make_context(self, info_name, args, parent=None, **extra):
        as_json = "--json" in args and any("--json" in p.opts for p in self.params)
        try:
            return super().make_context(info_name, args, parent=parent, **extra)
        except click.UsageError as exc:
            if as_json:
                param = getattr(exc, "param", None)
                key = getattr(exc, "option_name", None)
                if param is not None:
                    key = (max(param.opts, key=len) if isinstance(param, click.Option)
                           else param.human_readable_name)
                text = one_line(exc.format_message())
                head = json_head(self, info_name, {})
                click.echo(Output(False, True, head).json_text(
                    exc.exit_code, {}, error_object(text, key=key)))
            if exc.ctx is None:              # e.g. an option's missing value
                exc.ctx = click.Context(self, info_name=info_name, parent=parent)
            raise _UsageError(exc) from None


class _Group(click.Group):
    """The ``planner`` group: its commands are :class:`_Command`; its own
    usage errors (an unknown command or option) are one line too."""

    command_class = _Command

    def make_context(self, info_name, args, parent=None, **extra):
        try:
            return super().make_context(info_name, args, parent=parent, **extra)
        except click.exceptions.NoArgsIsHelpError:
            raise                        # `planner` alone: the help, as click shows it
        except click.UsageError as exc:
            raise _UsageError(exc) from None

    def resolve_command(self, ctx, args):
        try:
            return super().resolve_command(ctx, args)
        except click.UsageError as exc:
            raise _UsageError(exc) from None


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, package_name="cspr-planner",
                      message="%(prog)s %(version)s (distribution %(package)s)")
def main():
    """Plan dynamically feasible trajectories for cable-suspended parallel
    robots with three cable parallelograms (Mottola, Gosselin, Carricato 2019).

    \b
    Exit codes: 0 done and feasible, 1 infeasible, 2 bad input, 130 interrupted.
    Start with:  planner init > problem.yaml && planner validate problem.yaml
    """


class OutPath(click.Path):
    """A file to write, taken as given: :func:`planner.files.targets.validate_outputs` judges it
    (click's own checks would stop at a NUL byte with a traceback and
    answer a folder with a usage message of several lines)."""

    def __init__(self):
        super().__init__(dir_okay=False, allow_dash=True)

    def convert(self, value, param, ctx):
        return value


def csv_error(exc: ValueError, csv) -> InputError:
    """The bad input of a CSV that ``check``, ``simulate`` or ``certify``
    refuses, placed in it: the reader's and the simulator's one line
    ``CSV:LINE: what`` (or ``CSV: what``) becomes an InputError with that
    file and line (the ``file`` and ``line`` of the JSON error object), the
    words unchanged; a line that does not name the file gets it in front."""
    if isinstance(exc, InputError):
        return exc if exc.file else exc.located(file=str(csv))
    text, head = str(exc), f"{csv}:"
    if not text.startswith(head):
        return InputError((), text, file=str(csv))
    found = re.match(r"(\d+): ", text[len(head):])
    if found:
        return InputError((), text[len(head) + found.end():], file=str(csv),
                          line=int(found.group(1)))
    return InputError((), text[len(head):].lstrip(), file=str(csv))


class working:
    """An elapsed-time bar on the terminal while a long call runs (tqdm,
    refreshed from a background thread); nothing when ``enabled`` is False."""

    def __init__(self, what: str, enabled: bool):
        self.what, self.enabled = what, enabled

    def __enter__(self):
        if self.enabled:
            from tqdm import tqdm
            self.bar = tqdm(desc=self.what, bar_format="{desc}: {elapsed}", leave=False)
            self.stop = threading.Event()
            self.thread = threading.Thread(target=self._tick, daemon=True)
            self.thread.start()
        return self

    def _tick(self):
        while not self.stop.wait(0.2):
            self.bar.refresh()

    def __exit__(self, *exc):
        if self.enabled:
            self.stop.set()
            self.thread.join()
            self.bar.close()
        return False
