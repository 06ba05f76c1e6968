"""Issue 25, hostile inputs round 3, at the command line: a CSV that is no
regular file, lines without end, options bounded like the file's keys.
(Caches: tests/test_sweep.py and tests/test_compiled.py; outputs onto
inputs: tests/test_output_paths.py; strict JSON: tests/test_json.py.)"""

import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from planner.export.export import ALL_COLUMNS
from planner.files.userfile import ECHO_CHARS, MAX_LINE_BYTES, shown

ROOT = Path(__file__).resolve().parent.parent
QUICK = ROOT / "problems" / "p2p_single_sec7.yaml"
HEADER = ",".join(ALL_COLUMNS).encode() + b"\n"
ZEROS = ",".join("0" for _ in ALL_COLUMNS).encode() + b"\n"
COMMANDS = [["check"], ["simulate"], ["certify", "--runs", "1"], ["animate", "-o", "a.gif"]]


def planner(*args, cwd, timeout=120):
    return subprocess.run([sys.executable, "-m", "planner", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"})


def one_line(res, *words):
    assert res.returncode == 2, (res.returncode, res.stderr[-2000:])
    lines = res.stderr.splitlines()
    assert len(lines) == 1, res.stderr[-2000:]
    assert len(lines[0]) < 600, len(lines[0])
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


@pytest.mark.parametrize("kind", ["fifo", "/dev/zero", "/dev/urandom", "folder"])
@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: c[0])
def test_a_csv_that_is_no_regular_file_is_one_line(tmp_path, command, kind):
    csv = tmp_path / "c.csv"
    if kind == "fifo":
        os.mkfifo(csv)
    elif kind == "folder":
        csv.mkdir()
    else:
        csv.symlink_to(kind)
    res = planner(command[0], QUICK, csv, *command[1:], cwd=tmp_path, timeout=60)
    one_line(res, "c.csv")
    assert "not a regular file" in res.stderr or "is a directory" in res.stderr
    assert sorted(os.listdir(tmp_path)) == ["c.csv"]


def test_a_fifo_being_written_is_refused_too(tmp_path):
    csv = tmp_path / "c.csv"
    os.mkfifo(csv)

    def endless():
        try:
            with open(csv, "wb") as fh:
                while True:
                    fh.write(b"t,x\n" * 4096)
        except OSError:
            pass
    threading.Thread(target=endless, daemon=True).start()
    res = planner("check", QUICK, csv, cwd=tmp_path, timeout=60)
    one_line(res, "c.csv", "a FIFO, not a regular file")


@pytest.mark.parametrize("where", ["header", "row"])
@pytest.mark.parametrize("command", [["check"], ["simulate"]], ids=lambda c: c[0])
def test_a_huge_line_is_refused_and_not_echoed(tmp_path, command, where):
    csv = tmp_path / "c.csv"
    if where == "header":
        csv.write_bytes(b"t," + b"x" * (3 * MAX_LINE_BYTES) + b"\n0,1\n")
    else:
        csv.write_bytes(HEADER + ZEROS + b"7" * (3 * MAX_LINE_BYTES) + b"\n")
    res = planner(command[0], QUICK, csv, "--json", cwd=tmp_path)
    line = one_line(res, "c.csv", "a line longer than")
    assert json.loads(res.stdout)["error"]["file"] == str(csv)
    assert len(res.stdout) < 4000 and line


def test_an_echoed_cell_is_cut(tmp_path):
    csv = tmp_path / "c.csv"
    csv.write_bytes(HEADER + b"0," + b"z" * 5000 + ZEROS[3:])
    res = planner("check", QUICK, csv, cwd=tmp_path)
    line = one_line(res, "c.csv", "column x: non-numeric value", "more characters")
    assert line.count("z") <= ECHO_CHARS


def test_shown_cuts_and_counts():
    assert shown("abc") == "abc"
    assert shown("a" * 250) == "a" * 200 + "... (50 more characters)"


@pytest.mark.parametrize("option, value", [
    ("--damping", "1000"), ("--damping", "1e300"), ("--damping", "-0.1"), ("--damping", "nan"),
    ("--mass", "0"), ("--mass", "1e300"), ("--lag", "-1"), ("--lag", "1e300"),
    ("--tolerance", "0"), ("--tolerance", "inf"), ("--stiffness", "1e300"),
    ("--stiffness", "0"), ("--com-offset", "1e300,0,0"), ("--length-error", "1e300,0,0,0,0,0"),
])
def test_simulate_options_are_bounded_like_the_files_keys(tmp_path, option, value):
    """simulate --damping 1000 gave a FloatingPointError traceback; the
    problem file caps the ratio at 100."""
    (tmp_path / "c.csv").write_text("t\n0\n")
    res = planner("simulate", QUICK, "c.csv", option, value, "--json", cwd=tmp_path)
    one_line(res, option)
    assert json.loads(res.stdout)["exit"] == 2


def test_running_out_of_memory_is_one_line_and_writes_nothing(tmp_path, monkeypatch):
    """A plan near the work limit under a 1.5 GB address-space limit ran out
    of memory in the verifier's threads: a traceback, before."""
    import importlib

    from click.testing import CliRunner

    from planner.cli import main
    solving = importlib.import_module("planner.solve")

    def hungry(*args, **kwargs):
        raise MemoryError("Unable to allocate 1.50 MiB for an array with shape (3, 4, 16392)")
    monkeypatch.setattr(solving, "solve", hungry)
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(main, ["plan", str(QUICK), "-o", "x.csv"])
    assert res.exit_code == 2, res.output
    (line,) = res.output.splitlines()
    assert line.startswith(f"planner: {QUICK}: out of memory (Unable to allocate 1.50 MiB") and \
        "nothing written" in line
    assert os.listdir(tmp_path) == []
