"""Online planning: legs from a moving platform (planner.online), started,
retargeted and appended, checked against the principle of optimality, the
kernel's closed-form shift, the assembled rows re-verified and re-simulated."""

import numpy as np
import pytest

import planner
from planner.export.export import ALL_COLUMNS
from planner.feasibility.verify import verify
from planner.motions.point_to_point import PointToPointProblem
from planner.motions.point_to_point.search import start_order
from planner.online import OnlinePlanner
from planner.motions.point_to_point.program import smoothed_pass, smoothed_speed, window_sums
from planner.online.leg import node_after, plan_leg, rest_of, way_round
from planner.online.answer import Refusal
from planner.online.planner import LATER_TAKEOVERS
from planner.online.run import RunMotion, smoothed_run
from planner.robot.elastic import smoothing_width
from planner.simulate import simulate
from planner.simulate.gate import elastic_gate_since

from conftest import START, fine_check

SEC7 = "problems/p2p_single_sec7.yaml"
TARGET = np.array([0.7, 0.0, -1.2])


@pytest.fixture(scope="module")
def swing():
    """The min-time swing out to TARGET and back, and its robot."""
    robot = planner.load_problem(SEC7).robot
    res = PointToPointProblem(robot, START, [TARGET]).solve()
    assert res.success, res.message
    return robot, res.trajectory


@pytest.mark.parametrize("at", [0.3, 0.9])
def test_a_leg_from_a_state_of_a_min_time_motion_is_the_rest_of_it(swing, at):
    """Principle of optimality: from any state a min-time motion passes, the
    min-time leg to the same target and back takes what the motion has left;
    it starts in that state exactly, reaches the target at rest and verifies."""
    robot, traj = swing
    s = traj.evaluate([at])
    leg = plan_leg(robot, (s.p[0], s.v[0], s.a[0]), TARGET, START, 1000.0)
    assert leg.result.success, leg.result.message
    motion = leg.result.trajectory
    assert motion.duration == pytest.approx(traj.duration - at, rel=2e-3)
    first = motion.evaluate([0.0])
    for name in "pva":
        assert np.allclose(getattr(first, name), getattr(s, name), atol=1e-9)
    there = motion.evaluate([leg.reach])
    assert np.allclose(there.p, TARGET, atol=1e-8) and np.abs(there.v).max() < 1e-8
    end = motion.evaluate([motion.duration])
    assert np.allclose(end.p, START, atol=1e-9) and np.abs(end.v).max() < 1e-9
    assert fine_check(robot, motion).feasible


def test_the_target_rows_put_the_smoothed_motion_on_the_target_at_rest(swing):
    """The kernel of half-width h moves a stop by (h^2 / 12) a and by the
    jerk's moments about it (``program.smoothed_pass``): the convolution of
    planner.optimize.smoothing (quadrature, computed independently) puts a
    leg planned with ``half=0`` exactly that far off the target, and one
    planned with ``half=h`` on it, at rest."""
    robot, traj = swing
    s = traj.evaluate([0.5])
    state = (s.p[0], s.v[0], s.a[0])
    width = 3.375 * smoothing_width(robot)
    h = width / 2
    for half in (0.0, h):
        leg = plan_leg(robot, state, TARGET, START, 1000.0, half=half)
        assert leg.result.success, leg.result.message
        base = leg.result.trajectory
        there = smoothed_run(RunMotion([0.0], [base]), width).evaluate([leg.reach + h])
        k = int(np.argmin(np.abs(base.times - leg.reach)))
        after = [list(base.jerks[k:]), list(base.times[k:-1] - base.times[k])]
        before = [list(base.jerks[k - 1::-1]), list(base.times[k] - base.times[k:0:-1])]
        node = base.evaluate([leg.reach])
        predicted = smoothed_pass(node.p[0], node.a[0], window_sums(*after, h, 5),
                                  window_sums(*before, h, 5), h)
        speed = smoothed_speed(window_sums(*after, h, 4), window_sums(*before, h, 4), h)
        assert np.allclose(there.p[0], predicted, atol=1e-7)
        assert np.allclose(there.v[0], speed, atol=1e-6)
        if half == 0.0:
            assert np.linalg.norm(there.p[0] - TARGET) > 1e-3      # millimetres off
        else:
            assert np.linalg.norm(there.p[0] - TARGET) < 1e-6
            assert np.linalg.norm(there.v[0]) < 1e-5


@pytest.fixture(scope="module")
def session():
    """A run: started to TARGET, retargeted mid-swing, then a leg appended."""
    op = OnlinePlanner(planner.load_problem(SEC7))
    legs = [op.start(TARGET), None, None]
    legs[1] = op.retarget([0.6, 0.25, -1.2], 0.6)
    legs[2] = op.append([0.0, 0.6, -1.2])
    for leg in legs:
        assert leg.ok, leg.error
    return op, legs


def test_each_leg_takes_over_where_the_last_one_was_without_a_jump(session):
    op, legs = session
    first, second, third = legs
    assert second.at == 0.6 and third.at == second.reach      # an append: at the pass
    for before, after in ((first, second), (second, third)):
        assert before.at < after.at <= before.reach < before.end
        # the rows before the take-over stay as they were played: the first
        # row of the new leg is the old leg's row at that time, its angles
        # to 1e-8, the rest up to what the new future changes in it (the
        # motor acceleration is a difference with the next row; an append
        # takes over between two rows)
        t_old, t_new = before.rows["t"], after.rows["t"]
        k = int(np.searchsorted(t_old, t_new[0]))
        assert t_old[k] == pytest.approx(t_new[0], abs=1e-12)
        for name in ALL_COLUMNS:
            scale = np.abs(before.rows[name]).max() + 1e-3
            exact = name in ("t", "x", "y", "z") or "theta" in name or "angle" in name
            tol = (1e-8 if exact else 1e-3 if "motor_acc" in name else 1e-4) * scale
            assert after.rows[name][0] == pytest.approx(before.rows[name][k], abs=tol), name
        # and the drums turn on as smoothly as within a leg
        for name in ("theta_12", "theta_34", "theta_56"):
            joint = np.diff(np.r_[before.rows[name][k - 3:k], after.rows[name][:4]], 2)
            inner = np.diff(before.rows[name][:k], 2)
            assert np.abs(joint).max() <= 1.5 * np.abs(inner).max() + 1e-12
    for leg in legs:
        assert leg.miss_m < 1e-6 and leg.reach < leg.end and leg.solve_ms <= leg.total_ms


def test_the_run_passes_every_target_it_keeps_at_rest(session):
    """The played run (the accepted legs joined, smoothed) passes the
    retargeted leg's target at rest: the appended leg took over at that
    pass, where the played run is still the retargeted leg's alone; the
    last leg's target too."""
    op, legs = session
    played = smoothed_run(op.run, op.width)
    last = played.evaluate([legs[2].reach])
    assert np.linalg.norm(last.p[0] - legs[2].target) < 1e-6
    assert np.linalg.norm(last.v[0]) < 1e-5
    kept = played.evaluate([legs[1].reach])
    miss = np.linalg.norm(kept.p[0] - legs[1].target)
    assert miss < 1e-6 and miss == pytest.approx(legs[2].kept_miss_m, abs=1e-12)
    assert np.linalg.norm(kept.v[0]) < 1e-5
    assert legs[0].kept_miss_m is None and legs[1].kept_miss_m is None    # start, retarget


def test_an_append_from_the_planned_reach_holds_the_pass(session):
    """The append's fallback (no leg from the pass found): from the planned
    reach, half the kernel's width before the pass, holding the running
    leg's jerk moments there (``leg.pass_window``, within
    ``program.WINDOW_TOLERANCE``); the run is taken back after."""
    op, legs = session
    point = op.checkpoint()
    r = op._running
    leg = op._from_reach([0.6, 0.0, -1.2], 0.0, (r.leg.reach, r.target))
    assert leg.ok, leg.error
    assert leg.at == pytest.approx(r.leg.reach - op.width / 2, abs=1e-9)
    played = smoothed_run(op.run, op.width).evaluate([r.leg.reach])
    miss = np.linalg.norm(played.p[0] - r.target)
    assert miss <= np.sqrt(3) * 2e-5 + 1e-9         # 20 um a coordinate, at most
    assert miss == pytest.approx(leg.kept_miss_m, abs=1e-12)
    assert np.linalg.norm(played.v[0]) <= np.sqrt(3) * 2e-3 + 1e-9
    op.rollback(point)
    assert op._running is r


def test_an_append_that_cannot_hold_the_pass_takes_over_after_it(session, monkeypatch):
    """The fallback after that: a leg taking over later, LATER_TAKEOVERS
    after the pass on the running leg's way to rest, so the played run still
    passes the running target exactly (the leg holding the moments is made
    to fail here)."""
    op, legs = session
    point = op.checkpoint()
    r = op._running
    take_over = op._take_over

    def no_held(*args, **how):
        if how.get("window") is not None:
            return Refusal("no held leg, for the test")
        return take_over(*args, **how)

    monkeypatch.setattr(op, "_take_over", no_held)
    leg = op._from_reach([0.6, 0.0, -1.2], 0.0, (r.leg.reach, r.target))
    assert leg.ok, leg.error
    assert leg.at == pytest.approx(r.leg.reach + LATER_TAKEOVERS[0], abs=1e-9)
    played = smoothed_run(op.run, op.width).evaluate([r.leg.reach])
    assert np.linalg.norm(played.p[0] - r.target) < 1e-6 and leg.kept_miss_m < 1e-6
    assert np.linalg.norm(played.v[0]) < 1e-5
    op.rollback(point)
    assert op._running is r


def test_an_append_that_cannot_take_over_in_motion_takes_over_at_rest(session, monkeypatch):
    """The last fallback that keeps the pass exact: the leg from where the
    running leg comes to rest (the legs in motion made to fail here)."""
    op, legs = session
    point = op.checkpoint()
    r = op._running
    take_over = op._take_over

    def at_rest_only(target, at, joint, state, t0, kept=None, **how):
        if np.abs(state[1]).max() > 0 or np.abs(state[2]).max() > 0:
            return Refusal("no leg in motion, for the test")
        return take_over(target, at, joint, state, t0, kept, **how)

    monkeypatch.setattr(op, "_take_over", at_rest_only)
    leg = op._from_reach([0.6, 0.0, -1.2], 0.0, (r.leg.reach, r.target))
    assert leg.ok, leg.error
    assert leg.at == pytest.approx(r.start + r.motion.duration, abs=1e-12)
    played = smoothed_run(op.run, op.width).evaluate([r.leg.reach])
    assert np.linalg.norm(played.p[0] - r.target) < 1e-6 and leg.kept_miss_m < 1e-6
    op.rollback(point)
    assert op._running is r


def test_way_round_is_the_running_legs_way_to_rest_then_a_swing(swing):
    """The first guess of a leg taking over at a node: the running motion
    from that node (its state there, to rest at the end), then a swing out
    to the new target (zero velocity) and back to rest."""
    robot, traj = swing
    k = 17
    guess, legs = way_round(robot, traj, k, [0.0, 0.6, -1.2], START)
    t = traj.times[k] + np.linspace(0.0, traj.duration - traj.times[k], 50, endpoint=False)
    ahead = guess.evaluate(t - traj.times[k])
    for name in "pva":
        assert np.allclose(getattr(ahead, name), getattr(traj.evaluate(t), name), atol=1e-12)
    assert guess.duration == pytest.approx(legs.sum(), abs=1e-12)
    there = guess.evaluate([legs[0]])
    assert np.allclose(there.p[0], [0.0, 0.6, -1.2], atol=1e-12) and np.abs(there.v).max() < 1e-9
    end = guess.evaluate([guess.duration])
    assert np.allclose(end.p[0], START, atol=1e-12)


def test_the_way_round_is_tried_after_the_swing_and_the_first_back_swing(swing):
    """The swings land in the faster optima where they converge (an append
    whose way round came right after the swing took 1.10 times the offline
    plan's time to its target, where the first back-swing finds that plan):
    a leg tries the given motion third, before the further back-swings."""
    robot, traj = swing
    state = tuple(traj.states[17][i:i + 3] for i in (0, 3, 6))
    free = PointToPointProblem(robot, state[0], [[0.0, 0.6, -1.2]], START,
                               start_velocity=state[1], start_acceleration=state[2])
    guided = PointToPointProblem(robot, state[0], [[0.0, 0.6, -1.2]], START,
                                 start_velocity=state[1], start_acceleration=state[2],
                                 guess=way_round(robot, traj, 17, [0.0, 0.6, -1.2], START))
    plain = [label for label, _ in start_order(free)]
    assert plain == ["swing", "1 back-swing(s)", "2 back-swing(s)", "continuation"]
    assert [label for label, _ in start_order(guided)] == plain[:2] + ["given motion"] + plain[2:]
    assert dict(start_order(guided))["given motion"] == 0


def test_the_way_round_is_tried_past_the_iteration_budget(swing):
    """A budget of one iteration is spent by the first start: the swings
    after it are not begun, the given motion is (an append relies on it
    when the swings fail), and nothing after it."""
    robot, traj = swing
    state = tuple(traj.states[17][i:i + 3] for i in (0, 3, 6))
    problem = PointToPointProblem(robot, state[0], [[0.0, 0.6, -1.2]], START,
                                  start_velocity=state[1], start_acceleration=state[2],
                                  guess=way_round(robot, traj, 17, [0.0, 0.6, -1.2], START),
                                  iteration_budget=1)
    problem.solve()
    tried = [a.guess for a in problem.attempts]
    assert tried[0] == "swing" and not problem.attempts[0].verified   # one unverified solve
    assert set(tried) == {"swing", "given motion"}


def test_rest_of_a_leg_is_its_motion_on_its_grid_from_a_node(swing):
    """A retarget's warm start: the running leg's motion from its node on,
    its first segment ending where it reaches its own target, on the leg's
    grid with its groups and multipliers; none from its reach on."""
    robot, traj = swing
    res = PointToPointProblem(robot, START, [TARGET]).solve()
    found, reach = res.warm_start, float(res.details.motion.durations_s[0])
    k = 11
    warm = rest_of(traj, k, reach, found, [0.7, 0.03, -1.2], START)
    assert warm.nodes_per_segment == found.nodes_per_segment
    assert warm.constraints == found.constraints and warm.multipliers is found.multipliers
    assert np.allclose(warm.durations, [reach - traj.times[k], traj.duration - reach])
    assert np.allclose(warm.states[0], traj.states[k], atol=1e-12)
    n = warm.nodes_per_segment
    assert np.allclose(warm.states[n, :3], TARGET, atol=1e-9)        # the old target
    assert np.allclose(warm.states[-1, :3], START, atol=1e-9)
    assert np.abs(warm.states[-1, 3:]).max() < 1e-9
    assert np.allclose(warm.stops[1], [0.7, 0.03, -1.2])              # the new one
    assert rest_of(traj, node_after(traj, reach), reach, found, TARGET, START) is None


def test_node_after_is_the_first_node_at_or_after_a_time(swing):
    _, traj = swing
    assert node_after(traj, traj.times[5]) == 5
    assert node_after(traj, traj.times[5] + 1e-6) == 6
    assert node_after(traj, -1.0) == 0
    assert node_after(traj, traj.duration + 1.0) == len(traj.times) - 1


def drive_rows(legs) -> dict:
    """The run the drive plays: each leg's rows up to the next one's first
    row, the last leg whole (joined here, independently of the stream)."""
    parts = []
    for leg, nxt in zip(legs, legs[1:] + [None]):
        keep = leg.rows["t"] < (nxt.rows["t"][0] if nxt else np.inf)
        parts.append({k: v[keep] for k, v in leg.rows.items()})
    return {k: np.concatenate([p[k] for p in parts]) for k in ALL_COLUMNS}


def test_the_run_the_drive_plays_holds_on_the_rigid_and_the_elastic_robot(session):
    """The rows of each leg up to the next one's take-over, and the last leg
    whole: re-verified at the rows, re-simulated at zeta 0 and 0.2."""
    op, legs = session
    rows = drive_rows(legs)
    t = rows["t"]
    assert np.allclose(np.diff(t), 1.0 / op.rate) and t[0] == 0.0
    p = np.column_stack([rows[c] for c in "xyz"])
    a = np.column_stack([rows["a" + c] for c in "xyz"])
    v = np.column_stack([rows["v" + c] for c in "xyz"])
    assert verify(op.robot, t, p, a, v=v).feasible
    assert np.allclose(p[-1], START, atol=1e-9)
    for zeta in (0.0, 0.2):
        run = simulate(op.robot, rows, damping=zeta)
        assert run.figures["min_tension"] >= 0.5 * op.robot.limits.tension[0], zeta


def test_the_gate_played_each_leg_on_from_the_run_as_it_was_played(session):
    """Each leg's gate went on from a checkpoint of the run before its
    ``at`` (planner.simulate.checkpoint) instead of playing the run whole:
    the checkpoints it kept are those of one gate over the whole run the
    drive plays (the same rows, the same states), and the elastic states
    agree to rounding."""
    op, legs = session
    rows = drive_rows(legs)
    whole: list = []
    gate = elastic_gate_since(op.robot, rows, None, whole)
    assert gate.ok
    assert [c.row for c in op._checkpoints] == [c.row for c in whole]
    assert len(whole) > 3 and legs[2].at > whole[2].time      # the last leg went on
    for a, b in zip(op._checkpoints, whole):
        assert np.allclose(a.state, b.state, rtol=0, atol=1e-9)
        assert np.array_equal(a.cmd_min, b.cmd_min) or np.allclose(a.cmd_min, b.cmd_min, atol=1e-12)


def test_a_leg_is_gated_from_the_last_checkpoint_before_it(monkeypatch):
    """The gate of a retarget goes on from the run's last checkpoint two rows
    or more before its ``at``, with the rows from there on only."""
    import planner.online.planner as online_planner
    seen = []
    real = online_planner.elastic_gate_since

    def spy(robot, rows, since, keep):
        seen.append((since, rows["t"][0]))
        return real(robot, rows, since, keep)

    monkeypatch.setattr(online_planner, "elastic_gate_since", spy)
    op = OnlinePlanner(planner.load_problem(SEC7))
    assert op.start(TARGET).ok
    turn = op.retarget([0.6, 0.25, -1.2], 0.9)
    assert turn.ok, turn.error
    (first, t0), (since, t1) = seen
    assert first is None and t0 == 0.0
    assert since is not None and since.row == 768 and t1 == since.time == 0.768
    assert since.row <= 0.9 * op.rate - 2


def test_a_retarget_nearby_starts_from_the_rest_of_the_running_leg(monkeypatch):
    """A target moved 27 cm is planned from the swings; one moved 3 cm from
    the running leg's rest (a warm start), and found."""
    import planner.online.planner as online_planner
    given = []
    real = online_planner.plan_leg

    def spy(*args, **kw):
        given.append(kw.get("warm_start"))
        return real(*args, **kw)

    monkeypatch.setattr(online_planner, "plan_leg", spy)
    op = OnlinePlanner(planner.load_problem(SEC7), simulate=False)
    assert op.start(TARGET).ok
    far = op.retarget([0.6, 0.25, -1.2], 0.6)
    assert far.ok, far.error
    near = op.retarget([0.6, 0.28, -1.2], 1.0)
    assert near.ok, near.error
    assert given[0] is None and given[1] is None and given[2] is not None
    assert np.allclose(given[2].stops[1], [0.6, 0.28, -1.2])


def test_a_retarget_before_the_first_checkpoint_is_gated_from_the_start():
    """A retarget at 0.1 s, before the run's first checkpoint (row 256):
    the gate plays the run from t = 0, and the leg is accepted."""
    op = OnlinePlanner(planner.load_problem(SEC7))
    assert op.start(TARGET).ok
    turn = op.retarget([0.6, 0.25, -1.2], 0.1)
    assert turn.ok, turn.error
    assert turn.rows["t"][0] == pytest.approx(0.1, abs=1e-12)
    assert op._checkpoints[0].row == 256


def test_a_leg_whose_rows_need_a_finer_step_is_gated_whole(monkeypatch):
    """When the rows after the checkpoint need another step (StepChanged),
    the leg's gate plays the run from its start, and its checkpoints then
    start again from there."""
    import planner.online.planner as online_planner
    from planner.simulate.checkpoint import StepChanged
    seen = []
    real = online_planner.elastic_gate_since

    def finer(robot, rows, since, keep):
        seen.append(since)
        if since is not None:
            raise StepChanged("finer")
        return real(robot, rows, since, keep)

    monkeypatch.setattr(online_planner, "elastic_gate_since", finer)
    op = OnlinePlanner(planner.load_problem(SEC7))
    assert op.start(TARGET).ok
    first = list(op._checkpoints)
    turn = op.retarget([0.6, 0.25, -1.2], 0.9)
    assert turn.ok, turn.error
    assert seen[0] is None and seen[1] is not None and seen[2] is None
    assert op._checkpoints[0].row == first[0].row and op._checkpoints[0] is not first[0]
    assert op._checkpoints[-1].time >= turn.end - 0.3


def test_refusals_are_one_line_and_leave_the_running_leg(session):
    op, legs = session
    run, running = op.run, op._running
    assert not op.start(TARGET).ok
    for at in (legs[2].at - 0.01, legs[2].reach + 1.0, float("nan")):
        answer = op.retarget([0.5, 0.0, -1.2], at)
        assert not answer.ok and "outside the running leg" in answer.error
    assert "must be a time" in op.retarget([0.5, 0.0, -1.2], "soon").error
    above = op.retarget([0.0, 0.0, 0.5], legs[2].at + 0.1)      # above plane Pi
    assert not above.ok and "\n" not in above.error and "out of reach" in above.error
    assert op.run is run and op._running is running
    fresh = OnlinePlanner(planner.load_problem(SEC7))
    assert not fresh.retarget(TARGET, 0.1).ok
    with pytest.raises(ValueError, match="point-to-point"):
        OnlinePlanner(planner.load_problem("problems/circle_sec7.yaml"))


def test_a_time_budget_refuses_a_leg_it_cannot_verify_in_time():
    """budget_ms bounds the planner: a budget no solve fits in gives a
    refusal that says so, and leaves no run; a roomy one plans as usual."""
    tight = OnlinePlanner(planner.load_problem(SEC7), simulate=False, budget_ms=1.0)
    answer = tight.start(TARGET)
    assert not answer.ok and "within the budget of 1 ms" in answer.error
    assert tight.run is None
    roomy = OnlinePlanner(planner.load_problem(SEC7), simulate=False, budget_ms=60_000)
    assert roomy.start(TARGET).ok
    with pytest.raises(ValueError, match="budget_ms"):
        OnlinePlanner(planner.load_problem(SEC7), budget_ms=0.0)


def test_a_legs_solves_give_up_a_direction_past_the_hessian_bound(sec7, monkeypatch):
    """plan_leg's problem carries HESSIAN_BOUND to every IPOPT solve."""
    import types
    import planner.online.leg as leg
    seen = {}

    class Spy:
        def __init__(self, *args, **kwargs):
            seen.update(kwargs)

        def solve(self):
            return types.SimpleNamespace(success=False, details=None)

    monkeypatch.setattr(leg, "PointToPointProblem", Spy)
    zero = np.zeros(3)
    planned = plan_leg(sec7, (np.asarray(START, float), zero, zero), [0.5, 0.0, -1.2], START,
                       1000.0)
    assert seen["hessian_bound"] == leg.HESSIAN_BOUND == 1e8 and planned.reach == 0.0


def test_prepare_builds_the_programs_of_the_requests_and_starts_no_run(monkeypatch):
    """prepare() plans a first leg and a retarget and forgets them: no run
    has started, and the same start and retarget after it build no program
    (another target may need other constraint groups, hence other programs);
    where a C compiler is, every program kept has its derivatives compiled
    (at once: their first solve was in prepare)."""
    import planner.motions.point_to_point.program as program
    from planner.optimize import compiled
    from planner.optimize.transcription.cache import _PROGRAMS
    op = OnlinePlanner(planner.load_problem(SEC7), simulate=False)
    assert op.prepare() > 0.0
    assert op.run is None and op._running is None and op._checkpoints == []
    assert _PROGRAMS and all(p.compiled for p in _PROGRAMS.values()) == compiled.available()
    built = []
    real = program.build_program
    monkeypatch.setattr(program, "build_program",
                        lambda *args, **kw: built.append(args) or real(*args, **kw))
    first = op.start(TARGET)
    assert first.ok, first.error
    turn = op.retarget(TARGET, 0.5 * (first.at + first.reach))
    assert turn.ok, turn.error
    assert built == []
    started = OnlinePlanner(planner.load_problem(SEC7), simulate=False)
    assert started.start(TARGET).ok
    run = started.run
    assert started.prepare() >= 0.0 and started.run is run


def test_a_retarget_to_the_running_target_is_the_rest_of_the_running_leg():
    """By the principle of optimality, the min-time leg from a state of the
    running leg to its own target is the rest of that leg.  p2p_general's
    first leg dips below its plane-Pi back-off between its nodes; half-way,
    a leg on its own grid would meet such a dip at a check point, with no
    time to climb back (infeasible, every start failing).  With the
    back-offs ramped in from the given state it is found from the rest of
    the running leg, and reaches the target no later."""
    op = OnlinePlanner(planner.load_problem("problems/p2p_general.yaml"), simulate=False)
    goal = op.targets[0]
    first = op.start(goal)
    assert first.ok, first.error
    at = 0.5 * (first.at + first.reach)
    turn = op.retarget(goal, at)
    assert turn.ok, turn.error
    assert turn.reach - turn.at <= first.reach - turn.at + 1e-3


def test_the_rest_of_a_two_leg_plan_carries_its_multipliers_in_time(swing):
    """A retarget's warm start from a leg whose final solve has both its
    segments: the multipliers are those of that solve carried onto the
    rest's nodes (node k of the leg is node 0 of the rest), not the leg's
    taken node by node; the same-target leg from there is found from them
    in fewer iterations, and it is the rest of the leg."""
    robot, traj = swing
    res = PointToPointProblem(robot, START, [TARGET], mirror=False).solve()
    assert res.success, res.message
    traj, solved = res.trajectory, res.restart
    found, reach = res.warm_start, float(res.details.motion.durations_s[0])
    assert found.solved_legs == solved.program.segments == 2
    k = 20
    raw = rest_of(traj, k, reach, found, TARGET, START)
    warm = rest_of(traj, k, reach, found, TARGET, START, solved)
    assert raw.multipliers is found.multipliers
    assert warm.multipliers.lam_g.shape == found.multipliers.lam_g.shape
    # the dynamics' multipliers (first block) at the rest's first interval:
    # the leg's at its node k
    off, size, block = solved.program._gblocks[0]
    assert block[0] == "dynamics"
    lam = solved.solution.lam_g[off:off + size].reshape(-1, 9)
    assert np.allclose(warm.multipliers.lam_g[off:off + 9], lam[k], rtol=0, atol=1e-12)
    s = traj.states[k]
    legs = [plan_leg(robot, (s[0:3], s[3:6], s[6:9]), TARGET, START, 1000.0, warm_start=w)
            for w in (raw, warm)]
    assert all(leg.result.success for leg in legs)
    its = [leg.result.details.solve.ipopt_iterations for leg in legs]
    assert its[1] < its[0]
    assert legs[1].reach == pytest.approx(reach - traj.times[k], abs=2e-3)
