"""The one retry policy of the planners: try, check, tighten.

Every planner that must make a motion pass the verifier (or the elastic
gate) runs the same loop: try with the current settings; stop when the
outcome is accepted; else ask for tighter settings, and stop when none can
help or the tries are spent.  What a try is and how the settings tighten
belong to each planner: the transcription's refinement
(:func:`planner.optimize.transcription.refine.solve_refined`), a transition
move's limits halved (:func:`planner.motions.transitions.verified_rest_move`), a
path's back-off and smoothing (:mod:`planner.motions.path.plan`), the
smoothing back-off of :func:`planner.solve`.  The loop is written here,
once.
"""

from __future__ import annotations

from typing import Callable, Optional, TypeVar

#: The settings of a try (a transcription, limits, back-offs).
Settings = TypeVar("Settings")
#: What a try gives (a solve's outcome, a move and its report).
Outcome = TypeVar("Outcome")
#: Why a try was rejected (the verifier's report): what tightening reads.
Rejection = TypeVar("Rejection")


def retry(attempt: Callable[[Settings, Optional[Outcome]],
                           tuple[Optional[Outcome], Optional[Rejection]]],
          tighten: Callable[[Settings, Rejection], Optional[Settings]], settings: Settings,
          tries: int) -> tuple[Optional[Outcome], int]:
    """Try, check, tighten, at most ``tries`` times.

    Parameters
    ----------
    attempt : callable
        ``attempt(settings, last) -> (outcome, rejection)``: one try with
        ``settings`` (``last`` is the previous try's outcome, None at
        first).  ``outcome`` None: nothing could be tried (out of budget,
        past a work bound), and the last outcome stands.  ``rejection``
        None: the outcome is accepted; else why not.
    tighten : callable
        ``tighten(settings, rejection) -> settings``: those of the next
        try, or None when no change can help (not called after the last
        try).
    settings : object
        The first try's.
    tries : int
        Tries at most (>= 0).

    Returns
    -------
    outcome : object or None
        The last outcome (accepted or not), None when nothing was tried.
    made : int
        The tries made, including one that gave no outcome.
    """
    last: Optional[Outcome] = None
    for made in range(1, tries + 1):
        outcome, rejection = attempt(settings, last)
        if outcome is None:
            return last, made
        last = outcome
        if rejection is None or made == tries:
            return last, made
        following = tighten(settings, rejection)
        if following is None:
            return last, made
        settings = following
    return last, 0
