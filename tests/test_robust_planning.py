"""Robust plans: exact tension bounds over mass and CoM in the planners, the
elastic gate's worst cases of the uncertainty and the damping range, and the
smoothing back-off."""

import copy
import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import planner
from planner.export.export import csv_columns
from planner.simulate.gate import corners, elastic_gate, scenarios
from planner.feasibility.stats import GateSummary, MinTension, TrackingError
from planner.solve import (MAX_SMOOTHING, SMALL_DEFICIT, SMOOTHING_GROWTH, TENSION_OVERSHOOT,
                           Backoff, solve)
from planner.robot.uncertainty import Uncertainty

from conftest import direct_tensions

SEC7 = "problems/p2p_single_sec7.yaml"


def _problem(uncertainty):
    prob = planner.load_problem(SEC7)
    prob.robot.uncertainty = uncertainty
    prob.uncertainty = uncertainty
    return prob


def test_scenarios_are_the_corners_of_the_elastic_errors():
    robot = planner.load_problem(SEC7).robot
    assert scenarios(robot) == []
    robot.uncertainty = Uncertainty(mass=0.1, com_offset=0.01)
    assert len(scenarios(robot)) == 2            # the mass detunes the compensation
    robot.uncertainty = Uncertainty(com_offset=0.01)
    assert scenarios(robot) == []                # the rigid bounds see all of it
    robot.uncertainty = Uncertainty(mass=0.1, stiffness=0.3, length_error=0.001, winch_lag=0.005)
    cases = scenarios(robot)
    assert len(cases) == 4
    ea = robot.elasticity.stiffness
    heavy_soft = [c for c in cases if c.mass > robot.mass]
    assert all(np.allclose(c.stiffness, 0.7 * ea) and c.mass == pytest.approx(2.2)
               for c in heavy_soft)
    assert sorted(c.lag or 0.0 for c in cases) == [0.0, 0.0, 0.005, 0.005]
    lagged = [c for c in cases if c.lag]
    assert all(np.allclose(np.abs(c.length_error), 0.001) for c in lagged)
    assert np.allclose(lagged[0].length_error[0::2], -lagged[0].length_error[1::2])


def test_the_corners_are_played_at_the_nominal_damping_and_both_ends_of_the_range():
    """A corner that holds at the nominal damping ratio can ring slack on a
    robot with the same errors and less damping: the gate plays each corner
    at the ends of the damping range too."""
    robot = planner.load_problem(SEC7).robot
    robot.uncertainty = Uncertainty(mass=0.1, stiffness=0.3, length_error=0.001,
                                    winch_lag=0.005)
    cases = corners(robot)
    assert len(cases) == 4 * 3
    assert sorted({c.damping for c in cases}) == pytest.approx([0.0, 0.05, 0.2])
    base = {c.describe().replace("damping 0.05", "") for c in scenarios(robot)}
    for z in (0.0, 0.2):
        at = [c for c in cases if c.damping == z]
        assert {c.describe().replace(f"damping {z:g}", "") for c in at} == base
    # a measured range whose low end is the nominal ratio adds one end only
    robot.uncertainty = Uncertainty(mass=0.1, stiffness=0.3, damping=(0.05, 0.1))
    assert sorted({c.damping for c in corners(robot)}) == pytest.approx([0.05, 0.1])
    robot.uncertainty = Uncertainty(com_offset=0.01)
    assert corners(robot) == []


@pytest.mark.slow
def test_a_set_that_may_be_undamped_plans_and_its_ringing_corner_holds(tmp_path):
    """EA +-30 %, the mass +-10 %, a 5 ms lag, 1 mm length errors and the
    default damping range (from 0).  The undamped heavy, soft corner rang a
    cable slack while the plan's targets were held at p = target (the stop
    correction's acceleration took most of the margin, and no plan of the
    ladder held); with targets that hold the smoothed motion the plan holds
    over the set, and that corner played by ``planner simulate`` stays
    above half of tau_min."""
    text = Path("problems/p2p_single_sec7_uncertain.yaml").read_text()
    start = text.index("  # The damping ratio, measured")
    path = tmp_path / "undamped.yaml"
    path.write_text(text[:start])
    out = tmp_path / "plan.csv"
    run = subprocess.run([sys.executable, "-m", "planner", "plan", str(path), "-o", str(out)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "its 16 worst cases (damping ratio 0 to 0.2, and the uncertainty set)" in run.stdout
    corner = subprocess.run([sys.executable, "-m", "planner", "simulate", str(path), str(out),
                             "--mass", "2.2", "--stiffness", "70000", "--damping", "0",
                             "--lag", "0.005", "--json"], capture_output=True, text=True)
    assert corner.returncode == 0, corner.stderr
    assert json.loads(corner.stdout)["min_tension"] >= 0.5


def test_a_rigid_plan_holds_at_every_mass_and_centre_of_mass_of_the_set():
    """Independent check on the 6x6 system: at the corners of the set (the
    lightest and heaviest mass, the CoM 1 cm off along +-x, +-y, +-z and the
    worst direction of each sample) every tension of the plan stays in
    [tau_min, tau_max]; the nominal plan of the same motion does not."""
    unc = Uncertainty(mass=0.1, com_offset=0.01)
    robust = solve(_problem(unc), simulate=False)
    nominal = solve(_problem(None), simulate=False)
    assert robust.success and nominal.success
    assert robust.trajectory.duration > nominal.trajectory.duration
    robot = planner.load_problem(SEC7).robot
    lo, hi = robot.limits.tension

    def worst(traj):
        s = traj.sample(100)
        out = np.inf
        for m in (0.9 * robot.mass, 1.1 * robot.mass):
            for c in np.vstack([np.eye(3), -np.eye(3)]) * 0.01:
                tau = np.array([direct_tensions(robot, p, a, c, m) for p, a in zip(s.p, s.a)])
                out = min(out, (tau - lo).min(), (hi - tau).min())
        return out

    assert worst(robust.trajectory) >= -1e-3
    assert worst(nominal.trajectory) < -0.05


@pytest.mark.slow
def test_the_gate_plays_the_worst_cases_and_names_the_failing_one():
    prob = _problem(None)
    res = solve(prob)                # gated over the default damping range
    robot = prob.robot
    rows = csv_columns(robot, res.trajectory.sample(prob.output.rate))
    assert elastic_gate(robot, rows).ok
    shaky = copy.copy(robot)
    shaky.uncertainty = Uncertainty(stiffness=0.3)
    gate = elastic_gate(shaky, rows)
    assert not gate.ok
    assert "worst case of the damping range and the uncertainty" in gate.message
    assert "EA 70 kN" in gate.message
    # two corners of the stiffness at the nominal ratio and at the range's
    # two ends, four more damping ratios of the range
    assert len(gate.summary.scenarios) == 2 * 3 + 4
    assert gate.summary.low_tension_events == 0       # the nominal run held
    backoff = Backoff()
    assert backoff.widen(shaky, [], gate)
    assert backoff.smoothing == SMOOTHING_GROWTH and backoff.tension == 0.0
    assert backoff.apply(shaky) is shaky                 # no re-plan: a wider kernel only


def test_a_worst_case_widens_the_kernel_up_to_its_widest_with_or_without_winch_limits():
    """The back-off answers a worst case that goes slack (the nominal run
    holding) by widening the smoothing kernel, which every problem has: a
    robot without a winch jerk limit too."""
    from types import SimpleNamespace
    robot = planner.load_problem(SEC7).robot
    robot.winch = dataclasses.replace(robot.winch, max_jerk=None)
    lowest = MinTension(1.2, 1, 0.0)
    gate = SimpleNamespace(ok=False, summary=GateSummary(
        ok=False, min_tension=lowest, max_tracking_error=TrackingError(1e-4, 0.0),
        max_tilt_deg=0.0, slack_events=0, low_tension_events=0, tension_threshold_N=0.5,
        tracking_tolerance_m=2e-3, model="nominal", dt_s=1e-4, damping_range=(0.0, 0.2),
        damping_feedforward=0.0, feedforward_min_tension=lowest))
    b, widths = Backoff(), []
    while b.widen(robot, [], gate):
        widths.append(b.smoothing)
    assert widths[0] == SMOOTHING_GROWTH and widths[-1] == MAX_SMOOTHING
    assert np.all(np.diff(widths) > 0) and b.tension == 0.0 and b.planning() == (0.0, 0.0)
    assert "smoothing kernel 8 times as wide" in b.describe()
    assert b.record().smoothing_factor == MAX_SMOOTHING
    # at its widest, a run below the threshold raises tau_min by
    # TENSION_OVERSHOOT times the worst deficit; a run above it leaves
    # nothing to widen
    assert not b.widen(robot, [], gate) and b.tension == 0.0
    gate.summary = dataclasses.replace(gate.summary, min_tension=MinTension(0.4, 1, 0.0),
                                       low_tension_events=3)
    assert b.widen(robot, [], gate)
    assert b.tension == pytest.approx(TENSION_OVERSHOOT * 0.1 + 0.01)
    assert b.smoothing == MAX_SMOOTHING


def test_the_command_leads_an_uncertain_winch_lag():
    """With winch lags in [0, T] the drums are commanded l + (T/2) l': a winch
    lagging T/2 plays the plan (a first-order lag inverted exactly), one
    lagging 0 or T strays by (T/2) |l'|, half of what an unled command
    strays at T."""
    from planner.robot import elastic
    from planner.simulate import simulate
    prob = _problem(Uncertainty(winch_lag=0.005))
    res = solve(prob, simulate=False)
    robot = prob.robot
    s = res.trajectory.sample(prob.output.rate)
    led = elastic.command(robot, s.p, s.v, s.a, s.j, s.t)
    plain = elastic.command(planner.load_problem(SEC7).robot, s.p, s.v, s.a, s.j, s.t)
    assert elastic.winch_lead(robot) == 0.0025
    assert np.allclose(led["length"], plain["length"] + 0.0025 * plain["rate"], atol=1e-12)
    assert np.allclose(led["geometric"], plain["geometric"])
    rows = csv_columns(robot, s)
    speed = np.linalg.norm(s.v, axis=1).max()
    assert simulate(robot, rows, lag=0.0025).max_error < 5e-5
    for lag in (None, 0.005):
        assert simulate(robot, rows, lag=lag).max_error == pytest.approx(0.0025 * speed, rel=0.05)


def test_a_run_that_misses_by_little_raises_tau_min_not_the_kernel():
    """A worst run at most SMALL_DEFICIT of the threshold short of it is
    lifted by the tension back-off (a wider kernel costs rigid margin at
    every stop); one further short widens the kernel."""
    from types import SimpleNamespace
    robot = planner.load_problem(SEC7).robot

    def gate(lowest):
        low = MinTension(lowest, 1, 0.0)
        return SimpleNamespace(ok=False, summary=GateSummary(
            ok=False, min_tension=low, max_tracking_error=TrackingError(1e-4, 0.0),
            max_tilt_deg=0.0, slack_events=0, low_tension_events=1, tension_threshold_N=0.5,
            tracking_tolerance_m=2e-3, model="nominal", dt_s=1e-4, damping_range=(0.0, 0.2),
            damping_feedforward=0.0, feedforward_min_tension=low))
    near = 0.5 * (1.0 - SMALL_DEFICIT) + 1e-3
    b = Backoff()
    assert b.widen(robot, [], gate(near))
    assert b.smoothing == 1.0
    assert b.tension == pytest.approx(TENSION_OVERSHOOT * (0.5 - near) + 0.01)
    b = Backoff()
    assert b.widen(robot, [], gate(near - 2e-3))
    assert b.smoothing == SMOOTHING_GROWTH and b.tension == 0.0
