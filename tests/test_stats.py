"""The typed records of a plan (planner.feasibility.stats, issue 26): frozen,
their JSON objects made from their fields, numpy values made plain."""

import dataclasses
import json

import numpy as np
import pytest

from planner.feasibility import stats
from planner.feasibility.result import Result


def test_a_record_is_frozen_and_its_json_comes_from_its_fields():
    segment = stats.PathSegment((np.int64(0), 2), np.float64(1.5), "rest", None)
    path = stats.PathStats(waypoints=3, segments=(segment,), duration_s=np.float64(2.0))
    with pytest.raises(dataclasses.FrozenInstanceError):
        path.duration_s = 1.0
    data = path.to_dict()
    assert list(data) == [f.name for f in dataclasses.fields(stats.PathStats)]
    assert data["type"] == "path" and data["duration_s"] == 2.0
    assert data["segments"] == [{"waypoints": [0, 2], "length_m": 1.5, "end": "rest",
                                 "toppra_duration_s": None}]
    assert type(data["segments"][0]["waypoints"][0]) is int
    json.dumps(data, allow_nan=False)                    # plain Python all through


def test_plain_makes_arrays_and_numpy_scalars_lists_and_numbers():
    out = stats.plain({"a": np.arange(3.0), 1: (np.bool_(True), [np.float32(0.5)])})
    assert out == {"a": [0.0, 1.0, 2.0], "1": [True, [0.5]]}
    assert type(out["1"][0]) is bool and stats.floats(np.array([[1, 2]])) == (1.0, 2.0)


def test_a_result_without_details_has_empty_ones():
    res = Result(False, None, None, "nothing")
    assert res.details == stats.PlanDetails() and res.details.motion is None
    assert res.details.to_dict()["solve"] == {"plan_time_s": 0.0, "solve_time_s": None,
                                              "ipopt_iterations": None, "solves": []}


def test_every_dimensional_field_names_its_unit():
    """One convention: no bare time or length beside a suffixed one (the
    ``solve_time`` / ``solve_time_s`` of issue 26)."""
    seen = set()
    for name in dir(stats):
        record = getattr(stats, name)
        if isinstance(record, type) and dataclasses.is_dataclass(record):
            seen.update(f.name for f in dataclasses.fields(record))
    for bare in ("solve_time", "duration", "time", "value", "dt", "period", "frequency",
                 "margin", "tension_threshold", "tracking_tolerance", "length"):
        assert bare not in seen, bare
    assert {"solve_time_s", "duration_s", "time_s", "value_N", "dt_s"} <= seen
