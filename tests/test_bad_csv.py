"""``simulate``, ``check`` and ``certify`` on CSVs whose winch columns
disagree with their positions: one line naming the file, the line, the
column and what is wrong (exit 2), never a traceback; ``--json`` lists at
most the first 100 slack events and counts them all."""

import csv
import json

import pytest
from click.testing import CliRunner

import planner
from planner.cli import main
from planner.export.export import csv_columns
from planner.simulate.outcome import SUMMARY_SLACK_EVENTS
from planner.solve import solve

PATH = "problems/path_two_turns_sec7.yaml"
SEC7 = "problems/p2p_single_sec7.yaml"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def write(path, cols):
    names = list(cols)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for k in range(len(cols["t"])):
            w.writerow([repr(float(cols[n][k])) for n in names])
    return path


@pytest.fixture(scope="module")
def rows():
    prob = planner.load_problem(PATH)
    res = solve(prob, simulate=False)
    return csv_columns(prob.robot, res.trajectory.sample(prob.output.rate))


@pytest.mark.parametrize("column, row, offset, words", [
    ("theta_12", 500, 0.5, "it commands pair 12 a length of"),
    ("theta_56", 1200, -0.05, "it commands pair 56 a length of"),
    ("rho_34", 300, 0.01, "planned for another robot")])
def test_columns_that_disagree_get_one_line_naming_the_row(tmp_path, rows, column, row,
                                                           offset, words):
    cols = {k: v.copy() for k, v in rows.items()}
    cols[column][row] += offset
    path = write(tmp_path / "bad.csv", cols)
    for command in ("simulate", "certify"):
        extra = ("--runs", "2") if command == "certify" else ()
        res = run(command, PATH, path, *extra)
        lines = [ln for ln in res.output.splitlines() if ln.strip() and "INFO" not in ln]
        assert res.exit_code == 2, res.output
        assert len(lines) == 1 and "Traceback" not in res.output, res.output
        assert "bad.csv" in lines[0] and column in lines[0] and words in lines[0]
        assert f"row {row} " in lines[0]
    res = run("simulate", PATH, path, "--json")
    error = json.loads(res.stdout)["error"]
    assert error["line"] == row + 2 and error["key"] == column     # the header is line 1


def test_json_lists_the_first_hundred_slack_events_and_counts_them_all(tmp_path, quick_rigid):
    prob = planner.load_problem(SEC7)
    # the plan before its back-off, on undamped cables behind a 10 ms winch
    # lag: hundreds of slack events (377 measured); solve(prob, simulate=False)
    res = quick_rigid
    path = write(tmp_path / "p.csv", csv_columns(prob.robot, res.trajectory.sample(1000.0)))
    out = run("simulate", SEC7, path, "--damping", "0", "--lag", "0.01", "--json")
    assert out.exit_code == 1
    payload = json.loads(out.stdout)
    events = payload["result"]["slack_events"] if "result" in payload else payload["slack_events"]
    count = payload.get("result", payload)["slack_event_count"]
    assert len(events) == SUMMARY_SLACK_EVENTS < count
