"""The tension rows of the smoothed motion (planner.optimize.transcription.smoothed):
their moments against quadrature, the smoothed acceleration of a planned
motion against the kernel integrated numerically, the rows held at the
solution, and their bounds under a raised tau_min."""

import copy
import dataclasses
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import planner
from planner.motions.point_to_point import PointToPointProblem
from planner.motions.point_to_point.settings import default_transcription
from planner.optimize.transcription import smoothed
from planner.optimize.transcription.cache import clear_programs

SEC7 = "problems/p2p_single_sec7.yaml"


def _quadrature(jerks, durations, half, power):
    """power int_0^h (h - u)^(power - 1) j(u) du, j piecewise constant (0 past
    the pieces), by Gauss-Legendre on each piece within [0, h] (exact for
    the polynomial there)."""
    x, w = np.polynomial.legendre.leggauss(8)
    total, start = np.zeros(3), 0.0
    for j, d in zip(jerks, durations):
        lo, hi = min(start, half), min(start + d, half)
        u = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
        total += np.asarray(j, float) * 0.5 * (hi - lo) * np.sum(
            w * power * (half - u) ** (power - 1))
        start += d
    return total


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-900, 900), st.floats(0.002, 0.05)), min_size=1, max_size=6),
       st.floats(0.01, 0.12), st.sampled_from([3, 5]))
def test_a_moment_is_the_integral_it_names(pieces, half, power):
    jerks = [np.array([j, -0.5 * j, 0.25 * j]) for j, _ in pieces]
    durations = [d for _, d in pieces]
    exact = smoothed.moment(jerks, durations, half, power, np.maximum)
    scale = 900.0 * half ** power
    assert np.allclose(exact, _quadrature(jerks, durations, half, power), atol=1e-12 * scale)


@pytest.fixture(scope="module")
def planned():
    """A swing to [0.7, 0, -1.2] on the Sec. 7 robot with the targets holding
    the smoothed pass and the tension rows the smoothed tensions, h = 0.04 s."""
    clear_programs()
    robot = planner.load_problem(SEC7).robot
    problem = PointToPointProblem(robot, [0, 0, -1.2], [[0.7, 0.0, -1.2]], stop_kernel=0.04,
                                  smoothed_tension=True)
    result = problem.solve()
    assert result.success, result.message
    n = result.details.solve.solves[-1].nodes_per_segment
    return robot, problem, result.trajectory, smoothed.reach(n, 0.04, problem.shortest_leg)


def test_the_rows_hold_the_kernel_s_acceleration_at_every_node(planned):
    """a_bar of the rows is the triangular kernel's average of the planned
    acceleration (integrated numerically, rest outside the motion), and the
    tensions there hold tau_min plus the back-off the verifier left."""
    robot, problem, traj, r = planned
    half = problem.stop_kernel
    times, states = traj.times, traj.states
    u = np.linspace(-half, half, 4001)
    weight = (half - np.abs(u)) / half ** 2
    lows = []
    for k in range(0, len(times), 3):
        t = times[k] + u
        a = traj.evaluate(np.clip(t, 0.0, traj.duration)).a
        a[(t < 0.0) | (t > traj.duration)] = 0.0
        a_bar = np.trapezoid(weight[:, None] * a, u, axis=0)
        jerks, steps = traj.jerks, np.diff(times)
        lo = [m for m in range(k - 1, k - 1 - r, -1) if m >= 0]
        hi = [m for m in range(k, k + r) if m < len(jerks)]
        _, rows_a = smoothed.smoothed_state(states[k, 0:3], states[k, 6:9], list(jerks[lo]),
                                            list(jerks[hi]), list(steps[lo]), list(steps[hi]),
                                            half, np.maximum)
        assert np.allclose(rows_a, a_bar, atol=1e-4 * max(1.0, np.abs(a).max()))
        p_rows = states[k, 0:3] + half ** 2 / 12 * states[k, 6:9]
        lows.append(robot.cable_tensions(p_rows[None], rows_a[None]).min())
    assert min(lows) >= robot.limits.tension[0] - 1e-6


def test_a_raised_tau_min_moves_the_rows_bounds_with_the_program_kept():
    robot = planner.load_problem(SEC7).robot
    tr = default_transcription(robot).with_options(
        smoothed_reach=3, nodes_per_segment=16)
    prog = tr.transcribe(robot, 2)
    block = prog._smoothed_block
    before = prog._lbg[block].copy()
    assert before.size == prog.tension_path.size * (prog.intervals + 1)
    raised = copy.copy(robot)
    lo, hi = robot.limits.tension
    raised.limits = replace(robot.limits, tension=(lo + 0.3, hi))
    prog.retune(tr, raised)
    assert np.allclose(prog._lbg[block] - before, 0.3)
    assert tr.structure() != tr.with_options(smoothed_reach=0).structure()


def test_the_ladder_holds_the_smoothed_tensions_on_wide_kernels_but_with_an_uncertainty_set(
        monkeypatch):
    """planner.solve re-plans p2p_single_sec7 for its ringing kernel with the
    rows (its first plan, for the default kernel, has none), and the
    played motion then keeps tau_min with no raise; a robot with an
    uncertainty set keeps the planned tensions' rows."""
    import importlib
    solve_module = importlib.import_module("planner.solve")
    seen = []
    real = solve_module.PLANNERS["point-to-point"]

    def spy(*args, **kw):
        seen.append((kw.get("stop_kernel", 0.0), kw.get("smoothed_tension", False)))
        return real(*args, **kw)

    monkeypatch.setitem(solve_module.PLANNERS, "point-to-point", spy)
    clear_programs()
    out = planner.solve(planner.load_problem(SEC7))
    assert out.success and seen[0] == (0.0, False)
    assert all(smooth for kernel, smooth in seen[1:]) and len(seen) > 1
    assert out.details.smoothing.backoff.tension_N == 0.0
    assert solve_module._smoothed(planner.load_problem(SEC7).robot)
    assert not solve_module._smoothed(
        planner.load_problem("problems/p2p_single_sec7_uncertain.yaml").robot)


def test_a_continuation_out_of_budget_returns_no_verified_motion(monkeypatch):
    """A continuation step solves the targets pulled towards the start: its
    motion, feasible as it may be, does not go through the plan's targets,
    so a continuation the budget ends after it gives no verified attempt."""
    import planner.motions.point_to_point.starts as starts
    robot = planner.load_problem(SEC7).robot
    problem = PointToPointProblem(robot, [0, 0, -1.2], [[0.7, 0.0, -1.2]])
    problem.attempts, problem.outcomes = [], {}
    calls = []
    monkeypatch.setattr(starts, "spent", lambda p, iterations=True: calls.append(1) or True)
    attempt = starts.continuation(problem, problem.transcription)
    assert calls and attempt is not None and attempt.intermediate and attempt.success
    assert attempt.report.feasible and not attempt.verified


def test_a_plan_with_the_rows_starts_from_its_restart_only(monkeypatch):
    """When the restart of a plan with the smoothed-tension rows gives no
    verified motion, no other start follows: the search returns its closest
    attempt (unverified), and planner.solve falls back to the plan without
    the rows."""
    import planner.motions.point_to_point.search as search
    clear_programs()
    robot = planner.load_problem(SEC7).robot
    first = PointToPointProblem(robot, [0, 0, -1.2], [[0.7, 0.0, -1.2]]).solve()
    assert first.success and first.restart is not None
    starts = []
    real = search.from_restart

    def failing(problem, restart):
        attempt = dataclasses.replace(real(problem, restart), verified=False)
        problem.attempts[-1] = attempt                  # as if the verifier refused it
        return attempt

    monkeypatch.setattr(search, "from_restart", failing)
    monkeypatch.setattr(search, "coarse_start", lambda *a, **k: starts.append(a) or None)
    problem = PointToPointProblem(robot, [0, 0, -1.2], [[0.7, 0.0, -1.2]], stop_kernel=0.04,
                                  smoothed_tension=True, restart=first.restart)
    out = problem.solve()
    assert not out.success and starts == []
    plain = PointToPointProblem(robot, [0, 0, -1.2], [[0.7, 0.0, -1.2]], stop_kernel=0.04,
                                restart=first.restart)
    plain.solve()
    assert starts                                     # without the rows the swings follow
