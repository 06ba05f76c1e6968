"""MuJoCo as a second judge: the MJCF model of the robot
(planner.export.mjcf), a CSV played on it (planner.simulate.mujoco_engine),
and the two commands (planner model --mjcf, planner simulate --engine).

Fast part: about 5 s on a 2-core x86_64 machine.  The slow-marked comparison
plays every problems/ plan (the CSVs the slow tests share, conftest's
``every_plan``) on both engines, two processes at a time.
"""

import copy
import dataclasses
import json
import sys

import numpy as np
import pytest
from click.testing import CliRunner

import planner
from planner import Trajectory, load_problem
from planner.cli import main
from planner.export.export import csv_columns
from planner.export.mjcf import mjcf_model
from planner.robot.elastic import home_state
from planner.motions.transitions import RuckigMove
from planner.optimize.smoothing import smooth
from planner.simulate import Case, mujoco_engine, simulate
from planner.simulate.mujoco_engine import INSTALL_HINT, simulate_mujoco

mujoco = pytest.importorskip("mujoco")

SEC7 = "problems/p2p_single_sec7.yaml"
GENERAL = "problems/ellipse_general_tilted.yaml"


def still_rows(robot, p, duration=0.2, rate=1000.0):
    """CSV columns of the platform held still at p."""
    p = np.asarray(p, dtype=float)

    def hold(t):
        z = np.zeros((len(t), 3))
        return np.tile(p, (len(t), 1)), z, z, z

    return csv_columns(robot, Trajectory(duration, hold).sample(rate))


@pytest.fixture(scope="module")
def general():
    return load_problem(GENERAL).robot


def test_model_has_the_robot(general):
    robot = general
    m = mujoco.MjModel.from_xml_string(mjcf_model(robot))
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "platform")
    assert m.body_mass[body] == pytest.approx(robot.mass, rel=1e-12)
    assert np.sort(m.body_inertia[body]) == pytest.approx(
        np.sort(np.linalg.eigvalsh(robot.inertia)), rel=1e-9)
    np.testing.assert_allclose(m.body_ipos[body], robot.com_offset, atol=1e-12)
    assert m.ntendon == 6 and m.nu == 6 and m.nv == 6
    _, _, l0_home = home_state(robot)
    ea = np.asarray(robot.elasticity.stiffness, dtype=float)
    for i in range(6):
        adr = m.tendon_adr[i]
        assert m.tendon_num[i] == 2
        names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SITE, m.wrap_objid[adr + k])
                 for k in range(2)]
        assert names == [f"a{i + 1}", f"b{i + 1}"]
        np.testing.assert_allclose(m.site_pos[m.wrap_objid[adr]], robot.frame[i], atol=1e-12)
        np.testing.assert_allclose(m.site_pos[m.wrap_objid[adr + 1]], robot.platform[i],
                                   atol=1e-12)
        assert m.tendon_stiffness[i] * l0_home[i] == pytest.approx(ea[i], rel=1e-12)
        assert list(m.tendon_lengthspring[i]) == pytest.approx([0.0, l0_home[i]], rel=1e-12)


def test_native_model_hangs_still_at_home(general):
    """Opened as it is (MuJoCo's own tendon springs), the platform is in
    static equilibrium at home: the assembly of the robot file."""
    m = mujoco.MjModel.from_xml_string(mjcf_model(general))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert np.max(np.abs(d.qacc)) < 1e-8
    _, tau, _ = home_state(general)
    spring = m.tendon_stiffness * (d.ten_length - m.tendon_lengthspring[:, 1])
    np.testing.assert_allclose(spring, tau, rtol=1e-9)


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (0.01, -0.005, 0.01)])
def test_still_platform_keeps_the_static_tensions(general, offset):
    """A CSV of a still platform (off home): MuJoCo holds the static
    equilibrium the project's simulator starts from, with its tensions
    (and the rigid ones of the planner, to the stretch's effect)."""
    robot = general
    p = robot.home + np.array([0.03, -0.02, 0.02])
    rows = still_rows(robot, p)
    ours = simulate(robot, rows, com_offset=offset)
    theirs = simulate_mujoco(robot, rows, com_offset=offset)
    assert ours.ok and theirs.ok and not theirs.slack
    np.testing.assert_allclose(theirs.tensions, ours.tensions, atol=1e-6)
    np.testing.assert_allclose(theirs.p, ours.p, atol=1e-9)
    assert theirs.max_tilt == pytest.approx(ours.max_tilt, abs=1e-9)
    if not any(offset):
        static = robot.cable_tensions(p[None], np.zeros((1, 3)))[0]
        np.testing.assert_allclose(theirs.tensions[-1], static, rtol=1e-3)
    assert theirs.settings["engine"] == "mujoco"


def test_slack_is_found_like_the_builtin_one():
    """Winch 12 pays out 0.9 mm in 5 ms, faster than the platform can fall
    after it: both engines find pair 12 going slack at the same time, and
    the same cables slack as the platform bounces (measured: 16 events in
    both, 241 ms in all, peak 28.65 / 28.60 N)."""
    robot = load_problem(SEC7).robot
    rows = still_rows(robot, robot.home, duration=0.1)
    s = np.clip((rows["t"] - 0.02) / 0.005, 0.0, 1.0)
    rows["theta_12"] = rows["theta_12"] + 0.9e-3 / robot.winch.effective_radius \
        * s * s * (3 - 2 * s)
    ours = simulate(robot, rows)
    theirs = simulate_mujoco(robot, rows)
    assert ours.slack and theirs.slack
    assert abs(ours.slack[0].start - theirs.slack[0].start) < 2e-3
    assert {e.cable for e in ours.slack} == {e.cable for e in theirs.slack}


@pytest.fixture(scope="module")
def still_csv(tmp_path_factory):
    robot = load_problem(SEC7).robot
    path = tmp_path_factory.mktemp("mujoco") / "still.csv"
    zero = np.zeros(3)
    hold = Trajectory(0.2, lambda t: tuple(np.tile(x, (len(t), 1))
                                           for x in (robot.home, zero, zero, zero)))
    planner.export_csv(robot, hold, str(path), rate=1000.0)
    return str(path)


def _json(args):
    res = CliRunner().invoke(main, [str(a) for a in args] + ["--json"])
    return res.exit_code, json.loads(res.stdout)


def test_model_command_writes_a_model_mujoco_loads(tmp_path):
    out = tmp_path / "robot.xml"
    code, data = _json(["model", SEC7, "--mjcf", out])
    assert code == 0 and data["mjcf"] == str(out)
    m = mujoco.MjModel.from_xml_path(str(out))
    assert m.ntendon == 6 and m.body_mass[1] == pytest.approx(2.0)


def test_simulate_engine_mujoco_has_the_same_json_keys(still_csv):
    _, ours = _json(["simulate", SEC7, still_csv])
    _, theirs = _json(["simulate", SEC7, still_csv, "--engine", "mujoco"])
    assert set(ours) == set(theirs)
    assert ours["ok"] and theirs["ok"]
    assert theirs["min_tension"] == pytest.approx(ours["min_tension"], rel=1e-6)


def test_engine_mujoco_without_mujoco_is_exit_2(still_csv, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    res = CliRunner().invoke(main, ["simulate", SEC7, still_csv, "--engine", "mujoco"])
    assert res.exit_code == 2
    assert INSTALL_HINT in res.output and len(res.output.strip().splitlines()) == 1


@pytest.fixture(scope="module")
def move():
    """A smoothed jerk-limited move of 0.27 m and back to rest, at 1 kHz."""
    robot = load_problem(SEC7).robot
    traj = smooth(RuckigMove(robot.home, robot.home + np.array([0.25, 0.1, 0.0]), 0.6, 3.0,
                             40.0), 0.03)
    return robot, csv_columns(robot, traj.sample(1000.0))


def test_the_robots_linear_playback_reaches_mujoco(move, monkeypatch):
    """winch.playback: linear is what both engines play: undamped, the change
    it makes to every tension (straight lines against the cubic through
    (theta, omega), up to 0.024 N) is the same in both, and MuJoCo's run does
    not depend on where its windows end (the rate at a window's last row is
    the mean of the intervals on either side, as at every other row)."""
    robot, cols = move
    lin = copy.copy(robot)
    lin.winch = dataclasses.replace(robot.winch, playback="linear")
    ours = [simulate(r, cols, damping=0.0) for r in (robot, lin)]
    theirs = [simulate_mujoco(r, cols, damping=0.0) for r in (robot, lin)]
    assert [r.settings["playback"] for r in theirs] == ["cubic", "linear"]
    change_ours = ours[1].tensions - ours[0].tensions
    change_theirs = theirs[1].tensions - theirs[0].tensions
    assert np.abs(change_ours).max() > 0.01
    assert np.abs(change_theirs - change_ours).max() < 0.2 * np.abs(change_ours).max()
    monkeypatch.setattr(mujoco_engine, "WINDOW_ROWS", 97)
    pieces = simulate_mujoco(lin, cols, damping=0.0)
    np.testing.assert_allclose(pieces.tensions, theirs[1].tensions, rtol=0, atol=1e-9)


def test_a_moving_first_row_starts_moving_in_mujoco_too(move):
    """A CSV cut from a longer one at its fastest row (0.65 m/s): both
    engines start the platform at that row's velocity (at rest it would
    trail the plan by millimetres), and agree."""
    robot, cols = move
    k = int(np.argmax(np.hypot(cols["vx"], cols["vy"])))
    cut = {c: v[k:].copy() for c, v in cols.items()}
    cut["t"] = np.arange(len(cut["t"])) / 1000.0
    assert np.hypot(cut["vx"][0], cut["vy"][0]) > 0.6
    ours, theirs = simulate(robot, cut), simulate_mujoco(robot, cut)
    assert ours.ok and theirs.ok and not theirs.slack
    assert theirs.max_error < 1e-6 and ours.max_error < 1e-6
    np.testing.assert_allclose(theirs.p, ours.p, rtol=0, atol=1e-7)
    np.testing.assert_allclose(theirs.tensions, ours.tensions, rtol=0, atol=1e-3)


def test_simulate_engine_mujoco_exits_1_on_a_plan_that_goes_slack(tmp_path, quick_rigid):
    """As the builtin engine (tests/test_bad_csv.py): the plan before its
    back-off, undamped behind a 10 ms winch lag, goes slack; exit 1 from
    both engines, with the same --json keys and slack events."""
    prob = load_problem(SEC7)
    res = quick_rigid                   # solve(prob, simulate=False), once for the run
    csv = tmp_path / "p.csv"
    planner.export_csv(prob.robot, res.trajectory, str(csv), rate=1000.0, simulate=False)
    runs = {}
    for engine in ("builtin", "mujoco"):
        out = CliRunner().invoke(main, ["simulate", SEC7, str(csv), "--damping", "0", "--lag",
                                        "0.01", "--engine", engine, "--json"])
        assert out.exit_code == 1, out.output
        assert out.stderr.startswith("planner: ") and "slack" in out.stderr
        runs[engine] = json.loads(out.stdout)
    ours, theirs = runs["builtin"], runs["mujoco"]
    assert set(ours) == set(theirs) and theirs["exit"] == 1 and not theirs["ok"]
    assert theirs["slack_event_count"] > 10 and ours["slack_event_count"] > 10
    assert theirs["settings"]["engine"] == "mujoco"
    first = [r["slack_events"][0] for r in (ours, theirs)]
    assert first[0]["cable"] == first[1]["cable"]
    assert abs(first[0]["start"] - first[1]["start"]) < 5e-3


def _judged(every_plan) -> dict:
    """Both engines on every plan of ``every_plan`` at the nominal damping
    (the robot file's), as ``planner simulate`` plays them, in two worker
    processes (the runs are independent, pure and single-threaded): problem
    -> (builtin, mujoco) SimResult.  The longest runs go first."""
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context
    folder, planned = every_plan
    jobs = sorted(planned, key=lambda p: -(folder / f"{p.stem}.csv").stat().st_size)
    with ProcessPoolExecutor(2, mp_context=get_context("spawn")) as pool:
        runs = {(p, engine): pool.submit(planner.simulate_csv, p, folder / f"{p.stem}.csv",
                                         engine=engine)
                for engine in ("mujoco", "builtin") for p in jobs
                if planned[p].returncode == 0}
        return {p: (runs[p, "builtin"].result(), runs[p, "mujoco"].result())
                for p in jobs if (p, "mujoco") in runs}


@pytest.mark.slow
def test_engines_agree_on_every_problem_plan(every_plan):
    """The goal of issue 28: on every problems/ plan, at the nominal
    damping, the same slack verdict, and the smallest tensions within 5 %
    where both hold (docs/simulation.md's table: within 0.033 %)."""
    judged = _judged(every_plan)
    assert set(judged) == set(every_plan[1]), "a problem did not plan"
    for problem, (ours, theirs) in judged.items():
        robot = load_problem(problem).robot
        assert theirs.settings["engine"] == "mujoco" and "engine" not in ours.settings
        assert theirs.case.damping == ours.case.damping == Case.of(robot).damping
        assert bool(ours.slack) == bool(theirs.slack), (problem.stem, ours.message,
                                                         theirs.message)
        if not ours.slack:
            assert theirs.min_tension.min() == pytest.approx(ours.min_tension.min(),
                                                             rel=0.05), problem.stem
