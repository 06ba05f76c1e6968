"""Programs kept for reuse within a process.

Building a program and its IPOPT solver costs 0.1-0.2 s; a planner that
solves the same structure again (another start, another target of a sweep)
takes the program kept under its key, moves it to the new bounds, and keeps
its solvers.  The cache is module-global: :func:`clear_programs` empties it
(the tests do before each test, so that their timings do not depend on
their order).
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import replace
from typing import TYPE_CHECKING, Callable, Hashable

import numpy as np

if TYPE_CHECKING:
    from ...robot.robot import Robot

#: Programs kept for reuse (the least recently used is dropped first).
PROGRAM_CACHE = 12
_PROGRAMS: "OrderedDict" = OrderedDict()


def fingerprint(robot: Robot, tension: bool = True) -> str:
    """A key of everything about a robot that shapes its programs.

    ``tension`` False leaves out the tension limits (``robot.limits.tension``):
    for a program whose rows hold them through their bounds alone, which
    :meth:`~planner.optimize.transcription.JerkProgram.retune` sets anew
    (a re-plan with tau_min raised, :class:`planner.backoff.Backoff`, then
    keeps the program and its solvers)."""
    h = hashlib.sha1()
    for x in (robot.frame, robot.platform, [robot.mass, robot.gravity], robot.com_offset):
        h.update(np.ascontiguousarray(x, dtype=float).tobytes())
    limits = robot.limits if tension else replace(robot.limits, tension=(np.nan, np.nan))
    h.update(repr((limits, robot.winch, robot.uncertainty)).encode())
    return h.hexdigest()


def cached(key: Hashable, build: Callable, reuse: Callable):
    """The program kept under ``key``, moved on by ``reuse(program)``, or a new
    one from ``build()``; kept under ``key`` as the most recently used.

    Parameters
    ----------
    key : hashable
        Everything that shapes the program (e.g. :func:`fingerprint` of the
        robot, the segments, :meth:`JerkTranscription.structure`, the
        objective).
    build : callable
        ``build() -> JerkProgram``.
    reuse : callable
        ``reuse(program)``: its new bounds (those not in ``key``).
    """
    prog = _PROGRAMS.pop(key, None)
    if prog is None:
        prog = build()
    else:
        reuse(prog)
    _PROGRAMS[key] = prog
    while len(_PROGRAMS) > PROGRAM_CACHE:
        _PROGRAMS.popitem(last=False)
    return prog


def clear_programs() -> None:
    """Forget every kept program (the next plan builds its programs anew)."""
    _PROGRAMS.clear()
