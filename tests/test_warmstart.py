"""Warm starts (planner.motions.warmstart): the map that carries a motion onto
other stops, its storage, and plans started from a neighbour's."""

import numpy as np
import pytest

import yaml

from planner import Robot, load_problem, verify
from planner.motions.point_to_point import PointToPointProblem
from planner.motions.point_to_point.settings import FAR_START_OPTIONS
from planner.motions.warmstart import WarmStart
from planner.problem.problem import problem_from_dict
from planner.solve import Backoff, solve
from planner.optimize.transcription import JerkTrajectory, flow, node_times

from conftest import START as REST

START = np.array(REST)


@pytest.fixture(scope="module")
def planned(sec7):
    """The min-time swing to (0.5, 0, -1.2) and back: (problem, result)."""
    problem = PointToPointProblem(sec7, START, [[0.5, 0.0, -1.2]])
    return problem, problem.solve()


def random_warm_start(rng, legs=2, n=5):
    """A warm start whose nodes obey the triple integrator exactly (built by flow)."""
    durations = rng.uniform(0.3, 1.0, legs)
    t = node_times(durations, n)
    jerks = rng.normal(0.0, 3.0, (legs * n, 3))
    states = [np.concatenate([START + rng.normal(0, 0.1, 3), rng.normal(0, 1, 6)])]
    for k, h in enumerate(np.diff(t)):
        p, v, a = flow(states[-1], jerks[k], h)
        states.append(np.concatenate([p, v, a]))
    states = np.array(states)
    stops = np.vstack([states[0, :3], states[n, :3], states[-1, :3]])
    return WarmStart(stops, durations, states, jerks, ("tension",))


def defects(ws):
    """Largest |node k+1 - flow(node k, jerk k, h)| over the intervals."""
    t = node_times(ws.durations, ws.nodes_per_segment)
    x = ws.states
    p, v, a = flow(x[:-1].T, ws.jerks.T, np.diff(t))
    return np.abs(np.vstack([p, v, a]).T - x[1:]).max()


def test_a_carried_motion_obeys_the_integrator_and_stops_at_the_new_stops():
    rng = np.random.default_rng(3)
    ws = random_warm_start(rng)
    d = ws.stops[1] - ws.stops[0]
    turn, scale = 0.4, 1.3
    c, s = np.cos(turn), np.sin(turn)
    e = np.array([scale * (c * d[0] - s * d[1]), scale * (s * d[0] + c * d[1]), 0.7 * d[2]])
    start = np.array([0.2, -0.1, -1.0])
    e_end = ws.stops[2] - ws.stops[0]
    m = np.diag([scale, scale, 0.7])
    m[:2, :2] = scale * np.array([[c, -s], [s, c]])
    stops = np.vstack([start, start + e, start + m @ e_end])
    moved = ws.moved(stops)
    assert moved is not None
    assert np.allclose(moved.stops, stops, atol=1e-12)
    n = ws.nodes_per_segment
    assert np.allclose(moved.states[[0, n, 2 * n], :3], stops, atol=1e-12)
    assert defects(moved) < 1e-12 and defects(ws) < 1e-12
    # v, a and j are carried by the same linear map (rest stays rest).
    assert np.allclose(moved.states[:, 3:6], ws.states[:, 3:6] @ m.T)
    assert np.allclose(moved.jerks, ws.jerks @ m.T)
    assert moved.durations is not None and np.array_equal(moved.durations, ws.durations)


def test_the_leading_legs_of_a_warm_start():
    ws = random_warm_start(np.random.default_rng(6), n=4)
    first = ws.leading(1)
    assert first.nodes_per_segment == 4 and np.array_equal(first.stops, ws.stops[:2])
    assert np.array_equal(first.durations, ws.durations[:1])
    assert np.array_equal(first.states, ws.states[:5])
    assert np.array_equal(first.jerks, ws.jerks[:4]) and first.constraints == ws.constraints
    assert np.array_equal(ws.leading(2).states, ws.states)


def test_stops_no_rotation_relates_are_refused():
    rng = np.random.default_rng(4)
    ws = random_warm_start(rng)
    stops = ws.stops.copy()
    stops[2] += [0.05, 0.0, 0.0]                     # the end moved, the target not
    assert ws.mapping(stops) is None
    assert ws.mapping(np.vstack([stops, stops[-1]])) is None      # another leg count
    assert ws.mapping(ws.stops) is not None
    assert np.allclose(ws.mapping(ws.stops), np.eye(3))


def test_storage_is_exact():
    ws = random_warm_start(np.random.default_rng(5))
    back = WarmStart.from_dict(ws.to_dict())
    for name in ("stops", "durations", "states", "jerks"):
        assert np.array_equal(getattr(back, name), getattr(ws, name))
    assert back.constraints == ws.constraints
    with pytest.raises(ValueError, match="not a stored warm start"):
        WarmStart.from_dict({"stops": "!!"})
    with pytest.raises(ValueError, match="legs"):
        WarmStart(ws.stops, ws.durations[:1], ws.states, ws.jerks, ())


def test_the_groups_checked_half_way_go_with_the_warm_start():
    ws = random_warm_start(np.random.default_rng(6))
    fine = WarmStart(ws.stops, ws.durations, ws.states, ws.jerks, ws.constraints,
                ("tension",))
    assert ws.fine_groups == ()
    assert WarmStart.from_dict(fine.to_dict()).fine_groups == ("tension",)
    stored = fine.to_dict()
    del stored["fine_groups"]                        # a warm start stored before the key
    assert WarmStart.from_dict(stored).fine_groups == ()
    assert fine.leading(1).fine_groups == ("tension",)
    assert fine.moved(fine.stops + [0.1, 0.0, 0.0]).fine_groups == ("tension",)


def test_the_result_warm_start_is_the_min_time_motion(planned):
    problem, result = planned
    assert result.success and result.warm_start is not None
    ws = result.warm_start
    traj = JerkTrajectory(node_times(ws.durations, ws.nodes_per_segment),
                          ws.states, ws.jerks)
    t = np.linspace(0.0, result.trajectory.duration, 57)
    assert np.allclose(traj.evaluate(t).p, result.trajectory.evaluate(t).p, atol=1e-12)
    assert np.array_equal(ws.stops, problem.stops)


def test_a_warm_start_with_its_multipliers_has_a_bounded_first_solve(sec7, planned,
                                                                     monkeypatch):
    """A carried warm start that cannot converge (the smoothing re-plans of
    the ``init`` tours ran 400 iterations) gives way to the next start after
    FAR_START_OPTIONS' 150 iterations; one that converges is not touched by it."""
    import planner.motions.point_to_point.starts as starts
    seen, real = [], starts.verified

    def spy(*args, **kwargs):
        seen.append((args[5], kwargs.get("options")))
        return real(*args, **kwargs)

    monkeypatch.setattr(starts, "verified", spy)
    _, result = planned
    res = PointToPointProblem(sec7, START, [[0.6, 0.1, -1.2]],
                              warm_start=result.warm_start).solve()
    label, options = seen[0]
    assert res.success and label == "warm start"
    assert options["ipopt.max_iter"] == FAR_START_OPTIONS["ipopt.max_iter"] == 150
    assert options["ipopt.max_hessian_perturbation"] == 1e8
    assert options["ipopt.warm_start_init_point"] == "yes"        # with its multipliers
    assert res.details.solve.solves[0].iterations < 150


def test_a_neighbours_plan_starts_the_search_and_the_plan_holds(sec7, planned):
    """From the swing to (0.5, 0, -1.2), the swing to (0.6, 0.1, -1.2): the
    warm-started start is the first solve, it needs fewer IPOPT iterations than
    the planner's own guesses, and its plan passes the verifier at 2 kHz."""
    _, result = planned
    target = [[0.6, 0.1, -1.2]]
    warm_started = PointToPointProblem(sec7, START, target, warm_start=result.warm_start)
    res = warm_started.solve()
    alone = PointToPointProblem(sec7, START, target)
    ref = alone.solve()
    assert res.success and ref.success
    assert warm_started.attempts[0].guess.startswith("warm start")
    assert res.details.motion.start == "warm start"
    assert res.details.solve.ipopt_iterations < ref.details.solve.ipopt_iterations
    s = res.trajectory.sample(2000.0)
    assert verify(sec7, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False).feasible
    assert np.allclose(res.trajectory.evaluate([res.trajectory.duration / 2]).p, target,
                       atol=1e-9)
    # The same warm start gives the same plan again.
    again = PointToPointProblem(sec7, START, target, warm_start=result.warm_start).solve()
    assert again.trajectory.duration == res.trajectory.duration


def test_a_warm_start_starts_from_its_multipliers_without_a_coarse_solve(sec7, planned):
    """The warm start of the mirrored swing carries the multipliers of its one-leg
    program; the neighbour's first solve starts from them on the warm start's grid
    (no coarse solve); without them it starts from a coarse solve, and both
    land on the same duration."""
    _, result = planned
    ws = result.warm_start
    assert ws.multipliers is not None and ws.solved_legs == 1
    back = WarmStart.from_dict(ws.to_dict())
    assert np.array_equal(back.multipliers.lam_g, ws.multipliers.lam_g)
    assert np.array_equal(back.multipliers.lam_x, ws.multipliers.lam_x)
    assert back.solved_legs == 1 and ws.leading(1).multipliers is ws.multipliers
    assert ws.leading(2).multipliers is None                  # not a 2-leg program's
    target = [[0.6, 0.1, -1.2]]
    warm = PointToPointProblem(sec7, START, target, warm_start=ws)
    res = warm.solve()
    bare = WarmStart(ws.stops, ws.durations, ws.states, ws.jerks, ws.constraints)
    cold = PointToPointProblem(sec7, START, target, warm_start=bare)
    ref = cold.solve()
    assert res.success and ref.success
    assert [a.guess for a in warm.attempts][:1] == ["warm start"]
    assert cold.attempts[0].guess == "warm start (coarse)"
    assert res.trajectory.duration == pytest.approx(ref.trajectory.duration, rel=1e-4)
    with pytest.raises(ValueError, match="multipliers"):
        WarmStart(ws.stops, ws.durations, ws.states, ws.jerks, (), (), ws.multipliers)


def test_a_warm_start_that_cannot_be_carried_is_ignored(sec7, planned):
    _, result = planned
    two = PointToPointProblem(sec7, START, [[0.5, 0.0, -1.2], [0.0, 0.5, -1.2]],
                              warm_start=result.warm_start)
    two.solve()
    assert not any(a.guess.startswith("warm start") for a in two.attempts)


def test_solve_passes_the_warm_start_and_refuses_it_for_other_motions(planned):
    _, result = planned
    problem = load_problem("problems/p2p_single_sec7.yaml")
    out = solve(problem, simulate=False, warm_start=result.warm_start)
    assert out.success and out.details.motion.start == "warm start" and out.warm_start is not None
    with pytest.raises(ValueError, match="point-to-point plans only"):
        solve(load_problem("problems/circle_sec7.yaml"), warm_start=result.warm_start)
    with pytest.raises(TypeError, match="warm_start must be a planner.motions.warmstart.WarmStart"):
        solve(problem, warm_start={"stops": []})


def test_the_iteration_budget_ends_the_search(sec7):
    """A target too far for a 60 rad/s winch: the search stops once its
    solves used the budget (a start that began under it may finish its
    coarse and fine solve, each within max_iter)."""
    from dataclasses import replace
    slow = Robot(sec7.frame, sec7.platform, sec7.mass, sec7.gravity, sec7.limits,
                 replace(sec7.winch, max_speed=60.0), sec7.home)
    problem = PointToPointProblem(slow, START, [[0.7, 0.0, -1.2]], iteration_budget=150,
                                  max_iter=100)
    assert not problem.solve().success
    used = sum(max(a.iterations, 0) for a in problem.attempts)
    assert 150 <= used <= 150 + 2 * 100


def test_a_restart_replans_the_same_stops_from_the_last_solve(sec7, planned):
    """The swing to (0.5, 0, -1.2) planned again with tau_min raised by 0.3 N
    from the plan's final solve: the restart is the first solve (no coarse
    solve before it), it passes the verifier on the narrowed limits at
    2 kHz, and it lands where the re-plan from the plan's warm start lands, in
    no more IPOPT iterations (the warm start carries the plan's multipliers too)."""
    _, result = planned
    narrowed = Backoff(tension=0.3).apply(sec7)
    target = [[0.5, 0.0, -1.2]]
    again = PointToPointProblem(narrowed, START, target, restart=result.restart)
    res = again.solve()
    ref = PointToPointProblem(narrowed, START, target, warm_start=result.warm_start).solve()
    assert res.success and ref.success and res.details.motion.start == "restart"
    assert again.attempts[0].guess == "restart" and again.attempts[0].verified
    assert res.details.solve.ipopt_iterations <= ref.details.solve.ipopt_iterations
    assert res.trajectory.duration == pytest.approx(ref.trajectory.duration, rel=1e-4)
    s = res.trajectory.sample(2000.0)
    assert verify(narrowed, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False).feasible


def test_a_restart_of_other_stops_is_ignored(sec7, planned):
    _, result = planned
    assert result.restart.fits(START[None, :] + [[0, 0, 0], [0.5, 0, 0]])
    other = PointToPointProblem(sec7, START, [[0.6, 0.0, -1.2]], restart=result.restart)
    assert not result.restart.fits(other.plan_stops)
    assert other.solve().success
    assert not any(a.guess == "restart" for a in other.attempts)


def test_a_smoothing_replan_starts_from_the_plan_it_narrows():
    """The swing to (1.1, 1.1, -1.2) rings on the elastic gate: solve plans
    it again for a wider kernel (its tension rows on the smoothed motion;
    before they were, with tau_min raised by 0.85 N too), from the first
    plan's final solve (the re-plan's first solve); the result holds and the
    restart is not passed on."""
    data = yaml.safe_load(open("problems/p2p_single_sec7.yaml"))
    data["motion"]["targets"] = [[1.1, 1.1, -1.2]]
    out = solve(problem_from_dict(data))
    assert out.success and out.details.smoothing.backoff.smoothing_factor > 1
    assert out.details.solve.solves[0].guess == "restart" and out.restart is None
