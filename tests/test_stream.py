"""``planner stream``: the online planner on JSON lines, driven through a
real pipe answer by answer (per-line flush), its legs' CSVs read back and
joined into the run the drive plays, every kind of bad line refused without
ending the stream, junk lines from hypothesis, exit codes 0 / 2 / 130."""

import io
import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

import planner
from planner.cli import main
from planner.cli.streaming import MAX_ID, request_lines
from planner.export.export import ALL_COLUMNS, write_columns
from planner.files.userfile import MAX_LINE_BYTES
from planner.simulate.csvcheck import check_csv

from conftest import ROOT, START

SEC7 = "problems/p2p_single_sec7.yaml"
OK_KEYS = ["id", "ok", "at", "reach", "end", "append_at", "miss_m", "kept_miss_m", "csv",
           "solve_ms", "total_ms"]
NO_KEYS = ["id", "ok", "error"]
RATE = 1000.0


def strict_json(line: str) -> dict:
    """One answer line as strict JSON (no NaN or Infinity), an object."""
    def refuse(name):
        raise AssertionError(f"{name} in an answer")
    assert line.endswith("\n") and "\n" not in line[:-1]
    data = json.loads(line, parse_constant=refuse)
    assert isinstance(data, dict)
    if data["ok"] is True:
        assert list(data) == OK_KEYS
        assert isinstance(data["id"], str) and isinstance(data["csv"], str)
        assert all(isinstance(data[k], float) for k in OK_KEYS[2:7] + OK_KEYS[9:])
        assert data["kept_miss_m"] is None or isinstance(data["kept_miss_m"], float)
    else:
        assert list(data) == NO_KEYS and data["ok"] is False
        assert data["id"] is None or isinstance(data["id"], str)
        assert isinstance(data["error"], str) and data["error"].isprintable()
    return data


class Stream:
    """``planner stream`` in a subprocess, asked one line at a time."""

    def __init__(self, folder):
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        env.pop("PYTHONUNBUFFERED", None)           # stdout a pipe, block-buffered: the
        #                                             command must flush each answer itself
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "planner", "stream", SEC7, "--out", str(folder)],
            cwd=ROOT, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE)
        self.lines: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            self.lines.put(line.decode("utf-8"))
        self.lines.put(None)

    def ask(self, line, timeout=60.0) -> dict:
        """Send one request line, wait for its answer (the stream must have
        flushed it: stdin stays open), return it parsed."""
        self.proc.stdin.write((line if isinstance(line, bytes) else line.encode()) + b"\n")
        self.proc.stdin.flush()
        try:
            answer = self.lines.get(timeout=timeout)
        except queue.Empty:
            raise AssertionError(f"no answer to {line!r:.60} within {timeout} s, stdin "
                                 "open: not flushed") from None
        assert answer is not None, self.proc.stderr.read().decode()
        return strict_json(answer)

    def close(self) -> tuple:
        """EOF: (exit code, stderr, stdout lines left)."""
        self.proc.stdin.close()
        code = self.proc.wait(timeout=60)
        left = []
        while (line := self.lines.get(timeout=10)) is not None:
            left.append(line)
        return code, self.proc.stderr.read().decode(), left


def request(rid, target, **extra) -> str:
    return json.dumps({"id": rid, "target": target, **extra})


#: Lines that each get a refusal, and a word of it.
BAD_LINES = [
    ("not json", "not JSON"),
    ("", "empty line"),
    ("[1, 2, 3]", "JSON object"),
    ('{"id": "q", "target": [0, 0, -1.2], "speed": 2}', "unknown key 'speed'"),
    ('{"id": "q", "id": "q", "target": [0, 0, -1.2]}', "repeated"),
    ('{"id": "q"}', "no target"),
    ('{"target": [0, 0, -1.2]}', "no id"),
    ('{"id": "q", "target": [0, 0]}', "[x, y, z]"),
    ('{"id": "q", "target": [0, "0", -1.2]}', "numbers"),
    ('{"id": "q", "target": [0, true, -1.2]}', "numbers"),
    ('{"id": "q", "target": [0, 1e999, -1.2]}', "finite"),
    ('{"id": "q", "target": [0, NaN, -1.2]}', "NaN"),
    ('{"id": "q", "target": [0, 0, -1.2], "at": "1.0"}', "at must hold numbers"),
    ('{"id": 7, "target": [0, 0, -1.2]}', "id must be a string"),
    ('{"id": "../up", "target": [0, 0, -1.2]}', "cannot name a file"),
    ('{"id": "a/b", "target": [0, 0, -1.2]}', "cannot name a file"),
    ('{"id": ".hidden", "target": [0, 0, -1.2]}', "cannot name a file"),
    ('{"id": "a..b", "target": [0, 0, -1.2]}', "cannot name a file"),
    ('{"id": "", "target": [0, 0, -1.2]}', "cannot name a file"),
    ('{"id": "a\\u0001b", "target": [0, 0, -1.2]}', "cannot name a file"),
    (json.dumps({"id": "x" * (MAX_ID + 1), "target": [0, 0, -1.2]}), "cannot name a file"),
    ('{"id": "q", "target": [0, 0, -1.2]' + " " * MAX_LINE_BYTES + "}", "longer than"),
    (b'{"id": "q\xff", "target": [0, 0, -1.2]}', "UTF-8"),
    ("[" * 100000, "longer than"),
    ("[" * 60000, "not JSON"),
]


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """A stream through a pipe: a refused first ``at``, a start, every kind
    of bad line, a retarget with ``at``, a duplicated id, an append, bad
    ``at`` and an unreachable target; then EOF."""
    folder = tmp_path_factory.mktemp("stream") / "legs"
    s = Stream(folder)
    asked = {"first_at": s.ask(request("r1", [0.7, 0.0, -1.2], at=0.5))}
    t0 = time.perf_counter()
    asked["r1"] = s.ask(request("r1", [0.7, 0.0, -1.2]))
    asked["r1_wall_s"] = time.perf_counter() - t0
    asked["bad"] = [(s.ask(line), word) for line, word in BAD_LINES]
    asked["r2"] = s.ask(request("r2", [0.6, 0.25, -1.2], at=0.3))
    asked["dup"] = s.ask(request("R2", [0.0, 0.6, -1.2]))
    asked["r3"] = s.ask(request("r3", [0.0, 0.6, -1.2]))
    asked["before"] = s.ask(request("x1", [0.0, 0.6, -1.2], at=asked["r3"]["at"] - 0.05))
    asked["after"] = s.ask(request("x2", [0.0, 0.6, -1.2], at=asked["r3"]["append_at"] + 0.05))
    asked["far"] = s.ask(request("x3", [0.0, 0.0, 0.5]))
    asked["run"] = s.ask(request("RUN", [0.0, 0.6, -1.2]))
    asked["exit"], asked["stderr"], asked["left"] = s.close()
    return folder, asked


def test_a_start_a_retarget_and_an_append_are_answered_in_order(session):
    folder, asked = session
    first, second, third = asked["r1"], asked["r2"], asked["r3"]
    for leg in (first, second, third):
        assert leg["ok"] and leg["at"] < leg["append_at"] == leg["reach"] < leg["end"]
        assert leg["csv"] == os.path.join(str(folder), leg["id"] + ".csv")
        assert 0 < leg["solve_ms"] <= leg["total_ms"] and leg["miss_m"] < 1e-6
    assert first["at"] == 0.0
    assert second["at"] == 0.3                       # on the row grid already
    assert third["at"] == second["append_at"]        # an append: where r2 passes its target
    assert asked["exit"] == 0 and asked["left"] == []
    assert "3 legs accepted" in asked["stderr"]
    assert sorted(os.listdir(folder)) == ["r1.csv", "r2.csv", "r3.csv", "run.csv",
                                          "run.csv.json"]             # no temporary file
    assert f"the run in {folder}/run.csv" in asked["stderr"]


def test_the_first_answer_comes_before_the_second_request_is_sent(session):
    """Per-line flush: ``ask`` reads each answer with stdin still open; the
    first leg's answer comes within its own planning time, not at EOF."""
    _, asked = session
    assert asked["first_at"]["id"] == "r1" and "leave out at" in asked["first_at"]["error"]
    assert asked["r1_wall_s"] < asked["r1"]["total_ms"] / 1e3 + 5.0


def test_every_bad_line_is_refused_and_the_stream_goes_on(session):
    _, asked = session
    for answer, word in asked["bad"]:
        assert answer["ok"] is False and word in answer["error"], (word, answer)
    named = [answer["id"] for answer, _ in asked["bad"]]
    assert named.count("q") >= 6 and None in named      # a valid id is echoed, others not
    assert "taken" in asked["dup"]["error"] and asked["dup"]["id"] == "R2"
    assert "outside the running leg" in asked["before"]["error"]
    assert "outside the running leg" in asked["after"]["error"]
    assert "out of reach" in asked["far"]["error"]
    assert asked["run"]["id"] == "RUN" and "reserved" in asked["run"]["error"]


def read_leg(path) -> dict:
    """A leg's CSV read back with the project's reader: the header is the
    format's columns, in order; its t on the run's row grid."""
    with open(path, encoding="utf-8") as fh:
        assert fh.readline().rstrip("\n").split(",") == list(ALL_COLUMNS)
    rows = planner.read_csv(path, required=ALL_COLUMNS[1:])   # t starts at `at`, not 0
    assert list(rows) == list(ALL_COLUMNS)
    k = np.round(rows["t"] * RATE)
    assert np.all(rows["t"] == k / RATE) and np.all(np.diff(k) == 1)     # exactly k / rate
    return rows


def test_the_legs_join_into_a_continuous_run_from_rest_that_check_accepts(session, tmp_path):
    """Each leg's rows up to the next accepted leg's ``at``, the last leg
    whole: one row every 1 / rate from t = 0 at rest at the start, to rest
    at the end; every leg's first row the previous leg's row there."""
    _, asked = session
    legs = [asked[k] for k in ("r1", "r2", "r3")]
    robot = planner.load_problem(SEC7).robot
    parts = []
    for leg, nxt in zip(legs, legs[1:] + [None]):
        rows = read_leg(leg["csv"])
        assert leg["at"] <= rows["t"][0] < leg["at"] + 1 / RATE and rows["t"][-1] >= leg["end"]
        if parts:                                   # the joint, against the previous leg
            before = parts[-1][1]
            k = int(np.searchsorted(before["t"], rows["t"][0]))
            for name in ("x", "y", "z"):
                assert rows[name][0] == pytest.approx(before[name][k], abs=1e-8), name
            # the drums carry the stretch fed forward for the new leg's
            # acceleration at that row (docs/api.md: within 1e-7 rad)
            for name in ("theta_12", "theta_34", "theta_56"):
                assert rows[name][0] == pytest.approx(before[name][k], abs=1e-7), name
        keep = rows["t"] < (nxt["at"] if nxt else np.inf)
        parts.append(({c: v[keep] for c, v in rows.items()}, rows))
    run = {c: np.concatenate([p[c] for p, _ in parts]) for c in ALL_COLUMNS}
    assert run["t"][0] == 0.0 and np.allclose(np.diff(run["t"]), 1 / RATE, atol=1e-12)
    for at, end in ((0, START), (-1, START)):
        assert np.allclose([run[c][at] for c in "xyz"], end, atol=1e-9)
        assert np.abs([run[c][at] for c in ("vx", "vy", "vz", "ax", "ay", "az")]).max() < 1e-6
    joined = tmp_path / "run.csv"
    write_columns(joined, run)
    result = check_csv(robot, joined, simulate=True)
    assert result.ok, (result.disagreements, result.report and result.report.summary())


def joined_text(legs) -> list:
    """The run by the rule, as the legs' CSV lines: each leg's rows before
    the next accepted leg's ``at``, the last leg whole (header first)."""
    lines = []
    for leg, nxt in zip(legs, legs[1:] + [None]):
        with open(leg["csv"], encoding="utf-8") as fh:
            head, *body = fh.read().splitlines()
        lines = lines or [head]
        lines += [row for row in body
                  if nxt is None or float(row.split(",", 1)[0]) < nxt["at"]]
    return lines


def test_at_eof_the_run_is_the_legs_joined_row_for_row_and_planner_check_passes(session):
    """DIR/run.csv: the legs' lines by the rule, byte for byte; read back it
    is the join of the legs' rows; its sidecar describes it; ``planner
    check PROBLEM DIR/run.csv`` (a subprocess) accepts it, simulation on."""
    folder, asked = session
    legs = [asked[k] for k in ("r1", "r2", "r3")]
    path = folder / "run.csv"
    with open(path, encoding="utf-8") as fh:
        assert fh.read().splitlines() == joined_text(legs)
    run = planner.read_csv(path, required=ALL_COLUMNS)
    parts = [read_leg(leg["csv"]) for leg in legs]
    for name in ALL_COLUMNS:
        kept = [p[name][p["t"] < (nxt["at"] if nxt else np.inf)]
                for p, nxt in zip(parts, legs[1:] + [None])]
        assert np.array_equal(run[name], np.concatenate(kept)), name
    with open(str(path) + ".json", encoding="utf-8") as fh:
        sidecar = json.load(fh)
    assert sidecar["csv"] == "run.csv" and sidecar["samples"] == len(run["t"])
    assert sidecar["feasible"] is True and sidecar["simulation"]["ok"] is True
    assert sidecar["rate"] == RATE and sidecar["source"] == SEC7
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-m", "planner", "check", SEC7, str(path)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "columns consistent; feasible" in done.stdout


def test_no_leg_accepted_writes_no_run(tmp_path):
    """Through a pipe: only refusals (a bad line, an unreachable target, the
    reserved id), then EOF: exit 0 and nothing in the folder."""
    folder = tmp_path / "legs"
    s = Stream(folder)
    assert not s.ask("not json")["ok"]
    assert "out of reach" in s.ask(request("a", [0.0, 0.0, 0.5]))["error"]
    assert "reserved" in s.ask(request("run", [0.7, 0.0, -1.2]))["error"]
    code, said, left = s.close()
    assert code == 0 and left == [] and "no leg accepted: no run written" in said
    assert os.listdir(folder) == []


def test_a_run_file_that_cannot_be_written_is_exit_2_before_stdin_is_read(tmp_path):
    folder = tmp_path / "legs"
    folder.mkdir()
    os.symlink(tmp_path / "elsewhere.csv", folder / "run.csv")
    res = run([str(ROOT / SEC7), "--out", str(folder)],
              stdin=request("a", [0.7, 0.0, -1.2]) + "\n")
    assert res.exit_code == 2 and res.stdout == "" and "symbolic link" in res.stderr
    (folder / "run.csv").unlink()
    (folder / "run.csv.json").mkdir()
    res = run([str(ROOT / SEC7), "--out", str(folder)],
              stdin=request("a", [0.7, 0.0, -1.2]) + "\n")
    assert res.exit_code == 2 and res.stdout == "" and "folder" in res.stderr
    assert sorted(os.listdir(folder)) == ["run.csv.json"]


@pytest.mark.parametrize("first", ['{"id": "a"}', request("a", [0.7, 0.0, -1.2])])
def test_an_interrupt_exits_130_and_leaves_no_temporary_file(tmp_path, first):
    """SIGTERM while a leg is planned or written: exit 130, the legs
    accepted before it whole, no temporary file; the folder the stream made
    removed when no leg was written."""
    folder = tmp_path / "legs"
    s = Stream(folder)
    accepted = s.ask(first)["ok"]
    s.proc.stdin.write((request("b", [0.0, 0.6, -1.2]) + "\n").encode())
    s.proc.stdin.flush()
    time.sleep(0.4)                                 # planning, or writing b.csv
    s.proc.send_signal(signal.SIGTERM)
    assert s.proc.wait(timeout=60) == 130
    said = s.proc.stderr.read().decode()
    written = sorted(os.listdir(folder)) if folder.exists() else []
    assert written in ([], ["b.csv"], ["a.csv"], ["a.csv", "b.csv"]) and \
        ("a.csv" in written) == accepted               # b.csv if written before the signal
    if written:
        assert said.endswith("planner: interrupted (SIGTERM)\n"), said
    else:
        assert said.endswith("planner: interrupted (SIGTERM): nothing written\n"), said
        assert not folder.exists()


def run(args, stdin=b"", **kwargs):
    return CliRunner().invoke(main, ["stream", *args], input=stdin, **kwargs)


@pytest.mark.parametrize("problem, word", [
    ("nope.yaml", "nope.yaml"),
    ("problems/circle_sec7.yaml", "point-to-point"),
])
def test_a_bad_problem_is_exit_2_before_stdin_is_read(problem, word, tmp_path):
    res = run([problem, "--out", str(tmp_path / "o")],
              stdin=request("a", [0.7, 0.0, -1.2]) + "\n")
    assert res.exit_code == 2 and res.stdout == ""
    assert res.stderr.count("\n") == 1 and res.stderr.startswith("planner: ") \
        and word in res.stderr
    assert not (tmp_path / "o").exists()


def test_the_output_folder_is_checked_and_made(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file").write_text("x")
    os.symlink(tmp_path, tmp_path / "link")
    for out, word in (("file", "not a folder"), ("link", "symbolic link"),
                      ("a/b", "does not exist"), ("file/x", "not a folder")):
        res = run([str(ROOT / SEC7), "--out", out], stdin=b'{"id": 1}\n')
        assert res.exit_code == 2 and word in res.stderr and res.stdout == "", out
    res = run([str(ROOT / SEC7)], stdin=b"")          # EOF at once: exit 0, the default folder
    assert res.exit_code == 0 and res.stdout == ""
    assert (tmp_path / "out" / "p2p_single_sec7-stream").is_dir()


def test_a_leg_file_that_cannot_be_written_is_refused_before_planning(tmp_path):
    folder = tmp_path / "legs"
    folder.mkdir()
    os.symlink(tmp_path / "elsewhere.csv", folder / "s.csv")
    (folder / "d.csv").mkdir()
    lines = request("s", [0.7, 0.0, -1.2]) + "\n" + request("d", [0.7, 0.0, -1.2]) + "\n"
    res = run([str(ROOT / SEC7), "--out", str(folder)], stdin=lines)
    answers = [strict_json(line + "\n") for line in res.stdout.splitlines()]
    assert res.exit_code == 0 and [a["id"] for a in answers] == ["s", "d"]
    assert "symbolic link" in answers[0]["error"] and "folder" in answers[1]["error"]
    assert not (tmp_path / "elsewhere.csv").exists()


def test_a_leg_whose_csv_fails_is_withdrawn(tmp_path, monkeypatch):
    """ENOSPC on the second leg: refused, and the third takes over from the
    first as if the second had never been."""
    from planner.export import export
    write = export.write_columns

    def full(path, columns):
        if str(path).endswith("b.csv"):
            raise OSError(28, "No space left on device", str(path))
        return write(path, columns)

    monkeypatch.setattr(export, "write_columns", full)
    lines = "".join(request(r, t) + "\n" for r, t in
                    (("a", [0.7, 0.0, -1.2]), ("b", [0.0, 0.6, -1.2]), ("c", [0.0, 0.6, -1.2])))
    res = run([str(ROOT / SEC7), "--out", str(tmp_path)], stdin=lines)
    a, b, c = (strict_json(line + "\n") for line in res.stdout.splitlines())
    assert res.exit_code == 0 and a["ok"] and c["ok"], res.output
    assert not b["ok"] and "No space left" in b["error"] and "withdrawn" in b["error"]
    assert c["at"] == a["append_at"]
    assert sorted(os.listdir(tmp_path)) == ["a.csv", "c.csv", "run.csv", "run.csv.json"]
    with open(tmp_path / "run.csv", encoding="utf-8") as fh:
        assert fh.read().splitlines() == joined_text([a, c])


def test_a_planner_that_fails_refuses_that_request_only(tmp_path, monkeypatch):
    from planner.online import OnlinePlanner

    def broken(self, target):
        raise RuntimeError("solver exploded\nwith a traceback")

    monkeypatch.setattr(OnlinePlanner, "start", broken)
    res = run([str(ROOT / SEC7), "--out", str(tmp_path)],
              stdin=request("a", [0.7, 0.0, -1.2]) + "\nnot json\n")
    a, b = (strict_json(line + "\n") for line in res.stdout.splitlines())
    assert res.exit_code == 0 and a["id"] == "a" and "RuntimeError: solver exploded" in a["error"]
    assert "not JSON" in b["error"] and os.listdir(tmp_path) == []


class Reads(io.BytesIO):
    """A stdin that records the largest read asked of it."""

    largest = 0

    def readline(self, size=-1):
        Reads.largest = max(Reads.largest, size)
        assert size > 0
        return super().readline(size)


def test_a_long_line_is_skipped_in_bounded_reads():
    fh = Reads(b"x" * (5 * MAX_LINE_BYTES) + b"\n" + b"y" * (MAX_LINE_BYTES - 1) + b"\nz")
    assert list(request_lines(fh)) == [None, b"y" * (MAX_LINE_BYTES - 1) + b"\n", b"z"]
    assert Reads.largest == MAX_LINE_BYTES + 1


JSON = st.recursive(st.none() | st.booleans() | st.floats() | st.integers() | st.text(),
                    lambda inner: st.lists(inner, max_size=4)
                    | st.dictionaries(st.sampled_from(["id", "target", "at", "x"]) | st.text(),
                                      inner, max_size=4), max_leaves=12)
#: Nearly requests: an id or not, a target of 0 to 4 numbers anywhere (out
#: of reach but by chance), an ``at`` or not.
NEARLY = st.fixed_dictionaries(
    {"id": st.text(max_size=8) | st.integers()},
    optional={"target": st.lists(st.floats(-1e3, 1e3) | st.integers(-5, 5), max_size=4),
              "at": st.floats() | st.none(), "x": JSON})
JUNK = (st.text().map(lambda t: t.replace("\n", " ").encode("utf-8", "surrogatepass"))
        | st.binary().map(lambda b: b.replace(b"\n", b" "))
        | JSON.map(lambda v: json.dumps(v).encode())
        | NEARLY.map(lambda v: json.dumps(v).encode()))


@settings(derandomize=True, max_examples=30, deadline=None)
@given(st.lists(JUNK, min_size=1, max_size=6))
def test_junk_lines_never_crash_the_stream(tmp_path_factory, lines):
    """Whatever the lines, exit 0 and exactly one strict JSON answer a line."""
    folder = tmp_path_factory.mktemp("junk")
    res = run([str(ROOT / SEC7), "--out", str(folder), "-q"], stdin=b"\n".join(lines) + b"\n")
    assert res.exit_code == 0, res.output
    answers = res.stdout.splitlines(keepends=True)
    assert len(answers) == len(lines) and res.stderr == ""
    for answer in answers:
        strict_json(answer)


def test_a_time_budget_is_passed_to_the_planner_and_bounded(tmp_path):
    """--budget-ms reaches the online planner (a budget no solve fits in is a
    refusal saying so, the stream going on); a bad one is exit 2 at once."""
    lines = request("a", [0.7, 0.0, -1.2]) + "\n"
    res = run([str(ROOT / SEC7), "--out", str(tmp_path / "o"), "--budget-ms", "1"], stdin=lines)
    answer = strict_json(res.stdout)
    assert res.exit_code == 0 and answer["ok"] is False
    assert "within the budget of 1 ms" in answer["error"]
    for bad in ("0", "-5", "nan", "inf"):
        res = run([str(ROOT / SEC7), "--out", str(tmp_path / "p"), "--budget-ms", bad],
                  stdin=lines)
        assert res.exit_code == 2 and res.stdout == "" and "--budget-ms" in res.stderr, bad


def test_prepare_builds_the_solvers_before_stdin_is_read(tmp_path, monkeypatch):
    """--prepare calls OnlinePlanner.prepare once, before the first request,
    says so on stderr, and the stream then answers as without it."""
    from planner.online import OnlinePlanner
    calls = []
    monkeypatch.setattr(OnlinePlanner, "prepare",
                        lambda self, target=None: calls.append(self.run) or 0.25)
    lines = request("a", [0.7, 0.0, -1.2]) + "\n"
    res = run([str(ROOT / SEC7), "--out", str(tmp_path / "o"), "--prepare"], stdin=lines)
    assert res.exit_code == 0 and calls == [None]
    assert strict_json(res.stdout)["ok"] is True
    assert "solvers built in 0.25 s" in res.stderr


def test_a_run_the_final_check_refuses_is_exit_1_and_not_written(tmp_path, monkeypatch):
    """The joined run refused at EOF (the verifier or the gate; here made
    to): exit 1, one line, the legs' CSVs stay and no run is written."""
    from planner.errors import InfeasibleError
    from planner.export import export

    def refused(*args, **kwargs):
        raise InfeasibleError("tension is violated\nat cable 1")

    monkeypatch.setattr(export, "export_csv", refused)
    res = run([str(ROOT / SEC7), "--out", str(tmp_path)],
              stdin=request("a", [0.7, 0.0, -1.2]) + "\n")
    assert res.exit_code == 1 and strict_json(res.stdout)["ok"]
    assert res.stderr.count("\n") == 1 and "the run of the accepted legs (1) was not written: " \
        "tension is violated; at cable 1" in res.stderr
    assert os.listdir(tmp_path) == ["a.csv"]


def test_export_csv_refuses_rows_that_are_not_the_trajectorys(tmp_path):
    """``export_csv(rows=)``: rows off the trajectory's grid or positions are
    a ValueError, nothing written."""
    from planner.export.export import csv_columns, export_csv
    from planner.online import OnlinePlanner
    from planner.online.run import smoothed_run
    online = OnlinePlanner(planner.load_problem(SEC7), simulate=False)
    assert online.start([0.7, 0.0, -1.2]).ok
    played = smoothed_run(online.run, online.width)
    rows = csv_columns(online.robot, played.sample(RATE))
    for bad in ({**rows, "x": rows["x"] + 1e-6}, {c: v[:-1] for c, v in rows.items()}):
        with pytest.raises(ValueError, match="not the trajectory's rows"):
            export_csv(online.robot, played, tmp_path / "r.csv", RATE, rows=bad,
                       simulate=False)
    assert os.listdir(tmp_path) == []
    export_csv(online.robot, played, tmp_path / "r.csv", RATE, rows=rows, simulate=False)
    assert sorted(os.listdir(tmp_path)) == ["r.csv", "r.csv.json"]
