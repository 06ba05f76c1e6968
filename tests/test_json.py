"""The --json output (docs/json.md): schema 2, the same head keys for every
command, errors as objects, for a success and a failure of each command; a
plan's ``details`` and ``simulation`` made from the typed records of
planner.feasibility.stats, with a unit on every dimensional key."""

import dataclasses
import json
import os
import re
import signal
from pathlib import Path

import pytest
from click.testing import CliRunner

from planner.export.export import SIDECAR_FORMAT
from planner.feasibility import stats

from planner.cli import JSON_SCHEMA, Interrupts, Output, main
from planner.errors import InputError, plain_value

QUICK = "problems/p2p_single_sec7.yaml"        # ~3 s to plan
ERROR_KEYS = {"file", "line", "key", "value", "message", "text"}


def run(*args):
    res = CliRunner().invoke(main, [str(a) for a in args])
    return res, json.loads(res.stdout)


def head(data, command, code, files=("problem",)):
    """The keys every output starts with, in order; ``error`` last."""
    keys = list(data)
    assert keys[:3 + len(files)] == ["schema", "command", "exit", *files]
    assert data["schema"] == JSON_SCHEMA == 2 and data["command"] == command
    assert data["exit"] == code and keys[-1] == "error"
    for name in files:
        assert name in data, name
    if code == 0:
        assert data["error"] is None
    else:
        assert set(data["error"]) == ERROR_KEYS and data["error"]["message"]


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    csv = tmp_path_factory.mktemp("json") / "q.csv"
    res, data = run("plan", QUICK, "-o", csv, "--json")
    assert res.exit_code == 0, res.output
    return csv, data


def test_validate(tmp_path):
    res, data = run("validate", QUICK, "--json")
    head(data, "validate", 0)
    assert data["problem"] == QUICK and data["valid"] is True
    bad = tmp_path / "bad.yaml"
    bad.write_text(open(QUICK).read().replace("mass: 2.0", "mass: -2.0", 1))
    res, data = run("validate", bad, "--json")
    assert res.exit_code == 2
    head(data, "validate", 2)
    err = data["error"]
    assert err["file"] == str(bad) and err["key"] == "robot.mass" and err["value"] == -2.0
    assert isinstance(err["line"], int) and err["line"] > 0
    assert res.stderr == f"planner: {err['text']}\n"
    assert err["text"].startswith(f"{bad}:{err['line']}: robot.mass = -2.0: ")


def test_workspace(tmp_path):
    res, data = run("workspace", QUICK, "--json")
    head(data, "workspace", 0, ("problem", "plot"))
    assert data["plot"] is None and data["special"] is True
    res, data = run("workspace", QUICK, "--plot", tmp_path, "--json")
    head(data, "workspace", 2, ("problem", "plot"))
    assert data["error"]["key"] == "--plot" and data["error"]["value"] == str(tmp_path)
    assert data["plot"] is None


def test_plan(planned, tmp_path):
    csv, data = planned
    head(data, "plan", 0, ("problem", "csv", "plot"))
    assert data["problem"] == QUICK and data["csv"] == str(csv)
    assert data["sidecar"] == f"{csv}.json" and data["success"] is True
    details = data["details"]
    assert list(details) == names(stats.PlanDetails)
    assert list(details["solve"]) == names(stats.SolveStats)
    assert details["solve"]["solves"] and details["solve"]["ipopt_iterations"] > 0
    assert all(list(s) == names(stats.SolveRecord) for s in details["solve"]["solves"])
    assert list(details["motion"]) == names(stats.PointToPointStats)
    assert details["motion"]["type"] == "point-to-point" and details["motion"]["mirrored"]
    assert list(details["smoothing"]) == names(stats.SmoothingStats)
    assert details["smoothing"]["width_s"] > 0 and details["lead_in_s"] is None
    gate = details["simulation"]
    assert list(gate) == names(stats.GateSummary) and gate["ok"] is True
    assert list(gate["min_tension"]) == ["value_N", "cable", "time_s"]
    assert list(gate["max_tracking_error"]) == ["value_m", "time_s"]
    assert gate["scenarios"] and all(list(c) == names(stats.ScenarioSummary)
                                     for c in gate["scenarios"])
    # the exporter's gate: the same record and its message, as in the sidecar
    assert list(data["simulation"]) == names(stats.GateSummary) + ["message"]
    side = json.loads(Path(f"{csv}.json").read_text())
    assert side["format"] == SIDECAR_FORMAT == "planner-winch-csv/2"
    assert side["simulation"] == data["simulation"]
    assert_units(details)
    res, data = run("plan", QUICK, "-o", QUICK, "--json")
    head(data, "plan", 2, ("problem", "csv", "plot"))
    assert data["error"]["key"] == "--output" and data["error"]["value"] == QUICK
    assert data["csv"] is None


def names(record) -> list:
    """The keys of a record's JSON object: its fields, in order."""
    return [f.name for f in dataclasses.fields(record)]


#: Keys of a plan's details whose number has no unit: counts, ratios, flags.
DIMENSIONLESS = {"ipopt_iterations", "iterations", "nodes_per_segment", "constraint_count",
                 "samples_per_interval", "cable", "slack_events", "low_tension_events",
                 "damping", "damping_range", "damping_feedforward", "winch_fraction",
                 "smoothing_factor", "slowdown", "backoff_fraction", "waypoints", "tries",
                 "swing_cycles", "final_iterations"}
UNITS = ("_s", "_m", "_N", "_rad_s", "_deg")


def assert_units(obj, path=""):
    """Every number of ``obj`` is under a key that names its unit, or is a
    count or ratio of :data:`DIMENSIONLESS` (issue 26: one unit convention)."""
    if isinstance(obj, dict):
        for key, value in obj.items():
            if isinstance(value, (int, float)) and not isinstance(value, bool) \
                    or isinstance(value, list) and value and isinstance(value[0], (int, float)):
                assert key.endswith(UNITS) or key in DIMENSIONLESS, f"{path}{key}"
            assert_units(value, f"{path}{key}.")
    elif isinstance(obj, list):
        for value in obj:
            assert_units(value, path)


def test_plan_infeasible(tmp_path):
    """Exit 1: the error object carries the message; the plan's keys stay."""
    text = open("problems/circle_sec7.yaml").read().replace("frequency: natural ",
                                                            "frequency: 4.0     ")
    fast = tmp_path / "fast.yaml"
    fast.write_text(text)
    res, data = run("plan", fast, "-o", tmp_path / "f.csv", "--json")
    assert res.exit_code == 1
    head(data, "plan", 1, ("problem", "csv", "plot"))
    assert data["success"] is False and "band" in data["error"]["message"]
    motion = data["details"]["motion"]
    assert list(motion) == names(stats.PeriodicStats) and motion["type"] == "periodic"
    assert motion["frequency_rad_s"] == 4.0 and len(motion["band_rad_s"]) == 2
    assert data["details"]["simulation"] is None and data["details"]["solve"]["solves"] == []
    assert_units(data["details"])
    assert data["error"]["key"] is None and data["csv"] is None


def test_check(planned, tmp_path):
    csv, _ = planned
    res, data = run("check", QUICK, csv, "--no-simulate", "--json")
    head(data, "check", 0, ("problem", "csv"))
    assert data["csv"] == str(csv) and data["consistent"] is True
    res, data = run("check", QUICK, csv, "--json")
    head(data, "check", 0, ("problem", "csv"))
    assert list(data["simulation"]) == names(stats.GateSummary) and data["simulation"]["ok"]
    res, data = run("check", QUICK, tmp_path / "none.csv", "--json")
    head(data, "check", 2, ("problem", "csv"))
    assert data["csv"] == str(tmp_path / "none.csv")


def test_simulate(planned):
    csv, _ = planned
    res, data = run("simulate", QUICK, csv, "--json")
    head(data, "simulate", 0, ("problem", "csv", "plot"))
    assert data["ok"] is True
    res, data = run("simulate", QUICK, csv, "--com-offset", "0.01,0", "--json")
    head(data, "simulate", 2, ("problem", "csv", "plot"))
    assert data["error"]["key"] == "--com-offset" and data["error"]["value"] == "0.01,0"


def test_certify(planned, tmp_path):
    """Errors only: the success (a Dask cluster, ~20 s) is parsed in
    tests/test_robust.py."""
    csv, _ = planned
    res, data = run("certify", QUICK, tmp_path / "none.csv", "--json")
    assert res.exit_code == 2
    head(data, "certify", 2, ("problem", "csv", "plot"))
    assert data["csv"] == str(tmp_path / "none.csv") and str(tmp_path) in data["error"]["text"]
    # A usage error (click's own, exit 2) is an error object too.
    res, data = run("certify", QUICK, csv, "--runs", "0", "--json")
    assert res.exit_code == 2
    head(data, "certify", 2, ("problem", "csv", "plot"))
    assert data["error"]["key"] == "--runs" and "range" in data["error"]["message"]
    assert data["problem"] is None            # not read: the arguments did not parse


def test_unknown_option_and_missing_argument():
    res, data = run("workspace", QUICK, "--bogus", "--json")
    head(data, "workspace", 2, ("problem", "plot"))
    assert data["error"]["key"] == "--bogus"
    res, data = run("check", QUICK, "--json")
    head(data, "check", 2, ("problem", "csv"))
    assert data["error"]["key"] == "CSV"


def test_interrupt_prints_the_error_object(monkeypatch, capsys):
    exits = []
    monkeypatch.setattr(os, "_exit", lambda code: exits.append(code))
    out = Output(False, True, {"schema": 2, "command": "plan", "exit": None, "problem": "p"})
    with Interrupts(out) as interrupts:
        interrupts._handle(signal.SIGTERM, None)
    data = json.loads(capsys.readouterr().out)
    assert exits == [130] and data["exit"] == 130 and data["problem"] == "p"
    assert data["error"]["message"] == "interrupted (SIGTERM): nothing written"


def test_error_values_are_json():
    assert plain_value([1, 2.5, "a", None, True]) == [1, 2.5, "a", None, True]
    assert plain_value(float("nan")) == "nan" and plain_value(10 ** 400).endswith("...")
    assert plain_value({"a": 1}) == "{'a': 1}" and len(plain_value("x" * 5000)) == 1000
    err = InputError(("robot", "cables", 2), "is bad", [0.0, 1e308], file="f.yaml", line=3)
    assert err.to_dict() == {"file": "f.yaml", "line": 3, "key": "robot.cables[2]",
                             "value": [0.0, 1e308], "message": "is bad",
                             "text": "f.yaml:3: robot.cables[2] = [0.0, 1e+308]: is bad"}
    assert InputError((), "no key").to_dict()["key"] is None


def test_the_docs_show_every_command_in_schema_2():
    """docs/json.md: each example parses, has the head keys of its command
    in order, and every command with --json has a success and an error."""
    text = (Path(__file__).resolve().parent.parent / "docs" / "json.md").read_text()
    files = {"validate": ("problem",), "workspace": ("problem", "plot"),
             "plan": ("problem", "csv", "plot"), "check": ("problem", "csv"),
             "simulate": ("problem", "csv", "plot"), "certify": ("problem", "csv", "plot"),
             "export": ("problem", "csv")}
    seen = set()
    for block in re.findall(r"```json\n(.*?)```", text, flags=re.S):
        data = json.loads(block)
        head(data, data["command"], data["exit"], files[data["command"]])
        seen.add((data["command"], data["exit"] == 0))
    assert seen == {(c, ok) for c in files for ok in (True, False)}
    res = CliRunner().invoke(main, ["validate", "--help"])
    assert "--json" in res.output and "docs/json.md" in res.output


def test_the_docs_name_every_key_of_a_plans_details():
    """docs/json.md's section on a plan's details names each field of each
    record that makes ``details`` and ``simulation``."""
    text = (Path(__file__).resolve().parent.parent / "docs" / "json.md").read_text()
    section = text.split("## A plan's details", 1)[1].split("## Examples", 1)[0]
    for name in dir(stats):
        record = getattr(stats, name)
        if isinstance(record, type) and dataclasses.is_dataclass(record):
            for f in dataclasses.fields(record):
                assert f"`{f.name}`" in section, (name, f.name)


def test_non_finite_numbers_are_null_and_named():
    """Issue 25: certify printed NaN and check -Infinity, which is not JSON."""
    import numpy as np
    text = Output(False, True).json_text(1, {"worst": {"max_tilt_deg": float("nan"),
                                                       "min": np.float64(-np.inf)},
                                             "margins": [1.0, float("inf")]}, None)
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in the output"))
    assert data["worst"] == {"max_tilt_deg": None, "min": None} and data["margins"] == [1.0, None]
    assert data["non_finite"]["keys"] == ["worst.max_tilt_deg", "worst.min", "margins.1"]
    assert data["non_finite"]["count"] == 3 and list(data)[-1] == "error"


def test_check_of_a_huge_cell_gives_strict_json(planned, tmp_path):
    csv, _ = planned
    lines = Path(csv).read_text().splitlines()
    names = lines[0].split(",")
    cells = lines[5].split(",")
    cells[names.index("x")] = "1e308"
    lines[5] = ",".join(cells)
    bad = tmp_path / "huge.csv"
    bad.write_text("\n".join(lines) + "\n")
    res = CliRunner().invoke(main, ["check", QUICK, str(bad), "--no-simulate", "--json"])
    data = json.loads(res.stdout, parse_constant=lambda c: pytest.fail(f"{c} in the output"))
    assert data["exit"] == 1 and "margins.tension" in " ".join(data["non_finite"]["keys"]) \
        or data["non_finite"]["count"] > 0


def test_a_zero_dimensional_array_and_an_error_value_are_strict_too():
    import numpy as np
    text = Output(False, True).json_text(2, {"x": np.array(1.5), "y": np.array(np.nan)},
                                         {"value": float("inf"), "message": "m"})
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"{c} in the output"))
    assert data["x"] == 1.5 and data["y"] is None and data["error"]["value"] is None
    assert data["non_finite"]["keys"] == ["y", "error.value"] and list(data)[-1] == "error"
