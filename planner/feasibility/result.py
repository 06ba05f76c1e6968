"""``planner.feasibility.result``: the contract every planner returns.

:class:`Result` is what a planner found; a trajectory is only called a
success when :func:`planner.verify` passes it at the output rate or finer
(:func:`check`, at :data:`~planner.files.bounds.VERIFY_RATE` at least), with the winch limits
(velocity and jerk are checked too).  This module sits under the planners
(:mod:`planner.motions`) and the dispatcher (:mod:`planner.solve`), so that
they import it at the top of their files without a cycle.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Optional


from ..files import bounds
from ..errors import InputError
from ..plots.plan import plot_plan
from .stats import PlanDetails
from .trajectory import Trajectory, check_rate
from .verify import Report, verify


@dataclass
class Result:
    """What a planner found.

    Attributes
    ----------
    success : bool
        A trajectory was found and the verifier passes it.
    trajectory : Trajectory or None
    report : Report or None
        The verifier's report on ``trajectory`` at the output rate.
    message : str
        One paragraph for the user: what was planned, or why it failed
        (which constraint, which cable, at what time or phase).
    details : planner.feasibility.stats.PlanDetails
        What the plan reports beyond its trajectory: the solve
        (:class:`~planner.feasibility.stats.SolveStats`), the planner's own
        figures (``details.motion``: the frequency band, the leg durations,
        the path's slow-down ...), the smoothing and the elastic gate's
        summary that :func:`planner.solve.solve` adds; its ``to_dict()`` is
        the ``details`` object of ``planner plan --json``.
    warm_start : planner.motions.warmstart.WarmStart or None
        A warm start for a neighbouring problem: the min-time motion of a
        successful point-to-point plan (None for the other planners).
    restart : planner.motions.warmstart.Restart or None
        An in-process warm start of a re-plan of the same stops: the final
        min-time solve of a successful point-to-point plan, its solution
        with multipliers and its transcription (None for the other
        planners; :func:`planner.solve.solve` does not return it).
    """

    success: bool
    trajectory: Optional[Trajectory]
    report: Optional[Report]
    message: str
    details: PlanDetails = field(default_factory=PlanDetails)
    warm_start: Optional[Any] = field(default=None, repr=False, compare=False)
    restart: Optional[Any] = field(default=None, repr=False, compare=False)

    def plot(self, robot, path=None, rate=None, title=None):
        """The figure of the plan (:func:`planner.plots.plot_plan`).

        Parameters
        ----------
        robot : Robot or Problem
            The robot it was planned for, or the problem (its robot, output
            rate and file name are used).
        path : str, path-like, binary file or None
            Where to write the picture; None returns the Figure (a notebook
            shows it).
        rate : float, optional
            Samples per second drawn, Hz; default the problem's output rate,
            else 1000.
        title : str, optional
            Default: the problem file's name, if any.

        Returns
        -------
        matplotlib.figure.Figure, pathlib.Path or file
            As :func:`planner.plots.finish`.

        Raises
        ------
        InputError
            When there is no trajectory to draw (the planner found none).
        """
        if self.trajectory is None:
            raise InputError(("trajectory",), "there is no trajectory to plot: "
                             + self.message)
        output = getattr(robot, "output", None)
        if output is not None:                      # a Problem
            rate = output.rate if rate is None else rate
            name = getattr(robot, "path", None)
            if title is None and name:
                title = os.path.basename(name)
            robot = robot.robot
        samples = self.trajectory.sample(1000.0 if rate is None else float(rate))
        return plot_plan(robot, samples, path, title=title)


def check(robot, trajectory: Trajectory, rate: float, commanded: bool = False) -> Report:
    """Verify a trajectory with velocity and jerk, at the output rate or finer.

    The samples are t = k / (m rate), with m the smallest integer that makes
    m rate >= :data:`~planner.files.bounds.VERIFY_RATE`, so they include every exported sample
    t = k / rate and more between them.

    Parameters
    ----------
    robot : Robot
    trajectory : Trajectory
    rate : float
        The output rate, Hz.
    commanded : bool
        Check the winch limits on the stretch-compensated command
        (:func:`planner.verify`), as for an export; False (the planners'
        own checks of a rigid-cable motion) checks the geometric rates.

    Raises
    ------
    InputError
        When the samples would pass :data:`planner.files.bounds.MAX_SAMPLES`
        (:func:`check_samples`), before any is made.
    """
    fine = check_rate(rate)
    check_samples(trajectory.duration, fine)
    s = trajectory.sample(fine)
    return verify(robot, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=commanded)


def check_samples(duration: float, rate: float) -> int:
    """The samples of a verification of ``duration`` s at ``rate`` Hz, refused
    past :data:`planner.files.bounds.MAX_SAMPLES` (the work bound of a problem file).

    Raises
    ------
    InputError
        Naming the duration, the rate, the samples and the limit.
    """
    count: float = math.ceil(duration * rate - 1e-9) + 1 if duration * rate < 2.0 ** 53 \
        else math.inf
    if count > bounds.MAX_SAMPLES:
        raise InputError((), f"too much work: verifying {duration:.6g} s of motion at "
                         f"{rate:g} Hz takes {count:.3g} samples, more than "
                         f"{bounds.MAX_SAMPLES:.3g} (planner.files.bounds.MAX_SAMPLES); a shorter "
                         "motion or a lower rate")
    return int(count)
