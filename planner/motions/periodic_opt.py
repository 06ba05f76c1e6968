"""Optimised periodic motions of free shape (CasADi).

Given a reference closed curve r(phi), phi in [0, 2 pi), and a period T (or
a range of periods), find the periodic C2 trajectory closest to it that
satisfies every constraint of the verifier and the winch limits:

    minimise   (1/K) sum_k |p(t_k) - r(2 pi k / K)|^2 + eps T0^5 / (2 pi)^6 int |j|^2 dt
    subject to the jerk transcription's dynamics and path constraints
               (:mod:`planner.optimize.transcription`), and
               x(T) = x(0)   (position, velocity and acceleration periodic).

The transcription holds the dynamics and the constraints; this module adds
only the periodicity, the period and the objective.  The initial guess is a
smooth Fourier fit of the reference (so a non-smooth reference such as a
rounded square still starts from a C-infinity curve).  The optimum is
verified at the output rate; while the check fails (the transcription
constrains check points, the verifier every sample), a left-out group is
added or the back-offs grow (:data:`planner.optimize.transcription.refine.PERIODIC`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial
from typing import TYPE_CHECKING, Callable, Optional, cast

import numpy as np
from numpy.typing import ArrayLike

from ..feasibility.constraints import CONSTRAINTS
from ..feasibility.trajectory import Trajectory
from ..optimize.transcription import BASE_GROUPS, JerkTranscription
from ..optimize.transcription.refine import PERIODIC, solve_refined
from ..feasibility.verify import verify

if TYPE_CHECKING:
    from ..robot.robot import Robot

#: A cap on each IPOPT call, in iterations rather than seconds, so that a
#: plan is the same on a busy machine as on an idle one.
ITERATION_LIMIT = {"ipopt.max_iter": 800}
#: Harmonics of the Fourier fit that starts the optimiser.
HARMONICS = 12
#: Weight eps of the jerk energy, scaled by T0^5 / (2 pi)^6 (T0 the guessed
#: period) so that for a sinusoid of amplitude A both terms are of order A^2:
#: a light regularisation that picks the smoothest of equally close motions.
JERK_WEIGHT = 1e-6


class FourierOrbit(Trajectory):
    """A periodic curve x(t) = sum_m a_m cos(m w t) + b_m sin(m w t), evaluated
    with its derivatives; fitted to samples of a reference.

    Parameters
    ----------
    reference : callable
        r(phi) -> (N, 3), phi in rad.
    period : float
        s.
    harmonics : int
    """

    def __init__(self, reference, period: float, harmonics: int = HARMONICS):
        n = max(8 * harmonics, 256)
        phi = 2 * np.pi * np.arange(n) / n
        pts = np.asarray(reference(phi), dtype=float)
        coef = np.fft.rfft(pts, axis=0) / n
        self.mean = coef[0].real
        self.coef = coef[1:harmonics + 1]
        self.period = float(period)
        super().__init__(self.period, self._eval)

    def _eval(self, t):
        w = 2 * np.pi / self.period
        m = np.arange(1, len(self.coef) + 1)
        phase = np.outer(t, m) * w                       # (N, M)
        out = []
        for k in range(4):
            # d^k/dt^k of 2 Re(c e^{i m w t}) = 2 Re(c (i m w)^k e^{i m w t})
            factor = (1j * m * w) ** k                   # (M,)
            z = np.exp(1j * phase) * factor              # (N, M)
            out.append(2 * np.real(z @ self.coef))
        out[0] = out[0] + self.mean
        return tuple(out)

    def orbit(self, t: ArrayLike):
        """Evaluate at any t (periodic extension)."""
        return self._eval(np.mod(np.asarray(t, dtype=float), self.period))


@dataclass
class PeriodicSolution:
    """The optimised periodic motion.

    Attributes
    ----------
    success : bool
        IPOPT converged and the verifier passes one period at the rate.
    period : float
        s.
    trajectory : Trajectory or None
        One period, starting at phase 0.
    deviation_max, deviation_rms : float
        Distance from the reference at the nodes, m.
    binding : list of str
        Constraints whose worst margin over the period is small (see
        :func:`_binding`): what keeps the motion off the reference.
    report : Report or None
        The verifier on one period at the rate.
    iterations : int
    solve_time : float
        s, IPOPT.
    message : str
    """

    success: bool
    period: float
    trajectory: Trajectory
    deviation_max: float
    deviation_rms: float
    binding: list = field(default_factory=list)
    report: object = None
    iterations: int = 0
    solve_time: float = 0.0
    message: str = ""

    def orbit(self, t: ArrayLike) -> tuple:
        """The periodic extension: (p, v, a, j) at any t, each (N, 3).

        Wrapped with the trajectory's own duration: ``period`` (the solver's
        T) may exceed it by a few ulps, and a phase that falls between the
        two would be read after the end, at rest (zero velocity)."""
        s = self.trajectory.evaluate(np.mod(np.asarray(t, dtype=float),
                                            self.trajectory.duration))
        return s.p, s.v, s.a, s.j


def _binding(report, robot) -> list:
    """Constraints whose worst margin is small: within the transcription's
    back-off plus 1 % of the constraint's scale (half the tension range, 2 cm
    for lengths, 0.02 for kappa and sigma, 1 % of a winch limit)."""
    near = {name: CONSTRAINTS[name].near(robot) for name in report.constraints}
    return [f"{name} at {c.where}, t = {c.time:.4f} s (margin {c.margin:.3g} {c.unit})"
            for name, c in report.constraints.items()
            if near[name] is not None and c.margin < near[name]]


def optimise_periodic(robot: Robot, reference: Callable, period: float | tuple[float, float],
                      nodes: int = 100,
                      rate: float = 1000.0,
                      transcription: Optional[JerkTranscription] = None) -> PeriodicSolution:
    """The feasible periodic C2 trajectory closest to a reference curve.

    Parameters
    ----------
    robot : Robot
    reference : callable
        r(phi) -> (N, 3) m, the closed reference curve (see
        :mod:`planner.motions.curves`).
    period : float or (float, float)
        The period T, s, or bounds on it (then T is a decision variable).
    nodes : int
        Intervals of the transcription over one period.
    rate : float
        Verification rate, Hz.
    transcription : JerkTranscription, optional
        Default ``JerkTranscription(nodes_per_segment=nodes,
        constraints=BASE_GROUPS)``; a group the verifier finds violated is
        added for the next solve, else the back-offs grow
        (:data:`planner.optimize.transcription.refine.PERIODIC`).

    Returns
    -------
    PeriodicSolution
    """
    if np.isscalar(period):
        lo = hi = float(cast(float, period))    # np.isscalar narrows to numpy's scalar union
    else:
        lo, hi = map(float, cast("tuple[float, float]", period))
    t_guess = 0.5 * (lo + hi)
    tr = transcription or JerkTranscription(nodes_per_segment=nodes, constraints=BASE_GROUPS)
    guess = FourierOrbit(reference, t_guess)
    best = solve_refined(partial(_periodic_round, robot, reference, lo, hi, t_guess, guess, rate),
                         tr, robot, PERIODIC, 4)
    if best.success:
        best.message = (f"periodic motion of period {best.period:.4f} s, "
                        f"{best.deviation_max * 1e3:.1f} mm at most from the reference "
                        f"(rms {best.deviation_rms * 1e3:.1f} mm)"
                        + (f"; binding: {'; '.join(best.binding)}" if best.binding else ""))
    elif not best.message:
        best.message = ("the optimised motion fails the verifier between check points: "
                        + best.report.violations[0].describe())
    return best


def _periodic_round(robot, reference, lo, hi, t_guess, guess, rate, tr, _previous):
    """One round of :func:`optimise_periodic`: the orbit on ``tr``, its
    period in [lo, hi] s, verified over one period; (the PeriodicSolution,
    the verifier's report when it asks for another round, else None)."""
    import casadi as ca

    prog = tr.transcribe(robot, 1)
    prog.bound_durations(lo, hi)
    prog.subject_to(prog.X[:, -1] - prog.X[:, 0], 0.0, 0.0, "periodicity")
    n = prog.intervals
    # Reference at the node phases (nodes are uniform in time: phase = 2 pi k / n).
    ref = np.asarray(reference(2 * np.pi * np.arange(n) / n), dtype=float)
    dev = prog.X[0:3, :n] - ca.DM(ref.T)
    tracking = ca.sumsqr(dev) / n
    smooth = prog.jerk_energy() * t_guess ** 5 / (2 * np.pi) ** 6
    prog.minimize(tracking + JERK_WEIGHT * smooth)
    z0 = prog.guess_from(guess, [t_guess])
    sol = prog.solve(z0, options=ITERATION_LIMIT)
    traj = prog.trajectory(sol)
    t_per = float(sol.durations[0])
    # One period, [0, T): the trajectory object rests after its end.
    s = traj.evaluate(np.arange(int(np.ceil(t_per * rate))) / rate)
    report = verify(robot, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False)
    d = np.linalg.norm(sol.x[:n, 0:3] - ref, axis=1)
    out = PeriodicSolution(bool(sol.success and report.feasible), t_per, traj,
                           float(d.max()), float(np.sqrt(np.mean(d ** 2))),
                           _binding(report, robot), report, sol.iterations,
                           sol.solve_time)
    if not sol.success:
        out.message = (f"IPOPT did not converge ({sol.status}); the largest violation: "
                       f"{sol.worst}")
    return out, None if out.success or not sol.success else report


class Window(Trajectory):
    """A window [start, start + duration] of another trajectory, re-timed from 0."""

    def __init__(self, source, start: float, duration: float):
        self.source, self.start = source, float(start)
        super().__init__(duration, lambda t: self._shifted(t))

    def _shifted(self, t):
        s = self.source.evaluate(t + self.start)
        return s.p, s.v, s.a, s.j


def optimise_transition(robot: Robot, guess: Trajectory, rest: ArrayLike, state: tuple,
                        to_orbit: bool,
                        nodes: int,
                        rate: float = 1000.0,
                        transcription: Optional[JerkTranscription] = None) -> Optional[Trajectory]:
    """A C2 move between rest at ``rest`` and an orbit state, optimised.

    The move lasts as long as the guess and stays as close to it as the
    constraints allow (least squares at the nodes, plus the light jerk
    regularisation of :func:`optimise_periodic`): the guess (the growth of a
    swing) is nearly feasible, and the optimiser repairs it.

    Parameters
    ----------
    robot : Robot
    guess : Trajectory
        An initial guess of the same direction and about the right duration
        (e.g. the growth phase of a :class:`~planner.motions.transitions.Swing`).
    rest : array_like, shape (3,)
        The rest pose, m (inside the static workspace).
    state : (p, v, a)
        The orbit state to reach (``to_orbit``) or to leave, each (3,).
    to_orbit : bool
        True: from rest to the state; False: from the state to rest.
    nodes : int
        Transcription intervals.
    rate : float
        Verification rate, Hz.

    Returns
    -------
    trajectory : Trajectory or None
        The verified move, or None.
    message : str
        What failed, when it did.
    """
    tr = transcription or JerkTranscription(nodes_per_segment=nodes, constraints=BASE_GROUPS)
    return solve_refined(partial(_transition_round, robot, guess, rest, state, to_orbit, rate),
                         tr, robot, PERIODIC, 3)


def _transition_round(robot, guess, rest, state, to_orbit, rate, tr, _previous):
    """One round of :func:`optimise_transition`: the move on ``tr``, as long
    as ``guess``, verified; ((trajectory or None, message), the verifier's
    report when it asks for another round, else None)."""
    import casadi as ca

    d = guess.duration
    prog = tr.transcribe(robot, 1)
    prog.bound_durations(d, d)
    ends = (0, prog.intervals) if to_orbit else (prog.intervals, 0)
    for which, value in zip("pva", (rest, np.zeros(3), np.zeros(3))):
        prog.fix(ends[0], which, value)
    for which, value in zip("pva", state):
        prog.fix(ends[1], which, value)
    n = prog.intervals
    tracked = guess.evaluate(np.linspace(0.0, d, n + 1)).p
    prog.minimize(ca.sumsqr(prog.X[0:3, :] - ca.DM(tracked.T)) / (n + 1)
                  + JERK_WEIGHT * prog.jerk_energy() * d ** 5 / (2 * np.pi) ** 6)
    sol = prog.solve(prog.guess_from(guess, [d]), options=ITERATION_LIMIT)
    if not sol.success:
        return (None, f"IPOPT did not converge ({sol.status}): {sol.worst}"), None
    traj = prog.trajectory(sol)
    # Samples inside [0, duration] only: a move that ends on the orbit
    # does not rest after its end.
    s = traj.evaluate(np.arange(int(np.floor(traj.duration * rate)) + 1) / rate)
    report = verify(robot, s.t, s.p, s.a, v=s.v, jerk=s.j, commanded=False)
    if report.feasible:
        return (traj, ""), None
    return (None, report.violations[0].describe()), report
