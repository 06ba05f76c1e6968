"""Online planning: legs that take over from a moving platform.

Owns the state-to-state legs (:mod:`.leg`: from a moving state to a target
reached with zero velocity, then to rest inside the static workspace), the
run they make together, smoothed for elastic cables (:mod:`.run`), and
:class:`~planner.online.planner.OnlinePlanner`, which starts a run from
rest, appends a leg at the instant the running one reaches its target, or
retargets the running leg at a time of the run, and answers each request
with a verified :class:`~planner.online.answer.Leg` or a one-line
:class:`~planner.online.answer.Refusal` (the running leg, its way to
rest included, then stands).

May import every layer up to the dispatch (``motions``, ``optimize``,
``feasibility``, ``simulate``, ``export``); the command layer imports it.
"""

from .answer import Leg, Refusal
from .planner import OnlinePlanner

__all__ = ["Leg", "OnlinePlanner", "Refusal"]
