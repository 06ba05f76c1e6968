"""Hostile CSV input to ``planner check`` and ``planner simulate`` (issue 13):
a malformed file is bad input (exit 2, one line naming the file and the
line) from both commands alike; the reader works in flat memory."""

import os
import tracemalloc
import warnings

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner import load_problem
from planner.cli import main
from planner.simulate.csvcheck import check_csv
from planner.files.csvread import iter_csv, read_columns, windows
from planner.export.export import ALL_COLUMNS, csv_columns, read_csv
from planner.feasibility.trajectory import Samples

PROBLEM = "problems/circle_sec7.yaml"
RATE = 100.0
ROWS = 12


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def rest_lines(robot, rows=ROWS, rate=RATE, at=None):
    """A valid CSV (header and rows) of the platform resting at ``at``
    (default home), as a list of lines."""
    p = np.tile(np.asarray(robot.home if at is None else at, float), (rows, 1))
    zero = np.zeros((rows, 3))
    t = np.arange(rows) / rate
    cols = csv_columns(robot, Samples(t, p, zero, zero, zero))
    lines = [",".join(ALL_COLUMNS)]
    for k in range(rows):
        lines.append(",".join([repr(float(t[k]))]
                              + ["%.12g" % cols[c][k] for c in ALL_COLUMNS[1:]]))
    return lines


@pytest.fixture(scope="module")
def robot():
    return load_problem(PROBLEM).robot


@pytest.fixture(scope="module")
def valid(robot):
    return rest_lines(robot)


def write(tmp_path, name, content):
    path = tmp_path / name
    if isinstance(content, list):
        content = "\n".join(content) + "\n"
    path.write_bytes(content.encode() if isinstance(content, str) else content)
    return path


def with_t(lines, row, value):
    """``lines`` with the t of data row ``row`` (1-based line row + 1) set."""
    out = list(lines)
    fields = out[row].split(",")
    fields[0] = value
    out[row] = ",".join(fields)
    return out


def malformed(valid):
    """(name, content, expected text, line) of every malformed case."""
    header, rows = valid[0], valid[1:]
    cut_header = ",".join(c for c in ALL_COLUMNS if c != "tau_6")
    no_tau6 = [cut_header] + [",".join(r.split(",")[:24] + r.split(",")[25:]) for r in rows]
    nul = "\n".join(valid).encode().replace(b"0.03,", b"0.0\x003,", 1) + b"\n"
    latin = "\n".join(valid).encode().replace(b"0.02,", b"0.02\xff,", 1) + b"\n"
    return [
        ("duplicated_t", with_t(valid, 4, valid[3].split(",")[0]), "repeats the previous", 5),
        ("backwards_t", with_t(valid, 4, "0.015"), "goes back", 5),
        ("off_grid_t", with_t(valid, 4, "0.0351"), "off the time grid", 5),
        ("late_start", with_t(valid, 1, "0.5"), "first row must be at t = 0", 2),
        ("overflow_t", with_t(valid, 3, "1e400"), "non-finite value inf", 4),
        ("inf_t", with_t(valid, 3, "inf"), "non-finite value inf", 4),
        ("nan_t", with_t(valid, 3, "nan"), "non-finite value nan", 4),
        ("text_t", with_t(valid, 3, "abc"), "non-numeric value 'abc'", 4),
        ("empty", "", "empty file", None),
        ("header_only", [header], "no data rows", None),
        ("missing_column", no_tau6, "missing column(s) tau_6", 1),
        ("ragged", valid[:5] + [valid[5] + ",1"] + valid[6:], "35 fields, the header has 34", 6),
        ("short_row", valid[:5] + [valid[5].rsplit(",", 1)[0]] + valid[6:], "33 fields", 6),
        ("not_utf8", latin, "not UTF-8", 4),
        ("nul_byte", nul, "control character \\x00 (NUL)", 5),
        ("escape", with_t(valid, 6, "0.05\x1b"), "control character \\x1b (ESC)", 7),
    ]


def assert_bad_input(res, path, text, line):
    assert res.exit_code == 2, res.output
    err = [x for x in res.stderr.splitlines() if x.strip()]
    assert len(err) == 1 and err[0].startswith("planner: "), res.stderr
    assert "Traceback" not in res.output + res.stderr
    where = f"{path}:{line}: " if line else f"{path}: "
    assert where in err[0] and text in err[0], err[0]
    return err[0]


def test_the_valid_rest_csv_passes_both_commands(tmp_path, valid):
    path = write(tmp_path, "rest.csv", valid)
    assert run("check", PROBLEM, path).exit_code == 0
    assert run("simulate", PROBLEM, path).exit_code == 0


@pytest.mark.parametrize("case", range(16))
def test_a_malformed_csv_is_the_same_bad_input_for_check_and_simulate(tmp_path, valid, case):
    cases = malformed(valid)
    assert len(cases) == 16
    name, content, text, line = cases[case]
    path = write(tmp_path, name + ".csv", content)
    before = sorted(os.listdir(tmp_path))
    plot = tmp_path / "sim.png"
    lines = [assert_bad_input(run("check", PROBLEM, path), path, text, line),
             assert_bad_input(run("check", PROBLEM, path, "--no-simulate"), path, text, line),
             assert_bad_input(run("simulate", PROBLEM, path, "--plot", plot), path, text, line)]
    assert len(set(lines)) == 1, lines               # the same words from both
    assert sorted(os.listdir(tmp_path)) == before    # nothing written


def test_too_few_rows_name_the_file_in_both_commands(tmp_path, valid):
    path = write(tmp_path, "two.csv", valid[:3])
    res = run("check", PROBLEM, path)
    assert_bad_input(res, path, "needs at least 3 rows", 3)
    path = write(tmp_path, "one.csv", valid[:2])
    assert_bad_input(run("simulate", PROBLEM, path), path, "at least two rows", None)


def test_a_csv_too_long_to_simulate_is_refused_before_it_is_read(tmp_path, robot):
    # Rows 1000 s apart: the cable modes (~1.5e3 rad/s) need ~3e6 steps a row.
    path = write(tmp_path, "long.csv", rest_lines(robot, rate=1e-3))
    for args in (("check", PROBLEM, path), ("simulate", PROBLEM, path)):
        res = run(*args)
        assert_bad_input(res, path, "steps, more than the limit 1e+07", None)
        assert "--no-simulate" in res.stderr
    assert run("check", PROBLEM, path, "--no-simulate").exit_code == 0


def test_only_certify_refuses_a_csv_with_more_rows_than_it_holds(tmp_path, valid,
                                                                   monkeypatch):
    """check and simulate stream the simulation (no row limit but the step
    limit); certify holds the CSV whole and refuses it before reading it."""
    from planner.files import bounds
    monkeypatch.setattr(bounds, "MAX_SIMULATION_ROWS", ROWS - 1)
    path = write(tmp_path, "rows.csv", valid)
    res = run("certify", PROBLEM, path, "--runs", 1)
    assert_bad_input(res, path, f"{ROWS} rows, more than certify holds in memory", None)
    assert run("check", PROBLEM, path).exit_code == 0
    assert run("simulate", PROBLEM, path).exit_code == 0


T_CASES = {"duplicated": (4, None, "repeats the previous"), "backwards": (4, "0.015", "goes back"),
           "off_grid": (4, "0.0351", "off the time grid"),
           "overflowing": (3, "1e400", "non-finite value inf")}


@pytest.mark.parametrize("name", sorted(T_CASES))
def test_a_malformed_t_is_the_same_json_error_naming_file_and_row(tmp_path, valid, name):
    """check and simulate, --json: exit 2 from both, one error object with
    the file and the line of the bad row, the same words."""
    import json
    row, value, text = T_CASES[name]
    content = with_t(valid, row, valid[row - 1].split(",")[0] if value is None else value)
    path = write(tmp_path, name + ".csv", content)
    errors = []
    for command in ("check", "simulate"):
        res = run(command, PROBLEM, path, "--json")
        assert res.exit_code == 2, res.output
        data = json.loads(res.stdout)
        assert data["exit"] == 2
        err = data["error"]
        assert err["file"] == str(path) and err["line"] == row + 1, err
        assert text in err["message"] and err["text"].startswith(f"{path}:{row + 1}: "), err
        errors.append(err)
    assert errors[0] == errors[1]


def test_the_reader_blames_the_first_bad_line(tmp_path, valid):
    bad = with_t(with_t(valid, 9, "x"), 6, "0.07")      # off grid at line 7, text at 10
    path = write(tmp_path, "two.csv", bad)
    with pytest.raises(ValueError, match=r"two.csv:7: column t = 0.07: .*off the time grid"):
        read_csv(path)
    for chunk in (1, 2, 5):                           # whatever the chunks
        with pytest.raises(ValueError, match=r"two.csv:7: "):
            for _ in iter_csv(path, ("t",), chunk):
                pass
    crlf = write(tmp_path, "crlf.csv", "\r\n".join(valid) + "\r\n")
    blank = write(tmp_path, "blank.csv", "\n".join(valid[:4] + [" "] + valid[4:]) + "\n")
    bom = write(tmp_path, "bom.csv", b"\xef\xbb\xbf" + "\n".join(valid).encode())
    ref = read_csv(write(tmp_path, "ok.csv", valid))
    for path in (crlf, blank, bom):
        got = read_csv(path)
        assert list(got) == list(ref) and all(np.array_equal(got[c], ref[c]) for c in ref)
    lone_cr = write(tmp_path, "cr.csv", "\n".join(valid).replace("\n", "\r", 3))
    with pytest.raises(ValueError, match=r"cr.csv:1: control character \\r"):
        read_csv(lone_cr)


def test_windows_cover_every_row_once_with_context():
    data = np.arange(23.0)[:, None]
    chunks = [(data[i:i + 4], np.arange(i, min(i + 4, 23))) for i in range(0, 23, 4)]
    kept, seen_last = [], 0
    for buf, lines, keep, last in windows(chunks, 3):
        rows = buf[keep, 0]
        kept += rows.tolist()
        lo, hi = keep.start, keep.stop
        assert lo >= min(3, rows[0]) and len(buf) - hi >= (0 if last else 3)
        assert np.array_equal(lines, buf[:, 0].astype(int))
        seen_last += last
    assert kept == list(range(23)) and seen_last == 1


def test_check_gives_the_same_verdict_in_any_chunk_size(tmp_path):
    robot = load_problem("problems/p2p_single_sec7.yaml").robot
    csv = tmp_path / "p.csv"
    assert run("plan", "problems/p2p_single_sec7.yaml", "-o", csv, "-q", "--no-simulate") \
        .exit_code == 0
    lines = csv.read_text().splitlines()
    header = lines[0].split(",")
    rows = [r.split(",") for r in lines]
    k, row = header.index("omega_34"), len(rows) // 3
    rows[row][k] = repr(float(rows[row][k]) + 0.05)
    bad = write(tmp_path, "bad.csv", [",".join(r) for r in rows])
    verdicts = []
    for path in (csv, bad):
        whole = check_csv(robot, path, simulate=False, chunk_rows=10 ** 6)
        verdicts.append(whole.disagreements)
        for chunk in (37, 500):
            part = check_csv(robot, path, simulate=False, chunk_rows=chunk)
            assert part.disagreements == whole.disagreements
            a, b = part.report.to_dict(), whole.report.to_dict()
            assert a["samples"] == b["samples"] == len(lines) - 1
            for name, c in a["constraints"].items():
                w = b["constraints"][name]
                assert (c["where"], c["index"], c["satisfied"]) == \
                       (w["where"], w["index"], w["satisfied"])
                assert c["margin"] == pytest.approx(w["margin"], rel=1e-9, abs=1e-12)
    assert verdicts[0] == [] and len(verdicts[1]) == 1
    assert verdicts[1][0].startswith("omega (drum) vs cable lengths: off by 0.05")


def _read_peak(path, chunk_rows):
    """(rows, sum of x, peak bytes traced) of reading ``path`` chunk by chunk."""
    tracemalloc.start()
    reader = iter_csv(path, ("t",), chunk_rows)
    assert next(reader) == ["t", "x"]
    total, s = 0, 0.0
    for data, _lines in reader:
        total += len(data)
        s += data[:, 1].sum()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return total, s, peak


@pytest.mark.slow
def test_the_chunked_reader_runs_in_flat_memory(tmp_path):
    n, small_n = 400_000, 40_000
    big, small = tmp_path / "big.csv", tmp_path / "small.csv"
    with open(big, "w") as fh, open(small, "w") as fs:
        fh.write("t,x\n")
        fs.write("t,x\n")
        for k in range(0, n, small_n):
            text = "".join(f"{j / 1000.0!r},{j % 7}\n" for j in range(k, k + small_n))
            fh.write(text)
            if k == 0:
                fs.write(text)
    rows, s, peak = _read_peak(big, 4000)
    assert rows == n and s == sum(j % 7 for j in range(n))
    rows, _, peak_small = _read_peak(small, 4000)
    assert rows == small_n
    full = n * 2 * 8                              # bytes of the two columns, whole
    assert peak < full / 4, (peak, full)
    assert peak < 1.5 * peak_small, (peak, peak_small)   # ten times the rows, flat


# ------------------------------------------------------------------ property test
_MUTATIONS = ("drop", "duplicate", "swap", "cell", "bytes", "truncate")


def _mutate(lines, data):
    """A mutated copy of ``lines`` (bytes): rows dropped, duplicated, swapped,
    cells corrupted, bytes inserted, the file cut short."""
    out = [line.encode() for line in lines]
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        kind = data.draw(st.sampled_from(_MUTATIONS), label="kind")
        i = data.draw(st.integers(0, len(out) - 1), label="row")
        if kind == "drop" and len(out) > 1:
            del out[i]
        elif kind == "duplicate":
            out.insert(i, out[i])
        elif kind == "swap":
            j = data.draw(st.integers(0, len(out) - 1), label="other")
            out[i], out[j] = out[j], out[i]
        elif kind == "cell":
            fields = out[i].split(b",")
            c = data.draw(st.integers(0, len(fields) - 1), label="column")
            fields[c] = data.draw(st.sampled_from(
                [b"", b"nan", b"inf", b"-inf", b"1e400", b"-1e400", b"abc", b"1,2", b"0x10",
                 b"1e-400", b"  ", b"\"1\"", b"1.5.5", b"0", b"-0", b"1e308"]), label="cell")
            out[i] = b",".join(fields)
        elif kind == "bytes":
            junk = data.draw(st.binary(min_size=1, max_size=4), label="bytes")
            at = data.draw(st.integers(0, len(out[i])), label="at")
            out[i] = out[i][:at] + junk + out[i][at:]
        elif kind == "truncate":
            text = b"\n".join(out)
            out = text[:data.draw(st.integers(0, len(text)), label="cut")].split(b"\n")
    return b"\n".join(out) + data.draw(st.sampled_from([b"\n", b"", b"\r\n"]), label="end")


@pytest.fixture
def cached_problem(monkeypatch):
    """load_problem remembers its result: the problem file is not under
    test here, and parsing it would take most of each case's time."""
    import functools
    import planner.problem.problem
    monkeypatch.setattr(planner.problem.problem, "load_problem",
                        functools.lru_cache(maxsize=4)(planner.problem.problem.load_problem))


@settings(max_examples=600, derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(data=st.data())
def test_mutated_csvs_hold_the_contract(tmp_path_factory, valid, cached_problem, data):
    folder = tmp_path_factory.mktemp("m")
    path = folder / "m.csv"
    path.write_bytes(_mutate(valid, data))
    before = sorted(os.listdir(folder))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        results = [run("check", PROBLEM, path, "--no-simulate"),
                   run("simulate", PROBLEM, path)]
    assert not caught, [str(w.message) for w in caught]     # no numpy warning printed
    codes = []
    for res in results:
        assert res.exit_code in (0, 1, 2), (res.exit_code, res.output, res.exception)
        assert not isinstance(res.exception, Exception) or isinstance(res.exception, SystemExit)
        assert "Traceback" not in res.output + res.stderr
        if res.exit_code == 2:
            err = res.stderr.splitlines()
            assert len(err) == 1 and err[0].startswith("planner: "), res.stderr
        codes.append(res.exit_code)
    parse = [read_ok(path)]
    if not parse[0]:                      # a file the reader refuses: both say exit 2
        assert codes == [2, 2], (codes, [r.stderr for r in results])
        assert results[0].stderr == results[1].stderr
    assert sorted(os.listdir(folder)) == before


def read_ok(path) -> bool:
    try:
        read_columns(path, ("t",))
        return True
    except ValueError:
        return False


def test_far_off_values_are_judged_not_refused(tmp_path, valid):
    # A well-formed file with accelerations of 1e308: the columns disagree
    # and the verifier rejects the motion (exit 1), without a numpy warning.
    rows = [line.split(",") for line in valid]
    rows[5][7], rows[6][7] = "1e308", "-1e308"               # ax
    path = write(tmp_path, "huge.csv", [",".join(r) for r in rows])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = run("check", PROBLEM, path)
    assert not caught, [str(w.message) for w in caught]
    assert res.exit_code == 1 and f"{path}: rejected" in res.stderr
    assert "column mismatch: tensions vs position and acceleration" in res.stderr
    assert "tension: VIOLATED" in res.stderr
