"""The programs kept for reuse: built once per key, moved on when reused,
the least recently used dropped, and emptied by clear_programs."""

from planner import Limits
from planner.optimize.transcription import cache
from planner.optimize.transcription.cache import PROGRAM_CACHE, cached, clear_programs, fingerprint

from conftest import general_robot


def test_a_key_is_built_once_then_reused_and_the_oldest_dropped():
    built, reused = [], []

    def get(key):
        return cached(key, lambda: built.append(key) or f"program {key}",
                      lambda prog: reused.append(prog))

    assert get("a") == "program a" and get("a") == "program a"
    assert built == ["a"] and reused == ["program a"]
    for k in range(PROGRAM_CACHE):
        get(k)
    assert len(cache._PROGRAMS) == PROGRAM_CACHE and "a" not in cache._PROGRAMS
    get("a")
    assert built.count("a") == 2                           # dropped, so built again


def test_clear_programs_forgets_every_program_and_each_test_starts_empty():
    assert not cache._PROGRAMS                             # conftest's fresh_programs
    cached("x", lambda: "p", lambda prog: None)
    clear_programs()
    assert not cache._PROGRAMS


def test_the_fingerprint_tells_robots_apart():
    a, same = general_robot(seed=0), general_robot(seed=0)
    assert fingerprint(a) == fingerprint(same)                 # other objects, same robot
    assert fingerprint(general_robot(seed=1)) != fingerprint(a)        # the geometry
    assert fingerprint(general_robot(seed=0, mass=4.0)) != fingerprint(a)
    assert fingerprint(general_robot(seed=0, limits=Limits(tension=(1.0, 500.0)))) \
        != fingerprint(a)


def test_a_plan_with_tau_min_raised_reuses_the_program_and_plans_as_one_built_for_it(sec7):
    """The programs' rows hold the tension limits through their bounds
    alone, so a re-plan with tau_min raised (planner.backoff.Backoff) keeps
    the programs and their solvers, and plans what programs built for the
    raised robot plan."""
    import numpy as np
    from planner.backoff import Backoff
    from planner.motions.point_to_point import plan_point_to_point
    from conftest import p2p_spec

    raised = Backoff(tension=0.3).apply(sec7)
    assert fingerprint(raised, tension=False) == fingerprint(sec7, tension=False)
    assert fingerprint(raised) != fingerprint(sec7)
    spec = p2p_spec([0.0, 0.0, -1.2], [[0.45, 0.0, -1.2]])
    plan_point_to_point(sec7, spec)
    kept = dict(cache._PROGRAMS)
    reused = plan_point_to_point(raised, spec)
    assert set(cache._PROGRAMS) == set(kept)                       # no program built anew
    assert all(cache._PROGRAMS[k] is prog for k, prog in kept.items())
    clear_programs()
    fresh = plan_point_to_point(raised, spec)
    assert reused.success and fresh.success
    t = np.linspace(0.0, fresh.trajectory.duration, 400)
    assert reused.trajectory.duration == fresh.trajectory.duration
    np.testing.assert_array_equal(reused.trajectory.evaluate(t).p, fresh.trajectory.evaluate(t).p)
    assert reused.report.feasible
