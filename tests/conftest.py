"""Shared robots and settings for the tests."""

import atexit
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from planner import Limits, Robot, Winch, load_problem, triangle_hexagon_layout, verify
from planner.files.schema import PointToPointSpec
from planner.optimize.transcription.cache import clear_programs

#: The repository's root.  The tests name its files (problems/*.yaml, docs/)
#: relative to it, and run there whatever the directory pytest starts in.
ROOT = Path(__file__).resolve().parent.parent
os.chdir(ROOT)
#: The libraries the tests' studies compile (planner.optimize.compiled) go to a
#: directory of this run, removed at its end, not to the user's cache; the
#: Dask workers the tests start inherit it.
if "PLANNER_COMPILE_CACHE" not in os.environ:
    os.environ["PLANNER_COMPILE_CACHE"] = tempfile.mkdtemp(prefix="planner-compiled-")
    atexit.register(shutil.rmtree, os.environ["PLANNER_COMPILE_CACHE"], True)
TEMPLATES = ROOT / "planner" / "templates"
#: The start at rest of the Sec. 7 point-to-point examples (the SEW centre), m.
START = [0.0, 0.0, -1.2]


#: The example problem files (problems/*.yaml).
PROBLEMS = sorted((ROOT / "problems").glob("*.yaml"))


def plan_all(problems, folder) -> dict:
    """``planner plan PROBLEM -o folder/NAME.csv`` of each problem, as a user runs
    it, two at a time (CI runs the tests one after another on two cores):
    problem -> its CompletedProcess."""
    from concurrent.futures import ThreadPoolExecutor
    env = dict(os.environ, MPLBACKEND="Agg")

    def plan(problem):
        return subprocess.run([sys.executable, "-m", "planner", "plan", str(problem), "-o",
                               str(folder / (problem.stem + ".csv")), "--quiet"],
                              capture_output=True, text=True, env=env, timeout=600)
    with ThreadPoolExecutor(2) as pool:
        return dict(zip(problems, pool.map(plan, problems)))


@pytest.fixture(scope="session")
def every_plan(tmp_path_factory):
    """Every example of problems/ planned once for the run, as a user plans
    it (:func:`plan_all`): (the folder of the CSVs ``NAME.csv``, problem ->
    its CompletedProcess).  The slow tests that judge every plan share it
    (tests/test_cli.py, tests/test_mujoco.py)."""
    assert PROBLEMS, "problems/ holds no example"
    folder = tmp_path_factory.mktemp("every_plan")
    return folder, plan_all(PROBLEMS, folder)


#: The quickest point-to-point example (about 3 s to plan with its gate):
#: planned once for the run by the fixtures below, for the tests that only
#: need a plan of it.
QUICK = ROOT / "problems" / "p2p_single_sec7.yaml"


@pytest.fixture(scope="session")
def quick_solved():
    """QUICK as ``planner plan`` plans it (:func:`planner.solve.solve`:
    smoothed and proven on the elastic gate): its Result, for the run."""
    from planner.solve import solve
    return solve(load_problem(QUICK))


@pytest.fixture(scope="session")
def quick_rigid():
    """QUICK planned without the elastic gate (``solve(..., simulate=False)``:
    the plan before its smoothing and back-off), for the run."""
    from planner.solve import solve
    return solve(load_problem(QUICK), simulate=False)


@pytest.fixture(scope="session")
def quick_files(quick_solved, tmp_path_factory):
    """The CSV (and sidecar) that ``planner plan`` writes for QUICK, in a
    folder of the run (:func:`planner.plan_to_files` given
    :func:`quick_solved`): its path.  Read it; copy it to change it
    (:func:`quick_csv`)."""
    import importlib
    from planner import plan_to_files
    csv = tmp_path_factory.mktemp("quick") / "p2p.csv"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(importlib.import_module("planner.solve"), "solve",
                   lambda prob, **kw: quick_solved)
        plan_to_files(str(QUICK), str(csv))
    return csv


@pytest.fixture(scope="module")
def quick_csv(quick_files, tmp_path_factory):
    """A copy of :func:`quick_files`' CSV and sidecar in a folder of the
    module, for tests that write beside it (a certificate into its sidecar)."""
    csv = tmp_path_factory.mktemp("quick_copy") / quick_files.name
    for suffix in ("", ".json"):
        shutil.copy(str(quick_files) + suffix, str(csv) + suffix)
    return csv


@pytest.fixture(autouse=True)
def fresh_programs():
    """Every test builds its programs anew: the kept programs of an earlier
    test (planner.optimize.transcription.cache) would make its timing depend on the
    order of the tests."""
    clear_programs()


@pytest.fixture(scope="module")
def sec7():
    """The robot of paper Sec. 7 (planner/templates/robot_sec7.yaml)."""
    return Robot.from_yaml(TEMPLATES / "robot_sec7.yaml")


def p2p_spec(start, targets, objective="min-time", end=None):
    """A point-to-point motion spec, as a problem file's ``motion:`` gives it."""
    return PointToPointSpec(type="point-to-point", start=list(start),
                            targets=[list(t) for t in targets], end=end, objective=objective)


def general_geometry(seed=0, tilt=0.0):
    """A general layout: P off the segments B_iB_j and off the plane of the B_i.

    The A* of the Sec. 7 layout (side 1.2 m), optionally tilted about x, with
    random platform points; a_i = a*_k + b_i keeps every pair a parallelogram.
    """
    rng = np.random.default_rng(seed)
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    astar = frame[0::2] - platform[0::2]
    c, s = np.cos(tilt), np.sin(tilt)
    astar = astar @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]]).T
    b = rng.uniform(-0.25, 0.25, (6, 3)) + [0.0, 0.0, 0.08]
    a = astar[np.arange(6) // 2] + b
    return a, b


def general_robot(seed=0, tilt=0.0, **kw):
    a, b = general_geometry(seed, tilt)
    return Robot(a, b, kw.pop("mass", 3.0), limits=kw.pop("limits", Limits(tension=(0.0, 500.0))),
                 **kw)


@pytest.fixture
def special():
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    return Robot(frame, platform, 2.0,
                 limits=Limits(tension=(0.5, 200.0), cable_length=(0.2, 5.0)),
                 winch=Winch(0.05, gear_ratio=10.0, max_speed=500.0, max_acceleration=1e4))


@pytest.fixture
def general():
    return general_robot()


def direct_tensions(robot, p, pdd, com=(0.0, 0.0, 0.0), mass=None):
    """The six tensions from the full 6x6 system of paper Eq. 4, one sample,
    with the centre of mass at P + ``com`` (the moments about P then equal
    m com x (pdd - g)) and the mass ``mass`` (default the robot's)."""
    u = robot.frame - p - robot.platform
    e = u / np.linalg.norm(u, axis=1)[:, None]
    m = np.vstack([e.T, np.cross(robot.platform, e).T])
    force = (robot.mass if mass is None else mass) * (pdd - np.array([0.0, 0.0, -robot.gravity]))
    rhs = np.concatenate([force, np.cross(com, force)])
    return np.linalg.solve(m, rhs)


def below_plane(robot, n, rng, depth=(0.3, 2.0), spread=1.0):
    """n random points below plane Pi."""
    pts = robot.plane_point + rng.uniform(-spread, spread, (n, 3))
    h = robot.height_below_plane(pts)
    want = rng.uniform(*depth, n)
    return pts - ((want - h) / robot.plane_normal[2])[:, None] * np.array([0, 0, 1.0])


def fine_check(robot, traj, rate=4000.0):
    """Verify a planner's rigid-cable motion (winch rows on the geometric
    rates: it is smoothed for elastic cables in planner.solve) on a grid of
    its own, offset half a step from every k / rate."""
    t = (np.arange(int(traj.duration * rate)) + 0.5) / rate
    s = traj.evaluate(t)
    return verify(robot, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False)


def assert_c2_and_rest(traj, joints, tol=1e-7):
    """p, v, a continuous (finite differences through every joint), rest at the ends."""
    ends = traj.evaluate([0.0, traj.duration])
    assert np.abs(ends.v).max() < 1e-9 and np.abs(ends.a).max() < 1e-9
    d = 1e-6
    for tj in list(joints) + list(np.linspace(0.01, traj.duration - 0.01, 37)):
        s = traj.evaluate([tj - d, tj, tj + d])
        jmax = np.abs(s.j).max() + 1.0
        assert np.abs(s.a[2] - s.a[0]).max() < 2 * d * jmax + tol           # a continuous
        assert np.allclose((s.v[2] - s.v[0]) / (2 * d), s.a[1], rtol=0, atol=2 * d * jmax + 1e-6)
        assert np.allclose((s.p[2] - s.p[0]) / (2 * d), s.v[1], rtol=0, atol=1e-6)
