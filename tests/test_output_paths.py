"""Safe output paths (issue 13, "Output paths"): refused before planning,
``-o -``, a run's files put in place together or not at all, SIGINT and
SIGTERM, two runs writing the same pair, a full disk."""

import importlib
import errno
import hashlib
import json
import os
import shutil
import signal
import socket
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from planner import load_problem

from planner.files import atomic

from planner.export import export
from planner.cli import main
from planner.files.atomic import atomic_write
from planner.export.export import ALL_COLUMNS, read_csv

solving = importlib.import_module("planner.solve")      # planner.solve is also the function

ROOT = Path(__file__).resolve().parent.parent
QUICK = ROOT / "problems" / "p2p_single_sec7.yaml"       # ~5 s to plan
SLOW = ROOT / "problems" / "figure_eight_sec7.yaml"      # ~10 s or more
PLANNER = [sys.executable, "-c", "import sys; from planner.cli import main; "
                                 "sys.argv[0] = 'planner'; main()"]


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def lines(text):
    return [line for line in text.splitlines() if line.strip()]


def listing(folder):
    """Every name below ``folder`` (hidden ones too), relative."""
    return sorted(str(p.relative_to(folder)) for p in Path(folder).rglob("*"))


def temps(folder):
    return [n for n in listing(folder) if n.endswith(".tmp") or n.endswith(".lock")]


@pytest.fixture
def no_planning(monkeypatch):
    """Planning is a failure: the path must be refused before it."""
    def solve(*args, **kwargs):
        raise AssertionError("planned although an output path is bad")
    monkeypatch.setattr(solving, "solve", solve)


@pytest.fixture(scope="module")
def quick_result(quick_rigid):
    return quick_rigid


@pytest.fixture
def planned(monkeypatch, quick_result, tmp_path):
    """``plan`` answers at once with the quick problem's plan; in tmp_path,
    with a copy of the quick problem, ``p.yaml``."""
    monkeypatch.setattr(solving, "solve", lambda *a, **k: quick_result)
    monkeypatch.chdir(tmp_path)
    shutil.copy(QUICK, tmp_path / "p.yaml")
    return tmp_path / "p.yaml"


@pytest.fixture
def quick_plot(monkeypatch):
    """plot_plan writes a few bytes (matplotlib takes seconds)."""
    import planner.plots
    monkeypatch.setattr(planner.plots, "plot_plan",
                        lambda robot, samples, fh, **kw: fh.write(b"\x89PNG stand-in"))


# --------------------------------------------------------- refused before planning
def _bad_output(tmp, case):
    """(arguments after the problem, the option and the path the one line must name)."""
    (tmp / "afile").write_text("x")
    (tmp / "folder").mkdir()
    (tmp / "old.csv").write_text("old")
    if case == "problem":
        return ["-o", tmp / "p.yaml"], "--output", tmp / "p.yaml"
    if case == "problem_relative":
        return ["-o", "./sub/../p.yaml"], "--output", "./sub/../p.yaml"
    if case == "problem_symlink":            # planned through a link, -o the file itself
        return ["-o", tmp / "p.yaml"], "--output", tmp / "p.yaml"
    if case == "problem_hardlink":
        os.link(tmp / "p.yaml", tmp / "hard.csv")
        return ["-o", tmp / "hard.csv"], "--output", tmp / "hard.csv"
    if case == "plot":
        return ["-o", tmp / "x.png", "--plot", tmp / "x.png"], "--plot", tmp / "x.png"
    if case == "plot_is_sidecar":
        return ["-o", tmp / "x.csv", "--plot", tmp / "x.csv.json"], "--plot", tmp / "x.csv.json"
    if case == "plot_is_problem":
        return ["--plot", tmp / "p.yaml"], "--plot", tmp / "p.yaml"
    if case == "trailing_slash":
        return ["-o", str(tmp / "new") + "/"], "--output", str(tmp / "new") + "/"
    if case == "dot":
        return ["-o", str(tmp / "folder" / ".")], "--output", str(tmp / "folder" / ".")
    if case == "empty":
        return ["-o", ""], "--output", ""
    if case == "nul":
        return ["-o", str(tmp / "a\0b.csv")], "--output", str(tmp / "a\0b.csv")
    if case == "dev_null":
        return ["-o", "/dev/null"], "--output", "/dev/null"
    if case == "fifo":
        os.mkfifo(tmp / "fifo")
        return ["-o", tmp / "fifo"], "--output", tmp / "fifo"
    if case == "socket":
        sock = socket.socket(socket.AF_UNIX)
        sock.bind(str(tmp / "sock"))
        sock.close()
        return ["-o", tmp / "sock"], "--output", tmp / "sock"
    if case == "folder":
        return ["-o", tmp / "folder"], "--output", tmp / "folder"
    if case == "symlink":
        os.symlink(tmp / "old.csv", tmp / "link.csv")
        return ["-o", tmp / "link.csv"], "--output", tmp / "link.csv"
    if case == "dangling_symlink":
        os.symlink(tmp / "nowhere.csv", tmp / "link.csv")
        return ["-o", tmp / "link.csv"], "--output", tmp / "link.csv"
    if case == "sidecar_folder":
        (tmp / "x.csv.json").mkdir()
        return ["-o", tmp / "x.csv"], "--output", tmp / "x.csv"
    if case == "sidecar_symlink":
        os.symlink(tmp / "old.csv", tmp / "x.csv.json")
        return ["-o", tmp / "x.csv"], "--output", tmp / "x.csv"
    if case == "missing_folders":
        return ["-o", tmp / "no" / "such" / "x.csv"], "--output", tmp / "no" / "such" / "x.csv"
    if case == "parent_is_file":
        return ["-o", tmp / "afile" / "x.csv"], "--output", tmp / "afile" / "x.csv"
    if case == "plot_fifo":
        os.mkfifo(tmp / "fifo")
        return ["-o", tmp / "x.csv", "--plot", tmp / "fifo"], "--plot", tmp / "fifo"
    if case == "plot_symlink":
        os.symlink(tmp / "old.csv", tmp / "l.png")
        return ["-o", tmp / "x.csv", "--plot", tmp / "l.png"], "--plot", tmp / "l.png"
    if case == "plot_dash":
        return ["-o", tmp / "x.csv", "--plot", "-"], "--plot", "-"
    if case == "plot_folder":
        return ["-o", tmp / "x.csv", "--plot", tmp / "folder"], "--plot", tmp / "folder"
    if case == "plot_under_file":
        return ["-o", tmp / "x.csv", "--plot", tmp / "afile" / "x.png"], "--plot", \
            tmp / "afile" / "x.png"
    raise KeyError(case)


BAD_OUTPUTS = ["problem", "problem_relative", "problem_symlink", "problem_hardlink", "plot",
               "plot_is_sidecar", "plot_is_problem", "trailing_slash", "dot", "empty", "nul",
               "dev_null", "fifo", "socket", "folder", "symlink", "dangling_symlink",
               "sidecar_folder", "sidecar_symlink", "missing_folders", "parent_is_file",
               "plot_fifo", "plot_symlink", "plot_dash", "plot_folder", "plot_under_file"]


@pytest.mark.parametrize("case", BAD_OUTPUTS)
def test_plan_refuses_a_bad_output_before_planning(tmp_path, monkeypatch, no_planning, case):
    monkeypatch.chdir(tmp_path)
    shutil.copy(QUICK, tmp_path / "p.yaml")
    problem = tmp_path / "p.yaml"
    if case == "problem_symlink":
        os.symlink(tmp_path / "p.yaml", tmp_path / "via.yaml")
        problem = tmp_path / "via.yaml"
    args, option, path = _bad_output(tmp_path, case)
    (tmp_path / "sub").mkdir(exist_ok=True)
    before = listing(tmp_path)
    problem_bytes = (tmp_path / "p.yaml").read_bytes()
    res = run("plan", problem, *args)
    assert res.exit_code == 2, (case, res.output)
    out = lines(res.output)
    assert len(out) == 1 and out[0].startswith("planner: "), out
    assert f"{option} = {str(path)!r}" in out[0], out[0]
    assert "Traceback" not in res.output
    assert listing(tmp_path) == before
    assert (tmp_path / "p.yaml").read_bytes() == problem_bytes
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_the_messages_say_what_is_wrong(tmp_path, monkeypatch, no_planning):
    monkeypatch.chdir(tmp_path)
    shutil.copy(QUICK, "p.yaml")
    os.mkfifo("fifo")
    os.symlink("p.yaml", "link.csv")
    Path("afile").write_text("x")
    for args, words in ((["-o", "p.yaml"], "is the problem file"),
                        (["-o", "x.png", "--plot", "x.png"], "is the same file as --output"),
                        (["-o", "x.csv", "--plot", "x.csv.json"], "is the sidecar of --output"),
                        (["-o", "fifo"], "is a FIFO, not a regular file"),
                        (["-o", "/dev/null"], "is a character device"),
                        (["-o", "link.csv"], "is a symbolic link"),
                        (["-o", "new/"], "names a folder"),
                        (["-o", ""], "empty file name"),
                        (["-o", "a\0b"], "NUL byte"),
                        (["-o", "afile/x.csv"], "'afile' is a file, not a folder"),
                        (["-o", "a/b/x.csv"], "the folder 'a' does not exist")):
        res = run("plan", "p.yaml", *args)
        assert res.exit_code == 2 and words in res.output, (args, res.output)


def test_the_sidecar_may_not_be_the_problem_file(tmp_path, monkeypatch, no_planning):
    monkeypatch.chdir(tmp_path)
    shutil.copy(QUICK, "q.json")
    res = run("plan", "q.json", "-o", "q")
    assert res.exit_code == 2
    assert lines(res.output) == ["planner: --output = 'q': its sidecar 'q.json' is the "
                                 "problem file: it would be overwritten"]
    assert sorted(os.listdir()) == ["q.json"]


def test_a_default_from_the_problem_file_is_checked_and_named(tmp_path, monkeypatch,
                                                              no_planning):
    monkeypatch.chdir(tmp_path)
    text = QUICK.read_text().replace("csv: out/p2p_single_sec7.csv", "csv: self.yaml")
    Path("self.yaml").write_text(text)
    res = run("plan", "self.yaml")
    assert res.exit_code == 2
    assert lines(res.output) == ["planner: self.yaml: output.csv = 'self.yaml': is the problem "
                                 "file: it would be overwritten"]
    assert Path("self.yaml").read_text() == text


def test_a_name_the_file_system_cannot_store_is_bad_input(tmp_path, monkeypatch, no_planning):
    """``csv: "\\ud800.csv"`` (a YAML escape) is a str with an unpaired
    surrogate: no file can have that name."""
    monkeypatch.chdir(tmp_path)
    text = QUICK.read_text().replace("csv: out/p2p_single_sec7.csv", 'csv: "\\ud800.csv"')
    Path("s.yaml").write_text(text)
    res = run("plan", "s.yaml")
    assert res.exit_code == 2
    assert lines(res.output) == ["planner: s.yaml: output.csv = '\\ud800.csv': cannot be a file "
                                 "name here: it holds a character the file system cannot store "
                                 "(an unpaired surrogate)"]
    assert sorted(os.listdir()) == ["s.yaml"]


PLOT_CASES = ["problem", "fifo", "symlink", "trailing_slash", "nul", "dash", "missing_folders"]


@pytest.mark.parametrize("command, case", [("simulate", c) for c in PLOT_CASES + ["csv"]]
                         + [("workspace", c) for c in PLOT_CASES])
def test_simulate_and_workspace_check_their_plot(tmp_path, monkeypatch, command, case):
    import planner.simulate
    import planner.robot.workspace

    def fail(*args, **kwargs):
        raise AssertionError("ran although --plot is bad")
    monkeypatch.setattr(planner.simulate, "simulate_csv", fail)
    monkeypatch.setattr(planner.robot.workspace, "describe", fail)
    monkeypatch.chdir(tmp_path)
    shutil.copy(QUICK, "p.yaml")
    Path("c.csv").write_text("t\n0\n")
    plot = {"problem": "p.yaml", "csv": "c.csv", "fifo": "fifo", "symlink": "link.png",
            "trailing_slash": "pics/", "nul": "a\0.png", "dash": "-",
            "missing_folders": "a/b/x.png"}[case]
    if case == "fifo":
        os.mkfifo("fifo")
    if case == "symlink":
        os.symlink("c.csv", "link.png")
    before = listing(tmp_path)
    args = ["simulate", "p.yaml", "c.csv"] if command == "simulate" else ["workspace", "p.yaml"]
    res = run(*args, "--plot", plot)
    assert res.exit_code == 2, res.output
    out = lines(res.output)
    assert len(out) == 1 and out[0].startswith(f"planner: --plot = {plot!r}: "), out
    assert listing(tmp_path) == before
    assert Path("c.csv").read_text() == "t\n0\n"


def test_missing_folders_are_made_for_a_default_and_one_level_for_an_option(planned):
    res = run("plan", planned, "-o", "out/x.csv", "--no-simulate", "-q")
    assert res.exit_code == 0, res.output
    assert Path("out/x.csv").is_file() and Path("out/x.csv.json").is_file()
    Path("p2.yaml").write_text(planned.read_text().replace(
        "csv: out/p2p_single_sec7.csv", "csv: results/run1/p.csv"))
    res = run("plan", "p2.yaml", "--no-simulate", "-q")
    assert res.exit_code == 0, res.output
    assert Path("results/run1/p.csv").is_file()
    res = run("plan", planned, "-o", "a/b/x.csv", "--no-simulate", "-q")
    assert res.exit_code == 2 and not Path("a").exists()


# ------------------------------------------------------------------ -o -
def test_dash_writes_the_csv_to_stdout_and_nothing_else(planned):
    res = run("plan", planned, "-o", "x.csv", "--no-simulate", "-q")
    assert res.exit_code == 0, res.output
    expected = Path("x.csv").read_text()
    os.remove("x.csv")
    os.remove("x.csv.json")
    res = run("plan", planned, "-o", "-", "--no-simulate")
    assert res.exit_code == 0, res.output
    assert res.stdout == expected                   # the CSV alone, byte for byte
    assert res.stdout.splitlines()[0] == ",".join(ALL_COLUMNS)
    err = lines(res.stderr)
    assert len([ln for ln in err if "sidecar" in ln]) == 1, err
    assert any("feasible" in ln for ln in err)        # the report went to stderr
    assert sorted(os.listdir()) == ["p.yaml"]       # no file named -, no sidecar, no out/
    res = run("plan", planned, "-o", "-", "--no-simulate", "-q")
    assert res.exit_code == 0 and res.stdout == expected and res.stderr == ""


def test_dash_with_json_is_refused_and_plot_still_works(planned, quick_plot):
    res = run("plan", planned, "-o", "-", "--json")
    assert res.exit_code == 2 and "--json" in res.stderr
    assert "t,x,y" not in res.stdout
    res = run("plan", planned, "-o", "-", "--plot", "x.png", "--no-simulate", "-q")
    assert res.exit_code == 0, res.output
    assert res.stdout.startswith("t,x,y,z,") and Path("x.png").read_bytes().startswith(b"\x89PNG")
    assert sorted(os.listdir()) == ["p.yaml", "x.png"]


def test_export_csv_writes_only_the_csv_to_a_file_object(tmp_path, quick_result):
    import io
    prob = load_problem(QUICK)
    buf = io.StringIO()
    export.export_csv(prob.robot, quick_result.trajectory, buf, rate=500.0, simulate=False)
    rows = buf.getvalue().splitlines()
    assert rows[0] == ",".join(ALL_COLUMNS)
    assert len(rows) == len(quick_result.trajectory.sample(500.0).t) + 1
    assert listing(tmp_path) == []


# ------------------------------------------------ every output of a run, or none
def _old_files(folder):
    for name, content in (("x.csv", "old csv\n"), ("x.csv.json", "{}\n"), ("x.png", "old png")):
        (folder / name).write_text(content)
    return {n: (folder / n).read_text() for n in ("x.csv", "x.csv.json", "x.png")}


@pytest.mark.parametrize("failure", ["matplotlib", "disk_full", "late_folder", "interrupt"])
def test_a_failing_plot_leaves_nothing_new(planned, monkeypatch, failure):
    import planner.plots
    real_open = atomic._open_temp

    def broken_plot(*args, **kwargs):
        if failure == "interrupt":
            raise KeyboardInterrupt
        if failure == "disk_full":
            raise OSError(errno.ENOSPC, "No space left on device")
        raise RuntimeError("Agg cannot draw this\nsecond line")

    def no_folder(path, *args):           # the folder turned unwritable meanwhile
        if str(path).endswith(".png"):
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real_open(path, *args)

    if failure == "late_folder":
        monkeypatch.setattr(atomic, "_open_temp", no_folder)
    else:
        monkeypatch.setattr(planner.plots, "plot_plan", broken_plot)
    for old in (False, True):
        before = _old_files(planned.parent) if old else {}
        res = run("plan", planned, "-o", "x.csv", "--plot", "x.png", "--no-simulate")
        assert res.exit_code == (130 if failure == "interrupt" else 2), res.output
        assert "Traceback" not in res.output
        err = lines(res.stderr)
        assert len(err) == 1, err
        if failure == "interrupt":
            assert err == ["planner: interrupted (SIGINT): nothing written"]
        else:
            assert "x.png" in err[0], err
        assert {n: Path(n).read_text() for n in before} == before
        assert sorted(os.listdir()) == sorted(["p.yaml", *before])


def test_a_failing_csv_leaves_the_plot_out_too(planned, monkeypatch, quick_plot):
    def disk_full(fh, names, table):
        fh.write("t,x\n")
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(export, "_write_table", disk_full)
    before = _old_files(planned.parent)
    res = run("plan", planned, "-o", "x.csv", "--plot", "x.png", "--no-simulate")
    assert res.exit_code == 2
    assert lines(res.stderr) == ["planner: x.csv: No space left on device"]
    assert {n: Path(n).read_text() for n in before} == before
    assert sorted(os.listdir()) == sorted(["p.yaml", *before])


def test_a_folder_made_for_a_failed_run_goes_again(planned, monkeypatch):
    import planner.plots

    def broken_plot(*args, **kwargs):
        raise ValueError("no figure")
    monkeypatch.setattr(planner.plots, "plot_plan", broken_plot)
    res = run("plan", planned, "-o", "new/x.csv", "--plot", "pics/x.png", "--no-simulate")
    assert res.exit_code == 2 and "could not be drawn: ValueError: no figure" in res.output
    assert sorted(os.listdir()) == ["p.yaml"]


def test_the_three_files_are_renamed_together(planned, monkeypatch, quick_plot):
    """Nothing is renamed before the last file is complete."""
    renamed = []
    real = os.replace

    def replace(src, dst):
        renamed.append((time.monotonic(), Path(dst).name))
        real(src, dst)

    made = []
    real_open = atomic._open_temp

    def opener(path, *args):
        made.append((time.monotonic(), Path(path).name))
        return real_open(path, *args)

    monkeypatch.setattr(atomic.os, "replace", replace)
    monkeypatch.setattr(atomic, "_open_temp", opener)
    res = run("plan", planned, "-o", "x.csv", "--plot", "x.png", "--no-simulate", "-q")
    assert res.exit_code == 0, res.output
    assert sorted(n for _, n in renamed) == ["x.csv", "x.csv.json", "x.png"]
    assert max(t for t, _ in made) < min(t for t, _ in renamed)
    assert temps(planned.parent) == []


def test_a_failed_rename_puts_the_earlier_targets_back(tmp_path, monkeypatch):
    (tmp_path / "x.csv").write_text("old csv\n")
    real = os.replace

    def replace(src, dst):
        if str(dst).endswith(".json"):
            raise PermissionError(errno.EPERM, "Operation not permitted", str(src), None,
                                  str(dst))
        real(src, dst)

    monkeypatch.setattr(atomic.os, "replace", replace)
    with pytest.raises(PermissionError) as info:
        atomic_write([(tmp_path / "x.csv", lambda fh: fh.write("new csv\n")),
                       (tmp_path / "x.csv.json", lambda fh: fh.write("{}\n"))])
    assert info.value.filename == str(tmp_path / "x.csv.json")
    assert (tmp_path / "x.csv").read_text() == "old csv\n"
    assert listing(tmp_path) == ["x.csv"]


def test_the_library_refuses_special_targets(tmp_path):
    os.mkfifo(tmp_path / "fifo")
    os.symlink(tmp_path / "fifo", tmp_path / "link")
    for name, kind in (("fifo", "FIFO"), ("link", "symbolic link")):
        with pytest.raises(OSError, match=kind) as info:
            atomic_write([(tmp_path / name, lambda fh: fh.write("x"))])
        assert info.value.filename == str(tmp_path / name)
    with pytest.raises(OSError, match="character device"):
        atomic_write([("/dev/null", lambda fh: fh.write("x"))])
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert listing(tmp_path) == ["fifo", "link"]


# ------------------------------------------------------------------ disk full
@pytest.mark.parametrize("where", ["write", "fsync", "dev_full"])
def test_disk_full_names_the_file_and_leaves_no_temporary(tmp_path, monkeypatch, where):
    target = tmp_path / "x.csv"
    target.write_text("old\n")
    side = tmp_path / "x.csv.json"

    def write(fh):
        if where == "write":
            raise OSError(errno.ENOSPC, "No space left on device")
        fh.write("new\n" * 10000)

    if where == "fsync":
        def fsync(fd):
            raise OSError(errno.ENOSPC, "No space left on device")
        monkeypatch.setattr(atomic.os, "fsync", fsync)
    if where == "dev_full":                 # the kernel's own ENOSPC, on the sidecar
        if not os.path.exists("/dev/full"):
            pytest.skip("no /dev/full")
        real_open = atomic._open_temp

        def opener(path, *args):
            fh, tmp = real_open(path, *args)
            if str(path).endswith(".json"):
                fh.close()
                return open("/dev/full", "w"), tmp
            return fh, tmp
        monkeypatch.setattr(atomic, "_open_temp", opener)
        monkeypatch.setattr(atomic.os, "fsync", lambda fd: None)
    with pytest.raises(OSError) as info:
        atomic_write([(target, write), (side, lambda fh: fh.write("{}\n" * 10000))])
    assert info.value.errno == errno.ENOSPC
    named = side if where == "dev_full" else target
    assert info.value.filename == str(named) and str(named) in str(info.value)
    assert listing(tmp_path) == ["x.csv"] and target.read_text() == "old\n"


def test_disk_full_through_the_command_is_one_line(planned, monkeypatch):
    def fsync(fd):
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(atomic.os, "fsync", fsync)
    res = run("plan", planned, "-o", "x.csv", "--no-simulate", "-q")
    assert res.exit_code == 2
    assert lines(res.output) == ["planner: x.csv: No space left on device"]
    assert sorted(os.listdir()) == ["p.yaml"]


# ------------------------------------------------------------------ signals
def _start(args, cwd, **kwargs):
    """A planner process whose SIGINT acts as at a terminal (a background
    shell job would have it ignored, and ignored it stays)."""
    return subprocess.Popen(args, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=lambda: signal.signal(signal.SIGINT,
                                                                        signal.SIG_DFL),
                            **kwargs)


def _handles_sigterm(pid) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return True
    caught = int(status.split("SigCgt:")[1].split()[0], 16)
    return bool(caught & (1 << (signal.SIGTERM - 1)))


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_planning_exits_130_with_one_line(tmp_path, sig):
    out = tmp_path / "fig8.csv"
    proc = _start([*PLANNER, "plan", str(SLOW), "-o", str(out)], tmp_path)
    start = time.monotonic()
    while not _handles_sigterm(proc.pid) and time.monotonic() - start < 30:
        time.sleep(0.05)
    time.sleep(max(0.0, 2.0 - (time.monotonic() - start)))
    assert proc.poll() is None, "finished before the signal"
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130, (stdout, stderr)
    assert lines(stderr) == [f"planner: interrupted ({sig.name}): nothing written"]
    assert listing(tmp_path) == []



@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_starting_exits_130_with_one_line(tmp_path, sig):
    """0.3 s after the start, ``python -m planner`` is still importing (a
    second or more under load): the handler is already there."""
    proc = _start([sys.executable, "-m", "planner", "plan", str(SLOW), "-o", "x.csv"],
                  tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)})
    time.sleep(0.3)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130, (stdout, stderr)
    assert lines(stderr) == [f"planner: interrupted ({sig.name}): nothing written"]
    assert listing(tmp_path) == []


def test_importing_planner_imports_nothing_heavy():
    """What makes the start quick: the package's names are imported when used."""
    code = ("import sys, planner; heavy = [m for m in ('numpy', 'planner.solve', "
            "'planner.cli', 'casadi') if m in sys.modules]; print(heavy); "
            "assert planner.verify.__module__ == 'planner.feasibility.verify'; "
            "import planner.files.schema; print(planner.files.bounds.MAX_CYCLES)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines()[0] == "[]"


def test_after_the_command_signals_are_ignored_under_python_m_planner(tmp_path):
    """The interpreter's teardown resets Python handlers to the default (a
    SIGTERM then killed a finished run, -15); SIG_IGN it keeps."""
    code = ("import atexit, runpy, signal, sys; atexit.register(lambda: print("
            "signal.getsignal(signal.SIGTERM) == signal.getsignal(signal.SIGINT) "
            "== signal.SIG_IGN)); "
            f"sys.argv = ['planner', 'validate', {str(QUICK)!r}]; "
            "runpy.run_module('planner', run_name='__main__', alter_sys=True)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout.splitlines()[-1] == "True"


SLOW_WRITE = """
import pathlib, sys, time
import planner.export.export as ex
real = ex._write_table
marker = pathlib.Path(sys.argv[1])
def slow(fh, names, table):
    real(fh, names, table[:10])
    fh.flush()
    marker.write_text("writing")
    time.sleep(60)
ex._write_table = slow
import planner.plots
planner.plots.plot_plan = lambda robot, samples, fh, **kw: fh.write(b"PNG stand-in")
from planner.cli import main
sys.argv = ["planner"] + sys.argv[2:]
main()
"""


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_writing_leaves_no_temporary_file(tmp_path, sig):
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "x.csv").write_text("old\n")
    marker = tmp_path / "marker"
    proc = _start([sys.executable, "-c", SLOW_WRITE, str(marker), "plan", str(QUICK),
                   "-o", str(folder / "x.csv"), "--plot", str(folder / "x.png"),
                   "--no-simulate", "-q"], tmp_path)
    start = time.monotonic()
    while not marker.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - start < 60
        time.sleep(0.05)
    assert [n for n in listing(folder) if n.endswith(".tmp")], "no temporary file to remove"
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130
    assert lines(stderr) == [f"planner: interrupted ({sig.name}): nothing written"]
    assert listing(folder) == ["x.csv"] and (folder / "x.csv").read_text() == "old\n"


COMMIT_SIGNAL = """
import os, signal, sys
import planner.files.atomic as at
from planner.cli import Interrupts, Output
real = os.replace
def replace(src, dst):
    real(src, dst)
    if str(dst).endswith(".csv"):
        os.kill(os.getpid(), signal.SIGTERM)     # between the two renames
at.os.replace = replace
with Interrupts(Output(False, False)):
    at.atomic_write([("x.csv", lambda fh: fh.write("new csv\\n")),
                      ("x.csv.json", lambda fh: fh.write("{}\\n"))])
    print("after the commit", flush=True)
    for _ in range(10 ** 8):
        pass
print("not interrupted")
"""


def test_a_signal_during_the_renames_waits_for_them(tmp_path):
    proc = _start([sys.executable, "-c", COMMIT_SIGNAL], tmp_path)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, (stdout, stderr)
    assert lines(stderr) == ["planner: interrupted (SIGTERM)"]
    assert listing(tmp_path) == ["x.csv", "x.csv.json"]
    assert (tmp_path / "x.csv.json").read_text() == "{}\n"


# ------------------------------------------------------------------ two runs at once
def test_the_lock_keeps_the_pair_whole(tmp_path, monkeypatch):
    """Run A renames its CSV, then waits; run B starts meanwhile: without
    the lock B's pair would land between A's two renames (B's CSV, A's sidecar)."""
    real = os.replace
    csv, side = tmp_path / "x.csv", tmp_path / "x.csv.json"

    def replace(src, dst):
        real(src, dst)
        if threading.current_thread().name == "A" and str(dst).endswith(".csv"):
            started.set()
            time.sleep(0.3)

    started = threading.Event()
    monkeypatch.setattr(atomic.os, "replace", replace)

    def write(who):
        atomic_write([(csv, lambda fh: fh.write(who)), (side, lambda fh: fh.write(who))])

    a = threading.Thread(target=write, args=("A",), name="A")
    a.start()
    assert started.wait(10)
    b = threading.Thread(target=write, args=("B",), name="B")
    b.start()
    a.join(10)
    b.join(10)
    assert (csv.read_text(), side.read_text()) == ("B", "B")
    assert listing(tmp_path) == ["x.csv", "x.csv.json"]


def test_two_runs_writing_the_same_pair_leave_a_matching_one(tmp_path):
    problems = {}
    for rate in (1000, 400):
        path = tmp_path / f"p{rate}.yaml"
        path.write_text(QUICK.read_text().replace("# rate: 1000 ", f"rate: {rate} "))
        problems[rate] = "sha256:" + hashlib.sha256(path.read_bytes()).hexdigest()
    out = tmp_path / "out" / "same.csv"
    procs = [_start([*PLANNER, "plan", str(tmp_path / f"p{rate}.yaml"), "-o", str(out),
                     "--no-simulate", "-q"], tmp_path) for rate in problems]
    for proc in procs:
        stdout, stderr = proc.communicate(timeout=120)
        assert proc.returncode == 0, stderr
    side = json.loads(Path(str(out) + ".json").read_text())
    t = read_csv(out)["t"]
    assert side["csv"] == "same.csv"
    assert side["samples"] == len(t)
    assert side["problem_hash"] == problems[int(side["rate"])]
    assert np.array_equal(t, np.arange(len(t)) / side["rate"])
    assert listing(out.parent) == ["same.csv", "same.csv.json"]      # no lock, no temporary


@pytest.mark.parametrize("command", ["simulate", "certify"])
@pytest.mark.parametrize("exists", [True, False])
def test_no_output_may_land_on_the_csvs_sidecar(tmp_path, monkeypatch, command, exists):
    """certify --plot x.csv.json wrote the PNG over the certificate (issue 25)."""
    monkeypatch.chdir(tmp_path)
    shutil.copy(QUICK, "p.yaml")
    Path("c.csv").write_text("t\n0\n")
    if exists:
        Path("c.csv.json").write_text('{"certificate": 1}\n')
    before = listing(tmp_path)
    name = "c.csv.json"
    res = run(command, "p.yaml", "c.csv", "--plot", name)
    assert res.exit_code == 2, res.output
    (line,) = lines(res.output)
    assert "sidecar" in line and repr(name) in line, line
    assert listing(tmp_path) == before
    if exists:
        assert Path("c.csv.json").read_text() == '{"certificate": 1}\n'


def test_a_study_plot_may_not_land_in_its_cache(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    shutil.copy(QUICK, "p.yaml")
    Path("s.csv.cache").mkdir()
    Path("s.csv.cache", "row.json").write_text("{}\n")
    res = run("reach", "p.yaml", "-o", "s.csv", "--plot", "s.csv.cache/row.json")
    assert res.exit_code == 2, res.output
    (line,) = lines(res.output)
    assert "the study's cache" in line, line
    assert Path("s.csv.cache", "row.json").read_text() == "{}\n"
