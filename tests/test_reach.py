"""planner reach: the grid, its options, and a small map checked against
the verifier and the cable-length limit."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from planner.cli import main
from planner.problem.problem import load_problem, problem_from_dict
from planner.studies.casecache import CaseCache
from planner.motions.warmstart import WarmStart
from planner.studies.reach import (COLUMNS, grid_parents, grid_points, mirrored_points, outward,
                           parse_extent, reach_cases, reach_table)
from planner.solve import solve
from planner.studies.sweep import read_table, run_cases
from planner.feasibility.verify import verify
from planner.files.yamlio import load_yaml

PROBLEM = Path("problems/p2p_single_sec7.yaml")


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def cluster():
    from dask.distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, host="127.0.0.1",
                      protocol="tcp://", dashboard_address=":0",
                      scheduler_kwargs={"dashboard": False}) as c:
        yield c.scheduler_address


@pytest.mark.parametrize("args, words", [
    (["--plane", "x=1"], "--plane = 'x=1': must be z=HEIGHT"),
    (["--plane", "z=abc"], "--plane = 'z=abc'"),
    (["--extent", "1,0,0,1"], "--extent = '1,0,0,1': must be X0,X1,Y0,Y1"),
    (["--extent", "-1"], "--extent = '-1'"),
    (["--step", "0"], "--step = 0.0: must be a length > 0"),
    (["--step", "nan"], "--step = nan"),
    (["--step", "0.001"], "over the limit of 20000"),
    (["--step", "5e-324", "--extent", "0.1"], "over the limit of 20000"),
    (["--extent", "1e308"], "--extent = '1e308'"),
    (["--extent", "0,1e308,0,1"], "--extent = '0,1e308,0,1'"),
    (["--plane", "z=1e308", "--step", "1", "--extent", "0.1"], "--plane = 'z=1e308'"),
    (["-o", "-"], "--output = '-'"),
])
def test_bad_options_exit_2_in_one_line_before_any_point(tmp_path, args, words):
    res = run("reach", PROBLEM, "-o", tmp_path / "r.csv", *args)
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and words in lines[0], res.output
    assert not (tmp_path / "r.csv").exists() and not (tmp_path / "r.csv.cache").exists()


def test_the_grid_and_its_order():
    pts = grid_points((-0.2, 0.2, 0.0, 0.3), 0.1, -1.2)
    assert pts.shape == (20, 3)
    assert pts[:5, 0].tolist() == [-0.2, -0.1, 0.0, 0.1, 0.2] and pts[5, 1] == 0.1
    assert not np.signbit(pts[2, 0]) and set(pts[:, 2]) == {-1.2}      # 0.0, not -0.0
    assert parse_extent("2", [0.5, 0.0, -1.2]) == (-1.5, 2.5, -2.0, 2.0)
    data = load_yaml(PROBLEM).data
    cases = reach_cases(data, [0.0, 0.0, -1.2], pts, 0.1).cases
    order = outward(cases, (0.0, 0.0, -1.2))
    assert order[0].values == (0.0, 0.0, -1.2)
    d = [math.dist(c.values, (0, 0, -1.2)) for c in order]
    assert d == sorted(d)
    motion = cases[7].data["motion"]
    assert motion == {"type": "point-to-point", "start": [0.0, 0.0, -1.2],
                      "targets": [list(cases[7].values)], "end": [0.0, 0.0, -1.2],
                      "objective": "min-time"}


def test_a_small_map_is_verified_and_blocked_where_the_cables_are_too_short(tmp_path,
                                                                           cluster):
    """Two points on y = 0: 0.3 m out (reachable) and 5.7 m out, where a
    cable would be longer than its 4.5 m limit."""
    plot = tmp_path / "reach.png"
    res = run("reach", PROBLEM, "--extent", "0.3,5.7,0,0", "--step", "5.4",
              "-o", tmp_path / "r.csv", "--scheduler", cluster, "--plot", plot)
    assert res.exit_code == 0, res.output
    assert "1 of 2 points reachable" in res.output
    table = read_table(tmp_path / "r.csv")
    assert tuple(table) == COLUMNS
    assert table["x"] == [0.3, 5.7] and table["reachable"] == [1.0, 0.0]
    robot = load_problem(PROBLEM).robot
    far = np.array([[5.7, 0.0, -1.2]])
    assert robot.cable_lengths(far).max() > robot.limits.cable_length[1]
    assert table["blocking"] == ["", "cable_length"] and math.isnan(table["duration"][1])
    assert table["binding"][0] == "tension"
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The reachable point's plan, made again here, passes the verifier at 2 kHz.
    cases = reach_cases(load_yaml(PROBLEM).data, [0.0, 0.0, -1.2], [[0.3, 0.0, -1.2]],
                        5.4).cases
    result = solve(problem_from_dict(cases[0].data), simulate=True)
    s = result.trajectory.sample(2000.0)
    assert verify(robot, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=True).feasible
    assert table["duration"][0] == result.trajectory.duration


def test_the_table_of_rows():
    class C:
        def __init__(self, key, values):
            self.key, self.values = key, values
    rows = {"a": {"status": "feasible", "duration": 1.5, "binding": "tension", "blocking": ""},
            "b": {"status": "infeasible", "duration": math.nan, "binding": "tension",
                  "blocking": "winch_speed"},
            "c": {"status": "bad input", "duration": math.nan, "binding": "", "blocking": ""}}
    t = reach_table([C("a", (0, 0, -1)), C("b", (1, 0, -1)), C("c", (2, 0, -1))], rows)
    assert t["reachable"] == [1, 0, 0] and t["binding"] == ["tension", "", ""]
    assert t["blocking"] == ["", "winch_speed", "bad input"]


def test_each_point_is_warm_started_by_its_neighbour_nearer_the_start():
    start = np.array([0.05, 0.0, -1.2])
    pts = grid_points((-0.3, 0.3, -0.2, 0.2), 0.1, -1.2)
    parents = grid_parents(pts, start, 0.1)
    d = np.linalg.norm(pts - start, axis=1)
    roots = [k for k, p in enumerate(parents) if p is None]
    # The roots are the points nearest the start: (0, 0) and (0.1, 0), at 0.05 m.
    assert sorted(pts[roots, 0].tolist()) == [0.0, 0.1] and np.allclose(d[roots], 0.05)
    for k, p in enumerate(parents):
        if p is not None:
            assert d[p] < d[k] and np.abs(pts[p] - pts[k]).max() <= 0.1 + 1e-9
            assert d[p] == min(d[q] for q in range(len(pts))
                               if q != k and np.abs(pts[q] - pts[k]).max() <= 0.1 + 1e-9)
    cases = reach_cases(load_yaml(PROBLEM).data, start, pts, 0.1, symmetry=False).cases
    keys = {c.key for c in cases}
    assert len(keys) == len(cases)
    assert all(c.parent is None if p is None else c.parent == cases[p].key
               for c, p in zip(cases, parents))
    order = [c.key for c in outward(cases, start)]
    assert all(order.index(c.parent) < order.index(c.key) for c in cases if c.parent)
    # Another grid warm-starts (0.3, 0) otherwise: its key differs, its problem not.
    other = reach_cases(load_yaml(PROBLEM).data, start, grid_points((0.1, 0.3, 0, 0), 0.2,
                                                                     -1.2), 0.2).cases
    mine = [c for c in cases if c.values == (0.3, 0.0, -1.2)][0]
    theirs = [c for c in other if c.values == (0.3, 0.0, -1.2)][0]
    assert mine.data == theirs.data and mine.key != theirs.key


def test_a_resumed_map_is_the_uninterrupted_one(tmp_path, cluster):
    """A 3 x 2 map, then the same map with its outer points' rows removed
    (a killed run): the rerun warm-starts them from the stored rows of their
    parents and gives bit-identical rows."""
    from dask.distributed import Client
    start = [0.0, 0.0, -1.2]
    pts = grid_points((0.0, 0.4, 0.0, 0.2), 0.2, -1.2)
    cases = outward(reach_cases(load_yaml(PROBLEM).data, start, pts, 0.2).cases, start)
    with Client(cluster) as client:
        with CaseCache(tmp_path / "a") as cache:
            first = run_cases(cases, cache, client, warm_started=True)
        assert all(first[c.key]["status"] == "feasible" for c in cases)
        assert all(first[c.key]["warm_start"] is not None for c in cases)
        # The children's warm-starts are their parents' plans.
        child = [c for c in cases if c.parent][0]
        parent_start = WarmStart.from_dict(first[child.parent]["warm_start"])
        assert np.array_equal(parent_start.stops[1], [c.values for c in cases
                                                      if c.key == child.parent][0])
        for c in cases[3:]:
            (tmp_path / "a" / f"{c.key}.json").unlink()
        with CaseCache(tmp_path / "a") as cache:
            again = run_cases(cases, cache, client, warm_started=True)
    for c in cases:
        a, b = dict(first[c.key]), dict(again[c.key])
        a.pop("solve_time"), b.pop("solve_time")
        assert a == b, c.values


def test_the_mirror_images_of_a_symmetric_robot_are_not_planned():
    """The Sec. 7 robot is symmetric about x = 0 (tests/test_symmetry.py):
    the points x < 0 take the rows of their images x > 0; the planned points
    are warm-started among themselves, with the keys they have when every point is
    planned (so both runs share a cache)."""
    start = np.array([0.0, 0.0, -1.2])
    pts = grid_points((-0.3, 0.3, -0.2, 0.2), 0.1, -1.2)
    data = load_yaml(PROBLEM).data
    grid = reach_cases(data, start, pts, 0.1)
    assert np.array_equal(grid.normal, [1.0, 0.0, 0.0])
    by_key = {c.key: c for c in grid.cases}
    assert len(by_key) == len(pts) and len(grid.mirrors) == 3 * 5
    for k, j in grid.mirrors.items():
        (x, y, z), (xi, yi, zi) = by_key[k].values, by_key[j].values
        assert x < 0 and (xi, yi, zi) == (-x, y, z) and j not in grid.mirrors
    planned = grid.to_run(start)
    assert {c.key for c in planned} == set(by_key) - set(grid.mirrors)
    assert all(c.parent is None or c.parent in {p.key for p in planned} for c in planned)
    order = [c.key for c in planned]
    assert all(order.index(c.parent) < order.index(c.key) for c in planned if c.parent)
    every = reach_cases(data, start, pts, 0.1, symmetry=False)
    assert every.mirrors == {} and every.normal is None
    assert {c.key for c in planned} <= {c.key for c in every.cases}
    # A table takes the image's row.
    rows = {c.key: {"status": "feasible", "duration": c.values[0] + 2 * c.values[1],
                    "binding": "tension", "blocking": ""} for c in planned}
    t = reach_table(grid.cases, rows, grid.mirrors)
    for x, y, d in zip(t["x"], t["y"], t["duration"]):
        assert d == abs(x) + 2 * y


def test_only_points_whose_image_is_on_the_grid_are_mirrored():
    pts = grid_points((-0.1, 0.3, 0.0, 0.1), 0.1, -1.2)           # x = -0.1 .. 0.3
    images = mirrored_points(pts, [1.0, 0.0, 0.0], [0.0, 0.0, -1.2], 0.1)
    assert {tuple(pts[k][:2]): tuple(pts[j][:2]) for k, j in images.items()} == \
        {(-0.1, 0.0): (0.1, 0.0), (-0.1, 0.1): (0.1, 0.1)}
    # A plane between two columns: the grid x = -0.15 .. 0.15 about x = 0.
    pts = grid_points((-0.15, 0.15, 0.0, 0.0), 0.1, -1.2)
    images = mirrored_points(pts, [1.0, 0.0, 0.0], [0.0, 0.0, -1.2], 0.1)
    assert sorted((pts[k][0], pts[j][0]) for k, j in images.items()) == \
        [(-0.15, 0.15), (-0.05, 0.05)]


def test_a_symmetric_map_is_the_map_with_every_point_planned(tmp_path, cluster):
    """y = 0.2, x = -0.3, 0, 0.3: with symmetry (-0.3, 0.2) takes the row of
    (0.3, 0.2); planned on its own it has the same duration to the spread of
    the back-off's re-plans (each starts from the one before, from a
    neighbour's warm start: 0.09 % here), and the mirror image of the plan
    passes the verifier."""
    args = ("--extent", "-0.3,0.3,0.2,0.2", "--step", "0.3", "--scheduler", cluster, "--json")
    res = run("reach", PROBLEM, "-o", tmp_path / "sym.csv", *args)
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["mirrored"] == 1 and out["mirror_normal"] == [1.0, 0.0, 0.0]
    res = run("reach", PROBLEM, "-o", tmp_path / "all.csv", "--no-symmetry", *args)
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["mirrored"] == 0
    sym, every = read_table(tmp_path / "sym.csv"), read_table(tmp_path / "all.csv")
    assert sym["x"] == every["x"] == [-0.3, 0.0, 0.3]
    assert sym["reachable"] == every["reachable"] == [1.0, 1.0, 1.0]
    assert sym["duration"][0] == sym["duration"][2]
    assert sym["duration"][1:] == every["duration"][1:]
    assert abs(every["duration"][0] - sym["duration"][0]) < 2e-3 * sym["duration"][0]
    assert sym["binding"] == every["binding"]
