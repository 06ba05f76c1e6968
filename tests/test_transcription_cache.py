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
