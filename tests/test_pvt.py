"""``planner export --format pvt|csv`` (issue 28): the PVT table's cubic
playback against the CSV at every row (a Hermite evaluated here, apart from
the library's), its size, the elastic gate on its playback, the bad input
that writes nothing, the motor side and the byte-for-byte CSV copy."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from planner.cli import main
from planner.export.export import read_csv
from planner.export.formats import FORMATS, exporter
from planner.export.pvt import fit_pvt, pvt_playback, pvt_rows
from planner.errors import InputError
from planner.problem.problem import load_problem

QUICK = "problems/p2p_single_sec7.yaml"        # ~3 s to plan
PAIRS = ("12", "34", "56")


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def planned(quick_csv):
    """The CSV ``planner plan`` writes for QUICK (planned once for the run:
    conftest), a copy of this module's, and its columns."""
    return quick_csv, read_csv(quick_csv)


@pytest.fixture(scope="module")
def exported(planned, tmp_path_factory):
    csv, _ = planned
    out = tmp_path_factory.mktemp("pvt_out") / "q.pvt.csv"
    res = run("export", QUICK, csv, "--format", "pvt", "-o", out, "--json")
    assert res.exit_code == 0, res.output
    return out, json.loads(res.stdout)


def read_table(path):
    lines = Path(path).read_text().splitlines()
    data = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    return lines[0].split(","), data


def hermite_by_hand(tk, yk, mk, t):
    """The cubic Hermite of each segment, one row at a time (not vectorised)."""
    out = np.empty(len(t))
    for n, tt in enumerate(t):
        k = min(max(int(np.searchsorted(tk, tt, side="right")) - 1, 0), len(tk) - 2)
        h = tk[k + 1] - tk[k]
        s = (tt - tk[k]) / h
        out[n] = ((2 * s**3 - 3 * s**2 + 1) * yk[k] + (s**3 - 2 * s**2 + s) * h * mk[k]
                  + (-2 * s**3 + 3 * s**2) * yk[k + 1] + (s**3 - s**2) * h * mk[k + 1])
    return out


def test_the_written_table_plays_every_row_within_the_tolerance(planned, exported):
    csv, cols = planned
    out, data = exported
    names, table = read_table(out)
    assert names == ["t", "theta_12", "omega_12", "theta_34", "omega_34", "theta_56",
                     "omega_56"]
    tk = table[:, 0]
    assert tk[0] == 0.0 and tk[-1] == cols["t"][-1] and np.all(np.diff(tk) > 0)
    assert np.all(np.isin(tk, cols["t"]))                  # knots are rows of the CSV
    worst = 0.0
    for k, pair in enumerate(PAIRS):
        played = hermite_by_hand(tk, table[:, 1 + 2 * k], table[:, 2 + 2 * k], cols["t"])
        worst = max(worst, float(np.max(np.abs(played - cols[f"theta_{pair}"]))))
    assert worst <= data["tolerance_rad"] == 1e-5
    assert worst <= data["fitted_tolerance_rad"]
    assert math.isclose(worst, data["max_error_rad"], rel_tol=1e-6, abs_tol=1e-12)
    assert data["points"] == len(tk) and data["rows"] == len(cols["t"])
    assert data["points"] <= data["rows"] / 10             # the goal
    side = json.loads(Path(str(out) + ".json").read_text())
    assert side["format"] == "planner-pvt/1" and side["points"] == len(tk)
    assert side["simulation"]["ok"] is True and side["simulation"]["playback"] == "cubic"


def test_a_tighter_tolerance_uses_more_points_and_the_playback_is_the_hermite(planned):
    _, cols = planned
    loose, tight = fit_pvt(cols, 1e-4), fit_pvt(cols, 1e-6)
    assert tight.points > loose.points > 2
    assert loose.max_error <= 1e-4 and tight.max_error <= 1e-6
    theta, omega, acc = pvt_playback(tight.times, tight.angles, tight.speeds, cols["t"],
                                     accelerations=True)
    by_hand = hermite_by_hand(tight.times, tight.angles[:, 1], tight.speeds[:, 1], cols["t"])
    assert np.allclose(theta[:, 1], by_hand, rtol=0, atol=1e-12)
    # the speed and acceleration are the angle's derivatives (centred differences)
    h = 1e-6
    mid = 0.5 * (tight.times[3] + tight.times[4])
    up, dn = (pvt_playback(tight.times, tight.angles, tight.speeds, [mid + d])[0] for d in (h, -h))
    at = pvt_playback(tight.times, tight.angles, tight.speeds, [mid], accelerations=True)
    assert np.allclose(at[1], (up - dn) / (2 * h), atol=1e-5)
    assert np.allclose(at[2], (at[1] - pvt_playback(tight.times, tight.angles, tight.speeds,
                                                    [mid - h])[1]) / h, rtol=1e-3, atol=1e-3)
    assert np.all(np.isfinite(acc))
    with pytest.raises(ValueError, match="within the table"):
        pvt_playback(tight.times, tight.angles, tight.speeds, [tight.times[-1] + 1.0])
    rows = pvt_rows(cols, tight)
    assert not any(c.startswith("motor_") for c in rows)
    assert np.array_equal(rows["x"], cols["x"])            # the plan is the reference
    assert np.max(np.abs(rows["theta_12"] - cols["theta_12"])) <= 1e-6


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), float("inf"), "x"])
def test_the_library_refuses_a_bad_tolerance(planned, bad):
    _, cols = planned
    with pytest.raises(ValueError, match="tolerance"):
        fit_pvt(cols, bad)


def test_the_registry_names_the_valid_formats():
    assert set(FORMATS) == {"csv", "pvt", "ros2-mcap", "ros2-bag"}
    with pytest.raises(InputError, match="one of csv, pvt, ros2-bag, ros2-mcap"):
        exporter("mcap")


@pytest.mark.parametrize("args", [
    ("--format", "nope"), ("--format", "pvt", "--tolerance", "0"),
    ("--format", "pvt", "--tolerance", "-1"), ("--format", "pvt", "--tolerance", "nan"),
    ("--format", "pvt", "--tolerance", "inf"), ("--format", "csv", "--side", "motor")])
def test_bad_input_is_exit_2_one_line_nothing_written(planned, tmp_path, args):
    csv, _ = planned
    out = tmp_path / "new" / "x.csv"
    res = run("export", QUICK, csv, *args, "-o", out)
    assert res.exit_code == 2, res.output
    assert res.stderr.startswith("planner: ") and res.stderr.count("\n") == 1
    assert not out.parent.exists()


@pytest.mark.parametrize("onto", ["csv", "sidecar", "problem"])
def test_an_output_onto_an_input_is_exit_2(planned, onto):
    csv, _ = planned
    target = {"csv": csv, "sidecar": str(csv) + ".json", "problem": QUICK}[onto]
    before = Path(target).read_bytes()
    res = run("export", QUICK, csv, "--format", "pvt", "-o", target)
    assert res.exit_code == 2 and res.stderr.count("\n") == 1, res.output
    assert "it would be overwritten" in res.stderr
    assert Path(target).read_bytes() == before


def test_a_table_that_does_not_hold_is_exit_1_nothing_written(planned, tmp_path):
    csv, _ = planned
    out = tmp_path / "loose.csv"
    res = run("export", QUICK, csv, "--format", "pvt", "--tolerance", "0.1", "-o", out, "--json")
    assert res.exit_code == 1, res.output
    assert "does not hold on elastic cables, not written" in res.stderr
    data = json.loads(res.stdout)
    assert data["output"] is None and data["fits"] == 4 and data["points"] < 40
    assert list(tmp_path.iterdir()) == []


def test_the_motor_side_is_the_gear_ratio_times_the_drum(planned, exported, tmp_path):
    csv, cols = planned
    drum_out, _ = exported
    out = tmp_path / "m.csv"
    res = run("export", QUICK, csv, "--format", "pvt", "--side", "motor", "-o", out, "-q")
    assert res.exit_code == 0, res.output
    names, motor = read_table(out)
    assert names == ["t", "motor_angle_12", "motor_speed_12", "motor_angle_34",
                     "motor_speed_34", "motor_angle_56", "motor_speed_56"]
    g = load_problem(QUICK).robot.winch.gear_ratio
    assert g != 1
    _, drum = read_table(drum_out)
    assert np.array_equal(motor[:, 0], drum[:, 0])
    assert np.allclose(motor[:, 1:], g * drum[:, 1:], rtol=1e-11, atol=1e-12)
    # against the CSV's own motor columns at the knots
    rows = np.searchsorted(cols["t"], motor[:, 0])
    assert np.allclose(motor[:, 1], cols["motor_angle_12"][rows], rtol=1e-11, atol=1e-12)
    assert np.allclose(motor[:, 2], cols["motor_speed_12"][rows], rtol=1e-11, atol=1e-12)


def test_the_csv_format_copies_the_bytes(planned, tmp_path):
    csv, _ = planned
    out = tmp_path / "copy.csv"
    res = run("export", QUICK, csv, "--format", "csv", "-o", out, "--json")
    assert res.exit_code == 0, res.output
    assert out.read_bytes() == Path(csv).read_bytes()
    side = json.loads(Path(str(out) + ".json").read_text())
    orig = json.loads(Path(str(csv) + ".json").read_text())
    assert side["csv"] == "copy.csv" and {**side, "csv": orig["csv"]} == orig


def test_a_csv_of_another_robot_is_exit_2(planned, tmp_path):
    csv, _ = planned
    out = tmp_path / "x.csv"
    res = run("export", "problems/p2p_general.yaml", csv, "--format", "pvt", "-o", out)
    assert res.exit_code == 2 and res.stderr.count("\n") == 1, res.output
    assert "does not match the problem" in res.stderr and not out.exists()
