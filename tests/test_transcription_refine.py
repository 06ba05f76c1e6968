"""The one verify-and-refine mechanism: the two presets' next transcription
worked out by hand from a report, and the loop's stopping rules."""

from types import SimpleNamespace

import pytest

from planner.feasibility.constraints import CONSTRAINTS
from planner.optimize.transcription import BASE_GROUPS, GROUPS, JerkTranscription
from planner.optimize.transcription.refine import (MIN_RAISE, PERIODIC, POINT_TO_POINT, Refinement,
                                         solve_refined)


def report(**margins):
    """A rejected motion's report: the violated constraints and their margins."""
    return SimpleNamespace(violations=[SimpleNamespace(name=k, margin=m)
                                       for k, m in margins.items()])


TR = JerkTranscription(nodes_per_segment=40, tension_backoff=0.1, constraints=BASE_GROUPS)


def test_periodic_adds_a_left_out_group_alone():
    new = PERIODIC.next(TR, report(tension=-0.3, cable_length=-0.01), None)
    assert new.constraints == ("tension", "singularity_plane", "cable_length",
                               "winch_speed", "winch_acceleration")
    assert new.tension_backoff == TR.tension_backoff and new.nodes_per_segment == 40


def test_periodic_doubles_every_back_off_whatever_was_violated():
    for rep in (report(tension=-1e-4), report(interference=-0.01)):
        new = PERIODIC.next(TR, rep, None)
        assert new.tension_backoff == pytest.approx(2 * 0.1 + 0.05)
        assert new.length_backoff == pytest.approx(2 * 1e-3 + 0.005)
        assert new.winch_backoff == pytest.approx(2 * 0.01 + 0.01)
        assert new.kappa_backoff == TR.kappa_backoff and new.constraints == TR.constraints
    top = PERIODIC.next(TR.with_options(winch_backoff=0.15), report(tension=-1.0), None)
    assert top.winch_backoff == 0.2                             # capped


def test_point_to_point_adds_groups_and_measures_back_offs_in_one_round(sec7):
    speed = CONSTRAINTS["winch_speed"].limit(sec7)
    raised = set()
    new = POINT_TO_POINT.next(TR, report(cable_length=-0.01, tension=-0.2,
                                         winch_speed=-0.02 * speed), sec7, raised)
    assert "cable_length" in new.constraints
    assert new.tension_backoff == pytest.approx(0.1 + 1.5 * 0.2)
    assert new.winch_backoff == pytest.approx(0.01 + 1.5 * 0.02)
    assert new.nodes_per_segment == 40 and raised == {"tension", "winch_speed"}
    # the same group again: the grid is refined instead, and starts afresh
    finer = POINT_TO_POINT.next(new, report(tension=-0.01), sec7, raised)
    assert finer.nodes_per_segment == 80 and finer.tension_backoff == new.tension_backoff
    assert raised == set()


def test_point_to_point_refines_the_grid_on_a_large_violation_up_to_its_finest(sec7):
    big = report(tension=-1.0)                                  # > 3 back-offs of 0.1 N
    assert POINT_TO_POINT.next(TR, big, sec7).nodes_per_segment == 80
    finest = TR.with_options(nodes_per_segment=POINT_TO_POINT.max_nodes_per_segment,
                             fine_groups=("tension",))       # nothing finer left
    kept = POINT_TO_POINT.next(finest, big, sec7)
    assert kept.nodes_per_segment == finest.nodes_per_segment
    assert kept.tension_backoff == pytest.approx(0.1 + 1.5)       # the back-off instead
    assert POINT_TO_POINT.next(finest, report(tension=-0.1), sec7, {"tension"}) \
        .tension_backoff == pytest.approx(0.1 + 0.15)
    # A dip far smaller than the back-off still raises it by a quarter of
    # itself (MIN_RAISE), not by 1.5 times the dip (the Sec. 7 reach map had
    # points left "blocked" by dips of 1e-5 N, round after round).
    assert POINT_TO_POINT.next(finest, report(tension=-1e-5), sec7, {"tension"}) \
        .tension_backoff == pytest.approx(0.1 * (1 + MIN_RAISE))


def test_point_to_point_checks_a_violated_group_half_way_on_the_finest_grid(sec7):
    nodes = TR.with_options(samples_per_interval=1)
    assert POINT_TO_POINT.next(nodes, report(tension=-1.0), sec7).nodes_per_segment == 80
    finest = nodes.with_options(nodes_per_segment=POINT_TO_POINT.max_nodes_per_segment)
    raised = {"winch_speed"}
    fine = POINT_TO_POINT.next(finest, report(tension=-1.0), sec7, raised)
    assert fine.nodes_per_segment == finest.nodes_per_segment
    assert fine.fine_groups == ("tension",) and fine.samples_per_interval == 1
    assert fine.tension_backoff == finest.tension_backoff and raised == set()
    # checked half-way already: the back-off is what is left to raise
    again = POINT_TO_POINT.next(fine, report(tension=-1.0), sec7)
    assert again.fine_groups == ("tension",)
    assert again.tension_backoff == pytest.approx(0.1 + 1.5)
    # another group joins, in row order; a left-out group is added, not fine
    speed = CONSTRAINTS["winch_speed"].limit(sec7)
    both = POINT_TO_POINT.next(fine, report(winch_speed=-0.5 * speed, cable_length=-0.01),
                               sec7, {"winch_speed"})
    assert both.fine_groups == ("tension", "winch_speed")
    assert "cable_length" in both.constraints
    # a refinement without that last step keeps to the back-offs
    plain = Refinement(backoffs="measured", missing_alone=False, outside_ends=True,
                       max_nodes_per_segment=80)
    kept = plain.next(finest, report(tension=-1.0), sec7)
    assert kept.fine_groups == () and kept.tension_backoff == pytest.approx(0.1 + 1.5)


def test_point_to_point_gives_up_on_what_no_group_cures(sec7):
    assert POINT_TO_POINT.next(TR, report(tension=-0.2, interference=-0.01), sec7) is None


def test_an_unknown_back_off_rule_is_refused():
    with pytest.raises(ValueError, match="back-off rule 'halved'"):
        Refinement(backoffs="halved", missing_alone=True, outside_ends=False)


def test_the_loop_stops_when_verified_when_told_or_out_of_rounds():
    seen = []

    def solve(tr, last):
        seen.append((tr.tension_backoff, last))
        verified = tr.tension_backoff > 0.5
        return f"solve {len(seen)}", None if verified else report(tension=-1e-4)

    assert solve_refined(solve, TR, None, PERIODIC, 10) == "solve 3"   # 0.1, 0.25, 0.55
    assert [b for b, _ in seen] == pytest.approx([0.1, 0.25, 0.55])
    assert [last for _, last in seen] == [None, "solve 1", "solve 2"]
    seen.clear()
    assert solve_refined(solve, TR, None, PERIODIC, 2) == "solve 2"
    # an outcome of None (nothing solved) leaves the last one standing
    calls = iter([("first", report(tension=-1e-4)), (None, None)])
    assert solve_refined(lambda tr, last: next(calls), TR, None, PERIODIC, 5) == "first"
    # a report that no change can cure ends the loop
    assert solve_refined(lambda tr, last: ("only", report(interference=-1.0)), TR, None,
                         POINT_TO_POINT, 5) == "only"


def test_the_groups_stay_in_row_order():
    tr = JerkTranscription(constraints=("tension",))
    new = PERIODIC.next(tr, report(winch_jerk=-1.0, singularity_plane=-1e-3), None)
    assert new.constraints == tuple(g for g in GROUPS
                                    if g in ("tension", "singularity_plane", "winch_jerk"))
