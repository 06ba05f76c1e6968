"""Property-based tests of the contract (issue 13): exit 0, 1 or 2, one line
on exit 2, no traceback, nothing written on a refusal, and clear errors
from the library.

Seeded (``derandomize``), 1,750 generated cases (450 + 180 + 600 + 400 + 120):

* problem files mutated as data (tests/test_hostile_inputs.py mutates the
  text): keys deleted, misspelt, added or holding newlines; values turned to
  other types, huge, negative, NaN, text with unprintable characters, lists
  and mappings; through ``planner validate``;
* ``plan -o`` and ``--plot`` paths of every kind, alone and together,
  relative and absolute, checked before planning (planning is replaced by
  a sentinel: a case that gets there was accepted);
* ``verify``, ``Trajectory.sample`` and ``export_csv`` called with arrays of
  random shapes and arguments of random types, against an oracle of what
  must pass.
"""

import copy
import importlib
import json
import math
import os
import shutil
import string
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner import InputError, Limits, Robot, Trajectory, Winch, export_csv, load_problem
from planner import triangle_hexagon_layout, verify
from planner.files import bounds
from planner.cli import main
from planner.problem.problem import work_estimate
from planner.files.bounds import MAX_SAMPLES

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = sorted((ROOT / "problems").glob("*.yaml"))
#: The example files as data (their comments gone: the YAML parser is the
#: slow part of validate, and mutating data is the point here).
EXAMPLES = [yaml.safe_load(p.read_text()) for p in PROBLEMS]
SETTINGS = dict(derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture,
                                       HealthCheck.filter_too_much])


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def assert_contract(res, allowed=(0, 2)):
    """Exit code in ``allowed``; on 2 one printable stderr line "planner: ..."."""
    assert res.exit_code in allowed, (res.exit_code, repr(res.exception), res.output)
    assert "Traceback" not in res.output
    if res.exit_code == 2:
        out = res.stderr.splitlines()
        assert len(out) == 1, res.stderr
        assert out[0].startswith("planner: ") and out[0].isprintable(), repr(out[0])
        return out[0]
    return None


# ------------------------------------------------------------ mutated problem data
UNPRINTABLE = ["\x00", "\x07", "\x1b", "\x7f", "\x85", "\x9b", "\ufffe", "\u2028", "\u200b",
               "\u202e", "\ufeff", "\n", "\r"]

atoms = st.one_of(
    st.sampled_from([None, True, False, "", "abc", "natural", "periodic", "1.0", "1e308",
                     ".nan", "[1, 2, 3]", 0, -1, 1, 10 ** 30, 10 ** 400, -(10 ** 400),
                     1e308, -1e308, 1e-320, math.nan, math.inf, -math.inf, 0.0, -0.0,
                     2 ** 63, 1e3 + 1e-9, 4300 * 9]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-1e4, 1e4),
    st.integers(-10 ** 6, 10 ** 6),
    st.text(st.characters(codec="utf-8"), max_size=8),
    st.tuples(st.text(string.ascii_letters, max_size=4), st.sampled_from(UNPRINTABLE),
              st.text(string.ascii_letters, max_size=4)).map("".join),
)
values = st.recursive(atoms, lambda inner: st.one_of(
    st.lists(inner, max_size=4),
    st.dictionaries(st.sampled_from(["a", "mass", "type", "u", "x y", "1"]), inner,
                    max_size=3)), max_leaves=6)


def nodes(data, path=()):
    """Every (path, value) below ``data``: dict keys and list indices."""
    out = [(path, data)]
    if isinstance(data, dict):
        for k, v in data.items():
            out += nodes(v, path + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += nodes(v, path + (i,))
    return out


def at(data, path):
    for part in path:
        data = data[part]
    return data


def misspelt(draw, key):
    key = str(key)
    kind = draw(st.sampled_from(["drop", "double", "swap", "case", "space", "char"]))
    i = draw(st.integers(0, max(0, len(key) - 1)))
    if kind == "drop":
        return key[:i] + key[i + 1:]
    if kind == "double":
        return key[:i] + key[i:i + 1] * 2 + key[i + 1:]
    if kind == "swap" and len(key) > 1:
        i = min(i, len(key) - 2)
        return key[:i] + key[i + 1] + key[i] + key[i + 2:]
    if kind == "case":
        return key.upper()
    if kind == "space":
        return " " + key
    return key[:i] + draw(st.sampled_from(UNPRINTABLE + ["_", "-", "é"])) + key[i:]


@st.composite
def mutated_problem(draw):
    """An example problem (as data) with one to three edits, as YAML text."""
    data = copy.deepcopy(draw(st.sampled_from(EXAMPLES)))
    for _ in range(draw(st.integers(1, 3))):
        path, node = draw(st.sampled_from(nodes(data)))
        kind = draw(st.sampled_from(["replace", "replace", "replace", "negate", "scale",
                                     "delete", "rename", "add", "wrap", "unwrap"]))
        if not path:
            kind = "add" if isinstance(data, dict) else "replace"
        parent = at(data, path[:-1]) if path else None
        last = path[-1] if path else None
        if kind == "replace":
            if not path:
                data = draw(values)
            else:
                parent[last] = draw(values)
        elif kind in ("negate", "scale") and isinstance(node, (int, float)) \
                and not isinstance(node, bool):
            parent[last] = -node if kind == "negate" else \
                node * draw(st.sampled_from([1e-12, 1e-3, 10.0, 1e6, 1e300]))
        elif kind == "delete" and path:
            del parent[last]
        elif kind == "rename" and isinstance(parent, dict):
            parent[misspelt(draw, last)] = parent.pop(last)
        elif kind == "add":
            target = node if isinstance(node, dict) else parent if isinstance(parent, dict) \
                else None
            if target is not None:
                target[draw(st.sampled_from(["mass", "cycles", "rate", "u", "type", "extra",
                                             "tension", "winch", "key\nwith newline"]))] \
                    = draw(values)
        elif kind == "wrap" and path:
            parent[last] = [node]
        elif kind == "unwrap" and path and isinstance(node, list) and node:
            parent[last] = node[0]
    flow = draw(st.sampled_from([False, None, True]))
    return yaml.safe_dump(data, default_flow_style=flow, sort_keys=False,
                          allow_unicode=draw(st.booleans()))


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return tmp_path_factory.mktemp("properties")


@settings(max_examples=450, **SETTINGS)
@given(text=mutated_problem())
def test_validate_keeps_its_contract_on_mutated_problem_data(scratch, text):
    """validate: exit 0 or 2 (one line naming the file); what it accepts
    loads, and its work is within the budget."""
    path = scratch / "mutated.yaml"
    path.write_text(text, encoding="utf-8")
    res = run("validate", path)
    line = assert_contract(res)
    if line is not None:
        assert str(path) in line, line
    else:
        prob = load_problem(path)
        assert work_estimate(prob.robot, prob.motion, prob.output)["load"] <= 1.0


# ------------------------------------------------------------ output paths
QUICK_TEXT = yaml.safe_dump(yaml.safe_load((ROOT / "problems" / "p2p_single_sec7.yaml")
                                           .read_text()), sort_keys=False)


class Planned(Exception):
    """Raised instead of planning: the paths were accepted."""


@pytest.fixture(scope="module")
def no_planning():
    solving = importlib.import_module("planner.solve")          # planner.solve is also the function

    def solve(*args, **kwargs):
        raise Planned()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(solving, "solve", solve)
        yield


#: Kinds of output path: name -> (makes the path in the folder, accepted).
def _kind_paths(folder: Path, name: str):
    """(path text, accepted) for kind ``name`` in ``folder`` (which holds
    p.yaml, sub/, afile, old.csv, fifo, link, dangling, hard.yaml)."""
    table = {
        "new": ("x.csv", True), "new_abs": (str(folder / "y.csv"), True),
        "existing": ("old.csv", True), "one_missing": ("made/x.csv", True),
        "spaces": ("é x.csv", True), "long_ok": ("n" * 200 + ".csv", True),
        "in_sub": ("sub/../z.csv", True), "dash": ("-", True),
        "empty": ("", False), "nul": ("a\0b.csv", False), "dot": (".", False),
        "dotdot": ("..", False), "folder": ("sub", False), "folder_slash": ("sub/", False),
        "trailing_slash": ("new.csv/", False), "problem": ("p.yaml", False),
        "problem_rel": ("./sub/../p.yaml", False), "problem_abs": (str(folder / "p.yaml"), False),
        "hardlink": ("hard.yaml", False), "symlink": ("link", False),
        "dangling": ("dangling", False), "fifo": ("fifo", False),
        "under_file": ("afile/x.csv", False), "two_missing": ("m1/m2/x.csv", False),
        "too_long": ("n" * 300 + ".csv", False), "dev_null": ("/dev/null", False),
    }
    return table[name]


KINDS = ["new", "new_abs", "existing", "one_missing", "spaces", "long_ok", "in_sub", "dash",
         "empty", "nul", "dot", "dotdot", "folder", "folder_slash", "trailing_slash", "problem",
         "problem_rel", "problem_abs", "hardlink", "symlink", "dangling", "fifo", "under_file",
         "two_missing", "too_long", "dev_null"]


def _prepare(folder: Path) -> None:
    folder.mkdir()
    (folder / "p.yaml").write_text(QUICK_TEXT)
    (folder / "sub").mkdir()
    (folder / "afile").write_text("x")
    (folder / "old.csv").write_text("t\n")
    os.mkfifo(folder / "fifo")
    os.symlink("old.csv", folder / "link")
    os.symlink("nowhere.csv", folder / "dangling")
    os.link(folder / "p.yaml", folder / "hard.yaml")


def _snapshot(folder: Path) -> dict:
    out = {}
    for p in sorted(folder.rglob("*")):
        if p.is_symlink():
            out[str(p)] = ("link", os.readlink(p))
        elif p.is_file():
            out[str(p)] = ("file", p.read_bytes())
        else:
            out[str(p)] = ("other", os.lstat(p).st_mode)
    return out


_counter = iter(range(10 ** 9))


@settings(max_examples=180, **SETTINGS)
@given(csv=st.sampled_from(KINDS + [None]), plot=st.sampled_from(KINDS + [None, "same",
                                                                          "sidecar"]),
       as_json=st.booleans())
def test_plan_refuses_bad_outputs_before_planning_and_writes_nothing(scratch, no_planning,
                                                                     csv, plot, as_json):
    folder = scratch / f"out{next(_counter)}"
    _prepare(folder)
    before = _snapshot(folder)
    args, accepted = [], True
    csv_path = None
    if csv is not None:
        csv_path, ok = _kind_paths(folder, csv)
        args += ["-o", csv_path]
        accepted &= ok and not (csv == "dash" and as_json)
    if plot is not None:
        if plot in ("same", "sidecar"):      # the CSV's path (the file's default if none)
            base = "out/p2p_single_sec7.csv" if csv_path is None else csv_path
            path = base if plot == "same" else base + ".json"
            ok = csv == "dash" and path != "-"     # -o - writes no CSV file
        else:
            path, ok = _kind_paths(folder, plot)
            ok &= plot != "dash" and (plot != csv or csv == "dash")    # not the CSV itself
        args += ["--plot", path]
        accepted &= ok
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        res = CliRunner().invoke(main, ["plan", "p.yaml", *args] + (["--json"] if as_json
                                                                     else []))
    finally:
        os.chdir(cwd)
    if accepted:
        assert isinstance(res.exception, Planned), (args, res.output)
    else:
        assert res.exit_code == 2, (args, res.exit_code, repr(res.exception), res.output)
        if not as_json:
            assert_contract(res)
        assert "Traceback" not in res.output
    assert _snapshot(folder) == before, args
    shutil.rmtree(folder)


# ------------------------------------------------------------ the API
@pytest.fixture(scope="module")
def robot():
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    return Robot(frame, platform, 2.0, limits=Limits(tension=(0.5, 200.0)),
                 winch=Winch(0.05, gear_ratio=10.0))


#: Kinds of array argument: name -> accepted by verify.
ARRAY_KINDS = {"good": True, "list": True, "int": True, "bool": True, "object_floats": True,
               "transposed": False, "short": False, "long": False, "flat": False,
               "three_d": False, "scalar": False, "empty": False, "none": False,
               "text": False, "text_array": False, "ragged": False, "mapping": False,
               "complex": False, "nan": False, "inf": False, "four_columns": False}


def make_array(kind, n, rng, column=True):
    """An argument of ``kind`` for n samples: (n, 3) when ``column``, else (n,)."""
    shape = (n, 3) if column else (n,)
    good = rng.uniform(-0.01, 0.01, shape) + ([0.0, 0.0, -1.0] if column else 0.0)
    if not column:
        good = np.linspace(0.0, 1.0, n)
    if kind == "good":
        return good
    if kind == "list":
        return good.tolist()
    if kind == "int":
        return np.rint(good).astype(int)
    if kind == "bool":
        return np.zeros(shape, dtype=bool)
    if kind == "object_floats":
        return np.array(good.tolist(), dtype=object)
    if kind == "transposed":
        return good.T if column else good[None, :]
    if kind == "short":
        return good[:-1]
    if kind == "long":
        return np.concatenate([good, good[:1]])
    if kind == "flat":
        return good.reshape(-1) if column else good.reshape(-1, 1)
    if kind == "three_d":
        return good[None]
    if kind == "scalar":
        return 1.0
    if kind == "empty":
        return np.zeros((0, 3) if column else (0,))
    if kind == "none":
        return None
    if kind == "text":
        return "abc"
    if kind == "text_array":
        return good.astype(str)
    if kind == "ragged":
        return [[0.0, 0.0], [0.0]] * n
    if kind == "mapping":
        return {"x": 1.0}
    if kind == "complex":
        return good + 1j
    if kind in ("nan", "inf"):
        bad = good.copy()
        bad.reshape(-1)[rng.integers(bad.size)] = np.nan if kind == "nan" else -np.inf
        return bad
    if kind == "four_columns":
        return np.hstack([good, good[:, :1]]) if column else np.stack([good] * 4, axis=1)
    raise KeyError(kind)


@settings(max_examples=600, **SETTINGS)
@given(n=st.integers(2, 40), seed=st.integers(0, 2 ** 16),
       kinds=st.tuples(*[st.sampled_from(list(ARRAY_KINDS))] * 5),
       optional=st.tuples(st.booleans(), st.booleans()))
def test_verify_passes_what_is_well_formed_and_names_what_is_not(robot, n, seed, kinds,
                                                                 optional):
    rng = np.random.default_rng(seed)
    names = ("t", "p", "pdd", "v", "jerk")
    args = {name: make_array(kind, n, rng, column=name != "t")
            for name, kind in zip(names, kinds)}
    # v and jerk may be left out (None is their default, not an error).
    for name, leave_out in zip(("v", "jerk"), optional):
        if leave_out:
            args[name] = None
    # Well formed: every array of a good kind, and as long as t.
    length = {"short": n - 1, "long": n + 1}
    ok = all(args[name] is None and name in ("v", "jerk")
             or (ARRAY_KINDS[k] or k in length) and length.get(k, n) == length.get(kinds[0], n)
             for name, k in zip(names, kinds)) and _increasing(args["t"])
    try:
        report = verify(robot, **args)
    except TypeError as exc:
        assert not ok and any(name in str(exc) for name in names), str(exc)
        assert "\n" not in str(exc)
    except ValueError as exc:
        assert not ok, (kinds, str(exc))
        assert isinstance(exc, InputError) and exc.key[0] in names, str(exc)
        assert "\n" not in str(exc)
    else:
        assert ok, kinds
        assert report.samples == length.get(kinds[0], n)       # as many as t holds
        assert set(report.constraints) >= {"tension", "interference"}


def _increasing(t) -> bool:
    """Whether times ``t`` increase strictly (verify refuses them otherwise:
    rounded to integers, booleans, or one appended at the end)."""
    try:
        return bool(np.all(np.diff(np.asarray(t, dtype=float).reshape(-1)) > 0))
    except (TypeError, ValueError):
        return False


def _still(t):
    return (np.tile([0.0, 0.0, -1.0], (len(t), 1)),) + (np.zeros((len(t), 3)),) * 3


rates = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.floats(1e-3, 1e5),
    st.integers(-10 ** 3, 10 ** 6), st.sampled_from([10 ** 400, -(10 ** 400), 0, True, False]),
    st.none(), st.text(max_size=5), st.lists(st.floats(1, 100), max_size=2),
    st.complex_numbers(max_magnitude=1e3), st.just(np.float32(100.0)), st.just(np.int64(50)),
    st.just(np.array(100.0)),
)


@settings(max_examples=400, **SETTINGS)
@given(duration=st.floats(1e-6, 1e4), rate=rates)
def test_sample_makes_its_rows_or_says_why_not(duration, rate):
    traj = Trajectory(duration, _still)
    real = isinstance(rate, (int, float, np.floating, np.integer)) \
        and not isinstance(rate, (bool, np.bool_))
    try:
        value = float(rate) if real else None
    except OverflowError:
        value = math.inf
    expect = real and math.isfinite(value) and value > 0 and duration * value < MAX_SAMPLES
    if expect and duration * value > 2e5:       # valid, but too slow to make here
        return
    try:
        s = traj.sample(rate)
    except TypeError as exc:
        assert not real, (rate, str(exc))
        assert "rate" in str(exc)
    except ValueError as exc:
        assert real and not expect, (rate, str(exc))
        assert "rate" in str(exc) or "samples" in str(exc)
    else:
        assert expect, rate
        assert len(s) == max(1, math.ceil(duration * value - 1e-9)) + 1
        assert s.t[-1] >= duration - 1e-9 * max(1.0, duration) and s.p.shape == (len(s), 3)


@st.composite
def export_arguments(draw, robot):
    robot_kind = draw(st.sampled_from(["good"] * 6 + ["none", "text", "no_winch"]))
    traj_kind = draw(st.sampled_from(["good"] * 6 + ["none", "array", "moving"]))
    path_kind = draw(st.sampled_from(["good"] * 6 + ["none", "int", "missing_dir", "list"]))
    rate = draw(st.one_of(st.floats(5.0, 3000.0), st.floats(allow_nan=True, allow_infinity=True),
                          st.none(), st.text(max_size=3), st.booleans(), st.just([100.0]),
                          st.integers(-5, 5000)))
    return robot_kind, traj_kind, path_kind, rate


@settings(max_examples=120, **SETTINGS)
@given(data=st.data())
def test_export_csv_writes_a_verified_pair_or_nothing(robot, scratch, data):
    robot_kind, traj_kind, path_kind, rate = data.draw(export_arguments(robot))
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    home = np.asarray(robot.home, float)
    moving = Trajectory(0.2, lambda t: (home + np.outer(t, [0.01, 0, 0]),
                                        np.tile([0.05, 0, 0], (len(t), 1)),
                                        np.zeros((len(t), 3)), np.zeros((len(t), 3))))
    still = Trajectory(0.2, lambda t: (np.tile(home, (len(t), 1)),) + (np.zeros((len(t), 3)),) * 3)
    folder = scratch / f"export{next(_counter)}"
    folder.mkdir()
    args = {
        "robot": {"good": robot, "none": None, "text": "robot.yaml",
                  "no_winch": Robot(frame, platform, 2.0)}[robot_kind],
        "trajectory": {"good": still, "none": None, "array": np.zeros((10, 3)),
                       "moving": moving}[traj_kind],
        "path": {"good": folder / "e.csv", "none": None, "int": 3,
                 "missing_dir": folder / "nope" / "e.csv", "list": [str(folder)]}[path_kind],
        "rate": rate,
    }
    good_rate = isinstance(rate, (int, float)) and not isinstance(rate, bool) \
        and math.isfinite(rate) and rate > 0
    ok = robot_kind == traj_kind == path_kind == "good" and good_rate
    too_much = ok and 0.2 * rate > bounds.MAX_SAMPLES       # refused before sampling
    if ok and 5000 < rate and not too_much:
        return                                  # valid, but slow to write here
    try:
        report = export_csv(**args, simulate=False)
    except (TypeError, ValueError) as exc:      # InputError is a ValueError
        assert not ok or too_much and "too much work" in str(exc), str(exc)
        assert "\n" not in str(exc)
        assert list(folder.iterdir()) == []
    else:
        assert ok and not too_much
        side = json.loads((folder / "e.csv.json").read_text())
        assert side["feasible"] is report.feasible is True
        assert report.samples >= 0.2 * 2000
    shutil.rmtree(folder)
