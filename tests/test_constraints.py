"""The constraint catalogue names the verifier's constraints, reads the right
limits and units, and is the only place that names a winch limit (the
package's import graph is checked in test_architecture.py)."""

import ast
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from planner import Limits, Robot, Winch, triangle_hexagon_layout, verify
from planner.feasibility.constraints import (CATALOGUE, CONSTRAINTS, POSITION_ONLY, WHERE,
                                             WINCH_ROWS, checked, limit)
from planner.optimize.transcription import GROUPS, JerkTranscription

PACKAGE = Path(__file__).resolve().parent.parent / "planner"


@pytest.fixture
def full():
    """A Sec. 7 robot with every limit set, each to a distinct value."""
    frame, platform = triangle_hexagon_layout(1.2, 0.7)
    return Robot(frame, platform, 2.0,
                 limits=Limits(tension=(0.5, 200.0), cable_length=(0.2, 5.0),
                               singularity_margin=0.07, constraint_margin=0.03,
                               cable_clearance=0.004),
                 winch=Winch(0.05, gear_ratio=10.0, max_speed=500.0, max_acceleration=1e4,
                             max_jerk=3e6))


def swing(robot, n=200):
    """A small swing under the centroid with velocity, acceleration and jerk."""
    t = np.linspace(0.0, 2.0, n)
    w = 3.0
    c = robot.plane_point - [0.0, 0.0, 0.9]
    u = np.array([0.1, 0.0, 0.0])
    p = c + np.outer(np.sin(w * t), u)
    v = np.outer(w * np.cos(w * t), u)
    a = np.outer(-w ** 2 * np.sin(w * t), u)
    j = np.outer(-w ** 3 * np.cos(w * t), u)
    return t, p, v, a, j


def test_catalogue_names_exactly_the_verifiers_constraints_in_report_order(full):
    rep = verify(full, *(swing(full)[i] for i in (0, 1, 3)), v=swing(full)[2],
                 jerk=swing(full)[4])
    assert list(rep.constraints) == [c.name for c in CATALOGUE]
    assert [c.name for c in checked(full)] == list(rep.constraints)
    assert set(CONSTRAINTS) == set(rep.constraints)


def test_checked_follows_the_samples_and_the_robot(full):
    names = [c.name for c in checked(full, velocity=False, jerk=False)]
    assert names == [c.name for c in CATALOGUE if c.order is None]
    assert "winch_jerk" not in [c.name for c in checked(full, velocity=True, jerk=False)]
    bare = Robot(full.frame, full.platform, 2.0, limits=Limits(tension=(0.5, 200.0)))
    t, p, v, a, j = swing(bare)
    rep = verify(bare, t, p, a, v=v, jerk=j)
    assert list(rep.constraints) == [c.name for c in checked(bare)]
    assert "cable_length" not in rep.constraints and "winch_speed" not in rep.constraints


def test_units_and_where_labels_match_the_verifiers(full):
    t, p, v, a, j = swing(full)
    rep = verify(full, t, p, a, v=v, jerk=j)
    for name, result in rep.constraints.items():
        assert result.unit == CONSTRAINTS[name].unit, name
        assert result.where in CONSTRAINTS[name].labels, name
    counts = {"cables": 6, "pairs": 3, "plane": 1, "quadric": 1, "cable pairs": 12, "winches": 3}
    assert {k: len(v) for k, v in WHERE.items()} == counts


def test_each_limit_reads_its_robot_field(full):
    lim, w = full.limits, full.winch
    expected = {"tension": lim.tension, "tension_ratio": (0.0, 1.0),
                "cable_length": lim.cable_length,
                "singularity_plane": lim.singularity_margin,
                "constraint_singularity": lim.constraint_margin,
                "interference": lim.cable_clearance, "winch_speed": w.max_speed,
                "winch_acceleration": w.max_acceleration, "winch_jerk": w.max_jerk}
    assert {c.name: c.limit(full) for c in CATALOGUE} == expected
    assert {c.name: c.order for c in WINCH_ROWS} == {"winch_speed": 1, "winch_acceleration": 2,
                                                      "winch_jerk": 3}
    no_winch = Robot(full.frame, full.platform, 2.0, limits=lim)
    assert all(c.limit(no_winch) is None for c in WINCH_ROWS)


@pytest.mark.parametrize("name, field, owner, delta", [
    ("singularity_plane", "singularity_margin", "limits", 0.01),
    ("constraint_singularity", "constraint_margin", "limits", 0.01),
    ("interference", "cable_clearance", "limits", 0.001),
    ("winch_speed", "max_speed", "winch", 5.0),
    ("winch_acceleration", "max_acceleration", "winch", 100.0),
    ("winch_jerk", "max_jerk", "winch", 1e4),
])
def test_the_verifiers_margin_moves_with_the_limit_the_catalogue_names(full, name, field,
                                                                       owner, delta):
    t, p, v, a, j = swing(full)
    before = verify(full, t, p, a, v=v, jerk=j)[name].margin
    part = getattr(full, owner)
    moved = Robot(full.frame, full.platform, 2.0,
                  limits=full.limits if owner != "limits" else dataclasses.replace(
                      part, **{field: getattr(part, field) + delta}),
                  winch=full.winch if owner != "winch" else dataclasses.replace(
                      part, **{field: getattr(part, field) + delta}))
    assert limit(moved, name) == pytest.approx(limit(full, name) + delta)
    after = verify(moved, t, p, a, v=v, jerk=j)[name].margin
    sign = 1.0 if owner == "winch" else -1.0          # lower bounds shrink the margin
    assert after - before == pytest.approx(sign * delta, rel=1e-6, abs=1e-9)


def test_backoffs_name_transcription_fields_and_groups_are_the_rows_with_one():
    fields = {f.name for f in dataclasses.fields(JerkTranscription)}
    for c in CATALOGUE:
        assert c.backoff is None or c.backoff in fields, c.name
    assert set(GROUPS) == {c.name for c in CATALOGUE if c.backoff is not None}
    assert set(POSITION_ONLY) == {"cable_length", "singularity_plane",
                                  "constraint_singularity", "interference"}


def test_scales_are_positive_and_keep_each_callers_numbers(full):
    for c in CATALOGUE:
        for scale in (c.scale, c.leg_scale):
            assert scale(full) > 0, c.name
        assert c.plot_scale(full)[0] > 0, c.name
    assert CONSTRAINTS["tension"].scale(full) == 1.0          # max(tau_min, 1 N)
    assert CONSTRAINTS["interference"].scale(full) == 0.001
    assert CONSTRAINTS["interference"].leg_scale(full) == 0.01
    assert CONSTRAINTS["winch_speed"].scale(full) == 500.0
    assert CONSTRAINTS["winch_jerk"].near(full) == pytest.approx(0.05 * 3e6)
    assert CONSTRAINTS["tension"].plot_scale(full)[0] == pytest.approx(99.75)


#: The modules that read the catalogue (the verifier, the transcription, the
#: planners, the plots), as patterns under planner/: none of them names a
#: winch limit field itself.
READERS = ("feasibility/verify.py", "optimize/transcription/*.py", "plots/plan.py",
           "plots/margins.py", "robot/kinetostatics.py", "robot/winch.py",
           "feasibility/result.py", "motions/baseline.py",
           "motions/path/*.py", "motions/periodic.py", "motions/periodic_opt.py",
           "motions/point_to_point/*.py", "motions/swings.py", "motions/curves.py")


def test_the_catalogues_readers_name_no_winch_limit_field():
    offenders = []
    for pattern in READERS:
        paths = sorted(PACKAGE.glob(pattern))
        assert paths, f"no module matches {pattern}: the list is out of date"
        for path in paths:
            name = path.relative_to(PACKAGE)
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Attribute) and node.attr in (
                        "max_speed", "max_acceleration", "max_jerk"):
                    offenders.append(f"{name}:{node.lineno} .{node.attr}")
                if isinstance(node, ast.Constant) and node.value in (
                        "max_speed", "max_acceleration", "max_jerk"):
                    offenders.append(f"{name}:{node.lineno} {node.value!r}")
    assert not offenders, offenders
