"""A seeded campaign of hostile inputs against the ``planner`` command's contract.

Issue 13's contract: exit code 0, 1 or 2 (130 after SIGINT/SIGTERM); on
exit 2 exactly one line on stderr, naming the file (and the key where the
case has one), with no control character in it; no ``Traceback`` anywhere;
nothing new left in the working folder when the exit code is not 0, and
never a ``*.tmp`` file; the problem file unchanged; no numpy warning.

Each case runs ``python -m planner ...`` (or, for the library API, a
``python -c`` snippet) as a subprocess in a fresh temporary folder, with a
timeout and an address-space limit (``RLIMIT_AS``, :data:`MEMORY_LIMIT`)
set in ``preexec_fn``.  The seeds are the files of ``problems/`` and a CSV
planned once at the start (``p2p_single_sec7``).  The kinds are those the
issue lists (:data:`GENERATORS`): parser mutations, bounded work, output
paths, signals, concurrent writers, infeasible physics, tampered CSVs for
check/simulate/certify, API misuse.

Usage:  python benchmarks/hostile.py [--seed 13] [--kinds parser-tags,api-verify]
        [--limit N] [--jobs 2] [--keep] [--code FOLDER]

Prints a table (kind, cases, contract breaks) and every break (command,
stderr first line, what was broken).  Exit 0 when nothing broke, 1 else.

Measured: 1,683 cases (every round, issue 25's in benchmarks/hostile_round3.py)
took 895 s wall, 2 at a time, on the 2-core AMD EPYC workplace machine
(CPython 3.11.7, 2026-12-24), with one break (a MemoryError traceback, since
fixed: work-plan then 0 of 5); ``--limit 6`` over every kind after the move
into folders: 248 cases, 157 s, no break.  Issue 28's kinds (``r4-export-*``,
benchmarks/hostile_export.py): 251 cases, 162 s, no break (2026-12-24; the
first run found 3, a bag written over a file refused only after planning
and naming the library's ``path``, since fixed, and two cases expecting
the wrong code).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import hashlib
import json
import os
import random
import resource
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import hostile_cases
import hostile_export
import hostile_round3
from hostile_cases import CSV, PROBLEM, PROBLEMS, Case, seeds

#: Every kind: the earlier rounds', issue 25's (benchmarks/hostile_round3.py)
#: and issue 28's (``export``, ``plan --format``: benchmarks/hostile_export.py).
GENERATORS = {**hostile_cases.GENERATORS, **hostile_round3.GENERATORS,
              **hostile_export.GENERATORS}

#: Address-space limit of every case, bytes.
MEMORY_LIMIT = 1536 << 20
#: Most bytes a case may print on stderr, and of JSON on stdout (issue 25:
#: echoed input is cut, every list of --json holds at most 100 entries).
MAX_STDERR = 64 << 10
MAX_JSON = 4 << 20


# ---------------------------------------------------------------- running
def _limits():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
    os.setsid()


def _env(folder=None, extra=None):
    """The environment of a case: ``extra`` (name -> value, ``{folder}``
    replaced by the case's folder) over this one's."""
    env = dict(os.environ, PYTHONPATH=str(hostile_cases.CODE[0]), MPLBACKEND="Agg")
    env.pop("PYTHONSTARTUP", None)
    for name, value in (extra or {}).items():
        env[name] = value.replace("{folder}", str(folder))
    return env


def _spawn(argv, folder, api=False, env=None):
    cmd = [sys.executable, "-c", argv] if api else [sys.executable, "-m", "planner", *argv]
    return subprocess.Popen(cmd, cwd=folder, env=_env(folder, env), stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=_limits)


def _wait(proc, timeout):
    try:
        out, err = proc.communicate(timeout=timeout)
        return proc.returncode, out, err
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        return None, out, err


def _listing(folder) -> set:
    found = set()
    for top, dirs, files in os.walk(folder):
        for name in dirs + files:
            found.add(os.path.relpath(os.path.join(top, name), folder))
    return found


def _digest(path) -> str | None:
    try:
        with open(path, "rb") as fh:
            return hashlib.sha256(fh.read()).hexdigest()
    except OSError:
        return None


def _contract(case, code, out, err, folder, before, problem_hash) -> list:
    """What the run broke, as short phrases."""
    text_err = err.decode("utf-8", "replace")
    text_out = out.decode("utf-8", "replace")
    broken = []
    allowed = (*case.codes, 130) if case.runner == "signal" else case.codes
    if code is None:
        broken.append(f"timeout after {case.timeout:g} s")
    elif code not in allowed:
        broken.append(f"exit {code}")
    if "Traceback" in text_err or "Traceback" in text_out:
        broken.append("traceback")
    if "Warning" in text_err and "planner:" not in text_err.split("Warning")[0][-200:]:
        broken.append("a warning on stderr")
    if code == 2 and case.runner != "api":
        lines = text_err.strip("\n").split("\n")
        if len(lines) != 1:
            broken.append(f"{len(lines)} lines on stderr")
        elif not any(n in lines[0] for n in case.names):
            broken.append(f"the line names none of {list(case.names)}")
        elif case.key is not None and case.key not in lines[0]:
            broken.append(f"the line does not name the key {case.key!r}")
        if any(ord(c) < 0x20 and c != "\t" or 0x7f <= ord(c) <= 0x9f for c in lines[0]):
            broken.append("a control character on the line")
    after = _listing(folder)
    temps = sorted(p for p in after if p.endswith(".tmp"))
    if temps:
        broken.append(f"temporary files left: {temps[:3]}")
    done = code == 130 and "nothing written" not in text_err   # interrupted after its renames
    if code not in (0, None) and case.runner not in ("api", "race") and not done:
        new = sorted(n for n in after - before
                     if not n.startswith(tuple(case.extra.get("kept", ()))))
        if new:
            broken.append(f"new files after exit {code}: {new[:3]}")
    if problem_hash is not None and _digest(Path(folder) / PROBLEM) != problem_hash:
        broken.append("the problem file changed")
    if len(err) > MAX_STDERR:
        broken.append(f"{len(err):,} bytes on stderr")
    if isinstance(case.argv, list) and "--json" in case.argv and out.strip():
        if len(out) > MAX_JSON:
            broken.append(f"{len(out):,} bytes of JSON")
        try:
            json.loads(out, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))
        except ValueError as exc:
            broken.append(f"stdout is not strict JSON ({str(exc)[:60]})")
    if case.extra.get("after") is not None:
        broken += case.extra["after"](folder)
    return broken


def run_case(case: Case, keep=False) -> dict:
    folder = tempfile.mkdtemp(prefix="hostile-")
    try:
        for name, data in case.files.items():
            path = Path(folder) / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        if case.setup is not None:
            case.setup(folder)
        before = _listing(folder)
        problem_hash = _digest(Path(folder) / PROBLEM)
        start = time.monotonic()
        code, out, err, broken = RUNNERS[case.runner](case, folder)
        broken += _contract(case, code, out, err, folder, before, problem_hash)
        return {"kind": case.kind, "argv": case.argv, "code": code, "broken": broken,
                "stderr": err.decode("utf-8", "replace").strip().split("\n")[0][:300],
                "seconds": time.monotonic() - start, "folder": folder}
    finally:
        if not keep:
            for top, dirs, _ in os.walk(folder):
                for d in dirs:
                    try:
                        os.chmod(os.path.join(top, d), 0o755)
                    except OSError:
                        pass
            shutil.rmtree(folder, ignore_errors=True)


def _run_cli(case, folder):
    code, out, err = _wait(_spawn(case.argv, folder, env=case.env), case.timeout)
    return code, out, err, []


def _run_api(case, folder):
    code, out, err = _wait(_spawn(case.argv, folder, api=True, env=case.env), case.timeout)
    return code, out, err, []


def _run_signal(case, folder):
    proc = _spawn(case.argv, folder, env=case.env)
    time.sleep(case.extra["delay"])
    try:
        os.kill(proc.pid, case.extra["signal"])
    except ProcessLookupError:
        pass
    code, out, err = _wait(proc, case.timeout)
    broken = []
    if code == 130 and err.decode().strip().count("\n"):
        broken.append("more than one line on stderr after a signal")
    return code, out, err, broken


def _run_race(case, folder):
    """Two plans writing the same -o at once: a matching CSV + sidecar after."""
    first = _spawn(case.argv, folder)
    time.sleep(case.extra["delay"])
    second = _spawn(case.extra["other"], folder)
    a, b = _wait(first, case.timeout), _wait(second, case.timeout)
    broken = [f"run {i} exit {r[0]}" for i, r in enumerate((a, b)) if r[0] not in (0, 2)]
    csv, side = Path(folder) / "same.csv", Path(folder) / "same.csv.json"
    if 0 in (a[0], b[0]):
        try:
            rows = csv.read_text().count("\n") - 1
            meta = json.loads(side.read_text())
            if meta["samples"] != rows:
                broken.append(f"the sidecar says {meta['samples']} rows, the CSV has {rows}")
        except (OSError, ValueError, KeyError) as exc:
            broken.append(f"no matching pair: {exc}")
    code = max(a[0] or 0, b[0] or 0) if None not in (a[0], b[0]) else None
    return code, a[1] + b[1], a[2] + b[2], broken


def _run_pair(case, folder):
    """check and simulate on the same CSV: the same exit code."""
    a = _wait(_spawn(case.argv, folder), case.timeout)
    b = _wait(_spawn(case.extra["other"], folder), case.timeout)
    broken = []
    if a[0] != b[0]:
        broken.append(f"check exits {a[0]}, simulate {b[0]}")
    for r in (a, b):
        lines = r[2].decode("utf-8", "replace").strip("\n").split("\n")
        if r[0] == 2 and len(lines) != 1:
            broken.append(f"{len(lines)} lines on stderr")
    code = a[0] if a[0] == b[0] else max(a[0] or 0, b[0] or 0)
    return code, a[1] + b[1], a[2] + b[2][:0], broken


RUNNERS = {"cli": _run_cli, "api": _run_api, "signal": _run_signal, "race": _run_race,
           "pair": _run_pair}




def base_csv() -> bytes:
    """The CSV of p2p_single_sec7 (planned once, in a subprocess)."""
    folder = tempfile.mkdtemp(prefix="hostile-base-")
    try:
        shutil.copy(PROBLEMS / "p2p_single_sec7.yaml", Path(folder) / PROBLEM)
        code, _, err = _wait(_spawn(["plan", PROBLEM, "-o", CSV, "-q"], folder), 300)
        if code != 0:
            raise SystemExit(f"planning the base CSV failed: {err.decode()}")
        return (Path(folder) / CSV).read_bytes()
    finally:
        shutil.rmtree(folder, ignore_errors=True)


# ---------------------------------------------------------------- report
def table(results) -> str:
    kinds = {}
    for r in results:
        k = kinds.setdefault(r["kind"], [0, 0])
        k[0] += 1
        k[1] += bool(r["broken"])
    width = max(map(len, kinds), default=4)
    lines = [f"{'kind':<{width}}  cases  breaks", f"{'-' * width}  -----  ------"]
    lines += [f"{k:<{width}}  {n:5d}  {b:6d}" for k, (n, b) in kinds.items()]
    total = sum(n for n, _ in kinds.values()), sum(b for _, b in kinds.values())
    lines.append(f"{'total':<{width}}  {total[0]:5d}  {total[1]:6d}")
    return "\n".join(lines)


def describe(r) -> str:
    if isinstance(r["argv"], str):               # a snippet: its call
        argv = "python -c: " + " | ".join(line.strip() for line in r["argv"].splitlines()
                                          if line.startswith("    ") and "=" in line
                                          and "msg" not in line)
    else:
        argv = shlex.join(map(str, r["argv"]))
    argv = argv if len(argv) < 300 else argv[:300] + "..."
    return (f"[{r['kind']}] exit {r['code']}: {'; '.join(r['broken'])}\n    $ {argv}\n"
            f"    stderr: {r['stderr'][:200]!r}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=13)
    parser.add_argument("--kinds", default=None, help="comma-separated kinds (default: all)")
    parser.add_argument("--limit", type=int, default=None, help="at most N cases per kind")
    parser.add_argument("--jobs", type=int, default=2, choices=(1, 2))
    parser.add_argument("--keep", action="store_true", help="keep the case folders")
    parser.add_argument("--verbose", action="store_true", help="print each break at once "
                        "on stderr")
    parser.add_argument("--list", action="store_true", help="list the kinds and exit")
    parser.add_argument("--code", default=None, help="the planner to test: a folder that "
                        "holds its package (default: this repository)")
    args = parser.parse_args(argv)
    if args.code:
        hostile_cases.CODE[0] = Path(args.code).resolve()
    if args.list:
        print("\n".join(GENERATORS))
        return 0
    wanted = args.kinds.split(",") if args.kinds else list(GENERATORS)
    rng = random.Random(args.seed)
    context = {"seeds": seeds(), "csv": base_csv(), "rng": rng}
    cases = []
    for kind in wanted:
        made = list(GENERATORS[kind](context))
        if args.limit is not None:
            made = made[:args.limit]
        cases += made
    start = time.monotonic()
    print(f"{len(cases)} cases, {args.jobs} at a time, seed {args.seed}", flush=True)
    results = []
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        for r in pool.map(lambda c: run_case(c, args.keep), cases):
            results.append(r)
            if r["broken"] and args.verbose:
                print(describe(r), file=sys.stderr, flush=True)
            if len(results) % 100 == 0:
                print(f"  {len(results)} done, {sum(bool(x['broken']) for x in results)} "
                      f"broken, {time.monotonic() - start:.0f} s", file=sys.stderr, flush=True)
    print(table(results))
    broken = [r for r in results if r["broken"]]
    for r in broken:
        print(describe(r))
    slow = max(results, key=lambda r: r["seconds"], default=None)
    print(f"{time.monotonic() - start:.0f} s wall"
          + (f"; slowest case {slow['seconds']:.1f} s ({slow['kind']})" if slow else ""))
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
