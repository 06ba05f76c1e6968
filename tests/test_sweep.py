"""planner sweep: sweep files checked before any case, one cached row per
case, a resumed sweep gives the same table, the same on a real Dask cluster."""

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from planner.studies.casecache import CaseCache, case_key
from planner.cli import main
from planner.problem.problem import problem_from_dict
from planner.solve import solve
from planner.studies.sweep import MAX_CASES, load_sweep, read_table, write_table
from planner.feasibility.verify import verify
from planner.files.yamlio import load_yaml

BASE = Path("problems/p2p_single_sec7.yaml").resolve()

#: Two real solves (short swings of 0.3 m and 0.4 m) and two cases whose
#: platform radius (0.7 m < half the 1.6 m frame side: cables cross) the
#: problem's checks refuse.
TINY = f"""base: {BASE}
vary:
  robot.layout.platform_radius: [0.9, 0.7]
  motion.targets.0: [[0.3, 0, -1.2], [0.4, 0.0, -1.2]]
"""


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def write(tmp_path, text, name="s.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def cluster():
    """An in-process Dask cluster on the loopback address (its worker
    thread keeps the compiled programs between the tests)."""
    from dask.distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, host="127.0.0.1",
                      protocol="tcp://", dashboard_address=":0",
                      scheduler_kwargs={"dashboard": False}) as c:
        yield c.scheduler_address


@pytest.fixture(scope="module")
def tiny_table(cluster, tmp_path_factory):
    """The tiny sweep run once: (folder, sweep file, table)."""
    tmp = tmp_path_factory.mktemp("tiny")
    sweep = write(tmp, TINY)
    res = run("sweep", sweep, "-o", tmp / "r.csv", "--scheduler", cluster)
    assert res.exit_code == 0, res.output
    assert "4 cases: 2 feasible, 2 bad input" in res.output
    return tmp, sweep, read_table(tmp / "r.csv")


def same_except_solve_time(a, b):
    assert list(a) == list(b)
    for name in a:
        if name != "solve_time":
            assert a[name] == b[name] or all(x == y or (x != x and y != y)
                                             for x, y in zip(a[name], b[name])), name


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("vary, words", [
    ("  robot.mas: [1.0]",
     "vary.robot.mas = 1.0: unknown path: unknown key `mas` (did you mean `mass`?)"),
    ("  robot.layout.side: [1.0]", "vary.robot.layout.side = 1.0: unknown path"),
    ("  motion.targets.3: [[0.5, 0, -1.2]]", "vary.motion.targets.3: unknown path"),
    ("  motion.targets.0.x: [1.0]", "vary.motion.targets.0.x: unknown path"),
    ("  robot.mass: [2.0, heavy]", "vary.robot.mass = 'heavy': has the wrong type"),
    ("  robot.mass: [true]", "vary.robot.mass = True: has the wrong type"),
    ("  motion.targets.0: [[0.5, 0]]", "vary.motion.targets.0 = [0.5, 0]: has the wrong type"),
    ("  robot.mass: []", "vary.robot.mass = []: is an empty list"),
    ("  robot.mass: {from: 1, to: 2, num: 0}", "vary.robot.mass.num = 0: is an empty range"),
    ("  robot.mass: {from: 1, to: 2}", "vary.robot.mass"),
    ("  robot.mass: 2.0", "vary.robot.mass = 2.0: must be a list"),
    # issue 25: two spellings of one key, a path and its prefix, a value twice
    ("  motion.targets.0: [[0.7, 0, -1.2]]\n  motion.targets.00: [[0.9, 0, -1.2]]",
     "vary.motion.targets.00: names the same key as `motion.targets.0`"),
    ("  motion.targets: [[[0.7, 0, -1.2]]]\n  motion.targets.0: [[0.9, 0, -1.2]]",
     "vary.motion.targets.0: `motion.targets.0` lies inside `motion.targets`"),
    ("  motion.targets.0: [[0.7, 0, -1.2]]\n  motion.targets: [[[0.9, 0, -1.2]]]",
     "vary.motion.targets: `motion.targets.0` lies inside `motion.targets`"),
    ("  robot.mass: [2, 3.0, 2.0]", "vary.robot.mass = 2.0: entry 2 repeats entry 0"),
    ("  robot.mass: {from: 2, to: 2, num: 2}", "vary.robot.mass = 2.0: entry 1 repeats entry 0"),
    ("  robot.mass: {from: 1, to: 2, num: 200}\n  robot.gravity: {from: 9, to: 10, num: 200}",
     f"vary = '200 x 200': the grid has 40000 cases, over the limit of {MAX_CASES}"),
])
def test_bad_sweep_files_exit_2_naming_the_key_before_any_case(tmp_path, vary, words):
    sweep = write(tmp_path, f"base: {BASE}\nvary:\n{vary}\n")
    res = run("sweep", sweep, "-o", tmp_path / "r.csv")
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and str(sweep) in lines[0], res.output
    assert not (tmp_path / "r.csv").exists() and not (tmp_path / "r.csv.cache").exists()


def test_a_key_the_base_leaves_out_is_judged_by_the_schema(tmp_path):
    spec = load_sweep(write(tmp_path, f"base: {BASE}\nvary:\n  output.lead_in: [false, true]\n"))
    assert [c.data["output"]["lead_in"] for c in spec.cases] == [False, True]
    res = run("sweep", write(tmp_path, f"base: {BASE}\nvary:\n  output.lead_in: [maybe]\n"),
              "-o", tmp_path / "r.csv")
    assert res.exit_code == 2 and "vary.output.lead_in = 'maybe'" in res.output, res.output


@pytest.mark.parametrize("text, words", [
    ("vary: {robot.mass: [1.0]}\n", "base: required key is missing"),
    ("base: nowhere.yaml\nvary: {robot.mass: [1.0]}\n", "base = 'nowhere.yaml': the base"),
    (f"base: {BASE}\nvary: {{robot.mass: [1.0]}}\nruns: 3\n", "runs: unknown key"),
    (f"base: {BASE}\nvary: {{}}\n", "vary = {}: must be a mapping"),
])
def test_bad_top_level_keys(tmp_path, text, words):
    res = run("sweep", write(tmp_path, text), "-o", tmp_path / "r.csv")
    assert res.exit_code == 2 and words in res.output, res.output


def test_parquet_without_a_folder_and_stdout_are_refused(tmp_path):
    sweep = write(tmp_path, TINY)
    res = run("sweep", sweep, "-o", "-")
    assert res.exit_code == 2 and "--output = '-'" in res.output
    res = run("sweep", sweep, "-o", tmp_path / "a" / "b" / "r.parquet")
    assert res.exit_code == 2 and "does not exist" in res.output


# ------------------------------------------------------------------ parsing
def test_the_grid_is_the_product_in_file_order_with_ranges_and_base_relative(tmp_path):
    shutil.copy(BASE, tmp_path / "base.yaml")
    sweep = write(tmp_path, "base: base.yaml\nvary:\n  robot.mass: {from: 1.0, to: 4.0, num: 4}\n"
                  "  motion.targets.0: [[0.6, 0, -1.2], [0.8, 0, -1.2]]\n")
    spec = load_sweep(sweep)
    assert spec.names == ("robot.mass", "motion.targets.0")
    assert [c.values for c in spec.cases] == [(m, t) for m in (1.0, 2.0, 3.0, 4.0)
                                             for t in ([0.6, 0, -1.2], [0.8, 0, -1.2])]
    case = spec.cases[3]
    assert case.data["robot"]["mass"] == 2.0 and case.data["motion"]["targets"] == [[0.8, 0, -1.2]]
    assert case.key == case_key(case.data)
    assert len({c.key for c in spec.cases}) == 8


def test_case_keys_are_canonical():
    data = load_yaml(BASE).data
    shuffled = dict(reversed(list(data.items())))
    assert case_key(data) == case_key(shuffled)
    other = dict(data, robot=dict(data["robot"], mass=2.0000000000000004))
    assert case_key(other) != case_key(data)


# ------------------------------------------------------------------ storage
def test_tables_round_trip_bit_identical_in_csv_and_parquet(tmp_path):
    columns = {"case": ["a", "b,\"c\""], "p": [0.1 + 0.2, 1e-300], "status": ["x", ""],
               "reason": ["", "line"], "n": [1, 0], "duration": [math.nan, -0.0]}
    for name in ("t.csv", "t.parquet"):
        with open(tmp_path / name, "wb") as fh:
            write_table(columns, fh, name.split(".")[1])
        back = read_table(tmp_path / name)
        assert back["p"] == columns["p"] and back["case"] == columns["case"]
        assert math.isnan(back["duration"][0]) and back["duration"][1] == 0.0
        assert back["reason"] == columns["reason"] and back["n"] == [1, 0]


K1, K2, K3, K4 = (c * 64 for c in "1234")


def stored(key, **changes):
    """A valid stored row of case ``key``."""
    row = {"case": key, "status": "feasible", "reason": "", "duration": 0.1 + 0.2,
           "binding": "tension", "blocking": "", "margins": {"tension": 0.5},
           "solve_time": 1.0}
    return {**row, **changes}


def test_the_cache_writes_whole_files_and_one_study_holds_it(tmp_path):
    folder = tmp_path / "c"
    with CaseCache(folder) as cache:
        cache.put(stored(K1))
        assert cache.get(K1) == stored(K1) and cache.get(K1)["duration"] == 0.30000000000000004
        assert cache.get(K2) is None and cache.keys() == {K1}
        (folder / f"{K2}.json").write_text('{"case": "k2", "dur')          # cut short
        assert cache.get(K2) is None
        (folder / f"{K3}.json").write_text(json.dumps(stored(K1)))       # not its case
        assert cache.get(K3) is None
        assert [k for k, _ in cache.rejected] == [K2, K3]
        with pytest.raises(ValueError, match="another study is writing this cache"):
            with CaseCache(folder):
                pass
    (folder / f".tmp-{K4}-123").write_text("{")
    (folder / ".tmp-user-notes").write_text("mine")
    with CaseCache(folder) as cache:           # free again; leftovers of a kill go
        assert not (folder / f".tmp-{K4}-123").exists()
        assert (folder / ".tmp-user-notes").read_text() == "mine"    # not the cache's
        assert cache.get(K1) is not None and not cache.rejected


@pytest.mark.parametrize("text, reason", [
    ('{"case": "K", "status": ["feasible"], "duration": "fast"}', "status is"),
    ('{"case": "K"}', "status is"),
    ("[" * 100_000 + "]" * 100_000, "nested"),
    ("[1, 2]", "a list, not a row"),
    ("NaN", "a float, not a row"),
    ("\xff\xfe", "utf-8"),
])
def test_a_bad_row_is_a_miss_and_is_counted(tmp_path, text, reason):
    folder = tmp_path / "c"
    folder.mkdir()
    (folder / f"{K1}.json").write_bytes(text.replace("K", K1).encode("latin-1"))
    with CaseCache(folder) as cache:
        assert cache.get(K1) is None
        ((key, why),) = cache.rejected
        assert key == K1 and reason in why.lower() or reason in why, why
        assert "1 stored row not valid, run again" in cache.rejected_text()


@pytest.mark.parametrize("change, reason", [
    ({"duration": "fast"}, "duration"), ({"duration": math.nan}, "duration"),
    ({"status": "error"}, "status"), ({"reason": None}, "reason"),
    ({"margins": {"tension": "x"}}, "margins"), ({"margins": [1]}, "margins"),
    ({"solve_time": True}, "solve_time"), ({"warm_start": {"stops": "!!"}}, "warm_start"),
    ({"warm_start": [1]}, "warm_start"), ({"seed": None}, "older version"),
    # integers too large for a double (an OverflowError traceback, once)
    ({"duration": 10 ** 400}, "too large"), ({"solve_time": -10 ** 400}, "too large"),
    ({"margins": {"tension": 10 ** 400}}, "too large"),
])
def test_every_field_of_a_row_is_checked(tmp_path, change, reason):
    folder = tmp_path / "c"
    folder.mkdir()
    (folder / f"{K1}.json").write_text(json.dumps(stored(K1, **change)))
    with CaseCache(folder) as cache:
        assert cache.get(K1) is None
        ((_, why),) = cache.rejected
        assert reason in why, why


@pytest.mark.parametrize("kind", ["fifo", "device", "link to a device", "folder"])
def test_a_row_that_is_no_regular_file_is_a_miss_without_reading(tmp_path, kind):
    folder = tmp_path / "c"
    folder.mkdir()
    path = folder / f"{K1}.json"
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "folder":
        path.mkdir()
    else:
        path.symlink_to("/dev/zero")
    with CaseCache(folder) as cache:
        assert cache.get(K1) is None
        ((_, why),) = cache.rejected
        assert "not a regular file" in why, why
        if kind != "folder":
            cache.put(stored(K1))                # replaced, not written through
            assert cache.get(K1) == stored(K1) and not path.is_symlink()


@pytest.mark.parametrize("kind", ["fifo", "dangling link", "folder"])
def test_a_lock_that_is_no_regular_file_is_one_line(tmp_path, kind):
    folder = tmp_path / "c"
    folder.mkdir()
    lock = folder / ".lock"
    if kind == "fifo":
        os.mkfifo(lock)
    elif kind == "folder":
        lock.mkdir()
    else:
        lock.symlink_to(tmp_path / "made-by-the-lock")
    with pytest.raises(ValueError, match="the cache folder cannot be used: "):
        with CaseCache(folder):
            pass
    assert not (tmp_path / "made-by-the-lock").exists()


# ------------------------------------------------------------------ running
def test_a_tiny_sweep_end_to_end(tiny_table):
    tmp, sweep, table = tiny_table
    assert table["status"] == ["feasible", "feasible", "bad input", "bad input"]
    assert table["robot.layout.platform_radius"] == [0.9, 0.9, 0.7, 0.7]
    assert table["motion.targets.0"][1] == "[0.4, 0.0, -1.2]"
    assert "platform_radius" in table["reason"][2] and table["reason"][0] == ""
    assert math.isnan(table["duration"][2]) and all(t >= 0 for t in table["solve_time"])
    spec = load_sweep(sweep)
    assert table["case"] == [c.key for c in spec.cases]
    # The row agrees with the plan made here, and the plan passes the verifier
    # at 2 kHz on the stretch-compensated command.
    result = solve(problem_from_dict(spec.cases[1].data), simulate=True)
    assert result.success and table["duration"][1] == result.trajectory.duration
    s = result.trajectory.sample(2000.0)
    report = verify(problem_from_dict(spec.cases[1].data).robot, s.t, s.p, s.a, v=s.v,
                    jerk=s.j, commanded=True)
    assert report.feasible
    for name, c in result.report.constraints.items():
        assert table[f"margin_{name}"][1] == c.margin
    assert table["binding"][1] == "tension"        # a min-time swing rides tau_min
    assert table["duration"][0] < table["duration"][1]           # a shorter swing
    assert sorted(os.listdir(tmp / "r.csv.cache")) == sorted(
        [".lock"] + [f"{k}.json" for k in set(table["case"])])


def test_a_resumed_sweep_gives_the_same_table(tiny_table, cluster):
    tmp, sweep, table = tiny_table
    shutil.copytree(tmp / "r.csv.cache", tmp / "resumed.csv.cache")
    gone = table["case"][1]
    os.unlink(tmp / "resumed.csv.cache" / f"{gone}.json")            # killed while running
    (tmp / "resumed.csv.cache" / f".tmp-{gone}-99").write_text('{"ca')   # killed mid-write
    res = run("sweep", sweep, "-o", tmp / "resumed.csv", "--scheduler", cluster)
    assert res.exit_code == 0, res.output
    again = read_table(tmp / "resumed.csv")
    same_except_solve_time(table, again)
    kept = [k for k, key in enumerate(table["case"]) if key != gone]
    assert [again["solve_time"][k] for k in kept] == [table["solve_time"][k] for k in kept]
    assert not any(n.startswith(".tmp-") for n in os.listdir(tmp / "resumed.csv.cache"))


def test_a_tampered_row_runs_again_and_is_said_once(tiny_table, cluster):
    """Issue 25: a row edited to status ["feasible"], duration "fast" gave a
    TypeError after the table had been written from it."""
    tmp, sweep, table = tiny_table
    shutil.copytree(tmp / "r.csv.cache", tmp / "tampered.csv.cache")
    bad = table["case"][0]
    (tmp / "tampered.csv.cache" / f"{bad}.json").write_text(
        json.dumps({"case": bad, "status": ["feasible"], "duration": "fast"}))
    res = run("sweep", sweep, "-o", tmp / "tampered.csv", "--scheduler", cluster)
    assert res.exit_code == 0, res.output
    said = [line for line in res.output.splitlines() if "not valid" in line]
    assert len(said) == 1 and "1 stored row not valid, run again" in said[0], res.output
    same_except_solve_time(table, read_table(tmp / "tampered.csv"))


def test_parquet_holds_the_same_table(tiny_table, cluster):
    tmp, sweep, table = tiny_table
    shutil.copytree(tmp / "r.csv.cache", tmp / "r.parquet.cache")
    res = run("sweep", sweep, "-o", tmp / "r.parquet", "--scheduler", cluster,
              "--plot", tmp / "r.png")
    assert res.exit_code == 0, res.output
    back = read_table(tmp / "r.parquet")
    same_except_solve_time(back, table)
    assert back["solve_time"] == table["solve_time"]             # all from the cache
    assert (tmp / "r.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_a_real_cluster_on_loopback_gives_the_same_table(tiny_table):
    """A scheduler and a worker process on 127.0.0.1 (the worker imports
    the package afresh and compiles its own programs)."""
    from dask.distributed import LocalCluster
    tmp, sweep, table = tiny_table
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=":0", scheduler_kwargs={"dashboard": False}) as c:
        res = run("sweep", sweep, "-o", tmp / "remote.csv", "--scheduler", c.scheduler_address)
    assert res.exit_code == 0, res.output
    same_except_solve_time(table, read_table(tmp / "remote.csv"))


def test_json_reports_the_counts(tiny_table, cluster):
    import json
    tmp, sweep, _ = tiny_table
    shutil.copytree(tmp / "r.csv.cache", tmp / "j.csv.cache")
    res = run("sweep", sweep, "-o", tmp / "j.csv", "--scheduler", cluster, "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert data["statuses"] == {"feasible": 2, "bad input": 2} and data["cases"] == 4
    assert np.array_equal(read_table(tmp / "j.csv")["duration"][:2],
                          read_table(tmp / "r.csv")["duration"][:2])


def test_a_study_that_fails_before_its_first_row_leaves_no_cache(tmp_path):
    """Issue 25: a sweep refused by its scheduler left OUTPUT.cache/.lock."""
    folder = tmp_path / "new.cache"
    with pytest.raises(RuntimeError):
        with CaseCache(folder):
            raise RuntimeError("the cluster did not start")
    assert not folder.exists()
    with CaseCache(folder) as cache:               # one row stored: the folder stays
        cache.put(stored(K1))
    assert sorted(p.name for p in folder.iterdir()) == [".lock", f"{K1}.json"]
    old = tmp_path / "old.cache"
    old.mkdir()
    with pytest.raises(RuntimeError):              # a folder it did not make stays
        with CaseCache(old):
            raise RuntimeError
    assert old.is_dir()


def test_a_stored_margin_of_minus_infinity_is_kept(tmp_path):
    folder = tmp_path / "c"
    with CaseCache(folder) as cache:
        cache.put(stored(K1, status="infeasible", duration=math.nan,
                         margins={"tension": -math.inf}))
        row = cache.get(K1)
        assert row is not None and row["margins"]["tension"] == -math.inf


def test_a_study_refused_the_lock_leaves_the_other_studys_folder(tmp_path):
    folder = tmp_path / "c"
    with CaseCache(folder):                        # the first study made the folder
        with pytest.raises(ValueError, match="another study"):
            with CaseCache(folder):
                pass
        assert (folder / ".lock").is_file()
    assert not folder.exists()                     # no row: the first removes it on exit


def test_a_grid_over_the_limit_is_refused_before_its_values_are_compared(tmp_path):
    """A list of 90,000 values took 112 s to refuse when repeats were
    looked for first, pair by pair."""
    values = ", ".join(f"{1 + k * 1e-5!r}" for k in range(90_000))
    sweep = write(tmp_path, f"base: {BASE}\nvary:\n  robot.mass: [{values}]\n")
    with pytest.raises(ValueError, match="the grid has 90000 cases, over the limit"):
        load_sweep(sweep)
