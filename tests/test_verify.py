"""The verifier: every constraint caught, at the right cable and time."""

import importlib
import json

import numpy as np
import pytest

from planner import Limits, Robot, Winch, verify
from planner.feasibility.verify import _CROSS, _segment_distances
from planner.robot.winch import cable_rates

from conftest import below_plane, direct_tensions, general_robot


def rest(robot, n=50, depth=0.8):
    t = np.linspace(0, 1, n)
    p = np.tile(robot.plane_point - [0, 0, depth], (n, 1))
    return t, p, np.zeros((n, 3))


def test_rest_under_the_centroid_is_feasible(special):
    rep = verify(special, *rest(special))
    assert rep.feasible, rep.summary()
    assert set(rep.constraints) >= {"tension", "tension_ratio", "cable_length", "singularity_plane",
                                    "constraint_singularity", "interference"}
    json.dumps(rep.to_dict())


def test_tension_limit_names_cable_and_time(special):
    t, p, a = rest(special, 101)
    a[37] = [3.0, 0.0, 800.0]          # one violent sample: tensions far above 200 N
    rep = verify(special, t, p, a)
    c = rep["tension"]
    assert not rep.feasible and not c.satisfied
    assert c.index == 37 and c.time == pytest.approx(t[37])
    assert c.first_violation == pytest.approx(t[37])
    tau = direct_tensions(special, p[37], a[37])
    worst = int(np.argmin(np.minimum(tau - 0.5, 200.0 - tau)))
    assert c.where == f"cable {worst + 1}"
    assert c.margin == pytest.approx(np.min(np.minimum(tau - 0.5, 200.0 - tau)), rel=1e-9)
    assert rep.violations[0].name == "tension"


def test_slack_cable_outside_the_sew(special):
    t, p, a = rest(special, 10)
    p[4] = special.plane_point + [2.0, 0.0, -0.8]   # outside the prism, at rest
    rep = verify(special, t, p, a)
    assert not rep["tension"].satisfied and rep["tension"].index == 4


def test_singularity_plane_margin(special):
    t, p, a = rest(special, 10, depth=0.3)
    p[6, 2] = special.plane_point[2] - 0.01
    rep = verify(special, t, p, a)
    c = rep["singularity_plane"]
    assert c.index == 6 and c.margin == pytest.approx(0.01 - special.limits.singularity_margin)


def test_cable_length_limit(special):
    t, p, a = rest(special, 10)
    p[2] = special.plane_point - [0, 0, 4.99]
    rep = verify(special, t, p, a)
    rho = np.linalg.norm(special.astar - p[2], axis=1)
    assert rep["cable_length"].margin == pytest.approx(5.0 - rho.max())
    assert rep["cable_length"].satisfied == (rho.max() <= 5.0)
    p[2] = special.plane_point - [0, 0, 5.5]
    assert not verify(special, t, p, a)["cable_length"].satisfied


def test_segment_distance_matches_brute_force():
    robot = general_robot(3)
    rng = np.random.default_rng(4)
    p = below_plane(robot, 6, rng)
    rho = np.linalg.norm(robot.astar[None] - p[:, None], axis=2)
    got = _segment_distances(robot, p, rho.T).T
    s = np.linspace(0, 1, 601)
    for n in range(len(p)):
        for c, (i, k) in enumerate(_CROSS):
            A, B = robot.frame[i], p[n] + robot.platform[i]
            C, D = robot.frame[k], p[n] + robot.platform[k]
            P1, P2 = A + s[:, None] * (B - A), C + s[:, None] * (D - C)
            brute = np.min(np.linalg.norm(P1[:, None] - P2[None], axis=2))
            assert got[n, c] <= brute + 1e-12
            assert got[n, c] >= brute - 2e-3 * max(np.linalg.norm(B - A), np.linalg.norm(D - C))


def test_interference_names_the_closest_cables(special):
    t, p, a = rest(special, 5)
    robot = Robot(special.frame, special.platform, 2.0,
                  limits=Limits(tension=(0.5, 200.0), cable_clearance=0.5))
    rep = verify(robot, t, p, a)
    c = rep["interference"]
    rho = np.linalg.norm(robot.astar[None] - p[:, None], axis=2)
    dist = _segment_distances(robot, p, rho.T)[:, 0]
    i, k = _CROSS[int(np.argmin(dist))]
    assert not c.satisfied and c.where == f"cables {i + 1} and {k + 1}"
    assert c.margin == pytest.approx(dist.min() - 0.5)


def test_constraint_singularity_on_line_r12():
    robot = general_robot(5, limits=Limits(tension=(-1e9, 1e9), constraint_margin=0.01))
    p = np.array([robot.astar[0] + 1.5 * robot.d[0] * np.sign(-robot.d[0][2] or 1)])
    rep = verify(robot, [0.0], p, np.zeros((1, 3)))
    assert rep["constraint_singularity"].margin == pytest.approx(-0.01, abs=1e-9)


def test_cable_rates_match_finite_differences(special):
    tt = np.linspace(0, 2, 2001)
    w = 2.0
    p = np.stack([0.3 * np.cos(w * tt), 0.2 * np.sin(2 * w * tt), -0.9 + 0.1 * np.sin(w * tt)], 1)
    v = np.stack([-0.3 * w * np.sin(w * tt), 0.4 * w * np.cos(2 * w * tt),
                  0.1 * w * np.cos(w * tt)], 1)
    a = np.stack([-0.3 * w**2 * np.cos(w * tt), -0.8 * w**2 * np.sin(2 * w * tt),
                  -0.1 * w**2 * np.sin(w * tt)], 1)
    j = np.stack([0.3 * w**3 * np.sin(w * tt), -1.6 * w**3 * np.cos(2 * w * tt),
                  -0.1 * w**3 * np.cos(w * tt)], 1)
    rho, rd, rdd, rddd = cable_rates(special, p, v, a, j)
    h = tt[1] - tt[0]
    for f, df in ((rho, rd), (rd, rdd), (rdd, rddd)):
        fd = (f[2:] - f[:-2]) / (2 * h)
        assert np.max(np.abs(fd - df[1:-1])) < 1e-4 * np.abs(df).max()


def test_winch_limits_checked_when_velocity_given(special):
    t = np.linspace(0, 1, 201)
    p = special.plane_point - [0, 0, 0.8] + np.outer(0.05 * np.sin(2 * np.pi * t), [1, 0, 0])
    v = np.outer(0.05 * 2 * np.pi * np.cos(2 * np.pi * t), [1, 0, 0])
    a = np.outer(-0.05 * (2 * np.pi) ** 2 * np.sin(2 * np.pi * t), [1, 0, 0])
    slow = Robot(special.frame, special.platform, 2.0, limits=special.limits,
                 winch=Winch(0.05, gear_ratio=10.0, max_speed=1.0, max_acceleration=1e4))
    rep = verify(slow, t, p, a, v=v)
    assert "winch_speed" in rep.constraints and not rep["winch_speed"].satisfied
    rd = cable_rates(slow, p, v)[1]
    assert rep["winch_speed"].margin == pytest.approx(1.0 - 10.0 / 0.05 * np.abs(rd).max())
    assert "winch_speed" not in verify(slow, t, p, a).constraints


def test_chunking_does_not_change_the_answer(special, monkeypatch):
    rng = np.random.default_rng(6)
    n = 1000
    t = np.arange(n) * 1e-3
    p = below_plane(special, n, rng, depth=(0.2, 1.5), spread=0.8)
    a = rng.normal(0, 3, (n, 3))
    whole = verify(special, t, p, a)
    monkeypatch.setattr(importlib.import_module("planner.feasibility.verify"), "CHUNK", 37)
    chunked = verify(special, t, p, a)
    assert whole.to_dict() == chunked.to_dict()


def test_bad_arrays_rejected(special):
    with pytest.raises(ValueError):
        verify(special, [0, 1], np.zeros((3, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError):
        verify(special, [0], [[0, 0, np.nan]], [[0, 0, 0]])
