"""The ``planner`` command, thin over the library.

Exit codes: 0 done and feasible; 1 the motion (or CSV) is infeasible, with
the constraint, cable and time; 2 bad input, one line naming the file, key
and value; 130 interrupted (SIGINT or SIGTERM: one line, no temporary file
left, nothing half-written).  Output paths are checked before any work
(:func:`_check_outputs`), and a run's files are put in place together
(:class:`planner.atomic.Outputs`).  Built with click (maintained, composable commands, ``--help``
for free, the same exit code 2 for usage errors).
"""

from __future__ import annotations

import functools
import json
import math
import re
import sys
from importlib import resources

import click
import numpy as np

from . import __version__
from .errors import InputError, one_line

EXIT_INFEASIBLE = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


class Infeasible(Exception):
    """Raised by a command to exit with code 1 after printing ``message``."""

    def __init__(self, message: str, payload: dict | None = None):
        super().__init__(message)
        self.payload = payload or {}


#: Version of the ``--json`` output's layout (docs/json.md).
JSON_SCHEMA = 1

#: Files a command names in its JSON output whenever it takes them.
_FILE_KEYS = ("problem", "csv", "plot")


def _options(func):
    """--quiet and --json for every command, and the error-to-exit-code mapping."""

    @click.option("--quiet", "-q", is_flag=True, help="Print nothing but errors.")
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout "
                  "(docs/json.md).")
    @functools.wraps(func)
    def wrapper(*args, quiet=False, as_json=False, **kwargs):
        ctx = click.get_current_context()
        out = _Output(quiet, as_json, _json_head(ctx.command, ctx.info_name, kwargs))
        # numpy's overflow and invalid-value warnings say nothing to a user of the
        # command: a bad number is refused at its key, an infeasible motion says why.
        with _Interrupts(out) as interrupts, np.errstate(all="ignore"):
            try:
                payload = func(*args, out=out, **kwargs) or {}
            except InputError as err:
                out.fail(str(err), EXIT_BAD_INPUT, {}, err.to_dict())
            except OSError as exc:           # a file we could not read or write
                text = _os_error_text(exc)
                out.fail(text, EXIT_BAD_INPUT, {},
                         _error_object(text, file=exc.filename,
                                       message=exc.strerror or str(exc)))
            except Infeasible as exc:
                out.fail(str(exc), EXIT_INFEASIBLE, exc.payload)
            except KeyboardInterrupt:        # raised by hand, or SIGINT with another handler
                out.fail(interrupts.text("SIGINT"), EXIT_INTERRUPTED, {})
            out.done(payload)

    return wrapper


def _cluster_options(func):
    """``--scheduler`` and ``--workers``: where a Dask command runs
    (:func:`planner.cluster.dask_client`)."""
    func = click.option("--workers", type=click.IntRange(1, 1024), default=None,
                        help="Workers of the local cluster (default: the machine's "
                             "cores).")(func)
    return click.option("--scheduler", default=None, metavar="ADDRESS",
                        help="An existing Dask scheduler, e.g. tcp://host:8786 (default: a "
                             "local cluster of this machine's cores).")(func)


def _json_head(command, name, values) -> dict:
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


def _error_object(text: str, file=None, line=None, key=None, value=None, message=None) -> dict:
    """The JSON ``error`` object of a failure that is not an InputError
    (the same keys as :meth:`planner.errors.InputError.to_dict`)."""
    return {"file": None if file is None else str(file), "line": line, "key": key,
            "value": value, "message": message if message is not None else text, "text": text}


def _os_error_text(exc: OSError) -> str:
    """One line for an OSError: the file it names, then what went wrong."""
    import errno
    if exc.errno == errno.EPIPE and not exc.filename:
        _quiet_stdout()
        return "stdout was closed before everything was written (broken pipe)"
    name = f"{exc.filename}: " if exc.filename else ""
    return f"{name}{exc.strerror or exc}"


def _quiet_stdout() -> None:
    """Point a broken stdout at /dev/null, so that the interpreter's last
    flush does not print a second error."""
    import os
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        return
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, fd)
    os.close(null)


class _Output:
    """Where a command's words go: text on stdout (on stderr when stdout
    carries the CSV, ``to_stderr``), JSON, or nothing.  ``head`` starts
    every JSON object (:func:`_json_head`)."""

    def __init__(self, quiet: bool, as_json: bool, head: dict | None = None):
        self.quiet, self.as_json = quiet, as_json
        self.head = head or {"schema": JSON_SCHEMA, "command": None, "exit": None}
        self.to_stderr = False

    def say(self, text: str) -> None:
        if not self.quiet and not self.as_json:
            click.echo(text, err=self.to_stderr)

    def json_text(self, code: int, payload: dict, error: dict | None, indent=2) -> str:
        """The JSON object of a run that ends with exit ``code``."""
        data = {**self.head, **payload, "exit": code, "error": error}
        return json.dumps(data, indent=indent, default=_jsonable)

    def done(self, payload: dict) -> None:
        if self.as_json:
            click.echo(self.json_text(0, payload, None))

    def fail(self, message: str, code: int, payload: dict, error: dict | None = None) -> None:
        """Exit ``code`` after ``planner: message`` on stderr (and the JSON
        object, its ``error`` built from ``message`` unless given)."""
        if self.as_json:
            click.echo(self.json_text(code, payload, error or _error_object(message)))
        click.echo(f"planner: {message}", err=True)
        sys.exit(code)


class _Interrupts:
    """SIGINT and SIGTERM while a command runs: exit 130 at once, with one line.

    The handler removes this process's temporary files and the folders it
    made for them (:data:`planner.atomic.GUARD`), prints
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

    def __init__(self, out: _Output):
        self.out = out
        self.saved = {}
        self.exiting = False

    def __enter__(self):
        import signal
        import threading
        from .atomic import GUARD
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
        import signal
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
        import os
        import signal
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
                sys.stdout.write(self.out.json_text(EXIT_INTERRUPTED, {}, _error_object(text),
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


def _jsonable(x):
    import numpy as np
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


class _UsageError(click.UsageError):
    """A usage error shown as one line, ``planner: plan: Missing argument
    'PROBLEM' (see planner plan --help)``: the contract of exit 2, where
    click prints the usage, a hint and the error on four."""

    def __init__(self, exc: click.UsageError):
        super().__init__(exc.format_message(), exc.ctx)
        self.exit_code = exc.exit_code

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
                head = _json_head(self, info_name, {})
                click.echo(_Output(False, True, head).json_text(
                    exc.exit_code, {}, _error_object(text, key=key)))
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


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@_options
def validate(problem, out):
    """Check a problem file without planning.

    \b
    Example:
      planner validate problems/circle_sec7.yaml
    """
    from .problem import load_problem
    prob = load_problem(problem)
    robot = prob.robot
    kind = "special (constant tension ratios, Sec. 4)" if robot.special else "general"
    out.say(f"{problem}: valid. Robot: {kind} layout, {robot.mass:g} kg; "
            f"motion: {prob.motion.type}.")
    return {"valid": True, "special": robot.special, "motion": prob.motion.type}


@main.command()
@click.option("--layout", type=click.Choice(["sec7", "general"]), default="sec7",
              show_default=True, help="The robot: the Sec. 7 layout or a general one.")
@click.option("--motion", type=click.Choice(["periodic", "point-to-point", "path"]),
              default="periodic", show_default=True, help="The kind of motion.")
@click.option("--example", metavar="NAME", default=None,
              help="Print the example problem file NAME instead (see --list).")
@click.option("--list", "list_examples", is_flag=True,
              help="List the example problem files, one name a line with what it shows.")
@click.pass_context
def init(ctx, layout, motion, example, list_examples):
    """Print a commented starting problem file, or one of the examples.

    \b
    Example:
      planner init --layout sec7 --motion periodic > circle.yaml
      planner init --list
      planner init --example p2p_single_sec7 > p2p.yaml
    """
    from .shipped import example_names, example_summary, example_text
    try:
        if example is not None or list_examples:
            given = [f"--{name}" for name in ("layout", "motion")
                     if ctx.get_parameter_source(name) is not click.core.ParameterSource.DEFAULT]
            if example is not None and list_examples:
                given.append("--example")
            if given:
                option = "--list" if list_examples else "--example"
                raise InputError((option,), f"takes no {' or '.join(given)}: the examples "
                                 "are whole problem files")
        if list_examples:
            names = example_names()
            width = max(map(len, names))
            click.echo("\n".join(f"{n:<{width}}  {example_summary(n)}" for n in names))
            return
        if example is not None:
            click.echo(example_text(example), nl=False)
            return
    except InputError as err:
        _Output(False, False).fail(str(err), EXIT_BAD_INPUT, {})
    base = resources.files("planner") / "templates"
    robot = (base / f"robot_{layout}.yaml").read_text(encoding="utf-8")
    motion_text = (base / f"motion_{motion.replace('-', '_')}_{layout}.yaml").read_text(encoding="utf-8")
    click.echo(robot.rstrip("\n") + "\n\n" + motion_text, nl=False)


class _OutPath(click.Path):
    """A file to write, taken as given: :func:`_check_outputs` judges it
    (click's own checks would stop at a NUL byte with a traceback and
    answer a folder with a usage message of several lines)."""

    def __init__(self):
        super().__init__(dir_okay=False, allow_dash=True)

    def convert(self, value, param, ctx):
        return value


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.option("--plot", type=_OutPath(), default=None,
              help="Write a 3D picture of the workspaces to this PNG.")
@_options
def workspace(problem, plot, out):
    """Describe the workspaces and singularity loci of a problem's robot.

    \b
    Prints plane Pi, the static workspace (the prism of Sec. 4 for a special
    layout, a sampled volume otherwise), the quadric Sigma and the home pose.
    Example:
      planner workspace problems/circle_sec7.yaml --plot ws.png
    """
    from .problem import load_problem
    from . import workspace as ws
    robot = load_problem(problem).robot
    if plot is not None:
        _check_outputs([_Target(plot, ("--plot",), explicit=True)],
                       inputs={"the problem file": problem})
    info = ws.describe(robot)
    for line in ws.describe_lines(info):
        out.say(line)
    if plot is not None:
        from .plots import plot_workspace
        _write_plot(plot, lambda fh: plot_workspace(robot, fh))
        out.say(f"wrote {plot}")
        info["plot"] = plot
    return info


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "csv", type=_OutPath(), default=None,
              help="Where to write the CSV, '-' for stdout (then no sidecar and the "
                   "report goes to stderr). Default: output.csv of the problem file, "
                   "else out/<problem name>.csv.")
@click.option("--plot", type=_OutPath(), default=None,
              help="Also write a picture of the plan to this PNG.")
@click.option("--force", is_flag=True,
              help="Write the CSV even when the verifier or the elastic simulation rejects "
                   "it (marked infeasible in the sidecar). Never play such a file on a robot.")
@click.option("--no-simulate", "no_simulate", is_flag=True,
              help="Skip the elastic simulation before writing (the sidecar says the plan "
                   "is not proven on elastic cables).")
@_options
def plan(problem, csv, plot, force, no_simulate, out):
    """Plan the motion of a problem, verify it, export the winch angles.

    \b
    Writes the CSV the controller plays (rows at t = k / rate) and its JSON
    sidecar, and the picture if asked, all put in place together; exit 1,
    writing nothing, when the motion is infeasible: on rigid cables (the
    verifier) or on elastic ones (the nominal elastic simulation drops a
    tension below half of tau_min or strays 2 mm). Output paths are checked
    before planning: not the problem file, not each other, not a folder, a
    device, a FIFO, a socket or a symbolic link; a missing last folder
    (out/) is made.
    Example:
      planner plan problems/circle_sec7.yaml -o circle.csv --plot circle.png
    """
    import os
    from pathlib import Path
    from .atomic import Outputs
    from .export import InfeasibleError, SimulationError, export_csv
    from .problem import load_problem
    from .solve import solve
    prob = load_problem(problem)
    to_stdout = csv == "-"
    if csv is not None:
        csv_target = _Target(csv, ("--output",), explicit=True)
    elif prob.output.csv is not None:
        csv_target = _Target(prob.output.csv, ("output", "csv"), file=problem)
    else:
        csv_target = _Target(os.path.join("out", Path(problem).stem + ".csv"), ("--output",),
                             note="the default")
    csv = csv_target.path
    if plot is not None:
        plot_target = _Target(plot, ("--plot",), explicit=True)
    elif prob.output.plot is not None:
        plot_target = _Target(prob.output.plot, ("output", "plot"), file=problem)
    else:
        plot_target = None
    plot = plot_target.path if plot_target else None
    if prob.robot.winch is None:
        raise InputError(("robot", "winch"), "is required to export winch angles: give at "
                         "least drum_radius", file=problem)
    if to_stdout and out.as_json:
        raise InputError(("--output",), "the CSV goes to stdout, which --json uses too: "
                         "give -o FILE, or leave out --json", csv)
    targets = [plot_target] if to_stdout else [csv_target, csv_target.sidecar(), plot_target]
    _check_outputs([t for t in targets if t is not None], inputs={"the problem file": problem})
    out.to_stderr = to_stdout
    result = solve(prob, progress=not (out.quiet or out.as_json) and sys.stderr.isatty(),
                   simulate=not no_simulate)
    if result.success and result.trajectory.duration * prob.output.rate > MAX_ROWS:
        raise InputError(("output", "rate"), f"the motion lasts {result.trajectory.duration:.1f} s: "
                         f"at this rate the CSV would have more than {MAX_ROWS:.0e} rows",
                         prob.output.rate, file=problem)
    payload = {"problem": problem, "success": result.success, "message": result.message,
               "details": result.details}
    if result.report is not None:
        payload["report"] = result.report.to_dict()
    if not result.success and not (force and result.trajectory is not None):
        raise Infeasible(_infeasible_text(result), payload)
    out.say(result.message)
    try:
        with Outputs() as outputs:      # every file renamed at the end, or none
            if plot:                     # first: a failing picture writes nothing
                from .plots import plot_plan
                samples = result.trajectory.sample(prob.output.rate)
                outputs.folder(plot)
                _write_figure(plot, lambda fh: plot_plan(prob.robot, samples, fh,
                                                         title=Path(problem).name))
            if not to_stdout:
                outputs.folder(csv)
            report = export_csv(prob.robot, result.trajectory,
                                sys.stdout if to_stdout else csv, rate=prob.output.rate,
                                problem_hash=f"sha256:{prob.sha256}", force=force,
                                source=problem, simulate=not no_simulate)
    except InfeasibleError as exc:
        raise Infeasible(f"the exporter's check rejects the trajectory: "
                         f"{exc.report.violations[0].describe()}", payload) from None
    except SimulationError as exc:
        payload["simulation"] = exc.gate.summary
        raise Infeasible(str(exc), payload) from None
    except InputError:
        raise
    except ValueError as exc:                # not at rest at the ends, or outside the SEW
        raise Infeasible(f"the exporter refuses the trajectory: {exc}", payload) from None
    simulated = report.simulation
    if not report.feasible:
        out.say("WARNING: written with --force although infeasible:\n" + report.summary())
    else:
        out.say(report.summary())
    if simulated is None:
        out.say("not simulated on elastic cables (--no-simulate)")
    else:
        out.say(("" if simulated["ok"] else "WARNING: written with --force although the ")
                + simulated["message"])
    if to_stdout:
        out.say("wrote the CSV to stdout; no sidecar (it needs a file: -o FILE)")
        payload.update(csv="-", sidecar=None)
    else:
        out.say(f"wrote {csv} and {csv}.json")
        payload.update(csv=csv, sidecar=csv + ".json")
    payload.update(report=report.to_dict(), simulation=simulated)
    if plot:
        out.say(f"wrote {plot}")
        payload["plot"] = plot
    if not report.feasible:
        raise Infeasible("written with --force, but infeasible: "
                         + report.violations[0].describe(), payload)
    if simulated is not None and not simulated["ok"]:
        raise Infeasible("written with --force, but " + simulated["message"], payload)
    return payload


#: Largest CSV `plan` writes, rows.
MAX_ROWS = 2e7


class _Target:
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

    def sidecar(self) -> "_Target":
        side = _Target(self.path + ".json", self.key, self.file, self.explicit, self.note,
                       label=f"its sidecar {self.path + '.json'!r}")
        side.value = self.path
        return side

    def error(self, message: str) -> InputError:
        if self.label:
            message = f"{self.label} {message}"
        if self.note:
            message += f" ({self.note})"
        return _PathError(self.key, message, self.value, file=self.file)


class _PathError(InputError):
    """An :class:`InputError` about a path, printed whole (not cut at 60
    characters like other values), escaped onto one line by ``repr``."""

    def __str__(self) -> str:
        from .errors import format_key
        where = f"{self.file}: " if self.file else ""
        return f"{where}{format_key(self.key)} = {self.value!r}: {self.message}"


def _check_outputs(targets, inputs=None) -> None:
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
    links) or another target."""
    for target in targets:
        _check_output(target)
    inputs = inputs or {}
    for k, target in enumerate(targets):
        for words, path in inputs.items():
            if path is not None and _same_file(target.path, path):
                raise target.error(f"is {words}: it would be overwritten")
        for other in targets[:k]:
            if _same_file(target.path, other.path):
                what = "the sidecar of" if other.label else "the same file as"
                raise target.error(f"is {what} {_key_text(other)} = {other.value!r}")


def _key_text(target) -> str:
    from .errors import format_key
    return format_key(target.key)


def _check_output(target) -> None:
    import os
    import stat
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
        st = os.lstat(path)
    except FileNotFoundError:
        st = None
    except NotADirectoryError:
        st = None                        # a file above it: said below
    except OSError as exc:               # too long, a loop of links, no access...
        raise target.error(f"cannot be used: {exc.strerror or exc}") from None
    if st is not None:
        mode = st.st_mode
        if stat.S_ISLNK(mode):
            raise target.error(f"is a symbolic link (to {os.readlink(path)!r}): writing "
                               "would replace the link; give the file it points to")
        if stat.S_ISDIR(mode):
            raise target.error("is a folder, not a file")
        if not stat.S_ISREG(mode):
            kind = ("a character device" if stat.S_ISCHR(mode) else
                    "a block device" if stat.S_ISBLK(mode) else
                    "a FIFO" if stat.S_ISFIFO(mode) else
                    "a socket" if stat.S_ISSOCK(mode) else "a special file")
            raise target.error(f"is {kind}, not a regular file")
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
    import os
    rel = os.path.relpath(path)
    return path if rel.startswith("..") else rel


def _same_file(a, b) -> bool:
    """Whether paths ``a`` and ``b`` are one file: the same inode when both
    exist (symbolic and hard links included), else the same resolved path."""
    import os
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        pass
    try:
        return os.path.normcase(os.path.realpath(a)) == os.path.normcase(os.path.realpath(b))
    except (OSError, ValueError):
        return False


def _infeasible_text(result) -> str:
    """The message for an infeasible plan: the reason and the first violation."""
    text = result.message
    if result.report is not None and not result.report.feasible:
        first = result.report.violations[0].describe()
        if first not in text:
            text += "\n  " + first
    return text


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("csv", type=click.Path(dir_okay=False))
@click.option("--no-simulate", "no_simulate", is_flag=True,
              help="Skip the elastic simulation of the CSV.")
@_options
def check(problem, csv, no_simulate, out):
    """Check a controller CSV against a problem's robot.

    \b
    The columns must agree with each other (velocity and acceleration are the
    derivatives of position; cable lengths, drum angles and tensions follow
    from them; forward kinematics of the lengths gives back the positions)
    and the verifier must pass the motion, and the nominal elastic
    simulation must keep every tension above half of tau_min and track the
    plan within 2 mm. Exit 1 says what fails.
    Example:
      planner check problems/circle_sec7.yaml out/circle_sec7.csv
    """
    from .csvcheck import check_csv
    from .problem import load_problem
    robot = load_problem(problem).robot
    try:
        result = check_csv(robot, csv, simulate=not no_simulate)
    except ValueError as exc:
        raise _csv_error(exc, csv) from None
    payload = {"csv": csv, "consistent": not result.disagreements,
               "disagreements": result.disagreements,
               "report": None if result.report is None else result.report.to_dict(),
               "simulation": None if result.simulation is None else result.simulation.summary}
    if not result.ok:
        lines = [f"{csv}: rejected"] + [f"  column mismatch: {d}" for d in result.disagreements]
        if result.report is not None and not result.report.feasible:
            lines += ["  " + c.describe() for c in result.report.violations]
        if result.simulation is not None and not result.simulation.ok:
            lines.append("  " + result.simulation.message)
        raise Infeasible("\n".join(lines), payload)
    out.say(f"{csv}: columns consistent; " + result.report.summary())
    out.say(result.simulation.message if result.simulation is not None
            else "not simulated on elastic cables (--no-simulate)")
    return payload


def _csv_error(exc: ValueError, csv) -> InputError:
    """The bad input of a CSV that ``check``, ``simulate`` or ``certify``
    refuses, placed in it: the reader's and the simulator's one line
    ``CSV:LINE: what`` (or ``CSV: what``) becomes an InputError with that
    file and line (the ``file`` and ``line`` of the JSON error object), the
    words unchanged; a line that does not name the file gets it in front."""
    if isinstance(exc, InputError):
        return exc
    text, head = str(exc), f"{csv}:"
    if not text.startswith(head):
        return InputError((), text, file=str(csv))
    found = re.match(r"(\d+): ", text[len(head):])
    if found:
        return InputError((), text[len(head) + found.end():], file=str(csv),
                          line=int(found.group(1)))
    return InputError((), text[len(head):].lstrip(), file=str(csv))


def _numbers(text, counts, option, unit):
    """Parse 'a,b,c' into floats; exactly one of ``counts`` values, else exit 2."""
    if text is None:
        return None
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in counts or not all(math.isfinite(x) for x in values):
        want = " or ".join(str(c) for c in counts)
        raise InputError((option,), f"must be {want} comma-separated finite numbers ({unit})", text)
    return values[0] if len(values) == 1 else values


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("csv", type=click.Path(dir_okay=False))
@click.option("--com-offset", default=None, metavar="DX,DY,DZ",
              help="Real centre of mass minus P, m (default: the robot file's com_offset).")
@click.option("--stiffness", default=None, metavar="EA[,EA2..EA6]",
              help="Cable axial stiffness EA, N: one value or six (default: the robot "
                   "file's elasticity.stiffness; another value is a model error).")
@click.option("--length-error", default=None, metavar="E1,..,E6",
              help="Per-cable length error added to the commanded lengths, m.")
@click.option("--damping", type=float, default=None,
              help="Damping ratio of the cable bounce mode (default: the robot file's "
                   "elasticity.damping).")
@click.option("--lag", type=float, default=None,
              help="First-order winch tracking lag, s (default none).")
@click.option("--mass", type=float, default=None,
              help="The real platform mass, kg (default: the robot file's; the plan was "
                   "made for that).")
@click.option("--tolerance", type=float, default=None,
              help="Largest tracking error accepted, m (default 0.01).")
@click.option("--plot", type=_OutPath(), default=None,
              help="Write tracking error and roll/pitch/yaw over time to this PNG.")
@_options
def simulate(problem, csv, com_offset, stiffness, length_error, damping, lag, mass, tolerance,
             plot, out):
    """Play a CSV on a simulated robot: rigid platform, elastic unilateral cables.

    \b
    The winches follow the CSV's drum columns from the home assembly; the
    platform (6 DOF, centre of mass possibly off P) hangs on six springs that
    pull only when stretched. The first row may be at rest or moving.
    Exit 0 when every cable stays taut and the platform tracks the plan
    within the tolerance, 1 (saying when and which cable) otherwise.
    Example:
      planner simulate problems/circle_sec7.yaml out/circle_sec7.csv --com-offset 0.01,0,0
    """
    from . import simulate as sim
    kwargs = {}
    offset = _numbers(com_offset, (3,), "--com-offset", "m")
    if offset is not None:
        kwargs["com_offset"] = offset
    ea = _numbers(stiffness, (1, 6), "--stiffness", "N")
    if ea is not None:
        kwargs["stiffness"] = ea
    err = _numbers(length_error, (6,), "--length-error", "m")
    if err is not None:
        kwargs["length_error"] = err
    for name, value in (("damping", damping), ("lag", lag), ("mass", mass),
                        ("tolerance", tolerance)):
        if value is not None:
            kwargs[name] = value
    if plot is not None:
        _check_outputs([_Target(plot, ("--plot",), explicit=True)],
                       inputs={"the problem file": problem, "the CSV file": csv})
    try:
        with _working("simulating", not (out.quiet or out.as_json) and sys.stderr.isatty()):
            result = sim.simulate_csv(problem, csv, **kwargs)
    except ValueError as exc:
        raise _csv_error(exc, csv) from None
    payload = result.summary()
    if plot is not None:
        _write_plot(plot, lambda fh: sim.plot_simulation(result, fh))
        payload["plot"] = plot
    if not result.ok:
        raise Infeasible(result.message, payload)
    out.say(result.message)
    return payload


#: Most simulations one ``certify`` may ask for.
MAX_RUNS = 100_000


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("csv", type=click.Path(dir_okay=False))
@click.option("--runs", type=click.IntRange(1, MAX_RUNS), default=200, show_default=True,
              help="Elastic simulations, each with errors drawn from the problem's "
                   "uncertainty set.")
@click.option("--seed", type=click.IntRange(0, 2 ** 63 - 1), default=0, show_default=True,
              help="Seed of the draws: the same seed gives the same result on any cluster.")
@_cluster_options
@click.option("--max-slack-probability", type=click.FloatRange(0, 1, min_open=True),
              default=0.01, show_default=True,
              help="Exit 0 only when no run goes slack and the 95 % upper bound on the "
                   "slack probability is below this.")
@click.option("--plot", type=click.Path(dir_okay=False), default=None,
              help="Write histograms of the smallest tension, tracking error and tilt.")
@_options
def certify(problem, csv, runs, seed, scheduler, workers, max_slack_probability, plot, out):
    """Monte-Carlo certificate of a CSV over the problem's uncertainty set.

    \b
    Plays the CSV on --runs elastic simulations whose mass, CoM offset, cable
    lengths, stiffness and winch lag are drawn from the problem file's
    uncertainty: block, in parallel on Dask, and reports how many went
    slack, a 95 % upper bound on the slack probability, quantiles of the
    smallest tension, tracking error and tilt, and the worst run's draw
    (replay it with planner simulate). The result goes into the CSV's
    sidecar as a certificate block. Exit 0 when no run went slack and the
    bound is below --max-slack-probability, 1 otherwise.
    Example:
      planner certify problems/circle_sec7.yaml out/circle_sec7.csv --runs 200 --seed 1
    """
    import json
    import os
    from .atomic import atomic_write
    from .export import json_safe, read_csv
    from .problem import load_problem
    from .robust import Uncertainty, certify as run_certify, plot_certificate, simulate_draws
    from .schema import MAX_SIMULATION_ROWS
    from .simulate import refuse_long_csv
    prob = load_problem(problem)
    robot = prob.robot
    uncertainty = prob.uncertainty or Uncertainty()
    try:
        refuse_long_csv(robot, csv, max_rows=MAX_SIMULATION_ROWS)
        rows = read_csv(csv)
        nominal = simulate_draws(robot, rows, [Uncertainty().draw(robot, 0, seed)])[0]
    except ValueError as exc:
        raise _csv_error(exc, csv) from None
    sidecar = csv + ".json"
    targets = [_Target(plot, ("--plot",), explicit=True)] if plot is not None else []
    if targets:
        _check_outputs(targets, inputs={"the problem file": problem, "the CSV file": csv})
    cert = run_certify(robot, rows, uncertainty, runs, seed=seed, scheduler=scheduler,
                       workers=workers,
                       progress=not (out.quiet or out.as_json) and sys.stderr.isatty())
    payload = cert.to_dict()
    payload["passed"] = cert.passed(max_slack_probability)
    payload["max_slack_probability"] = max_slack_probability
    if plot is not None:
        _write_plot(plot, lambda fh: plot_certificate(cert, fh))
        payload["plot"] = plot
    if os.path.isfile(sidecar):
        try:
            with open(sidecar, encoding="utf-8") as fh:
                data = json.load(fh)
        except (OSError, ValueError):
            data = None
        if isinstance(data, dict):
            data["certificate"] = dict(payload, problem_hash=f"sha256:{prob.sha256}")
            text = json.dumps(json_safe(data), indent=2, allow_nan=False) + "\n"
            atomic_write([(sidecar, lambda fh: fh.write(text))])
            payload["sidecar"] = sidecar
    low = cert.min_tension["min"]
    text = (f"{cert.runs} runs over {uncertainty.describe()}: {cert.slack_runs} with a slack "
            f"cable; slack probability <= {cert.slack_probability_upper95:.3g} (95 %); "
            f"smallest tension {'-' if low is None else format(low, '.3g')} N "
            f"(nominal {nominal['min_tension']:.3g} N); worst run {cert.worst['run']}")
    if not payload["passed"]:
        raise Infeasible(text + f": not certified (needs no slack run and a bound below "
                         f"{max_slack_probability:g})", payload)
    out.say(text + ": certified")
    return payload


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("csv", type=click.Path(dir_okay=False))
@click.option("-o", "--output", "movie", type=_OutPath(), required=True,
              help="The animation to write: .gif, .mp4 (needs ffmpeg) or .html.")
@click.option("--speed", type=float, default=1.0, show_default=True,
              help="Seconds of motion per second of animation (1: real time).")
@click.option("--fps", type=float, default=25.0, show_default=True,
              help="Frames per second; a frame every speed/fps seconds of motion.")
@_options
def animate(problem, csv, movie, speed, fps, out):
    """Animate a CSV: the platform and its six cables over the static workspace.

    \b
    Each frame shows the CSV row nearest to its time, the time and the
    smallest and largest cable tension; real time by default. At most 2000
    frames: raise --speed or lower --fps for a longer motion. The output is
    checked like plan -o (not an input, not a folder, a device or a link)
    and written whole or not at all.
    Example:
      planner animate problems/circle_sec7.yaml out/circle_sec7.csv -o circle.gif
    """
    from . import animate as anim
    from .atomic import Outputs
    from .export import read_csv
    from .problem import load_problem
    target = _Target(movie, ("--output",), explicit=True)
    if movie == "-":
        raise target.error("an animation cannot go to stdout: give a file name")
    try:
        anim.check_format(movie)
    except InputError as err:
        raise target.error(err.message) from None
    _check_outputs([target], inputs={"the problem file": problem, "the CSV file": csv})
    robot = load_problem(problem).robot
    try:
        rows = read_csv(csv, required=anim.ROW_COLUMNS)
    except InputError:
        raise
    except ValueError as exc:
        raise InputError((), str(exc)) from None
    try:
        frames = len(anim.frame_rows(rows["t"], fps=fps, speed=speed))
    except InputError as err:
        raise InputError((f"--{err.key[0]}",), err.message, err.value) from None
    with _working("animating", not (out.quiet or out.as_json) and sys.stderr.isatty()):
        with Outputs() as outputs:
            outputs.folder(movie)
            anim.save(anim.animation(robot, rows, fps=fps, speed=speed), movie)
    out.say(f"wrote {movie}: {frames} frames at {fps:g} frames/s, speed x{speed:g}")
    return {"animation": movie, "frames": frames, "fps": fps, "speed": speed}


def _study_output(path, inputs, plot=None) -> str:
    """Check a study's table and plot paths (bad input before any case
    runs); the table's format, ``csv`` or ``parquet`` (which needs pyarrow)."""
    from .sweep import table_format
    targets = [_Target(path, ("--output",), explicit=True)]
    if plot is not None:
        targets.append(_Target(plot, ("--plot",), explicit=True))
    if path == "-":
        raise InputError(("--output",), "a study's table needs a file name (its cache "
                         "folder sits next to it)", path)
    _check_outputs(targets, inputs=inputs)
    fmt = table_format(path)
    if fmt == "parquet":
        from importlib.util import find_spec
        if find_spec("pyarrow") is None:
            raise InputError(("--output",), "writing Parquet needs pyarrow (pip install "
                             "'cspr-planner[studies]'); or give a .csv name", path)
    return fmt


def _write_study(path, fmt, columns, plot, draw) -> None:
    """The table and its picture, put in place together."""
    from .atomic import Outputs, atomic_write
    from .sweep import write_table
    with Outputs() as outputs:
        if plot is not None:
            outputs.folder(plot)
            _write_figure(plot, draw)
        outputs.folder(path)
        atomic_write([(path, lambda fh: write_table(columns, fh, fmt))], binary=True)




@main.command()
@click.argument("sweep_file", metavar="SWEEP", type=click.Path(dir_okay=False))
@click.option("-o", "--output", required=True, type=_OutPath(),
              help="The results table: .parquet (needs pyarrow) or .csv. Finished cases "
                   "are kept in OUTPUT.cache/, so a rerun resumes.")
@_cluster_options
@click.option("--plot", type=_OutPath(), default=None,
              help="Write a summary PNG: duration against each numeric parameter.")
@_options
def sweep(sweep_file, output, scheduler, workers, plot, out):
    """Plan every case of a parameter sweep, on Dask, resumably.

    \b
    SWEEP names a base problem and the keys to vary (a list of values or
    {from, to, num} each); the cases are their grid. Each case is planned
    as planner plan would (verified, gated on the elastic simulation) and
    gives one row: case (hash of the resolved problem), the parameters,
    status (feasible / infeasible / bad input), reason, duration, binding,
    blocking, the worst margin of each constraint, solve_time. A killed
    sweep run again resumes from OUTPUT.cache/.
    Example:
      planner sweep studies/radius_mass.yaml -o out/radius_mass.parquet
    """
    from .casecache import CaseCache
    from .cluster import dask_client
    from .studyplots import plot_sweep
    from .sweep import load_sweep, run_cases, table
    spec = load_sweep(sweep_file)
    fmt = _study_output(output, {"the sweep file": sweep_file, "the base problem": spec.base},
                        plot)
    with CaseCache(output + ".cache", ("--output",)) as cache:
        with dask_client(scheduler, workers) as client:
            rows = run_cases(spec.cases, cache, client, desc="sweep",
                             progress=not (out.quiet or out.as_json) and sys.stderr.isatty())
    columns = table(spec, rows)
    _write_study(output, fmt, columns, plot, lambda fh: plot_sweep(columns, spec.names, fh))
    counts = {s: columns["status"].count(s) for s in dict.fromkeys(columns["status"])}
    out.say(f"{len(spec.cases)} cases: " + ", ".join(f"{n} {s}" for s, n in counts.items())
            + f"; wrote {output}" + (f" and {plot}" if plot else ""))
    return {"sweep": sweep_file, "output": output, "cases": len(spec.cases),
            "statuses": counts, "plot": plot}


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.option("--plane", default=None, metavar="z=H",
              help="The horizontal plane of the grid (default: the height of the start).")
@click.option("--step", type=float, default=0.1, show_default=True, help="Grid step, m.")
@click.option("--extent", default="2", show_default=True, metavar="X0,X1,Y0,Y1|R",
              help="The grid's x and y ranges in m, or a half-width R around the start.")
@click.option("-o", "--output", default="reach.csv", show_default=True, type=_OutPath(),
              help="The table: x, y, z, reachable, duration, binding, blocking (.csv or "
                   ".parquet). Finished points are kept in OUTPUT.cache/.")
@_cluster_options
@click.option("--plot", type=_OutPath(), default=None,
              help="Write the map over the static workspace and the frame to this PNG.")
@_options
def reach(problem, plane, step, extent, output, scheduler, workers, plot, out):
    """Map where a rest-to-rest min-time swing from the start can go and come back.

    \b
    For each grid point: a point-to-point motion from the problem's start
    (a point-to-point motion's start, else home) to the point, reached with
    zero velocity, and back to rest at the start, planned as planner plan
    would; the point is reachable when that motion is feasible. Each point
    starts from the plan of its neighbour one step nearer the start. Runs on
    Dask like planner sweep, outward from the start, resumable.
    Example:
      planner reach problems/p2p_single_sec7.yaml --step 0.2 -o out/reach.csv --plot out/reach.png
    """
    from .casecache import CaseCache
    from .cluster import dask_client
    from .problem import load_problem
    from .reach import (grid_points, outward, parse_extent, parse_plane, reach_cases,
                        reach_start, reach_table)
    from .studyplots import plot_reach
    from .sweep import run_cases
    from .yamlio import load_yaml
    prob = load_problem(problem)
    start = reach_start(prob)
    z = float(start[2]) if plane is None else parse_plane(plane)
    points = grid_points(parse_extent(extent, start), step, z)
    fmt = _study_output(output, {"the problem file": problem}, plot)
    cases = reach_cases(load_yaml(problem).data, start, points, step)
    with CaseCache(output + ".cache", ("--output",)) as cache:
        with dask_client(scheduler, workers) as client:
            rows = run_cases(outward(cases, start), cache, client, desc="reach", seeded=True,
                             progress=not (out.quiet or out.as_json) and sys.stderr.isatty())
    columns = reach_table(cases, rows)
    _write_study(output, fmt, columns, plot,
                 lambda fh: plot_reach(prob.robot, columns, start, fh))
    count = sum(columns["reachable"])
    area = count * step * step
    out.say(f"{count} of {len(cases)} points reachable (about {area:.3g} m^2 at z = {z:g} m); "
            f"wrote {output}" + (f" and {plot}" if plot else ""))
    return {"problem": problem, "output": output, "points": len(cases), "reachable": count,
            "area_m2": area, "plot": plot}


class _working:
    """An elapsed-time bar on the terminal while a long call runs (tqdm,
    refreshed from a background thread); nothing when ``enabled`` is False."""

    def __init__(self, what: str, enabled: bool):
        self.what, self.enabled = what, enabled

    def __enter__(self):
        if self.enabled:
            import threading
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


def _write_figure(path, draw) -> None:
    """Write a PNG all at once (:func:`planner.atomic.atomic_write`):
    ``draw(fh)`` draws into a binary file beside ``path``, renamed when done
    (inside ``with Outputs():``, when the block ends).  A drawing that
    fails (not for want of disk or rights: that OSError names the file) is
    bad input naming ``--plot``, and writes nothing."""
    import os
    from .atomic import atomic_write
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


def _write_plot(path, draw) -> None:
    """:func:`_write_figure` for a command whose only output is the picture:
    its missing last folder made (and removed again if the drawing fails)."""
    from .atomic import Outputs
    with Outputs() as outputs:
        outputs.folder(path)
        _write_figure(path, draw)


if __name__ == "__main__":   # pragma: no cover
    main()
