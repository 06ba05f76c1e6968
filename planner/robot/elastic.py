"""Elastic cables: stretch, unstretched lengths and the command that feeds
the stretch forward.

A cable is a spring of axial stiffness EA (N) that only pulls: at tension
tau and geometric length rho it is stretched by e = rho tau / (EA + tau)
over its unstretched length L0 = rho / (1 + tau / EA).  A winch sets L0, not
rho.  If the winches play the geometric lengths, the stretch cannot follow
the tension, and the platform's acceleration drives the cable springs
(the bounce mode): a plan that is feasible on rigid cables goes slack.

Feeding the stretch forward: for the planned motion p(t) and its rigid
tensions tau_i(t) (Eqs. 7-16), the unstretched lengths
L0_i(t) = rho_i(t) / (1 + tau_i(t) / EA_i) make every cable pull exactly
tau_i(t) while the platform follows p(t): the plan becomes an exact motion
of the elastic robot (without damping).  Both cables of a pair share one
drum, so their L0 move together; the drum commands the pair's mean
stretch e_k = (e_i + e_j) / 2.  Where tau_i and tau_j differ (general
layouts, or a Sec. 7 layout whose sigma is not 1/2), half their difference
is not fed forward; its change from the home pose tilts the platform
slightly (measured by ``planner simulate``).

The cables' damping (Kelvin-Voigt, T = (EA / L0)(s + beta s')) is fed
forward too: the commanded stretch is e - beta e' (:func:`command`), with
beta of the least ratio of the range the damping is known to lie in
(:func:`feedforward_damping`, :func:`planner.robot.uncertainty.damping_range`);
on a robot whose ratio is elsewhere in it the tension is off by
(beta_real - beta_ff) tau', which :func:`planner.simulate.gate.elastic_gate` plays
and the smoothing back-off of :func:`planner.solve.solve` starves.

Rates of the stretch: with tau' from :func:`tension_rates`,
e' = (rho' tau (EA + tau) + rho EA tau') / (EA + tau)^2.  The higher
derivatives of the command's stretch part are centred differences of e'
over the samples (small corrections of the exact geometric rates; a
command that the sampling cannot carry shows there as a large value, as it
should).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Optional

import numpy as np
from numpy.typing import ArrayLike

from .kinetostatics import as_points, state_components
from .uncertainty import damping_range
from .winch import cable_rates

if TYPE_CHECKING:
    from .robot import Robot

#: Complex-step size for the exact directional derivatives of the tensions.
_COMPLEX_STEP = 1e-20


def stiffness(robot: Robot) -> np.ndarray:
    """EA of the six cables, N, shape (6,)."""
    return np.asarray(robot.elasticity.stiffness, dtype=float).reshape(6)


def tension_rates(robot: Robot, p: np.ndarray, v: np.ndarray, pdd: np.ndarray,
                  jerk: np.ndarray) -> np.ndarray:
    """d tau_i / dt along a motion, N/s, shape (N, 6).

    The exact directional derivative of the tensions of
    :func:`planner.robot.kinetostatics._state` (the same definition the verifier
    and the optimisers use) along (v, jerk), by the complex step:
    tau' = Im tau(p + i e v, pdd + i e jerk) / e, exact to rounding.

    Parameters
    ----------
    robot : Robot
    p, v, pdd, jerk : array_like, shape (N, 3)
        m, m/s, m/s^2, m/s^3.
    """
    p, v = as_points(p, "p"), as_points(v, "v")
    pdd, jerk = as_points(pdd, "pdd"), as_points(jerk, "jerk")
    h = _COMPLEX_STEP
    pc = p + 1j * h * v
    ac = pdd + 1j * h * jerk
    s = state_components(robot, tuple(pc.T), tuple(ac.T), np.sqrt)
    return np.array(s["tensions"]).imag.T / h


def stretch(robot: Robot, rho: ArrayLike, tau: ArrayLike) -> np.ndarray:
    """Stretch e_i = rho tau_i / (EA_i + tau_i) of each cable, m, shape (N, 6).

    Parameters
    ----------
    robot : Robot
    rho : array_like, shape (N, 3)
        Pair cable lengths, m.
    tau : array_like, shape (N, 6)
        Cable tensions, N.
    """
    ea = stiffness(robot)
    rho6 = np.repeat(np.asarray(rho, dtype=float).reshape(-1, 3), 2, axis=1)
    tau = np.asarray(tau, dtype=float).reshape(-1, 6)
    return rho6 * tau / (ea + tau)


def stretch_rate(robot: Robot, rho: ArrayLike, rho_d: ArrayLike, tau: ArrayLike,
                 tau_d: ArrayLike) -> np.ndarray:
    """d e_i / dt, m/s, shape (N, 6), from the pair lengths (N, 3) and
    their rates (m/s) and the tensions (N, 6) and their rates (N/s)."""
    ea = stiffness(robot)
    rho6 = np.repeat(np.asarray(rho, dtype=float).reshape(-1, 3), 2, axis=1)
    rho6_d = np.repeat(np.asarray(rho_d, dtype=float).reshape(-1, 3), 2, axis=1)
    den = ea + tau
    return (rho6_d * tau * den + rho6 * ea * tau_d) / (den * den)


def pair_mean(x: np.ndarray) -> np.ndarray:
    """Mean over the two cables of each pair, shape (N, 3) from (N, 6)."""
    x = np.asarray(x, dtype=float).reshape(-1, 6)
    return 0.5 * (x[:, 0::2] + x[:, 1::2])


def home_state(robot: Robot) -> tuple:
    """Pair lengths (3,), static tensions (6,) and unstretched lengths (6,)
    at the home pose, where the robot is assembled at static equilibrium:
    L0_i(home) = rho_i(home) / (1 + tau_i(home) / EA_i).

    Raises
    ------
    ValueError
        When a cable is not taut at home (tau <= 0): the home pose must lie
        inside the static workspace.
    """
    home = np.asarray(robot.home, dtype=float).reshape(1, 3)
    rho = np.linalg.norm(robot.astar - home, axis=1)
    tau = robot.cable_tensions(home, np.zeros((1, 3)))[0]
    if not np.all(tau > 0):
        i = int(np.argmin(tau))
        raise ValueError(f"cable {i + 1} is not taut at the home pose "
                         f"{np.round(home[0], 6).tolist()} (static tension {tau[i]:.4g} N): "
                         "the robot cannot be assembled there")
    l0 = np.repeat(rho, 2) / (1.0 + tau / stiffness(robot))
    return rho, tau, l0


def home_command(robot: Robot) -> np.ndarray:
    """The commanded pair lengths at the home pose (encoders zero), m, (3,):
    rho_k(home) less the pair's mean static stretch there."""
    rho, tau, _ = home_state(robot)
    return rho - pair_mean(stretch(robot, rho[None], tau[None]))[0]


def axial_frequency(robot: Robot, p: Optional[ArrayLike] = None,
                    ea: Optional[ArrayLike] = None) -> float:
    """Frequency of the platform's vertical bounce mode at rest at ``p``, rad/s.

    omega_ax = sqrt(K_zz / m), K = sum_i (EA_i / L0_i) u_i u_i^T the
    axial stiffness of the six cables (unit vectors u_i from the platform to
    the frame; the geometric stiffness tau / L, three orders smaller, is
    left out).

    Parameters
    ----------
    robot : Robot
    p : array_like, shape (3,), optional
        m; default the home pose.
    ea : array_like, shape (6,), optional
        EA of the cables, N; default the robot's.
    """
    k, u = _cable_springs(robot, robot.home if p is None else p, ea)
    uz = u[:, 2]
    return math.sqrt(float(np.sum(k * uz * uz)) / robot.mass)


def _cable_springs(robot: Robot, p: ArrayLike, ea: Optional[ArrayLike] = None) -> tuple:
    """The six cables as springs with the platform at ``p`` (m, (3,)):
    (EA_i / L0_i, N/m, shape (6,), L0 of the static tensions there; the unit
    vectors u_i from the platform to the frame, shape (6, 3)), for cables
    of stiffness ``ea`` (N, (6,); default the robot's)."""
    p = np.asarray(p, dtype=float).reshape(1, 3)
    rho = np.linalg.norm(robot.astar - p, axis=1)
    tau = robot.cable_tensions(p, np.zeros((1, 3)))[0]
    ea = stiffness(robot) if ea is None else np.broadcast_to(np.asarray(ea, dtype=float), (6,))
    l0 = np.repeat(rho, 2) / (1.0 + np.maximum(tau, 0.0) / ea)
    return ea / l0, np.repeat((robot.astar - p) / rho[:, None], 2, axis=0)


def damping_time(robot: Robot, ea: Optional[ArrayLike] = None,
                 damping: Optional[float] = None) -> float:
    """beta = 2 zeta / omega_ax(home), s: the Kelvin-Voigt time constant of
    the cables, T = (EA / L0) (s + beta s'), that gives the bounce mode at
    home the damping ratio zeta (``robot.elasticity.damping`` unless given),
    for cables of stiffness ``ea`` (N, (6,); default the robot's)."""
    zeta = robot.elasticity.damping if damping is None else float(damping)
    return 2.0 * zeta / axial_frequency(robot, ea=ea)


def feedforward_damping(robot: Robot) -> float:
    """The damping ratio whose damper share the command feeds forward: the
    least of :func:`planner.robot.uncertainty.damping_range`.

    On a robot of ratio zeta the command is off by (beta(zeta) - beta_ff)
    tau', which rings the cable modes.  Fed for the least ratio, the error
    meets the robot's own damping, which grows with it; fed for the middle
    of the range, the undamped end rings with nothing to stop it (the
    smallest tensions of both choices: docs/theory.md, "Elastic cables",
    4. The damping range)."""
    return float(damping_range(robot)[0])


def smoothing_width(robot: Robot) -> float:
    """Width of the triangular smoothing kernel, s: two periods of the bounce
    mode at home, 2 x 2 pi / omega_ax (see :mod:`planner.optimize.smoothing`)."""
    return 2.0 * 2.0 * math.pi / axial_frequency(robot)


def lateral_frequency(robot: Robot, p: ArrayLike) -> float:
    """Frequency of the platform's slowest translational mode at ``p``,
    rad/s: the square root of the smallest eigenvalue of K / m, K = sum_i
    (EA_i / L0_i) u_i u_i^T the cables' axial stiffness there
    (:func:`axial_frequency` takes its zz entry; the tensions' own
    stiffness, tau / L, three orders smaller, is left out, and L0 is that
    of the static tensions at ``p``, within tau / EA of any other).

    Where the platform hangs far outside the static workspace its cables
    lean and K is soft sideways: beyond the Sec. 7 SEW, 0.7 m from its
    centre, the slowest mode runs at 13.4 Hz against 79.4 Hz for the bounce
    mode at home.  Those slow modes are the ones the damping range rings
    (docs/theory.md, "Elastic cables": the damper's share the command does
    not feed forward pushes the platform with about (beta - beta_ff) m j).

    Parameters
    ----------
    robot : Robot
    p : array_like, shape (3,)
        m.
    """
    k, u = _cable_springs(robot, p)
    return math.sqrt(max(float(np.linalg.eigvalsh((u.T * k) @ u)[0]), 0.0) / robot.mass)


def winch_lead(robot: Robot) -> float:
    """How far ahead the command is fed for an uncertain winch lag, s.

    A winch that follows its command u through a first-order lag
    T_l y' + y = u plays y = l exactly when u = l + T_l l'.  With T_l known
    only to lie in [0, T] (``robot.uncertainty.winch_lag``) the command is
    u = l + (T / 2) l', which halves the worst tracking error: y - l is
    about (T / 2 - T_l) l'.  0 without an uncertain lag.
    """
    unc = robot.uncertainty
    return 0.5 * float(unc.winch_lag) if unc is not None and unc.winch_lag else 0.0


def command(robot: Robot, p: np.ndarray, v: np.ndarray, pdd: np.ndarray, jerk: np.ndarray,
            t: np.ndarray, tau: Optional[np.ndarray] = None) -> dict:
    """The pair lengths a winch is commanded, with the stretch fed forward.

    Cable i pulls tau_i while the platform follows the plan when its
    unstretched length is L0_i = L - s_i with s_i + beta s_i' = e_i (the
    Kelvin-Voigt law T = (EA / L0)(s + beta s'), beta = :func:`damping_time`
    of :func:`feedforward_damping`), i.e. to first order in beta (the next
    term, beta^2 e'', is below 1e-7 m here) s_i = e_i - beta e_i'.  The drum of
    pair k pays out the pair's geometric length less the mean of its two
    cables: l_k = rho_k - (e_k - beta e_k'), e_k = (e_i + e_j) / 2.  With an
    uncertain winch lag the command leads by :func:`winch_lead`:
    u_k = l_k + T_lead l_k' (its jerk takes a centred difference more).

    Parameters
    ----------
    robot : Robot
    p, v, pdd, jerk : array_like, shape (N, 3)
        m, m/s, m/s^2, m/s^3.
    t : array_like, shape (N,)
        Sample times, s, increasing; N >= 2 (the stretch's higher
        derivatives are centred differences over the samples).
    tau : array_like, shape (N, 6), optional
        The rigid tensions at these samples, N, when the caller has them
        already (``robot.cable_tensions(p, pdd)``).

    Returns
    -------
    dict of ndarray, shape (N, 3) each
        ``length`` (m), ``rate`` (m/s), ``acceleration`` (m/s^2), ``jerk``
        (m/s^3) of the command; ``stretch`` (m), the commanded mean stretch
        e_k - beta e_k'; ``geometric`` (m), the pair lengths rho_k;
        ``tensions`` (N, 6) and ``tension_rates`` (N/s, (N, 6)).
    """
    p, v = as_points(p, "p"), as_points(v, "v")
    pdd, jerk = as_points(pdd, "pdd"), as_points(jerk, "jerk")
    t = np.asarray(t, dtype=float).reshape(-1)
    rho, rho_d, rho_dd, rho_ddd = cable_rates(robot, p, v, pdd, jerk)
    tau = robot.cable_tensions(p, pdd) if tau is None else np.asarray(tau, dtype=float)
    tau_d = tension_rates(robot, p, v, pdd, jerk)
    beta = damping_time(robot, damping=feedforward_damping(robot))
    e = [pair_mean(stretch(robot, rho, tau)),
         pair_mean(stretch_rate(robot, rho, rho_d, tau, tau_d))]
    for _ in range(3):
        e.append(np.gradient(e[-1], t, axis=0) if len(t) >= 2 else np.zeros_like(e[-1]))
    fed = [e[k] - beta * e[k + 1] for k in range(4)]          # commanded stretch, rates
    out = [rho - fed[0], rho_d - fed[1], rho_dd - fed[2], rho_ddd - fed[3]]
    lead = winch_lead(robot)
    if lead:                                 # u = l + T_lead l', and its rates
        snap = np.gradient(out[3], t, axis=0) if len(t) >= 2 else np.zeros_like(out[3])
        out = [x + lead * dx for x, dx in zip(out, out[1:] + [snap])]
    return {"length": out[0], "rate": out[1], "acceleration": out[2], "jerk": out[3],
            "stretch": fed[0], "geometric": rho, "tensions": tau, "tension_rates": tau_d}


def linear_playback_ripple(robot: Robot, t: ArrayLike, rho: ArrayLike,
                           damping: Optional[float] = None) -> np.ndarray:
    """How far a drive that plays the rows linearly moves each tension, N.

    Straight lines between rows h = t[1] - t[0] apart hold the drum speed at
    each interval's mean: the stretch rate is off by up to h |l''| / 2 (l''
    the pair length's acceleration), which the damper turns into a tension
    error beta (EA / L) h |l''| / 2 that steps at every row, on top of the
    chord's error (EA / L) h^2 |l''| / 8 (docs/theory.md, "The drive's
    playback").

    Parameters
    ----------
    robot : Robot
    t : array_like, shape (N,)
        Row times, s, evenly spaced (N >= 3).
    rho : array_like, shape (N, 3)
        Pair lengths, m (the CSV's ``rho_12, rho_34, rho_56``).
    damping : float, optional
        The damping ratio of beta (:func:`damping_time`); default the top of
        :func:`planner.robot.uncertainty.damping_range`.

    Returns
    -------
    ndarray, shape (N, 6)
        The bound of each cable's tension error, N.
    """
    t, rho = np.asarray(t, dtype=float), np.asarray(rho, dtype=float)
    h = float(t[1] - t[0])
    zeta = damping_range(robot)[1] if damping is None else float(damping)
    beta = damping_time(robot, damping=zeta)
    l_dd = np.abs(np.gradient(np.gradient(rho, h, axis=0), h, axis=0))
    spring = np.repeat(1.0 / rho, 2, axis=1) * stiffness(robot)          # EA / L, N/m
    return spring * np.repeat(l_dd, 2, axis=1) * (beta * h / 2.0 + h * h / 8.0)
