"""The cases of issue 25 (hostile inputs, round 3) for benchmarks/hostile.py.

One generator per kind the issue lists, each a reproducer of what it
measured: caches that removed a user's file or trusted a row, outputs onto
a CSV's sidecar or into a cache, sweeps that mislabel, special files and
endless lines as input, a silent scheduler, a broken Dask config, no
temporary folder, non-finite JSON, signals, unbounded options, complex
arrays.  ``extra["after"]`` checks what only the files can show.
"""

from __future__ import annotations

import os
import socket
import sys
import threading
from pathlib import Path

from hostile_cases import CODE, CSV, PROBLEM, Case, api_case

SWEEP = "s.yaml"
USER_FILE = b"\x7fELF a user's own library" * 4096


def _base(ctx) -> dict:
    return {PROBLEM: ctx["seeds"]["p2p_single_sec7"].encode(), CSV: ctx["csv"]}


def _unchanged(name, data):
    """An ``after`` check: the file ``name`` still holds ``data``."""
    def after(folder):
        path = Path(folder) / name
        try:
            same = path.read_bytes() == data
        except OSError as exc:
            return [f"{name} is gone ({exc.strerror})"]
        return [] if same else [f"{name} was overwritten"]
    return after


def _absent(name):
    def after(folder):
        return [f"{name} was made"] if os.path.lexists(Path(folder) / name) else []
    return after


def _empty(name):
    def after(folder):
        left = sorted(os.listdir(Path(folder) / name)) if (Path(folder) / name).is_dir() else []
        return [f"left in {name}: {left[:3]}"] if left else []
    return after


# ---------------------------------------------------------------- data lost or wrong
def compile_cache(ctx):
    """PLANNER_COMPILE_CACHE names a folder with a user's library; the cache,
    over its budget, prunes: only what it wrote may go."""
    code = f"""
import os, sys
sys.path.insert(0, {str(CODE[0])!r})
import casadi as ca
from planner.optimize import compiled
compiled.CACHE_BYTES = 1
x = ca.SX.sym('x', 2)
for k in range(3):
    compiled.compile_functions({{'f%d' % k: ca.Function('f%d' % k, [x], [x * (k + 1)])}})
print('compiled'); sys.exit(0)
"""
    files = {"cc/libimportant.so": USER_FILE, "cc/" + "0" * 64 + ".so": b"not the cache's"}
    yield Case("r3-compile-cache", code, files, runner="api", codes=(0,),
               env={"PLANNER_COMPILE_CACHE": "{folder}/cc"}, timeout=120,
               setup=lambda folder: os.chmod(Path(folder) / "cc", 0o700),
               extra={"after": lambda folder: _unchanged("cc/libimportant.so", USER_FILE)(folder)
                      + _unchanged("cc/" + "0" * 64 + ".so", b"not the cache's")(folder)})


def plot_onto_artifacts(ctx):
    """--plot onto the CSV's sidecar, the CSV, the problem, a study's cache."""
    side = b'{"certificate": "keep me"}\n'
    files = dict(_base(ctx), **{CSV + ".json": side})
    for command in (["certify", PROBLEM, CSV, "--runs", "1", "--workers", "1"],
                    ["simulate", PROBLEM, CSV]):
        for target in (CSV + ".json", "./" + CSV + ".json", CSV, PROBLEM):
            yield Case("r3-plot-artifacts", command + ["--plot", target], files,
                       names=("--plot",), codes=(2,), timeout=120,
                       extra={"after": _unchanged(CSV + ".json", side)})
    row = b'{"keep": "me"}\n'
    files = dict(_base(ctx), **{"r.csv.cache/row.json": row})
    yield Case("r3-plot-artifacts", ["reach", PROBLEM, "--step", "1", "--extent", "0.1", "-o",
                                     "r.csv", "--plot", "r.csv.cache/row.json", "--workers",
                                     "1"], files, names=("--plot",), codes=(2,),
               extra={"after": _unchanged("r.csv.cache/row.json", row)})


def sweep_labels(ctx):
    """Two spellings of one key, a path and its prefix, a value twice."""
    varies = ["{motion.targets.0: [[0.7, 0, -1.2]], motion.targets.00: [[0.9, 0, -1.2]]}",
              "{motion.targets: [[[0.7, 0, -1.2]]], motion.targets.0: [[0.9, 0, -1.2]]}",
              "{motion.targets.0: [[0.7, 0, -1.2]], motion.targets: [[[0.9, 0, -1.2]]]}",
              "{robot.mass: [2.0, 2]}", "{robot.mass: {from: 2, to: 2, num: 3}}",
              "{robot.mass: [2.0], robot.mass.x: [1]}"]
    for vary in varies:
        files = dict(_base(ctx), **{SWEEP: f"base: {PROBLEM}\nvary: {vary}\n".encode()})
        yield Case("r3-sweep-labels", ["sweep", SWEEP, "-o", "s.csv", "--workers", "1"], files,
                   names=(SWEEP,), key="vary", codes=(2,), timeout=120)


def _case_key(folder) -> str:
    sys.path.insert(0, str(CODE[0]))
    from planner.studies.sweep import load_sweep
    return load_sweep(Path(folder) / SWEEP).cases[0].key


def _tamper(how):
    def setup(folder):
        cache = Path(folder) / "s.csv.cache"
        cache.mkdir(exist_ok=True)
        row = cache / f"{_case_key(folder)}.json"
        if how == "fifo row":
            os.mkfifo(row)
        elif how == "zero row":
            row.symlink_to("/dev/zero")
        elif how == "fifo lock":
            os.mkfifo(cache / ".lock")
        elif how == "dangling lock":
            (cache / ".lock").symlink_to(Path(folder) / "made-by-the-lock")
        else:
            row.write_text(how.replace("KEY", row.stem))
    return setup


def cache_rows(ctx):
    """Rows of a sweep's cache that lie: wrong types, incomplete, deep,
    special files; a lock that is a FIFO or a dangling link."""
    files = dict(_base(ctx), **{SWEEP: f"base: {PROBLEM}\nvary: {{robot.mass: [2.0]}}\n".encode()})
    rows = ['{"case": "KEY", "status": ["feasible"], "duration": "fast"}', '{"case": "KEY"}',
            "[" * 100_000 + "]" * 100_000, '{"case": "KEY", "status": "feasible", '
            '"duration": 1e999, "reason": "", "binding": "", "blocking": "", "margins": {}, '
            '"solve_time": 1}', "fifo row", "zero row"]
    for how in rows:
        yield Case("r3-cache-rows", ["sweep", SWEEP, "-o", "s.csv", "--workers", "1"], files,
                   setup=_tamper(how), names=(SWEEP,), codes=(0,), timeout=240)
    for how in ("fifo lock", "dangling lock"):
        yield Case("r3-cache-rows", ["sweep", SWEEP, "-o", "s.csv", "--workers", "1"], files,
                   setup=_tamper(how), names=("--output",), codes=(2,), timeout=120,
                   extra={"after": _absent("made-by-the-lock")})


def lock_link(ctx):
    """The atomic writer's lock name is a dangling link: nothing is made
    outside the output's folder."""
    def setup(folder):
        os.symlink(Path(folder) / "outside", Path(folder) / ".x.csv.lock")
    yield Case("r3-lock-link", ["plan", PROBLEM, "-o", "x.csv", "-q"], _base(ctx),
               setup=setup, codes=(2,), names=("x.csv",), timeout=120,
               extra={"after": _absent("outside")})


# ---------------------------------------------------------------- unbounded
def special_csv(ctx):
    """/dev/zero, /dev/urandom, a FIFO, a folder as the CSV of every reader."""
    commands = [["check"], ["simulate"], ["certify", "--runs", "1", "--workers", "1"],
                ["animate", "-o", "a.gif"]]

    def make(kind):
        def setup(folder):
            path = Path(folder) / "in.csv"
            if kind == "fifo":
                os.mkfifo(path)
            elif kind == "folder":
                path.mkdir()
            else:
                path.symlink_to(kind)
        return setup
    for command in commands:
        for kind in ("/dev/zero", "/dev/urandom", "fifo", "folder"):
            yield Case("r3-special-csv", [command[0], PROBLEM, "in.csv", *command[1:]],
                       _base(ctx), setup=make(kind), names=("in.csv",), codes=(2,),
                       timeout=60)


def huge_lines(ctx):
    """An 8.9 MB line, a 30 MB header: refused, not echoed."""
    head, _, body = ctx["csv"].partition(b"\n")
    cases = {"long-row.csv": head + b"\n" + body[:200] + b"7" * 8_900_000 + b"\n",
             "long-header.csv": head + b"," + b"h" * 30_000_000 + b"\n" + body,
             "long-cell.csv": head + b"\n0," + b"z" * 50_000 + b"\n"}
    for name, data in cases.items():
        for command in (["check"], ["simulate"], ["check", "--json"], ["simulate", "--json"]):
            yield Case("r3-huge-lines", [command[0], PROBLEM, name, *command[1:]],
                       dict(_base(ctx), **{name: data}), names=(name,), codes=(2,),
                       timeout=120)


def _silent_server():
    """A TCP port that accepts and never answers (held for the campaign)."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(16)
    held = []

    def serve():
        while True:
            held.append(server.accept()[0])
    threading.Thread(target=serve, daemon=True).start()
    return server.getsockname()[1]


def silent_scheduler(ctx):
    port = _silent_server()
    address = f"tcp://127.0.0.1:{port}"
    files = dict(_base(ctx), **{SWEEP: f"base: {PROBLEM}\nvary: {{robot.mass: [2.0]}}\n".encode()})
    for command in (["certify", PROBLEM, CSV, "--runs", "2"], ["sweep", SWEEP, "-o", "s.csv"],
                    ["reach", PROBLEM, "--step", "1", "--extent", "0.1"]):
        yield Case("r3-silent-scheduler", command + ["--scheduler", address, "--connect-timeout",
                                                     "2"], files, names=("--scheduler",),
                   codes=(2,), timeout=30)


def dask_environment(ctx):
    """A malformed Dask config file; no usable temporary folder."""
    files = dict(_base(ctx), **{SWEEP: f"base: {PROBLEM}\nvary: {{robot.mass: [2.0]}}\n".encode(),
                                "dc/bad.yaml": b"distributed: [\n"})
    commands = [["certify", PROBLEM, CSV, "--runs", "2", "--workers", "1"],
                ["sweep", SWEEP, "-o", "s.csv", "--workers", "1"],
                ["reach", PROBLEM, "--step", "1", "--extent", "0.1", "--workers", "1"]]
    for command in commands:
        yield Case("r3-dask-environment", command, files, env={"DASK_CONFIG": "{folder}/dc"},
                   names=("bad.yaml", "Dask", "dask"), codes=(2,), timeout=120)
        yield Case("r3-dask-environment", command, files,
                   env={"TMPDIR": "{folder}/no-such-folder"},
                   names=("temporary", "TMPDIR", "cluster"), timeout=180)


# ---------------------------------------------------------------- JSON, signals, options
def strict_json(ctx):
    """certify with length_error 1.0 gave NaN; check with a 1e308 cell -Infinity."""
    text = ctx["seeds"]["p2p_single_sec7"] + "\nuncertainty: {length_error: 1.0}\n"
    files = dict(_base(ctx), **{PROBLEM: text.encode()})
    yield Case("r3-strict-json", ["certify", PROBLEM, CSV, "--runs", "2", "--workers", "1",
                                  "--json"], files, timeout=240)
    head, _, body = ctx["csv"].partition(b"\n")
    lines = body.split(b"\n")
    for value in (b"1e308", b"-1e308"):
        for column in (1, 3, 7):
            cells = lines[5].split(b",")
            cells[column] = value
            tampered = head + b"\n" + b"\n".join(lines[:5] + [b",".join(cells)] + lines[6:])
            yield Case("r3-strict-json", ["check", PROBLEM, "t.csv", "--no-simulate", "--json"],
                       dict(_base(ctx), **{"t.csv": tampered}), names=("t.csv",), timeout=120)


def signals(ctx):
    """SIGTERM during animate (its temporary GIF) and the Dask commands (the
    semaphore warning 12 s later)."""
    import signal
    files = dict(_base(ctx), **{SWEEP: f"base: {PROBLEM}\nvary: {{robot.mass: [2.0, 3.0]}}\n"
                                .encode(), "tmp/.keep": b""})
    commands = [(["animate", PROBLEM, CSV, "-o", "a.gif", "--fps", "50"], 3.0),
                (["certify", PROBLEM, CSV, "--runs", "50", "--workers", "1"], 6.0),
                (["sweep", SWEEP, "-o", "s.csv", "--workers", "1"], 6.0),
                (["reach", PROBLEM, "--step", "0.5", "--extent", "0.5", "--workers", "1"], 6.0)]
    for argv, delay in commands:
        # a study's finished rows stay in its cache, so that a rerun resumes
        yield Case("r3-signals", argv, files, runner="signal", env={"TMPDIR": "{folder}/tmp"},
                   extra={"signal": signal.SIGTERM, "delay": delay,
                          "kept": ("s.csv.cache", "reach.csv.cache"),
                          "after": lambda folder: [
                              f"left in tmp: {sorted(os.listdir(Path(folder) / 'tmp'))[:3]}"]
                          if set(os.listdir(Path(folder) / "tmp")) - {".keep"} else []},
                   timeout=120)


def options(ctx):
    """simulate's numeric options bounded like the file's keys."""
    for option, value in (("--damping", "1000"), ("--damping", "1e300"), ("--damping", "nan"),
                          ("--damping", "-1"), ("--mass", "0"), ("--mass", "1e300"),
                          ("--lag", "1e300"), ("--lag", "-1"), ("--tolerance", "0"),
                          ("--tolerance", "inf"), ("--stiffness", "1e300"),
                          ("--com-offset", "1e300,0,0")):
        yield Case("r3-options", ["simulate", PROBLEM, CSV, option, value, "--json"], _base(ctx),
                   names=(option,), codes=(2,), timeout=120)


def api_complex(ctx):
    """Complex and object arrays: a TypeError naming the argument."""
    calls = [("robot.cable_tensions(p + 1j, pdd)", "p"), ("robot.cable_lengths(p + 1j)", "p"),
             ("robot.mu(p + 1j, pdd)", "p"),
             ("planner.export.export.forward_kinematics(robot,"
              " robot.cable_lengths(p)[:, ::2] + 1j)", "rho"),
             ("planner.robot.workspace.in_static_workspace(robot, p + 1j)", "p"),
             ("planner.Sampled(t, p + 1j, pdd, pdd)", "p"),
             ("planner.Robot(robot.frame + 1j, robot.platform, robot.mass)", "frame"),
             ("robot.cable_tensions(p.astype(object), pdd)", "p"),
             ("planner.Sampled(t.astype(complex), p, pdd, pdd)", "t")]
    for call, name in calls:
        yield api_case("r3-api-complex", ctx, call, name=name)


GENERATORS = {
    "r3-compile-cache": compile_cache, "r3-plot-artifacts": plot_onto_artifacts,
    "r3-sweep-labels": sweep_labels, "r3-cache-rows": cache_rows, "r3-lock-link": lock_link,
    "r3-special-csv": special_csv, "r3-huge-lines": huge_lines,
    "r3-silent-scheduler": silent_scheduler, "r3-dask-environment": dask_environment,
    "r3-strict-json": strict_json, "r3-signals": signals, "r3-options": options,
    "r3-api-complex": api_complex,
}
