"""Monte-Carlo certificates: seeded draws within the set, the bound, Dask runs."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import planner
from planner.export.export import csv_columns
from planner.simulate.robust import Uncertainty, certify, simulate_draws, slack_upper_bound
from planner.simulate import simulate

SEC7 = "problems/p2p_single_sec7.yaml"


@pytest.fixture(scope="module")
def plan(quick_solved):
    """The robot and the plan's columns of SEC7 (planned once for the run: conftest)."""
    prob = planner.load_problem(SEC7)
    return prob.robot, csv_columns(prob.robot, quick_solved.trajectory.sample(prob.output.rate))


@settings(max_examples=60, deadline=None)
@given(mass=st.floats(0, 0.9), com=st.floats(0, 0.05), length=st.floats(0, 0.01),
       stiff=st.floats(0, 0.9), lag=st.floats(0, 0.05), run=st.integers(0, 10**6),
       seed=st.integers(0, 2**31))
def test_draws_lie_in_the_set_and_depend_only_on_seed_and_run(mass, com, length, stiff, lag,
                                                               run, seed):
    robot = planner.load_problem(SEC7).robot
    u = Uncertainty(mass, com, length, stiff, lag)
    d = u.draw(robot, run, seed)
    assert d == u.draw(robot, run, seed)
    assert abs(d["mass"] / robot.mass - 1) <= mass + 1e-12
    assert np.linalg.norm(np.array(d["com_offset"]) - robot.com_offset) <= com + 1e-12
    assert np.all(np.abs(d["length_error"]) <= length + 1e-15)
    ratio = np.array(d["stiffness"]) / robot.elasticity.stiffness
    assert np.all(np.abs(ratio - 1) <= stiff + 1e-12)
    assert 0 <= d["lag"] <= lag
    assert 0.0 <= d["damping"] <= 4 * robot.elasticity.damping     # the default range


def test_bad_uncertainty_is_refused():
    for kwargs in ({"mass": -0.1}, {"stiffness": 1.0}, {"winch_lag": math.inf},
                   {"com_offset": math.nan}):
        with pytest.raises(ValueError, match="uncertainty"):
            Uncertainty(**kwargs)


def test_clopper_pearson_bound():
    # No event in n runs: the bound solves (1 - p)^n = 0.05.
    for n in (10, 100, 1000):
        assert slack_upper_bound(0, n) == pytest.approx(1 - 0.05 ** (1 / n), rel=1e-9)
    assert slack_upper_bound(5, 5) == 1.0
    assert 0.5 < slack_upper_bound(5, 10) < 1.0


def test_a_batch_is_the_runs_simulated_one_by_one(plan):
    robot, cols = plan
    u = Uncertainty(mass=0.05, com_offset=0.005, stiffness=0.2, winch_lag=0.002)
    draws = [u.draw(robot, r, 7) for r in range(3)]
    batch = simulate_draws(robot, cols, draws)
    for d, s in zip(draws, batch):
        one = simulate(robot, cols, com_offset=d["com_offset"], stiffness=d["stiffness"],
                       length_error=d["length_error"], lag=d["lag"] or None, mass=d["mass"],
                       damping=d["damping"])
        assert s["slack"] == bool(one.slack)
        assert s["min_tension"] == pytest.approx(one.min_tension.min(), abs=1e-9)


def test_a_run_that_cannot_start_counts_as_slack(plan):
    robot, cols = plan
    draw = Uncertainty().draw(robot, 0, 0)
    draw["length_error"] = [-10.0, 0.0, 0.0, 0.0, 0.0, 0.0]       # no cable left
    good = dict(Uncertainty().draw(robot, 1, 0), damping=robot.elasticity.damping)
    out = simulate_draws(robot, cols, [draw, good])
    assert out[0]["slack"] and out[0]["min_tension"] == 0.0 and "zero" in out[0]["note"]
    assert not out[1]["slack"] and out[1]["min_tension"] > 0.5


def test_longer_cables_hang_the_platform_lower_and_it_still_holds(plan):
    robot, cols = plan
    sim = simulate(robot, cols, length_error=np.full(6, 1e-3))     # 30 times the home stretch
    assert not sim.slack and sim.min_tension.min() > 0.5


@pytest.mark.slow
def test_certificate_is_the_same_locally_and_on_a_loopback_cluster(plan):
    """One local worker, and a Dask scheduler with two worker processes on
    127.0.0.1 reached by its address (as --scheduler does): the same
    certificate for the same seed."""
    from dask.distributed import LocalCluster
    robot, cols = plan
    u = Uncertainty(mass=0.05, com_offset=0.005, stiffness=0.2, winch_lag=0.002)
    one = certify(robot, cols, u, runs=6, seed=3, workers=1)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=":0", scheduler_kwargs={"dashboard": False}) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        two = certify(robot, cols, u, runs=6, seed=3, scheduler=cluster.scheduler_address)
    assert one.to_dict() == two.to_dict()
    assert one.runs == 6 and one.seed == 3
    assert one.worst["run"] in range(6)
    assert one.min_tension["min"] <= one.min_tension["p50"]
    nominal = certify(robot, cols, Uncertainty(), runs=2, seed=0, workers=1)
    assert nominal.slack_runs == 0 and nominal.min_tension["min"] > 0.5


@pytest.mark.slow
def test_cli_certify_writes_the_certificate_into_the_sidecar(tmp_path):
    import json
    from click.testing import CliRunner
    from planner.cli import JSON_SCHEMA, main
    problem = "problems/circle_sec7_uncertain.yaml"
    csv = tmp_path / "c.csv"
    runner = CliRunner()
    assert runner.invoke(main, ["plan", problem, "-o", str(csv), "-q"]).exit_code == 0
    res = runner.invoke(main, ["certify", problem, str(csv), "--runs", "4", "--seed", "2",
                               "--workers", "2", "--max-slack-probability", "0.6", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["schema"] == JSON_SCHEMA and out["command"] == "certify" and out["error"] is None
    assert out["problem"] == problem and out["csv"] == str(csv) and out["passed"] is True
    for key in ("runs", "slack_runs", "slack_probability_upper95", "seed", "min_tension",
                "max_tracking_error", "max_tilt_deg", "worst"):
        assert key in out
    assert out["runs"] == 4 and out["seed"] == 2 and out["slack_runs"] == 0
    assert out["slack_probability_upper95"] == pytest.approx(1 - 0.05 ** 0.25)
    side = json.loads((tmp_path / "c.csv.json").read_text())
    assert side["certificate"]["min_tension"] == out["min_tension"]
    # The default threshold (1 %) cannot be met by 4 runs: exit 1, said why.
    res = runner.invoke(main, ["certify", problem, str(csv), "--runs", "4", "--workers", "1"])
    assert res.exit_code == 1 and "not certified" in res.output
    # Bad input: exit 2.
    assert runner.invoke(main, ["certify", problem, str(csv), "--runs", "0"]).exit_code == 2
    assert runner.invoke(main, ["certify", problem, str(tmp_path / "none.csv")]).exit_code == 2


def test_an_unreachable_scheduler_is_bad_input(monkeypatch):
    from planner import cluster
    from planner.errors import InputError
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 1.0)
    with pytest.raises(InputError, match="cannot reach the Dask scheduler"):
        with cluster.dask_client("tcp://127.0.0.1:9"):
            pass
    with pytest.raises(InputError, match="--scheduler"):
        with cluster.dask_client("no-such-protocol://x"):
            pass
