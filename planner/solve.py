"""``planner.solve``: from a problem to a verified trajectory.

Every planner returns a :class:`Result`; a trajectory is only called a
success when :func:`planner.verify` passes it at the output rate or finer
(:func:`check`), with the winch limits (velocity and jerk are checked too).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Optional

import numpy as np

from .robot.elastic import smoothing_width
from .errors import InputError
from .export.export import csv_columns
from .simulate.gate import elastic_gate, tension_threshold
from .motions.periodic import plan_periodic
from .motions.point_to_point import plan_point_to_point
from .motions.warmstart import WarmStart
from .motions.transitions import verified_rest_move
from .problem.problem import validate_problem
from .feasibility.result import Result, check  # noqa: F401  (re-exported)
from .feasibility.retry import retry
from .backoff import (MAX_SMOOTHING, SMALL_DEFICIT, SMOOTHING_GROWTH,  # noqa: F401
                      TENSION_OVERSHOOT, Backoff, ringing_kernel, stop_kernel)
from .feasibility.stats import SmoothingStats
from .optimize.smoothing import smooth
from .feasibility.trajectory import Piecewise, Trajectory


def plan_path(*args, **kwargs) -> Result:
    """:func:`planner.motions.path.plan_path`, imported when a path is
    planned: its splines are SciPy's, whose import (0.4 s) the other
    motions do without."""
    from .motions.path import plan_path as plan
    return plan(*args, **kwargs)


#: The planner of each ``motion.type``: ``plan(robot, spec, rate, progress)``
#: returning a :class:`Result` (point-to-point also takes ``warm_start``).
PLANNERS = {"periodic": plan_periodic, "path": plan_path,
            "point-to-point": plan_point_to_point}

#: Rate at which the smoothing's change of the path is measured, Hz.
SHIFT_RATE = 250.0

#: Plans tried with growing back-offs (:class:`Backoff`) when the smoothed
#: motion loses a margin.
SMOOTHING_ATTEMPTS = 4

#: The same when the elastic gate plays the plan (over the damping range and
#: an uncertainty set's worst cases: each failure there widens the kernel).
ROBUST_ATTEMPTS = 20

def solve(problem, progress: bool = False, simulate: bool = True, warm_start=None) -> Result:
    """Plan the motion of a problem, smoothed for elastic cables.

    The planner's rigid-cable motion (with the lead-in moves, if asked) is
    smoothed (:func:`playable`) so that its stretch-compensated winch
    command can be played, and verified again, winch limits on the command.
    Where smoothing costs a margin, the motion is planned again with that
    limit narrowed by a little more than the loss (:class:`Backoff`), at most
    :data:`SMOOTHING_ATTEMPTS` times.

    Parameters
    ----------
    problem : Problem
        From :func:`planner.load_problem`.
    progress : bool
        Show a progress bar on the terminal for the searches that take time.
    simulate : bool
        Play the smoothed motion on the elastic robot
        (:func:`planner.simulate.gate.elastic_gate`, at the output rate, for a robot
        with a winch): at the nominal damping ratio, over the damping range
        (:func:`planner.simulate.gate.damping_cases`) and, with an uncertainty set,
        on its worst corners (:func:`planner.simulate.gate.scenarios`); count it a
        success only when every run holds.  A run below tau_min / 2 widens
        the kernel (a point-to-point motion's first to its slowest sideways
        mode's period, :func:`planner.backoff.ringing_kernel`), then raises
        tau_min (:meth:`Backoff.widen`), at most :data:`ROBUST_ATTEMPTS` tries.
    warm_start : planner.motions.warmstart.WarmStart, optional
        Point-to-point motions only: a neighbouring plan's min-time motion
        (``Result.warm_start`` of an earlier solve) that starts the search
        (:class:`planner.motions.point_to_point.PointToPointProblem`).  A
        re-plan with narrowed limits starts from the final solve of the plan
        it narrows (``Result.restart``), then from its warm start.

    Returns
    -------
    Result
        ``warm_start`` is the planner's (the min-time motion, before smoothing);
        ``details`` gains ``simulation`` (the gate's ``GateSummary``) and
        ``smoothing`` (:class:`~planner.feasibility.stats.SmoothingStats`: the
        kernel's width, the shift, the unsmoothed duration and, when it was
        needed, the re-plan's ``backoff``, :class:`Backoff`).

    Raises
    ------
    TypeError
        When ``problem`` is not a :class:`planner.Problem` (or holds a part of
        the wrong type).
    InputError
        For a problem whose keys :func:`planner.load_problem` would refuse
        (:func:`planner.problem.problem.validate_problem`: a problem changed in code is
        checked like a file), or a motion type this version cannot plan yet.
    """
    replanning = _Replanning(problem, _planner(problem, warm_start), progress, simulate,
                             warm_start)
    robot = problem.robot
    tries = ROBUST_ATTEMPTS if simulate and robot.winch is not None else SMOOTHING_ATTEMPTS
    result, _ = retry(replanning.attempt, replanning.tighten, Backoff(), tries)
    assert result is not None                    # the first try always gives a result
    return result


class _Replanning:
    """The tries of :func:`solve` (:func:`planner.feasibility.retry.retry`):
    a plan, made again only when the back-off changed what the planner sees
    (:meth:`attempt`), smoothed and gated; a failed gate or smoothed check
    asks :meth:`Backoff.widen` for the next."""

    def __init__(self, problem, plan, progress: bool, simulate: bool, warm_start):
        self.problem, self.plan, self.progress, self.simulate = problem, plan, progress, simulate
        self.warm_start, self.restart = warm_start, None
        self.planned_for: Optional[tuple] = None       # the back-off the last plan saw
        self.result: Optional[Result] = None
        self.planned: Any = None                 # the last plan's own warm start
        self.rejected: Optional[str] = None      # why the last gated plan failed
        self.ringing: Optional[float] = None     # ringing_kernel of the stops, once known
        self.holds_pass = True                   # targets hold a wide kernel's pass (_plan)

    def attempt(self, backoff: Backoff, last) -> tuple:
        """(the smoothed and gated plan, None when it holds, else (its
        violations, the gate)); a plan that fails is final.

        A point-to-point plan is made again for every kernel (its targets
        hold that kernel's pass, :func:`stop_kernel`), but a wider kernel
        alone is first tried on the last plan, its stop correction putting
        the difference back.  No re-plan is made when that holds, or when
        its only failure is the gate's: one that rings
        (:meth:`Backoff.rings`) widens the kernel whatever a re-plan does,
        and one that misses by a little raises tau_min, which the next try
        plans with this kernel.  A rigid violation (the averaging's loss,
        which the kernel's own plan may not have) is planned for first."""
        width = backoff.smoothing * smoothing_width(self.problem.robot)
        if self._planning(backoff) != self.planned_for:
            if self.planned_for is not None and self.planned_for[:2] == backoff.planning():
                tried = self._tried(backoff, width, last)
                if tried[1] is None or not tried[1][0]:    # it holds, or only its gate fails
                    return tried
            result = self._plan(backoff)
            if not result.success:
                if last is not None:
                    result.message += f" (planned with {backoff.describe()}, to keep the " \
                                      "margins after smoothing)"
                if self.rejected is not None:
                    result.message += f"; the plan before it was refused: {self.rejected}"
                return result, None
            self.result = result
        return self._tried(backoff, width, last)

    def _tried(self, backoff: Backoff, width: float, last) -> tuple:
        """The last plan smoothed over ``width`` s and gated: (it, None when
        it holds, else (its violations, the gate), the violations left out
        when the gate rings: :meth:`Backoff.widen` then widens the kernel)."""
        robot, rate = self.problem.robot, self.problem.output.rate
        assert self.result is not None
        smoothed, gate = _playable_and_gated(robot, self.result, rate, self.simulate, width,
                                             backoff.stop_below(robot))
        smoothed.warm_start = self.planned
        if last is not None:
            smoothed.details = _with_backoff(smoothed.details, backoff)
        if gate is not None and not gate.ok:
            self.rejected = gate.message
        if smoothed.success:
            return smoothed, None
        bad = smoothed.report.violations if smoothed.report is not None else []
        lost = max([-c.margin for c in bad if c.name == "tension"], default=0.0)
        if gate is not None and not gate.ok and backoff.rings(gate, lost):
            return smoothed, ([], gate)
        return smoothed, (bad, gate)

    def tighten(self, backoff: Backoff, rejection: tuple) -> Optional[Backoff]:
        """``backoff`` widened for the rejected try, None when nothing helps.
        Before the kernel first widens, a point-to-point motion that the
        gate plays gets the width a ringing run widens it to
        (:func:`planner.backoff.ringing_kernel` over its stops, which the
        plan has reached by then)."""
        bad, gate = rejection
        problem = self.problem
        if backoff.smoothing == 1.0 and gate is not None and problem.motion.type == \
                "point-to-point":
            if self.ringing is None:
                self.ringing = ringing_kernel(problem.robot, problem.motion.stops())
            backoff.ringing = self.ringing
        return backoff if backoff.widen(problem.robot, bad, gate) else None

    def _planning(self, backoff: Backoff) -> tuple:
        """What the planner sees of ``backoff``: :meth:`Backoff.planning`
        and, for a point-to-point motion smoothed wider than the default
        kernel, the kernel's half-width (s), which its targets hold the
        smoothed motion for (:func:`stop_kernel`).  At the default kernel
        the stop correction puts back a millimetre or two: the targets are
        the plan's own nodes, and the program has no rows of the smoothed
        pass (a cheaper plan, which a wider kernel's re-plan starts from);
        so too after a plan with those rows failed (:meth:`_plan`)."""
        if self.problem.motion.type != "point-to-point" or backoff.smoothing <= 1.0 \
                or not self.holds_pass:
            return backoff.planning()
        return backoff.planning() + (stop_kernel(self.problem.robot, backoff),)

    def _plan(self, backoff: Backoff) -> Result:
        """The planner's motion on the robot narrowed by ``backoff``, from the
        warm starts so far, with its lead-in moves when asked.

        A point-to-point plan whose targets hold a wide kernel's pass that
        finds no motion is made again without those rows, as at the
        default kernel (its stop correction puts the pass back), and so is
        every later try: a 20-target ring tour's re-plan for a kernel 2.44
        times the default found none (every fine solve stopped at IPOPT's
        iteration limit), where the same plan without the rows converged
        in its first start (docs/point-to-point.md, "How it is planned")."""
        robot, rate = self.problem.robot, self.problem.output.rate
        planning, self.planned_for = backoff.apply(robot), self._planning(backoff)
        warm = {k: v for k, v in (("warm_start", self.warm_start), ("restart", self.restart))
                if v is not None}
        if len(self.planned_for) > 2:
            warm.update(stop_kernel=self.planned_for[2], smoothed_tension=_smoothed(robot))
        result = self.plan(planning, self.problem.motion, rate, self.progress, **warm)
        if not result.success and "stop_kernel" in warm:
            self.holds_pass, self.planned_for = False, self._planning(backoff)
            del warm["stop_kernel"], warm["smoothed_tension"]
            result = self.plan(planning, self.problem.motion, rate, self.progress, **warm)
        # a re-plan starts from it
        self.planned, self.warm_start = result.warm_start, result.warm_start or self.warm_start
        self.restart = result.restart or self.restart
        if self.problem.output.lead_in and result.success:
            result = with_lead_in(planning, result, rate)
        return result


def _smoothed(robot) -> bool:
    """Whether a re-plan for a wide kernel holds its tension rows on the
    smoothed motion too (``smoothed_tension`` of
    :func:`planner.motions.point_to_point.plan_point_to_point`): not with
    an uncertainty set, whose worst corners ring slack at the widest kernel
    and raise tau_min by 0.61 N a try, which the rows of the played
    tensions pay for more dearly than the planned ones (the whole set of
    p2p_single_sec7_uncertain over the default damping range: 3.816 s
    against 2.982 s, docs/simulation.md)."""
    unc = robot.uncertainty
    return unc is None or not (unc.elastic or unc.com_offset)


def _with_backoff(details, backoff):
    """``details`` whose ``smoothing`` records the re-plan's back-off."""
    smoothing = details.smoothing or SmoothingStats(0.0)
    return replace(details, smoothing=replace(smoothing, backoff=backoff.record()))


def _planner(problem, warm_start):
    """The planner of the problem's ``motion.type``, once the problem and the
    warm start are checked (the errors :func:`solve` documents)."""
    validate_problem(problem)
    kind = problem.motion.type
    plan = PLANNERS.get(kind)
    if plan is None:
        raise InputError(("motion", "type"), f"planning '{kind}' motions is not available",
                         kind)
    if warm_start is not None and not isinstance(warm_start, WarmStart):
        raise TypeError(f"warm_start must be a planner.motions.warmstart.WarmStart "
                        f"(Result.warm_start), not {type(warm_start).__name__}")
    if warm_start is not None and kind != "point-to-point":
        raise ValueError(f"a warm start starts point-to-point plans only, not {kind} ones")
    return plan


def _playable_and_gated(robot, result, rate, simulate, width, stop_below=None):
    """The plan smoothed over ``width`` s (:func:`playable`) and, when it
    holds on the rigid model, ``simulate`` is set and the robot has a winch,
    its elastic gate (else None), stopped early below ``stop_below`` N
    (:meth:`Backoff.stop_below`)."""
    smoothed = playable(robot, result, rate, width)
    if not (simulate and robot.winch is not None and _gateable(robot, smoothed)):
        return smoothed, None
    gated, gate = _gated(robot, smoothed, rate, stop_below)
    return (gated if smoothed.success else smoothed), gate


def _gateable(robot, smoothed: Result) -> bool:
    """The smoothed plan holds on the rigid model, or fails only a little on
    tension: every violation a tension row's, none deeper than leaves the
    tension (1 + :data:`SMALL_DEFICIT`) times the gate's threshold.  Its
    gate then tells whether the elastic runs ring, which a wider kernel
    mends and not the tension back-off (the plan itself still fails)."""
    if smoothed.success:
        return True
    if smoothed.trajectory is None or smoothed.report is None:
        return False
    room = robot.limits.tension[0] - (1.0 + SMALL_DEFICIT) * tension_threshold(robot)
    bad = smoothed.report.violations
    return bool(bad) and all(c.name in ("tension", "tension_ratio") for c in bad) and all(
        -c.margin < room for c in bad if c.name == "tension")


def _gated(robot, result: Result, rate: float, stop_below=None):
    """The elastic gate on the columns ``result``'s trajectory exports at
    ``rate``: (result, with the verdict in its success, message and
    ``details.simulation``; the GateResult)."""
    assert result.trajectory is not None                 # gated only when it holds
    try:
        gate = elastic_gate(robot, csv_columns(robot, result.trajectory.sample(rate)),
                            stop_below=stop_below)
    except ValueError as exc:        # e.g. cables too stiff for the simulator's step
        return Result(False, result.trajectory, result.report,
                      result.message + f"; the elastic simulation cannot run: {exc}",
                      result.details), None
    details = replace(result.details, simulation=gate.summary)
    message = result.message + "; " + gate.message
    return Result(gate.ok, result.trajectory, result.report, message, details), gate


def playable(robot, result: Result, rate: float, width=None) -> Result:
    """Smooth a planner's rest-to-rest motion for elastic cables and verify it.

    The motion is convolved with a triangular kernel two bounce-mode periods
    wide (:func:`planner.optimize.smoothing.smooth`,
    :func:`planner.robot.elastic.smoothing_width`): its jerk becomes continuous
    and its snap bounded, so the stretch-compensated command has a
    continuous speed and a bounded acceleration.  The smoothed motion is
    checked with :func:`check` at the output rate or finer, the winch rows
    on the command.  A motion whose jerk is already continuous
    (``trajectory.jerk_continuous``: the closed-form swings) is only
    checked, unless a kernel wider than the default is asked for (to starve
    the lower cable modes, :class:`Backoff`); one that does not rest at both
    ends (a periodic motion without transitions) is returned as it is.

    Parameters
    ----------
    robot : Robot
    result : Result
        A successful plan.
    rate : float
        Output rate, Hz.
    width : float, optional
        Kernel width, s; default :func:`planner.robot.elastic.smoothing_width`.

    Returns
    -------
    Result
    """
    traj = result.trajectory
    assert traj is not None                              # a successful plan's
    ends = traj.evaluate(np.array([0.0, traj.duration]))
    if np.abs(ends.v).max() > 1e-6 or np.abs(ends.a).max() > 1e-6:
        return result
    default = smoothing_width(robot)
    if traj.jerk_continuous and (width is None or width <= default):
        report = check(robot, traj, rate, commanded=True)
        message = result.message
        if not report.feasible:
            message += f"; its winch command fails: {report.violations[0].describe()}"
        return Result(report.feasible, traj, report, message,
                      replace(result.details, smoothing=SmoothingStats(0.0)))
    width = default if width is None else float(width)
    smoothed = smooth(traj, width)
    report = check(robot, smoothed, rate, commanded=True)
    # How far smoothing moved the path (against the plan delayed by half the
    # kernel), sampled at SHIFT_RATE.
    t = np.linspace(0.0, traj.duration, max(2, int(np.ceil(traj.duration * SHIFT_RATE)) + 1))
    shift = float(np.max(np.linalg.norm(smoothed.evaluate(t + 0.5 * width).p
                                        - traj.evaluate(t).p, axis=1)))
    details = replace(result.details, smoothing=SmoothingStats(
        width, shift_m=shift, unsmoothed_duration_s=float(traj.duration)))
    periods = f"{2 * width / default:.3g} periods"
    message = (result.message + f"; smoothed over {1e3 * width:.3g} ms ({periods} of the "
               f"cable bounce mode) for the stretch-compensated winch command: "
               f"{smoothed.duration:.3f} s, within {1e3 * shift:.2g} mm of the plan")
    if not report.feasible:
        message += f"; the smoothed motion fails: {report.violations[0].describe()}"
    return Result(report.feasible, smoothed, report, message, details)


def with_lead_in(robot, result: Result, rate: float) -> Result:
    """Add verified rest-to-rest moves from the home pose to the start and
    from the end back home (``output.lead_in``).

    Parameters
    ----------
    robot : Robot
    result : Result
        A successful plan; its trajectory starts and ends at rest.
    rate : float
        Verification rate, Hz.
    """
    traj = result.trajectory
    assert traj is not None                              # a successful plan's
    ends = traj.evaluate([0.0, traj.duration]).p
    pieces: list[Trajectory] = [traj]
    for k, (a, b) in enumerate(((robot.home, ends[0]), (ends[1], robot.home))):
        if np.allclose(a, b, atol=1e-9):
            continue
        move, report = verified_rest_move(robot, a, b, rate)
        if move is None:
            what = "from home to the start" if k == 0 else "from the end back home"
            return Result(False, None, report,
                          f"the lead-in move {what} is infeasible even when slow: "
                          f"{report.violations[0].describe()}", result.details)
        pieces = [move] + pieces if k == 0 else pieces + [move]
    joined = Piecewise(pieces) if len(pieces) > 1 else traj
    report = check(robot, joined, rate)
    details = replace(result.details,
                      lead_in_s=tuple(float(p.duration) for p in pieces if p is not traj))
    return Result(report.feasible, joined, report,
                  result.message + f"; with lead-in and lead-out from and to home "
                  f"{np.round(robot.home, 4).tolist()}, total {joined.duration:.3f} s", details)
