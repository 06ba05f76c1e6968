"""``planner stream``: the online planner (:class:`planner.online.OnlinePlanner`)
on JSON lines, for a controller written in any language.

Each line on stdin is one request, ``{"id": "r1", "target": [x, y, z],
"at": 1.25}``; each gets exactly one line on stdout, in order, written and
flushed before the next line is read: the accepted leg's times and the CSV
of its rows (``DIR/<id>.csv``, written atomically), or ``{"id": ..., "ok":
false, "error": "one line"}``.  No request ends the stream: a bad line, an
unknown key, an unreachable target or an ``at`` outside the running leg is
refused and the running leg, its way to rest included, stands.  EOF ends it:
the run the drive plays, the accepted legs joined (each leg's rows before the
next one's ``at``, the last leg whole), is written to ``DIR/run.csv`` with
its sidecar, atomically, when a leg was accepted (the id ``run`` is
reserved), and the exit is 0 (1 if the joined run fails its verification or
the elastic gate: nothing written); a bad problem file or output folder is
exit 2 before stdin is read; SIGINT and SIGTERM exit 130 leaving no
temporary file (:class:`planner.cli.group.Interrupts`).  The protocol is in
docs/json.md.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
import time
from pathlib import Path
from typing import Optional

import click
import numpy as np

from ..errors import InfeasibleError, InputError, one_line
from ..files.atomic import GUARD
from ..files.targets import PathError, Target, validate_outputs
from ..files.userfile import MAX_LINE_BYTES, shown
from .group import (EXIT_BAD_INPUT, EXIT_INFEASIBLE, Bounded, EXIT_INTERRUPTED, Interrupts,
                    Output, error_object, main, os_error_text)

#: The keys a request may hold.
KEYS = ("id", "target", "at")

#: Longest id, characters (it names a file: ``<id>.csv``).
MAX_ID = 64

#: An id: a letter or digit, then letters, digits, ``_``, ``-`` and ``.``
#: (never two dots in a row): a file name on every file system, never
#: hidden, never a path.
ID_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")

#: The run's file, ``DIR/run.csv`` (and its sidecar ``run.csv.json``): the
#: id ``run`` is refused, compared ignoring case.
RUN = "run"

#: Longest refusal text, characters.
MAX_ERROR = 1000


class Refused(Exception):
    """A request refused; ``str`` is its one line."""


@main.command()
@click.argument("problem", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", default=None, metavar="DIR",
              help="The folder of the legs' CSVs, DIR/<id>.csv, and at EOF of the run "
                   "they make, DIR/run.csv (made if missing). "
                   "Default: out/<problem name>-stream.")
@click.option("--budget-ms", type=Bounded(0.0, 3.6e6, min_open=True),
              default=None, metavar="MS",
              help="The planner's time budget of a request, ms: past it no solve goes on and "
                   "a request with no verified leg is refused (default: none; the checks "
                   "after the plan are not counted).")
@click.option("--prepare", is_flag=True,
              help="Build the solvers before reading stdin (a first leg to the problem's "
                   "first target and a retarget of it, planned and forgotten; their "
                   "derivatives compiled to C and kept on disk): the first requests are "
                   "answered without building them.")
@click.option("--quiet", "-q", is_flag=True,
              help="Print nothing on stderr but errors (stdout carries the answers).")
def stream(problem, out_dir, budget_ms, prepare, quiet):
    """Plan legs online: JSON requests on stdin, one answer line each on stdout.

    \b
    A request is one line, {"id": "r1", "target": [x, y, z], "at": 1.25}.
    The first accepted one starts the run from rest at the problem's start;
    without "at" a leg is appended (it takes over when the running leg
    reaches its target); with "at" (s, on the run's clock) it retargets the
    running leg there. Each line gets one line back, at once:
    {"id", "ok": true, "at", "reach", "end", "append_at", "miss_m", "kept_miss_m", "csv",
    "solve_ms", "total_ms"} with the leg's rows in DIR/<id>.csv, or
    {"id", "ok": false, "error"}. EOF ends the stream (exit 0): the run
    the drive plays, the accepted legs joined (each leg's rows before the
    next one's "at", the last leg whole), goes to DIR/run.csv and its
    sidecar DIR/run.csv.json, written whole or not at all, when a leg was
    accepted (the id "run" is refused); exit 1 writes nothing when the
    joined run fails the verifier or the elastic gate. Check it with
    planner check PROBLEM DIR/run.csv. Protocol: docs/json.md.
    Example:
      printf '{"id": "a", "target": [0.7, 0, -1.2]}\\n' |
        planner stream problems/p2p_single_sec7.yaml --out legs
    """
    out = Output(quiet, False, {"command": "stream"})
    out.to_stderr = True
    with Interrupts(out) as interrupts, np.errstate(all="ignore"):
        try:
            _serve(problem, out_dir, out, budget_ms, prepare)
        except InputError as err:
            out.fail(str(err), EXIT_BAD_INPUT, {}, err.to_dict())
        except OSError as exc:           # stdin or stdout failed (a broken pipe)
            text = os_error_text(exc)
            out.fail(text, EXIT_BAD_INPUT, {}, error_object(text, file=exc.filename))
        except KeyboardInterrupt:        # raised by hand, or SIGINT with another handler
            out.fail(interrupts.text("SIGINT"), EXIT_INTERRUPTED, {})


def _serve(problem, out_dir, out: Output, budget_ms=None, prepare=False) -> None:
    """The stream: the problem and the folder checked, the solvers built
    when asked (``prepare``: :meth:`~planner.online.OnlinePlanner.prepare`),
    then one answer a line (``budget_ms``: :class:`~planner.online.OnlinePlanner`'s)."""
    from ..online import OnlinePlanner
    from ..problem.problem import load_problem
    from ..robot.columns import require_winch
    prob = load_problem(problem)
    kind = getattr(prob.motion, "type", None)
    if kind != "point-to-point":
        raise InputError(("motion", "type"), "planner stream needs a point-to-point problem "
                         "(its robot, limits, start, end and output.rate)", kind, file=problem)
    try:
        require_winch(prob.robot)
    except InputError as err:
        raise (err if err.file else err.located(file=problem)) from None
    folder, made = output_folder(out_dir, problem)
    online = OnlinePlanner(prob, budget_ms=budget_ms)
    session = Session(online, folder, problem)
    run = Target(session.run_path, ("--out",))
    validate_outputs([run, run.sidecar()], inputs={"the problem file": problem})
    if prepare:
        out.say(f"solvers built in {online.prepare():.2f} s")
    source = sys.stdin.buffer
    sink = sys.stdout
    try:
        for line in request_lines(source):
            sink.write(json.dumps(session.answer(line), allow_nan=False) + "\n")
            sink.flush()
        try:
            written = session.finish()
        except (InfeasibleError, ValueError) as err:
            why = "; ".join(x.strip() for x in str(err).splitlines() if x.strip())
            out.fail(f"stream: the run of the accepted legs ({session.accepted}) was not "
                     f"written: {one_line(why)}", EXIT_INFEASIBLE, {})
    finally:                             # the folders stay: no interrupt removes them now
        for path in made:
            if path in GUARD.dirs:
                GUARD.dirs.remove(path)
    ran = f"; the run in {written}" if written else "; no leg accepted: no run written"
    out.say(f"planner: stream: {session.requests} requests, {session.accepted} legs "
            f"accepted, {session.requests - session.accepted} refused; CSVs in {folder}{ran}")


def request_lines(fh):
    """The lines of the binary stream ``fh``, each as read (its line feed
    included), or None for a line longer than
    :data:`planner.files.userfile.MAX_LINE_BYTES` (line feed included),
    whose rest is skipped in bounded reads: no line is held whole."""
    while True:
        data = fh.readline(MAX_LINE_BYTES + 1)
        if not data:
            return
        if len(data) <= MAX_LINE_BYTES:
            yield data
            continue
        while data and not data.endswith(b"\n"):
            data = fh.readline(MAX_LINE_BYTES)
        yield None


def output_folder(given, problem) -> tuple:
    """The folder of the legs' CSVs, checked and made before stdin is read:
    (its path, the folders made, outermost first).

    ``given`` (``--out``) may lack its last level, the default
    (``out/<problem name>-stream``) both; refused (:class:`PathError`, exit
    2): an empty name or a NUL byte, a symbolic link, something that is not
    a folder, a parent that is a file, and a folder that is not writable.
    Folders made are removed again by an interrupt while still empty.
    """
    folder = given if given is not None else \
        os.path.join("out", Path(problem).stem + "-stream")
    note = "" if given is not None else " (the default)"

    def bad(message):
        return PathError(("--out",), message + note, folder)

    if folder == "" or "\0" in folder:
        raise bad("is an empty folder name" if folder == "" else "contains a NUL byte")
    if os.path.islink(folder):
        raise bad(f"is a symbolic link (to {os.readlink(folder)!r}): give the folder it "
                  "points to")
    if os.path.lexists(folder) and not os.path.isdir(folder):
        raise bad("is not a folder")
    missing, top = [], os.path.abspath(folder)
    while not os.path.lexists(top) and top != os.path.dirname(top):
        missing.append(top)
        top = os.path.dirname(top)
    if not os.path.isdir(top):
        raise bad(f"{top!r} is not a folder")
    if len(missing) > (1 if given is not None else 2):
        raise bad(f"the folder {missing[-1]!r} does not exist (only a missing last folder "
                  "is made)")
    for path in reversed(missing):
        with GUARD:                      # made and registered as one step
            os.mkdir(path)
            GUARD.dirs.append(path)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise bad("is not writable")
    return folder, missing[::-1]


class Session:
    """One stream's answers: the planner, the folder, the ids used.

    Parameters
    ----------
    online : planner.online.OnlinePlanner
    folder : str
        Where the legs' CSVs go.
    problem : str
        The problem file (a leg's CSV may not overwrite it).

    Attributes
    ----------
    rows : dict of str -> ndarray, or None
        The run the drive plays so far: the accepted legs' rows joined
        (:func:`planner.online.run.joined_rows`); None before the first.
    run_path : str
        Where :meth:`finish` writes them, ``DIR/run.csv``.
    """

    def __init__(self, online, folder: str, problem: str):
        self.online, self.folder, self.problem = online, folder, problem
        self.used: set = set()            # ids of accepted legs, case-folded
        self.requests = self.accepted = 0
        self.rows: Optional[dict] = None
        self.run_path = os.path.join(folder, RUN + ".csv")

    def finish(self) -> Optional[str]:
        """At EOF: the run to :attr:`run_path` and its sidecar (written
        together, atomically, by :func:`planner.export.export.export_csv`:
        the smoothed run verified at 2 kHz, the joined rows played by the
        elastic gate); its path, or None when no leg was accepted.

        Raises
        ------
        planner.InfeasibleError
            The verifier or the gate refuses the run: nothing written.
        """
        if self.rows is None:
            return None
        from ..export.export import export_csv
        from ..online.run import smoothed_run
        online = self.online
        assert online.run is not None                  # a leg was accepted
        export_csv(online.robot, smoothed_run(online.run, online.width), self.run_path,
                   online.rate, source=self.problem, rows=self.rows)
        return self.run_path

    def answer(self, raw) -> dict:
        """The answer to one line (bytes, or None for one too long)."""
        t0 = time.perf_counter()
        self.requests += 1
        request: dict = {}
        try:
            request = parse_request(raw)
            return self._leg(request, t0)
        except Refused as why:
            rid = why.request.get("id") if isinstance(why, _Partial) else request.get("id")
            return {"id": rid if isinstance(rid, str) else None, "ok": False,
                    "error": shown(one_line(str(why)), MAX_ERROR)}

    def _leg(self, request: dict, t0: float) -> dict:
        """Plan, write and answer an accepted request (else :class:`Refused`)."""
        from ..export.export import write_columns
        from ..online.run import joined_rows
        rid, target, at = request["id"], request["target"], request.get("at")
        if rid.casefold() == RUN:
            raise Refused(f"id {rid!r} is reserved: {RUN}.csv is the run of the accepted legs, "
                          "written at EOF; give another id")
        if rid.casefold() in self.used:
            raise Refused(f"id {rid!r} is taken by an accepted leg of this stream (ids are "
                          "compared ignoring case): its CSV would be overwritten")
        path = os.path.join(self.folder, rid + ".csv")
        try:
            validate_outputs([Target(path, ("--out",))],
                             inputs={"the problem file": self.problem})
        except InputError as err:
            raise Refused(f"cannot write {path!r}: {err.message}") from None
        online = self.online
        if online.run is None and at not in (None, 0):
            raise Refused(f"at = {at!r}: the run has not started; the first accepted "
                          "request starts it from rest at t = 0: leave out at")
        point = online.checkpoint()
        leg = self._planned(target, at, point)
        try:
            write_columns(path, leg.rows)
        except (OSError, ValueError) as exc:
            online.rollback(point)
            text = os_error_text(exc) if isinstance(exc, OSError) else str(exc)
            raise Refused(f"the leg's CSV could not be written ({text}): the leg is "
                          "withdrawn, the running leg stands") from None
        self.used.add(rid.casefold())
        self.accepted += 1
        self.rows = joined_rows(self.rows, leg.rows, leg.at)
        return {"id": rid, "ok": True, "at": leg.at, "reach": leg.reach, "end": leg.end,
                "append_at": online.takeover, "miss_m": leg.miss_m,
                "kept_miss_m": leg.kept_miss_m, "csv": path,
                "solve_ms": leg.solve_ms, "total_ms": 1e3 * (time.perf_counter() - t0)}

    def _planned(self, target, at, point):
        """The accepted leg to ``target`` (start, append or retarget at
        ``at``), else :class:`Refused`: the planner's refusal, or its failure
        (an exception: the run is put back to ``point``, the stream goes on)."""
        online = self.online
        try:
            if online.run is None:
                leg = online.start(target)
            else:
                leg = online.append(target) if at is None else online.retarget(target, at)
        except Exception as exc:         # noqa: BLE001 -- one request fails, not the stream
            online.rollback(point)
            raise Refused(f"the planner failed on this request ({type(exc).__name__}: "
                          f"{str(exc).strip()[:300]}): the running leg stands") from None
        if not leg.ok:
            raise Refused(leg.error)
        return leg


def parse_request(raw) -> dict:
    """A request line (bytes; None: one too long) checked: ``{"id": str,
    "target": [3 floats], "at": float}`` (``at`` only when given), or
    :class:`Refused`.  A refused request's dict is filled as far as it
    was read, so that its answer can name a valid id."""
    if raw is None:
        raise Refused(f"a line longer than {MAX_LINE_BYTES:,} bytes: not a request")
    try:
        text = raw.decode("utf-8").removesuffix("\n").removesuffix("\r")
    except UnicodeDecodeError as exc:
        raise Refused(f"not UTF-8 text (byte {exc.start + 1} of the line)") from None
    if not text.strip():
        raise Refused("an empty line: not a request")
    try:
        data = json.loads(text, parse_constant=_no_constant, object_pairs_hook=_no_repeats)
    except json.JSONDecodeError as exc:
        raise Refused(f"not JSON: {exc.msg} at column {exc.colno}") from None
    except (ValueError, RecursionError) as exc:
        raise Refused(f"not JSON: {str(exc) or type(exc).__name__}") from None
    if not isinstance(data, dict):
        raise Refused(f"a request is a JSON object, not {_kind(data)}")
    request: dict = {}
    if "id" not in data:
        raise Refused("no id: a request is {\"id\": ..., \"target\": [x, y, z]}")
    request["id"] = check_id(data["id"])
    unknown = [k for k in data if k not in KEYS]
    if unknown:
        raise _Partial(request, f"unknown key {shown(unknown[0], 60)!r}: a request holds "
                       "id, target and, to retarget, at")
    if "target" not in data:
        raise _Partial(request, "no target: give \"target\": [x, y, z], m")
    try:
        request["target"] = _target(data["target"])
        if "at" in data:
            request["at"] = _number(data["at"], "at")
    except Refused as why:
        raise _Partial(request, str(why)) from None
    return request


class _Partial(Refused):
    """A refusal of a request whose id was valid: ``request`` holds it."""

    def __init__(self, request: dict, text: str):
        super().__init__(text)
        self.request = request


def check_id(rid) -> str:
    """``rid`` if it is a safe id (:data:`ID_PATTERN`, at most
    :data:`MAX_ID` characters, no ``..``), else :class:`Refused`."""
    if not isinstance(rid, str):
        raise Refused(f"id must be a string, not {_kind(rid)}")
    if not (0 < len(rid) <= MAX_ID and ID_PATTERN.fullmatch(rid) and ".." not in rid):
        raise Refused(f"id {shown(rid, 80)!r} cannot name a file: give 1 to {MAX_ID} "
                      "letters, digits, '_', '-' or '.', starting with a letter or digit, "
                      "no '..'")
    return rid


def _target(value) -> list:
    """Three finite numbers (m), else :class:`Refused`."""
    if not isinstance(value, list) or len(value) != 3:
        raise Refused(f"target must be [x, y, z], three numbers (m), not "
                      f"{_echo(value, 80)}")
    return [_number(x, "target") for x in value]


def _number(value, key: str) -> float:
    """A finite JSON number (not a boolean), else :class:`Refused`."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise Refused(f"{key} must hold numbers, not {_kind(value)}")
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        raise Refused(f"{key} must hold finite numbers, not {shown(str(value), 40)}")
    return number


def _kind(value) -> str:
    """What a JSON value is, in words, with a short echo."""
    names = {dict: "an object", list: "a list", str: "a string", bool: "a boolean",
             int: "a number", float: "a number", type(None): "null"}
    return f"{names.get(type(value), type(value).__name__)} ({_echo(value, 40)})"


def _echo(value, limit: int) -> str:
    """``value`` as JSON, cut to ``limit`` characters (its kind alone when
    it has no short text: nested too deep, an integer of thousands of digits)."""
    try:
        return shown(json.dumps(value), limit)
    except (ValueError, RecursionError):
        return type(value).__name__


def _no_constant(name: str):
    """JSON's parser meets NaN, Infinity or -Infinity: not strict JSON."""
    raise ValueError(f"{name} is not a JSON number")


def _no_repeats(pairs) -> dict:
    """A JSON object's pairs as a dict; ValueError for a repeated key."""
    data = dict(pairs)
    if len(data) < len(pairs):
        seen: set = set()
        for repeated, _ in pairs:
            if repeated in seen:
                break
            seen.add(repeated)
        raise ValueError(f"the key {shown(repeated, 60)!r} is repeated")
    return data

