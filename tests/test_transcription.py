"""The C2 jerk transcription: the exact triple integrator, its trajectory,
and the rows IPOPT sees against numpy's tensions and cable rates."""

from dataclasses import replace

import numpy as np
import pytest

from planner.robot.kinetostatics import evaluate
from planner.motions.point_to_point import swing_guess
from planner.optimize.transcription import JerkTrajectory, JerkTranscription, flow, node_times
from planner.robot.winch import cable_rates

from conftest import START


def test_flow_is_the_exact_triple_integrator():
    rng = np.random.default_rng(2)
    x, j = rng.normal(size=9), rng.normal(size=3)
    p1, v1, a1 = flow(x, j, 0.3)
    p2, v2, a2 = flow(np.concatenate([p1, v1, a1]), j, 0.2)
    p, v, a = flow(x, j, 0.5)
    assert np.allclose(p2, p) and np.allclose(v2, v) and np.allclose(a2, a)


def test_jerk_trajectory_is_exact_and_c2():
    rng = np.random.default_rng(4)
    times = node_times([0.4, 0.6], 5)
    jerks = rng.normal(0, 10, (10, 3))
    states = [np.concatenate([[0.1, 0.2, -1.0], np.zeros(6)])]
    for k, jk in enumerate(jerks):
        states.append(np.concatenate(flow(states[-1], jk, times[k + 1] - times[k])))
    traj = JerkTrajectory(times, np.array(states), jerks)
    s = traj.evaluate(times)
    assert np.allclose(np.hstack([s.p, s.v, s.a]), np.array(states), atol=1e-14)
    t = np.linspace(0, traj.duration, 4001)
    s = traj.evaluate(t)
    h = t[1] - t[0]
    assert np.allclose(np.gradient(s.p, h, axis=0)[1:-1], s.v[1:-1], atol=1e-4)
    assert np.allclose(np.gradient(s.v, h, axis=0)[1:-1], s.a[1:-1], atol=5e-3)


def test_jerk_trajectory_is_flow_from_its_node_bit_for_bit():
    """Each sample is flow() of its interval's node (the (9, N) form on the
    node states), to the last bit, and the last node exactly at the end;
    on a random grid of unequal intervals with states off the integrator."""
    rng = np.random.default_rng(11)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.01, 0.2, 40))])
    states, jerks = rng.normal(0, 2, (41, 9)), rng.normal(0, 30, (40, 3))
    traj = JerkTrajectory(times, states, jerks)
    t = np.concatenate([rng.uniform(0, times[-1], 3000), times, [times[-1]]])
    s = traj.evaluate(t)
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, 39)
    p, v, a = flow(states[k].T, jerks[k].T, t - times[k])
    end = t >= times[-1]
    p[:, end], v[:, end], a[:, end] = (states[-1, i:i + 3, None] for i in (0, 3, 6))
    for got, want in ((s.p, p.T), (s.v, v.T), (s.a, a.T), (s.j, jerks[k])):
        assert np.array_equal(got, want)
    outside = np.concatenate([t, [-0.5, times[-1] + 0.5]])
    assert np.array_equal(traj.positions(outside), traj.evaluate(outside).p)


def test_a_motion_and_back_is_its_time_reverse_joined_c2():
    """JerkTrajectory.and_back against the reverse evaluated directly:
    q(t) = p(2T - t), with q' = -p', q'' = p'' and q''' = -p'''."""
    rng = np.random.default_rng(8)
    times = node_times([0.7], 6)
    jerks = rng.normal(0, 10, (6, 3))
    states = [np.concatenate([[0.1, 0.2, -1.0], np.zeros(6)])]
    for k, jk in enumerate(jerks):
        h = times[k + 1] - times[k]
        if k == len(jerks) - 1:               # the last jerk brings the velocity to zero
            jk[:] = -2 * (states[-1][3:6] + states[-1][6:9] * h) / h ** 2
        states.append(np.concatenate(flow(states[-1], jk, h)))
    states = np.array(states)
    with pytest.raises(ValueError, match="zero velocity"):
        JerkTrajectory(times, states + 1e-3, jerks).and_back()
    states[-1, 3:6] = 0.0                     # exactly (it is, to rounding)
    half = JerkTrajectory(times, states, jerks)
    whole = half.and_back()
    T = half.duration
    assert whole.duration == 2 * T and len(whole.jerks) == 12
    t = np.sort(rng.uniform(0, T, 200))
    out, back = half.evaluate(t), whole.evaluate(2 * T - t)
    assert np.allclose(back.p, out.p, atol=1e-12) and np.allclose(back.v, -out.v, atol=1e-12)
    assert np.allclose(back.a, out.a, atol=1e-12) and np.allclose(back.j, -out.j, atol=1e-12)
    assert np.array_equal(whole.evaluate(t).p, out.p)             # the first half unchanged
    joint = whole.evaluate([T - 1e-9, T + 1e-9])                   # continuous at the joint
    assert np.allclose(joint.p[0], joint.p[1], atol=1e-8)
    assert np.allclose(joint.a[0], joint.a[1], atol=1e-6)


def test_program_leaves_boundary_conditions_to_the_planner(sec7):
    """Dynamics and path rows only: a periodic planner adds its own closure."""
    tr = JerkTranscription(nodes_per_segment=8, constraints=("tension", "singularity_plane"))
    prog = tr.transcribe(sec7, 2)
    assert prog.X.shape == (9, 17) and prog.J.shape == (3, 16) and prog.T.shape == (2, 1)
    lo, hi = prog.variable_bounds()["X"]
    assert np.all(np.isinf(lo)) and np.all(np.isinf(hi))  # no state fixed by the transcription
    prog.subject_to(prog.X[:, -1] - prog.X[:, 0], 0.0, 0.0, "periodicity")
    prog.fix(0, "p", START)
    assert np.allclose(prog.variable_bounds()["X"][0][0:3, 0], START)
    prog.minimize(prog.jerk_energy())
    prog.bound_durations(0.5, 0.5)
    guess, legs = swing_guess(sec7, np.array([START, [0.1, 0, -1.2], START]), 1)
    sol = prog.solve(prog.guess_from(guess, [0.5, 0.5]))
    assert sol.success
    assert np.allclose(sol.x[-1], sol.x[0], atol=1e-8)   # closed orbit (here: rest)


@pytest.mark.parametrize("m", [1, 2])
def test_winch_rows_are_over_their_limits_and_violations_in_motor_units(sec7, m):
    """The rows IPOPT sees are |c rho^(i)| / limit; violations() reports them at
    the motor (rad/s, rad/s^2, rad/s^3) and the tension rows in N, against
    numpy's cable rates and tensions at every check point (the flow of each
    interval's jerk), at each interval's end (winch jerk) and at the last node.
    One leg from rest to a target outside the SEW, which it reaches moving."""
    import copy
    robot = copy.copy(sec7)
    limits = np.array([40.0, 200.0, 300.0])
    robot.winch = replace(sec7.winch, max_speed=limits[0], max_acceleration=limits[1],
                          max_jerk=limits[2])
    robot.limits = replace(sec7.limits, tension=(20.0, sec7.limits.tension[1]))
    K = 10
    tr = JerkTranscription(nodes_per_segment=K, samples_per_interval=m,
                           constraints=("tension", "winch_speed", "winch_acceleration",
                                        "winch_jerk"))
    prog = tr.transcribe(robot, 1)
    size = prog.path.size                               # 3 tension rows, then 9 winch rows
    assert np.array_equal(prog.path.scale, np.r_[np.ones(3), np.repeat(limits, 3)])
    assert np.allclose(prog.path.upper[3:], 1.0 - tr.winch_backoff)
    guess, legs = swing_guess(robot, np.array([START, [0.5, 0, -1.2]]), 1)
    viol = prog.violations(prog.guess_from(guess, legs))

    t = node_times(legs, K)
    s = guess.evaluate(t)
    x = np.hstack([s.p, s.v, s.a])
    jerk = np.diff(s.a, axis=0) / np.diff(t)[:, None]        # the program's j_k
    c = robot.winch.gear_ratio / robot.winch.effective_radius
    lo, hi = robot.limits.tension[0] + tr.tension_backoff, robot.limits.tension[1]
    keep = (1.0 - tr.winch_backoff) * limits

    def excess(x, j):
        """(N, 12): violations of the tension rows (N), then the winch rows."""
        p, v, a = x[:, 0:3], x[:, 3:6], x[:, 6:9]
        tau = evaluate(robot, p, a).tensions[:, ::2]             # sigma = 1/2: a pair's
        rates = cable_rates(robot, p, v, a, j)[1:]
        return np.hstack([np.maximum(0.0, np.maximum(lo - tau, tau - hi))]
                         + [np.maximum(0.0, np.abs(c * r) - k) for r, k in zip(rates, keep)])

    points = np.stack([excess(np.vstack(flow(x[:-1].T, jerk.T, q * np.diff(t) / m)).T, jerk)
                       for q in range(m)], axis=1)               # (K, m, 12)
    ends = excess(x[1:], jerk)[:, 9:]                            # winch jerk, (K, 3)
    last = excess(x[-1:], jerk[-1:])[0]
    h = np.diff(t)
    defects = (np.vstack(flow(x[:-1].T, jerk.T, h)).T - x[1:]) / np.repeat([1, 1, robot.gravity], 3)
    assert np.abs(defects).max() > 1e-6                        # in scaled units, as IPOPT's
    assert np.allclose(viol[:9 * K], np.abs(defects).ravel(), rtol=1e-9, atol=1e-12)
    path = viol[9 * K:9 * K + (size * m + 3) * K].reshape(K, size * m + 3)
    assert all(points[..., g].max() > 1.0 for g in (slice(0, 3), slice(3, 6), slice(6, 9),
                                                     slice(9, 12)))   # each group binds
    assert last[6:9].max() > 1.0                                 # reached moving
    assert np.allclose(path[:, :size * m].reshape(K, m, size), points, rtol=1e-9, atol=1e-9)
    assert np.allclose(path[:, size * m:], ends, rtol=1e-9, atol=1e-9)
    assert np.allclose(viol[9 * K + (size * m + 3) * K:], last, rtol=1e-9, atol=1e-9)
    # a solution names the row most violated as IPOPT sees it (winch rows over their limits)
    per = np.r_[np.tile(prog.path.scale, m), np.full(3, limits[2])]
    units = np.r_[np.ones(9 * K), np.tile(per, K), prog.path.scale]
    worst = int(np.argmax(viol / units))
    assert worst != int(np.argmax(viol))                      # not the same as in motor units
    sol = prog.solve(prog.guess_from(guess, legs), options={"ipopt.max_iter": 0})
    assert sol.max_violation == pytest.approx(viol[worst], rel=1e-9)
    assert sol.worst == prog.describe_row(worst, legs)


@pytest.mark.parametrize("m", [1, 2])
def test_fine_groups_add_their_rows_half_way_between_the_check_points(sec7, m):
    """A group in ``fine_groups`` is checked at t_k + (q + 1/2) h / m too: those
    rows follow the m check points' rows of each interval and equal numpy's
    tensions at those times; the other rows are those of the program without
    them, and a row there is described at its own time."""
    import copy
    robot = copy.copy(sec7)
    robot.limits = replace(sec7.limits, tension=(20.0, sec7.limits.tension[1]))
    K, groups = 10, ("tension", "winch_speed")
    plain = JerkTranscription(nodes_per_segment=K, samples_per_interval=m, constraints=groups)
    tr = plain.with_options(fine_groups=("tension",))
    assert tr.structure() != plain.structure()
    prog, ref = tr.transcribe(robot, 1), plain.transcribe(robot, 1)
    assert np.array_equal(prog.path.fine_rows, [0, 1, 2]) and ref.path.fine is None
    guess, legs = swing_guess(robot, np.array([START, [0.5, 0, -1.2]]), 1)
    z = prog.guess_from(guess, legs)
    viol, base = prog.violations(z), ref.violations(z)
    size = prog.path.size
    per, per0 = size * m + 3 * m, size * m
    path = viol[9 * K:9 * K + per * K].reshape(K, per)
    assert np.array_equal(path[:, :per0], base[9 * K:9 * K + per0 * K].reshape(K, per0))
    assert np.array_equal(viol[:9 * K], base[:9 * K])
    assert np.array_equal(viol[9 * K + per * K:], base[9 * K + per0 * K:])
    t = node_times(legs, K)
    s = guess.evaluate(t)
    x = np.hstack([s.p, s.v, s.a])
    jerk = np.diff(s.a, axis=0) / np.diff(t)[:, None]
    lo = robot.limits.tension[0] + tr.tension_backoff
    half = []
    for q in range(m):
        p, _, a = flow(x[:-1].T, jerk.T, (q + 0.5) * np.diff(t) / m)
        half.append(np.maximum(0.0, lo - evaluate(robot, p.T, a.T).tensions[:, ::2]))
    half = np.hstack(half)                                     # (K, 3 m)
    assert half.max() > 1.0                                    # they bind half-way
    assert np.allclose(path[:, per0:], half, rtol=1e-9, atol=1e-9)
    k, q = 4, m - 1
    row = 9 * K + k * per + per0 + 3 * q + 1
    when = t[k] + (q + 0.5) / m * (t[k + 1] - t[k])
    assert prog.describe_row(row, legs) == f"tension at cables 3, 4, t = {when:.4f} s"


@pytest.mark.parametrize("m", [1, 2])
def test_a_start_in_motion_regains_the_back_offs_along_a_ramp(sec7, m):
    """free_first_node: the first node's path rows are free; a position
    row's check point at (k + c) h of the first n / RAMP intervals is
    bounded at its limit plus (k + c) / (n / RAMP) of its back-off (the
    state a start in motion is given may lie below it); the tension and
    winch rows, later rows, and a start at rest keep the back-offs whole."""
    from planner.optimize.transcription.program import RAMP
    n = 40
    tr = JerkTranscription(nodes_per_segment=n, samples_per_interval=m,
                           constraints=("tension", "singularity_plane", "winch_speed"))
    bare = tr.with_options(length_backoff=0.0, kappa_backoff=0.0)   # plane Pi's and kappa's
    prog = tr.transcribe(sec7, 2)
    per, ramp = prog.check_row.size, n // RAMP
    full_lo = prog._path_block_values(*prog.path.bounds(tr)[0::2])
    bare_lo = prog._path_block_values(*prog.path.bounds(bare)[0::2])
    plane = np.array([prog.path.labels[r][0] == "singularity_plane" for r in prog.check_row])
    assert np.all(full_lo[:per][plane] > bare_lo[:per][plane])
    assert np.array_equal(full_lo[:per][~plane], bare_lo[:per][~plane])
    prog.free_first_node(True)
    lo = prog._lbg[prog._path_block]
    for k in range(ramp):
        w = (k + prog.check_at) / ramp
        rows = slice(k * per, (k + 1) * per)
        want = np.where(prog.check_at == 0, -np.inf, 0.0) if k == 0 else 0.0
        expect = bare_lo[rows] + w * (full_lo[rows] - bare_lo[rows]) + want
        assert np.allclose(lo[rows], expect, rtol=0, atol=1e-12)
    assert np.array_equal(lo[ramp * per:], full_lo[ramp * per:])
    prog.free_first_node(False)
    assert np.array_equal(prog._lbg[prog._path_block], full_lo)
