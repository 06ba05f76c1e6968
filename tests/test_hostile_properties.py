"""Issue 25's property-based contract: cache rows, CSV cells and file kinds
drawn by hypothesis (2,024 examples a run, derandomized) never give anything
but the documented outcome -- a valid row or a miss; a table or one line of
bad input; a refusal of what is not a regular file -- and never a traceback
or a wait."""

import json
import math
import os
import signal
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner import InputError
from planner.studies.casecache import CaseCache
from planner.export.export import ALL_COLUMNS, read_csv
from planner.files.yamlio import load_yaml

ROOT = Path(__file__).resolve().parent.parent
SETTINGS = dict(derandomize=True, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])
KEY = "a" * 64
GOOD_ROW = {"case": KEY, "status": "feasible", "reason": "", "duration": 2.5,
            "binding": "tension", "blocking": "", "margins": {"tension": 0.4},
            "solve_time": 1.0}

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-2 ** 70, 2 ** 70) | st.just(-10 ** 400)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner,
                                                                 max_size=4),
    max_leaves=12)


@st.composite
def row_bytes(draw):
    """A stored row: a valid one with a field changed, dropped or added, any
    JSON value, deep nesting, or raw bytes."""
    kind = draw(st.sampled_from(["field", "field", "drop", "value", "deep", "bytes"]))
    if kind in ("field", "drop"):
        row = dict(GOOD_ROW)
        name = draw(st.sampled_from(sorted(GOOD_ROW) + ["warm_start", "extra"]))
        if kind == "drop":
            row.pop(name, None)
        else:
            row[name] = draw(json_values)
        return json.dumps(row).encode()
    if kind == "value":
        return json.dumps(draw(json_values)).encode()
    if kind == "deep":
        n = draw(st.integers(100, 200_000))
        return b"[" * n + b"]" * draw(st.integers(0, n))
    return draw(st.binary(max_size=200))


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return tmp_path_factory.mktemp("properties")


@settings(max_examples=1000, **SETTINGS)
@given(raw=row_bytes())
def test_a_stored_row_is_valid_or_a_miss(scratch, raw):
    folder = scratch / "cache"
    folder.mkdir(exist_ok=True)
    (folder / f"{KEY}.json").write_bytes(raw)
    with CaseCache(folder) as cache:
        row = cache.get(KEY)
    if row is None:
        ((key, reason),) = cache.rejected
        assert key == KEY and reason and "\n" not in reason and len(reason) <= 200
    else:                                            # what get returns is a row
        assert json.dumps(row, sort_keys=True) == json.dumps(json.loads(raw), sort_keys=True)
        assert row["case"] == KEY and not cache.rejected
        assert row["status"] in ("feasible", "infeasible", "bad input")
        assert isinstance(row["duration"], (int, float)) and not math.isinf(row["duration"])
        assert all(isinstance(row[k], str) for k in ("reason", "binding", "blocking"))
        assert all(not isinstance(v, bool) and isinstance(v, (int, float))
                   for v in row["margins"].values())


HEADER = ",".join(ALL_COLUMNS)
CELLS = st.one_of(
    st.text(max_size=30),
    st.sampled_from(["nan", "inf", "-inf", "1e400", "-1e308", "0x10", "1_000", "", " ",
                     "1,2", "\"1\"", "\x00", "\r", "\x1b[2J", "1e-400", "+1", "--1", "١"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(0, 6000).map(lambda n: "9" * n))


@settings(max_examples=1000, **SETTINGS)
@given(row=st.integers(0, 3), column=st.integers(0, len(ALL_COLUMNS) - 1), cell=CELLS,
       ending=st.sampled_from(["\n", "\r\n", ""]))
def test_a_csv_cell_gives_a_table_or_one_line(scratch, row, column, cell, ending):
    """Four rows at 1 kHz, one cell replaced by a drawn text (the header's
    at row 0): read whole, or a ValueError of one line naming the file."""
    lines = [HEADER] + [",".join([f"{0.001 * k!r}"] + ["0"] * (len(ALL_COLUMNS) - 1))
                        for k in range(3)]
    fields = lines[row].split(",")
    fields[column] = cell
    lines[row] = ",".join(fields)
    path = scratch / "cell.csv"
    path.write_bytes((ending.join(lines) + ending).encode("utf-8", "surrogatepass"))
    try:
        columns = read_csv(path)
    except ValueError as exc:                     # InputError is a ValueError too
        text = str(exc)
        assert text.startswith(str(path)) or getattr(exc, "file", None) == str(path), text
        assert "\n" not in text and len(text) < 800, text
    else:
        assert all(np.isfinite(v).all() for v in columns.values() if hasattr(v, "dtype"))


KINDS = ["regular", "empty", "fifo", "dev-zero", "dev-null", "folder", "dangling", "loop"]


def _make(path: Path, kind: str) -> None:
    if kind == "regular":
        path.write_text("t\n0\n")
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "dev-zero":
        path.symlink_to("/dev/zero")
    elif kind == "dev-null":
        path.symlink_to("/dev/null")
    elif kind == "folder":
        path.mkdir()
    elif kind == "dangling":
        path.symlink_to(path.parent / "nowhere")
    else:
        path.symlink_to(path)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        path.rmdir()
    elif os.path.lexists(path):
        path.unlink()


@settings(max_examples=400, **SETTINGS)
@given(kind=st.sampled_from(KINDS), reader=st.sampled_from(["yaml", "csv", "row"]))
def test_a_file_of_any_kind_is_read_or_refused_at_once(scratch, kind, reader):
    folder = scratch / "kinds"
    folder.mkdir(exist_ok=True)
    path = folder / (f"{KEY}.json" if reader == "row" else "input")
    _remove(path)
    _make(path, kind)
    signal.signal(signal.SIGALRM, _too_slow)
    signal.alarm(10)                              # a blocking open fails the test, not the suite
    try:
        if reader == "yaml":
            try:
                load_yaml(path)
                assert kind in ("regular", "empty")
            except InputError as err:
                assert "\n" not in str(err) and str(path) in str(err)
                if kind not in ("regular", "empty"):
                    assert "cannot read the file" in str(err), str(err)
        elif reader == "csv":
            with pytest.raises(ValueError) as err:
                read_csv(path)
            assert "\n" not in str(err.value) and str(path) in str(err.value)
        else:
            with CaseCache(folder) as cache:
                assert cache.get(KEY) is None
                assert len(cache.rejected) == 1          # none of them is a row
    finally:
        signal.alarm(0)
        _remove(path)


def _too_slow(signum, frame):
    raise TimeoutError("a read waited 10 s: it blocks")

