"""The planner command: exit codes, files written or not, every example planned."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from conftest import PROBLEMS
from planner.cli import main
from planner.export.export import read_csv
from planner.problem.problem import load_problem
from planner.robot.elastic import winch_lead
from planner.simulate import Case, simulate_cases



def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def edited_problem(tmp_path, name, old, new, problem="problems/circle_sec7.yaml"):
    """A problem file (default problems/circle_sec7.yaml) with ``old``
    replaced by ``new``, written to tmp_path/name."""
    text = Path(problem).read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


#: 4 rad/s instead of the special frequency: outside the feasible band (2.40..3.22 rad/s).
FAST = ("frequency: natural ", "frequency: 4.0     ")


#: The durations (s) of the point-to-point examples planned before the
#: damping range (f4c7a6c, the nominal gate only), which the issue's price
#: is measured against: at most 1.10 times, and the uncertain swing at most
#: 1.20 times the nominal plan of its robot (p2p_single_sec7's).
NOMINAL_ONLY = {"p2p_backswing_sec7": (2.509, 1.10), "p2p_general": (3.272, 1.10),
                "p2p_single_sec7": (2.383, 1.10), "p2p_tour_sec7": (5.931, 1.10),
                "p2p_single_sec7_uncertain": (2.383, 1.20)}


@pytest.mark.slow
def test_the_damping_range_costs_each_example_at_most_its_price(every_plan):
    """Every point-to-point example, planned to hold over the default
    damping range (its targets holding the smoothed motion), is at most
    1.10 times as long as its plan before the range (the uncertain swing
    1.20 times the nominal swing)."""
    folder, planned = every_plan
    assert {p.stem for p in PROBLEMS if p.stem.startswith("p2p")} == set(NOMINAL_ONLY)
    for name, (before, price) in NOMINAL_ONLY.items():
        side = json.loads((folder / (name + ".csv.json")).read_text())
        assert side["duration"] <= price * before, (name, side["duration"], before)


@pytest.mark.slow
def test_every_problem_file_plans_exports_and_checks(every_plan):
    folder, planned = every_plan
    for problem in PROBLEMS:
        csv = folder / (problem.stem + ".csv")
        assert planned[problem].returncode == 0, (problem, planned[problem].stderr)
        assert csv.exists() and Path(str(csv) + ".json").exists()
        side = json.loads(Path(str(csv) + ".json").read_text())
        assert side["verification"]["feasible"] is True
        # It holds on the elastic robot too (the gate of plan).
        sim = side["simulation"]
        tau_min = side["robot"]["limits"]["tension"][0]
        assert sim["ok"] and sim["low_tension_events"] == 0, (problem, sim)
        assert sim["min_tension"]["value_N"] >= 0.5 * tau_min
        assert sim["max_tracking_error"]["value_m"] <= 2e-3
        res = run("check", problem, csv)
        assert res.exit_code == 0, (problem, res.output)
        # ... undamped, as a user plays it, and at every damping ratio of the
        # issue's set, the five runs in one batch of the same simulator
        res = run("simulate", problem, csv, "--damping", 0.0, "--json")
        out = json.loads(res.output)
        assert res.exit_code == 0 and out["ok"], (problem, out["message"])
        robot = load_problem(problem).robot
        dampings = (0.0, 0.01, 0.05, 0.1, 0.2)
        lag = winch_lead(robot) or None      # the lag simulate plays (the command's lead)
        runs = simulate_cases(robot, read_csv(csv),
                              [Case.of(robot, damping=zeta, lag=lag) for zeta in dampings])
        for zeta, sim_run in zip(dampings, runs):
            assert sim_run.ok, (problem, zeta, sim_run.message)
            assert sim_run.min_tension.min() >= 0.5 * tau_min and not sim_run.slack
            assert sim_run.max_error <= 2e-3, (problem, zeta)


@pytest.mark.parametrize("layout", ["sec7", "general"])
@pytest.mark.parametrize("motion", ["periodic", "point-to-point", "path"])
def test_init_prints_a_file_that_validates(tmp_path, layout, motion):
    res = run("init", "--layout", layout, "--motion", motion)
    assert res.exit_code == 0
    path = tmp_path / "p.yaml"
    path.write_text(res.output)
    assert run("validate", path).exit_code == 0


@pytest.mark.parametrize("layout", ["sec7", "general"])
@pytest.mark.parametrize("motion", ["periodic", "point-to-point", "path"])
def test_init_plans_as_it_is(tmp_path, layout, motion):
    path = tmp_path / "p.yaml"
    path.write_text(run("init", "--layout", layout, "--motion", motion).output)
    res = run("plan", path, "-o", tmp_path / "p.csv", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["success"] is True
    # proven over the default damping range, every run above tau_min / 2
    sim = out["simulation"]
    assert sim["ok"] and sim["damping_range"] == [0.0, 0.2] and sim["playback"] == "cubic"
    lowest = min([c["min_tension"]["value_N"] for c in sim["scenarios"]]
                 + [sim["min_tension"]["value_N"]])
    assert lowest >= sim["tension_threshold_N"] == 0.5 * load_problem(path).robot.limits.tension[0]
    assert sim["max_tracking_error"]["value_m"] <= 2e-3


def test_frequency_outside_band_exits_1_and_writes_nothing(tmp_path):
    path = edited_problem(tmp_path, "fast.yaml", *FAST)
    csv = tmp_path / "fast.csv"
    res = run("plan", path, "-o", csv)
    assert res.exit_code == 1
    assert "feasible band" in res.output and "rad/s" in res.output
    assert not csv.exists() and not Path(str(csv) + ".json").exists()


def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path):
    path = edited_problem(tmp_path, "bad.yaml", "cycles: 3", "cycles: three")
    csv = tmp_path / "bad.csv"
    res = run("plan", path, "-o", csv)
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "motion.cycles = 'three'" in lines[0] and "bad.yaml:" in lines[0]
    assert "Traceback" not in res.output
    assert not csv.exists()


def test_check_catches_columns_that_disagree(tmp_path):
    problem = "problems/circle_sec7.yaml"
    csv = tmp_path / "c.csv"
    assert run("plan", problem, "-o", csv, "-q").exit_code == 0
    lines = csv.read_text().splitlines()
    header = lines[0].split(",")
    for column, delta in (("rho_34", 1e-3), ("vx", 1e-2), ("tau_2", 0.5), ("theta_12", 1e-3)):
        rows = [ln.split(",") for ln in lines]
        k, row = header.index(column), len(rows) // 2
        rows[row][k] = repr(float(rows[row][k]) + delta)
        bad = tmp_path / f"bad_{column}.csv"
        bad.write_text("\n".join(",".join(r) for r in rows) + "\n")
        res = run("check", problem, bad)
        assert res.exit_code == 1, column
        assert "column mismatch" in res.output, (column, res.output)


def test_check_rejects_an_infeasible_csv(tmp_path):
    # A consistent CSV whose motion is too fast: written with --force.
    from planner import load_problem
    from planner.export.export import export_csv
    from planner.motions.transitions import SwingEllipse
    from planner.motions.periodic import Ellipse
    path = edited_problem(tmp_path, "fast.yaml", *FAST)
    prob = load_problem(path)
    swing = SwingEllipse(Ellipse.of([0, 0, -1.2], [0.6, 0, 0], [0, 0.6, 0]), 4.0, 1, 2, 2)
    csv = tmp_path / "fast.csv"
    export_csv(prob.robot, swing, csv, force=True)
    res = run("check", path, csv)
    assert res.exit_code == 1 and "tension: VIOLATED" in res.output


def test_force_writes_an_infeasible_plan_marked_and_exits_1(tmp_path):
    path = edited_problem(tmp_path, "fast.yaml", *FAST)
    res = run("plan", path, "-o", tmp_path / "f.csv", "--force")
    # No trajectory exists for a frequency outside the band: nothing to force.
    assert res.exit_code == 1 and not (tmp_path / "f.csv").exists()


@pytest.mark.parametrize("problem", ["problems/circle_sec7.yaml", "problems/p2p_single_sec7.yaml"])
def test_no_upper_tension_limit_plans_and_writes_strict_json(tmp_path, problem):
    """tension: [1.0, null]: planned, verified and checked; null in the sidecar
    and no Infinity in any JSON written."""
    path = edited_problem(tmp_path, "open.yaml", "tension: [1.0, 150.0]",
                         "tension: [1.0, null]", problem)
    csv = tmp_path / "open.csv"

    def strict(text):
        def refuse(name):
            raise ValueError(f"{name} in JSON")
        return json.loads(text, parse_constant=refuse)

    res = run("plan", path, "-o", csv, "--json")
    assert res.exit_code == 0, res.output
    assert strict(res.output)["exit"] == 0
    side = strict(Path(str(csv) + ".json").read_text())
    assert side["robot"]["limits"]["tension"] == [1.0, None]
    res = run("check", path, csv, "--json")
    assert res.exit_code == 0 and strict(res.output)["exit"] == 0, res.output


def test_workspace_prints_and_plots(tmp_path):
    png = tmp_path / "ws.png"
    res = run("workspace", "problems/circle_sec7.yaml", "--plot", png)
    assert res.exit_code == 0, res.output
    assert "vertical prism" in res.output and png.stat().st_size > 20000
    res = run("workspace", "problems/ellipse_general_tilted.yaml", "--json")
    info = json.loads(res.output)
    assert info["special"] is False and info["sew"]["volume_m3"] > 0


def test_validate_json_and_quiet(tmp_path):
    res = run("validate", "problems/circle_sec7.yaml", "--json")
    assert json.loads(res.output)["valid"] is True
    assert run("validate", "problems/circle_sec7.yaml", "-q").output == ""
    res = run("validate", tmp_path / "missing.yaml", "--json")
    assert res.exit_code == 2


def test_help_has_an_example_for_every_command():
    for command in ("plan", "check", "workspace", "init", "validate", "simulate"):
        res = run(command, "--help")
        assert res.exit_code == 0 and "Example" in res.output, command


def test_plan_csv_rows_at_k_over_rate(tmp_path):
    csv = tmp_path / "c.csv"
    assert run("plan", "problems/circle_sec7.yaml", "-o", csv, "-q").exit_code == 0
    t = read_csv(csv)["t"]
    assert np.array_equal(t, np.arange(len(t)) / 1000.0)


def test_plan_plot_is_written_readable(tmp_path):
    png = tmp_path / "plan.png"
    res = run("plan", "problems/circle_sec7.yaml", "-o", tmp_path / "c.csv", "--plot", png, "-q")
    assert res.exit_code == 0, res.output
    assert png.stat().st_size > 100_000
    assert png.stat().st_mode & 0o044                    # not private to the writer


def test_a_figure_that_fails_half_drawn_leaves_the_old_file(tmp_path):
    from planner.files.targets import write_figure
    png = tmp_path / "plan.png"
    png.write_bytes(b"old")

    def draw(fh):
        fh.write(b"\x89PNG half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_figure(png, draw)
    assert png.read_bytes() == b"old" and sorted(os.listdir(tmp_path)) == ["plan.png"]
    write_figure(png, lambda fh: fh.write(b"new"))
    assert png.read_bytes() == b"new" and sorted(os.listdir(tmp_path)) == ["plan.png"]


def test_simulate_tracks_a_plan_and_rejects_bad_options(tmp_path):
    csv = tmp_path / "c.csv"
    assert run("plan", "problems/circle_sec7.yaml", "-o", csv, "-q").exit_code == 0
    res = run("simulate", "problems/circle_sec7.yaml", csv, "--com-offset", "0.005,0,0", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.output[res.output.index("{"):])
    assert out["ok"] is True and out["max_error"] < 0.01
    res = run("simulate", "problems/circle_sec7.yaml", csv, "--com-offset", "0.01,0")
    assert res.exit_code == 2 and "--com-offset" in res.output
    res = run("simulate", "problems/circle_sec7.yaml", csv, "--lag", "0.01")
    assert res.exit_code == 1 and "left the plan" in res.output


def test_check_enforces_the_export_contract(tmp_path):
    problem = "problems/circle_sec7.yaml"
    csv = tmp_path / "c.csv"
    assert run("plan", problem, "-o", csv, "-q").exit_code == 0
    lines = csv.read_text().splitlines()
    cut = tmp_path / "cut.csv"                       # ends while moving, outside the SEW
    cut.write_text("\n".join(lines[:8001]) + "\n")
    res = run("check", problem, cut)
    assert res.exit_code == 1 and "not at rest" in res.output
    header = lines[0].split(",")
    rows = [ln.split(",") for ln in lines]
    k = header.index("motor_speed_34")
    rows[4000][k] = "0"
    bad = tmp_path / "motor.csv"
    bad.write_text("\n".join(",".join(r) for r in rows) + "\n")
    res = run("check", problem, bad)
    assert res.exit_code == 1 and "motor_speed" in res.output


@pytest.mark.parametrize("target", ["folder", "under_a_file"])
def test_unwritable_targets_are_bad_input_before_planning(tmp_path, target):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "folder").mkdir()
    out = {"folder": tmp_path / "folder", "under_a_file": tmp_path / "afile" / "x.csv"}[target]
    res = run("plan", "problems/circle_sec7.yaml", "-o", out)
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert len([ln for ln in res.output.splitlines() if ln.strip()]) == 1


def test_missing_csv_is_one_line_exit_2(tmp_path):
    res = run("check", "problems/circle_sec7.yaml", tmp_path / "none.csv")
    assert res.exit_code == 2 and "none.csv" in res.output and "Traceback" not in res.output


@pytest.mark.parametrize("args, words", [
    ([], "plan: Missing argument 'PROBLEM'"),
    (["problems/p2p_single_sec7.yaml", "--bogus"], "plan: No such option '--bogus'"),
    (["problems/p2p_single_sec7.yaml", "--plot"], "plan: Option '--plot' requires an argument"),
], ids=["missing", "unknown", "no-value"])
def test_usage_errors_are_one_line(args, words):
    """click prints usage, hint and error on four lines; the contract is one."""
    res = CliRunner().invoke(main, ["plan", *args], prog_name="planner")
    assert res.exit_code == 2
    assert res.stderr.splitlines() == [f"planner: {words} (see planner plan --help)"]


def test_usage_errors_of_the_group_are_one_line_and_no_command_shows_the_help():
    res = CliRunner().invoke(main, ["nothing"], prog_name="planner")
    assert (res.exit_code, res.stderr.splitlines()) == (
        2, ["planner: No such command 'nothing' (see planner --help)"])
    res = CliRunner().invoke(main, ["reach", "problems/p2p_single_sec7.yaml", "--step", "abc"])
    assert res.exit_code == 2 and len(res.stderr.splitlines()) == 1
    assert "--step" in res.stderr and "'abc'" in res.stderr
    assert "Commands:" in CliRunner().invoke(main, []).output


def test_an_ellipse_through_plane_pi_is_infeasible_without_numpy_warnings(tmp_path):
    """Its first point is A*_12, on plane Pi: zero cable lengths divided by
    in the winch rates printed RuntimeWarnings before the exit-1 line."""
    import warnings
    problem = edited_problem(tmp_path, "pi.yaml", "  u: [0.6, 0.0, 0.0]",
                             "  u: [0.0, -0.46188021535170065, 1.2]")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = run("plan", problem, "-o", tmp_path / "x.csv", "-q")
    assert res.exit_code == 1 and "no frequency is feasible" in res.output
    assert [w for w in caught if issubclass(w.category, RuntimeWarning)] == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pi.yaml"]


@pytest.mark.parametrize("module", ["planner", "planner.cli"])
def test_python_m_runs_the_command(module):
    """``python -m planner`` and ``python -m planner.cli`` (the benchmarks use
    it) are the same command as the console script ``planner.cli:main``."""
    root = Path(__file__).resolve().parent.parent
    res = subprocess.run([sys.executable, "-m", module, "validate",
                          str(root / "problems" / "circle_sec7.yaml")],
                         capture_output=True, text=True, timeout=120,
                         env={**os.environ, "PYTHONPATH": str(root)})
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith(f"{root / 'problems' / 'circle_sec7.yaml'}: valid.")
