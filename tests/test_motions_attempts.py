"""The point-to-point planner's record of its solves: the closest attempt,
what blocks it, the failure message and the details."""

from types import SimpleNamespace

import numpy as np

from planner.feasibility.constraints import CONSTRAINTS
from planner.motions.attempts import Attempt, badness, closest, failure, solve_details, why


def attempt(guess, success=True, violations=(), max_violation=0.0, iterations=10,
            intermediate=False):
    rep = SimpleNamespace(violations=[SimpleNamespace(name=k, margin=m,
                                                      describe=lambda k=k: f"{k} violated")
                                      for k, m in violations],
                          feasible=not violations)
    sol = SimpleNamespace(durations=np.array([0.5, 0.7]), worst="tension at cable 2",
                          extras={})
    tr = SimpleNamespace(nodes_per_segment=40, samples_per_interval=1, tension_backoff=0.1,
                         constraints=("tension",), fine_groups=("tension",))
    return Attempt(guess, success, success and not violations, "Solve_Succeeded", iterations,
                   0.25, max_violation, 1.2, sol, None, rep, intermediate, tr)


def test_closest_prefers_the_converged_attempt_of_least_relative_violation(sec7):
    small_in_newtons = attempt("a", violations=[("tension", -0.5)])
    small_in_metres = attempt("b", violations=[("cable_length", -0.001)])
    lost = attempt("c", success=False, max_violation=1e-9)
    step = attempt("d", violations=[("tension", -1e-9)], intermediate=True)
    pick = closest(sec7, [small_in_newtons, small_in_metres, lost, step])
    scales = {k: CONSTRAINTS[k].scale(sec7) for k in ("tension", "cable_length")}
    want = "a" if 0.5 / scales["tension"] < 0.001 / scales["cable_length"] else "b"
    assert pick.guess == want
    assert badness(sec7, small_in_newtons.report) == 0.5 / scales["tension"]
    assert closest(sec7, [lost, attempt("e", success=False, max_violation=1.0)]) is lost
    assert closest(sec7, [step]) is None


def test_why_and_the_failure_name_the_blocking_constraint():
    blocked = attempt("swing", violations=[("tension", -0.5)])
    assert why(blocked) == "tension violated"
    stopped = attempt("swing", success=False, max_violation=0.02)
    assert why(stopped) == ("the optimiser stopped (Solve_Succeeded) with tension at cable 2 "
                            "violated by 0.02")
    tried = [attempt("swing (coarse)"), blocked, attempt("continuation 0.5")]
    assert failure(tried, 2, blocked) == (
        "no motion through the 2 target(s) was found (3 solves from 2 initial guesses); "
        "the closest attempt (swing) is blocked by tension violated")
    assert failure([], 1, None) == ("no motion through the 1 target(s) was found "
                                    "(0 solves from 0 initial guesses)")


def test_details_count_every_solve_and_describe_the_final_one():
    tried = [attempt("swing", iterations=12), attempt("swing", iterations=-1)]
    out = solve_details("min-time", tried, tried[0], 0.0)
    assert out.solve.ipopt_iterations == 12 and out.solve.solve_time_s == 0.5
    assert [s.iterations for s in out.solve.solves] == [12, -1]
    assert out.solve.solves[0].constraint_count == 1 and out.solve.solves[0].solve_time_s == 0.25
    motion = out.motion
    assert motion.durations_s == (0.5, 0.7) and motion.duration_s == 1.2
    assert motion.nodes_per_segment == 40 and motion.start == "swing"
    assert motion.fine_groups == ("tension",) and motion.objective == "min-time"
    assert motion.min_time_duration_s is None and not motion.mirrored
    # the JSON object is made from the fields, nested records as objects
    data = out.to_dict()
    assert data["solve"]["solves"][1] == {
        "guess": "swing", "status": "Solve_Succeeded", "verified": True, "iterations": -1,
        "solve_time_s": 0.25, "duration_s": 1.2, "nodes_per_segment": 40, "constraint_count": 1}
    assert data["motion"]["type"] == "point-to-point"
    assert data["motion"]["durations_s"] == [0.5, 0.7]
    assert data["smoothing"] is None and data["simulation"] is None
    # no motion found: the objective only
    empty = solve_details("max-margin", [], None, 0.0)
    assert empty.motion.objective == "max-margin" and empty.motion.duration_s is None
    assert empty.solve.solves == () and empty.solve.ipopt_iterations == 0
